"""The check that the bare substrate's surface does not pass through the kirigami's edge."""

import numpy as np
import pytest

from kiricalc.fe.geometry import cross, full_cover
from kiricalc.fe.mesh import LayerSpec, build_mesh
from kiricalc.fe.model import Discretisation
from kiricalc.fe.overlap import check_edges, crossings, winding_numbers

L, T_K, T_S = 0.04, 1.6e-3, 1.1e-3
TRI = [
    LayerSpec("kirigami_bottom", T_K, True, 1),
    LayerSpec("substrate", T_S, False, 2),
    LayerSpec("kirigami_top", T_K, True, 1),
]
BI = TRI[:2]
HALF_W = L / 24
Z_TOP = T_K + T_S  # the top kirigami's bottom face in the mesh


def _disc(model="eighth", layers=TRI, element="hex"):
    pattern = cross(L, model=model)
    mesh = build_mesh(pattern, layers, L / 5, L / 12, (1, (0.29 * T_S,)), element=element)
    return pattern, Discretisation(mesh)


@pytest.fixture(scope="module")
def eighth():
    return _disc()


def test_crossings_of_simple_and_self_crossing_polylines():
    assert crossings(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]])) == 0  # closed square
    # a pentagram drawn as one closed line: each of its 5 sides crosses the 2 it does not touch
    k = np.arange(6) * 2
    star = np.c_[np.cos(2 * np.pi * k / 5), np.sin(2 * np.pi * k / 5)]
    assert crossings(star) == 5
    # touching at a point, or a curve doubling back along itself, is not a crossing
    assert crossings(np.array([[0, 0], [2, 0], [1, 1], [1, 0]])) == 0
    assert crossings(np.array([[0, 0], [1, 0], [0.5, 0]])) == 0
    # a spiral is simple however tightly it winds
    s = np.linspace(0, 6 * np.pi, 400)
    assert crossings(np.c_[s * np.cos(s), s * np.sin(s)]) == 0


def test_winding_numbers_of_a_figure_eight_and_a_doubled_circle():
    s = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eight = np.c_[np.sin(s), np.sin(s) * np.cos(s)]  # lobes of opposite sense
    assert winding_numbers(eight, np.array([[0.5, 0.0], [-0.5, 0.0], [0.0, 0.9]])).tolist() == [
        -1,
        1,
        0,
    ]
    twice = np.c_[np.cos(2 * s), np.sin(2 * s)]
    assert winding_numbers(twice, np.array([[0.2, 0.1], [1.5, 0.0]])).tolist() == [2, 0]


@pytest.mark.parametrize(
    "model, layers, corners",
    [("eighth", TRI, 2), ("eighth", BI, 1), ("quarter", TRI, 4), ("full", TRI, 16)],
)
def test_the_flat_reference_state_passes(model, layers, corners):
    pattern, disc = _disc(model, layers)
    c = check_edges(disc, np.zeros(disc.ndof), pattern, layers, sections=5)
    # one outline per section, arm side and kirigami corner: the quarter holds two arm sides,
    # the full model all eight
    assert c.sections == 5 * corners
    assert not c.overlap and c.overlapping == 0 and c.fold_depth == 0.0


def test_a_full_cover_has_no_edge_to_check():
    pattern = full_cover(L)
    disc = Discretisation(build_mesh(pattern, TRI, L / 5, element="hex"))
    assert check_edges(disc, np.zeros(disc.ndof), pattern, TRI) is None


def _fold(disc, shift, lift, axis=1, edge=HALF_W):
    """Move the bare substrate beside a kirigami edge at coordinate ``edge`` along ``axis``
    (by default the arm's side y = w/2), near its top, by (-shift, lift) in (that axis, z).

    The move grows from 0 at the edge to full 0.1 mm out and fades through 0.3 mm of depth, so
    the surface beside the edge is carried toward the kirigami and up by it.
    """
    X = disc.nodes
    ramp = np.clip((X[axis] - edge) / 1e-4, 0.0, 1.0)
    fade = np.clip(1.0 - np.abs(X[2] - Z_TOP) / 3e-4, 0.0, 1.0)
    u = np.zeros((disc.n_nodes, 3))
    u[:, axis] = -shift * ramp * fade
    u[:, 2] = lift * ramp * fade
    return u.ravel()


def test_a_surface_carried_into_the_kirigami_is_caught(eighth):
    pattern, disc = eighth
    c = check_edges(disc, _fold(disc, 3e-4, 2e-4), pattern, TRI, sections=5)
    # the top corner of every section: the surface 0.1 mm out lands 0.2 mm inside the arm's
    # side face, 0.2 mm above the corner, so it crosses that face; the bottom corners are untouched
    assert c.overlapping == 5 and c.sections == 10
    assert c.fold_depth == pytest.approx(2e-4, rel=0.2)
    assert c.overlap_area > (0.1 * T_S) ** 2


def test_a_poke_within_the_tolerance_is_not_an_overlap(eighth):
    pattern, disc = eighth
    # 5 micrometres through the side face: the outline crosses itself, and the area it covers
    # twice is measured, but it is below (0.02 t_s)², what a contact penalty lets through
    c = check_edges(disc, _fold(disc, 1.05e-4, 2e-5), pattern, TRI, sections=5)
    assert 0 < c.overlap_area < (0.02 * T_S) ** 2 and not c.overlap
    strict = check_edges(
        disc, _fold(disc, 1.05e-4, 2e-5), pattern, TRI, sections=5, tolerance=0.001
    )
    assert strict.overlapping == 5


def test_a_surface_pushed_toward_the_arm_but_not_through_it_passes(eighth):
    pattern, disc = eighth
    # the surface 0.1 mm out moves 0.05 mm toward the edge: squeezed, not folded
    c = check_edges(disc, _fold(disc, 5e-5, 0.0), pattern, TRI, sections=5)
    assert not c.overlap and c.fold_depth < 1e-9


def test_the_check_does_not_see_a_rigid_motion(eighth):
    pattern, disc = eighth
    u = _fold(disc, 3e-4, 2e-4)
    base = check_edges(disc, u, pattern, TRI, sections=5)
    a, b = 0.7, -0.4  # rotate about y, then about z, and translate
    Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    Rz = np.array([[np.cos(b), -np.sin(b), 0], [np.sin(b), np.cos(b), 0], [0, 0, 1]])
    X = disc.nodes.T
    x = (X + u.reshape(-1, 3)) @ (Rz @ Ry).T + np.array([0.01, -0.02, 0.03])
    moved = check_edges(disc, (x - X).ravel(), pattern, TRI, sections=5)
    assert moved.overlapping == base.overlapping
    assert moved.fold_depth == pytest.approx(base.fold_depth, rel=1e-9)


@pytest.mark.parametrize("model", ["eighth", "quarter"])
def test_a_thick_substrate_keeps_every_section_inside_the_model(model):
    # a 3 mm substrate's sections reach two thicknesses out beside the arm, past the eighth's
    # mirror plane y = x near the centre: they stop short of it, and the check runs
    thick = [TRI[0], LayerSpec("substrate", 3e-3, False, 2), TRI[2]]
    pattern = cross(L, model=model)
    disc = Discretisation(build_mesh(pattern, thick, L / 5, L / 12, (1, (0.29 * T_S,)),
                                     element="hex"))  # fmt: skip
    from kiricalc.fe.edges import edge_bands
    from kiricalc.fe.overlap import _section_points

    band = edge_bands(pattern, 3e-3)[0]
    half_w, tip = HALF_W, float(pattern.vertices[1, 0])
    s = 0.25 * (tip - half_w)  # the section nearest the centre
    x = half_w + s
    P, _, _ = _section_points(band, thick, s, 0, 120)
    if model == "eighth":
        assert P[1].max() < x
    else:
        assert P[1].max() == pytest.approx(half_w + 2 * 3e-3, rel=1e-6)
    c = check_edges(disc, np.zeros(disc.ndof), pattern, thick, sections=5)
    # sections about 1.25 substrate thicknesses apart: 3 along the 11 mm checked, per corner
    # and arm side
    assert c.sections == 3 * 2 * len(edge_bands(pattern, 3e-3)) and not c.overlap


def test_a_section_outside_the_mesh_is_an_internal_error_not_a_bad_input(eighth, monkeypatch):
    from kiricalc._validate import InternalError
    from kiricalc.fe import overlap

    pattern, disc = eighth
    real = overlap._section_points

    def shifted(*args):
        P, n_out, n_side = real(*args)
        return P + np.array([[0.0], [L], [0.0]]), n_out, n_side  # a whole L off the sheet

    monkeypatch.setattr(overlap, "_section_points", shifted)
    with pytest.raises(InternalError, match="leave the mesh"):
        check_edges(disc, np.zeros(disc.ndof), pattern, TRI, sections=2)
    assert not issubclass(InternalError, ValueError)
