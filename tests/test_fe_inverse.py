"""FE-verified inverse design: a few FE checks to the pre-stretch whose FE H/L is the target."""

import json
import math

import pytest
from typer.testing import CliRunner

import kiricalc as k
from kiricalc.cli import EXIT_BAD_INPUT, app
from kiricalc.fe.inverse import _model_root, _shape, prestretch_for_fe_height

SUB, KG = k.preset("substrate-fe"), k.preset("kg-fe")


def reference(**kw):
    return k.Design(SUB, KG, L=0.04, lam=1.5, n=k.cross_area_fraction(), thinning=True, **kw)


@pytest.fixture(scope="module")
def verified():
    return prestretch_for_fe_height(reference(), hl=0.25)


def test_the_reference_cross_reaches_its_target_in_a_few_fe_solves(verified):
    v = verified
    assert v.converged and v.reason == ""
    assert abs(v.hl - 0.25) <= 0.01 * 0.25 and len(v.solves) <= 3
    # the answer is the last check's, and it is the FE's own H/L there
    assert v.solves[-1]["lam"] == v.lam and v.solves[-1]["hl"] == v.hl == v.result.results[0].hl_mid
    # above the threshold (a trilayer below it stays flat); the calibrated closed form it starts
    # from is close, the paper's, which is flat-blind, puts its pre-stretch below λ_c
    assert v.lam > v.lam_c == pytest.approx(1.3167, abs=1e-3)
    assert v.lam_closed_form == pytest.approx(v.lam, abs=0.05)
    assert k.prestretch_for_height(reference(), hl=0.25).lam < v.lam_c
    assert v.seconds >= sum(s["seconds"] for s in v.solves)


def test_the_model_is_the_calibrated_law_with_the_fe_threshold_and_has_no_root_above_its_plateau():
    from kiricalc.calibration import calibration

    d = reference()
    c = calibration()["constants"]
    lam_c = 1.3
    assert _shape(d, 1.3, lam_c) == 0.0 and _shape(d, 1.29, lam_c) == 0.0
    # (κL)² = β n^p s^q (L/t_k)^r (s − s_c) with the given λ_c, and the pyramid's height
    s, s_c = 1 - 1 / 1.6, 1 - 1 / 1.3
    slender = d.L / d.kirigami.thickness
    amplitude = c["beta_trilayer"] * d.n ** c["p_trilayer"]
    x = math.sqrt(amplitude * s ** c["q_trilayer"] * slender ** c["r_trilayer"] * (s - s_c))
    assert _shape(d, 1.6, lam_c) == pytest.approx(x / (2 * math.hypot(x, 4)), rel=1e-12)
    # without an FE threshold yet, the law's own
    assert _shape(d, 1.6, None) == pytest.approx(
        float(d.replace(model="calibrated").with_prestretch(lam=1.6).predict().hl), rel=1e-12
    )
    root = _model_root(d, 0.2, 1.0, lam_c, lam_c + 1e-6, 2.5)
    assert _shape(d, root, lam_c) == pytest.approx(0.2, rel=1e-9)
    # the pyramid saturates below ½: no λ up to 2.5 reaches 0.49 with c = 0.8
    assert _model_root(d, 0.49, 0.8, lam_c, lam_c + 1e-6, 2.5) is None


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(hl=0.5), "argument 'hl' must be in \\(0, 0.5\\); got 0.5"),
        (dict(hl=0.0), "argument 'hl'"),
        (dict(hl=0.2, rtol=0.0), "argument 'rtol'"),
        (dict(hl=0.2, max_solves=0), "argument 'max_solves'"),
    ],
)
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        prestretch_for_fe_height(reference(), **kwargs)


def test_a_search_out_of_solves_says_so_with_its_last_check():
    v = prestretch_for_fe_height(reference(), hl=0.2, rtol=1e-6, max_solves=1)
    assert not v.converged and "in 1 solves" in v.reason and len(v.solves) == 1
    assert v.hl == v.solves[0]["hl"] > 0


@pytest.mark.slow
def test_design_verify_on_the_command_line(verified):
    runner = CliRunner()
    res = runner.invoke(
        app,
        [
            "design",
            "--hl",
            "0.25",
            "--L",
            "40mm",
            "--substrate",
            "substrate-fe",
            "--kirigami",
            "kg-fe",
            "--verify",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["converged"] and out["lam"] == pytest.approx(verified.lam, rel=1e-12)
    # the design it evaluated: the cross's coverage and the FE's thinning
    assert (
        out["design"]["n"] == pytest.approx(k.cross_area_fraction()) and out["design"]["thinning"]
    )
    res = runner.invoke(app, ["design", "--hl", "0.25", "--lam", "1.5", "--verify"])
    assert res.exit_code == EXIT_BAD_INPUT and "--verify solves the pre-stretch" in res.stderr
    res = runner.invoke(app, ["design", "--hl", "0.25", "--L", "40mm", "--level", "2"])
    assert res.exit_code == EXIT_BAD_INPUT and "add --verify" in res.stderr


@pytest.mark.slow
def test_rescale_verify_solves_the_bilayer_and_each_feasible_route():
    res = CliRunner().invoke(
        app,
        [
            "rescale",
            "--lam",
            "1.2",
            "--L",
            "40mm",
            "--substrate",
            "substrate-fe",
            "--kirigami",
            "kg-fe",
            "--verify",
            "--json",
        ],
    )
    assert res.exit_code in (0, 3), res.output
    out = json.loads(res.stdout)
    checks = out["verify"]
    assert checks[0]["design"] == "bilayer" and checks[0]["lam_c"] is None
    assert [c["design"] for c in checks[1:]] == (
        ["trilayer, same L"] if out["same_L"]["feasible"] else []
    ) + (["trilayer, same lambda"] if out["same_lam"]["feasible"] else [])
    for c in checks:
        assert c["trusted"] and c["hl_fe"] >= 0 and c["hl_predicted"] == out["hl"]
    if out["same_lam"]["feasible"]:
        same_lam = checks[-1]
        assert same_lam["lam"] == 1.2 and same_lam["L"] == pytest.approx(out["same_lam"]["L"])
    # the paper's model: both routes exist, and each is checked
    res = CliRunner().invoke(
        app,
        [
            "rescale",
            "--lam",
            "1.2",
            "--L",
            "40mm",
            "--substrate",
            "substrate-fe",
            "--kirigami",
            "kg-fe",
            "--verify",
            "--json",
            "--model",
            "paper",
        ],
    )
    assert res.exit_code in (0, 3), res.output
    paper = json.loads(res.stdout)
    assert paper["model"] == "paper" and paper["verify"][-1]["design"] == "trilayer, same lambda"
