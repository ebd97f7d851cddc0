"""The CLI after a new user's trial (issue classes): one design model in every command, answers
outside the model's validity flagged, materials of one's own, errors that name the option."""

import json
import pathlib

import numpy as np
import pytest
from typer.testing import CliRunner

import kiricalc as k
from kiricalc.cli import EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_OUTSIDE_VALIDITY, app

runner = CliRunner()
SUB, KG = k.preset("substrate"), k.preset("kg")
N_CROSS = k.cross_area_fraction()


def run(*args, code=0, env=None):
    result = runner.invoke(app, list(args), env=env)
    assert result.exit_code == code, (args, result.exit_code, result.output, result.exception)
    return result


def run_json(*args, code=0, env=None):
    return json.loads(run(*args, "--json", code=code, env=env).stdout)


# -- the same options are the same design in every command --------------------------------------


def test_the_default_design_is_the_cross_with_its_coverage_and_a_thinned_substrate():
    out = run_json("predict", "--lam", "1.5", "--L", "60mm")
    assert out["design"]["n"] == N_CROSS and out["design"]["thinning"] is True
    assert out["design"]["pattern"] == "cross" and out["model"] == "calibrated"
    d = k.Design(SUB, KG, L=0.06, lam=1.5, n=N_CROSS, thinning=True, model="auto")
    assert out["results"]["trilayer"]["hl"] == d.predict().hl


@pytest.mark.parametrize(
    "command",
    [
        ["predict", "--lam", "1.5"],
        ["rescale", "--lam", "1.2"],
        ["design", "--hl", "0.2", "--L", "40mm"],
        ["sweep", "--lam-range", "1.5:1.5:0.1"],
        ["stiffness"],
    ],
)
def test_every_command_says_the_design_it_evaluated(command):
    title = run(*command).stdout.splitlines()[0]
    assert "cross pattern" in title and "n = 0.263045" in title
    if command[0] != "stiffness":
        assert "thinning on" in title and "pyramid law" in title
    thin = [] if command[0] == "stiffness" else ["--no-thinning"]  # stiffness is at lambda = 1
    full = run(*command, "--pattern", "full", *thin).stdout.splitlines()[0]
    assert "full pattern" in full and "n = 1" in full
    assert command[0] == "stiffness" or "thinning off" in full


def test_predict_sweep_batch_design_and_rescale_agree_on_one_command_line(tmp_path):
    common = ["--L", "60mm", "--kirigami", "kg"]
    hl = run_json("predict", "--lam", "1.5", *common)["results"]["trilayer"]["hl"]
    rows = run_json("sweep", "--lam-range", "1.5:1.5:0.1", *common)["rows"]
    assert rows[0]["hl"] == hl
    f = tmp_path / "d.csv"
    f.write_text("lam,L,kirigami\n1.5,60mm,kg\n")
    assert run_json("batch", str(f))["rows"][0]["hl"] == hl
    back = run_json("design", "--hl", repr(hl), *common)
    assert back["lam"] == pytest.approx(1.5, rel=1e-10)
    # the bilayer of the same line: predict's other stack, and rescale's starting H/L
    bi = run_json("predict", "--lam", "1.5", *common)["results"]["bilayer"]["hl"]
    assert run_json("rescale", "--lam", "1.5", *common)["hl"] == bi


def test_n_given_overrides_the_pattern_and_full_cover_is_n_1():
    assert run_json("predict", "--lam", "1.5", "--n", "0.4")["design"]["n"] == 0.4
    assert run_json("predict", "--lam", "1.5", "--pattern", "full")["design"]["n"] == 1.0
    assert (
        run_json("sweep", "--lam-range", "1.5:1.5:0.1", "--pattern", "full")["rows"][0]["n"] == 1.0
    )
    res = run("predict", "--lam", "1.5", "--pattern", "star", code=EXIT_BAD_INPUT)
    assert "--pattern" in res.stderr


def test_a_batch_row_takes_its_pattern_s_coverage_and_thinning_by_default(tmp_path):
    f = tmp_path / "d.csv"
    f.write_text(
        "lam,pattern,n,thinning,model\n1.5,cross,,,paper\n1.5,full,,,paper\n1.5,full,0.5,no,paper\n"
    )
    rows = run_json("batch", str(f))["rows"]
    base = k.Design(SUB, KG, lam=1.5, thinning=True)
    assert rows[0]["hl"] == base.replace(n=N_CROSS).predict().hl
    assert rows[1]["hl"] == base.predict().hl
    assert rows[2]["hl"] == base.replace(n=0.5, thinning=False).predict().hl


def test_verify_s_closed_form_is_predict_s(monkeypatch):
    """verify's "H/L paper" column is the paper's model of the design predict evaluates."""
    from kiricalc import fe

    seen = {}

    def fake_verify(design, **options):
        seen["design"], seen["pattern"] = design, options.get("pattern")
        raise fe.FESolveError("stopped here", 1.1, 1.0, None, [])

    monkeypatch.setattr(fe, "verify", fake_verify)
    run("verify", "--lam", "1.5", "--L", "60mm", code=5)
    d = seen["design"]
    assert d.n == N_CROSS and d.thinning is True and seen["pattern"] == "cross"
    predicted = run_json("predict", "--lam", "1.5", "--L", "60mm", "--model", "paper")
    assert predicted["results"]["trilayer"]["hl"] == d.replace(model="paper").predict().hl


# -- answers beyond the materials' fitted stretches ---------------------------------------------


def test_predict_beyond_the_fitted_stretches_is_answered_and_flagged_with_status_6():
    res = run("predict", "--lam", "2.5", code=EXIT_OUTSIDE_VALIDITY)
    assert "outside the model's validity: lambda = 2.5 is beyond" in res.stderr
    out = run_json("predict", "--lam", "2.5", code=EXIT_OUTSIDE_VALIDITY)
    assert out["valid"] is False and "fitted stretch range (1 - 2" in out["validity"]
    assert out["results"]["trilayer"]["hl"] > 0
    assert run_json("predict", "--lam", "2")["valid"] is True


@pytest.mark.parametrize(
    "args, lam_min",
    [
        (["design", "--hl", "0.44", "--L", "40mm"], 5.0),
        (
            [
                "design",
                "--hl",
                "0.49999",
                "--L",
                "40mm",
                "--energy",
                "exact",
                "--model",
                "paper",
                "--pattern",
                "full",
                "--no-thinning",
            ],
            500.0,
        ),
    ],
)
def test_an_inverse_design_that_needs_an_impractical_stretch_is_flagged(args, lam_min):
    out = run_json(*args, code=EXIT_OUTSIDE_VALIDITY)
    assert out["feasible"] is True and out["valid"] is False and out["lam"] > lam_min
    res = run(*args, code=EXIT_OUTSIDE_VALIDITY)
    assert "outside the model's validity" in res.stderr and "outside" not in res.stdout


def test_rescale_at_its_own_bound_is_outside_and_its_hint_is_a_practical_design():
    paper = ["--n", "0.5", "--model", "paper", "--pattern", "full", "--no-thinning"]
    out = run_json("rescale", "--lam", "1.533458", *paper, code=EXIT_OUTSIDE_VALIDITY)
    assert (
        out["same_L"]["feasible"] and out["same_L"]["lam"] > 1e5 and out["same_L"]["valid"] is False
    )
    assert out["same_lam"]["valid"] is True
    bad = run_json("rescale", "--lam", "1.6", *paper, code=EXIT_INFEASIBLE)
    hint = bad["same_L"]["reason"]
    size = hint.split("use L >= ")[1].split(" m")[0]
    followed = run_json("rescale", "--lam", "1.6", *paper, "--to-L", f"{float(size) * 1.001!r}")
    assert followed["valid"] is True and followed["general"]["lam"] <= 2.0


def test_sweep_and_batch_flag_rows_beyond_the_range_without_failing(tmp_path):
    res = run("sweep", "--lam-range", "1.5:3:0.5", "--model", "paper")
    assert "2 of 4 rows are outside the model's validity" in res.stderr
    rows = run_json("sweep", "--lam-range", "1.5:3:0.5", "--model", "paper")["rows"]
    assert [r["valid"] for r in rows] == [True, True, False, False]
    f = tmp_path / "d.csv"
    f.write_text("lam\n1.5\n2.5\n")
    res = runner.invoke(app, ["batch", str(f), "--json", "--model", "paper"])
    assert res.exit_code == 0 and "1 rows are outside the model's validity" in res.stderr
    assert [r["valid"] for r in json.loads(res.stdout)["rows"]] == [True, False]


# -- materials of one's own
# -------------------------------------------------------------------------

MYSIL = """[[material]]
name = "mysil"
role = "kirigami"
C1 = "30kPa"
C2 = "5kPa"
thickness = "1.2mm"
density = "1070kg/m3"
stretch_range = [1.0, 2.5]

[[material]]
name = "thinsub"
role = "substrate"
C1 = "22.1kPa"
C2 = "1.7kPa"
thickness = "0.8mm"
stretch_range = [1.0, 1.8]
"""


@pytest.fixture
def mysil(tmp_path) -> pathlib.Path:
    f = tmp_path / "mats.toml"
    f.write_text(MYSIL)
    return f


def test_materials_lists_the_file_s_entries_beside_the_presets(mysil):
    out = run_json("materials", "--materials", str(mysil))["presets"]
    assert out["mysil"]["C1"] == 30e3 and out["mysil"]["E"] == pytest.approx(210e3, rel=1e-15)
    assert out["mysil"]["density"] == 1070.0 and out["mysil"]["stretch_range"] == [1.0, 2.5]
    assert "kg" in out and "mysil" in run("materials", "--materials", str(mysil)).stdout


def test_a_named_material_is_used_by_its_name_in_every_command(mysil, tmp_path):
    kir = k.Material(30e3, 5e3, 1.2e-3, name="mysil")
    expect = (
        k.Design(SUB, kir, L=0.04, lam=1.5, n=N_CROSS, thinning=True, model="paper").predict().hl
    )
    args = ("--kirigami", "mysil", "--materials", str(mysil), "--model", "paper")
    out = run_json("predict", "--lam", "1.5", *args)
    assert (
        out["results"]["trilayer"]["hl"] == expect and out["design"]["kirigami"]["name"] == "mysil"
    )
    assert run_json("sweep", "--lam-range", "1.5:1.5:0.1", *args)["rows"][0]["hl"] == expect
    assert run_json("design", "--hl", repr(expect), "--L", "40mm", *args)["lam"] == pytest.approx(
        1.5, rel=1e-10
    )
    assert (
        run_json("stiffness", "--kirigami", "mysil", "--materials", str(mysil))["design"][
            "kirigami"
        ]["C2"]
        == 5e3
    )
    f = tmp_path / "d.csv"
    f.write_text("kirigami,lam,model\nmysil,1.5,paper\n")
    assert run_json("batch", str(f), "--materials", str(mysil))["rows"][0]["hl"] == expect
    # and from the environment
    env = {"KIRICALC_MATERIALS": str(mysil)}
    assert (
        run_json("predict", "--lam", "1.5", "--kirigami", "mysil", "--model", "paper", env=env)[
            "results"
        ]["trilayer"]["hl"]
        == expect
    )


def test_a_named_material_keeps_its_role_and_its_own_stretch_range(mysil):
    res = run(
        "predict",
        "--lam",
        "1.5",
        "--kirigami",
        "thinsub",
        "--materials",
        str(mysil),
        code=EXIT_BAD_INPUT,
    )
    assert "'thinsub' is a substrate preset" in res.stderr
    res = run(
        "predict",
        "--lam",
        "1.9",
        "--substrate",
        "thinsub",
        "--materials",
        str(mysil),
        code=EXIT_OUTSIDE_VALIDITY,
    )
    assert "(1 - 1.8; material 'thinsub')" in res.stderr
    res = run(
        "predict",
        "--lam",
        "1.5",
        "--kirigami",
        "mysill",
        "--materials",
        str(mysil),
        code=EXIT_BAD_INPUT,
    )
    assert "did you mean 'mysil'?" in res.stderr


@pytest.mark.parametrize(
    "content, message",
    [
        (
            "[[material]]\nname = 'x'\nrole = 'kirigami'\nC1 = 1\nC2 = 1\n",
            "missing key(s) ['thickness']",
        ),
        (
            "[[material]]\nname = 'x'\nrole = 'kirigami'\nC1 = '3mm'\nC2 = 1\nthickness = 1\n",
            "key C1 takes a modulus",
        ),
        ("[[material\n", "is not valid TOML"),
    ],
)
def test_a_bad_materials_file_is_one_line_and_status_2(tmp_path, content, message):
    f = tmp_path / "m.toml"
    f.write_text(content)
    res = run("predict", "--lam", "1.5", "--materials", str(f), code=EXIT_BAD_INPUT)
    assert message in res.stderr and len(res.stderr.strip().splitlines()) == 1
    missing = run("materials", "--materials", str(tmp_path / "none.toml"), code=EXIT_BAD_INPUT)
    assert "option --materials: cannot read" in missing.stderr


# -- errors name the option that was given, from the library's argument (not its wording)
# -------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["predict", "--lam", "1.5", "--n", "2"], "option --n must be in [0, 1]; got 2.0"),
        (["predict", "--lam", "1.5", "--nu", "0.7"], "option --nu must be in (-1, 0.5]; got 0.7"),
        (
            ["predict", "--lam", "1.5", "--c1-k", "-100kPa", "--c2-k", "50kPa"],
            "options --c1-k + --c2-k must be > 0 Pa",
        ),
        (["predict", "--lam", "1.5", "--t-k", "-1mm"], "option --t-k must be > 0 m; got -0.001"),
        (["predict", "--lam", "1.5", "--L", "-4mm"], "option --L must be > 0 m; got -0.004"),
        (
            ["stiffness", "--layer", "1MPa,1mm", "--layer", "0,1mm"],
            "option --layer #2 E must be > 0 Pa; got 0.0",
        ),
        (["threshold", "--lam-max", "1"], "option --lam-max must be > 1; got 1"),
        (["verify", "--lam", "1.5", "--poisson", "0.5"], "option --poisson must be in (-1, 0.5)"),
    ],
)
def test_a_library_error_names_the_option(args, message):
    res = run(*args, code=EXIT_BAD_INPUT)
    assert message in res.stderr and "argument" not in res.stderr


def test_the_cli_does_not_reword_library_messages():
    """The option a library error is about comes from ArgumentError.argument, never from editing
    its text; and the CLI holds no physics of the FE geometry and no plotting."""
    source = "\n".join(
        p.read_text() for p in pathlib.Path(k.__file__).parent.joinpath("cli").glob("*.py")
    )
    for forbidden in (
        'replace("argument',
        "replace('argument",
        "re.sub",
        "fe.geometry",
        "import matplotlib",
        "plt.",
    ):
        assert forbidden not in source, forbidden
    assert np.all(
        [
            len(p.read_text().splitlines()) < 500
            for p in pathlib.Path(k.__file__).parent.joinpath("cli").glob("*.py")
        ]
    )
