"""The flap's slack height against the geometry and the force balance solved in mpmath."""

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kiricalc import Design, preset
from kiricalc.flap import arm_stretch, flap_slack_height, flap_slack_height_of

mp.mp.dps = 50


def _stretch_ref(C_s, C_k, lam):
    # the force balance of the bonded arm: the substrate's tension from its natural length
    # (1/λ of the plan) against the kirigami's from the plan's
    C_s, C_k, lam = mp.mpf(C_s), mp.mpf(C_k), mp.mpf(lam)
    return mp.findroot(lambda s: C_s * lam * (s - 1 / lam) + C_k * (s - 1), mp.mpf(1))


def _slack_ref(s, lam):
    # the height at which the chord between neighbouring corners (√2 times the corner's
    # horizontal distance a·√(s² − (2H/L)²), a = 1) equals the edge's natural length √2/λ
    s, lam = mp.mpf(s), mp.mpf(lam)
    if s * lam <= 1:
        return mp.mpf(0)

    def gap(h):
        return mp.sqrt(2) * mp.sqrt(s**2 - (2 * h) ** 2) - mp.sqrt(2) / lam

    # bisection: the chord shrinks as the arms rise, so the gap falls through zero once
    lo, hi = mp.mpf(0), s / 2
    for _ in range(400):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if gap(mid) > 0 else (lo, mid)
    return (lo + hi) / 2


@settings(max_examples=60, deadline=None)
@given(
    st.floats(1e-2, 1e4),
    st.floats(0.0, 1e5),
    st.floats(1.0, 4.0),
)
def test_the_arm_stretch_balances_the_layers(C_s, C_k, lam):
    got = arm_stretch(C_s, C_k, lam=lam)
    assert got == pytest.approx(float(_stretch_ref(C_s, C_k, lam)), rel=1e-14)
    assert 1 / lam - 1e-15 <= got <= 1.0


@pytest.mark.parametrize("s, lam", [(0.3, 3.333984375), (0.5, 2.0 + 2**-40), (0.999, 1.001002)])
def test_the_slack_height_keeps_its_digits_where_the_edge_just_goes_slack(s, lam):
    # s·λ within a few 1e-4 (or 1e-12) of 1: s² − λ⁻² cancels, the product must be exact
    ref = _slack_ref(s, lam)
    assert flap_slack_height(s, lam=lam) == pytest.approx(float(ref), rel=1e-13)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.3, 1.0), st.floats(1.0 + 1e-6, 4.0))
def test_the_slack_height_is_where_the_chord_meets_the_natural_edge(s, lam):
    ref = _slack_ref(s, lam)
    got = flap_slack_height(s, lam=lam)
    assert got == pytest.approx(float(ref), rel=1e-13, abs=1e-300)


def test_limits_rigid_arms_and_no_mismatch():
    # rigid arms: ½√(1 − λ⁻²); no mismatch: the edge is never slack
    lam = np.array([1.0, 1.5, 2.0, 10.0])
    assert np.allclose(flap_slack_height(1.0, lam=lam), 0.5 * np.sqrt(1 - lam**-2.0), rtol=1e-15)
    assert flap_slack_height(1.0, eps=0.0) == 0.0
    # an arm that shrinks with the bare substrate (s = 1/λ) is slack at once
    assert flap_slack_height(0.5, lam=2.0) == 0.0
    # near λ = 1 the pre-strain form keeps its digits: ½√(2ε) to first order
    assert flap_slack_height(1.0, eps=1e-12) == pytest.approx(0.5 * np.sqrt(2e-12), rel=1e-11)


def test_of_a_design_uses_its_thinned_substrate_and_both_kirigami_layers():
    d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.08, lam=1.6, thinning=True)
    nu = 0.5
    C_s = d.substrate.E * d.substrate.thickness / 1.6**2 / (1 - nu**2)
    C_k = 2 * d.kirigami.E * d.kirigami.thickness / (1 - nu**2)
    s = float(_stretch_ref(C_s, C_k, 1.6))
    assert flap_slack_height_of(d) == pytest.approx(float(_slack_ref(s, 1.6)), rel=1e-13)
    # a bilayer's arm has one kirigami layer: it shrinks more, and goes slack lower
    assert flap_slack_height_of(d.replace(stack="bilayer")) < flap_slack_height_of(d)


@pytest.mark.parametrize(
    "name, call",
    [
        ("C_s", lambda: arm_stretch(0.0, 1.0, lam=1.5)),
        ("C_k", lambda: arm_stretch(1.0, -1.0, lam=1.5)),
        ("lam", lambda: arm_stretch(1.0, 1.0, lam=0.9)),
        ("s", lambda: flap_slack_height(1.2, lam=1.5)),
        ("s", lambda: flap_slack_height(float("nan"), lam=1.5)),
    ],
)
def test_bad_input_names_the_argument(name, call):
    with pytest.raises(ValueError, match=f"'{name}'"):
        call()
