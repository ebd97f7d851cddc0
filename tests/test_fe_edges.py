"""The bands beside the kirigami's edges over bare substrate, and the fold check on them, for
patterns other than the cross."""

import numpy as np
import pytest
from test_fe_overlap import T_S, TRI, _fold

from kiricalc import patterns
from kiricalc.fe.driver import _edges_checked
from kiricalc.fe.edges import chain_count, edge_bands
from kiricalc.fe.geometry import cross, from_outlines
from kiricalc.fe.mesh import build_mesh
from kiricalc.fe.model import Discretisation
from kiricalc.fe.overlap import check_edges

SQUARE = [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]
INNER = [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]


def _square():
    return from_outlines(patterns.polygon(SQUARE, [INNER]))


def test_the_cross_has_one_band_per_arm_side_along_its_long_side():
    for model, sides in (("eighth", 1), ("quarter", 2), ("half", 4), ("full", 8)):
        bands = edge_bands(cross(0.04, model=model), T_S)
        assert len(bands) == sides == chain_count(cross(0.04, model=model))
    (band,) = edge_bands(cross(0.04), T_S)
    h, tip = 0.04 / 24, np.sqrt(0.02**2 - (0.04 / 24) ** 2)
    assert band.points == pytest.approx(np.array([[h, h], [tip, h]]), rel=1e-14)
    assert band.normals.tolist() == [[0.0, 1.0]]
    # the contact's rows from two substrate thicknesses clear of the mirror plane x = y to
    # where the band is still 1.25 widths clear of the substrate's edge x + y = 0.022
    assert band.contact == pytest.approx((2 * T_S, 0.022 - 2 * h - 1.25 * 2 * T_S), rel=1e-12)
    assert band.room(np.array([0.004]))[0] == pytest.approx(min(0.004, 0.022 - 2 * h - 0.004))


def test_the_lotus_has_bands_on_its_petal_arc_petal_side_and_disc():
    lotus = patterns.lotus()
    part = from_outlines(lotus)
    bands = edge_bands(part, T_S)
    assert len(bands) == chain_count(part) == 3
    R, ri = 0.02, 0.55 * 0.02
    half = 0.5 * 0.6 * 2 * np.pi / 10  # half a petal's angle
    radii = sorted(float(np.hypot(*b.points.T).mean()) for b in bands)
    # the disc between two petals (radius ri), the petal's side (ri to R), its arc (about R)
    assert radii[0] == pytest.approx(ri, rel=2e-3) and radii[2] == pytest.approx(R, rel=2e-3)
    for b in bands:
        mid, _, n = b.at(np.array([0.5 * b.length]))
        radius = np.hypot(*b.points.T)
        if np.ptp(radius) < 0.01 * R:
            assert n[0] @ (mid[0] / np.hypot(*mid[0])) > 0.98  # bare outward of an arc
        else:
            # the petal's side: at the petal's half angle, the bare gap beyond it
            assert np.arctan2(mid[0][1], mid[0][0]) == pytest.approx(half, rel=1e-9)
            assert n[0] @ np.array([-np.sin(half), np.cos(half)]) == pytest.approx(1.0)
    # the rim beyond the petal's tip is 2 mm wide: the arc's room says so
    arc = max(bands, key=lambda b: float(np.hypot(*b.points.T).mean()))
    room = arc.room(np.linspace(*arc.contact, 5))
    assert room.min() == pytest.approx(1.1 * R * np.cos(np.pi / 80) - R, rel=2e-2)


def test_every_edge_of_an_outline_pattern_is_checked():
    layers = [s.name for s in TRI]
    assert layers == ["kirigami_bottom", "substrate", "kirigami_top"]
    for p in (patterns.lotus(), patterns.polygon(SQUARE, [INNER])):
        assert _edges_checked(from_outlines(p), TRI)
    ell = patterns.read_polygon("examples/patterns/ell.json")
    assert len(edge_bands(from_outlines(ell), T_S)) == 6  # the L's six sides, whole
    assert _edges_checked(from_outlines(ell), TRI)


@pytest.fixture(scope="module")
def square():
    pattern = _square()
    mesh = build_mesh(pattern, TRI, 0.04 / 10, 1e-4, element="hex")
    return pattern, Discretisation(mesh)


def test_the_square_is_checked_along_its_edge_and_passes_flat(square):
    pattern, disc = square
    (band,) = edge_bands(pattern, T_S)
    # the eighth holds the edge x = 10 mm from the mirror line y = 0 to the corner on y = x
    assert band.points == pytest.approx(np.array([[0.01, 0.0], [0.01, 0.01]]), abs=1e-15)
    assert band.normals == pytest.approx(np.array([[1.0, 0.0]]), abs=1e-15)
    c = check_edges(disc, np.zeros(disc.ndof), pattern, TRI, sections=5)
    assert c.sections == 5 * 2 and not c.overlap and c.fold_depth == 0.0


def _fold_beside_x(disc, shift, lift):
    """The bare substrate beside the square's edge x = 10 mm folded toward it
    (test_fe_overlap's fold, along x)."""
    return _fold(disc, shift, lift, axis=0, edge=0.01)


def test_a_fold_through_the_squares_edge_is_caught(square):
    pattern, disc = square
    c = check_edges(disc, _fold_beside_x(disc, 3e-4, 2e-4), pattern, TRI, sections=5)
    # every section's top corner: the surface 0.1 mm out lands 0.2 mm inside the kirigami's
    # side face; the bottom corners are untouched
    assert c.overlapping == 5 and c.sections == 10
    assert c.fold_depth == pytest.approx(2e-4, rel=0.05)
    # squeezed toward the edge but not through it: no overlap, no fold
    gentle = check_edges(disc, _fold_beside_x(disc, 5e-5, 0.0), pattern, TRI, sections=5)
    assert not gentle.overlap and gentle.fold_depth < 1e-9
