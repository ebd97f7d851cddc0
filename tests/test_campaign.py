"""FE campaigns: the grid file, the content-hash cache, a real run on a 2-worker LocalCluster."""

import csv
import json

import pytest
from typer.testing import CliRunner

import kiricalc
from kiricalc.campaign import COLUMNS, load_campaign, run_campaign, scene_key, solve_path, write_csv
from kiricalc.cli import EXIT_BAD_INPUT, EXIT_FE_FAILED, app


def _write(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


GRID = """
[grid]
lam = [1.1, 1.2]
L = ["40mm", "0.05"]
kirigami = "kg-fe"
stack = ["trilayer", "bilayer"]
"""


def test_the_grid_is_every_combination_in_SI_with_the_defaults(tmp_path):
    c = load_campaign(_write(tmp_path, GRID))
    assert len(c.points) == 8
    # the last key of the grid's order varies fastest: here stack, after L and lam
    first, second = c.points[0], c.points[1]
    assert (first["lam"], first["L"], first["stack"]) == (1.1, 0.04, "trilayer")
    assert (second["lam"], second["L"], second["stack"]) == (1.1, 0.04, "bilayer")
    assert c.points[-1]["lam"] == 1.2 and c.points[-1]["L"] == 0.05
    # "40mm" is the same double as 0.04; defaults: the FE presets, the cross, the quick level
    assert first["substrate"] == "substrate-fe" and first["pattern"] == "cross"
    assert first["level"] == "quick" and first["thinning"] is True and first["w_over_L"] == 1 / 12
    assert first["t_s"] is None and c.fe_options == {}


@pytest.mark.parametrize(
    "text, message",
    [
        ("[grid]\nL = 0.04\n", "needs 'lam'"),
        ("[grid]\nlam = 1.5\nL = 0.04\nwidth = 2\n", "unknown \\[grid\\] key\\(s\\) \\['width'\\]"),
        ("[grid]\nlam = 1.5\nL = '40kPa'\n", "'L'"),
        ("[grid]\nlam = 1.5\nL = 0.04\nthinning = 'yes'\n", "'thinning' must be true or false"),
        ("[grid]\nlam = []\nL = 0.04\n", "'lam' is an empty list"),
        (
            "[grid]\nlam = 1.5\nL = 0.04\n[fe]\nmesh_sise = 0.1\n",
            "unknown \\[fe\\] key\\(s\\) \\['mesh_sise'\\]",
        ),
        ("[grid]\nlam = 1.5\nL = 0.04\n[solver]\n", "unknown table"),
        ("[grid\nlam = 1.5\n", "not valid TOML"),
        ("[grid]\nlam = [1.5, 0.9]\nL = 0.04\n", "point 2 .*'lam' must be >= 1; got 0.9"),
        ("[grid]\nlam = 1.5\nL = 0.04\nkirigami = 'kgg'\n", "did you mean 'kg'"),
        ("[grid]\nlam = 1.5\nL = 0.04\nkirigmi = 'kw'\n", "did you mean 'kirigami' for 'kirigmi'"),
        ("[grid]\nlam = 1.5\nL = 0.04\nkirigami = 'substrate'\n", "a substrate preset"),
    ],
)
def test_a_bad_campaign_file_is_an_error_naming_the_file_and_the_key(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as err:
        load_campaign(path)
    assert path in str(err.value)


def test_the_key_is_a_content_hash_of_the_scene_and_the_version(tmp_path, monkeypatch):
    c = load_campaign(_write(tmp_path, GRID))
    p = dict(c.points[0])
    assert scene_key(p, {}) == scene_key(dict(p), {})
    assert scene_key(p, {}) != scene_key(dict(p, L=0.041), {})
    assert scene_key(p, {}) != scene_key(p, {"substrate_sublayers": 2})
    # the same material given as an explicit thickness equal to the preset's is the same scene
    # only in its numbers: the name carries the override, so it hashes apart
    t_s = kiricalc.preset("substrate-fe").thickness
    assert scene_key(p, {}) != scene_key(dict(p, t_s=t_s), {})
    before = scene_key(p, {})
    monkeypatch.setattr(kiricalc, "__version__", "0.0.0-other")
    assert scene_key(p, {}) != before
    # and of the code: another model under the same version is another key
    import kiricalc.campaign as campaign

    monkeypatch.undo()
    assert scene_key(p, {}) == before
    monkeypatch.setattr(campaign, "code_fingerprint", lambda: "another model")
    assert scene_key(p, {}) != before


#: a grid whose one solve fails fast (the fixture ``small``)
FAILING = (
    '[grid]\nlam = 1.6\nL = "40mm"\nstack = "bilayer"\n'
    "[fe]\nmax_iter = 1\nmin_step = 0.05\nsubstrate_sublayers = 1\n"
)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Two real FE checks (one flat below the threshold, one buckled), and one whose solve fails:
    a bilayer, Newton held to one iteration a step and the step to at least 0.05, on one element
    layer through the substrate given explicitly, so that the quick level's retry on two layers
    is not made and the failure costs one short path."""
    tmp = tmp_path_factory.mktemp("campaign")
    good, bad = tmp / "small.toml", tmp / "failing.toml"
    good.write_text('[grid]\nlam = [1.2, 1.4]\nL = "40mm"\n')
    bad.write_text(FAILING)
    cache = str(tmp / "cache")
    seen = []
    c = load_campaign(str(good))
    rows, solved = run_campaign(
        c, cache_dir=cache, workers=2, progress=lambda done, total, row: seen.append((done, total))
    )
    c_bad = load_campaign(str(bad))
    bad_rows, bad_solved = run_campaign(c_bad, cache_dir=cache, workers=2)
    assert solved == 2 and bad_solved == 1
    return dict(c=c, c_bad=c_bad, cache=cache, rows=rows + bad_rows, seen=seen)


def test_a_campaign_runs_on_two_workers_and_records_a_failed_point(small):
    assert [d for d, _ in small["seen"]] == [1, 2] and all(t == 2 for _, t in small["seen"])
    flat, buckled, failed = small["rows"]
    # below the threshold the sheet is flat; above it buckled, both beside their closed forms
    assert flat["error"] is None and flat["state"] == "flat" and flat["hl_mid"] < 1e-9
    assert (
        buckled["state"] == "positive" and buckled["stable"] is True and buckled["trusted"] is True
    )
    assert buckled["hl_mid"] == pytest.approx(0.1612, rel=5e-3)
    for r in (flat, buckled):
        assert r["lam_c"] == pytest.approx(1.3167, abs=1e-3)
        assert 1.0 < r["lam_c_estimate"] < 2.0 and r["hl_closed_form"] > 0
        assert r["iterations"] > 0 and r["factorizations"] > 0 and r["seconds"] > 0
        assert r["n"] == pytest.approx(kiricalc.cross_area_fraction())
    assert buckled["fe_over_closed"] == pytest.approx(buckled["hl_mid"] / buckled["hl_closed_form"])
    # the failed solve is a row with its error and the last converged λ, never dropped
    assert failed["lam"] == 1.6 and failed["error"].startswith("FESolveError")
    assert "last converged lam" in failed["error"] and failed["trusted"] is False
    assert failed["hl_mid"] is None and failed["hl_closed_form"] > 0


def test_a_repeated_campaign_solves_nothing(small):
    again, solved = run_campaign(small["c"], cache_dir=small["cache"], workers=2)
    assert solved == 0 and all(r["cached"] for r in again)
    for a, b in zip(small["rows"], again):
        assert {k: v for k, v in a.items() if k != "cached"} == {
            k: v for k, v in b.items() if k != "cached"
        }
    again, solved = run_campaign(small["c_bad"], cache_dir=small["cache"], workers=2)
    assert solved == 0 and again[0]["error"] == small["rows"][2]["error"]


def test_retry_failed_solves_only_the_failed_points_again(small):
    _, solved = run_campaign(small["c"], cache_dir=small["cache"], workers=1, retry_failed=True)
    assert solved == 0
    again, solved = run_campaign(
        small["c_bad"], cache_dir=small["cache"], workers=1, retry_failed=True
    )
    assert solved == 1 and not again[0]["cached"] and again[0]["error"].startswith("FESolveError")


def test_an_unreachable_scheduler_is_an_error_within_seconds(small):
    with pytest.raises(ConnectionError, match="tcp://127.0.0.1:9"):
        run_campaign(
            small["c_bad"], cache_dir=None, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0
        )


def test_the_csv_has_one_row_per_point_and_every_column(small, tmp_path):
    rows = small["rows"]
    out = tmp_path / "r.csv"
    write_csv(rows, str(out))
    with open(out) as f:
        read = list(csv.DictReader(f))
    assert len(read) == 3 and tuple(read[0]) == COLUMNS
    assert read[2]["hl_mid"] == "" and read[2]["error"].startswith("FESolveError")
    assert float(read[1]["hl_mid"]) == rows[1]["hl_mid"] and read[0]["error"] == ""


def test_the_command_writes_the_csv_and_says_what_it_solved(small, tmp_path):
    cache = small["cache"]
    grid = _write(tmp_path, '[grid]\nlam = [1.2, 1.4]\nL = "40mm"\n')
    out = tmp_path / "out.csv"
    res = CliRunner().invoke(app, ["campaign", grid, "--out", str(out), "--cache", cache, "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    # the same two scenes as the fixture's: lookups
    assert payload["points"] == 2 and payload["solved"] == 0 and payload["cached"] == 2
    assert out.exists() and len(out.read_text().splitlines()) == 3
    bad = _write(tmp_path, FAILING, "bad.toml")  # the fixture's failed point: a lookup too
    res = CliRunner().invoke(app, ["campaign", bad, "--out", str(out), "--cache", cache])
    assert res.exit_code == EXIT_FE_FAILED and "FESolveError" in res.stderr
    assert len(out.read_text().splitlines()) == 2  # the failed point's row is written
    invalid = _write(tmp_path, '[grid]\nlam = [1.5, 0.9]\nL = "40mm"\n', "invalid.toml")
    res = CliRunner().invoke(app, ["campaign", invalid, "--out", str(tmp_path / "no.csv")])
    assert (
        res.exit_code == EXIT_BAD_INPUT
        and "point 2" in res.stderr
        and "'lam' must be >= 1" in res.stderr
    )
    assert not (tmp_path / "no.csv").exists()
    res = CliRunner().invoke(app, ["campaign", str(tmp_path / "missing.toml"), "--out", str(out)])
    assert res.exit_code == EXIT_BAD_INPUT and "missing.toml" in res.stderr
    res = CliRunner().invoke(app, ["campaign", grid, "--out", str(out), "--workers", "0"])
    assert res.exit_code == EXIT_BAD_INPUT and "--workers" in res.stderr


def test_points_that_differ_in_lam_share_one_path_and_keep_what_it_reached(small, tmp_path):
    # the fixture's two points were one path: each row says so, and iterations count to its λ
    flat, buckled, _ = small["rows"]
    assert flat["path_points"] == buckled["path_points"] == 2
    assert flat["seconds"] == buckled["seconds"] and 0 < flat["iterations"] < buckled["iterations"]
    # a path that fails on its way to λ = 1.6 (Newton held to one iteration a step; one
    # substrate layer given, so no retry on two) still answers for λ = 1.2, which it reached,
    # and records the failure for 1.6
    grid = '[grid]\nlam = [1.2, 1.6]\nL = "40mm"\n'
    fe = "[fe]\nmax_iter = 1\nmin_step = 0.05\nsubstrate_sublayers = 1\n"
    c = load_campaign(_write(tmp_path, grid + fe))
    rows = solve_path(list(c.points), c.fe_options, keys=list(c.keys))
    assert rows[0]["error"] is None and rows[0]["state"] == "flat" and rows[0]["trusted"] is True
    assert rows[1]["error"].startswith("FESolveError") and rows[1]["hl_mid"] is None
    assert rows[1]["trusted"] is False and rows[1]["hl_closed_form"] > 0


MATS = """[[material]]
name = "mysil"
role = "kirigami"
C1 = "30kPa"
C2 = "5kPa"
thickness = "1.2mm"
stretch_range = [1.0, 2.5]
"""


def test_a_campaign_names_materials_of_a_file_and_its_points_carry_their_constants(tmp_path):
    from kiricalc.campaign import _design

    (tmp_path / "mats.toml").write_text(MATS)
    grid = tmp_path / "g.toml"
    grid.write_text(
        'materials = "mats.toml"\n[grid]\nlam = 1.5\nL = "40mm"\nkirigami = ["kg-fe", "mysil"]\n'
    )
    plan = load_campaign(str(grid))
    kg, mine = plan.points
    assert "materials" not in kg and mine["materials"]["mysil"]["C1"] == 30e3
    d = _design(mine)
    assert (d.kirigami.C1, d.kirigami.C2, d.kirigami.thickness) == (30e3, 5e3, 1.2e-3)
    assert d.kirigami.stretch_range == (1.0, 2.5)
    assert plan.keys[0] != plan.keys[1]
    # the points are plain data: a worker needs no file
    assert json.loads(json.dumps(mine)) == mine
    # the command-line option names the file instead
    other = tmp_path / "g2.toml"
    other.write_text('[grid]\nlam = 1.5\nL = "40mm"\nkirigami = "mysil"\n')
    with pytest.raises(ValueError, match="must be a preset"):
        load_campaign(str(other))
    assert (
        load_campaign(str(other), materials=str(tmp_path / "mats.toml")).points[0]["kirigami"]
        == "mysil"
    )
    res = CliRunner().invoke(
        app,
        [
            "campaign",
            str(other),
            "--out",
            str(tmp_path / "o.csv"),
            "--materials",
            str(tmp_path / "none.toml"),
        ],
    )
    assert res.exit_code == EXIT_BAD_INPUT and "none.toml" in res.stderr


def test_a_scene_file_is_a_campaign_over_its_pre_stretches(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text('[design]\nsubstrate = "substrate-fe"\nkirigami = "kg-fe"\n'
                     'lam_range = "1.2:1.6:0.2"\nL = "60mm"\n\n[pattern]\nname = "cross"\n'
                     '[mesh]\nlevel = "quick"\nsubstrate_layers = 2\n')  # fmt: skip
    c = load_campaign(str(scene))
    assert [p["lam"] for p in c.points] == [1.2, 1.4, 1.6]
    assert {(p["L"], p["kirigami"], p["pattern"], p["level"]) for p in c.points} == {
        (0.06, "kg-fe", "cross", "quick")
    }
    assert c.fe_options == {"substrate_sublayers": 2}
    bad = tmp_path / "bad.toml"
    bad.write_text('[design]\nlam = [1.4]\n\n[outputs]\nvtu = "x.vtu"\n')
    with pytest.raises(ValueError, match="no campaign counterpart"):
        load_campaign(str(bad))
