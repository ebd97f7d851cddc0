"""kiricalc's FE against felupe on the same system: per Newton iteration and per check.

The system: the paper's reference cross (trilayer, substrate-fe / kg-fe, L = 40 mm, thinned
substrate) on the quick level's mesh, as a quarter (its mirror planes are plain Dirichlet
conditions, which felupe's Newton takes as they are) and without contact (felupe has no
counterpart of kiricalc's edge contact). The mesh goes to felupe as 27-node hexahedra, each layer
a SolidBody whose material evaluates the same compressible Mooney-Rivlin energy on F·M(λ), the
substrate's pre-stretch map (kiricalc.fe.material; felupe's own assembly, quadrature and solver).

It prints
1. how far felupe's residual and tangent are from kiricalc's at the converged state at λ = 1.6;
2. one Newton iteration there: assembly (residual and tangent) and the linear solve, kiricalc
   (its default back end) against felupe (its default scipy spsolve, and pypardiso's spsolve);
3. the whole check at λ = 1.6: kiricalc's verify against the same path at felupe's cost per
   iteration (kiricalc's set-up plus its factorisations times felupe's assembly and solve). With
   --felupe-path it also runs felupe's newtonraphson along kiricalc's pre-stretches, each from
   the last converged state (its buckled branch from kiricalc's pitchfork guess: felupe has no
   branch switch); without kiricalc's predictors that plain path fails at the first step.

felupe is a benchmark-only dependency: pip install felupe
Run:  python benchmarks/fe_peer.py
Nothing is asserted.
"""

import sys
import time

import numpy as np


def felupe_model(built):
    """felupe's mesh, field and one SolidBody per layer for kiricalc's built scene."""
    import felupe as fem
    from skfem import ElementHex2

    disc, hyper = built.disc, built.hyper
    # felupe's reference nodes in [-1, 1]³ matched to scikit-fem's local dofs in [0, 1]³, with x
    # mirrored so that the cells keep a positive volume
    flip = np.array([-1.0, 1.0, 1.0])
    ref = ElementHex2().doflocs
    perm = [
        int(np.argmin(np.linalg.norm(2 * ref - 1 - p * flip, axis=1)))
        for p in fem.TriQuadraticHexahedron().points
    ]
    cells = disc.edofs[perm].T
    mesh = fem.Mesh(disc.nodes.T.copy(), cells, cell_type="hexahedron27")
    field = fem.FieldContainer([fem.Field(fem.RegionTriQuadraticHexahedron(mesh), dim=3)])
    bodies = []
    for li, elements, law, _, _, _ in hyper._groups():
        sub = fem.Mesh(mesh.points, mesh.cells[elements], cell_type="hexahedron27")
        f = fem.FieldContainer([fem.Field(fem.RegionTriQuadraticHexahedron(sub), dim=3)])
        f.link(field)
        bodies.append(fem.SolidBody(_material(fem, hyper, li, law), f))
    return field, bodies


def _material(fem, hyper, layer, law):
    from kiricalc.fe.model import prestretch_map

    def scaling():
        m = (
            prestretch_map(hyper.lam, hyper.thinning)
            if layer == hyper.substrate_layer
            else np.ones(3)
        )
        return m, 1.0 / np.prod(m)

    def stress(x, **kwargs):
        F, statevars = x[0], x[-1]
        m, w = scaling()
        return [law.stress(F * m[None, :, None, None]) * (w * m)[None, :, None, None], statevars]

    def elasticity(x, **kwargs):
        m, w = scaling()
        _, A = law.stress_and_tangent(x[0] * m[None, :, None, None])
        return [A * (w * np.outer(m, m))[None, :, None, :, None, None]]

    return fem.Material(stress, elasticity)


def felupe_system(field, bodies, u):
    field[0].values[:] = u.reshape(-1, 3)
    R = sum(b.assemble.vector(field=b.field) for b in bodies)
    K = sum(b.assemble.matrix(field=b.field) for b in bodies)
    return np.asarray(R.toarray() if hasattr(R, "toarray") else R).ravel(), K


def timed(f, repeat=3):
    f()
    t0 = time.perf_counter()
    for _ in range(repeat):
        out = f()
    return (time.perf_counter() - t0) / repeat, out


def main():
    import felupe as fem
    from scipy.sparse.linalg import spsolve

    import kiricalc as k
    from kiricalc.fe import verify
    from kiricalc.fe.build import build_model

    d = k.Design(
        k.preset("substrate-fe"),
        k.preset("kg-fe"),
        L=0.04,
        lam=1.6,
        n=k.cross_area_fraction(),
        thinning=True,
    )
    options = dict(
        symmetry_model="quarter", effects=frozenset({"prestretch", "thinning", "symmetry"})
    )
    t0 = time.perf_counter()
    ours = verify(d, lams=[1.6], **options)
    t_ours = time.perf_counter() - t0
    its_ours = sum(s.iterations for s in ours.path)
    u = ours.states[1.6]

    built = build_model(ours.scene)
    built.hyper.lam = 1.6
    problem = built.problem
    T = problem.reduction
    field, bodies = felupe_model(built)
    R_f, K_f = felupe_system(field, bodies, u)
    R_k, K_k = problem.residual_tangent(u)
    r_f, K_fr = T.T @ R_f, (T.T @ K_f @ T).tocsr()
    print(
        "1. agreement at the converged state, lambda = 1.6 (quarter, no contact, "
        f"{problem.unknowns} unknowns)"
    )
    print(
        f"   residual: max |felupe - kiricalc| = {np.abs(r_f - R_k).max():.3e} N "
        f"(the force scale mu t^2 is {problem.force_scale:.3e} N)"
    )
    print(
        "   tangent:  max |felupe - kiricalc| / max |K| = "
        f"{abs(K_fr - K_k).max() / abs(K_k).max():.3e}"
    )

    # 2. one iteration
    t_asm_k, _ = timed(lambda: problem.residual_tangent(u))
    t_asm_f, _ = timed(lambda: felupe_system(field, bodies, u))
    rhs = -R_k
    t_sol_k, _ = timed(lambda: problem.linear.solve(K_k, rhs))
    t_sol_f, _ = timed(lambda: spsolve(K_fr.tocsc(), rhs), repeat=1)
    try:
        import pypardiso

        # a new solver each time: pypardiso.spsolve would reuse its factor of the same matrix
        t_sol_p, _ = timed(lambda: pypardiso.PyPardisoSolver().solve(K_fr.tocsr(), rhs))
    except ImportError:
        t_sol_p = None
    print("\n2. one Newton iteration [ms]")
    print(
        f"   assembly: kiricalc {1e3 * t_asm_k:.0f}, felupe {1e3 * t_asm_f:.0f} "
        f"(ratio {t_asm_k / t_asm_f:.2f})"
    )
    print(
        f"   solve:    kiricalc ({problem.linear.name}) {1e3 * t_sol_k:.0f}, felupe spsolve "
        f"{1e3 * t_sol_f:.0f}" + ("" if t_sol_p is None else f", pypardiso {1e3 * t_sol_p:.0f}")
    )
    per_k, per_f = t_asm_k + t_sol_k, t_asm_f + t_sol_f
    print(
        f"   iteration: kiricalc {1e3 * per_k:.0f}, felupe (defaults) {1e3 * per_f:.0f} "
        f"(ratio {per_k / per_f:.2f})"
    )

    # 3. the whole check
    print("\n3. the check at lambda = 1.6")
    print(
        f"   kiricalc verify: {t_ours:.1f} s, {its_ours} Newton iterations, "
        f"{ours.factorizations} factorisations, H/L {ours.results[0].hl_mid:.4f}"
    )
    fixed = ours.seconds["setup"]
    estimate = fixed + ours.factorizations * per_f
    print(
        f"   felupe on the same path (kiricalc's set-up, then its {ours.factorizations} "
        f"factorisations at felupe's cost per iteration): {estimate:.1f} s; "
        f"ratio {t_ours / estimate:.2f} (aim: at most 0.25)"
    )
    if "--felupe-path" in sys.argv:
        felupe_path(fem, built, bodies, field, ours, problem)


def felupe_path(fem, built, bodies, field, ours, problem):
    """felupe's newtonraphson along kiricalc's pre-stretches, each from the last state (the
    buckled branch from kiricalc's pitchfork guess: felupe has no branch switch)."""
    from kiricalc.fe.stability import branch_guess

    dof0 = np.flatnonzero(problem.index < 0)
    dof1 = np.flatnonzero(problem.index >= 0)
    switch = next(i for i, s in enumerate(ours.path) if s.kind == "branch switch")
    field[0].values[:] = 0.0
    its, t0 = 0, time.perf_counter()
    for i, step in enumerate(ours.path):
        built.hyper.lam = step.lam
        if i == switch:
            field[0].values[:] = branch_guess(ours.threshold, step.lam)[0].reshape(-1, 3)
        try:
            res = fem.newtonraphson(field, items=bodies, dof1=dof1, dof0=dof0, verbose=0, tol=1e-8)
        except fem.NewtonConvergenceError as err:
            print(
                f"   felupe newtonraphson from the last state: failed at lambda = {step.lam:.4f} "
                f"after {time.perf_counter() - t0:.1f} s ({err})"
            )
            return
        its += res.iterations
    print(
        f"   felupe newtonraphson from the last state: {time.perf_counter() - t0:.1f} s, "
        f"{its} Newton iterations"
    )


if __name__ == "__main__":
    main()
