"""``kiricalc verify SCENE`` and ``threshold SCENE``: the file fills the options the command line
does not give, and a result's JSON runs again."""

import json

import pytest
from typer.testing import CliRunner

from kiricalc.cli import EXIT_BAD_INPUT, app

runner = CliRunner()

SCENE = """[design]
substrate = "substrate-fe"
kirigami = "kg-fe"
L = "40mm"
lam = [1.4]
stack = "trilayer"

[mesh]
level = "quick"
"""


def test_a_scene_file_runs_and_its_result_runs_again_with_an_override(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)
    res = runner.invoke(app, ["verify", str(scene), "--json"])
    assert res.exit_code == 0, res.output
    first = json.loads(res.stdout)
    assert first["scene"]["design"]["lam"] == ["1.4"] and first["scene"]["design"]["L"] == "40mm"
    assert first["design"]["substrate"] == "substrate-fe"
    # the quick level's documented H/L at 1.4 (docs/accuracy.md), to 0.5 %
    assert first["results"][0]["hl_mid"] == pytest.approx(0.1612, rel=5e-3)
    out = tmp_path / "result.json"
    out.write_text(res.stdout)
    again = json.loads(runner.invoke(app, ["verify", str(out), "--json"]).stdout)
    assert again["results"][0]["hl_mid"] == pytest.approx(first["results"][0]["hl_mid"], rel=1e-9)
    assert again["scene"] == first["scene"]
    # the command line wins over the file (λ = 1.2, below the threshold: a short flat path)
    other = json.loads(runner.invoke(app, ["verify", str(scene), "--lam", "1.2", "--json"]).stdout)
    assert other["scene"]["design"]["lam"] == ["1.2"] and other["results"][0]["lam"] == 1.2
    assert other["results"][0]["state"] == "flat"


def test_threshold_reads_the_same_file_and_leaves_out_what_it_does_not_take(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.replace('stack = "trilayer"', 'stack = "bilayer"'))
    res = runner.invoke(app, ["threshold", str(scene), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["lam_c"] is None and "lam" not in out["scene"]["design"]


@pytest.mark.parametrize("text, message", [
    ("[design]\nkirigam = 'kg'\n", "unknown key 'kirigam' in [design] (did you mean 'kirigami'?)"),
    ("[mesh]\nlevel = 'coarse'\n", "[mesh] level must be one of ['quick', 'standard'"),
    ("[pattern]\nname = 'star'\n", "[pattern] name must be one of"),
])  # fmt: skip
def test_a_bad_scene_is_one_line_and_status_2(tmp_path, text, message):
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    res = runner.invoke(app, ["verify", str(scene)])
    assert res.exit_code == EXIT_BAD_INPUT and message in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    missing = runner.invoke(app, ["verify", str(tmp_path / "none.toml")])
    assert missing.exit_code == EXIT_BAD_INPUT and "cannot read" in missing.stderr


# the lotus's sector and the star's tenth are solved in seconds but not in few of them: slow
@pytest.mark.slow
def test_a_lotus_scene_with_its_parameters_runs_and_records_them(tmp_path):
    scene = tmp_path / "lotus.toml"
    scene.write_text('[design]\nsubstrate = "substrate"\nkirigami = "kg"\n\n'
                     '[pattern]\nname = "lotus"\npetals = 8\nR = "20mm"\n')  # fmt: skip
    res = runner.invoke(app, ["threshold", str(scene), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # eight petals: the sector is a sixteenth, with mirror planes at 0 and 22.5°
    assert out["pattern"] == "lotus" and out["pattern_parameters"]["petals"] == 8
    assert out["scene"]["pattern"] == {"name": "lotus", "petals": "8", "R": "20mm"}
    assert 1.5 < out["lam_c"] < 1.9
    # the command line wins: its own parameters replace the file's
    again = runner.invoke(app, ["threshold", str(scene), "--json", "--pattern-param", "petals=10",
                                "--lam-max", "1.2"])  # fmt: skip
    assert json.loads(again.stdout)["pattern_parameters"]["petals"] == 10


@pytest.mark.slow
def test_a_polygon_scene_runs_from_its_file(tmp_path):
    from pathlib import Path

    star = Path(__file__).resolve().parents[1] / "examples" / "patterns" / "star.json"
    scene = tmp_path / "star.toml"
    scene.write_text(f'[design]\nsubstrate = "substrate"\nkirigami = "kg"\nlam = [1.3]\n\n'
                     f'[pattern]\nname = "polygon"\nfile = "{star}"\n')  # fmt: skip
    res = runner.invoke(app, ["verify", str(scene), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # the fold check watches the star's edges too (kiricalc.fe.edges)
    assert out["model"] == "sector" and out["copies"] == 10 and out["overlap_checked"] is True
    assert out["results"][0]["state"] == "positive" and out["results"][0]["stable"]


def test_an_unknown_pattern_parameter_in_a_scene_is_refused(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text('[pattern]\nname = "lotus"\npetal = 8\n')
    res = runner.invoke(app, ["threshold", str(scene)])
    assert res.exit_code == EXIT_BAD_INPUT and "did you mean 'petals'" in res.stderr
