"""The closed-form buckling threshold: independent references, limits, invariances, the fit."""

import json
import os

import mpmath as mp
import numpy as np
import pytest

import kiricalc as k
from kiricalc.threshold import (critical_mismatch, stiffness_ratio, threshold_constant,
                                threshold_estimate)

SUB, KG, KW = k.preset("substrate-fe"), k.preset("kg-fe"), k.preset("kw")


def design(**kw):
    base = dict(L=0.04, lam=1.6, n=k.cross_area_fraction(), thinning=True)
    base.update(kw)
    return k.Design(kw.pop("substrate", SUB), kw.pop("kirigami", KG),
                    **{key: val for key, val in base.items() if key not in ("substrate", "kirigami")})


def _reference(E_s, t_s, E_k, t_k, n, nu, L, c):
    """λ_c at 50 digits from the laminate written out afresh: D_tri about the mid-plane, Y."""
    mp.mp.dps = 50
    E_s, t_s, E_k, t_k, n, nu, L, c = (mp.mpf(x) for x in (E_s, t_s, E_k, t_k, n, nu, L, c))
    D = (E_s * t_s ** 3 / 12 + 2 * n * (E_k * t_k ** 3 / 12 + E_k * t_k * ((t_s + t_k) / 2) ** 2)) / (1 - nu ** 2)
    Y = E_s * t_s + 2 * n * E_k * t_k
    s_c = c * D / (Y * L ** 2)
    return 1 / (1 - s_c)


@pytest.mark.parametrize("L", [0.03, 0.04, 0.08, 0.5])
@pytest.mark.parametrize("kir", [KG, KW])
def test_the_threshold_equals_a_50_digit_reference(L, kir):
    d = design(L=L, kirigami=kir)
    c = threshold_constant()
    ref = _reference(SUB.E, SUB.thickness, kir.E, kir.thickness, d.n, 0.5, L, c)
    assert threshold_estimate(d) == pytest.approx(float(ref), rel=1e-13)


def test_near_one_the_threshold_keeps_its_precision():
    # a very large sheet: λ_c − 1 ~ 1e-9, which 1/(1 − s) would round away
    d = design(L=500.0)
    ref = _reference(SUB.E, SUB.thickness, KG.E, KG.thickness, d.n, 0.5, 500.0, threshold_constant())
    assert threshold_estimate(d) - 1 == pytest.approx(float(ref - 1), rel=1e-12)


def test_the_critical_mismatch_scales_with_the_inverse_square_of_the_size():
    L = np.array([0.02, 0.04, 0.08])
    s = critical_mismatch(design(L=L))
    np.testing.assert_allclose(s * L ** 2, s[0] * L[0] ** 2, rtol=1e-14)
    # and with D/Y: scaling every thickness by 2 quadruples it
    thick = design(substrate=k.Material(SUB.C1, SUB.C2, 2 * SUB.thickness),
                   kirigami=k.Material(KG.C1, KG.C2, 2 * KG.thickness))
    assert critical_mismatch(thick) == pytest.approx(4 * critical_mismatch(design()), rel=1e-14)


def test_the_threshold_is_vectorised_like_the_design():
    L = np.linspace(0.03, 0.08, 7)
    n = np.array([[0.2], [0.6]])
    got = threshold_estimate(design(L=L, n=n))
    assert got.shape == (2, 7)
    for i in range(2):
        for j in range(7):
            assert got[i, j] == threshold_estimate(design(L=L[j], n=float(n[i, 0])))


def test_a_bilayer_has_threshold_one_and_a_thick_plate_none():
    assert threshold_estimate(design(stack="bilayer")) == 1.0
    # so thick for its size that s_c >= 1: no pre-stretch buckles it
    assert threshold_estimate(design(L=0.002)) == np.inf
    assert threshold_estimate(design(), constant=1.0) < threshold_estimate(design())


def test_the_constant_is_checked():
    with pytest.raises(ValueError, match="argument 'constant' must be > 0"):
        threshold_estimate(design(), constant=-1.0)


def test_the_ratio_is_the_stack_s_bending_over_stretching_stiffness():
    d = design(n=0.5, nu=0.3)
    D = k.bending_stiffness_trilayer(SUB.E, SUB.thickness, KG.E, KG.thickness, n=0.5, nu=0.3)
    Y = SUB.E * SUB.thickness + 2 * 0.5 * KG.E * KG.thickness
    assert stiffness_ratio(d) == pytest.approx(D / Y, rel=1e-15)


def test_the_shipped_fit_holds_its_stated_accuracy_and_exponent():
    path = os.path.join(os.path.dirname(k.__file__), "data", "threshold_fit.json")
    fit = json.load(open(path))
    assert fit["constant"] == threshold_constant()
    assert set(fit["provenance"]) >= {"fe_level", "package_version", "date"}
    # the plate model's exponent 2 of √(D/Y)/L, within 5 %
    assert fit["exponent_fitted"] == pytest.approx(2.0, rel=0.05)
    worst = 0.0
    for r in fit["points"]:
        base = k.preset(r["kirigami"])
        kir = k.Material(base.C1, base.C2, r["t_k"])
        worst = max(worst, abs(threshold_estimate(design(L=r["L"], kirigami=kir)) - r["lam_c"]))
    assert worst == pytest.approx(fit["max_abs_error_lam_c"], rel=1e-9)
    assert worst < 0.05
    # the FE thresholds span the sizes and thicknesses the fit claims
    assert {r["L"] for r in fit["points"]} >= {0.03, 0.08}
    assert len({r["t_k"] for r in fit["points"]}) >= 2


def test_the_symbolic_derivation_gives_the_same_law():
    from kiricalc.symbolic import derive

    d = design(thinning=False)
    c = threshold_constant()
    # s_c = 192 (1 + ν) D / (β Y L²): the fitted c stands for 192 (1 + ν)/β
    beta = 192 * 1.5 / c
    D = k.bending_stiffness_trilayer(SUB.E, SUB.thickness, KG.E, KG.thickness, n=d.n)
    Y = SUB.E * SUB.thickness + 2 * d.n * KG.E * KG.thickness
    got = derive("threshold").evaluate(D=D, Y=Y, L=0.04, beta=beta, nu=0.5)
    assert got == pytest.approx(critical_mismatch(d), rel=1e-13)
