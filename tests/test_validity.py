"""Validity: a pre-stretch beyond the substrate's fitted stretch range is said, per design."""

import numpy as np
import pytest

import kiricalc as k
from kiricalc.validity import stretch_limit, validity

SUB, KG = k.preset("substrate"), k.preset("kg")


def test_inside_the_fitted_range_is_valid_up_to_its_top():
    d = k.Design(SUB, KG, lam=2.0)
    assert validity(d) == "" and stretch_limit(d) == 2.0
    assert validity(d, lam=1.0) == ""


def test_beyond_its_top_the_reason_names_the_stretch_the_range_and_the_material():
    d = k.Design(SUB, KG, lam=2.0 + 1e-12)
    reason = validity(d)
    assert "beyond the substrate's fitted stretch range (1 - 2; material 'substrate')" in reason


def test_arrays_are_judged_element_by_element():
    d = k.Design(SUB, KG, lam=np.array([1.5, 2.5, 3.0]))
    reasons = validity(d)
    assert reasons.shape == (3,) and reasons[0] == "" and "2.5" in reasons[1] and "3" in reasons[2]


def test_a_material_without_a_range_is_not_judged():
    sub = k.Material(SUB.C1, SUB.C2, SUB.thickness)
    d = k.Design(sub, KG, lam=50.0)
    assert validity(d) == "" and stretch_limit(d) is None


def test_the_kirigami_s_range_does_not_judge_the_substrate_s_stretch():
    kir = k.Material(KG.C1, KG.C2, KG.thickness, stretch_range=(1.0, 1.1))
    assert validity(k.Design(SUB, kir, lam=1.9)) == ""


@pytest.mark.parametrize("bad", [(0.5, 2.0), (2.0, 2.0), (1.0, float("inf")), (1.0,)])
def test_a_stretch_range_must_be_an_interval_of_stretches(bad):
    with pytest.raises(ValueError, match="stretch_range"):
        k.Material(1.0, 1.0, 1.0, stretch_range=bad)


def test_the_rescaling_hint_names_a_size_inside_the_range():
    bi = k.Design(SUB, KG, L=0.04, lam=1.6, n=0.5, stack="bilayer")
    r = k.rescale_to_trilayer(bi)
    assert not r.same_L.feasible
    # the hint's size: eps_tri/(1+eps_tri) = 1/2 at lambda_tri = 2, so L = 2 rho s_bi L_bi
    s_bi = 0.6 / 1.6
    L_fit = 2.0 * r.rho * s_bi * 0.04
    assert f"use L >= {L_fit:.6g} m, where lambda_tri = 2" in r.same_L.reason
    sol = k.rescale_to_trilayer(bi, L=L_fit * (1 + 1e-9)).general
    assert sol.feasible and sol.lam == pytest.approx(2.0, rel=1e-6)
