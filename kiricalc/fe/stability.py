"""The buckling threshold of a symmetric stack, and the switch onto its buckled branch.

A trilayer is mirror-symmetric about the substrate's mid-plane, so its flat, in-plane
contracted state is an equilibrium at every pre-stretch λ. It stays a minimum while the
reduced tangent K(λ) on that flat branch is positive definite; the sheet buckles where the
smallest eigenvalue μ(λ) of K crosses zero, at the critical pre-stretch λ_c, by a
(supercritical) pitchfork bifurcation:

- :func:`find_threshold` follows the flat branch with the path-following engine
  (:mod:`kiricalc.fe.solve.engine`): natural steps in τ = 1 − 1/λ, in which the flat states
  are nearly linear, each predicted to second order from the branch's curvature and made
  mirror-symmetric. Its test function is μ: shift-invert Lanczos on the factor of K
  (``scipy.sparse.linalg.eigsh``) refined by its Rayleigh quotient, with dμ/dλ =
  φᵀ(dK/dλ)φ/φᵀφ from first-order perturbation theory (residuals only). μ is nearly linear
  in λ, so its Newton root guides the steps: from λ = 1 a step or two lands within 1e-3 of
  λ_c, and the engine locates the root by Newton steps on μ, or by the inertia where μ
  watches another mode. The eigenvector there is the critical mode φ: odd about the
  mid-plane, normalised to a largest vertical displacement of 1 and signed so that the arm's
  end rises (the "positive" state).
- :func:`branch_guess` is the first state on the buckled branch from the pitchfork's
  asymptotics: near λ_c the energy along u_c + aφ + a²ψ (ψ the second-order in-plane
  correction, K ψ = −½ ∂²R[φ, φ]) is ½ μ(λ) a² + d₄ a⁴/24, so a² = −6 μ(λ)/d₄ grows linearly
  in λ − λ_c, and the height with √(λ − λ_c).
- :func:`follow_branch` goes on from there along the buckled branch with the path-following
  engine, in s = √(λ − λ_c).

A bilayer, or any scene without that symmetry, bends at once: it has no bifurcation and no
threshold (:mod:`kiricalc.fe.driver` takes the imperfection path for it).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .solve import (
    FESolveError,
    NewtonFailure,
    Problem,
    Step,
    newton,
)
from .terms import PairedTerm

__all__ = [
    "FlatPoint",
    "Threshold",
    "find_threshold",
    "smallest_eigenpair",
    "branch_guess",
    "even_part",
    "mirror_map",
    "follow_branch",
]


#: Newton's iterations for a flat state between targets: a step that needs more is halved.
#: A long correction can land past a fold of the flat branch itself (on the lotus with one
#: substrate layer a mirror-symmetric crease snaps at the petals' tips near λ 1.62), on
#: whichever side the step happened to reach: short steps follow the branch to its fold, where
#: the engine's jump takes it on, the same way whatever targets were asked
FLAT_ITER = 12


@dataclass
class FlatPoint:
    """A converged state of the flat branch."""

    lam: float
    eigenvalue: float  # smallest eigenvalue of the reduced tangent [N/m per unit mode]
    negative: int | None  # negative eigenvalues of the tangent (None: unknown)
    iterations: int
    slope: float = float("nan")  # dμ/dλ there [N/m per unit mode]


@dataclass
class Threshold:
    """The critical pre-stretch of a symmetric stack and what comes with it.

    Attributes
    ----------
    lam_c : the critical pre-stretch, or None when the flat branch stays stable to ``lam_max``
    lam_max : how far the flat branch was followed
    points : the flat branch's states (λ, μ, inertia, iterations), in the order solved
    steps : the same as path :class:`~kiricalc.fe.solve.Step` s
    slope : dμ/dλ at λ_c (negative: the flat state loses stability)
    state, mode : the flat state at λ_c and the critical mode φ (dof vectors)
    du_dlam : the flat branch's tangent du/dλ at λ_c
    psi, quartic, mode_norm2 : the pitchfork's second-order state ψ, its quartic coefficient d₄
        [J/m⁴] and |φ|² in the unknowns (:func:`branch_guess`)
    seconds, factorizations : what the search cost
    snaps : the pre-stretches where the flat branch itself snapped (the engine's jump past a
        fold of the mirror-symmetric flat state: a crease closing where bare substrate leaves
        the kirigami, say); λ_c is then that of the branch past the last one
    """

    lam_c: float | None
    lam_max: float
    points: list
    steps: list = field(default_factory=list)
    slope: float | None = None
    state: np.ndarray | None = field(default=None, repr=False)
    mode: np.ndarray | None = field(default=None, repr=False)
    du_dlam: np.ndarray | None = field(default=None, repr=False)
    psi: np.ndarray | None = field(default=None, repr=False)
    quartic: float | None = None
    mode_norm2: float | None = None
    seconds: float = 0.0
    factorizations: int = 0
    snaps: list = field(default_factory=list)


def smallest_eigenpair(problem: Problem, u, v0=None):
    """The eigenvalue of the reduced tangent at ``u`` nearest zero, and its eigenvector (dofs).

    Shift-invert Lanczos about 0 on the last factor of the tangent (no new factorisation),
    started from ``v0`` (a dof vector: the last state's mode) when given, then the Rayleigh
    quotient φᵀKφ/φᵀφ at ``u`` itself with Kφ from a central difference of the residual: the
    factor is that of the Newton iterate before ``u``, and the quotient's error is second
    order in the eigenvector's.
    """
    from scipy.sparse.linalg import LinearOperator, eigsh

    n = problem.unknowns
    solve = problem.linear.solve_with_last_factor
    op = LinearOperator((n, n), matvec=lambda x: solve(np.ravel(x)), dtype=float)
    start = np.ones(n) if v0 is None else problem.restrict(v0)
    # μ comes from the Rayleigh quotient below, whose error is second order in the vector's:
    # a loose tolerance and a short basis (k + 3) suffice
    _, vecs = eigsh(op, k=1, sigma=0.0, OPinv=op, which="LM", tol=1e-6, v0=start, ncv=4)
    phi = problem.expand(vecs[:, 0])
    return _rayleigh(problem, u, phi), phi


def unstable_modes(problem: Problem, u, count: int):
    """The ``count`` most negative eigenvalues of the reduced tangent at ``u`` and their
    eigenvectors (dofs), most negative first; fewer when it has fewer negative eigenvalues.

    The factorisation's inertia counts them. A shift −c below all of them (c doubled from a
    hundredth of the tangent's mean diagonal until K + cI has no negative pivot) makes them the
    eigenvalues nearest −c, which shift-invert Lanczos about −c finds first.
    """
    from scipy.sparse import identity
    from scipy.sparse.linalg import eigsh

    _, K = problem.residual_tangent(u)
    negative = problem.linear.negative_pivots(K) or 0
    problem.factored_state = None  # the factors below are of shifted matrices
    k = min(int(count), negative)
    if k == 0:
        return np.zeros(0), []
    eye = identity(K.shape[0], format="csc")
    c = 1e-2 * float(np.mean(np.abs(K.diagonal())))
    while problem.linear.negative_pivots(K + c * eye) != 0:
        c *= 2.0
    # a fixed start vector: the same modes on every run (ARPACK's own start is random)
    start = np.random.default_rng(0).standard_normal(K.shape[0])
    vals, vecs = eigsh(K.tocsc(), k=k, sigma=-c, which="LM", tol=1e-10, v0=start)
    order = np.argsort(vals)
    return vals[order], [problem.expand(vecs[:, i]) for i in order]


def find_threshold(
    problem: Problem,
    set_lam,
    *,
    orient,
    amplitude: float,
    mirror=None,
    lam_max: float = 3.0,
    tol: float = 1e-4,
    first_step: float = 0.25,
    max_step: float = 0.4,
    rtol: float = 1e-8,
    path_rtol: float = 1e-6,
    stops=(),
    on_stop=None,
    progress=None,
) -> Threshold:
    """Follow the flat branch from λ = 1 and locate the critical pre-stretch λ_c.

    Parameters
    ----------
    problem : the symmetric scene's Problem (no imperfection load)
    set_lam : callable(lam) that puts λ into the problem's terms
    orient : callable(mode) -> float, positive when the dof vector ``mode`` raises the arm's end
    amplitude : a length [m] at which the pitchfork's quartic term is measured (a fraction of
        the stack's thickness)
    mirror : the stack's mid-plane mirror (:func:`mirror_map`), optional. The flat states are
        mirror-symmetric; with it each is made exactly so, which removes the odd part that
        round-off excites just past λ_c, where the flat state is a saddle and Newton's steps
        amplify it along the critical mode
    lam_max : the flat branch is followed at most this far
    tol : λ_c to within this [-]
    first_step, max_step : the first and the longest step in λ along the flat branch
    rtol, path_rtol : Newton's relative tolerance at the stops and at the other flat states
    stops : pre-stretches at which ``on_stop(lam, u, steps)`` is called with the flat state,
        if they lie below λ_c (targets of a check that do not buckle)
    progress : optional callable(lam) after each converged flat state

    Returns
    -------
    Threshold

    Raises
    ------
    FESolveError
        when a flat state does not converge (with the last converged one).
    """
    t0 = time.perf_counter()
    # a contact between the fold's surfaces cannot close on a flat, mirror-symmetric state: its
    # term (whose pairing search costs more than the rest of a residual) rests on this branch,
    # and the state at λ_c is checked against it
    paired = [t for t in problem.terms if isinstance(t, PairedTerm)]
    problem.terms = [t for t in problem.terms if t not in paired]
    try:
        th = _follow_flat_branch(
            problem,
            set_lam,
            orient=orient,
            amplitude=amplitude,
            mirror=mirror,
            lam_max=lam_max,
            tol=tol,
            first_step=first_step,
            max_step=max_step,
            rtol=rtol,
            path_rtol=path_rtol,
            stops=stops,
            on_stop=on_stop,
            progress=progress,
        )
    finally:
        problem.terms = problem.terms + paired
    for t in paired:
        t.thaw()
        if th.state is not None and t.energy(th.state) > 0:
            raise FESolveError(
                f"the flat state at lam_c = {th.lam_c:.6g} is in contact ({t.name}): "
                "the flat branch is not contact-free",
                th.lam_c,
                1.0,
                th.state,
                th.steps,
            )
    th.seconds = time.perf_counter() - t0
    return th


def _rayleigh(problem: Problem, u, phi) -> float:
    """φᵀK(u)φ/φᵀφ in the unknowns, Kφ from a central difference of the residual.

    The difference's error, h²/6 ∂⁴E[φ, φ, φ, φ]/φᵀφ, is large against a μ near zero: at a
    mode amplitude of 1e-4 L it moved λ_c by 3e-5. At 1e-6 L it is below 1e-10 of the flat
    branch's first eigenvalue, well above round-off.
    """
    q = problem.restrict(phi)
    h = 1e-6 * problem.length_scale / max(np.abs(phi).max(), 1e-300)
    Kq = (problem.residual(u + h * phi) - problem.residual(u - h * phi)) / (2 * h)
    return float(q @ Kq / (q @ q))


def eigenvalue_slope(problem: Problem, set_lam, u, lam, phi, tangent, step: float = 1e-3) -> float:
    """dμ/dλ on the flat branch at the converged (u, λ) with mode φ and tangent du/dλ.

    By first-order perturbation theory dμ/dλ = φᵀ(dK/dλ)φ/φᵀφ with φ held fixed, dK/dλ the
    change of the tangent along the branch: a central difference of the Rayleigh quotient
    at u ± δ du/dλ, λ ± δ (the predicted states' second-order error cancels in it). Residuals
    only, no factorisation.
    """
    d = step * lam
    set_lam(lam + d)
    up = _rayleigh(problem, u + d * tangent, phi)
    set_lam(lam - d)
    down = _rayleigh(problem, u - d * tangent, phi)
    set_lam(lam)
    return (up - down) / (2 * d)


def mirror_image(mirror, u):
    """M u, the dof vector ``u`` mirrored about the substrate's mid-plane (``mirror`` from
    :func:`mirror_map`)."""
    source, sign = mirror
    return sign * u[source]


def even_part(mirror, u):
    """The mirror-symmetric part ½(u + M u) of a dof vector (u itself without a mirror)."""
    if mirror is None:
        return u
    return 0.5 * (u + mirror_image(mirror, u))


def _follow_flat_branch(
    problem,
    set_lam,
    *,
    orient,
    amplitude,
    mirror,
    lam_max,
    tol,
    first_step,
    max_step,
    rtol,
    path_rtol,
    stops,
    on_stop,
    progress,
) -> Threshold:
    """find_threshold's work on the problem without its pairing terms: the path-following
    engine's natural steps in λ along the flat branch, predicted to second order from the
    branch's own curvature, each state made mirror-symmetric (the system's projection), its
    test function the smallest eigenvalue μ of the tangent with dμ/dλ; the path ends at the
    first bifurcation, located on μ (or by the inertia, where μ watches another mode)."""
    from .solve.adapter import ProblemSystem
    from .solve.engine import PathFailure, PathOptions, follow
    from .solve.strategies import ProblemNewton

    t0 = time.perf_counter()
    f0 = problem.linear.factorizations
    symmetrize = None if mirror is None else (lambda v: even_part(mirror, v))

    # the path's parameter is τ = 1 − 1/λ, in which the flat states (the laminate contracting
    # toward the substrate's natural size 1/λ) are nearly linear
    def lam_of(tau):
        return 1.0 / (1.0 - tau)

    def tau_of(lam_):
        return 1.0 - 1.0 / lam_

    system = ProblemSystem(problem, lambda tau: set_lam(lam_of(tau)), rtol=rtol,
                           symmetrize=symmetrize)  # fmt: skip
    last_mode: list = [None]

    def test(q, tau, tangent):
        # μ from the factor the state's analysis left (its own, or its last iterate's), its
        # eigenvector started from the last state's; dμ/dτ = λ² dμ/dλ from residuals along
        # the tangent
        u, lam_ = problem.expand(q), lam_of(tau)
        mu, phi = smallest_eigenpair(problem, u, v0=last_mode[0])
        tx, tp = tangent
        du_dlam = problem.expand(tx / tp) / lam_**2
        slope = eigenvalue_slope(problem, set_lam, u, lam_, phi, du_dlam)
        slopes[float(tau)] = slope
        system.set_parameter(tau)
        last_mode[0] = phi
        # μ is nearly linear in λ, not in τ: the slope returned is the secant in τ to the root
        # of μ's tangent in λ, where that lies past λ = 1 (the engine's Newton root in τ is
        # then the Newton root in λ)
        root = lam_ - mu / slope if slope != 0 else np.inf
        if np.isfinite(root) and root > 1.0 and root != lam_:
            return mu, -mu / (tau_of(root) - tau), problem.restrict(phi)
        return mu, slope * lam_**2, problem.restrict(phi)

    system.test = test
    slopes: dict = {}  # τ -> dμ/dλ there (the test's own slope is a secant in τ)
    # the steps and λ_c's tolerance in τ (dτ = dλ/λ²: the tolerance holds up to lam_max)
    options = PathOptions(
        method="natural", predictor="curvature", step=tau_of(1.0 + first_step),
        max_step=tau_of(1.0 + max_step), min_step=1e-3 * tau_of(1.0 + first_step),
        events=True, event_tol=tol / lam_max**2, root_window=25.0 * lam_max**2, reuse=1e-2,
        max_iter=25, jump_step=2e-3,
    )  # fmt: skip
    steps: list[Step] = []
    stop_at = {tau_of(float(x)): float(x) for x in stops if x > 1.0}  # τ -> the asked λ
    reached: list = []  # the targets the path stepped onto, reported once λ_c is known

    def on_state(state):
        lam_ = lam_of(float(state.p))
        residual = float("nan") if state.residual is None else float(state.residual)
        kind = "flat branch snap" if state.kind == "jump" else "flat branch"
        steps.append(Step(lam_, state.iterations, residual, state.energy, kind))
        if state.kind == "target":
            stop = stop_at[float(state.p)]  # the engine lands on a target exactly
            if state.negative == 0 and on_stop is not None:
                # a minimum lies below λ_c: measured now, while the factor is its own
                on_stop(stop, problem.expand(state.x), steps)
                system.set_parameter(float(state.p))
            else:
                reached.append((stop, state, len(steps)))
        if progress is not None and state.kind != "start":
            progress(lam_)

    try:
        path = follow(system, np.zeros(problem.unknowns), 0.0, p_end=tau_of(lam_max),
                      targets=sorted(stop_at), options=options,
                      strategy=ProblemNewton(max_iter=FLAT_ITER, rtol=path_rtol),
                      target_strategy=ProblemNewton(max_iter=25, rtol=rtol),
                      until="bifurcation", on_state=on_state,
                      jump=ProblemNewton(max_iter=80, patience=80, rtol=rtol,
                                         damped=True))  # fmt: skip
    except PathFailure as err:
        set_lam(lam_of(float(err.last.p)))
        raise FESolveError(f"flat branch: {err.reason}", lam_of(float(err.p_failed)),
                           lam_of(float(err.last.p)), problem.expand(err.last.x),
                           steps) from None  # fmt: skip
    solved = path.states + [e.state for e in path.events
                            if not any(e.state is q for q in path.states)]  # fmt: skip
    points = sorted(
        (FlatPoint(lam_of(float(q.p)), float(q.test[0]), q.negative, q.iterations,
                   slopes.get(float(q.p), float("nan")))
         for q in solved if q.test is not None),
        key=lambda q: q.lam,
    )  # fmt: skip
    snaps = [lam_of(float(e.state.p)) for e in path.events if e.kind == "jump"]

    def report(lam_c_):
        # a target the path reached before it found λ_c may lie past it: a saddle of the flat
        # branch, which the buckled branch reports instead. Reported last: a measure factors
        # its state's tangent, and the pitchfork's ψ needs the factor next to λ_c
        for stop, state, n in reached:
            if stop < lam_c_ and on_stop is not None:
                on_stop(stop, problem.expand(state.x), steps[:n])
        set_lam(lam_of(float(path.last.p)))

    for lam_ in snaps:
        warnings.warn(
            f"the flat branch snapped at lambda = {lam_:.4f}: a mirror-symmetric fold of the "
            "flat state (a crease closing where bare substrate leaves the kirigami, say) that "
            "a coarse mesh may not resolve; lambda_c is the branch's past it",
            UserWarning,
            stacklevel=3,
        )
    bifurcations = [e for e in path.events if e.kind == "bifurcation"]
    if not bifurcations:
        report(np.inf)
        return Threshold(None, lam_max, points, steps, seconds=time.perf_counter() - t0,
                         factorizations=problem.linear.factorizations - f0,
                         snaps=snaps)  # fmt: skip
    event = bifurcations[0]
    tau_c, near = float(event.p), event.state
    lam_c = lam_of(tau_c)
    slope_c = slopes.get(float(near.p))
    phi = problem.expand(event.mode if event.mode is not None else near.mode)
    phi = phi / np.abs(phi).max()
    if orient(phi) < 0:
        phi = -phi
    if event.mode is not None and near.mode is not None and event.mode is not near.mode:
        # the critical mode is not the eigenvector the test function followed (only the
        # inertia saw the crossing): its own slope, for the switch's amplitude
        lam_near = lam_of(float(near.p))
        tx_, tp_ = near.tangent
        slope_c = eigenvalue_slope(problem, set_lam, problem.expand(near.x), lam_near, phi,
                                   problem.expand(tx_ / tp_) / lam_near**2)  # fmt: skip
    # to second order in τ from the state nearest λ_c: μ is sensitive to the state (an error
    # of 1e-6 of the thickness in it shifts μ by as much as 1e-4 of λ does)
    tx, tp = near.tangent
    h = tau_c - float(near.p)
    q_c = near.x + h * tx / tp
    if near.curvature is not None:
        q_c = q_c + 0.5 * h * h * near.curvature
    u_c = problem.expand(q_c)
    if mirror is not None:
        u_c = even_part(mirror, u_c)
    set_lam(lam_c)
    psi, quartic = _second_order(problem, u_c, phi, amplitude, mirror)
    report(lam_c)
    q_phi = problem.restrict(phi)
    return Threshold(
        lam_c,
        lam_max,
        points,
        steps,
        slope=slope_c,
        state=u_c,
        mode=phi,
        du_dlam=problem.expand(tx / tp) * (1.0 - tau_c) ** 2,
        psi=psi,
        quartic=quartic,
        mode_norm2=float(q_phi @ q_phi),
        seconds=time.perf_counter() - t0,
        factorizations=problem.linear.factorizations - f0,
        snaps=snaps,
    )


def _second_order(problem: Problem, u_c, phi, scale, mirror=None):
    """ψ and d₄ of the pitchfork at the flat state u_c with critical mode φ (module text).

    K ψ + νφ = −½ ∂²R[φ, φ], φᵀψ = 0 with the last factor (that of the flat branch next to
    λ_c, nearly singular along φ: the border keeps ψ free of that direction); ψ is even
    (made exactly so with the ``mirror``). Along u_c + aφ + a²ψ, dE/da = μ|φ|² a + d₄ a³/6
    (+ O(a⁵)): d₄ from dE/da at a = ``scale`` and at half of it, which cancels the quadratic
    term of a u_c that is not exactly at λ_c.
    """
    h = 0.1 * scale
    r2 = (
        problem.residual(u_c + h * phi)
        + problem.residual(u_c - h * phi)
        - 2 * problem.residual(u_c)
    ) / h**2
    # the bordered system [K φ; φᵀ 0][ψ; ν] = [−½ ∂²R[φ, φ]; 0] by block elimination: the
    # factor's own near-null vector (close to φ, not equal to it) cancels between its two solves
    q_phi = problem.restrict(phi)
    x_b = problem.linear.solve_with_last_factor(-0.5 * r2)
    x_phi = problem.linear.solve_with_last_factor(q_phi)
    psi = even_part(mirror, problem.expand(x_b - (q_phi @ x_b) / (q_phi @ x_phi) * x_phi))

    def slope_over_a(a):
        return (
            float(
                problem.restrict(phi + 2 * a * psi) @ problem.residual(u_c + a * phi + a**2 * psi)
            )
            / a
        )

    a1, a2 = 0.5 * scale, scale
    return psi, 6.0 * (slope_over_a(a2) - slope_over_a(a1)) / (a2**2 - a1**2)


def branch_guess(th: Threshold, lam: float):
    """The pitchfork's state at ``lam`` > λ_c: u_c + (λ − λ_c) du/dλ + aφ + a²ψ, and a [m].

    The energy along the curve is ½ μ(λ)|φ|² a² + d₄ a⁴/24 with μ(λ) = μ'(λ_c)(λ − λ_c) (μ a
    Rayleigh quotient, |φ|² the mode's squared norm in the unknowns), least at
    a² = −6 μ(λ)|φ|²/d₄.
    """
    mu = th.slope * (lam - th.lam_c) * th.mode_norm2
    a = float(np.sqrt(-6.0 * mu / th.quartic)) if th.quartic > 0 and mu < 0 else 0.0
    guess = th.state + (lam - th.lam_c) * th.du_dlam + a * th.mode + a**2 * th.psi
    return guess, a


def mirror_map(nodes, z_mid, length):
    """The mid-plane mirror M of dof vectors: (M u)(x, y, z) = S u(x, y, 2 z_mid − z), with
    S = diag(1, 1, −1).

    Returned as (source, sign) with (M u)[d] = sign[d] u[source[d]], or None when some node has
    no mirror image within 1e-9 ``length`` (a stack that is not mirror-symmetric).
    """
    X = np.asarray(nodes, dtype=float)
    Y = X * np.array([[1.0], [1.0], [-1.0]]) + np.array([[0.0], [0.0], [2.0 * z_mid]])
    # nodes and their images matched by sorting both on coordinates rounded to 1e-7 length
    q = 1e-7 * length
    keys_x, keys_y = np.round(X / q).astype(np.int64), np.round(Y / q).astype(np.int64)
    order_x, order_y = np.lexsort(keys_x[::-1]), np.lexsort(keys_y[::-1])
    image = np.empty(X.shape[1], dtype=np.int64)
    image[order_y] = order_x
    if not np.all(np.linalg.norm(X[:, image] - Y, axis=0) <= 1e-9 * length):
        return None
    source = (3 * image[:, None] + np.arange(3)[None, :]).ravel()
    sign = np.tile([1.0, 1.0, -1.0], len(image))
    return source, sign


def follow_branch(
    problem: Problem,
    set_lam,
    th: Threshold,
    targets,
    *,
    orient,
    on_target=None,
    progress=None,
    rtol: float = 1e-8,
    path_rtol: float = 1e-5,
    max_iter: int = 25,
    first_step: float = 0.05,
    max_ds: float = 0.25,
    min_ds: float = 2e-3,
    snap_iter: int = 80,
    mirror=None,
):
    """From λ_c along the buckled branch through the sorted ``targets`` (all > λ_c).

    The first state comes from :func:`branch_guess` at λ_c + ``first_step`` (or the first
    target, if nearer; where Newton fails from it, at a quarter and a sixteenth of that step).
    From there the path-following engine (:func:`kiricalc.fe.solve.engine.follow`) takes
    natural steps in s = √(λ − λ_c), in which a pitchfork's branch is smooth (the height grows
    like s, and like √(λ − λ_c) in λ), each predicted to second order from the branch's own
    curvature at the last state (the "curvature" predictor). The states between targets only
    carry the predictor and are solved to ``path_rtol``; the targets to ``rtol``. A step
    grows after an easy solve and halves after a failed one, between ``min_ds`` and
    ``max_ds``; where even the smallest fails the branch may fold (a flap of bare substrate
    snapping, say), and Newton with ``snap_iter`` iterations follows the snap from the last
    state (a "snap" step: the engine's jump) and the path goes on from where it lands. A
    target that converged on a saddle (its tangent's inertia) is left by a damped descent
    along its most unstable mode (:func:`_off_saddle`, a "descent from a saddle" step), and
    the path goes on from the minimum it lands in. Where the first state is the negative one
    (a mode local to a strip of bare substrate has no preferred sign at the arm's end) and
    ``mirror`` (:func:`mirror_map`) is given, the path starts from its mirror image, the
    positive one; so does a target's state that turned negative on the way.

    Returns
    -------
    u, steps : the state at the last target and the converged :class:`Step` s

    Raises
    ------
    FESolveError
        when a step in s fails below ``min_ds`` and no snap lands, or the first state is not
        buckled upward.
    """
    from dataclasses import replace

    from .solve.adapter import ProblemSystem
    from .solve.engine import PathFailure, PathOptions, follow
    from .solve.strategies import ProblemNewton

    lam_c = th.lam_c
    steps: list[Step] = []
    # the pitchfork's guess is best near λ_c: where it fails, a quarter of the step (twice).
    # Its range shrinks with λ_c − 1 (a thin stack buckles at λ_c 1.002, and a guess 0.05 past
    # it lands on whichever of its many minima round-off picks)
    first = min(first_step, 5.0 * (lam_c - 1.0))
    for attempt in range(3):
        lam1 = min(targets[0], lam_c + first / 4**attempt)
        guess, a = branch_guess(th, lam1)
        set_lam(lam1)
        try:
            u, rep = newton(
                problem,
                guess,
                rtol=rtol,
                max_iter=2 * max_iter,
                patience=2 * max_iter,
            )
            break
        except NewtonFailure as err:
            if attempt == 2:
                raise FESolveError(
                    f"first state on the buckled branch ({err})", lam1, lam_c, th.state, steps
                ) from None
    flat1 = th.state + (lam1 - lam_c) * th.du_dlam
    departure, guessed = u - flat1, guess - flat1
    if np.linalg.norm(departure) < 0.2 * np.linalg.norm(guessed):
        # Newton went back to the flat state, a saddle there. Past a supercritical pitchfork
        # the guess lies below the saddle's energy, and a descent from it cannot climb back:
        # it lands on the buckled branch (a mode local to a thin strip of bare substrate, whose
        # branch rises slowly, leaves Newton's guess that close to the flat state)
        descended = _descend(problem, guess, rtol, snap_iter)
        if descended is not None:
            u, rep = descended
            departure = u - flat1
    if mirror is not None and orient(departure) < 0:
        u = mirror_image(mirror, u)  # the positive state: the trilayer's mirror image
        departure = u - flat1
    # Newton may fall back from the guess onto the flat branch (a mode that does not lead to a
    # buckled state, e.g. one local to a sliver of bare substrate): then the state has lost
    # most of the departure the guess had, whatever the sign of what is left
    if np.linalg.norm(departure) < 0.2 * np.linalg.norm(guessed) or orient(departure) <= 0:
        fell_back = np.linalg.norm(departure) < 0.2 * np.linalg.norm(guessed)
        raise FESolveError(
            "the switch onto the buckled branch did not rise (it "
            + (
                "fell back onto the flat branch: the critical mode leads to no buckled state"
                if fell_back
                else "found the negative state"
            )
            + ")",
            lam1,
            lam_c,
            u,
            steps,
        )
    steps.append(Step(lam1, rep.iterations, rep.residual, rep.energy, "branch switch"))
    if progress is not None:
        progress(lam1)

    def lam_of(s_):
        return lam_c + s_ * s_

    def s_of(lam_):
        return float(np.sqrt(max(lam_ - lam_c, 0.0)))

    system = ProblemSystem(problem, lambda s_: set_lam(lam_of(s_)), rtol=rtol)
    # the corrector's factor serves the next state's tangent and curvature (its iterate lies
    # within 1e-3 of the state; the targets' stability is read afresh by the inertia below)
    options = PathOptions(
        method="natural", predictor="curvature", step=min(0.2, max_ds), max_step=max_ds,
        min_step=min(min_ds, 0.2, max_ds), grow=1.5, easy=5, hard=12, max_iter=max_iter,
        events=False, reuse=1e-3, jump_step=min_ds,
    )  # fmt: skip
    between = ProblemNewton(max_iter=max_iter, rtol=path_rtol)
    at_targets = ProblemNewton(max_iter=max_iter, rtol=rtol)
    snap = ProblemNewton(max_iter=snap_iter, patience=snap_iter, rtol=path_rtol)

    def on_state(state):
        if state.kind == "start" or state is start:
            return  # a stretch's first state: reported already
        lam_ = lam_of(float(state.p))
        kind = "snap" if state.kind == "jump" else "buckled branch"
        residual = float("nan") if state.residual is None else float(state.residual)
        steps.append(Step(lam_, state.iterations, residual, state.energy, kind))
        if progress is not None:
            progress(lam_)

    x, s_now, start = system.q(u), s_of(lam1), None
    for target in targets:
        s_target = s_of(target)
        if s_target > s_now:
            try:
                path = follow(system, x, s_now, p_end=s_target, options=options,
                              strategy=between, target_strategy=at_targets, jump=snap,
                              on_state=on_state, start=start)  # fmt: skip
            except PathFailure as err:
                set_lam(lam_of(float(err.last.p)))
                raise FESolveError(
                    f"buckled branch: step in sqrt(lam - lam_c) fell below {min_ds:g} "
                    f"({err.reason})",
                    lam_of(float(err.p_failed)), lam_of(float(err.last.p)),
                    system.u(err.last.x), steps,
                ) from None  # fmt: skip
            start = path.last
            if path.next_step is not None:
                options = replace(options, step=path.next_step)  # go on as the engine would
            x, s_now = start.x, float(start.p)
        set_lam(target)
        u = system.u(x)
        descended = _off_saddle(problem, u, rtol, snap_iter)
        if descended is not None:
            # Newton found an equilibrium that is no minimum (a crease of bare substrate
            # turned the wrong way, say): the sheet is where the descent from it lands
            u, rep = descended
            steps.append(
                Step(target, rep.iterations, rep.residual, rep.energy, "descent from a saddle")
            )
            x, start = system.q(u), None
        if mirror is not None and orient(u) < 0:
            # the branch went over to the negative state (the dome of a pattern whose first
            # mode is local, the lotus's rim wrinkle, need not keep that mode's sign): the
            # trilayer's positive state is its mirror image, and the path goes on from it
            u = mirror_image(mirror, u)
            x, start = system.q(u), None
        if on_target is not None:
            on_target(target, u, steps)
            set_lam(target)  # on_target may solve with its own loads; λ stays
    return u, steps


def _descend(problem: Problem, start, rtol: float, budget: int):
    """The damped Newton's descent from ``start``: (u, report), or None where it fails."""
    try:
        return newton(problem, start, rtol=rtol, max_iter=budget, patience=budget, damped=True)
    except NewtonFailure:
        return None


def _off_saddle(problem: Problem, u, rtol: float, budget: int):
    """Where the converged ``u`` is a saddle (its tangent's inertia), the minimum a damped Newton
    descends to from u pushed along the most unstable mode, either way (a push of 1e-3
    length_scale at the mode's largest displacement): (u, report), or None when ``u`` is a
    minimum or neither descent lands on one."""
    if not problem.inertia(u):
        return None
    _, modes = unstable_modes(problem, u, 1)
    if not modes:  # the inertia read off a factor next to u; at u itself it is a minimum
        return None
    v = modes[0] / np.abs(modes[0]).max()
    for sign in (1.0, -1.0):
        found = _descend(problem, u + sign * 1e-3 * problem.length_scale * v, rtol, budget)
        if found is not None and problem.inertia(found[0]) == 0:
            return found
    return None
