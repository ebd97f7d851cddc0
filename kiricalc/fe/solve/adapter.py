"""A :class:`~kiricalc.fe.solve.newton.Problem` as the engine's
:class:`~kiricalc.fe.solve.engine.System`.

The engine's unknowns are the Problem's reduced ones, q (u = T q: mirror ties and held dofs
already applied), so that its tangent is the reduced, symmetric one whose inertia decides
stability. The parameter is whatever ``set_parameter`` puts into the terms: the pre-stretch,
an actuator's prescribed displacement, a load factor. The factorisations are the Problem's
own (PARDISO where available, with its inertia), and so are counted with the rest of a
study's.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .newton import Problem

__all__ = ["ProblemSystem"]


class _Kept:
    """The factor Newton left in the Problem's solver (its inertia as counted then)."""

    def __init__(self, problem: Problem):
        self.negative = problem.linear.negative
        self._linear = problem.linear
        self._count = problem.linear.factorizations

    def valid(self) -> bool:
        """Whether the solver still holds this factor (no factorisation since)."""
        return self._linear.factorizations == self._count

    def solve(self, b):
        return self._linear.solve_with_last_factor(b)


class _LastFactor:
    """The Problem's last factor as an engine factor (valid until the next factorisation).

    Near a limit point or a bifurcation K is nearly singular, and a symmetric indefinite
    factorisation perturbs its smallest pivots (PARDISO): each solve is refined against K
    itself until it is accurate to the solver's tolerance, as the bordered solve that passes a
    limit point needs."""

    def __init__(self, problem: Problem, K):
        problem.factored_state = None  # not the factor of a state Newton knows
        self.negative = problem.linear.factor(K)
        self._linear = problem.linear
        self._K = K
        self._count = problem.linear.factorizations

    def valid(self) -> bool:
        """Whether the solver still holds this factor (no factorisation since)."""
        return self._linear.factorizations == self._count

    def solve(self, b):
        x = self._linear.solve_with_last_factor(b)
        bound = self._linear.rtol * float(np.linalg.norm(b))
        for _ in range(4):
            if not np.all(np.isfinite(x)):
                break
            res = b - self._K @ x
            if float(np.linalg.norm(res)) <= bound:
                break
            x = x + self._linear.solve_with_last_factor(res)
        return x


class ProblemSystem:
    """The Problem's energy, residual and tangent on its unknowns, in one scalar parameter.

    Parameters
    ----------
    problem : Problem
    set_parameter : callable(p) that puts the parameter into the problem's terms
    rtol : the residual counted as zero, relative to the problem's force scale
    symmetrize : optional callable(u) -> u, a linear projection of dof vectors onto the states
        the path keeps (the mid-plane mirror's even part, say): the engine's ``project``

    The inner product is the mean over the unknowns, q·q'/n: a path's arclength is then the
    root-mean-square displacement [m], of the size of a pushed displacement or of λ − 1 times
    a length, whatever the mesh.
    """

    def __init__(self, problem: Problem, set_parameter: Callable[[float], None], *,
                 rtol: float = 1e-9, symmetrize=None):  # fmt: skip
        self.problem = problem
        if symmetrize is not None:
            self.project = lambda q: problem.restrict(symmetrize(problem.expand(q)))
        self._set = set_parameter
        self._p: float | None = None
        self.rtol = rtol
        self.tolerance = rtol * problem.force_scale

    def set_parameter(self, p: float):
        if p != self._p:
            self._set(float(p))
            self._p = float(p)

    def u(self, q) -> np.ndarray:
        """The dof vector of the unknowns ``q``."""
        return self.problem.expand(q)

    def q(self, u) -> np.ndarray:
        """The unknowns of the dof vector ``u``."""
        return self.problem.restrict(u)

    def residual(self, q, p):
        self.set_parameter(p)
        return self.problem.residual(self.problem.expand(q))

    def tangent(self, q, p):
        self.set_parameter(p)
        return self.problem.residual_tangent(self.problem.expand(q))

    def energy(self, q, p) -> float:
        self.set_parameter(p)
        return float(self.problem.energy(self.problem.expand(q)))

    def factor(self, K):
        return _LastFactor(self.problem, K)

    def reuse_factor(self, q, p, tol: float):
        """The factor the FE's Newton left, where it is K's own at a state within ``tol``
        (relative to the length scale) of ``q`` at this parameter; else None."""
        ref = self.problem.factored_state
        if ref is None or self.problem.linear.negative is None or p != self._p:
            return None
        u = self.problem.expand(q)
        if np.abs(u - ref).max() > tol * self.problem.length_scale:
            return None
        return _Kept(self.problem)

    def inner(self, a, b) -> float:
        return float(np.dot(a, b)) / max(len(a), 1)

    def dp(self, q, p):
        """∂R/∂p by a central difference, the parameter put back at p after it (the engine's own
        difference would leave it at p − h, and the factor Newton left would no longer count
        as this state's: :meth:`reuse_factor`)."""
        h = 1e-7 * max(1.0, abs(p))
        u = self.problem.expand(q)
        self.set_parameter(p + h)
        up = self.problem.residual(u)
        self.set_parameter(p - h)
        down = self.problem.residual(u)
        self.set_parameter(p)
        return (up - down) / (2 * h)

    def freeze(self, q, p):
        if self.problem.pairs:
            self.set_parameter(p)
            u = self.problem.expand(q)
            if self.problem.stale(u):
                self.problem.freeze(u)

    def settle(self, q, p) -> bool:
        """Find the pairing afresh at a converged ``q`` (where the surfaces moved enough);
        True where it changed, and the corrector goes on with it."""
        if not self.problem.pairs:
            return False
        self.set_parameter(p)
        u = self.problem.expand(q)
        return bool(self.problem.stale(u) and self.problem.freeze(u))
