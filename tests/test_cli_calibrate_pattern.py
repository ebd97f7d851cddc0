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
