"""The tangent solver on both back ends: accurate answers, the kept factor, inertia, fallbacks."""

import numpy as np
import pytest
import scipy.sparse as sp

from kiricalc.fe.linear import SOLVERS, TangentSolver, pardiso_available, solver_name

BACKENDS = ["superlu"] + (["pardiso"] if pardiso_available() else [])


def _laplacian(n):
    return sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")


@pytest.mark.parametrize("backend", BACKENDS)
def test_solves_to_the_tolerance_and_keeps_its_factor(backend):
    K = _laplacian(50)
    r = np.linspace(1.0, 2.0, 50)
    s = TangentSolver(backend)
    assert s.name == backend and s.solve_with_last_factor(r) is None
    x = s.solve(K, r)
    assert np.linalg.norm(K @ x - r) <= 1e-12 * np.linalg.norm(r)
    assert np.allclose(s.solve_with_last_factor(r), x, rtol=0, atol=1e-12 * np.abs(x).max())
    assert (s.solves, s.factorizations) == (1, 1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_indefinite_matrix_with_zero_diagonal_is_solved(backend):
    # [[0, 1], [1, 0]] blocks: diagonal pivots are zero, the matrix is regular
    K = sp.kron(sp.eye(5), sp.csc_matrix([[0.0, 1.0], [1.0, 0.0]]), format="csc")
    r = np.arange(1.0, 11.0)
    s = TangentSolver(backend)
    x = s.solve(K, r)
    assert np.linalg.norm(K @ x - r) <= 1e-12 * np.linalg.norm(r)
    assert s.factorizations >= 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_negative_pivots_count_the_negative_eigenvalues(backend):
    # a shifted 1D Laplacian: eigenvalues 2 − 2cos(kπ/(n+1)) − shift, counted independently
    n = 60
    s = TangentSolver(backend)
    for shift in (-0.5, 0.3, 1.1, 2.5):
        K = (_laplacian(n) - shift * sp.eye(n)).tocsc()
        expected = int(np.sum(2 - 2 * np.cos(np.arange(1, n + 1) * np.pi / (n + 1)) < shift))
        assert s.negative_pivots(K) == expected == s.negative


def test_superlu_inertia_unknown_when_the_diagonal_cannot_pivot():
    K = sp.kron(sp.eye(3), sp.csc_matrix([[0.0, 1.0], [1.0, 0.0]]), format="csc")
    assert TangentSolver("superlu").negative_pivots(K) is None


@pytest.mark.skipif(not pardiso_available(), reason="PARDISO (pypardiso, MKL) not installed")
def test_pardiso_keeps_its_analysis_while_the_pattern_holds():
    s = TangentSolver("pardiso")
    K = _laplacian(40)
    for shift in (0.0, 0.1, 0.2):
        s.solve((K + shift * sp.eye(40)).tocsc(), np.ones(40))
    assert (s.analyses, s.factorizations) == (1, 3)
    # a new pattern (a wider band) is analysed again, and the answer is still exact
    K2 = (K + sp.diags([0.1 * np.ones(38)] * 2, [-2, 2])).tocsc()
    x = s.solve(K2, np.ones(40))
    assert s.analyses == 2 and np.linalg.norm(K2 @ x - 1.0) < 1e-12 * np.sqrt(40)


def test_solver_names_and_the_environment(monkeypatch):
    assert SOLVERS == ("auto", "pardiso", "superlu")
    assert solver_name("superlu") == "superlu"
    assert solver_name("auto") == ("pardiso" if pardiso_available() else "superlu")
    monkeypatch.setenv("KIRICALC_SOLVER", "superlu")
    assert solver_name() == "superlu" and TangentSolver().name == "superlu"
    monkeypatch.setenv("KIRICALC_SOLVER", "mumps")
    with pytest.raises(ValueError, match="environment variable KIRICALC_SOLVER must be one of"):
        solver_name()
    with pytest.raises(ValueError, match="argument 'solver' must be one of .*; got 'umfpack'"):
        TangentSolver("umfpack")
