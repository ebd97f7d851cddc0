"""Linear solves of one Newton path: sparse LU of each tangent, the last factor kept.

The last factor serves the continuation's tangent predictor (du/dλ at the
converged state), which then costs a triangular solve instead of a factorisation.
Reusing old factors as GMRES preconditioners for new tangents was tried and
measured: along this path the tangent changes too much between Newton
iterations (a stale factor leaves 40-160 % of the residual), so GMRES needed
10-40 iterations and more factorisations were done, not fewer.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TangentSolver"]


class TangentSolver:
    """Solve K x = r for a sequence of symmetric tangents K.

    Parameters
    ----------
    rtol : float
        Required ‖K x − r‖ / ‖r‖ of an answer with diagonal pivots; else partial pivoting.

    Attributes
    ----------
    factorizations, solves : counters for reports
    """

    def __init__(self, rtol: float = 1e-8):
        self.rtol = rtol
        self._lu = None
        self.factorizations = 0
        self.solves = 0

    def solve_with_last_factor(self, r) -> np.ndarray | None:
        """The last factor applied to r (an approximate solve, e.g. for a predictor), or None."""
        return None if self._lu is None else self._lu.solve(r)

    def negative_pivots(self, K) -> int | None:
        """How many eigenvalues of the symmetric K are negative, or None when unknown.

        By Sylvester's law of inertia K = P L D Lᵀ Pᵀ has as many negative eigenvalues
        as D has negative entries; SuperLU in symmetric mode with diagonal pivots gives
        D as the diagonal of U. If it had to pivot off the diagonal (perm_r ≠ perm_c),
        the count is not available.
        """
        from scipy.sparse.linalg import splu

        self.factorizations += 1
        try:
            lu = splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True})
        except RuntimeError:  # exactly singular
            return None
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return None
        d = lu.U.diagonal()
        if not np.all(np.isfinite(d)):
            return None
        return int(np.sum(d < 0))

    def solve(self, K, r) -> np.ndarray:
        """x with ‖K x − r‖ ≤ rtol·‖r‖ (or SuperLU's best with partial pivoting).

        A minimum-degree ordering of Aᵀ + A with the diagonal pivots kept has 2-3x
        less fill than COLAMD with partial pivoting on these layered meshes. Near a
        bifurcation the tangent is indefinite and diagonal pivots can be unstable:
        the answer is checked, and redone with partial pivoting when it is not accurate.

        Raises
        ------
        RuntimeError
            when K is exactly singular (from SuperLU).
        """
        from scipy.sparse.linalg import splu

        self.solves += 1
        self.factorizations += 1
        self._lu = splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                        options={"SymmetricMode": True})
        x = self._lu.solve(r)
        if np.all(np.isfinite(x)) and np.linalg.norm(K @ x - r) <= self.rtol * np.linalg.norm(r):
            return x
        self.factorizations += 1
        self._lu = splu(K, permc_spec="COLAMD")
        return self._lu.solve(r)
