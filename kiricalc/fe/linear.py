"""Linear solves of one Newton path: a sparse factorisation of each symmetric tangent.

Two back ends, picked by name (``solver=``, ``--solver``, or the environment variable
``KIRICALC_SOLVER``):

- ``pardiso``: MKL PARDISO through ``pypardiso`` (x86-64), symmetric indefinite (mtype −2) on
  the upper triangle. The symbolic analysis is kept while the sparsity pattern stays the same,
  so a Newton iteration pays for the numerical factorisation only. Its inertia (how many
  negative pivots) comes with every factorisation.
- ``superlu``: scipy's SuperLU, symmetric mode with diagonal pivots on a minimum-degree
  ordering of Aᵀ + A, redone with partial pivoting when the answer is not accurate. Its
  inertia is known only when it kept the diagonal pivots.

``auto`` (the default) takes PARDISO where it imports and SuperLU elsewhere.

PARDISO runs in MKL's conditional numerical reproducibility mode (``MKL_CBWR=AUTO`` unless the
environment sets it otherwise): without it the order of its threads' floating-point sums
varies from run to run, and Newton's path past a bifurcation is sensitive enough to round-off
that a repeated check could take a different number of iterations and differ in the tenth
digit. With it a check repeated on the same machine repeats bit for bit.

The last factor is kept: it serves the continuation's predictor (du/dλ at a converged state)
and the shift-invert eigen-solves of :mod:`kiricalc.fe.stability` at the cost of triangular
solves. Reusing old factors as GMRES preconditioners for new tangents was tried: along this
path the tangent changes too much between Newton iterations (a stale factor leaves 40-160 %
of the residual), so GMRES needed 10-40 iterations and more factorisations, not fewer.
"""

from __future__ import annotations

import glob
import os
import sys

import numpy as np

__all__ = ["TangentSolver", "SOLVERS", "solver_name", "pardiso_available"]

#: the names a solver may be asked for by
SOLVERS = ("auto", "pardiso", "superlu")
_ENV = "KIRICALC_SOLVER"


def pardiso_available() -> bool:
    """Whether MKL PARDISO can be loaded here (pypardiso and its MKL runtime installed)."""
    try:
        _pardiso_module()
    except (ImportError, OSError):
        return False
    return True


def _pardiso_module():
    # pypardiso looks for MKL with ctypes.util.find_library, which runs a compiler and costs
    # about 90 ms per solver object; the runtime that the mkl wheel installs lies in sys.prefix
    # read by MKL when it loads (module text)
    os.environ.setdefault("MKL_CBWR", "AUTO")
    if "PYPARDISO_MKL_RT" not in os.environ:
        found = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
        if found:
            os.environ["PYPARDISO_MKL_RT"] = found[0]
    import pypardiso

    pypardiso.PyPardisoSolver(mtype=-2)  # raises ImportError when MKL cannot be loaded
    return pypardiso


def solver_name(solver: str | None = None) -> str:
    """The back end that ``solver`` (default: ``$KIRICALC_SOLVER``, else "auto") resolves to.

    Examples
    --------
    >>> solver_name("superlu")
    'superlu'
    >>> solver_name("auto") in ("pardiso", "superlu")
    True
    """
    from ..config import solver as configured

    name = solver if solver is not None else configured() or "auto"
    if name not in SOLVERS:
        where = "argument 'solver'" if solver is not None else f"environment variable {_ENV}"
        raise ValueError(f"{where} must be one of {list(SOLVERS)}; got {name!r}")
    if name == "auto":
        return "pardiso" if pardiso_available() else "superlu"
    if name == "pardiso" and not pardiso_available():
        raise ValueError(
            "solver 'pardiso' needs pypardiso and MKL (x86-64: pip install pypardiso); "
            "use 'superlu' or 'auto'"
        )
    return name


class _SuperLUFactor:
    """A SuperLU factor of a symmetric K; ``negative`` its inertia when diagonal pivots held."""

    def __init__(self, K, rtol):
        from scipy.sparse.linalg import splu

        self.K = K
        self.lu = splu(
            K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
        self.negative = None
        self.diagonal = np.array_equal(self.lu.perm_r, self.lu.perm_c)
        if self.diagonal:
            d = self.lu.U.diagonal()
            if np.all(np.isfinite(d)):
                self.negative = int(np.sum(d < 0))
        self.rtol = rtol

    def solve(self, r):
        return self.lu.solve(r)


class _Pardiso:
    """MKL PARDISO, real symmetric indefinite, with the analysis kept per sparsity pattern."""

    def __init__(self):
        self._solver = _pardiso_module().PyPardisoSolver(mtype=-2)
        self._pattern = None  # (indptr, indices) of the full matrix last analysed
        self._upper = None  # positions of its upper-triangle entries in K.data
        self._ia = self._ja = None
        self._a = None
        self.analyses = 0
        self.negative = None
        self.perturbed = 0

    def _same_pattern(self, K):
        p = self._pattern
        return p is not None and (
            p[1] is K.indices
            or (
                p[0].shape == K.indptr.shape
                and p[1].shape == K.indices.shape
                and np.array_equal(p[0], K.indptr)
                and np.array_equal(p[1], K.indices)
            )
        )

    def _call(self, phase, b):
        import ctypes

        s = self._solver
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        s._mkl_pardiso(
            s.pt.ctypes.data_as(ctypes.POINTER(s._pt_type[0])),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(-2)),
            ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(len(self._ia) - 1)),
            self._a.ctypes.data_as(f64),
            self._ia.ctypes.data_as(i32),
            self._ja.ctypes.data_as(i32),
            s.perm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
            s.iparm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(0)),
            b.ctypes.data_as(f64),
            x.ctypes.data_as(f64),
            ctypes.byref(err),
        )
        if err.value != 0:
            raise RuntimeError(f"PARDISO error {err.value} in phase {phase}")
        return x

    def factor(self, K):
        """Factor the symmetric K (CSR or CSC with sorted indices; the two coincide)."""
        if not self._same_pattern(K):
            n = K.shape[0]
            rows = np.repeat(np.arange(n), np.diff(K.indptr))
            upper = np.flatnonzero(K.indices >= rows)
            # PARDISO's symmetric modes need every diagonal entry stored, a zero one too
            has_diagonal = np.zeros(n, dtype=bool)
            has_diagonal[rows[upper][K.indices[upper] == rows[upper]]] = True
            missing = np.flatnonzero(~has_diagonal)
            r = np.r_[rows[upper], missing]
            c = np.r_[K.indices[upper], missing]
            order = np.lexsort((c, r))
            self._slots = np.argsort(order)[: len(upper)]  # where K's upper entries go
            self._upper = upper
            self._ia = np.r_[0, np.cumsum(np.bincount(r, minlength=n))].astype(np.int32) + 1
            self._ja = c[order].astype(np.int32) + 1  # PARDISO counts from 1
            self._a = np.zeros(len(r))
            self._a[self._slots] = K.data[upper]
            if self._pattern is not None:
                self._call(-1, np.zeros(n))  # release the old analysis
            self._solver.iparm[:] = 0  # PARDISO's defaults
            self._call(11, np.zeros(n))
            # the analysis wrote the defaults it chose into iparm (iparm[0] = 1: use them); of
            # those, iterative refinement after every solve (iparm[7] = 2) is dropped for
            # refinement only where pivots were perturbed (0): solve() checks each answer's
            # residual and refines itself, and the two steps tripled a back-solve's cost
            self._solver.iparm[7] = 0
            self._pattern = (K.indptr.copy(), K.indices)
            self.analyses += 1
        else:
            self._a[self._slots] = K.data[self._upper]
        self._call(22, np.zeros(K.shape[0]))
        self.negative = int(self._solver.iparm[22])
        self.perturbed = int(self._solver.iparm[13])
        return self

    def solve(self, r):
        return self._call(33, np.ascontiguousarray(r, dtype=float))

    def release(self):
        if self._pattern is not None:
            self._call(-1, np.zeros(len(self._ia) - 1))
            self._pattern = None


class TangentSolver:
    """Solve K x = r for a sequence of symmetric tangents K.

    Parameters
    ----------
    solver : {"auto", "pardiso", "superlu"}, optional
        The back end (module text); default ``$KIRICALC_SOLVER`` or "auto".
    rtol : float
        Required ‖K x − r‖ / ‖r‖ of an answer; a less accurate one is refined, then redone
        with SuperLU's partial pivoting.

    Attributes
    ----------
    name : the back end in use, "pardiso" or "superlu"
    factorizations, solves, analyses, fallbacks : counters for reports (fallbacks: answers
        redone with partial pivoting)
    negative : negative eigenvalues of the last factored tangent (None: unknown)

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> K = sp.diags([[-1.0] * 3, [2.0] * 4, [-1.0] * 3], [-1, 0, 1], format="csc")
    >>> s = TangentSolver("superlu")
    >>> s.solve(K, np.ones(4)).round(12).tolist()
    [2.0, 3.0, 3.0, 2.0]
    >>> s.negative, s.factorizations
    (0, 1)
    """

    def __init__(self, solver: str | None = None, rtol: float = 1e-8):
        self.name = solver_name(solver)
        self.rtol = rtol
        self._pardiso = _Pardiso() if self.name == "pardiso" else None
        self._factor = None
        self.factorizations = 0
        self.solves = 0
        self.fallbacks = 0
        self.negative = None

    @property
    def analyses(self) -> int:
        return self._pardiso.analyses if self._pardiso is not None else self.factorizations

    def factor(self, K):
        """Factor K and keep it; returns the number of negative eigenvalues (None: unknown).

        By Sylvester's law of inertia K = P L D Lᵀ Pᵀ has as many negative eigenvalues as D
        has negative entries: PARDISO reports them with the factor, SuperLU's symmetric mode
        leaves D on the diagonal of U when it kept the diagonal pivots.

        Raises
        ------
        RuntimeError
            when K is exactly singular (SuperLU) or the factorisation fails.
        """
        self.factorizations += 1
        if self._pardiso is not None:
            self._factor = self._pardiso.factor(K)
        else:
            self._factor = _SuperLUFactor(K, self.rtol)
        self.negative = self._factor.negative
        return self.negative

    def negative_pivots(self, K) -> int | None:
        """How many eigenvalues of the symmetric K are negative (a factorisation), or None."""
        try:
            return self.factor(K)
        except RuntimeError:  # exactly singular
            self.negative = None
            return None

    def solve_with_last_factor(self, r) -> np.ndarray | None:
        """The last factor applied to r (an approximate solve, e.g. for a predictor), or None."""
        return None if self._factor is None else self._factor.solve(r)

    def solve(self, K, r) -> np.ndarray:
        """x with ‖K x − r‖ ≤ rtol·‖r‖: factor K, solve, check.

        Near a bifurcation the tangent is indefinite and pivots can be unstable (SuperLU's
        diagonal ones; PARDISO's perturbed ones): an inaccurate answer gets two steps of
        iterative refinement with the same factor, then SuperLU with partial pivoting.

        Raises
        ------
        RuntimeError
            when K is exactly singular.
        """
        self.solves += 1
        self.factor(K)
        x = self._factor.solve(r)
        bound = self.rtol * np.linalg.norm(r)
        for _ in range(2):
            if not np.all(np.isfinite(x)):
                break
            res = r - K @ x
            if np.linalg.norm(res) <= bound:
                return x
            x = x + self._factor.solve(res)
        if np.all(np.isfinite(x)) and np.linalg.norm(r - K @ x) <= bound:
            return x
        from scipy.sparse.linalg import splu

        self.factorizations += 1
        self.fallbacks += 1
        lu = splu(K.tocsc(), permc_spec="COLAMD")
        self._factor = _SuperLUFactor.__new__(_SuperLUFactor)
        self._factor.lu, self._factor.negative = lu, None
        self.negative = None
        return lu.solve(r)
