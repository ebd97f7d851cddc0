"""The strip mesh of the cross's eighth: exact regions, conforming, thin rows where asked."""

import numpy as np
import pytest

from kiricalc.fe.geometry import cross, full_cover
from kiricalc.fe.strips import room_beside_the_tip, strip_cells, strip_triangulation

L = 0.04


def _areas(v, t):
    p = v[t]
    return 0.5 * np.abs(
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    )


@pytest.mark.parametrize(
    "along, across, rows",
    [(L / 24, 1, (1e-4, 3e-4)), (L / 48, 3, (5e-5, 1.5e-4, 3e-4)), (L / 12, 1, ())],
)
def test_strip_mesh_covers_the_eighth_exactly_and_conforms(along, across, rows):
    pat = cross(L)
    v, t, covered = strip_triangulation(pat, L / 12, along, across, rows)
    tip, a, w2 = pat.vertices[1, 0], pat.vertices[2, 0], pat.vertices[4, 0]
    area = _areas(v, t)
    assert area.min() > 0
    # kirigami: the arm's half (w/2 by tip) less the triangle above the diagonal; all: a²/4
    assert area[covered].sum() == pytest.approx(tip * w2 - w2 * w2 / 2, rel=1e-13)
    assert area.sum() == pytest.approx(a * a / 4, rel=1e-13)
    # conforming: every edge is shared by two triangles, or lies on the eighth's outline
    e = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, count = np.unique(e, axis=0, return_counts=True)
    assert count.max() == 2
    m = v[edges[count == 1]].mean(axis=1)
    tol = 1e-9 * L
    on_outline = (
        (np.abs(m[:, 1]) < tol)
        | (np.abs(m[:, 0] - m[:, 1]) < tol)
        | (np.abs(m.sum(axis=1) - a) < tol)
    )
    assert on_outline.all()
    # the rows: bare triangles between the arm's side and the deepest row, none longer than along
    # (plus round-off) in x, and none deeper than the rows' spacing
    if rows:
        cen = v[t].mean(axis=1)
        in_rows = (
            (cen[:, 1] > w2)
            & (cen[:, 1] < w2 + rows[-1])
            & (cen[:, 0] > w2 + rows[-1])
            & (cen[:, 0] < tip)
        )
        assert not covered[in_rows].any()
        depth = np.ptp(v[t[in_rows]][:, :, 1], axis=1)
        assert depth.max() <= np.diff(np.r_[0.0, rows]).max() * (1 + 1e-9)
        assert np.ptp(v[t[in_rows]][:, :, 0], axis=1).max() <= along * (1 + 1e-9) + 0.5 * along


def test_strip_mesh_arguments_are_checked():
    pat = cross(L)
    with pytest.raises(ValueError, match="'pattern' must be the cross"):
        strip_triangulation(full_cover(L), L / 12, L / 24, 1, ())
    with pytest.raises(ValueError, match="'across' must be a whole number"):
        strip_triangulation(pat, L / 12, L / 24, 0, ())
    with pytest.raises(ValueError, match="'along' must be > 0"):
        strip_triangulation(pat, L / 12, 0.0, 1, ())
    with pytest.raises(ValueError, match="'offsets' must be positive and increasing"):
        strip_triangulation(pat, L / 12, L / 24, 1, (3e-4, 1e-4))
    room = room_beside_the_tip(pat)
    # the substrate's edge x + y = a passes (a − tip − w/2) beside the arm's tip corner
    assert room == pytest.approx(
        0.55 * L - np.sqrt((L / 2) ** 2 - (L / 24) ** 2) - L / 24, rel=1e-12
    )
    with pytest.raises(ValueError, match="must end inside the substrate"):
        strip_triangulation(pat, L / 12, L / 24, 1, (1e-4, room))


@pytest.mark.parametrize("across", [1, 3])
def test_strip_cells_cut_into_quadrilaterals_partition_the_eighth(across):
    # the hexahedral path: the structured arm and rows are cut into quarters, the triangles into
    # thirds; the cells must tile the eighth, convex and without overlaps
    from test_fe_mesh import assert_a_partition_of_convex_cells

    from kiricalc.fe.mesh import split_into_quads

    pat = cross(L)
    a = pat.vertices[2, 0]
    qv, q, _ = split_into_quads(*strip_cells(pat, L / 12, L / 24, across, (1e-4, 3e-4)))
    p = qv[q]
    area = 0.5 * np.sum(
        p[:, :, 0] * np.roll(p[:, :, 1], -1, axis=1) - np.roll(p[:, :, 0], -1, axis=1) * p[:, :, 1],
        axis=1,
    )
    assert area.sum() == pytest.approx(a * a / 4, rel=1e-13)
    assert_a_partition_of_convex_cells(qv, q)
