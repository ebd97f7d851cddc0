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

A bilayer, or any scene without that symmetry, bends at once: it has no bifurcation and no
threshold (:mod:`kiricalc.fe.driver` takes the imperfection path for it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .solve import (
    CHORD_CONTRACTION,
    CHORD_LEAD,
    FESolveError,
    NewtonFailure,
    Problem,
    Step,
    newton,
    path_tangent,
    polynomial_through,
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


def _extrapolate(points, s, mirror=None):
    """The polynomial in s through ``points`` [(s_k, w_k)], evaluated at s.

    With the stack's ``mirror`` (:func:`mirror_map`) the branch's other half is known too: the
    negative state at −s is the mirror image of the positive one, w(−s) = M w(s), so each point
    also stands at −s_k (the mode's odd part is odd in s, the in-plane even part even), and the
    curve passes through w(0) = 0: from three points a polynomial of degree 6.
    """
    if mirror is not None:
        source, sign = mirror
        nodes = [(0.0, 0.0)]
        for sk, wk in points:
            if sk != 0.0:
                nodes += [(sk, wk), (-sk, sign * wk[source])]
        points = nodes
    return polynomial_through(points, s)


def _hermite(a, b, s):
    """The cubic in s through two states with their slopes, ``a`` = (s_a, w_a, dw/ds at s_a) and
    ``b`` likewise, evaluated at s: beyond s_b, the predictor of a path whose slopes are known.

    >>> float(_hermite((0.0, 0.0, 0.0), (1.0, 1.0, 3.0), 2.0))  # s³
    8.0
    """
    (s0, w0, d0), (s1, w1, d1) = a, b
    h = s1 - s0
    t = (s - s0) / h
    return (
        (2 * t**3 - 3 * t**2 + 1) * w0
        + (t**3 - 2 * t**2 + t) * h * d0
        + (3 * t**2 - 2 * t**3) * w1
        + (t**3 - t**2) * h * d1
    )


def _follow_snap(problem: Problem, u, rtol: float, budget: int):
    """Newton from ``u`` with ``budget`` iterations and as much patience: (u, report), or None
    when it does not converge. Where plain Newton does not land, a damped one (a descent to a
    minimum, :func:`~kiricalc.fe.solve.newton` with ``damped``) gets the same budget: past a
    fold of the branch the state it left is no equilibrium's neighbour, and Newton's steps
    toward the nearest equilibrium (a saddle, say) need not lead down to the next minimum."""
    for damped in (False, True):
        try:
            return newton(problem, u, rtol=rtol, max_iter=budget, patience=budget, damped=damped)
        except NewtonFailure:
            continue
    return None


def follow_branch(
    problem: Problem,
    set_lam,
    th: Threshold,
    targets,
    *,
    orient,
    mirror=None,
    on_target=None,
    progress=None,
    rtol: float = 1e-8,
    path_rtol: float = 1e-5,
    max_iter: int = 25,
    first_step: float = 0.05,
    max_ds: float = 0.11,
    min_ds: float = 2e-3,
    snap_iter: int = 80,
):
    """From λ_c along the buckled branch through the sorted ``targets`` (all > λ_c).

    The branch is parametrised by s = √(λ − λ_c), in which a pitchfork's branch is smooth
    (the height grows like s): the first state comes from :func:`branch_guess` at
    λ_c + ``first_step`` (or the first target, if nearer; where Newton fails from it, at a
    quarter and a sixteenth of that step). Each next one is predicted from the
    flat branch continued past λ_c plus w(s), the states' departure from it: the flat part's
    drift with λ (the substrate thinning, ∝ s²) would spoil a plain secant in s. w is
    extrapolated by the cubic through the last two states and their slopes dw/ds
    (:func:`_hermite`; a slope is du/dλ from the converged state's own factor,
    :func:`~kiricalc.fe.solve.path_tangent`, a back-solve), and where a slope is missing (the
    first step, after a snap) by the polynomial in s through the last three states (w = 0 at
    s = 0 the first of them; with the stack's ``mirror`` each also stands at −s, see
    :func:`_extrapolate`). Every state is solved to ``rtol``, its last iterations chord steps
    ending on one Newton step (:func:`~kiricalc.fe.solve.newton_fixed`): a slope from a
    looser state misleads the cubic more than the iterations it saves. After a failed step
    the branch counts as hard: from there on the states between targets, which only carry
    the predictor, are solved to ``path_rtol`` by plain Newton and predicted by the
    polynomial. A target that converged on a saddle (its tangent's inertia) is left by a
    damped descent along its most unstable mode (:func:`_off_saddle`, a "descent from a
    saddle" step).

    ``max_ds`` and ``min_ds`` bound the step in s. Where the smallest step fails, the branch
    may fold: Newton then follows the snap from the last state (to ``path_rtol``) for up to
    ``snap_iter`` iterations (once per state), and the path goes on from where it lands (a
    "snap" step) or, failing that, raises.

    Returns
    -------
    u, steps : the state at the last target and the converged :class:`Step` s

    Raises
    ------
    FESolveError
        when the step in s falls below ``min_ds``, or the first state is not buckled upward.
    """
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
    lam = lam1
    steps.append(Step(lam, rep.iterations, rep.residual, rep.energy, "branch switch"))
    if progress is not None:
        progress(lam)

    def flat(lam_):
        # the flat branch continued past λ_c to first order: the buckled states' even drift
        return th.state + (lam_ - lam_c) * th.du_dlam

    def point(lam_, u_, with_slope):
        # (s, w, dw/ds): w(s) = u − flat(λ), smooth in s, 0 at s = 0 (the pitchfork:
        # aφ s + O(s²)); dw/ds = 2s (du/dλ − the flat branch's du/dλ), with the factor the solve
        # left (None: not asked for, or no factor)
        s_ = np.sqrt(lam_ - lam_c)
        du = path_tangent(problem, set_lam, u_, lam_) if with_slope else None
        return s_, u_ - flat(lam_), None if du is None else 2 * s_ * (du - th.du_dlam)

    history = [(0.0, np.zeros_like(u), None), point(lam, u, True)]
    ds = min(max_ds, 0.5 * history[-1][0])  # the first step: half again the first state's s
    hard = False  # a step failed: the branch is hard from here on (see above)
    snapped_at = None
    for target in targets:
        s_target = np.sqrt(target - lam_c)
        while lam < target - 1e-12:
            s = np.sqrt(lam - lam_c)
            s_trial = min(s + ds, s_target)
            if s_target - s_trial < 0.25 * ds:
                s_trial = s_target
            trial = target if s_trial == s_target else lam_c + s_trial**2
            if not hard and len(history) >= 2 and all(p[2] is not None for p in history[-2:]):
                w = _hermite(history[-2], history[-1], s_trial)
            else:
                w = _extrapolate([p[:2] for p in history[-3:]], s_trial, mirror)
            guess = flat(trial) + w
            set_lam(trial)
            if not np.isfinite(problem.energy(guess)):
                guess = u
            # a target's (and while the branch is easy every state's) last iterations are
            # chord steps ending on one Newton step, whose factor serves the slope and the
            # stability check; on a hard stretch the states between targets only carry the
            # predictor: plain Newton to path_rtol
            exact = trial == target or not hard
            try:
                u_new, rep = newton(
                    problem,
                    guess,
                    rtol=rtol if exact else path_rtol,
                    max_iter=max_iter,
                    chord=CHORD_CONTRACTION if exact else 0.0,
                    chord_lead=CHORD_LEAD if exact else None,
                    polish=exact,
                )
            except NewtonFailure as err:
                hard = True
                ds = 0.5 * (s_trial - s)  # the step actually tried, halved
                if ds < min_ds and not snapped_at == lam:
                    # even the smallest step fails: the branch may fold here (a flap of bare
                    # substrate snapping, say). Let Newton follow the snap from the last state
                    # with a generous budget, as the continuation does, once per state
                    snapped_at = lam
                    snapped = _follow_snap(problem, u, path_rtol, snap_iter)
                    if snapped is not None:
                        (u, rep), lam = snapped, trial
                        history = [point(lam, u, False)]  # no extrapolation across a snap
                        steps.append(Step(lam, rep.iterations, rep.residual, rep.energy, "snap"))
                        ds = 4 * min_ds
                        continue
                if ds < min_ds:
                    set_lam(lam)
                    raise FESolveError(
                        f"buckled branch: step in sqrt(lam - lam_c) fell below {min_ds:g} ({err})",
                        trial,
                        lam,
                        u,
                        steps,
                    ) from None
                continue
            lam, u = trial, u_new
            steps.append(Step(lam, rep.iterations, rep.residual, rep.energy, "buckled branch"))
            if progress is not None:
                progress(lam)
            if rep.newton_steps <= 4:
                ds = min(1.5 * ds, max_ds)
            elif rep.newton_steps > 8:
                ds *= 0.7
            history = history[-2:] + [point(lam, u, not hard)]
        descended = _off_saddle(problem, u, rtol, snap_iter)
        if descended is not None:
            # Newton found an equilibrium that is no minimum (a crease of bare substrate
            # turned the wrong way, say): the sheet is where the descent from it lands
            u, rep = descended
            history = [point(lam, u, False)]
            steps.append(
                Step(lam, rep.iterations, rep.residual, rep.energy, "descent from a saddle")
            )
            hard = True
        if on_target is not None:
            on_target(lam, u, steps)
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
