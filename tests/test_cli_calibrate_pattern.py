"""A pattern's own calibration on the command line: written by calibrate --pattern (the FE
replaced by a law, so that the test is fast and exact) and used by the closed-form commands."""

import json

import pytest
from test_pattern_fit import LAW, _rows
from typer.testing import CliRunner

from kiricalc import campaign, patterns
from kiricalc.cli import app

ELL = ["--pattern", "polygon", "--pattern-file", "examples/patterns/ell.json"]


def run(*args, code=0):
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == code, (args, result.output, result.exception)
    return result


@pytest.fixture
def calibrated_ell(tmp_path, monkeypatch):
    monkeypatch.setenv("KIRICALC_CACHE", str(tmp_path))

    def fake(plan, **options):
        rows = _rows([(p["L"], p["lam"]) for p in plan.points])
        return [dict(r, key=key) for r, key in zip(rows, plan.keys)], len(rows)

    monkeypatch.setattr(campaign, "run_campaign", fake)
    monkeypatch.setattr(campaign, "scene_key", lambda p, o: f"{p['L']:.6g}|{p['lam']:.6g}")
    res = run("calibrate", *ELL, "--budget", "12", "--json")
    return json.loads(res.stdout), res.stderr


def test_calibrate_writes_the_patterns_law_into_the_cache(calibrated_ell, tmp_path):
    record, log = calibrated_ell
    ell = patterns.read_polygon("examples/patterns/ell.json")
    from kiricalc.calibration_store import pattern_key

    assert record["out"] == str(tmp_path / "calibrations" / f"{pattern_key(ell)}.json")
    assert record["constants"]["beta_trilayer"] == pytest.approx(LAW["beta_trilayer"], rel=1e-8)
    assert record["range"]["L"] == pytest.approx([0.75 * ell.L, 1.5 * ell.L])
    assert "kiricalc: calibrate: the polygon pattern (key" in log


def test_every_closed_form_command_then_uses_it(calibrated_ell):
    record, _ = calibrated_ell
    out = json.loads(run("predict", "--lam", "1.8", "--json", *ELL).stdout)
    assert out["model"] == "calibrated"
    assert out["calibration"]["source"] == record["out"]
    assert out["calibration"]["pattern"] == "polygon"
    # the pattern's own threshold law, and its trilayer only: the bilayer column is the paper's
    assert out["results"]["trilayer"]["lam_c"] == pytest.approx(
        _rows([(out["design"]["L"], 1.8)])[0]["lam_c"], rel=1e-12
    )
    assert out["results"]["trilayer"]["hl"] == pytest.approx(
        _rows([(out["design"]["L"], 1.8)])[0]["hl_mid"], rel=1e-12
    )
    assert out["results"]["bilayer"]["model"] == "paper"
    table = run("predict", "--lam", "1.8", *ELL).stdout
    assert "calibrated model (fitted on the polygon)" in table
    sweep = run("sweep", "--lam-range", "1.2:2.0:0.4", *ELL, "--json")
    assert "no calibration" not in sweep.stderr
    # a bilayer on the pattern has no calibration of its own
    bi = run("predict", "--lam", "1.8", "--stack", "bilayer", "--json", *ELL)
    assert json.loads(bi.stdout)["model"] == "paper"
    assert "no calibration for the bilayer of the polygon" in bi.stderr


def test_a_rough_calibration_is_used_and_said_to_be_rough(calibrated_ell):
    import kiricalc.calibration as cal

    record, _ = calibrated_ell
    doc = json.loads(open(record["out"]).read())
    doc["cross_validation"]["rms_rel_error"] = 0.53
    doc["cross_validation"]["threshold_max_abs_error"] = 0.084
    with open(record["out"], "w") as f:
        json.dump(doc, f)
    cal._load.cache_clear()
    res = run("predict", "--lam", "1.8", "--json", *ELL)
    assert json.loads(res.stdout)["model"] == "calibrated"
    (line,) = res.stderr.splitlines()
    assert "calibration" in line and "rough" in line and "53%" in line and "0.084" in line


@pytest.mark.slow
def test_calibrate_runs_the_fe_on_a_polygon_and_resumes_from_its_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("KIRICALC_CACHE", str(tmp_path))
    square = ["--pattern", "polygon", "--pattern-file", "examples/patterns/square.json"]
    args = ("calibrate", *square, "--substrate", "substrate-fe", "--kirigami", "kg-fe",
            "--budget", "4", "--json")  # fmt: skip
    first = run(*args)
    record = json.loads(first.stdout)
    assert record["fit"]["points"] == 4 and record["fit"]["sizes"] == 3
    # the FE's thresholds: the square's 1.058 at its own size (28.3 mm, the table's) lies
    # between those at the box's ends, and the law passes through them to 0.01
    assert record["range"]["lam"][0] < 1.058385 < max(p["lam_c"] for p in record["points"])
    assert record["cross_validation"]["threshold_max_abs_error"] < 0.01
    assert all(p["stable"] and p["key"] for p in record["points"])
    # the same command again solves nothing: every point is in the cache
    again = run(*args)
    assert "0 solved" in again.stderr and "solved, 0 cached" not in again.stderr
    assert json.loads(again.stdout)["constants"] == record["constants"]


def test_design_sweep_and_rescale_name_the_calibration_that_answered(calibrated_ell):
    record, _ = calibrated_ell
    sweep = json.loads(run("sweep", "--lam-range", "1.6:2.0:0.2", *ELL, "--json").stdout)
    assert sweep["calibration"]["source"] == record["out"]
    design = json.loads(run("design", "--hl", "0.1", "--L", "30mm", *ELL, "--json").stdout)
    assert design["model"] == "calibrated" and design["calibration"]["source"] == record["out"]
    # rescale answers for a bilayer, which the pattern's calibration does not cover
    out = CliRunner().invoke(app, ["rescale", "--lam", "1.3", *ELL, "--json"]).stdout
    rescale = json.loads(out)
    assert rescale["model"] == "paper" and rescale["calibration"] is None
