"""The closed-form barrier and peak force of the symmetric snap-through."""

import numpy as np
import pytest

import kiricalc as k
from kiricalc.barrier import (
    BARRIER_CONSTANT,
    FORCE_CONSTANT,
    barrier_estimate,
    peak_force_estimate,
)


def reference(lam=1.6, **changes):
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=lam,
                 n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip
    return d.replace(**changes)


def test_the_barrier_is_its_formula():
    d = reference()
    lam_c = float(k.threshold_estimate(d))
    # c E_s t_s L² ((λ − λ_c)/λ)², written out here from the preset's constants
    E_s, t_s = 6 * (d.substrate.C1 + d.substrate.C2), d.substrate.thickness
    expected = BARRIER_CONSTANT * E_s * t_s * 0.04**2 * ((1.6 - lam_c) / 1.6) ** 2
    assert barrier_estimate(d) == pytest.approx(expected, rel=1e-13)
    assert barrier_estimate(d, constant=2.0) == pytest.approx(2.0 * expected / BARRIER_CONSTANT)


def test_no_barrier_below_the_threshold_and_none_for_a_bilayer():
    lams = np.array([1.1, 1.2, 1.6, 2.0])
    b = barrier_estimate(reference().with_prestretch(lam=lams))
    assert b[0] == 0.0 and b[1] == 0.0 and 0 < b[2] < b[3]
    with pytest.raises(ValueError, match="'design'.*trilayer"):
        barrier_estimate(reference(stack="bilayer"))


def test_the_peak_force_is_the_barrier_over_the_height():
    d = reference()
    H = float(d.predict().hl) * 0.04
    assert peak_force_estimate(d) == pytest.approx(FORCE_CONSTANT * barrier_estimate(d) / H,
                                                   rel=1e-13)  # fmt: skip
    # the FE of the reference cross at 1.6 (docs/bistability.md): 3.656e-4 J and 0.0524 N
    assert barrier_estimate(d) == pytest.approx(3.656e-4, rel=0.25)
    assert peak_force_estimate(d) == pytest.approx(0.0524, rel=0.25)
