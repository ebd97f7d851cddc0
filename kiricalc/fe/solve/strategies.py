"""Newton strategies: how the engine's natural corrector solves R(x, p) = 0 at a fixed p.

A study picks one and hands it to :func:`kiricalc.fe.solve.engine.follow`:

- :class:`Newton`: full steps; the fastest where the guess is good (a path's predictor).
- :class:`LineSearch`: steps shortened until the energy falls (Armijo), an uphill direction
  reversed first: stays on a minimum's side of a saddle, as a minimiser must.
- :class:`Damped`: a Levenberg-Marquardt descent, (K + σI) dx = −R with σ raised until K + σI
  has no negative pivot and the energy falls, lowered after each full step: from a state that
  is no equilibrium (past a fold, where the sheet jumps) to the minimum it falls into. This is
  a trust-region method: σ sets the step's length, the energy's fall decides whether to trust
  it more.
- :class:`ProblemNewton`: the FE's own Newton (:func:`kiricalc.fe.solve.newton.newton`:
  contact pairing rounds, chord steps), for a :class:`~kiricalc.fe.solve.adapter.ProblemSystem`.

Each ``solve(engine, x, p)`` returns (x, p, iterations) or raises the engine's
no-convergence error, which makes the engine cut its step.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .engine import _NoConvergence

log = logging.getLogger(__name__)

__all__ = ["Newton", "LineSearch", "Damped", "ProblemNewton"]


def _finish(eng, x, p, r) -> bool:
    """Whether ``x`` is converged (and its pairing settled, where the system has one)."""
    if float(np.linalg.norm(r)) > eng.tol:
        return False
    return not eng.settle(x, p)


def _direction(eng, x, p):
    """The residual at (x, p) and the Newton step −K⁻¹R, its factor kept for the state's
    analysis; raises the engine's no-convergence error on a singular tangent."""
    r, K = eng.sys.tangent(x, p)
    try:
        F = eng.factor(K)
        dx = F.solve(-r)
    except RuntimeError as err:
        raise _NoConvergence(str(err)) from None
    eng.remember(x, p, F)
    return r, dx


@dataclass
class Newton:
    """Plain Newton: full steps, at most ``max_iter``."""

    max_iter: int = 25

    def solve(self, eng, x, p):
        x = np.array(x, dtype=float)
        eng.freeze(x, p)
        for it in range(self.max_iter + 1):
            r = eng.sys.residual(x, p)
            if not np.all(np.isfinite(r)):
                raise _NoConvergence("the residual is not finite")
            if _finish(eng, x, p, r):
                return x, p, it
            if it == self.max_iter:
                break
            _, dx = _direction(eng, x, p)
            x = x + dx
        raise _NoConvergence(f"no convergence in {self.max_iter} iterations")


@dataclass
class LineSearch:
    """Newton with an energy line search (Armijo, halving to ``min_alpha``); an uphill
    direction (an indefinite tangent) is reversed."""

    max_iter: int = 25
    min_alpha: float = 1.0 / 1024

    def solve(self, eng, x, p):
        x = np.array(x, dtype=float)
        eng.freeze(x, p)
        energy = eng.sys.energy(x, p)
        for it in range(self.max_iter + 1):
            r = eng.sys.residual(x, p)
            if _finish(eng, x, p, r):
                return x, p, it
            if it == self.max_iter:
                break
            r, dx = _direction(eng, x, p)
            slope = float(r @ dx)
            if slope > 0:
                dx, slope = -dx, -slope
            alpha = 1.0
            while True:
                trial = eng.sys.energy(x + alpha * dx, p)
                if np.isfinite(trial) and (
                    trial <= energy + 1e-4 * alpha * slope
                    # near convergence energy changes sink below round-off: the residual judges
                    or np.linalg.norm(eng.sys.residual(x + alpha * dx, p)) < np.linalg.norm(r)
                    and abs(slope) <= 1e-12 * max(abs(energy), 1e-300)
                ):
                    break
                alpha *= 0.5
                if alpha < self.min_alpha:
                    raise _NoConvergence(f"line search stalled at iteration {it + 1}")
            x, energy = x + alpha * dx, trial
        raise _NoConvergence(f"no convergence in {self.max_iter} iterations")


@dataclass
class Damped:
    """A Levenberg-Marquardt descent to a minimum (module text), at most ``max_iter``.

    ``max_move`` [the unknowns' unit] caps each step's largest component, and the system's
    pairing is then found afresh before every step (where it went stale): a jump that carries a
    surface far, toward another, meets the contact on the way instead of passing through it
    in one step unpaired."""

    max_iter: int = 200
    sigma0: float = 1e-3
    max_move: float | None = None

    def solve(self, eng, x, p):
        x = np.array(x, dtype=float)
        eng.freeze(x, p)
        energy = eng.sys.energy(x, p)
        sigma = 0.0
        for it in range(self.max_iter + 1):
            if self.max_move is not None and it > 0:
                eng.freeze(x, p)
                energy = eng.sys.energy(x, p)  # a new pairing has its own energy
            r, K = eng.sys.tangent(x, p)
            log.debug(
                "damped %d: residual %.3e, energy %.9e, sigma %.2e",
                it,
                float(np.linalg.norm(r)),
                energy,
                sigma,
            )
            if _finish(eng, x, p, r):
                return x, p, it
            if it == self.max_iter:
                break
            scale = _diagonal_scale(K)
            while True:
                F = eng.factor(_shifted(K, sigma * scale))
                if F.negative == 0:
                    break
                sigma = max(4.0 * sigma, self.sigma0)
            dx = F.solve(-r)
            if self.max_move is not None:
                largest = float(np.abs(dx).max())
                if largest > self.max_move:
                    dx = dx * (self.max_move / largest)
            trial = eng.sys.energy(x + dx, p)
            if np.isfinite(trial) and trial <= energy + 1e-4 * float(r @ dx):
                x, energy = x + dx, trial
                sigma = 0.25 * sigma if sigma > 1e-8 else 0.0
            else:
                sigma = max(16.0 * sigma, self.sigma0)
                if sigma > 1e12:
                    raise _NoConvergence(f"the damped step finds no descent at iteration {it}")
        raise _NoConvergence(f"no convergence in {self.max_iter} iterations")


def _diagonal_scale(K) -> float:
    d = K.diagonal() if hasattr(K, "diagonal") else np.diag(K)
    return float(np.mean(np.abs(d))) or 1.0


def _shifted(K, c: float):
    """K + c I, dense or sparse."""
    if c == 0.0:
        return K
    if isinstance(K, np.ndarray):
        return K + c * np.eye(K.shape[0])
    from scipy.sparse import identity

    return (K + c * identity(K.shape[0], format="csc")).tocsc()


@dataclass
class ProblemNewton:
    """The FE's Newton on a :class:`~kiricalc.fe.solve.adapter.ProblemSystem`'s Problem:
    energy line search, contact pairing rounds, chord steps, and ``damped`` descent; the
    options are :func:`kiricalc.fe.solve.newton.newton`'s."""

    max_iter: int = 25
    patience: int = 6
    damped: bool = False
    chord: float = 0.0
    chord_lead: float | None = None
    rtol: float | None = None  # the residual counted as zero (None: the system's)

    def solve(self, eng, x, p):
        from .newton import NewtonFailure, newton

        system = eng.sys
        system.set_parameter(p)
        u = system.problem.expand(x)
        try:
            rtol = system.rtol if self.rtol is None else self.rtol
            u, rep = newton(system.problem, u, max_iter=self.max_iter, rtol=rtol,
                            patience=self.patience, damped=self.damped, chord=self.chord,
                            chord_lead=self.chord_lead)  # fmt: skip
        except NewtonFailure as err:
            raise _NoConvergence(str(err)) from None
        eng.residual = rep.residual
        return system.problem.restrict(u), p, rep.iterations
