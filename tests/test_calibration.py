"""The calibrated height law: independent references, its threshold and pitchfork, the models of
Design, inverse design and rescaling under it, the fit and the shipped calibration."""

import csv
import json
import os
import warnings

import mpmath as mp
import numpy as np
import pytest
from refs import D_tri, F, assert_rel, pyramid

import kiricalc as k
from kiricalc import calibration as cal

# the round-trip tests solve for sizes outside the fitted range on purpose
pytestmark = pytest.mark.filterwarnings("ignore::kiricalc.calibration.CalibrationWarning")

SUB, KG, KW = k.preset("substrate-fe"), k.preset("kg-fe"), k.preset("kw")
N = k.cross_area_fraction(1 / 16)
#: a law with round constants, so that the tests do not depend on the shipped fit
LAW = dict(
    beta_trilayer=20.0,
    p_trilayer=-0.4,
    q_trilayer=0.5,
    r_trilayer=0.5,
    beta_bilayer=4.0,
    q_bilayer=0.75,
    r_bilayer=0.3,
    r_strain_bilayer=1.5,
    curl_limit_bilayer=10.0,
    m_bilayer=0.85,
    offset_bilayer=0.5,
    threshold_constant=400.0,
    threshold_coverage_exponent=0.8,
    threshold_kirigami_constant=0.1,
    threshold_saturation=0.2,
    threshold_thickness_constant=50.0,
)
#: the law as it was before p_t, r_t, r_s, K, δ, k, g and h: a calibration file without them
#: reads so
BARE_LAW = {
    key: LAW[key]
    for key in (
        "beta_trilayer",
        "q_trilayer",
        "beta_bilayer",
        "q_bilayer",
        "r_bilayer",
        "m_bilayer",
        "threshold_constant",
        "threshold_coverage_exponent",
    )
}
RANGE = dict(
    lam=[1.1, 2.0],
    L=[0.03, 0.08],
    t_s=[0.0011, 0.0011],
    t_k=[0.001, 0.0016],
    n=[0.19, 0.32],
    E_k_over_E_s=[4.3, 7.8],
)


@pytest.fixture
def law(tmp_path, monkeypatch):
    """A calibration file with LAW and RANGE, in use through KIRICALC_CALIBRATION."""
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(dict(constants=LAW, range=RANGE)))
    monkeypatch.setenv("KIRICALC_CALIBRATION", str(path))
    return path


def design(**kw):
    base = dict(substrate=SUB, kirigami=KG, L=0.04, lam=1.6, n=N)
    base.update(kw)
    return k.Design(base.pop("substrate"), base.pop("kirigami"), **base)


def _reference(d, lam, stack, L, c=LAW):
    """κL and H/L of the law at 50 digits, the threshold's laminate from tests/refs.py."""
    lam = F(lam)
    s = 1 - 1 / lam
    slender = F(L) / F(d.kirigami.thickness)
    if stack == "bilayer":
        free = (
            F(c["beta_bilayer"])
            * s ** F(c["q_bilayer"])
            * slender ** (F(c["r_bilayer"]) + F(c.get("r_strain_bilayer", 0)) * s)
        )
        limit = c.get("curl_limit_bilayer")
        x = free if limit is None else free / (1 + free / F(limit))
        curl = (1 - mp.cos(x / 2)) / x if x <= 2 * mp.pi else 2 / x
        # the substrate's mid-surface, δ t_k inside the curl: 2δ t_k/L once past a half turn
        inside = F(c.get("offset_bilayer", 0)) * (1 - mp.cos(min(x / 2, mp.pi))) / slender
        return x, max(F(c["m_bilayer"]) * curl - inside, F(0))
    # the threshold's stiffness ratio: the unstretched trilayer, D about its mid-plane, Y
    E_s, t0, E_k, t_k, n = map(
        F, (d.substrate.E, d.substrate.thickness, d.kirigami.E, d.kirigami.thickness, d.n)
    )
    D0 = D_tri(E_s, t0, E_k, t_k, n)
    Y0 = E_s * t0 + 2 * n * E_k * t_k
    rho = 2 * n * E_k * t_k / (E_s * t0)
    T = n * E_k / E_s * (t0 / F(L)) ** 2
    q = (
        F(c["threshold_constant"])
        * n ** F(c["threshold_coverage_exponent"])
        * (1 + F(c.get("threshold_kirigami_constant", 0)) * rho)
        * D0
        / (Y0 * F(L) ** 2)
    )
    h, g = F(c.get("threshold_thickness_constant", 0)), F(c.get("threshold_saturation", 0))
    s_c = q / (1 + h * T + g * q)
    if s <= s_c:
        return F(0), F(0)
    x = mp.sqrt(
        F(c["beta_trilayer"])
        * n ** F(c.get("p_trilayer", 0))
        * s ** F(c["q_trilayer"])
        * slender ** F(c.get("r_trilayer", 0))
        * (s - s_c)
    )
    return x, pyramid(x)


@pytest.mark.parametrize("stack", ["trilayer", "bilayer"])
@pytest.mark.parametrize("lam", [1.05, 1.3, 1.6, 2.0, 3.0, 20.0])
@pytest.mark.parametrize("kir", [KG, KW])
def test_the_law_equals_a_50_digit_reference(stack, lam, kir):
    d = design(kirigami=kir)
    # the law, and the law of a calibration file written before its newer constants
    for c in (LAW, BARE_LAW):
        kL, hl = cal.calibrated(d, lam - 1.0, stack, 0.04, c)
        x, h = _reference(d, lam, stack, 0.04, c)
        if x == 0:
            assert kL == 0.0 and hl == 0.0
        else:
            assert_rel(float(kL), x, 1e-13, f"{stack} {lam} kL")
            assert_rel(float(hl), h, 1e-13, f"{stack} {lam} H/L")


def test_below_the_threshold_the_trilayer_is_flat_and_above_it_grows_as_a_pitchfork():
    d = design()
    lam_c = float(cal.threshold_of(d, 0.04, LAW))
    s_c = 1 - 1 / lam_c
    assert cal.calibrated(d, lam_c * (1 - 1e-9) - 1, "trilayer", 0.04, LAW)[1] == 0.0
    # (κL)² ∝ s − s_c just above: the ratio is the same at two small distances
    ratios = []
    for ds in (1e-7, 4e-7):
        s = s_c + ds
        kL, _ = cal.calibrated(d, 1 / (1 - s) - 1, "trilayer", 0.04, LAW)
        ratios.append(kL**2 / ds)
    assert ratios[0] == pytest.approx(ratios[1], rel=1e-5)
    # a bilayer has no threshold: it bends at any pre-stretch
    assert cal.calibrated(d, 1e-6, "bilayer", 0.04, LAW)[1] > 0


def test_the_bilayer_s_height_peaks_where_its_arms_curl_most_and_falls_beyond():
    d = design()
    lam = np.linspace(1.01, 5.0, 4000)
    kL, hl = cal.calibrated(d, lam - 1.0, "bilayer", 0.04, LAW)
    peak = np.argmax(hl)
    # m (1 − cos(x/2))/x − δ (t_k/L)(1 − cos(x/2)) is largest where its derivative vanishes:
    # m (x sin(x/2) − 2 (1 − cos(x/2)))/(2x²) = δ (t_k/L) sin(x/2)/2
    m, a = F(0.85), F(0.5) * F(KG.thickness) / F(0.04)

    def height(x):
        return m * (1 - mp.cos(x / 2)) / x - a * (1 - mp.cos(x / 2))

    x = mp.findroot(lambda x: mp.diff(height, x), 4.4)
    assert kL[peak] == pytest.approx(float(x), abs=0.01)
    assert hl[peak] == pytest.approx(float(height(x)), rel=1e-5)  # on a grid of 4000 λ
    # without the offset, the arcs' own peak: x sin(x/2) = 2 (1 − cos(x/2)), at 0.362 m_b
    bare = dict(LAW, offset_bilayer=0.0)
    kL0, hl0 = cal.calibrated(d, lam - 1.0, "bilayer", 0.04, bare)
    x0 = mp.findroot(lambda x: x * mp.sin(x / 2) - 2 * (1 - mp.cos(x / 2)), 4.6)
    assert kL0[np.argmax(hl0)] == pytest.approx(float(x0), abs=0.01)
    assert hl0.max() == pytest.approx(float(m * (1 - mp.cos(x0 / 2)) / x0), rel=1e-6)
    assert np.all(np.diff(hl[:peak]) > 0) and np.all(np.diff(hl[peak + 1 :]) < 0)


def test_the_curvature_s_dependence_on_the_size():
    d = design()
    # a large trilayer: no threshold left, (κL)² = β_t n^p_t s^q_t (L/t_k)^r_t s
    big = cal.calibrated(d, 0.6, "trilayer", 1e3, LAW)[0]
    slender = 1e3 / KG.thickness
    share = d.n ** LAW["p_trilayer"]
    assert big**2 == pytest.approx(
        LAW["beta_trilayer"] * share * 0.375**1.5 * slender**0.5, rel=1e-9
    )
    # the bilayer's free curl κ₀ = κL/(1 − κL/K) grows as (L/t_k)^(r_b + r_s s)
    a, b = (cal.calibrated(d, 0.6, "bilayer", L, LAW)[0] for L in (0.03, 0.06))
    K = LAW["curl_limit_bilayer"]
    assert (b / (1 - b / K)) / (a / (1 - a / K)) == pytest.approx(
        2 ** (LAW["r_bilayer"] + LAW["r_strain_bilayer"] * 0.375), rel=1e-13
    )
    # and saturates: its κL stays below K however large the sheet
    assert cal.calibrated(d, 0.6, "bilayer", 1e3, LAW)[0] < K


def test_a_design_outside_the_range_is_named_with_its_bound(law):
    assert cal.in_range(design()) == (True, "")
    inside, why = cal.in_range(design(L=0.2))
    assert not inside and why.startswith("L = 0.2 is outside the fitted 0.03-0.08")
    assert not cal.in_range(design(shape="cap"))[0]
    inside, _ = cal.in_range(design(L=np.array([0.04, 0.2])))
    assert inside.tolist() == [True, False]


def test_auto_is_the_calibrated_law_inside_the_range_and_the_paper_s_outside(law):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = design(model="auto").predict()
    x, h = _reference(design(), 1.6, "trilayer", 0.04)
    assert_rel(got.hl, h, 1e-13, "auto inside")
    assert_rel(got.kL, x, 1e-13, "auto inside")
    with pytest.warns(cal.CalibrationWarning, match="paper's model is used"):
        out = design(model="auto", n=1.0).predict()
    assert out.hl == design(n=1.0).predict().hl
    # "calibrated" extrapolates, with a warning
    with pytest.warns(cal.CalibrationWarning, match="extrapolates"):
        design(model="calibrated", n=1.0).predict()
    # arrays: each design on its own side
    with pytest.warns(cal.CalibrationWarning):
        mixed = design(model="auto", L=np.array([0.04, 0.2])).predict()
    assert mixed.hl[0] == got.hl and mixed.hl[1] == design(L=0.2).predict().hl


def test_the_model_is_checked():
    with pytest.raises(ValueError, match="argument 'model' must be one of"):
        design(model="fe")


@pytest.mark.parametrize("target", [0.15, 0.25, 0.3])
def test_inverse_design_under_the_calibrated_law_returns_its_target(law, target):
    d = design(model="calibrated")
    sol = k.prestretch_for_height(d, hl=target)
    assert sol.feasible
    assert d.replace(lam=sol.lam).predict().hl == pytest.approx(target, rel=1e-12)
    sol = k.size_for_height(d, hl=target)
    assert sol.feasible
    assert d.replace(L=sol.L).predict().hl == pytest.approx(target, rel=1e-12)
    sol = k.size_for_height(d, height=target * 0.05)
    assert d.replace(L=sol.L).predict().H == pytest.approx(target * 0.05, rel=1e-12)


def test_a_target_above_the_calibrated_plateau_is_infeasible_not_the_paper_s(law):
    sol = k.prestretch_for_height(design(model="auto", stack="bilayer"), hl=0.4)
    assert not sol.feasible and "largest H/L the calibrated law reaches" in sol.reason
    # the paper's model would have an answer
    assert k.prestretch_for_height(design(stack="bilayer"), hl=0.4).feasible


def test_the_calibrated_bilayer_s_size_is_the_smallest_that_reaches_the_target(law):
    d = design(model="calibrated", stack="bilayer", lam=1.3)
    L = np.geomspace(1e-3, 1.0, 2000)
    hl = d.replace(L=L).predict().hl
    target = 0.5 * hl.max()
    sol = k.size_for_height(d, hl=target)
    assert sol.feasible and sol.L == pytest.approx(L[np.argmax(hl >= target)], rel=5e-3)
    assert d.replace(L=sol.L).predict().hl == pytest.approx(target, rel=1e-12)
    # above the arms' maximum at any size: infeasible, and said so
    bad = k.size_for_height(d, hl=0.35)
    assert not bad.feasible and "at any size" in bad.reason


def test_the_rescaling_under_the_calibrated_law_keeps_the_bilayer_s_height(law):
    bi = design(model="calibrated", stack="bilayer", lam=1.3, L=0.05)
    r = k.rescale_to_trilayer(bi)
    hl = bi.predict().hl
    assert r.hl == pytest.approx(hl, rel=1e-14)
    assert r.model == r.same_L.model == r.same_lam.model == "calibrated"
    tri = bi.replace(stack="trilayer")
    assert tri.replace(L=r.same_lam.L).predict().hl == pytest.approx(hl, rel=1e-11)
    if r.same_L.feasible:
        assert tri.replace(lam=r.same_L.lam).predict().hl == pytest.approx(hl, rel=1e-11)
    g = k.rescale_to_trilayer(bi, lam=1.5)
    assert tri.replace(lam=1.5, L=g.general.L).predict().hl == pytest.approx(hl, rel=1e-11)


def test_the_rescaling_s_smallest_size_is_where_an_endless_stretch_just_reaches_the_height(law):
    # as λ → ∞ (s → 1) the trilayer's κL tends to a limit that grows with L: at L_min it is
    # the pyramid's κL for the bilayer's H/L (the reference at s = 1 − 1e-30, 50 digits)
    bi = design(model="calibrated", stack="bilayer", lam=1.3, L=0.05)
    r = k.rescale_to_trilayer(bi)
    hl = F(float(r.hl))
    x_h = 8 * hl / mp.sqrt((1 - 2 * hl) * (1 + 2 * hl))
    tri = bi.replace(stack="trilayer")
    x, _ = _reference(tri, mp.mpf(10) ** 30, "trilayer", float(r.L_min))
    assert abs(x / x_h - 1) < 1e-12
    # just above L_min some pre-stretch reaches the height; just below none does
    assert k.rescale_to_trilayer(bi, L=1.01 * float(r.L_min)).general.feasible
    assert not k.rescale_to_trilayer(bi, L=0.99 * float(r.L_min)).general.feasible


def _campaign_csv(path, rows):
    from kiricalc.campaign import COLUMNS

    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: ("" if r.get(c) is None else r[c]) for c in COLUMNS})


#: the law the fit's form can recover: its threshold fits h, with g = 0
FIT_LAW = dict(LAW, threshold_saturation=0.0)


def _synthetic_rows():
    """Rows whose H/L is FIT_LAW's exactly (a campaign the law fits with no error)."""
    warnings.simplefilter("ignore", cal.CalibrationWarning)
    rows = []
    for kir, name in ((KG, "kg-fe"), (KW, "kw")):
        for L in (0.03, 0.045, 0.06, 0.08):
            for w in (1 / 16, 1 / 10):
                for stack in ("trilayer", "bilayer"):
                    n = k.cross_area_fraction(w)
                    d = design(kirigami=kir, n=n, L=L)
                    lam_c = float(cal.threshold_of(d, L, FIT_LAW)) if stack == "trilayer" else None
                    for lam in (1.1, 1.3, 1.5, 1.7, 2.0):
                        _, h = cal.calibrated(d, lam - 1, stack, L, FIT_LAW)
                        rows.append(
                            dict(
                                lam=lam,
                                L=L,
                                substrate="substrate-fe",
                                kirigami=name,
                                stack=stack,
                                t_k=kir.thickness,
                                w_over_L=w,
                                n=n,
                                level="quick",
                                hl_mid=float(h),
                                lam_c=lam_c,
                                trusted=True,
                                hl_closed_form=0.3,
                                error=None,
                            )
                        )
    return rows


def test_the_fit_recovers_the_constants_of_a_campaign_made_by_the_law(tmp_path):
    path = tmp_path / "c.csv"
    rows = _synthetic_rows()
    # a failed point is left out of the fit
    rows.append(dict(rows[0], hl_mid=None, trusted=False, error="FESolveError: no"))
    _campaign_csv(path, rows)
    read = cal.read_rows(str(path))
    assert len(read) == len(rows) - 1
    fitted = cal.fit(read)
    for key, value in FIT_LAW.items():
        assert fitted["constants"][key] == pytest.approx(value, rel=1e-6), key
    assert fitted["fit"]["max_rel_error"] < 1e-8
    cv = cal.cross_validate(read, folds=4)
    assert cv["max_rel_error"] < 1e-6 and cv["threshold_max_abs_error"] < 1e-8


def test_a_file_that_is_not_a_campaign_s_is_an_error_naming_it(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="x.csv"):
        cal.read_rows(str(bad))
    with pytest.raises(ValueError, match="missing.csv"):
        cal.read_rows(str(tmp_path / "missing.csv"))


def test_the_shipped_calibration_states_its_provenance_range_and_held_out_error():
    doc = cal.calibration()
    assert set(doc["provenance"]) >= {"fe_level", "package_version", "date", "source", "rows"}
    assert set(doc["range"]) == set(cal.RANGE_KEYS)
    assert doc["range"]["lam"] == [1.1, 2.0]
    assert doc["range"]["L"] == [0.03, 0.08]
    cv = doc["cross_validation"]
    assert cv["points"] > 100 and 0 < cv["rms_rel_error"] <= cv["max_rel_error"]
    # the dataset ships beside it, and the shipped constants are its fit
    data = os.path.join(os.path.dirname(cal.__file__), "data", doc["provenance"]["source"])
    rows = cal.read_rows(data)
    assert len(rows) == doc["provenance"]["rows"]
    refit = cal.fit(rows)["constants"]
    # the least-squares minimum is flat along a few combinations of the bilayer's constants, so
    # that another machine's BLAS kernels or another SciPy move their seventh digit (seen: 6e-9
    # relative on one machine, 4e-7 for beta_bilayer with SciPy 1.17); a stale fit or another
    # dataset moves them by far more
    for key, value in doc["constants"].items():
        assert refit[key] == pytest.approx(value, rel=1e-5), key


def test_the_shipped_law_is_near_the_fe_on_the_reference_cross():
    # the reference cross is not in the campaign (w/L = 1/12 lies between its 1/16 and 1/10):
    # the FE's converged H/L (docs/accuracy.md) at λ = 1.6 and 2.0
    d = k.Design(
        SUB, KG, L=0.04, lam=np.array([1.6, 2.0]), n=k.cross_area_fraction(), model="calibrated"
    )
    hl = d.predict().hl
    assert hl[0] == pytest.approx(0.2799, rel=0.06)
    assert hl[1] == pytest.approx(0.349, rel=0.06)
