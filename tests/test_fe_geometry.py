"""Outline patterns as the FE meshes them: the sector between two mirror lines, or the whole."""

from pathlib import Path

import numpy as np
import pytest

from kiricalc import patterns
from kiricalc.fe.geometry import from_outlines
from kiricalc.fe.mesh import triangulate_pattern

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "patterns"


def shoelace(poly):
    x, y = np.asarray(poly, float).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def areas(vertices, triangles):
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])


@pytest.mark.parametrize(
    "make, folds",
    [
        (lambda: patterns.lotus(), 10),
        (lambda: patterns.lotus(petals=3, cut=0.25), 3),
        (lambda: patterns.read_polygon(EXAMPLES / "star.json"), 5),
        (lambda: patterns.read_polygon(EXAMPLES / "square.json"), 4),
    ],
)
def test_the_sector_tiles_the_whole_pattern_and_keeps_its_coverage(make, folds):
    p = make()
    sector = from_outlines(p)
    assert sector.model == "sector" and sector.copies == 2 * folds
    assert sector.angle == pytest.approx(np.pi / folds, rel=1e-15)
    v, t, covered = triangulate_pattern(sector, 0.05 * p.L)
    a = areas(v, t)
    # the sector's triangles cover a 2k-th of the substrate and of the kirigami, exactly
    # (the outlines are polygons: their areas by the shoelace formula, here, not the code's)
    sub = shoelace(p.substrate)
    kir = sum(shoelace(k) for k in p.kirigami)
    assert a.sum() * sector.copies == pytest.approx(sub, rel=1e-12)
    assert a[covered].sum() * sector.copies == pytest.approx(kir, rel=1e-12)
    # nothing outside the wedge 0 <= θ <= π/k
    theta = np.arctan2(v[:, 1], v[:, 0])
    assert theta.min() >= -1e-12 and theta.max() <= np.pi / folds + 1e-12
    # every bare edge of the kirigami is refined: the sector holds its share of them
    assert len(sector.edge_segments) >= 1


def test_a_pattern_without_mirror_lines_is_meshed_whole_with_its_held_points():
    sq = [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]
    kir = [[-0.008, -0.012], [0.011, -0.009], [0.009, 0.01], [-0.01, 0.007]]
    p = patterns.polygon(sq, [kir])
    assert p.symmetry == "none"
    whole = from_outlines(p)
    assert whole.model == "full" and whole.copies == 1 and whole.angle is None
    v, t, covered = triangulate_pattern(whole, 0.1 * p.L)
    assert areas(v, t)[covered].sum() == pytest.approx(shoelace(kir), rel=1e-12)
    # the origin and a point on +x are nodes: the constraints hold the mid-plane there
    assert np.min(np.hypot(*v.T)) == 0.0
    assert np.any((np.abs(v[:, 1]) == 0.0) & (v[:, 0] > 0.1 * p.L))
    # symmetry off: even a symmetric pattern is meshed whole
    assert from_outlines(patterns.lotus(), symmetry=False).model == "full"


def test_scaling_to_a_size_scales_the_sector():
    p = patterns.lotus()
    big = from_outlines(p, L=0.08)
    assert big.L == 0.08 and np.abs(big.vertices).max() == pytest.approx(
        2 * np.abs(from_outlines(p).vertices).max(), rel=1e-15
    )
    with pytest.raises(ValueError, match="'L'"):
        from_outlines(p, L=-1.0)


def test_a_substrate_that_misses_the_origin_is_refused():
    # by the pattern itself, before any command meshes it; a pattern built around the check
    # is refused by the mesher too
    import dataclasses

    off = [[0.01, 0.01], [0.03, 0.01], [0.03, 0.03], [0.01, 0.03]]
    kir = [[[0.015, 0.015], [0.025, 0.015], [0.025, 0.025]]]
    with pytest.raises(ValueError, match="must contain the origin"):
        patterns.polygon(off, kir)
    p = patterns.polygon([[x - 0.02, y - 0.02] for x, y in off],
                         [[[x - 0.02, y - 0.02] for x, y in kir[0]]])  # fmt: skip
    shifted = dataclasses.replace(
        p, substrate=p.substrate + 0.02, kirigami=tuple(k + 0.02 for k in p.kirigami)
    )
    with pytest.raises(ValueError, match="origin"):
        from_outlines(shifted)
