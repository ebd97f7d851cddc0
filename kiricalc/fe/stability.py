"""The buckling threshold of a symmetric stack, and the switch onto its buckled branch.

A trilayer is mirror-symmetric about the substrate's mid-plane, so its flat, in-plane
contracted state is an equilibrium at every pre-stretch λ. It stays a minimum while the
reduced tangent K(λ) on that flat branch is positive definite; the sheet buckles where the
smallest eigenvalue μ(λ) of K crosses zero, at the critical pre-stretch λ_c, by a
(supercritical) pitchfork bifurcation:

- :func:`find_threshold` follows the flat branch (Newton from a second-order predictor in
  τ = 1 − 1/λ) and locates the root of μ(λ) by Newton steps in λ: μ from shift-invert
  Lanczos on the factor of K (``scipy.sparse.linalg.eigsh``) refined by its Rayleigh
  quotient, dμ/dλ = φᵀ(dK/dλ)φ/φᵀφ from first-order perturbation theory (residuals only).
  μ is nearly linear in λ, so from λ = 1 a step or two lands within 1e-3 of λ_c and the next
  within the tolerance. The eigenvector there is the critical mode φ: odd about the
  mid-plane, normalised to a largest vertical displacement of 1 and signed so that the arm's
  end rises (the "positive" state). Where the factor's inertia shows another mode negative
  first, the search bisects the bracket instead.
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
from dataclasses import dataclass, field

import numpy as np

from .solve import (
    FESolveError,
    NewtonFailure,
    Problem,
    Step,
    newton,
    path_tangent,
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


def _flat_tangent(problem: Problem, set_lam, u, lam):
    """du/dλ on the flat branch at the converged (u, λ), from the last factor."""
    t = path_tangent(problem, set_lam, u, lam)
    if t is None:
        raise FESolveError(f"flat branch: no tangent at lam = {lam:.6g}", lam, lam, u, [])
    return t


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


def _flat_curvature(problem: Problem, set_lam, u, lam, t_tau):
    """d²u/dτ² on the flat branch at the converged (u, λ), τ = 1 − 1/λ, with t_tau = du/dτ.

    Along u(τ) the residual stays 0, so K u'' = −g''(0) with g(ε) = R(u + ε u', τ + ε), g''
    from a central second difference (g(0) = 0), solved with the last factor.
    """
    tau = 1.0 - 1.0 / lam
    e = 1e-3 * max(tau, 0.05)
    g = 0.0
    for sign in (1.0, -1.0):
        set_lam(1.0 / (1.0 - (tau + sign * e)))
        g = g + problem.residual(u + sign * e * t_tau)
    set_lam(1.0 / (1.0 - tau))
    v = problem.linear.solve_with_last_factor(-(g - 2.0 * problem.residual(u)) / e**2)
    if v is None or not np.all(np.isfinite(v)):
        return np.zeros_like(u)
    return problem.expand(v)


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


def even_part(mirror, u):
    """The mirror-symmetric part ½(u + M u) of a dof vector (u itself without a mirror)."""
    if mirror is None:
        return u
    source, sign = mirror
    return 0.5 * (u + sign * u[source])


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
    """find_threshold's work on the problem without its pairing terms."""
    t0 = time.perf_counter()
    f0 = problem.linear.factorizations
    u = np.zeros(problem.disc.ndof)
    set_lam(1.0)
    steps: list[Step] = []
    try:
        u, rep = newton(problem, u, rtol=rtol, max_iter=25)
        problem.inertia(u)  # the factor at λ = 1, for the eigen-solve
    except NewtonFailure as err:
        raise FESolveError(f"flat state at lam = 1 ({err})", 1.0, 1.0, u, steps) from None
    steps.append(Step(1.0, rep.iterations, rep.residual, rep.energy, "flat branch"))
    mu, phi = smallest_eigenpair(problem, u)
    lam, tangent = 1.0, even_part(mirror, _flat_tangent(problem, set_lam, u, 1.0))
    slope = eigenvalue_slope(problem, set_lam, u, lam, phi, tangent)
    points = [FlatPoint(1.0, mu, problem.linear.negative, rep.iterations, slope)]
    pending = sorted(s for s in stops if s > 1.0)
    below = (
        lam,
        mu,
        u,
        phi,
        tangent,
        slope,
    )  # the last flat state with μ > 0: (λ, μ, u, φ, du/dλ, dμ/dλ)
    above = None  # the last one with μ ≤ 0
    curvature = None  # d²u/dτ² at the last state, once needed
    step = first_step
    done = None  # (λ_c, the state it is extrapolated from)
    while True:
        # the next λ: Newton's step on μ(λ) from the last state (μ is nearly linear in λ)
        p = points[-1]
        root = p.lam - p.eigenvalue / p.slope if p.slope < 0 else np.inf
        if above is not None:
            lo, hi = below[0], above[0]
            if not lo < root < hi:
                root = 0.5 * (lo + hi)
            # after a failed solve, at most |step| from the last state (toward the root)
            trial = lam + float(np.clip(root - lam, -abs(step), abs(step)))
        else:
            # just past the root, so that the state solved there brackets λ_c
            trial = (
                lam + step
                if not np.isfinite(root) or root <= lam
                else min(root + 0.1 * tol, lam + step)
            )
        if pending and pending[0] < trial and (above is None):
            trial = pending[0]
        if above is None and trial > lam_max:
            if lam >= lam_max:
                break
            trial = lam_max
        # predicted in τ = 1 − 1/λ, in which the flat states (the laminate contracting toward the
        # substrate's natural size 1/λ) are nearly linear, to second order
        h = 1.0 / lam - 1.0 / trial
        t_tau = lam**2 * tangent
        if curvature is None:
            curvature = even_part(mirror, _flat_curvature(problem, set_lam, u, lam, t_tau))
        guess = u + h * t_tau + 0.5 * h * h * curvature
        set_lam(trial)
        try:
            # a state on the way guides the search only: its eigenvalue's error from the looser
            # tolerance is far below the step it takes (a target is solved to the full one)
            at_stop = bool(pending) and abs(pending[0] - trial) < 1e-12
            u_new, rep = newton(problem, guess, rtol=rtol if at_stop else path_rtol, max_iter=25)
        except NewtonFailure as err:
            if above is not None and abs(above[0] - below[0]) <= 10 * tol:
                # just past λ_c the flat state is a saddle whose unstable mode round-off
                # excites: the bracket at hand locates λ_c to within its width
                set_lam(lam)
                break
            step = 0.5 * (trial - lam)
            if abs(step) < (1e-3 if above is None else tol):
                set_lam(lam)
                raise FESolveError(f"flat branch: {err}", trial, lam, u, steps) from None
            continue
        u_new = even_part(mirror, u_new)
        mu_new, phi_new = smallest_eigenpair(problem, u_new, v0=phi)
        lam, u, phi, curvature = trial, u_new, phi_new, None
        steps.append(Step(lam, rep.iterations, rep.residual, rep.energy, "flat branch"))
        tangent = even_part(mirror, _flat_tangent(problem, set_lam, u, lam))
        slope_new = eigenvalue_slope(problem, set_lam, u, lam, phi, tangent)
        points.append(FlatPoint(lam, mu_new, problem.linear.negative, rep.iterations, slope_new))
        if progress is not None:
            progress(lam)
        # past λ_c by the inertia too: where two modes are close, the eigenvalue nearest zero
        # may be a stable mode's while the critical one has already turned negative. The factor
        # is the last Newton iterate's, so its inertia is read only where Newton factored at
        # this λ and μ is clearly away from 0 (right at λ_c a neighbouring state's may flip)
        clear = rep.iterations > 0 and abs(mu_new) > 1e-3 * points[0].eigenvalue
        negative = problem.linear.negative or 0
        crossed = mu_new <= 0 or (clear and negative > 0)
        if not clear:
            # the factor is not this state's own, or μ lies too near 0 for it to tell: the
            # point reports no inertia rather than another state's
            points[-1].negative = None
        if not crossed:
            below = (lam, mu_new, u, phi_new, tangent, slope_new)
            if pending and abs(pending[0] - lam) < 1e-12:
                if on_stop is not None:
                    on_stop(lam, u, steps)
                pending.pop(0)
            if rep.iterations <= 3:
                step = min(1.5 * step, max_step)
        else:
            above = (lam, mu_new, u, phi_new, tangent, slope_new)
        if above is not None:
            step = max_step  # a state solved: the bracket's next trial is free again
        # converged: Newton's next step on μ is within tol, at a state whose inertia (where it
        # can be read) says that this mode is the only one crossing
        lone = not clear or negative == (0 if mu_new > 0 else 1)
        if (
            slope_new < 0
            and abs(mu_new / slope_new) <= tol
            and lone
            and not (mu_new > 0 and crossed)
        ):
            done = (lam - mu_new / slope_new, below if not crossed else above)
            break
        # or a short Newton step from a state clearly below λ_c (all its eigenvalues positive)
        # whose error, from μ'' by the last two slopes, is a tenth of tol: λ_c without a state
        # past it
        if not crossed and clear and slope_new < 0 and len(points) >= 2:
            delta = -mu_new / slope_new
            p0 = points[-2]
            curvature_mu = (slope_new - p0.slope) / (lam - p0.lam)
            if (
                delta <= 25 * tol
                and abs(curvature_mu) * delta**2 / (2 * abs(slope_new)) <= 0.1 * tol
            ):
                done = (lam + delta, below)
                break
        if above is not None and abs(above[0] - below[0]) <= tol:
            break
        if above is None and lam >= lam_max:
            break
    if above is None and done is None:
        return Threshold(
            None,
            lam_max,
            points,
            steps,
            seconds=time.perf_counter() - t0,
            factorizations=problem.linear.factorizations - f0,
        )
    if done is not None:
        lam_c, near = done
        slope_c = near[5]
    else:
        # the last two points bracket the root: interpolate μ linearly between them
        (la, ma), (lb, mb) = below[:2], above[:2]
        if mb < 0:
            lam_c = la - ma * (lb - la) / (mb - ma)
            near = below if abs(lam_c - la) <= abs(lam_c - lb) else above
            slope_c = (mb - ma) / (lb - la)
        else:
            # the state above was found past λ_c by its inertia: μ there is another mode's
            lam_c, near = 0.5 * (la + lb), below
            slope_c = below[5]
    phi = near[3] / np.abs(near[3]).max()
    if orient(phi) < 0:
        phi = -phi
    # to second order in τ, as the flat branch's predictor: μ is sensitive to the state (an
    # error of 1e-6 of the thickness in it shifts μ by as much as 1e-4 of λ does)
    h = 1.0 / near[0] - 1.0 / lam_c
    t_tau = near[0] ** 2 * near[4]
    set_lam(near[0])
    u_c = (
        near[2]
        + h * t_tau
        + 0.5
        * h
        * h
        * even_part(mirror, _flat_curvature(problem, set_lam, near[2], near[0], t_tau))
    )
    set_lam(lam_c)
    psi, quartic = _second_order(problem, u_c, phi, amplitude, mirror)
    set_lam(lam)
    q_phi = problem.restrict(phi)
    return Threshold(
        lam_c,
        lam_max,
        points,
        steps,
        slope=slope_c,
        state=u_c,
        mode=phi,
        du_dlam=near[4],
        psi=psi,
        quartic=quartic,
        mode_norm2=float(q_phi @ q_phi),
        seconds=time.perf_counter() - t0,
        factorizations=problem.linear.factorizations - f0,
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
    the path goes on from the minimum it lands in.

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
    # the pitchfork's guess is best near λ_c: where it fails, a quarter of the step (twice)
    for attempt in range(3):
        lam1 = min(targets[0], lam_c + first_step / 4**attempt)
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
        if on_target is not None:
            on_target(target, u, steps)
            set_lam(target)  # on_target may solve with its own loads; λ stays
    return u, steps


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
        try:
            found = newton(problem, u + sign * 1e-3 * problem.length_scale * v, rtol=rtol,
                           max_iter=budget, patience=budget, damped=True)  # fmt: skip
        except NewtonFailure:
            continue
        if problem.inertia(found[0]) == 0:
            return found
    return None
