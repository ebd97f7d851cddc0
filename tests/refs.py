"""The paper's formulas in their textbook form, at 50 digits (mpmath), for test references.

Written from the paper directly (eqs. be1-be3, part1, eq50, rel, the Mooney-Rivlin
energy and stress), not from kiricalc's rearranged forms.
"""

import mpmath
import numpy as np
from mpmath import atan, mpf, sin, sqrt

mpmath.mp.dps = 50

WORST = {"rel": 0.0, "where": ""}


def assert_rel(got, ref, tol=1e-13, where=""):
    """Assert |got - ref| <= tol·|ref| elementwise, ref given as mpmath numbers."""
    got_arr = np.atleast_1d(np.asarray(got, dtype=float))
    refs = ref if isinstance(ref, (list, tuple)) else [ref]
    assert got_arr.size == len(refs), (got_arr.size, len(refs))
    for g, r in zip(got_arr, refs):
        r = mpmath.mpf(r)
        if r == 0:
            assert g == 0, (where, g)
            continue
        err = float(abs((mpmath.mpf(float(g)) - r) / r))
        if err > WORST["rel"]:
            WORST["rel"], WORST["where"] = err, where
        assert err <= tol, f"{where}: got {g!r}, ref {mpmath.nstr(r, 20)}, rel err {err:.3e}"


F = mpf


def W(C1, C2, eps):
    lam = 1 + F(eps)
    return F(C1) * (2 * lam**2 + lam**-4 - 3) + F(C2) * (lam**4 + 2 * lam**-2 - 3)


def sigma(C1, C2, eps):
    lam = 1 + F(eps)
    return 2 * F(C1) * (lam**2 - lam**-4) - 2 * F(C2) * (lam**-2 - lam**4)


def zbar(Es, ts, Ek, tk):
    Es, ts, Ek, tk = map(F, (Es, ts, Ek, tk))
    return (tk * (tk / 2 + ts) + (Es / Ek) * ts * (ts / 2)) / (tk + (Es / Ek) * ts)


def D_bi(Es, ts, Ek, tk, n=1, nu=0.5):
    Es, ts, Ek, tk, n, nu = map(F, (Es, ts, Ek, tk, n, nu))
    z = zbar(Es, ts, Ek, tk)
    cov = (
        Ek * (tk**3 / 12 + tk * (tk / 2 + ts - z) ** 2) + Es * (ts**3 / 12 + ts * (ts / 2 - z) ** 2)
    ) / (1 - nu**2)
    return n * cov + (1 - n) * Es * ts**3 / 12 / (1 - nu**2)


def D_tri(Es, ts, Ek, tk, n=1, nu=0.5):
    Es, ts, Ek, tk, n, nu = map(F, (Es, ts, Ek, tk, n, nu))
    cov = (2 * Ek * (tk**3 / 12 + tk * (tk / 2 + ts / 2) ** 2) + Es * ts**3 / 12) / (1 - nu**2)
    return n * cov + (1 - n) * Es * ts**3 / 12 / (1 - nu**2)


def kappa(Cs, D, eps):
    eps = F(eps)
    return sqrt(F(Cs) / F(D)) * eps / (1 + eps)


def pyramid(x):
    return sin(atan(F(x) / 4)) / 2


def E_mr(C1, C2):
    return 6 * (F(C1) + F(C2))
