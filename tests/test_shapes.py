import mpmath
import numpy as np
import pytest
import refs
from hypothesis import given, settings
from hypothesis import strategies as st
from refs import assert_rel

import kiricalc as k

XS = [0.0, 1e-12, 1e-3, 0.5, 4.0, 17.0, 1e3, 1e6, 1e12]


def test_pyramid_matches_sin_arctan():
    assert_rel(k.height_ratio(np.array(XS[1:])), [refs.pyramid(x) for x in XS[1:]], where="pyramid")
    assert k.height_ratio(0.0) == 0.0


def test_pyramid_saturation_gap():
    gaps = k.height_deficit(np.array(XS))
    assert_rel(gaps, [mpmath.mpf(1) / 2 - refs.pyramid(x) for x in XS], where="1/2 - H/L")
    assert 0.5 - k.height_ratio(1e12) <= 1e-12


def test_eq50_typo_is_fixed():
    # the paper's middle term sin(φ/2) would give H/L = 1/√2 at κL = 4; the right form gives half
    assert k.height_ratio(4.0) == pytest.approx(0.5 * 2**-0.5, rel=1e-15)


def test_cap_law_and_limit():
    assert k.height_ratio(4.0, "cap") == 0.5
    assert k.height_ratio(2.0, "cap") == 0.25


@pytest.mark.parametrize("h", [1e-12, 1e-4, 0.1, 0.3, 0.49, 0.4999999])
def test_inverse_matches_reference(h):
    with mpmath.workdps(50):
        hm = mpmath.mpf(h)
        ref = 4 * mpmath.tan(mpmath.asin(2 * hm))
    assert_rel(k.curvature_length(h), ref, where=f"inverse pyramid h={h}")
    assert_rel(k.curvature_length(h, "cap"), 8 * mpmath.mpf(h), where="inverse cap")


@given(st.floats(0.0, 1e9))
@settings(max_examples=100, deadline=None)
def test_roundtrip_and_monotone(x):
    h = k.height_ratio(x)
    assert 0.0 <= h <= 0.5
    if h < 0.5 and x < 1e6:
        # κL from H/L is ill-conditioned near saturation: cond = (1 + x²/16)·(1 + 16/(x² + 16))
        cond = 2.0 + x * x / 16.0
        assert k.curvature_length(h) == pytest.approx(x, rel=4e-16 * cond, abs=1e-300)


@pytest.mark.parametrize("y", [1e-9, 0.01, 0.5, 3.0, 1e4])
def test_height_inverse_for_free_size(y):
    x = k.curvature_length_for_height(y)
    with mpmath.workdps(50):
        assert float(abs(mpmath.mpf(x) * refs.pyramid(x) - y) / y) < 1e-14
    xc = k.curvature_length_for_height(y, "cap")
    assert xc * xc / 8 == pytest.approx(y, rel=1e-14)


def test_out_of_range_targets_raise():
    with pytest.raises(ValueError, match=r"'hl' must be in \[0, 0.5\)"):
        k.curvature_length(0.5)
    with pytest.raises(ValueError, match=r"'hl' must be in \[0, 0.5\]"):
        k.curvature_length(0.6, "cap")
    with pytest.raises(ValueError, match="'shape' must be one of"):
        k.height_ratio(1.0, "dome")
