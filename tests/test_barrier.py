"""The closed-form barrier and peak force of the symmetric snap-through."""

import mpmath as mp
import numpy as np
import pytest

import kiricalc as k
from kiricalc.barrier import (
    BARRIER_CONSTANT,
    FORCE_CONSTANT,
    KIRIGAMI_CONSTANT,
    STEEP_KNEE,
    STEEP_LIMIT,
    STEEP_SLOPE,
    barrier_estimate,
    peak_force_estimate,
    peak_force_factor,
)
from kiricalc.calibration import calibrated, calibration


def reference(lam=1.6, **changes):
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=lam,
                 n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip
    return d.replace(**changes)


def _barrier(d, lam, lam_c, c_E=BARRIER_CONSTANT, c_K=KIRIGAMI_CONSTANT):
    """c_E E_s t_s L² (1/λ_c − 1/λ)² (1 + c_K ρ s_c) at 50 digits, written out here from the
    presets' Mooney-Rivlin constants (E = 6(C1 + C2)): ρ = 2nE_k t_k/(E_s t_s), s_c = 1 − 1/λ_c."""
    mp.mp.dps = 50
    E_s = 6 * (mp.mpf(d.substrate.C1) + mp.mpf(d.substrate.C2))
    E_k = 6 * (mp.mpf(d.kirigami.C1) + mp.mpf(d.kirigami.C2))
    t_s, t_k, n, L = (mp.mpf(x) for x in (d.substrate.thickness, d.kirigami.thickness, d.n, d.L))
    lam, lam_c = mp.mpf(lam), mp.mpf(lam_c)
    rho = 2 * n * E_k * t_k / (E_s * t_s)
    excess = 1 / lam_c - 1 / lam
    return float(c_E * E_s * t_s * L**2 * excess**2 * (1 + c_K * rho * (1 - 1 / lam_c)))


def test_the_barrier_is_its_formula():
    d = reference()
    lam_c = float(k.threshold_estimate(d))
    assert barrier_estimate(d) == pytest.approx(_barrier(d, 1.6, lam_c), rel=1e-13)
    assert barrier_estimate(d, constant=2.0) == pytest.approx(_barrier(d, 1.6, lam_c, c_E=2.0),
                                                              rel=1e-13)  # fmt: skip
    # c_K = 0 is the disc's barrier alone, without the kirigami's stiffening
    assert barrier_estimate(d, kirigami_constant=0.0) == pytest.approx(
        _barrier(d, 1.6, lam_c, c_K=0.0), rel=1e-13
    )
    with pytest.raises(ValueError, match="'kirigami_constant' must be >= 0; got -1"):
        barrier_estimate(d, kirigami_constant=-1.0)


def test_a_stiffer_kirigami_raises_the_barrier_less_on_a_larger_sheet():
    # kw's layers are stiffer in-plane than kg-fe's; the stiffening goes as ρ s_c, and s_c
    # falls as 1/L²: the ratio of the two barriers at the same λ and λ_c falls toward 1
    ratios = []
    for L, lam_c in ((0.04, 1.32), (0.08, 1.06)):
        kg, kw = reference(L=L), reference(L=L, kirigami=k.preset("kw"))
        ratios.append(barrier_estimate(kw, lam_c=lam_c) / barrier_estimate(kg, lam_c=lam_c))
    assert ratios[0] > ratios[1] > 1.0
    # at a threshold of 1 (an endless sheet) the kirigami has no say
    big = reference(L=5.0)
    assert barrier_estimate(big, lam_c=1.0) == pytest.approx(
        barrier_estimate(big, lam_c=1.0, kirigami_constant=0.0), rel=1e-15
    )


def test_no_barrier_below_the_threshold_and_none_for_a_bilayer():
    lams = np.array([1.1, 1.2, 1.6, 2.0])
    b = barrier_estimate(reference().with_prestretch(lam=lams))
    assert b[0] == 0.0 and b[1] == 0.0 and 0 < b[2] < b[3]
    with pytest.raises(ValueError, match="'design'.*trilayer"):
        barrier_estimate(reference(stack="bilayer"))


def test_a_given_threshold_replaces_the_closed_form_s():
    d = reference()
    assert barrier_estimate(d, lam_c=1.3) == pytest.approx(_barrier(d, 1.6, 1.3), rel=1e-13)
    assert barrier_estimate(d, lam_c=1.6) == 0.0 and peak_force_estimate(d, lam_c=1.7) == 0.0
    with pytest.raises(ValueError, match="'lam_c' must be >= 1; got 0.9"):
        barrier_estimate(d, lam_c=0.9)


def test_the_force_constant_is_the_disc_s_8_over_3_root_3():
    assert FORCE_CONSTANT == pytest.approx(float(8 / (3 * mp.sqrt(3))), rel=1e-15)


def test_the_force_factor_is_the_disc_s_up_to_the_knee_then_falls_linearly():
    hl = np.array([0.0, 0.1, STEEP_KNEE, 0.31, 0.34, STEEP_LIMIT, 0.45, 0.5])
    c = np.asarray(peak_force_factor(hl))
    assert np.all(c[:3] == FORCE_CONSTANT)
    # past the knee a straight line, the slope a relative to the disc's constant
    slope = np.diff(c[2:6]) / np.diff(hl[2:6])
    assert slope == pytest.approx(np.full(3, -STEEP_SLOPE * FORCE_CONSTANT), rel=1e-9)
    assert c[6] == c[7] == c[5]  # held beyond the deepest sheet fitted
    assert peak_force_factor(0.2, constant=2.0) == 2.0
    # a fit's own knee and slope
    assert peak_force_factor(0.3, knee=0.25, slope=2.0) == pytest.approx(FORCE_CONSTANT * 0.9)
    with pytest.raises(ValueError, match=r"'hl' must be in \[0, 0.5\]; got 0.7"):
        peak_force_factor(0.7)


def _factor(hl):
    # the knee's line, written out here: c_F (1 − a (min(H/L, limit) − h₀)⁺)
    return float(FORCE_CONSTANT * (1 - STEEP_SLOPE * max(0.0, min(hl, STEEP_LIMIT) - STEEP_KNEE)))


def test_the_peak_force_is_the_barrier_over_the_height():
    d = reference()
    hl = float(d.predict().hl)
    H = hl * 0.04
    assert peak_force_estimate(d) == pytest.approx(_factor(hl) * barrier_estimate(d) / H,
                                                   rel=1e-13)  # fmt: skip
    # at a given threshold the height is the calibrated law's at that threshold: with
    # (κL)² = β n^p s^q (L/t_k)^r (s − s_c), s = 1 − 1/λ, and the pyramid
    # H/L = κL/(2√((κL)² + 16))
    c = calibration()["constants"]
    deep = reference(lam=1.8)
    s, s_c = 1 - 1 / 1.8, 1 - 1 / 1.3
    slender = 0.04 / deep.kirigami.thickness
    amplitude = c["beta_trilayer"] * deep.n ** c["p_trilayer"]
    x = np.sqrt(amplitude * s ** c["q_trilayer"] * slender ** c["r_trilayer"] * (s - s_c))
    hl = x / (2 * np.sqrt(x * x + 16))
    assert hl > STEEP_KNEE  # the knee's line is in play here
    assert peak_force_estimate(deep, lam_c=1.3) == pytest.approx(
        _factor(hl) * barrier_estimate(deep, lam_c=1.3) / (0.04 * hl), rel=1e-13
    )


def test_the_estimates_beside_the_fe_of_the_reference_cross():
    # the FE of the reference cross at 1.6 (docs/bistability.md): 3.656e-4 J and 0.0522 N,
    # its threshold 1.3167; within 25 % at either threshold
    d = reference()
    for lam_c in (None, 1.3167):
        assert barrier_estimate(d, lam_c=lam_c) == pytest.approx(3.656e-4, rel=0.25)
        assert peak_force_estimate(d, lam_c=lam_c) == pytest.approx(0.0522, rel=0.25)


def test_a_deep_cross_s_peak_force_falls_below_the_disc_s():
    # the FE of the 60 mm cross at 1.6 (docs/bistability.md): a peak push of 0.1577 N at its
    # threshold 1.1135, F_max δ*/ΔE = 1.14 against the disc's 1.54; the knee's estimate is
    # within 3 % of it (15 % asked here), the disc's constant alone 38 % above
    d = reference(L=0.06)
    lam_c = 1.1135
    assert peak_force_estimate(d, lam_c=lam_c) == pytest.approx(0.1577, rel=0.15)
    _, hl = calibrated(d, d.eps, "trilayer", 0.06, lam_c=lam_c)
    disc = FORCE_CONSTANT * barrier_estimate(d, lam_c=lam_c) / (float(hl) * 0.06)
    assert disc > 1.3 * 0.1577
