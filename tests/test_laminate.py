import mpmath
import numpy as np
import pytest
import refs
from hypothesis import given, settings
from hypothesis import strategies as st
from refs import assert_rel

import kiricalc as k

ES, TS, EK, TK = 142.8e3, 1.1e-3, 614.4e3, 1.6e-3

# hard cases: modulus ratios E_s/E_k 1e-8 .. 1e8, t_s down to 1e-9 m, n down to 1e-12 and 0, 1
CASES = [
    (ES, TS, EK, TK, 1.0),
    (ES, TS, EK, TK, 0.5),
    (ES, TS, EK, TK, 0.0),
    (ES, TS, EK, TK, 1e-12),
    (ES, TS, 1099.2e3, 1.4e-3, 0.3),
    (1e-3, TS, 1e5, TK, 1.0),
    (1e13, TS, 1e5, TK, 1.0),  # E_s/E_k = 1e-8, 1e8
    (1e-3, TS, 1e5, TK, 1e-12),
    (1e13, TS, 1e5, TK, 1e-12),
    (ES, 1e-9, EK, TK, 1.0),
    (ES, 1e-9, EK, TK, 0.7),
    (ES, TS, EK, 1e-9, 1.0),
    (ES, 1e-9, EK, 1e-9, 0.5),
    (2e6, 3e-3, 1e4, 2e-5, 0.25),
]


@pytest.mark.parametrize("case", CASES)
def test_bilayer_trilayer_match_paper_forms(case):
    Es, ts, Ek, tk, n = case
    assert_rel(
        k.bending_stiffness_bilayer(Es, ts, Ek, tk, n),
        refs.D_bi(Es, ts, Ek, tk, n),
        where=f"D_bi {case}",
    )
    assert_rel(
        k.bending_stiffness_trilayer(Es, ts, Ek, tk, n),
        refs.D_tri(Es, ts, Ek, tk, n),
        where=f"D_tri {case}",
    )
    assert_rel(k.neutral_axis(Es, ts, Ek, tk), refs.zbar(Es, ts, Ek, tk), where=f"zbar {case}")


@pytest.mark.parametrize("case", CASES)
def test_excess_and_rho_keep_precision(case):
    Es, ts, Ek, tk, n = case
    Dt, Db = refs.D_tri(Es, ts, Ek, tk, n), refs.D_bi(Es, ts, Ek, tk, n)
    assert_rel(k.trilayer_excess_stiffness(Es, ts, Ek, tk, n), Dt - Db, where=f"dD {case}")
    rho, rm1 = k.stiffness_ratio_sqrt(Es, ts, Ek, tk, n)
    assert_rel(rho, mpmath.sqrt(Dt / Db), where=f"rho {case}")
    assert_rel(rm1, mpmath.sqrt(Dt / Db) - 1, where=f"rho-1 {case}")


@pytest.mark.parametrize("nu", [0.5, 0.3, 0.0, -0.9])
def test_poisson_factor(nu):
    assert_rel(
        k.bending_stiffness_bilayer(ES, TS, EK, TK, 0.4, nu), refs.D_bi(ES, TS, EK, TK, 0.4, nu)
    )
    assert_rel(
        k.membrane_stiffness(ES, TS, nu),
        mpmath.mpf(ES) * mpmath.mpf(TS) / (1 - mpmath.mpf(nu) ** 2),
    )


def _clt_reference(E, t):
    """D − B²/A of classical laminate theory, at 50 digits, by direct integration."""
    E = [mpmath.mpf(x) for x in E]
    t = [mpmath.mpf(x) for x in t]
    z0, A, B, D = mpmath.mpf(0), 0, 0, 0
    for e, h in zip(E, t):
        z1 = z0 + h
        q = e / (1 - mpmath.mpf(1) / 4)
        A += q * (z1 - z0)
        B += q * (z1**2 - z0**2) / 2
        D += q * (z1**3 - z0**3) / 3
        z0 = z1
    return D - B * B / A


def test_laminate_reduces_to_bilayer_and_trilayer():
    assert_rel(k.laminate_stiffness([ES, EK], [TS, TK]), refs.D_bi(ES, TS, EK, TK), where="CLT=bi")
    assert_rel(
        k.laminate_stiffness([EK, ES, EK], [TK, TS, TK]),
        refs.D_tri(ES, TS, EK, TK),
        where="CLT=tri",
    )


@pytest.mark.parametrize(
    "E,t",
    [
        ([1e5, 2e6, 3e4, 7e5], [1e-3, 2e-4, 3e-3, 5e-4]),
        ([1e5, 1e-3, 1e13], [1.0, 1e-9, 1e-9]),  # thick bottom, two very thin tops
        ([5e5], [2e-3]),
    ],
)
def test_laminate_general_stack(E, t):
    assert_rel(k.laminate_stiffness(E, t), _clt_reference(E, t), where=f"CLT {len(E)} layers")


def test_laminate_broadcasts():
    ts = np.array([1e-3, 2e-3, 3e-3])
    got = k.laminate_stiffness([EK, ES, EK], [TK, ts, TK])
    assert got.shape == (3,)
    assert_rel(got, [refs.D_tri(ES, x, EK, TK) for x in ts])


def test_thin_substrate_limit_is_eight():
    # D_tri/D_bi -> 8 as t_s -> 0 for any n > 0 (docs/theory.md, errata), and 8 is not an upper
    # bound
    for n in (1.0, 0.5, 0.01):
        r = k.bending_stiffness_trilayer(ES, 1e-12, EK, TK, n) / k.bending_stiffness_bilayer(
            ES, 1e-12, EK, TK, n
        )
        assert abs(r - 8.0) < 1e-7
    ts = np.geomspace(1e-5, 1e-2, 400)
    ratio = k.bending_stiffness_trilayer(ES, ts, EK, TK) / k.bending_stiffness_bilayer(
        ES, ts, EK, TK
    )
    assert 9.0 < ratio.max() < 9.2


@given(
    st.floats(1e-6, 1e-1),
    st.floats(1e-6, 1e-1),
    st.floats(1e3, 1e8),
    st.floats(1e3, 1e8),
    st.floats(0.0, 1.0),
    st.floats(0.1, 100.0),
)
@settings(max_examples=80, deadline=None)
def test_length_scaling_and_ordering(ts, tk, Es, Ek, n, scale):
    D1 = k.bending_stiffness_trilayer(Es, ts, Ek, tk, n)
    D2 = k.bending_stiffness_trilayer(Es, ts * scale, Ek, tk * scale, n)
    assert D2 == pytest.approx(D1 * scale**3, rel=1e-13)
    b1 = k.bending_stiffness_bilayer(Es, ts, Ek, tk, n)
    assert b1 * scale**3 == pytest.approx(
        k.bending_stiffness_bilayer(Es, ts * scale, Ek, tk * scale, n), rel=1e-13
    )
    assert D1 >= b1  # a second kirigami layer never softens the stack
    z = k.neutral_axis(Es, ts, Ek, tk)
    assert ts / 2 <= z <= ts + tk / 2


@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
@settings(max_examples=50, deadline=None)
def test_monotone_in_coverage(n1, n2):
    lo, hi = sorted((n1, n2))
    assert k.bending_stiffness_trilayer(ES, TS, EK, TK, lo) <= k.bending_stiffness_trilayer(
        ES, TS, EK, TK, hi
    )
    assert k.stiffness_ratio_sqrt(ES, TS, EK, TK, lo)[0] <= k.stiffness_ratio_sqrt(
        ES, TS, EK, TK, hi
    )[0] * (1 + 1e-15)


def test_paper_table_ratio_range():
    # docs/theory.md, errata: D_tri/D_bi is 7.8-10.9 for the paper's table, not "about 3"
    for mat in ("kg", "kw"):
        kir = k.preset(mat)
        r = k.bending_stiffness_trilayer(
            ES, TS, kir.E, kir.thickness
        ) / k.bending_stiffness_bilayer(ES, TS, kir.E, kir.thickness)
        assert 7.8 <= r <= 10.9
