"""The path-following engine: equilibrium paths R(x, p) = 0 in one scalar parameter p.

The engine knows nothing of kirigami. A :class:`System` gives the residual R(x, p), its
tangent K = ∂R/∂x, the energy (R is its gradient) and, optionally, ∂R/∂p, an inner product and
a pairing to re-freeze (a contact). Everything else is here:

- **continuation**, natural (steps in p, a :mod:`strategies <kiricalc.fe.solve.strategies>`
  corrector at fixed p) or pseudo-arclength (Keller's: steps in the arclength s of the path in
  (x, p), the corrector solving R = 0 with ⟨t, (x, p) − predicted⟩ = 0 by a bordered solve with
  K's factor, so that it passes limit points where K is singular but the bordered matrix is
  not);
- a **tangent, second-order or secant predictor**, and **adaptive steps** driven by the corrector's
  iterations (longer after an easy step, halved after a failed one);
- **events**: a *limit point* where the parameter turns back along the path (the tangent's p
  component changes sign), a *bifurcation* where the number of negative pivots of K's LDLᵀ
  factorisation (its inertia, by Sylvester's law) changes with no turn of p. Each is located
  by bisection in s between the two states that bracket it, to ``event_tol`` in p;
- **branch switching** (:func:`switch_branch`) at a bifurcation along its critical mode (the
  null vector of K there, by inverse iteration on the factor).

A state it reports converged: a corrector that does not converge cuts the step, and a step cut
below ``min_step`` raises :class:`PathFailure` with the last converged state and the path so
far. Stability is the inertia: a state with no negative pivot is a local minimum of the
energy (``State.stable``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np

#: the correctors' iterations at DEBUG level (``logging.getLogger("kiricalc.fe.solve.engine")``)
log = logging.getLogger(__name__)

__all__ = [
    "Factor",
    "System",
    "State",
    "Event",
    "Path",
    "PathOptions",
    "PathFailure",
    "follow",
    "switch_branch",
    "critical_mode",
    "dense_factor",
]


class Factor(Protocol):
    """A factorisation of K: ``solve(b)`` is K⁻¹b; ``negative`` its negative pivots (None:
    unknown)."""

    negative: int | None

    def solve(self, b: np.ndarray) -> np.ndarray: ...


class System(Protocol):
    """What the engine asks of a problem (the optional methods are looked up by name).

    Required: ``residual(x, p)``, ``tangent(x, p) -> (R, K)`` and ``energy(x, p)``. Optional:
    ``factor(K) -> Factor`` (default :func:`dense_factor`, for small dense K only: a sparse K
    needs the system's own factor), ``dp(x, p)`` (∂R/∂p; default a central difference),
    ``inner(a, b)`` (default the dot product), ``freeze(x, p)`` before a corrector and
    ``settle(x, p) -> bool`` after one (a pairing found afresh; True: it changed, and the
    corrector goes on), ``tolerance`` (the residual norm counted as zero), ``project(x)`` (a
    symmetry the states and tangents keep), ``test(x, p, tangent)`` (see :func:`follow`) and
    ``reuse_factor(x, p, tol)`` (a factor the system's own solver left at that state).
    """

    def residual(self, x: np.ndarray, p: float) -> np.ndarray: ...

    def tangent(self, x: np.ndarray, p: float) -> tuple[np.ndarray, Any]: ...

    def energy(self, x: np.ndarray, p: float) -> float: ...


@dataclass
class State:
    """A converged equilibrium on a path.

    x : the unknowns; p : the parameter; energy : the system's energy there; negative : the
    tangent's negative eigenvalues (None: unknown); iterations : the corrector's; kind :
    "start", "step", "target" (landed on an asked p), "event" (a located event) or "switch"
    (the first state on a branch switched to); tangent : the unit path tangent (tx, tp) there;
    test : the system's test function and its slope along p there (None: the system has
    none); mode : the eigenvector that goes with the test function (None: none given).
    """

    x: np.ndarray = field(repr=False)
    p: float
    energy: float
    negative: int | None
    iterations: int = 0
    kind: str = "step"
    tangent: tuple[np.ndarray, float] | None = field(default=None, repr=False)
    test: tuple[float, float] | None = None
    mode: np.ndarray | None = field(default=None, repr=False)
    curvature: np.ndarray | None = field(default=None, repr=False)  # d²x/dp² ("curvature")
    residual: float | None = None  # the residual's norm the corrector ended on (None: unknown)

    @property
    def stable(self) -> bool | None:
        """Whether the state is a local minimum of the energy (no negative pivot)."""
        return None if self.negative is None else self.negative == 0


@dataclass
class Event:
    """A located event: ``kind`` "limit point" or "bifurcation", at ``state`` (p within the
    engine's ``event_tol``), with ``mode`` the critical mode (a bifurcation's; None else) and
    ``negative`` the inertia on each side (before, after)."""

    kind: str
    state: State
    negative: tuple[int | None, int | None]
    mode: np.ndarray | None = field(default=None, repr=False)
    located: float | None = None  # p found from a test function's root (None: the state's)

    @property
    def p(self) -> float:
        """The event's parameter: the test function's root where one located it, else the
        located state's."""
        return self.state.p if self.located is None else self.located


@dataclass
class Path:
    """A followed path: its states in order, the events found between them, the
    factorisations it cost and the step it would have taken next (``next_step``: a path
    resumed from its last state, ``follow(..., start=path.last)``, goes on with it)."""

    states: list[State] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    factorizations: int = 0
    next_step: float | None = None

    @property
    def last(self) -> State:
        return self.states[-1]

    def targets(self) -> list[State]:
        """The states landed on an asked parameter, in path order."""
        return [s for s in self.states if s.kind == "target"]


class PathFailure(RuntimeError):
    """The path could not go on: ``reason``, the ``last`` converged state, the ``path`` so
    far, the parameter ``p_failed`` of the step that failed, and ``kind``: "step" (a step
    fell below ``min_step``), "start" (the first state) or "loop" (the path circles a closed
    loop of limit points, or turned back at more than ``max_turns``)."""

    def __init__(self, reason: str, last: State, path: Path, p_failed: float, kind="step"):
        self.reason = reason
        self.kind = kind
        self.last = last
        self.path = path
        self.p_failed = p_failed
        super().__init__(
            f"path failed at p = {p_failed:.6g}: {reason}; last converged p = {last.p:.6g}"
        )


#: the predictors :class:`PathOptions` knows
PREDICTORS = ("tangent", "tangent2", "curvature", "secant")


@dataclass
class PathOptions:
    """The engine's settings.

    method : "arclength" (pseudo-arclength) or "natural" (steps in p)
    predictor : "tangent", "tangent2" (natural steps to second order, the curvature from the
    tangent's change since the state before), "curvature" (natural steps to second order, the
    path's curvature at each state from residuals and the state's own factor, see
    :meth:`_Engine.path_curvature`: no state before needed, so that a path's first step is
    second order too) or "secant" (the secant needs two states: the tangent is used first)
    step, min_step, max_step : the first, smallest and largest step, in s (arclength) or p
    grow, easy, hard : after a corrector of at most ``easy`` iterations the step grows by
    ``grow``, past ``hard`` it shrinks by it
    max_iter, tol : the corrector's iterations and its residual tolerance (absolute, in R's
    units; a system's ``tolerance`` attribute overrides it)
    events : look for limit points and bifurcations between states
    event_tol : an event is located to this in p
    max_steps : the path stops after this many steps
    theta : the parameter's weight in the arclength, ds² = ⟨dx, dx⟩ + θ² dp²
    max_rounds : the corrector's re-pairings (a system with ``settle``)
    max_turn : an arclength step whose tangent turns by more than this [rad] is cut (a
    step that long may land on another branch near a sharp bend of this one)
    land_tp : where the tangent's p component is at least this, an arclength step that reaches
    an asked parameter is solved at it (at fixed p); nearer a fold, the path steps in s and
    lands on it from the states on either side
    jump_step : how far in p a jump (``follow``'s ``jump``) goes past the last state (None:
    ``step``)
    reuse : a state's inertia and tangent come from the corrector's last factor where its
    iterate lies within this of the state (relative); 0 (the default) factors every state
    root_window : a test function's root is taken from a state below it, without a state past
    it, where its Newton step is within this many ``event_tol`` and its error (from the test
    function's curvature) a tenth of ``event_tol``
    max_turns : the path fails once it has turned back at more limit points than this (a path
    that circles a closed loop never ends); None: no bound
    """

    method: str = "arclength"
    predictor: str = "tangent"
    step: float = 0.05
    min_step: float = 1e-6
    max_step: float = 0.5
    grow: float = 1.5
    easy: int = 3
    hard: int = 8
    max_iter: int = 15
    tol: float = 1e-10
    events: bool = True
    event_tol: float = 1e-6
    max_steps: int = 1000
    theta: float = 1.0
    max_rounds: int = 8
    max_turn: float = 0.35
    land_tp: float = 0.2
    jump_step: float | None = None
    reuse: float = 0.0
    root_window: float = 25.0
    max_turns: int | None = None

    def __post_init__(self):
        if self.method not in ("arclength", "natural"):
            raise ValueError(f"method must be 'arclength' or 'natural'; got {self.method!r}")
        if self.predictor not in PREDICTORS:
            raise ValueError(f"predictor must be one of {PREDICTORS}; got {self.predictor!r}")
        if not 0 < self.min_step <= self.step <= self.max_step:
            raise ValueError(
                "steps must satisfy 0 < min_step <= step <= max_step; got "
                f"{self.min_step}, {self.step}, {self.max_step}"
            )


class _DenseFactor:
    """K = Q Λ Qᵀ (a small dense symmetric K): exact inertia, and K⁻¹ on Λ's non-zero part."""

    def __init__(self, K):
        K = np.atleast_2d(np.asarray(K, dtype=float))
        vals, vecs = np.linalg.eigh(0.5 * (K + K.T))
        scale = max(float(np.abs(vals).max(initial=0.0)), 1e-300)
        self.negative = int(np.sum(vals < -1e-14 * scale))
        if np.any(np.abs(vals) <= 1e-300):
            raise RuntimeError("singular tangent")
        self._vals, self._vecs = vals, vecs

    def solve(self, b):
        return self._vecs @ ((self._vecs.T @ b) / self._vals)


def dense_factor(K) -> Factor:
    """The factor of a small dense symmetric K (the engine's default), with exact inertia.

    >>> f = dense_factor(np.diag([2.0, -1.0]))
    >>> f.negative, f.solve(np.array([2.0, 1.0])).tolist()
    (1, [1.0, -1.0])
    """
    return _DenseFactor(K)


class _Engine:
    """The engine's work on one system (a path, its events and its switches)."""

    def __init__(self, system, options: PathOptions):
        self.sys = system
        self.opts = options
        self.factorizations = 0
        self.tol = float(getattr(system, "tolerance", options.tol))
        self._last = None  # (x, p, factor) of the last factored tangent
        self.residual = None  # the last corrector's final residual norm, where it said
        self.test_scale = None  # |test function| at the path's first state

    # the system's optional parts
    def factor(self, K) -> Factor:
        self.factorizations += 1
        make = getattr(self.sys, "factor", None)
        return make(K) if make is not None else dense_factor(K)

    def inner(self, a, b) -> float:
        f = getattr(self.sys, "inner", None)
        return float(f(a, b)) if f is not None else float(np.dot(a, b))

    def dp(self, x, p) -> np.ndarray:
        f = getattr(self.sys, "dp", None)
        if f is not None:
            return np.asarray(f(x, p), dtype=float)
        h = 1e-7 * max(1.0, abs(p))
        return (self.sys.residual(x, p + h) - self.sys.residual(x, p - h)) / (2 * h)

    def freeze(self, x, p):
        f = getattr(self.sys, "freeze", None)
        if f is not None:
            f(x, p)

    def settle(self, x, p) -> bool:
        f = getattr(self.sys, "settle", None)
        return bool(f(x, p)) if f is not None else False

    def norm2(self, dx, dp_) -> float:
        return self.inner(dx, dx) + (self.opts.theta * dp_) ** 2

    # the state's factor, tangent and inertia
    def reused(self, x, p) -> Factor | None:
        """The factor of a corrector's last iterate, where it lies within ``reuse`` of (x, p)
        (relative, in the largest component): its inertia is the state's unless an eigenvalue
        lies that close to zero, and its tangent is the state's to that order."""
        tol = self.opts.reuse
        if tol <= 0:
            return None
        if self._last is not None:
            xf, pf, F = self._last
            near = np.abs(x - xf).max(initial=0.0) <= tol * (1.0 + np.abs(x).max(initial=0.0))
            still = getattr(F, "valid", None)
            if near and abs(p - pf) <= tol * (1.0 + abs(p)) and (still is None or still()):
                return F
        f = getattr(self.sys, "reuse_factor", None)
        return f(x, p, tol) if f is not None else None

    def remember(self, x, p, F):
        """Keep ``F`` as the factor of K at (x, p), for :meth:`reused`."""
        self._last = (np.array(x, copy=True), float(p), F)

    def analyse(self, x, p, previous=None, fresh=False):
        """K's factor at (x, p) (a corrector's, where it is near enough and not ``fresh``;
        else factored): its inertia, the unit tangent, oriented along ``previous``, the factor
        and whether it is the state's own (not a corrector's iterate's)."""
        F = None if fresh else self.reused(x, p)
        own = F is None
        if own:
            _, K = self.sys.tangent(x, p)
            F = self.factor(K)
            self.remember(x, p, F)
        b = F.solve(-self.dp(x, p))  # K b = −R_p: dx/dp on the path
        project = getattr(self.sys, "project", None)
        if project is not None:
            # near a bifurcation K⁻¹ amplifies round-off along the critical mode, which the
            # symmetry the states keep removes from the tangent too
            b = project(b)
        # the unit tangent in the path's metric ds² = ⟨dx, dx⟩ + θ² dp², along (b, 1)
        tp = 1.0 / np.sqrt(self.opts.theta**2 + self.inner(b, b))
        tx = tp * b
        if previous is not None:
            ptx, ptp = previous
            if self.inner(tx, ptx) + self.opts.theta**2 * tp * ptp < 0:
                tx, tp = -tx, -tp
        return F.negative, (tx, float(tp)), F, own

    def path_curvature(self, x, p, dxdp, F) -> np.ndarray | None:
        """d²x/dp² along the path at the converged (x, p) with tangent ``dxdp``, K's factor F.

        Along x(p) the residual stays zero, so K x'' = −g''(0) with g(ε) = R(x + ε x', p + ε):
        g'' by a central second difference (g(0) = 0 to the tolerance), residuals only. The
        difference's step is a thousandth of the larger of |p| and the path's first step: its
        truncation error is then far below the predictor's own, and its round-off too.
        """
        e = 1e-3 * max(abs(p), self.opts.step)
        g = self.sys.residual(x + e * dxdp, p + e) + self.sys.residual(x - e * dxdp, p - e)
        g = g - 2.0 * self.sys.residual(x, p)
        c = F.solve(-g / e**2)
        if not np.all(np.isfinite(c)):
            return None
        project = getattr(self.sys, "project", None)
        return project(c) if project is not None else c

    def state(self, x, p, iterations, kind, previous=None) -> State:
        project = getattr(self.sys, "project", None)
        if project is not None:
            x = project(x)
        # a state that locates an event reads the inertia of its own factor: next to a
        # crossing, a nearby iterate's may count the other side's (and a corrector that
        # converged in no iteration has no factor of its own)
        negative, tangent, F, own = self.analyse(x, p, previous, fresh=kind == "event")
        s = State(np.array(x, copy=True), float(p), float(self.sys.energy(x, p)), negative,
                  int(iterations), kind, tangent, residual=self.residual)  # fmt: skip
        tx, tp = tangent
        if self.opts.predictor == "curvature" and abs(tp) > 1e-12:
            # now, while F is this state's factor
            s.curvature = self.path_curvature(s.x, s.p, tx / tp, F)
        self.residual = None
        test = getattr(self.sys, "test", None)
        if test is not None:
            value, slope, mode = test(s.x, s.p, tangent)
            s.test, s.mode = (float(value), float(slope)), mode
            if self.test_scale is None:
                self.test_scale = abs(float(value))
            if not own and abs(value) <= 1e-3 * self.test_scale:
                # a reused factor is a nearby iterate's: where the test function is that near
                # zero, its inertia may be the other side's
                s.negative = None
        return s

    # correctors
    def correct_natural(self, x, p, strategy):
        if strategy is not None:
            return strategy.solve(self, x, p)
        return self.newton(x, p, None)

    def newton(self, x, p, constraint):
        """Newton on R(x, p) = 0 at fixed p (``constraint`` None), or with the arclength
        constraint ``(tx, tp, x0, p0, ds)``: ⟨tx, x − x0⟩ + θ² tp (p − p0) = ds, by the
        bordered solve. Returns (x, p, iterations); raises ``_NoConvergence``."""
        x = np.array(x, dtype=float)
        self.freeze(x, p)
        rounds, it = 0, 0
        while True:
            r = self.sys.residual(x, p)
            g = 0.0 if constraint is None else self._arc(constraint, x, p)
            rnorm = float(np.linalg.norm(r))
            log.debug("corrector %d: residual %.3e, constraint %.3e, p %.9g", it, rnorm, g, p)
            if not np.isfinite(rnorm):
                raise _NoConvergence("the residual is not finite")
            if rnorm <= self.tol and abs(g) <= 1e-12 * max(1.0, abs(constraint[4]) if
                                                           constraint else 1.0):  # fmt: skip
                if rounds < self.opts.max_rounds and self.settle(x, p):
                    rounds += 1
                    log.debug("corrector: the pairing changed (round %d)", rounds)
                    continue
                return x, p, it
            if it >= self.opts.max_iter:
                raise _NoConvergence(f"no convergence in {it} iterations (residual {rnorm:.3e})")
            r, K = self.sys.tangent(x, p)
            try:
                F = self.factor(K)
                self.remember(x, p, F)
                a = F.solve(-r)
            except RuntimeError as err:
                raise _NoConvergence(str(err)) from None
            if constraint is None:
                dx, dpar = a, 0.0
            else:
                tx, tp = constraint[0], constraint[1]
                b = F.solve(-self.dp(x, p))
                th2 = self.opts.theta**2
                denom = th2 * tp + self.inner(tx, b)
                if abs(denom) <= 1e-300:
                    raise _NoConvergence("the bordered system is singular")
                dpar = -(g + self.inner(tx, a)) / denom
                dx = a + dpar * b
            if not (np.all(np.isfinite(dx)) and np.isfinite(dpar)):
                raise _NoConvergence("a Newton step is not finite")
            x, p, it = x + dx, p + dpar, it + 1

    def predict(self, s: State, goal: float, before: State | None = None) -> np.ndarray:
        """The state at p = ``goal`` from ``s``: its tangent dx/dp, and to second order with
        the path's curvature d²x/dp² the "curvature" predictor found at ``s``
        (:meth:`path_curvature`) or, with the "tangent2" predictor, from the change of dx/dp
        since the state ``before``; with the "secant" predictor, the secant through
        ``before``."""
        dp_ = goal - s.p
        if self.opts.predictor == "secant" and before is not None and before.p != s.p:
            return s.x + (s.x - before.x) * (dp_ / (s.p - before.p))
        tx, tp = s.tangent
        if abs(tp) <= 1e-12:
            return s.x
        dxdp = tx / tp
        if self.opts.predictor == "curvature" and s.curvature is not None:
            return s.x + dxdp * dp_ + 0.5 * dp_ * dp_ * s.curvature
        if self.opts.predictor == "tangent2" and before is not None and before.p != s.p:
            btx, btp = before.tangent
            if abs(btp) > 1e-12:
                c = (dxdp - btx / btp) / (s.p - before.p)
                return s.x + dxdp * dp_ + 0.5 * dp_ * dp_ * c
        return s.x + dxdp * dp_

    def step_to(self, s: State, goal: float, strategy, before: State | None = None):
        """From ``s`` to the parameter ``goal``: the prediction there, corrected at fixed p."""
        x, _, it = self.correct_natural(self.predict(s, goal, before), goal, strategy)
        return x, goal, it

    def _arc(self, c, x, p) -> float:
        tx, tp, x0, p0, ds = c
        return self.inner(tx, x - x0) + self.opts.theta**2 * tp * (p - p0) - ds

    # one step along the path
    def step(self, s: State, h: float, strategy, before: State | None, sign: float):
        """From ``s`` a step of ``h`` (s or p); returns the new (x, p, iterations)."""
        if self.opts.method == "natural":
            # natural steps always go the asked way
            p_new = s.p + sign * h
            x, _, it = self.correct_natural(self.predict(s, p_new, before), p_new, strategy)
            return x, p_new, it
        tx, tp = s.tangent
        if self.opts.predictor == "secant" and before is not None:
            dx, dpp = s.x - before.x, s.p - before.p
            n = np.sqrt(self.norm2(dx, dpp))
            if n > 0:
                tx, tp = dx / n, dpp / n
        x_pred, p_pred = s.x + h * tx, s.p + h * tp
        return self.newton(x_pred, p_pred, (tx, tp, s.x, s.p, h))


class _NoConvergence(Exception):
    """A corrector did not converge: the engine cuts its step (never seen by users)."""


def follow(
    system,
    x0: np.ndarray,
    p0: float,
    *,
    p_end: float | None = None,
    targets: Sequence[float] = (),
    options: PathOptions | None = None,
    strategy=None,
    direction: float = 1.0,
    stop: Callable[[State], bool] | None = None,
    on_state: Callable[[State], None] | None = None,
    start: State | None = None,
    jump=None,
    until: str | None = None,
    target_strategy=None,
) -> Path:
    """Follow the equilibrium path of ``system`` from (``x0``, ``p0``).

    Parameters
    ----------
    system : System
    x0, p0 : a first guess of the starting state (corrected at fixed p0) and its parameter
    p_end : stop once the parameter reaches it (landing on it exactly); None: only ``stop``,
        ``max_steps`` or a failure end the path
    targets : parameters to land on exactly, in the order the path meets them (kind "target")
    options : PathOptions
    strategy : the Newton strategy of the natural corrector (:mod:`.strategies`); default plain
        Newton
    direction : +1 to start toward increasing p, −1 toward decreasing
    stop : called with each new state; True ends the path
    on_state : called with each new state (progress)
    start : an already converged first state (then ``x0``/``p0`` are not solved again)
    jump : a strategy (a descent, :class:`~kiricalc.fe.solve.strategies.Damped`) for where the
        step falls below ``min_step``: from the last state, at p ``jump_step`` further along, it
        finds the state the system falls into (a snap under the parameter's control: an event
        "jump", kept with the path's states). None: such a path fails
    until : "bifurcation" ends the path at its first bifurcation, once located
    target_strategy : the corrector of the states at the asked parameters and the end, and of
        those that locate an event (None: ``strategy``), e.g. one with a tighter tolerance
        than the states between

    A system with a test function (``test(x, p, tangent) -> (value, slope, mode)``, zero at a
    bifurcation: the tangent's eigenvalue nearest zero, say; ``slope`` its derivative along p,
    or the secant that makes p − value/slope the system's best estimate of its root) guides
    the steps: where its Newton
    root lies within a step, the step goes just past it, so that the next state brackets it;
    the bifurcation is then located by Newton steps on the test function (each solved at fixed
    p), and without a state past it where the last state's own Newton step is that short.

    Returns
    -------
    Path

    Raises
    ------
    PathFailure
        when the starting state does not converge, or a step fails below ``min_step``.

    Examples
    --------
    The fold x² + p = 0 from (−1, −1): p rises to 0, where the path turns back (a limit point),
    and the branch x > 0 follows.

    >>> class Fold:
    ...     def residual(self, x, p): return x**2 + p
    ...     def tangent(self, x, p): return x**2 + p, np.diag(2 * x)
    ...     def energy(self, x, p): return float(x[0]**3 / 3 + p * x[0])
    >>> path = follow(Fold(), np.array([-1.0]), -1.0, p_end=-1.0, options=PathOptions(step=0.1))
    >>> [e.kind for e in path.events], abs(path.events[0].p) < 1e-6
    (['limit point'], True)
    >>> round(float(path.last.x[0]), 9), path.last.stable
    (1.0, True)
    """
    opts = options or PathOptions()
    eng = _Engine(system, opts)
    path = Path()
    sign = 1.0 if direction >= 0 else -1.0
    if start is None:
        try:
            x, p, it = eng.correct_natural(np.asarray(x0, dtype=float), float(p0), strategy)
        except _NoConvergence as err:
            dummy = State(np.asarray(x0, dtype=float), float(p0), float("nan"), None)
            raise PathFailure(f"the starting state: {err}", dummy, path, float(p0),
                              "start") from None  # fmt: skip
        s = eng.state(x, p, it, "start")
    else:
        s = start
        if s.tangent is None:
            s = eng.state(s.x, s.p, s.iterations, s.kind)
    # orient the first tangent along the asked direction of p
    tx, tp = s.tangent
    if tp * sign < 0:
        s.tangent = (-tx, -tp)
    path.states.append(s)
    if on_state is not None:
        on_state(s)
    pending = sorted(targets, key=lambda t: sign * t)
    h = opts.step
    before = None
    for _ in range(opts.max_steps):
        if stop is not None and stop(s):
            break
        goals = pending + ([p_end] if p_end is not None else [])
        # a goal within this step's reach, where the path moves along p (no fold near): the
        # step is solved at the goal itself, at fixed p from the tangent's prediction
        tx, tp = s.tangent
        moving = sign if opts.method == "natural" else float(np.sign(tp))
        reach = h if opts.method == "natural" else abs(tp) * h
        ahead = [t for t in goals if 0 < (t - s.p) * moving <= reach * (1 + 1e-9)]
        direct = min(ahead, key=lambda t: abs(t - s.p)) if ahead else None
        if direct is not None and opts.method == "arclength" and abs(tp) < opts.land_tp:
            direct = None
        # a test function's root within reach: just past it (not a goal)
        root = _root_ahead(s, moving) if opts.events else None
        if root is not None and abs(root - s.p) <= reach:
            past = root + moving * 0.1 * opts.event_tol
            if direct is None or abs(past - s.p) < abs(direct - s.p):
                direct = past
        try:
            if direct is not None:
                on_goal = target_strategy is not None and direct in goals
                x, p, it = eng.step_to(s, direct, target_strategy if on_goal else strategy,
                                       before)  # fmt: skip
            else:
                x, p, it = eng.step(s, h, strategy, before, sign)
        except _NoConvergence as err:
            log.debug("step from p %.9g (h %.3g, direct %s) failed: %s", s.p, h, direct, err)
            h *= 0.5
            if h < opts.min_step and jump is not None:
                # the path ends here in p's direction (a limit point too sharp to pass, or a
                # bifurcation): the system jumps, at the next p, to the state it falls into;
                # never past the next asked p, which it lands on instead
                dp_jump = moving * (opts.jump_step or opts.step)
                next_goals = [t for t in goals if 0 < (t - s.p) * moving <= abs(dp_jump)]
                goal = min(next_goals, key=lambda t: abs(t - s.p)) if next_goals else None
                landed = _jump(eng, path, s, dp_jump if goal is None else goal - s.p, jump)
                if landed is not None:
                    if goal is not None:
                        landed.p = goal  # exactly: the descent was solved at it
                        if goal in pending:
                            pending.remove(goal)
                            landed.kind = "target"
                    before, s, h = None, landed, opts.step
                    if on_state is not None:
                        on_state(landed)
                    if goal is not None and p_end is not None and goal == p_end:
                        break
                    continue
            if h < opts.min_step:
                path.factorizations = eng.factorizations
                raise PathFailure(f"the step fell below {opts.min_step:g} ({err})", s, path,
                                  s.p + 2 * h * moving) from None  # fmt: skip
            continue
        new = eng.state(x, p, it, "step", s.tangent)
        log.debug(
            "step to p %.9g: %d iterations, test %s, negative %s", p, it, new.test, new.negative
        )
        if opts.method == "arclength" and h > opts.min_step and _turn(eng, s, new) > opts.max_turn:
            h *= 0.5
            continue
        goal = direct if direct in goals else None
        if direct is None:
            # an arclength step that crossed a goal: land on it from the two states
            crossed = [t for t in goals if (s.p - t) * (new.p - t) < 0 or new.p == t]
            if crossed:
                goal = min(crossed, key=lambda t: abs(t - s.p))
                landed = new if new.p == goal else _land(eng, s, new, goal, strategy)
                if landed is None:
                    goal = None
                else:
                    new = landed
        found = len(path.events)
        # an event's states are solved as the asked ones are: a test function read off a
        # loosely converged state is as loose
        located_by = target_strategy if target_strategy is not None else strategy
        if opts.events and not _events(eng, path, s, new, located_by):
            if h > opts.min_step:
                h *= 0.5
                continue
        turns = [e for e in path.events if e.kind == "limit point"]
        loop = None
        if len(turns) > found and _closed(eng, turns):
            loop = "the path turned back at a limit point it had passed: it circles a closed loop"
        elif opts.max_turns is not None and len(turns) > opts.max_turns:
            loop = f"the path turned back at {len(turns)} limit points"
        if loop is not None:
            path.factorizations = eng.factorizations
            raise PathFailure(loop, s, path, new.p, "loop")
        at_end = False
        if goal is not None:
            if goal in pending:
                pending.remove(goal)
                new.kind = "target"
            at_end = p_end is not None and goal == p_end
        path.states.append(new)
        if on_state is not None:
            on_state(new)
        if until == "bifurcation":
            if any(e.kind == "bifurcation" for e in path.events[found:]):
                break
            root = _close_to_root(path, new, moving, opts.event_tol, opts.root_window)
            if root is not None:
                path.events.append(Event("bifurcation", new, (new.negative, None), new.mode,
                                         root))  # fmt: skip
                break
        if at_end:
            break
        before, s = path.states[-2], new
        if it <= opts.easy:
            h = min(h * opts.grow, opts.max_step)
        elif it > opts.hard:
            h = max(h / opts.grow, opts.min_step)
    path.factorizations = eng.factorizations
    path.next_step = h
    return path


def _jump(eng: _Engine, path: Path, s: State, dp: float, strategy) -> State | None:
    """A descent by ``strategy`` from ``s`` at p + ``dp``: the state it lands in (appended
    to the path, with its event), or None where it fails or lands nowhere stable."""
    try:
        x, p, it = strategy.solve(eng, s.x, s.p + dp)
    except _NoConvergence:
        return None
    landed = eng.state(x, p, it, "jump")
    if landed.stable is False:
        return None
    tx, tp = landed.tangent
    if tp * dp < 0:
        landed.tangent = (-tx, -tp)
    path.events.append(Event("jump", landed, (s.negative, landed.negative)))
    path.states.append(landed)
    return landed


def _closed(eng: _Engine, turns: list) -> bool:
    """Whether the newest limit point is one the path passed before (within a hundredth of the
    longest step): the path has come round a closed loop."""
    last = turns[-1].state
    for e in turns[:-1]:
        d = np.sqrt(eng.norm2(last.x - e.state.x, last.p - e.state.p))
        if d <= 1e-2 * eng.opts.max_step:
            return True
    return False


def _turn(eng: _Engine, a: State, b: State) -> float:
    """The angle between the unit tangents at ``a`` and ``b`` [rad]."""
    (ta, pa), (tb, pb) = a.tangent, b.tangent
    c = eng.inner(ta, tb) + eng.opts.theta**2 * pa * pb
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _land(eng: _Engine, a: State, b: State, goal: float, strategy) -> State | None:
    """The state at p = ``goal`` between the states ``a`` and ``b`` (which bracket it), from
    their linear interpolation, solved at fixed p (None where that fails: the bracket holds a
    limit point, and the path goes on from ``b``)."""
    t = (goal - a.p) / (b.p - a.p)
    guess = a.x + t * (b.x - a.x)
    try:
        x, p, it = eng.correct_natural(guess, goal, strategy)
    except _NoConvergence:
        return None
    return eng.state(x, goal, it, "step", b.tangent)


def _events(eng: _Engine, path: Path, a: State, b: State, strategy=None) -> bool:
    """Record the events between the consecutive states ``a`` and ``b``: a limit point where
    the tangent's p component changes sign, else a bifurcation where the test function changes
    sign (located on it) or the inertia changes (bisected). False where a change cannot be
    located on one continuous piece of path between them: the step jumped onto another branch,
    and is to be cut."""
    turned = a.tangent[1] * b.tangent[1] < 0
    more = a.negative is not None and b.negative is not None and b.negative > a.negative
    tested = a.test is not None and b.test is not None
    if not turned and tested and a.test[0] > 0 and (b.test[0] <= 0 or more):
        # past the root by the test function, or by the inertia: where two modes are close,
        # the eigenvalue nearest zero may be a stable mode's while the critical one has
        # already turned negative
        located = _locate_by_test(eng, a, b, strategy)
        if located is not None:
            s, root = located
            mode = s.mode
            if b.test[0] > 0:
                # only the inertia saw the crossing: the test function followed another
                # eigenvalue, and its eigenvector is not the critical mode. The one nearest
                # zero at the located state, within the narrow bracket, is
                mode = critical_mode(eng, s)
            path.events.append(Event("bifurcation", s, (a.negative, b.negative), mode, root))
            return True
    changed = a.negative is not None and b.negative is not None and a.negative != b.negative
    if not (turned or changed):
        return True
    kind = "limit point" if turned else "bifurcation"
    if turned:
        located = _bisect(eng, a, b, lambda s: s.tangent[1] * a.tangent[1] > 0, kind)
    else:
        located = _bisect(eng, a, b, lambda s: s.negative == a.negative, kind)
    if located is None:
        return False
    located.kind = "event"
    mode = critical_mode(eng, located) if kind == "bifurcation" else None
    path.events.append(Event(kind, located, (a.negative, b.negative), mode))
    return True


def _bisect(eng: _Engine, a: State, b: State, like_a, kind: str) -> State | None:
    """Bisect in arclength from ``a`` toward ``b``; ``like_a(state)`` says which side of the
    event a state is on. A bifurcation is bracketed to ``event_tol`` in p; a limit point, where
    p is stationary, to a thousandth of the first bracket in s (p there is then within
    ~1e-6 of the bracket's squared width times the path's curvature of the fold). Returns the
    bracket's state nearest the event: a limit point's smallest |dp/ds|, a bifurcation's
    side before it. None where a bisection step fails, or the bracket's two states stay apart
    however close their arclengths (they lie on two branches: the step jumped)."""
    dx, dpp = b.x - a.x, b.p - a.p
    lo, hi = 0.0, float(np.sqrt(eng.norm2(dx, dpp)))
    width = hi
    lo_s, hi_s = a, b
    tx, tp = a.tangent
    for _ in range(80):
        apart = np.sqrt(eng.norm2(hi_s.x - lo_s.x, hi_s.p - lo_s.p))
        close = apart <= 4.0 * (hi - lo) + 1e-12 * width
        if kind == "bifurcation":
            if abs(hi_s.p - lo_s.p) <= eng.opts.event_tol and close:
                break
        elif hi - lo <= 1e-3 * width and close:
            break
        if hi - lo <= 1e-9 * width:
            return None
        mid = 0.5 * (lo + hi)
        try:
            x, p, it = eng.newton(a.x + mid * tx, a.p + mid * tp, (tx, tp, a.x, a.p, mid))
        except _NoConvergence:
            return None
        s = eng.state(x, p, it, "event", a.tangent)
        if like_a(s):
            lo, lo_s = mid, s
        else:
            hi, hi_s = mid, s
    else:
        return None
    if kind == "limit point":
        return hi_s if abs(hi_s.tangent[1]) < abs(lo_s.tangent[1]) else lo_s
    return lo_s


def critical_mode(eng_or_system, state: State, iterations: int = 60) -> np.ndarray:
    """The eigenvector of the tangent at ``state`` whose eigenvalue is nearest zero (unit
    length in the system's inner product), by inverse iteration on its factor."""
    eng = (
        eng_or_system
        if isinstance(eng_or_system, _Engine)
        else _Engine(eng_or_system, PathOptions())
    )
    _, K = eng.sys.tangent(state.x, state.p)
    F = eng.factor(K)
    v = np.random.default_rng(0).standard_normal(len(state.x))
    v /= np.sqrt(eng.inner(v, v))
    for _ in range(iterations):
        w = F.solve(v)
        nrm = np.sqrt(eng.inner(w, w))
        if not np.isfinite(nrm) or nrm == 0:
            break
        w /= nrm
        # converged: the direction no longer changes (up to its sign)
        done = 1.0 - abs(eng.inner(w, v)) < 1e-14
        v = w
        if done:
            break
    return v


def switch_branch(
    system,
    event: Event,
    amplitude: float,
    *,
    options: PathOptions | None = None,
    p_end: float | None = None,
    targets: Sequence[float] = (),
    stop: Callable[[State], bool] | None = None,
    on_state: Callable[[State], None] | None = None,
    sign: float = 1.0,
) -> Path:
    """Leave the bifurcation ``event`` along its critical mode and follow the new branch.

    The first state solves R = 0 with ⟨φ, x − x_b⟩ = ``sign``·``amplitude`` (φ the unit
    critical mode, x_b the bifurcation's state): the arclength corrector along the tangent
    (φ, 0) of a pitchfork's new branch. The path then goes on by :func:`follow`, away from
    the bifurcation.

    Raises
    ------
    PathFailure
        when the first state on the new branch does not converge.
    """
    opts = options or PathOptions()
    eng = _Engine(system, opts)
    b = event.state
    phi = event.mode if event.mode is not None else critical_mode(eng, b)
    phi = phi / np.sqrt(eng.inner(phi, phi))
    if sign < 0:
        phi = -phi
    try:
        x, p, it = eng.newton(b.x + amplitude * phi, b.p, (phi, 0.0, b.x, b.p, amplitude))
    except _NoConvergence as err:
        raise PathFailure(f"switching branch: {err}", b, Path(), b.p) from None
    first = eng.state(x, p, it, "switch", (phi, 0.0))
    path = follow(system, x, p, p_end=p_end, targets=targets, options=opts, stop=stop,
                  on_state=on_state, start=first,
                  direction=1.0 if first.tangent[1] >= 0 else -1.0)  # fmt: skip
    path.factorizations += eng.factorizations
    return path


def _root_ahead(s: State, sign: float) -> float | None:
    """The test function's Newton root from ``s``, where it lies ahead in p (None: none)."""
    if s.test is None:
        return None
    value, slope = s.test
    if slope == 0 or not np.isfinite(slope):
        return None
    root = s.p - value / slope
    return root if (root - s.p) * sign > 0 else None


def _locate_by_test(eng: _Engine, a: State, b: State, strategy) -> tuple[State, float] | None:
    """The root of the test function between ``a`` (before it: the test positive) and ``b``
    (past it: the test not positive, or more negative pivots than ``a``), by Newton steps on
    the test function from the bracket's side before the root (or from the side past it, where
    its own test is negative and nearer zero), kept inside the bracket (else the midpoint),
    each solved at fixed p: (the state nearest the root, the root), once a Newton step is
    within ``event_tol`` or the bracket is; None where a solve fails with the bracket still
    wider than ten tolerances."""
    tol = eng.opts.event_tol
    base = a.negative

    def past(s):
        return s.test[0] <= 0 or (s.negative is not None and base is not None
                                  and s.negative > base)  # fmt: skip

    before, after = a, b
    for _ in range(40):
        near = before
        if after.test[0] <= 0 and abs(after.test[0]) < abs(before.test[0]):
            near = after
        value, slope = near.test
        if slope != 0 and abs(value / slope) <= tol:
            return near, near.p - value / slope
        lo, hi = sorted((before.p, after.p))
        if hi - lo <= tol:
            # the bracket is narrow: its side's Newton root, where it lies in it, is nearer
            root = near.p - value / slope if slope != 0 else np.nan
            return near, root if lo - tol <= root <= hi + tol else 0.5 * (lo + hi)
        trial = near.p - value / slope if slope != 0 else np.nan
        # Newton's step, kept a tenth of the tolerance inside the bracket (a step that near
        # the bracket's side is the one converging on the root there); outside it, the midpoint
        if not lo + 0.1 * tol < trial < hi - 0.1 * tol:
            trial = 0.5 * (lo + hi)
        # solved from the bracket's side nearer the trial; where that fails, nearer that side
        for _cut in range(4):
            start = before if abs(trial - before.p) <= abs(trial - after.p) else after
            try:
                x, _, it = eng.step_to(start, trial, strategy)
                break
            except _NoConvergence:
                if hi - lo <= 10 * tol:
                    return near, 0.5 * (lo + hi)
                trial = 0.5 * (trial + start.p)
        else:
            return None
        s = eng.state(x, trial, it, "event", start.tangent)
        log.debug("root of the test function: p %.9g in [%.9g, %.9g], %d iterations, test %s, "
                  "negative %s", trial, lo, hi, it, s.test, s.negative)  # fmt: skip
        if past(s):
            after = s
        else:
            before = s
    return None


def _close_to_root(path: Path, s: State, sign: float, tol: float, window: float = 25.0):
    """The test function's root from ``s`` without a state past it, where its Newton step is
    short and its error, from the curvature of the test function by the last two slopes, a
    tenth of ``tol`` (None: not so close)."""
    root = _root_ahead(s, sign)
    if root is None or s.negative not in (0, None):
        return None
    delta = abs(root - s.p)
    if delta <= tol:
        return root
    earlier = [q for q in path.states[:-1] if q.test is not None and q.p != s.p]
    if not earlier or delta > window * tol:
        return None
    q = earlier[-1]
    curvature = (s.test[1] - q.test[1]) / (s.p - q.p)
    if abs(curvature) * delta**2 / (2 * abs(s.test[1])) <= 0.1 * tol:
        return root
    return None
