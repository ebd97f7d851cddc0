"""Exact states, the patch test and the tangent of the FE model (real assemblies and solves)."""

import numpy as np
import pytest

from kiricalc.fe.constraints import mirror_constraints as _constraints
from kiricalc.fe.geometry import cross, full_cover
from kiricalc.fe.material import MooneyRivlin
from kiricalc.fe.mesh import LayerSpec, build_mesh
from kiricalc.fe.model import BodyLoad, Discretisation, HyperelasticLayers
from kiricalc.fe.solve import ContinuationOptions, Problem, continuation

SUB = MooneyRivlin(22.06e3, 1.656e3, 9e5)
KIR = MooneyRivlin(17.88e3, 84.45e3, 4e6)
L = 0.02


def _bare_substrate(thinning, volumetric, element="hex"):
    m = build_mesh(full_cover(L), (LayerSpec("substrate", 1.1e-3, False),), L / 4, element=element)
    d = Discretisation(m)
    hyper = HyperelasticLayers(d, {0: SUB}, 0, thinning=thinning, volumetric=volumetric)
    free, _ = _constraints(d, m, "eighth")
    return m, d, hyper, Problem(d, [hyper], free, force_scale=SUB.mu * L * L, length_scale=L)


VOLUMETRIC = ["mean", "point"]
#: mean dilatation is offered on tetrahedra only (HyperelasticLayers)
FORMULATIONS = [("point", "hex"), ("point", "tet"), ("mean", "tet")]


def _large_smooth_deformation(d, rng):
    """A bent, stretched and sheared state (strains of 5-20 %) with a small random part, which
    inverts no element even where they are small."""
    X, Y, Z = d.nodes
    u = np.vstack([0.1 * X + 0.05 * Y + 0.02 * Z, -0.05 * Y + 0.03 * X, 2.0 * (X**2 + Y**2) / L])
    return u.T.ravel() + 1e-6 * L * rng.standard_normal(d.ndof)


@pytest.mark.parametrize("volumetric, element", FORMULATIONS)
@pytest.mark.parametrize("thinning", [False, True])
@pytest.mark.parametrize("lam", [1.3, 2.0])
def test_free_prestretched_substrate_contracts_to_its_natural_state(
    lam, thinning, volumetric, element
):
    m, d, hyper, problem = _bare_substrate(thinning, volumetric, element)

    def set_lam(x):
        hyper.lam = x

    # solved well below the residual bound asserted on below
    u, path = continuation(problem, set_lam, [lam], options=ContinuationOptions(rtol=1e-11))
    X = d.nodes
    # back to the natural state: in plane by exactly 1/λ; through the thickness by λ² (no
    # thinning: the mesh is the thinned reference) or 1 (thinning: the mesh is natural)
    stretch_z = 1.0 if thinning else lam**2
    expected = np.vstack(
        [(1 / lam - 1) * X[0], (1 / lam - 1) * X[1], (stretch_z - 1) * (X[2] - m.substrate_mid)]
    ).T.ravel()
    assert np.abs(u - expected).max() <= 1e-9 * L
    # stress-free: zero energy and zero residual
    assert abs(problem.energy(u)) <= 1e-12 * SUB.mu * L**3
    assert np.linalg.norm(hyper.residual(u)) <= 1e-9 * SUB.mu * L * L


@pytest.mark.parametrize("volumetric, element", FORMULATIONS)
def test_patch_test_homogeneous_deformation_has_zero_interior_residual(volumetric, element):
    layers = (
        LayerSpec("kirigami_bottom", 1.6e-3, True),
        LayerSpec("substrate", 1.1e-3, False),
        LayerSpec("kirigami_top", 1.6e-3, True),
    )
    m = build_mesh(full_cover(L), layers, L / 5, element=element)
    d = Discretisation(m)
    hyper = HyperelasticLayers(
        d, {0: KIR, 1: KIR, 2: KIR}, 1, thinning=False, lam=1.0, volumetric=volumetric
    )
    G = np.array([[1.1, 0.05, -0.02], [0.03, 0.95, 0.04], [-0.01, 0.02, 1.08]])
    u = ((G - np.eye(3)) @ d.nodes).T.ravel()
    R = hyper.residual(u).reshape(-1, 3)
    X = d.nodes
    tol = 1e-9 * L
    top = X[2].max()
    # off the eighth's outline: y = 0, x = L/2 and the diagonal x = y
    inside = (
        (X[0] < L / 2 - tol)
        & (X[1] > tol)
        & (X[0] - X[1] > tol)
        & (X[2] > tol)
        & (X[2] < top - tol)
    )
    assert inside.sum() > 10
    scale = np.abs(R).max()
    assert np.abs(R[inside]).max() <= 1e-10 * scale
    # and the surface tractions of a homogeneous stress sum to zero
    assert np.abs(R.sum(axis=0)).max() <= 1e-10 * scale


@pytest.mark.parametrize("volumetric, element", FORMULATIONS)
def test_tangent_matches_finite_difference_of_residual(volumetric, element):
    layers = (LayerSpec("kirigami_bottom", 1.6e-3, True), LayerSpec("substrate", 1.1e-3, False))
    m = build_mesh(cross(L), layers, L / 6, element=element)
    d = Discretisation(m)
    hyper = HyperelasticLayers(
        d, {0: KIR, 1: SUB}, 1, thinning=True, lam=1.4, volumetric=volumetric
    )
    rng = np.random.default_rng(3)
    u = _large_smooth_deformation(d, rng)
    free = np.ones(d.ndof, dtype=bool)
    load = BodyLoad(d, np.array([0.0, 0.0, 10.0]))
    problem = Problem(d, [hyper, load], free, force_scale=1.0, length_scale=L)
    R, K = problem.residual_tangent(u)
    v = rng.standard_normal(d.ndof)
    h = 1e-7 * L
    fd = (problem.residual(u + h * v) - problem.residual(u - h * v)) / (2 * h)
    assert np.linalg.norm(K @ v - fd) <= 1e-6 * np.linalg.norm(fd)
    assert abs((K - K.T)).max() <= 1e-10 * abs(K).max()
    # and the residual is the gradient of the energy
    e_fd = (problem.energy(u + h * v) - problem.energy(u - h * v)) / (2 * h)
    assert e_fd == pytest.approx(float(R @ v), rel=1e-6)


def test_eighth_ties_the_diagonal_and_its_reduced_tangent_matches_finite_difference():
    layers = (LayerSpec("kirigami_bottom", 1.6e-3, True), LayerSpec("substrate", 1.1e-3, False))
    m = build_mesh(cross(L), layers, L / 6)
    d = Discretisation(m)
    hyper = HyperelasticLayers(d, {0: KIR, 1: SUB}, 1, thinning=True, lam=1.4)
    problem = Problem(d, [hyper], _constraints(d, m, "eighth")[0], force_scale=1.0, length_scale=L)
    rng = np.random.default_rng(5)
    # a large state with the eighth's symmetries (u_y = 0 on y = 0, u_x = u_y on x = y)
    X, Y, _ = d.nodes
    u_full = np.vstack(
        [
            0.1 * X + 0.05 * X * Y**2 / L**2,
            0.1 * Y + 0.05 * Y * X**2 / L**2,
            2.0 * (X**2 + Y**2) / L,
        ]
    ).T.ravel() + 1e-6 * L * rng.standard_normal(d.ndof)
    q = np.zeros(problem.unknowns)
    kept = problem.index >= 0
    q[problem.index[kept]] = u_full[kept]
    u = problem.expand(q).reshape(-1, 3)
    X = d.nodes
    diagonal = (np.abs(X[0] - X[1]) < 1e-9 * L) & (X[0] > 1e-9 * L)
    assert diagonal.sum() > 4
    assert np.array_equal(u[diagonal, 0], u[diagonal, 1]) and np.all(u[diagonal, 0] != 0)
    assert np.all(u[np.abs(X[1]) < 1e-9 * L, 1] == 0)
    # one unknown per tied pair: the free dofs less one per diagonal node
    assert problem.unknowns == int((problem.index >= 0).sum()) - int(diagonal.sum())
    R, K = problem.residual_tangent(u.ravel())
    v = rng.standard_normal(problem.unknowns)
    h = 1e-8 * L
    fd = (
        problem.residual(u.ravel() + h * problem.expand(v))
        - problem.residual(u.ravel() - h * problem.expand(v))
    ) / (2 * h)
    assert np.linalg.norm(K @ v - fd) <= 1e-6 * np.linalg.norm(fd)
    e_fd = (
        problem.energy(u.ravel() + h * problem.expand(v))
        - problem.energy(u.ravel() - h * problem.expand(v))
    ) / (2 * h)
    assert e_fd == pytest.approx(float(R @ v), rel=1e-6)


def test_mean_dilatation_energy_equals_pointwise_for_homogeneous_deformation():
    # J is then the same at every point, so J̄ = J and the two formulations coincide
    m = build_mesh(
        cross(L),
        (LayerSpec("kirigami_bottom", 1.6e-3, True), LayerSpec("substrate", 1.1e-3, False)),
        L / 5,
        element="tet",
    )
    d = Discretisation(m)
    G = np.array([[1.05, 0.02, 0.0], [0.01, 0.97, 0.03], [0.0, -0.02, 0.9]])
    u = ((G - np.eye(3)) @ d.nodes).T.ravel()
    e = [
        HyperelasticLayers(d, {0: KIR, 1: SUB}, 1, thinning=True, lam=1.3, volumetric=v).energy(u)
        for v in VOLUMETRIC
    ]
    assert e[0] == pytest.approx(e[1], rel=1e-13)
    # a bulk-only law: the energy is exactly V K/2 (J - 1)² summed over the (natural) volumes
    bulk = MooneyRivlin(0.0, 0.0, 1e5)
    hyper = HyperelasticLayers(d, {0: bulk, 1: bulk}, 1, thinning=True, lam=1.3)
    J = np.linalg.det(G)
    V0 = d.dx[m.layer == 0].sum()
    V1 = d.dx[m.layer == 1].sum()
    J1 = np.linalg.det(G @ np.diag([1.3, 1.3, 1.0]))
    expected = 0.5e5 * ((J - 1) ** 2 * V0 + (J1 - 1) ** 2 * V1 / 1.69)
    assert hyper.energy(u) == pytest.approx(expected, rel=1e-12)


def test_volumetric_option_is_checked():
    m = build_mesh(full_cover(L), (LayerSpec("substrate", 1.1e-3, False),), L / 2)
    with pytest.raises(ValueError, match="volumetric"):
        HyperelasticLayers(Discretisation(m), {0: SUB}, 0, thinning=False, volumetric="reduced")


def _bilayer_plate_curvature(lam):
    """FE curvature of a fully covered square bilayer plate under a small pre-stretch, fitted to
    the mid-surface's deflection w = κ r²/2 away from the free edges, and Timoshenko's."""
    import kiricalc as k
    from kiricalc.fe import Scene

    sub, kg = k.preset("substrate-fe"), k.preset("kg-fe")
    L = 0.02
    d = k.Design(sub, kg, L=L, lam=lam, n=1.0, stack="bilayer", thinning=False)
    res = Scene.from_design(d, pattern="full", lams=(lam,), mesh_size=1 / 3).run()
    X, u = res._disc.nodes, res.states[lam].reshape(-1, 3)
    r2 = X[0] ** 2 + X[1] ** 2
    inner = (np.abs(X[2] - res._disc.lmesh.substrate_mid) < 1e-12) & (r2 < (0.3 * L) ** 2)
    A = np.c_[np.ones(inner.sum()), 0.5 * r2[inner]]
    kappa = np.linalg.lstsq(A, u[inner, 2], rcond=None)[0][1]
    # Timoshenko's bimetal strip (with equal Poisson ratios the biaxial moduli keep E's ratio):
    # the substrate's natural size is 1/λ of the mesh's, an in-plane eigenstrain 1 − 1/λ
    nu = res.scene.poisson
    E1, E2 = (4 * (float(m.C1) + float(m.C2)) * (1 + nu) for m in (sub, kg))
    m, n = float(sub.thickness) / float(kg.thickness), E1 / E2
    h = float(sub.thickness) + float(kg.thickness)
    timoshenko = (
        6
        * (1 - 1 / lam)
        * (1 + m) ** 2
        / (h * (3 * (1 + m) ** 2 + (1 + m * n) * (m**2 + 1 / (m * n))))
    )
    return kappa, timoshenko


def test_bilayer_plate_bends_as_classical_laminate_theory_says():
    # a non-homogeneous state against an independent closed form: the FE's curvature differs
    # from Timoshenko's by a part that vanishes with the mismatch (geometric and material
    # nonlinearity, O(ε)) plus a small constant one (the plate's finite thickness, the fit)
    errors = []
    for lam in (1.001, 1.004):
        kappa, ref = _bilayer_plate_curvature(lam)
        errors.append(kappa / ref - 1)
    assert all(abs(e) < 2e-3 for e in errors)
    assert abs(errors[0]) < abs(errors[1])
    eps = np.array([1 - 1 / 1.001, 1 - 1 / 1.004])
    at_zero = errors[0] - eps[0] * (errors[1] - errors[0]) / (eps[1] - eps[0])
    assert abs(at_zero) < 5e-4


def test_probes_agree_with_scikit_fems_own_search():
    # kiricalc's hexahedron search against scikit-fem's general one, at points placed at random
    # reference coordinates in random cells of the cross's laminate (some on cell faces)
    import kiricalc as k
    from kiricalc.fe.build import stack_layers as _layers

    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6, n=0.263)
    m = build_mesh(cross(0.04), _layers(d), 0.008, 0.0033)
    disc = Discretisation(m)
    rng = np.random.default_rng(3)
    cells = rng.integers(0, m.cells.shape[1], 60)
    ref = rng.uniform(0, 1, (3, 60))
    ref[0, :10] = 1.0  # on a face shared with a neighbour
    P = np.stack(
        [
            disc.basis.mapping.F(ref[:, [i]], tind=np.array([c]))[:, 0, 0]
            for i, c in enumerate(cells)
        ],
        axis=1,
    )
    ours, theirs = disc.probes(P), disc.basis.probes(P)
    f = rng.standard_normal(disc.n_nodes)
    np.testing.assert_allclose(ours @ f, theirs @ f, atol=1e-12 * np.abs(f).max())
    np.testing.assert_allclose(ours @ disc.nodes.T, P.T, atol=1e-12)  # it reproduces x itself
    with pytest.raises(ValueError, match="argument 'points'.*no cell"):
        disc.probes(np.array([[1.0], [1.0], [1.0]]))


def _sector_problem(petals):
    """A trilayer lotus of ``petals`` petals between its mirror lines at 0 and π/petals."""
    from kiricalc import patterns
    from kiricalc.fe.geometry import from_outlines

    pattern = from_outlines(patterns.lotus(R=L / 2, petals=petals, arc_points=4))
    layers = (
        LayerSpec("kirigami_bottom", 1.6e-3, True),
        LayerSpec("substrate", 1.1e-3, False),
        LayerSpec("kirigami_top", 1.6e-3, True),
    )
    m = build_mesh(pattern, layers, L / 5, element="tet")
    d = Discretisation(m)
    hyper = HyperelasticLayers(d, {0: KIR, 1: SUB, 2: KIR}, 1, thinning=True, lam=1.3)
    free, weights = _constraints(d, m, pattern.model, pattern.angle)
    problem = Problem(
        d, [hyper], free, force_scale=1.0, length_scale=L, weights=weights, solver="superlu"
    )
    return pattern, d, problem


def test_a_sector_s_far_plane_is_a_weighted_tie_and_its_tangent_is_t_transpose_k_t():
    pattern, d, problem = _sector_problem(3)
    alpha = np.pi / 3
    assert pattern.model == "sector" and pattern.copies == 6 and pattern.angle == alpha
    X = d.nodes
    far = (np.abs(-np.sin(alpha) * X[0] + np.cos(alpha) * X[1]) < 1e-9 * L) & (
        np.hypot(X[0], X[1]) > 1e-9 * L
    )
    assert far.sum() > 4
    rng = np.random.default_rng(3)
    q = 1e-3 * L * rng.standard_normal(problem.unknowns)
    u = problem.expand(q).reshape(-1, 3)
    # on the far plane the displacement lies in it: along (cos α, sin α) and z
    assert np.abs(-np.sin(alpha) * u[far, 0] + np.cos(alpha) * u[far, 1]).max() <= 1e-18
    assert np.all(np.abs(u[far, 0]) > 0)
    assert np.array_equal(problem.restrict(u.ravel()), q) or np.allclose(
        problem.restrict(u.ravel()), q, rtol=1e-14, atol=0
    )
    # an in-plane stretch with the sector's symmetry is in the range of T, exactly
    affine = np.vstack([0.01 * X[0], 0.01 * X[1], 0.0 * X[2]]).T.ravel()
    assert np.allclose(problem.expand(problem.restrict(affine)), affine, rtol=0, atol=1e-18)
    # the reduced residual and tangent are Tᵀ R and Tᵀ K T of the unconstrained assembly
    everything = Problem(d, problem.terms, np.ones(d.ndof, dtype=bool), force_scale=1.0,
                         length_scale=L)  # fmt: skip
    R_full, K_full = everything.residual_tangent(u.ravel())
    problem.disc.set_dofs(problem.index, problem.weights)
    R, K = problem.residual_tangent(u.ravel())
    T = problem.reduction
    assert np.allclose(R, T.T @ R_full, rtol=0, atol=1e-12 * np.abs(R_full).max())
    ref = (T.T @ K_full @ T).toarray()
    assert np.abs(K.toarray() - ref).max() <= 1e-12 * np.abs(ref).max()


def test_scaling_a_tie_s_unknown_changes_nothing_but_the_unknowns():
    # the lotus of 4 petals ties u_x = u_y on its far plane (45°, no weights); the same
    # constraint with the tie's unknown scaled by 0.7 goes through the weighted assembly and
    # must reach the same state, to solver precision
    pattern, d, plain = _sector_problem(4)
    assert plain.weights is None
    weights = np.ones(d.ndof)
    tied = np.flatnonzero(np.bincount(plain.index[plain.index >= 0]) == 2)
    on_tie = np.isin(plain.index, tied)
    weights[on_tie] = 0.7
    scaled = Problem(d, plain.terms, plain.index, force_scale=1.0, length_scale=L,
                     weights=weights, solver="superlu")  # fmt: skip
    assert scaled.weights is not None and on_tie.sum() > 8
    hyper = plain.terms[0]
    states = []
    for problem in (plain, scaled):
        problem.disc.set_dofs(problem.index, problem.weights)
        hyper.lam = 1.0

        def set_lam(lam):
            hyper.lam = lam

        u, path = continuation(problem, set_lam, [1.3])
        states.append((u, problem.energy(u), path[-1].residual))
    (u1, e1, r1), (u2, e2, r2) = states
    assert r1 < 1e-6 and r2 < 1e-6
    assert np.abs(u1 - u2).max() <= 1e-9 * L
    assert e2 == pytest.approx(e1, rel=1e-10)


def test_the_batched_gradient_and_stress_integral_are_the_index_sums_they_stand_for():
    m, d, hyper, _ = _bare_substrate(False, "point")
    rng = np.random.default_rng(4)
    u = _large_smooth_deformation(d, rng)
    elements = np.array([3, 0, 7, 2])  # not a run: the gathers, not the views
    U = u.reshape(-1, 3)[d.edofs[:, elements]]  # (nb, E, 3)
    grad = np.einsum("aei,aJeq->iJeq", U, d.dphi[:, :, elements])
    assert np.abs(d.gradient(u, elements) - grad).max() <= 1e-13 * np.abs(grad).max()
    P = rng.standard_normal((3, 3, len(elements), d.dx.shape[1]))
    ref = np.einsum("iJeq,aJeq,eq->eai", P, d.dphi[:, :, elements], d.dx[elements])
    assert np.abs(d.integrate_stress(P, elements) - ref).max() <= 1e-13 * np.abs(ref).max()
    # and a run of elements (a view) gives the same as its indices
    run = np.arange(2, 6)
    assert np.array_equal(d.gradient(u, run), d.gradient(u, list(run)))


def test_the_tangent_does_not_depend_on_the_assembly_s_thread_count(monkeypatch):
    m, d, hyper, _ = _bare_substrate(True, "point")
    hyper.lam = 1.6
    u = _large_smooth_deformation(d, np.random.default_rng(5))
    monkeypatch.setenv("KIRICALC_THREADS", "1")
    R1, K1 = hyper.tangent(u)
    monkeypatch.setenv("KIRICALC_THREADS", "2")
    R2, K2 = hyper.tangent(u)
    assert np.array_equal(R1, R2) and np.array_equal(K1, K2)
    # the tangent's residual is the residual's
    assert np.abs(R1 - hyper.residual(u)).max() <= 1e-12 * np.abs(R1).max()
