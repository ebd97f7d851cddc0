"""The closed-form barrier and peak force of the symmetric snap-through."""

import mpmath as mp
import numpy as np
import pytest

import kiricalc as k
from kiricalc.barrier import (
    BARRIER_CONSTANT,
    FORCE_CONSTANT,
    barrier_estimate,
    peak_force_estimate,
)
from kiricalc.calibration import calibration


def reference(lam=1.6, **changes):
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=lam,
                 n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip
    return d.replace(**changes)


def test_the_barrier_is_its_formula():
    d = reference()
    lam_c = float(k.threshold_estimate(d))
    # c E_s t_s L² (1/λ_c − 1/λ)², written out here from the preset's constants
    E_s, t_s = 6 * (d.substrate.C1 + d.substrate.C2), d.substrate.thickness
    expected = BARRIER_CONSTANT * E_s * t_s * 0.04**2 * (1 / lam_c - 1 / 1.6) ** 2
    assert barrier_estimate(d) == pytest.approx(expected, rel=1e-13)
    assert barrier_estimate(d, constant=2.0) == pytest.approx(2.0 * expected / BARRIER_CONSTANT)


def test_no_barrier_below_the_threshold_and_none_for_a_bilayer():
    lams = np.array([1.1, 1.2, 1.6, 2.0])
    b = barrier_estimate(reference().with_prestretch(lam=lams))
    assert b[0] == 0.0 and b[1] == 0.0 and 0 < b[2] < b[3]
    with pytest.raises(ValueError, match="'design'.*trilayer"):
        barrier_estimate(reference(stack="bilayer"))


def test_a_given_threshold_replaces_the_closed_form_s():
    d = reference()
    E_s, t_s = 6 * (d.substrate.C1 + d.substrate.C2), d.substrate.thickness
    expected = BARRIER_CONSTANT * E_s * t_s * 0.04**2 * (1 / 1.3 - 1 / 1.6) ** 2
    assert barrier_estimate(d, lam_c=1.3) == pytest.approx(expected, rel=1e-13)
    assert barrier_estimate(d, lam_c=1.6) == 0.0 and peak_force_estimate(d, lam_c=1.7) == 0.0
    with pytest.raises(ValueError, match="'lam_c' must be >= 1; got 0.9"):
        barrier_estimate(d, lam_c=0.9)


def test_the_force_constant_is_the_disc_s_8_over_3_root_3():
    assert FORCE_CONSTANT == pytest.approx(float(8 / (3 * mp.sqrt(3))), rel=1e-15)


def test_the_peak_force_is_the_barrier_over_the_height():
    d = reference()
    H = float(d.predict().hl) * 0.04
    assert peak_force_estimate(d) == pytest.approx(FORCE_CONSTANT * barrier_estimate(d) / H,
                                                   rel=1e-13)  # fmt: skip
    # at a given threshold the height is the calibrated law's at that threshold: with
    # (κL)² = β s^q (s − s_c), s = 1 − 1/λ, and the pyramid H/L = κL/(2√((κL)² + 16))
    c = calibration()["constants"]
    s, s_c = 1 - 1 / 1.6, 1 - 1 / 1.3
    x = np.sqrt(c["beta_trilayer"] * s ** c["q_trilayer"] * (s - s_c))
    H = 0.04 * x / (2 * np.sqrt(x * x + 16))
    assert peak_force_estimate(d, lam_c=1.3) == pytest.approx(
        FORCE_CONSTANT * barrier_estimate(d, lam_c=1.3) / H, rel=1e-13
    )


def test_the_estimates_beside_the_fe_of_the_reference_cross():
    # the FE of the reference cross at 1.6 (docs/bistability.md): 3.656e-4 J and 0.0522 N,
    # its threshold 1.3167; within 25 % at either threshold
    d = reference()
    for lam_c in (None, 1.3167):
        assert barrier_estimate(d, lam_c=lam_c) == pytest.approx(3.656e-4, rel=0.25)
        assert peak_force_estimate(d, lam_c=lam_c) == pytest.approx(0.0522, rel=0.25)
