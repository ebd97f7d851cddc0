"""The simulated parts of the cross and their mirror planes: each part's mesh is its own mirror
image in the planes it keeps, and each gives the same threshold (no rigid motion left free, no
mode held that the part should admit)."""

import numpy as np
import pytest

from kiricalc import Design, patterns, preset
from kiricalc.fe import Scene, threshold
from kiricalc.fe.build import build_model

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True,
                   n=patterns.area_fraction("cross"))  # fmt: skip


def test_the_half_is_the_quarter_and_its_mirror_image_in_x_zero():
    half = build_model(Scene.from_design(REFERENCE, symmetry_model="half"))
    quarter = build_model(Scene.from_design(REFERENCE, symmetry_model="quarter"))
    assert half.pattern.copies == 2 and half.pattern.model == "half"
    X = half.disc.nodes
    assert X[1].min() >= -1e-12 and X[0].min() < -0.01
    key = np.round(X.T / 1e-9).astype(np.int64)
    own = {tuple(k) for k in key}
    mirrored = np.round(np.column_stack([-X[0], X[1], X[2]]) / 1e-9).astype(np.int64)
    assert all(tuple(k) in own for k in mirrored)
    # twice the quarter's cells; the nodes on x = 0 shared
    assert half.lmesh.cells.shape[1] == 2 * quarter.lmesh.cells.shape[1]
    on_x0 = int(np.sum(np.abs(quarter.disc.nodes[0]) < 1e-12))
    assert half.disc.n_nodes == 2 * quarter.disc.n_nodes - on_x0


@pytest.mark.parametrize("model", ["quarter", "half"])
def test_each_part_has_the_eighths_threshold(model):
    # a rigid motion left free would put a zero eigenvalue on the flat branch (lambda_c = 1);
    # a plane held that the part should let move would stiffen it: either moves lambda_c
    eighth = threshold(REFERENCE)
    other = threshold(REFERENCE, symmetry_model=model)
    assert other.lam_c == pytest.approx(eighth.lam_c, abs=2e-6)
    assert eighth.lam_c == pytest.approx(1.3167, abs=1e-4)
