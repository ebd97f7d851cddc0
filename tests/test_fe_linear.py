"""The tangent solver: accurate answers, the kept factor, and the fallback on bad pivots."""

import numpy as np
import scipy.sparse as sp

from kiricalc.fe.linear import TangentSolver


def _laplacian(n):
    return sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")


def test_solves_to_the_tolerance_and_keeps_its_factor():
    K = _laplacian(50)
    r = np.linspace(1.0, 2.0, 50)
    s = TangentSolver()
    assert s.solve_with_last_factor(r) is None
    x = s.solve(K, r)
    assert np.linalg.norm(K @ x - r) <= 1e-12 * np.linalg.norm(r)
    assert np.allclose(s.solve_with_last_factor(r), x, rtol=0, atol=1e-12 * np.abs(x).max())
    assert (s.solves, s.factorizations) == (1, 1)


def test_indefinite_matrix_with_zero_diagonal_falls_back_to_partial_pivoting():
    # [[0, 1], [1, 0]] blocks: diagonal pivots are zero, the matrix is regular
    K = sp.kron(sp.eye(5), sp.csc_matrix([[0.0, 1.0], [1.0, 0.0]]), format="csc")
    r = np.arange(1.0, 11.0)
    s = TangentSolver()
    x = s.solve(K, r)
    assert np.linalg.norm(K @ x - r) <= 1e-12 * np.linalg.norm(r)
    assert s.factorizations >= 1


def test_negative_pivots_count_the_negative_eigenvalues():
    # a shifted 1D Laplacian: eigenvalues 2 − 2cos(kπ/(n+1)) − shift, counted independently
    n = 60
    for shift in (-0.5, 0.3, 1.1, 2.5):
        K = (_laplacian(n) - shift * sp.eye(n)).tocsc()
        expected = int(np.sum(2 - 2 * np.cos(np.arange(1, n + 1) * np.pi / (n + 1)) < shift))
        assert TangentSolver().negative_pivots(K) == expected


def test_negative_pivots_unknown_when_the_diagonal_cannot_pivot():
    K = sp.kron(sp.eye(3), sp.csc_matrix([[0.0, 1.0], [1.0, 0.0]]), format="csc")
    assert TangentSolver().negative_pivots(K) is None
