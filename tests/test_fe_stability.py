"""The buckling threshold: the flat branch, its smallest eigenvalue, λ_c and the critical mode."""

from pathlib import Path

import numpy as np
import pytest

import kiricalc as k
from kiricalc.fe import Scene, threshold

SUB, KG = k.preset("substrate-fe"), k.preset("kg-fe")


def design(**kw):
    return k.Design(SUB, KG, L=0.04, lam=1.6, n=k.cross_area_fraction(), thinning=True, **kw)


@pytest.fixture(scope="module")
def reference():
    return threshold(design())


def test_the_reference_cross_buckles_at_its_threshold(reference):
    r = reference
    # the quick level's λ_c, as docs/fe.md states it
    assert r.symmetric and r.lam_c == pytest.approx(1.3168, abs=1e-3)
    assert r.slope < 0 and r.solver in ("pardiso", "superlu") and r.factorizations > 0
    below = sorted((p for p in r.points if p.lam < r.lam_c), key=lambda p: p.lam)
    above = [p for p in r.points if p.lam > r.lam_c]
    # the flat state is a minimum below λ_c, its smallest eigenvalue falling toward 0, and a
    # saddle (one negative eigenvalue) at any state solved above it
    assert len(below) >= 2
    assert all(p.eigenvalue > 0 and p.negative == 0 for p in below)
    assert all(p.eigenvalue < 0 and p.negative == 1 for p in above)
    assert np.all(np.diff([p.eigenvalue for p in below]) < 0)
    assert all(p.slope < 0 for p in r.points)


@pytest.mark.parametrize("side", [-1, 1])
def test_lam_c_is_located_to_its_tolerance_by_an_independent_eigensolve(reference, side):
    # 1e-4 either side of λ_c (the tolerance asked for) the flat state is a minimum below and a
    # saddle above: the sign of the smallest eigenvalue from scipy's own shift-invert (its LU,
    # not the solver under test) at the flat state there, converged from the branch's tangent
    from scipy.sparse.linalg import eigsh

    from kiricalc.fe.build import build_model
    from kiricalc.fe.solve import newton

    th = reference.threshold
    built = build_model(Scene.from_design(design(), path="bifurcation"))
    d = side * 1e-4
    built.hyper.lam = th.lam_c + d
    u, _ = newton(built.problem, th.state + d * th.du_dlam, rtol=1e-11)
    assert np.abs(u - th.state).max() < 1e-3 * built.thickness  # still the flat state
    _, K = built.problem.residual_tangent(u)
    mu = eigsh(K.tocsc(), k=1, sigma=0.0, which="LM", return_eigenvectors=False)[0]
    assert np.sign(mu) == -side


def test_the_critical_mode_is_odd_about_the_mid_plane_and_raises_the_arms(reference):
    from kiricalc.fe.build import build_model

    th = reference.threshold
    built = build_model(Scene.from_design(design(), path="bifurcation"))
    X = built.disc.nodes
    phi = th.mode.reshape(-1, 3)
    z_mid = built.lmesh.substrate_mid
    # pair every node with its mirror image in the substrate's mid-plane
    key = lambda z: np.round(np.c_[X[0], X[1], z].T / 1e-9).astype(np.int64)  # noqa: E731
    index = {tuple(c): i for i, c in enumerate(key(X[2]).T)}
    mirror = np.array([index[tuple(c)] for c in key(2 * z_mid - X[2]).T])
    scale = np.abs(phi).max()
    assert scale == pytest.approx(1.0)  # normalised to a largest vertical part of 1
    np.testing.assert_allclose(phi[mirror, 2], phi[:, 2], atol=1e-6 * scale)  # bends
    np.testing.assert_allclose(phi[mirror, :2], -phi[:, :2], atol=1e-6 * scale)  # odd in plane
    # signed so that the arm's end rises against the centre ("positive")
    mid = np.abs(X[2] - z_mid) < 1e-12
    far = np.flatnonzero(mid & (np.abs(X[1]) < 1e-12))
    end = far[np.argmax(X[0, far])]
    assert phi[end, 2] > phi[np.argmin(np.hypot(X[0], X[1]) + 1e3 * ~mid), 2]


def test_the_tangent_at_lam_c_is_singular_by_an_independent_eigensolve(reference):
    # scipy's own shift-invert (its LU, not the solver under test) at the flat state at λ_c:
    # the smallest eigenvalue is zero against the flat branch's first one
    from scipy.sparse.linalg import eigsh

    from kiricalc.fe.build import build_model

    th = reference.threshold
    built = build_model(Scene.from_design(design(), path="bifurcation"))
    built.hyper.lam = th.lam_c
    _, K = built.problem.residual_tangent(th.state)
    mu = eigsh(K.tocsc(), k=1, sigma=0.0, which="LM", return_eigenvectors=False)[0]
    assert abs(mu) < 2e-3 * reference.points[0].eigenvalue


def test_a_bilayer_has_no_threshold():
    r = threshold(design(stack="bilayer"))
    assert r.symmetric is False and r.lam_c is None and r.points == []
    with pytest.raises(ValueError, match="no critical mode"):
        r.write_vtu("never.vtu")


def test_threshold_input_is_checked():
    with pytest.raises(ValueError, match="argument 'lam_max' must be > 1; got 0.9"):
        threshold(design(), lam_max=0.9)
    with pytest.raises(
        ValueError, match="argument 'path' can be 'bifurcation' only for a trilayer"
    ):
        Scene.from_design(design(stack="bilayer"), path="bifurcation")
    with pytest.raises(ValueError, match="argument 'path' must be one of"):
        Scene.from_design(design(), path="arc-length")
    with pytest.raises(ValueError, match="argument 'solver' must be one of"):
        Scene.from_design(design(), solver="mumps")


@pytest.mark.skipif(
    not __import__("kiricalc.fe.linear", fromlist=["x"]).pardiso_available(),
    reason="PARDISO (pypardiso, MKL) not installed: only SuperLU here",
)
def test_both_solvers_find_the_same_threshold(reference):
    other = "superlu" if reference.solver == "pardiso" else "pardiso"
    r = threshold(design(), solver=other)
    assert r.solver == other
    assert r.lam_c == pytest.approx(reference.lam_c, abs=2e-4)
    below = [p for p in r.points if p.lam < r.lam_c]
    assert all(p.negative == 0 for p in below)


def test_the_mirror_map_takes_the_critical_mode_to_minus_itself(reference):
    from kiricalc.fe.build import build_model
    from kiricalc.fe.stability import mirror_map

    built = build_model(Scene.from_design(design(), path="bifurcation"))
    X, z_mid = built.disc.nodes, built.lmesh.substrate_mid
    source, sign = mirror_map(X, z_mid, 0.04)
    # each dof's source is its node's mirror image
    nodes = source[0::3] // 3
    np.testing.assert_allclose(
        X[:, nodes], X * np.c_[[1, 1, -1]] + np.c_[[0, 0, 2 * z_mid]], atol=1e-12
    )
    phi = reference.threshold.mode
    np.testing.assert_allclose(sign * phi[source], -phi, atol=1e-6)  # the mode is odd
    bilayer = build_model(Scene.from_design(design(stack="bilayer"), path="imperfection"))
    assert mirror_map(bilayer.disc.nodes, bilayer.lmesh.substrate_mid, 0.04) is None


EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "patterns"


@pytest.mark.parametrize("name", ["cross", "square", "star"])
def test_lam_c_is_a_property_of_the_design_whatever_targets_are_asked(name):
    # the flat branch's search stops at the targets below λ_c and goes past them; its λ_c must
    # not depend on them (nor on whether a buckled branch follows): within the 1e-4 asked
    from kiricalc import patterns
    from kiricalc.fe import verify

    if name == "cross":
        options = {}
        d = design()
    else:
        geometry = patterns.read_polygon(EXAMPLES / f"{name}.json")
        options = dict(pattern="polygon", geometry=geometry)
        d = k.Design(k.preset("substrate"), k.preset("kg"), L=geometry.L, lam=1.6, n=geometry.n,
                     thinning=True)  # fmt: skip
    alone = threshold(d, **options).lam_c
    assert alone is not None and 1.0 < alone < 1.5
    for lams in ([1.2], [1.02, 1.1, 1.3], [round(alone, 3)]):
        got = verify(d, lams=lams, **options).lam_c
        assert got == pytest.approx(alone, abs=1e-4), (lams, got, alone)


@pytest.mark.slow
def test_the_lotus_threshold_is_the_same_whatever_targets_are_asked():
    # at the quick level an outline pattern has two element layers through the substrate: the
    # lotus's bare rim beyond its petals wrinkles first, which one layer is too stiff to follow
    # (it put λ_c at 1.6785, past a fold of its flat branch near 1.62). With two, λ_c is the
    # standard level's (1.5343, docs/accuracy.md) to 1e-3, and the flat branch does not fold
    import warnings

    from kiricalc import patterns
    from kiricalc.fe import verify

    geometry = patterns.pattern("lotus")
    d = k.Design(k.preset("substrate"), k.preset("kg"), L=geometry.L, lam=1.6, n=geometry.n,
                 thinning=True)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "the flat branch snapped"
        alone = threshold(d, pattern="lotus", geometry=geometry)
    assert alone.lam_c == pytest.approx(1.5343, abs=1e-3)
    assert alone.threshold.snaps == []
    for lams in ([1.2], [1.1, 1.3, 1.5]):
        got = verify(d, lams=lams, pattern="lotus", geometry=geometry).lam_c
        assert got == pytest.approx(alone.lam_c, abs=1e-4), (lams, got)
