"""The closed-form buckling threshold: independent references, limits, invariances, the fit."""

import os

import mpmath as mp
import numpy as np
import pytest

import kiricalc as k
from kiricalc.calibration import calibration
from kiricalc.threshold import (
    coverage_exponent,
    critical_mismatch,
    kirigami_share,
    stiffness_ratio,
    thickness_share,
    threshold_constant,
    threshold_estimate,
)

SUB, KG, KW = k.preset("substrate-fe"), k.preset("kg-fe"), k.preset("kw")
#: the worst |λ_c − FE| on HELD_OUT that docs/calibration.md states (kw 1.4 mm at 30 mm, 0.072;
#: the other eleven lie within 0.015)
HELD_OUT_TOLERANCE = 0.075


def design(**kw):
    base = dict(L=0.04, lam=1.6, n=k.cross_area_fraction(), thinning=True)
    base.update(kw)
    return k.Design(
        kw.pop("substrate", SUB),
        kw.pop("kirigami", KG),
        **{key: val for key, val in base.items() if key not in ("substrate", "kirigami")},
    )


def _fitted(name):
    return calibration()["constants"][name]


def _reference(E_s, t_s, E_k, t_k, n, nu, L, c, b=None, kir=None, g=None, h=None):
    """λ_c at 50 digits from the laminate written out afresh: D_tri about the mid-plane, Y,
    ρ = 2nE_k t_k/(E_s t_s), T = (nE_k/E_s)(t_s/L)², q = c n^b (1 + kρ) D/(Y L²),
    s_c = q/(1 + h T + g q)."""
    mp.mp.dps = 50
    b = coverage_exponent() if b is None else b
    kir = _fitted("threshold_kirigami_constant") if kir is None else kir
    g = _fitted("threshold_saturation") if g is None else g
    h = _fitted("threshold_thickness_constant") if h is None else h
    E_s, t_s, E_k, t_k, n, nu, L, c, b, kir, g, h = (
        mp.mpf(x) for x in (E_s, t_s, E_k, t_k, n, nu, L, c, b, kir, g, h)
    )
    D = (E_s * t_s**3 / 12 + 2 * n * (E_k * t_k**3 / 12 + E_k * t_k * ((t_s + t_k) / 2) ** 2)) / (
        1 - nu**2
    )
    Y = E_s * t_s + 2 * n * E_k * t_k
    rho = 2 * n * E_k * t_k / (E_s * t_s)
    T = n * E_k / E_s * (t_s / L) ** 2
    q = c * n**b * (1 + kir * rho) * D / (Y * L**2)
    s_c = q / (1 + h * T + g * q)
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
    ref = _reference(
        SUB.E, SUB.thickness, KG.E, KG.thickness, d.n, 0.5, 500.0, threshold_constant()
    )
    assert threshold_estimate(d) - 1 == pytest.approx(float(ref - 1), rel=1e-12)


def test_the_critical_mismatch_scales_with_the_inverse_square_of_the_size():
    # without the small sheet's factor (h = g = 0), s_c ∝ 1/L²; with it, s_c (1 + h T) is,
    # T = (n E_k/E_s)(t_s/L)²; and saturated by g, q = s_c/(1 − g s_c) is
    L = np.array([0.02, 0.04, 0.08])
    bare = critical_mismatch(design(L=L), saturation=0.0, thickness=0.0)
    np.testing.assert_allclose(bare * L**2, bare[0] * L[0] ** 2, rtol=1e-14)
    h = _fitted("threshold_thickness_constant")
    d = design(L=L)
    T = d.n * KG.E / SUB.E * (SUB.thickness / L) ** 2
    np.testing.assert_allclose(thickness_share(d), T, rtol=1e-15)
    s = critical_mismatch(d, saturation=0.0)
    np.testing.assert_allclose(s * (1 + h * T), bare, rtol=1e-14)
    s = critical_mismatch(d, saturation=0.2, thickness=0.0)
    np.testing.assert_allclose(s / (1 - 0.2 * s), bare, rtol=1e-14)
    # the small sheet's share does not depend on the kirigami's thickness
    thin = design(L=L, kirigami=k.Material(KG.C1, KG.C2, 0.5 * KG.thickness))
    np.testing.assert_allclose(thickness_share(thin), T, rtol=1e-15)
    # and with D/Y: scaling every thickness by 2 quadruples q (ρ is unchanged)
    thick = design(
        substrate=k.Material(SUB.C1, SUB.C2, 2 * SUB.thickness),
        kirigami=k.Material(KG.C1, KG.C2, 2 * KG.thickness),
    )
    assert kirigami_share(thick) == pytest.approx(kirigami_share(design()), rel=1e-15)
    assert critical_mismatch(thick, saturation=0.0, thickness=0.0) == pytest.approx(
        4 * critical_mismatch(design(), saturation=0.0, thickness=0.0), rel=1e-14
    )


def test_the_threshold_rises_with_the_kirigami_s_share_of_the_stiffness():
    # q ∝ 1 + kρ, ρ = 2nE_k t_k/(E_s t_s): against k = 0, at the same D/Y
    d = design(kirigami=KW)
    rho = 2 * d.n * KW.E * KW.thickness / (SUB.E * SUB.thickness)
    assert kirigami_share(d) == pytest.approx(rho, rel=1e-15)
    kir = _fitted("threshold_kirigami_constant")
    ratio = critical_mismatch(d, saturation=0.0) / critical_mismatch(
        d, kirigami=0.0, saturation=0.0
    )
    assert ratio == pytest.approx(1 + kir * rho, rel=1e-14)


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


def test_the_constants_are_checked():
    with pytest.raises(ValueError, match="argument 'constant' must be >= 0"):
        threshold_estimate(design(), constant=-1.0)
    with pytest.raises(ValueError, match="argument 'exponent' must be >= 0"):
        threshold_estimate(design(), exponent=-1.0)
    with pytest.raises(ValueError, match="argument 'kirigami' must be >= 0"):
        threshold_estimate(design(), kirigami=-0.1)
    with pytest.raises(ValueError, match="argument 'saturation' must be >= 0"):
        threshold_estimate(design(), saturation=-0.1)
    with pytest.raises(ValueError, match="argument 'thickness' must be >= 0"):
        threshold_estimate(design(), thickness=-0.1)


def test_the_threshold_rises_with_the_coverage_as_its_power_b():
    # at fixed D/Y (n enters it too), s_c ∝ n^b: compare with b = 0
    d = design(n=0.2)
    ratio = critical_mismatch(d, saturation=0.0) / critical_mismatch(
        d, exponent=0.0, saturation=0.0
    )
    assert ratio == pytest.approx(0.2 ** coverage_exponent(), rel=1e-14)


def test_the_ratio_is_the_stack_s_bending_over_stretching_stiffness():
    d = design(n=0.5, nu=0.3)
    D = k.bending_stiffness_trilayer(SUB.E, SUB.thickness, KG.E, KG.thickness, n=0.5, nu=0.3)
    Y = SUB.E * SUB.thickness + 2 * 0.5 * KG.E * KG.thickness
    assert stiffness_ratio(d) == pytest.approx(D / Y, rel=1e-15)


def test_the_shipped_fit_holds_its_stated_accuracy_and_exponent():
    from kiricalc import calibration as cal

    doc = cal.calibration()
    assert doc["constants"]["threshold_constant"] == threshold_constant()
    assert set(doc["provenance"]) >= {"fe_level", "package_version", "date"}
    # the plate model's exponent 2 of √(D/Y)/L, within 10 %
    assert doc["fit"]["threshold_exponent"] == pytest.approx(2.0, rel=0.1)
    # the FE thresholds of the shipped campaign: the worst error the file states
    data = os.path.join(os.path.dirname(cal.__file__), "data", doc["provenance"]["source"])
    worst, sizes, thicknesses, seen = 0.0, set(), set(), {}
    for r in cal.read_rows(data):
        if r["stack"] != "trilayer" or r["lam_c"] is None:
            continue
        base = k.preset(r["kirigami"])
        kir = k.Material(base.C1, base.C2, r["t_k"])
        d = design(L=r["L"], kirigami=kir, n=k.cross_area_fraction(r["w_over_L"]))
        error = threshold_estimate(d) - r["lam_c"]
        worst = max(worst, abs(error))
        seen[(r["kirigami"], r["t_k"], r["w_over_L"], r["L"])] = (error, r["lam_c"])
        sizes.add(r["L"])
        thicknesses.add(r["t_k"])
    assert worst == pytest.approx(doc["fit"]["threshold_max_abs_error"], rel=1e-9)
    # inside the campaign's λ (the FE's or the law's λ_c at most 2.0): its own figure
    inside = [abs(e) for e, lam_c in seen.values() if min(lam_c, lam_c + e) <= 2.0]
    stated = doc["fit"]["threshold_in_range"]
    assert len(inside) == stated["geometries"]
    assert max(inside) == pytest.approx(stated["max_abs_error"], rel=1e-9)
    # the FE thresholds span the sizes and thicknesses the fit claims
    assert min(sizes) == 0.03 and max(sizes) == 0.08 and len(thicknesses) >= 2


#: FE thresholds of the cross at w/L = 1/12, quick level (kiricalc.fe.threshold): kirigami,
#: t_k [m], L [m], λ_c. The campaign the law is fitted on has kg-fe at 1.6 mm and 30 and 80 mm
#: among them; the other ten (t_k = 0.8 and 1.4 mm, L = 40, 50 and 65 mm) it does not have.
HELD_OUT = [
    ("kg-fe", 0.0016, 0.03, 1.69427),
    ("kg-fe", 0.0016, 0.04, 1.31676),
    ("kg-fe", 0.0016, 0.05, 1.17659),
    ("kg-fe", 0.0016, 0.065, 1.09433),
    ("kg-fe", 0.0016, 0.08, 1.05938),
    ("kg-fe", 0.0008, 0.03, 1.18158),
    ("kg-fe", 0.0008, 0.04, 1.09852),
    ("kg-fe", 0.0008, 0.08, 1.02148),
    ("kw", 0.0014, 0.03, 1.61522),
    ("kw", 0.0014, 0.04, 1.31775),
    ("kw", 0.0014, 0.065, 1.10391),
    ("kw", 0.0014, 0.08, 1.06613),
]


@pytest.mark.parametrize("name, t_k, L, lam_c", HELD_OUT)
def test_the_law_predicts_fe_thresholds_it_was_not_fitted_on(name, t_k, L, lam_c):
    base = k.preset(name)
    d = design(L=L, kirigami=k.Material(base.C1, base.C2, t_k))
    assert threshold_estimate(d) == pytest.approx(lam_c, abs=HELD_OUT_TOLERANCE)


def test_the_symbolic_derivation_gives_the_same_law():
    from kiricalc.symbolic import derive

    d = design(thinning=False)
    rho = 2 * d.n * KG.E * KG.thickness / (SUB.E * SUB.thickness)
    c = (
        threshold_constant()
        * d.n ** coverage_exponent()
        * (1 + _fitted("threshold_kirigami_constant") * rho)
    )
    # s_c = 192 (1 + ν) D / (β Y L²): the fitted c n^b (1 + kρ) stands for 192 (1 + ν)/β
    # (unsaturated)
    beta = 192 * 1.5 / c
    D = k.bending_stiffness_trilayer(SUB.E, SUB.thickness, KG.E, KG.thickness, n=d.n)
    Y = SUB.E * SUB.thickness + 2 * d.n * KG.E * KG.thickness
    got = derive("threshold").evaluate(D=D, Y=Y, L=0.04, beta=beta, nu=0.5)
    assert got == pytest.approx(critical_mismatch(d, saturation=0.0, thickness=0.0), rel=1e-13)
