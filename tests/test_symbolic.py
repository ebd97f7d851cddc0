"""The sympy derivations agree with the numeric closed form at random points."""

import mpmath as mp
import numpy as np
import pytest

import kiricalc as k
from kiricalc import symbolic as sym

rng = np.random.default_rng(20261213)
POINTS = [
    dict(
        E_s=10 ** rng.uniform(3, 7),
        t_s=10 ** rng.uniform(-5, -2),
        E_k=10 ** rng.uniform(3, 7),
        t_k=10 ** rng.uniform(-5, -2),
        n=rng.uniform(0, 1),
        nu=rng.uniform(-0.9, 0.5),
    )
    for _ in range(5)
]


@pytest.mark.parametrize("p", POINTS)
def test_stiffness_derivations(p):
    lam_ = dict(E_s=p["E_s"], t_s=p["t_s"], E_k=p["E_k"], t_k=p["t_k"])
    assert sym.derive("neutral_axis").evaluate(**lam_) == pytest.approx(
        k.neutral_axis(**lam_), rel=1e-13
    )
    assert sym.derive("bilayer").evaluate(**p) == pytest.approx(
        k.bending_stiffness_bilayer(**p), rel=1e-13
    )
    assert sym.derive("trilayer").evaluate(**p) == pytest.approx(
        k.bending_stiffness_trilayer(**p), rel=1e-13
    )


@pytest.mark.parametrize("lam", [1.0001, 1.3, 2.7])
def test_stress_and_balance(lam):
    assert sym.derive("stress").evaluate(
        C_1=-2.6e3, C_2=185.8e3, **{"lambda": lam}
    ) == pytest.approx(k.mr_stress(-2.6e3, 185.8e3, lam=lam), rel=1e-13)
    assert sym.derive("balance").evaluate(C_s=209.0, D=3e-3, epsilon=lam - 1) == pytest.approx(
        k.curvature(209.0, 3e-3, lam=lam), rel=1e-13
    )


@pytest.mark.parametrize("x", [0.1, 4.0, 37.0])
def test_shape_derivations(x):
    assert sym.derive("pyramid").evaluate(kappa=x, L=1.0) == pytest.approx(
        k.height_ratio(x), rel=1e-14
    )
    assert sym.derive("cap").evaluate(kappa=x / 0.05, L=0.05) == pytest.approx(
        k.height_ratio(x, "cap"), rel=1e-14
    )


def test_rescale_derivation_matches_design_step():
    bi = k.Design(k.preset("substrate"), k.preset("kg"), L=0.05, lam=1.25, n=0.5, stack="bilayer")
    r = k.rescale_to_trilayer(bi)
    got = sym.derive("rescale").evaluate(lambda_bi=1.25, varrho=r.rho)
    assert got == pytest.approx(r.same_L.lam, rel=1e-13)


def test_every_derivation_has_latex_and_steps():
    for name in sym.NAMES:
        d = sym.derive(name)
        assert d.latex.count("=") >= 1 and d.steps and d.label
        assert all(isinstance(t, str) and tex for t, tex in d.steps_latex())
    with pytest.raises(ValueError, match="'name' must be one of"):
        sym.derive("nope")


def test_the_disc_past_its_threshold_has_a_size_free_pitchfork():
    # the threshold's disc: (κL)² = 16β(s − s_c) whatever D, Y and L, which is the calibrated
    # trilayer law's shape (kiricalc.calibration)
    beta, s = 1.7, 0.4
    th = sym.derive("threshold")
    for D, Y, L in ((1e-3, 300.0, 0.04), (5e-4, 900.0, 0.07)):
        s_c = th.evaluate(D=D, Y=Y, L=L, beta=beta, nu=0.5)
        got = sym.derive("pitchfork").evaluate(beta=beta, s=s, s_c=s_c)
        assert got == pytest.approx(16 * beta * (s - s_c), rel=1e-14)


def test_the_disc_pushed_through_peaks_at_8_over_3_root_3_of_its_barrier_over_its_height():
    # the threshold's disc, U(δ) = πYa⁶(K₀ − 4δ²/a⁴)²/384 + 4πD(1 + ν)δ²/a² with the apex at
    # δ = κa²/2, pushed from its buckled state δ* to the flat one: the largest push found by
    # mpmath at 40 digits, the barrier U(0) − U(δ*)
    mp.mp.dps = 40
    D, Y, a, nu = mp.mpf("2e-4"), mp.mpf(150), mp.mpf("0.02"), mp.mpf("0.5")
    K0 = 3 * 192 * (1 + nu) * D / (Y * a**4)  # three times the threshold's

    def U(d):
        return (
            mp.pi * Y * a**6 * (K0 - 4 * d**2 / a**4) ** 2 / 384
            + 4 * mp.pi * D * (1 + nu) * d**2 / a**2
        )

    def F(d):
        return mp.diff(U, d)

    star = mp.findroot(lambda d: F(d) / d, a / 4)  # the root other than the flat state
    peak_at = mp.findroot(lambda d: mp.diff(U, d, 2), star / 2)
    barrier = U(0) - U(star)
    got = sym.derive("snap").evaluate(Delta_E=float(barrier), delta_star=float(star))
    assert got == pytest.approx(float(-F(peak_at)), rel=1e-13)
    assert float(peak_at / star) == pytest.approx(float(1 / mp.sqrt(3)), rel=1e-13)
