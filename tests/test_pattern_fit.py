"""The law fitted to one pattern: the constants back from rows the law made, the held-out
error, and the choice of FE points (with the FE replaced by the law, so that it is exact)."""

import numpy as np
import pytest

import kiricalc as k
from kiricalc import campaign, patterns
from kiricalc import pattern_fit as pf

DESIGN = k.Design(k.preset("substrate"), k.preset("kg"), L=0.04, lam=2.0, n=0.6, thinning=True)
LAW = dict(threshold_constant=300.0, threshold_thickness_constant=2000.0, beta_trilayer=20.0,
           q_trilayer=0.5, r_trilayer=0.3)  # fmt: skip


def _hl(L, lam, law=LAW):
    """The law's H/L, written out here (not pattern_fit.predict): the pyramid of eq50 on
    (κL)² = β s^q (L/t_k)^r (s − s_c), s_c = c q1/(1 + h T)."""
    from kiricalc.threshold import stiffness_ratio, thickness_share

    tri = DESIGN.replace(L=L)
    s_c = (
        law["threshold_constant"]
        * stiffness_ratio(tri)
        / L**2
        / (1 + law["threshold_thickness_constant"] * thickness_share(tri))
    )
    s = 1 - 1 / lam
    x2 = law["beta_trilayer"] * s ** law["q_trilayer"] * (L / 1.6e-3) ** law["r_trilayer"]
    x = np.sqrt(x2 * max(s - s_c, 0.0))
    return x / (2 * np.sqrt(x * x + 16)), 1 / (1 - s_c)


def _rows(points, law=LAW):
    out = []
    for L, lam in points:
        hl, lam_c = _hl(L, lam, law)
        out.append(dict(L=L, lam=lam, hl_mid=hl, lam_c=lam_c))
    return out


def test_the_fit_gives_the_laws_constants_back_and_holds_out_exactly():
    rows = _rows([(L, lam) for L in (0.03, 0.045, 0.06) for lam in (1.6, 1.8, 2.0)])
    got = pf.fit_pattern(rows, DESIGN)
    for key, value in LAW.items():
        assert got[key] == pytest.approx(value, rel=1e-9)
    errors = pf.held_out_errors(rows, DESIGN)
    assert errors["by"] == "size" and errors["points"] == 9
    assert errors["rms_rel_error"] < 1e-9 and errors["threshold_max_abs_error"] < 1e-9


def test_one_size_fits_no_size_exponents():
    got = pf.fit_pattern(_rows([(0.04, lam) for lam in (1.7, 1.85, 2.0)]), DESIGN)
    assert got["r_trilayer"] == 0.0 and got["threshold_thickness_constant"] == 0.0


def test_too_few_points_above_the_threshold_are_an_error():
    with pytest.raises(ValueError, match="fewer than two"):
        pf.fit_pattern(_rows([(0.04, 1.001), (0.04, 2.0)]), DESIGN)


def test_the_calibration_chooses_its_points_within_the_budget(monkeypatch):
    calls = []

    def fake(plan, **options):
        calls.append([(p["L"], p["lam"]) for p in plan.points])
        rows = _rows([(p["L"], p["lam"]) for p in plan.points])
        return [dict(r, key=key) for r, key in zip(rows, plan.keys)], len(rows)

    monkeypatch.setattr(campaign, "run_campaign", fake)
    monkeypatch.setattr(campaign, "scene_key", lambda p, o: f"{p['L']:.6g}|{p['lam']:.6g}")
    lotus = patterns.lotus()
    record = pf.calibrate_pattern(lotus, DESIGN, budget=14)
    # first the box's two ends at its largest pre-stretch, then a round a path for each of the
    # two workers, each of at most four targets at one size
    assert calls[0] == [(0.03, 2.0), (0.06, 2.0)]
    for c in calls[1:]:
        sizes = {L for L, _ in c}
        assert len(sizes) <= 2 and all(sum(L == s for L, _ in c) <= 4 for s in sizes)
    assert sum(map(len, calls)) <= 14
    assert record["fit"]["sizes"] >= 3
    for key, value in LAW.items():
        assert record["constants"][key] == pytest.approx(value, rel=1e-8)
    assert record["cross_validation"]["rms_rel_error"] < 1e-8
    assert record["range"]["L"] == [0.03, 0.06] and record["range"]["lam"][1] == 2.0
    assert record["stacks"] == ["trilayer"] and record["provenance"]["pattern"] == "lotus"
    # exact data: the jackknife agrees at once, so it stops before the budget
    assert len(record["points"]) < 14


def test_a_saddle_or_a_fold_through_is_left_out_of_the_heights_but_not_the_threshold():
    rows = _rows([(L, lam) for L in (0.03, 0.045, 0.06) for lam in (1.6, 1.8, 2.0)])
    bad = [dict(rows[2], hl_mid=0.01, stable=False), dict(rows[5], hl_mid=0.02, trusted=False)]
    got = pf.fit_pattern([r for i, r in enumerate(rows) if i not in (2, 5)] + bad, DESIGN)
    for key, value in LAW.items():
        assert got[key] == pytest.approx(value, rel=1e-9)
    # a size whose only points are saddles still gives its threshold
    only = [dict(r, stable=False) if r["L"] == 0.03 else r for r in rows]
    assert pf.fit_pattern(only, DESIGN)["threshold_constant"] == pytest.approx(300.0, rel=1e-9)


def test_thresholds_that_fall_faster_than_the_law_give_h_zero_not_a_negative_one():
    # the law's h is >= 0 (kiricalc.threshold refuses a negative one): thresholds made with
    # h = -30 fit with h = 0, and the law evaluates
    law = dict(LAW, threshold_thickness_constant=-30.0)
    rows = _rows([(L, lam) for L in (0.03, 0.045, 0.06) for lam in (1.6, 1.8, 2.0)], law)
    got = pf.fit_pattern(rows, DESIGN)
    assert got["threshold_thickness_constant"] == 0.0 and got["threshold_constant"] > 0
    assert np.all(np.isfinite(pf.predict(got, DESIGN, 0.04, np.array([1.6, 2.0]))))
