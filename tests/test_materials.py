import mpmath
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import kiricalc as k
import refs
from refs import assert_rel

MATERIALS = [(22.1e3, 1.7e3), (17.9e3, 84.5e3), (-2.6e3, 185.8e3), (1.0, 1e8), (1e8, 1e-3)]
# ε from 1e-12 to 10 and λ up to 1e3
STRAINS = [1e-12, 3.7e-9, 1e-6, 1e-3, 0.01, 0.2, 0.4, 1.0, 3.0, 10.0, 99.0, 999.0]


@pytest.mark.parametrize("C1,C2", MATERIALS)
def test_energy_matches_50_digit_reference(C1, C2):
    got = k.mr_energy(C1, C2, eps=np.array(STRAINS))
    assert_rel(got, [refs.W(C1, C2, e) for e in STRAINS], where=f"mr_energy C1={C1}")


@pytest.mark.parametrize("C1,C2", MATERIALS)
def test_stress_matches_50_digit_reference(C1, C2):
    got = k.mr_stress(C1, C2, eps=np.array(STRAINS))
    assert_rel(got, [refs.sigma(C1, C2, e) for e in STRAINS], where=f"mr_stress C1={C1}")


@pytest.mark.parametrize("eps", [1e-6, 0.3, 2.0])
def test_stress_is_half_lambda_dW_dlambda(eps):
    C1, C2 = 17.9e3, 84.5e3
    with mpmath.workdps(50):
        lam = 1 + mpmath.mpf(eps)
        ref = lam / 2 * mpmath.diff(lambda x: refs.W(C1, C2, x - 1), lam)
    assert_rel(k.mr_stress(C1, C2, eps=eps), ref, where="sigma = lam/2 dW/dlam")


def test_small_strain_limit_is_2E_eps_squared():
    C1, C2, eps = 22.1e3, 1.7e3, 1e-9
    E = k.mr_modulus(C1, C2)
    # W = 2Eε² (1 + O(ε)) and σ = 2Eε (1 + O(ε)): the textbook form gives 0 here
    assert abs(k.mr_energy(C1, C2, eps=eps) / (2 * E * eps**2) - 1) < 1e-8
    assert abs(k.mr_stress(C1, C2, eps=eps) / (2 * E * eps) - 1) < 1e-8


def test_lam_and_eps_agree_and_zero_strain_is_zero():
    assert k.mr_energy(1.0, 2.0, lam=1.5) == k.mr_energy(1.0, 2.0, eps=0.5)
    assert k.mr_energy(1.0, 2.0, eps=0.0) == 0.0
    assert k.mr_stress(1.0, 2.0, lam=1.0) == 0.0


def test_scalar_gives_float_array_gives_array():
    assert type(k.mr_energy(1.0, 2.0, eps=0.1)) is float
    out = k.mr_energy(np.array([1.0, 2.0]), 2.0, eps=np.array([[0.1], [0.2]]))
    assert out.shape == (2, 2)


def test_modulus():
    assert k.mr_modulus(22.1e3, 1.7e3) == pytest.approx(142.8e3, rel=1e-15)
    assert k.mr_modulus(-2.6e3, 185.8e3) == pytest.approx(1099.2e3, rel=1e-15)


@given(st.floats(0.0, 5.0), st.floats(0.0, 5.0))
@settings(max_examples=60, deadline=None)
def test_energy_increases_with_stretch_for_kw(e1, e2):
    # kw has C1 < 0 but its equibiaxial energy is still monotone for λ >= 1
    lo, hi = sorted((e1, e2))
    assert k.mr_energy(-2.6e3, 185.8e3, eps=lo) <= k.mr_energy(-2.6e3, 185.8e3, eps=hi)


def test_presets_are_the_paper_table():
    assert k.preset("substrate") == k.Material(22.1e3, 1.7e3, 1.1e-3, name="substrate", stretch_range=(1.0, 2.0))
    assert k.preset("kg") == k.Material(17.9e3, 84.5e3, 1.6e-3, name="kg", stretch_range=(1.0, 2.0))
    assert k.preset("kw") == k.Material(-2.6e3, 185.8e3, 1.4e-3, name="kw", stretch_range=(1.0, 2.0))
    assert {"substrate", "kg", "kw"} <= set(k.presets())


def test_unknown_preset():
    with pytest.raises(ValueError, match="'name' must be one of"):
        k.preset("steel")
