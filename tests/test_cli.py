"""The CLI through typer's CliRunner: every command, JSON against the Python API, each error."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import kiricalc as k
from kiricalc.cli import EXIT_BAD_INPUT, EXIT_BAD_ROWS, EXIT_INFEASIBLE, EXIT_OUTSIDE_VALIDITY, app

runner = CliRunner()
SUB, KG, KW = k.preset("substrate"), k.preset("kg"), k.preset("kw")
#: the Python API's defaults on the command line: the paper's closed form, full cover, natural t_s
PAPER = ("--model", "paper", "--pattern", "full", "--no-thinning")


def run(*args, code=0):
    result = runner.invoke(app, list(args))
    assert result.exit_code == code, (args, result.exit_code, result.output, result.exception)
    return result


def run_json(*args, code=0):
    return json.loads(run(*args, "--json", code=code).stdout)


def test_version():
    assert run("--version").stdout.strip() == f"kiricalc {k.__version__}"


def test_the_version_is_written_once_in_pyproject():
    import pathlib

    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    root = pathlib.Path(k.__file__).resolve().parent.parent
    declared = tomllib.loads((root / "pyproject.toml").read_text())["project"]["version"]
    assert k.__version__ == declared
    assert f'"{declared}"' not in (root / "kiricalc" / "__init__.py").read_text()


def test_predict_json_matches_api_field_by_field():
    out = run_json(
        "predict", "--lam", "1.4", "--L", "60mm", "--n", "0.5", "--kirigami", "kw", *PAPER
    )
    for stack in ("trilayer", "bilayer"):
        p = k.Design(SUB, KW, L=0.06, lam=1.4, n=0.5, stack=stack).predict()
        got = out["results"][stack]
        for field in ("D", "C_s", "kappa", "kL", "hl", "H", "shape_valid"):
            assert got[field] == getattr(p, field), (stack, field)
        assert out["rho"] == p.rho
    assert out["design"]["kirigami"] == {
        "name": "kw",
        "C1": -2600.0,
        "C2": 185800.0,
        "thickness": 0.0014,
        "E": KW.E,
        "density": 1070.0,
        "stretch_range": [1.0, 2.0],
    }
    assert out["design"]["pattern"] == "full" and out["valid"] is True and out["validity"] is None


def test_predict_units_and_values_agree():
    a = run_json(
        "predict",
        "--eps",
        "0.4",
        "--L",
        "40mm",
        "--t-s",
        "1.1mm",
        "--c1-s",
        "22.1kPa",
        "--c2-s",
        "1.7kPa",
    )
    b = run_json(
        "predict",
        "--eps",
        "0.4",
        "--L",
        "0.04",
        "--t-s",
        "0.0011",
        "--c1-s",
        "22100",
        "--c2-s",
        "1700",
    )
    assert a["results"] == b["results"]


def test_predict_options_reach_the_model():
    out = run_json(
        "predict",
        "--lam",
        "1.6",
        "--thinning",
        "--energy",
        "exact",
        "--shape",
        "cap",
        "--stack",
        "bilayer",
        "--nu",
        "0.45",
        "--c1-k",
        "20kPa",
        "--c2-k",
        "80kPa",
        "--t-k",
        "1.5mm",
        "--model",
        "paper",
        "--pattern",
        "full",
        code=EXIT_INFEASIBLE,
    )
    kir = k.Material(20e3, 80e3, 1.5e-3)
    p = k.Design(
        SUB, kir, lam=1.6, thinning=True, energy="exact", shape="cap", stack="bilayer", nu=0.45
    ).predict()
    # past κL = 4 no cap exists: no H/L, status 3
    assert out["results"]["bilayer"]["kL"] == p.kL and out["stack"] == "bilayer"
    assert (
        out["results"]["bilayer"]["hl"] is None
        and out["results"]["bilayer"]["shape_valid"] is False
    )
    out = run_json(
        "predict",
        "--lam",
        "1.6",
        "--thinning",
        "--energy",
        "exact",
        "--shape",
        "cap",
        "--nu",
        "0.45",
        "--c1-k",
        "20kPa",
        "--c2-k",
        "80kPa",
        "--t-k",
        "1.5mm",
        "--model",
        "paper",
        "--pattern",
        "full",
    )
    p = k.Design(SUB, kir, lam=1.6, thinning=True, energy="exact", shape="cap", nu=0.45).predict()
    assert (
        out["results"]["trilayer"]["hl"] == p.hl
        and out["results"]["trilayer"]["shape_valid"] is True
    )


def test_predict_table():
    text = run("predict", "--lam", "1.4", *PAPER).stdout
    assert "trilayer" in text and "bilayer" in text and "0.24592" in text


def test_predict_cap_warning():
    res = run("predict", "--lam", "2", "--L", "80mm", "--shape", "cap", code=EXIT_INFEASIBLE)
    assert "cap law does not apply" in res.stderr and "cap law does not apply" not in res.stdout


def test_stiffness_json_matches_api():
    out = run_json("stiffness", "--kirigami", "kw", "--n", "0.3")
    E_s, E_k = SUB.E, KW.E
    assert out["D_bi"] == k.bending_stiffness_bilayer(E_s, SUB.thickness, E_k, KW.thickness, 0.3)
    assert out["D_tri"] == k.bending_stiffness_trilayer(E_s, SUB.thickness, E_k, KW.thickness, 0.3)
    assert out["zbar"] == k.neutral_axis(E_s, SUB.thickness, E_k, KW.thickness)
    assert out["rho"] == k.stiffness_ratio_sqrt(E_s, SUB.thickness, E_k, KW.thickness, 0.3)[0]
    thin = run_json("stiffness", "--thinning-lam", "1.5")
    assert thin["t_s_model"] == pytest.approx(SUB.thickness / 2.25, rel=1e-15)


def test_stiffness_layers():
    out = run_json(
        "stiffness",
        "--layer",
        "614.4kPa,1.6mm",
        "--layer",
        "142.8kPa,1.1mm",
        "--layer",
        "614.4kPa,1.6mm",
    )
    assert out["D"] == pytest.approx(
        k.bending_stiffness_trilayer(142.8e3, 1.1e-3, 614.4e3, 1.6e-3), rel=1e-15
    )
    assert "D = " in run("stiffness", "--layer", "1MPa,1mm").stdout


def test_rescale_routes_and_infeasible_status():
    # the same-L route needs lambda_tri = 2.97: an answer, but beyond the substrate's fitted
    # stretches
    out = run_json("rescale", "--lam", "1.3", "--n", "0.5", *PAPER, code=EXIT_OUTSIDE_VALIDITY)
    r = k.rescale_to_trilayer(k.Design(SUB, KG, lam=1.3, n=0.5, stack="bilayer"))
    assert out["same_L"]["lam"] == r.same_L.lam and out["same_lam"]["L"] == r.same_lam.L
    assert out["lam_bound"] == r.lam_bound and out["feasible"] is True and out["valid"] is False
    assert out["same_L"]["valid"] is False and "2.97053 is beyond" in out["same_L"]["validity"]
    bad = run_json("rescale", "--lam", "1.6", "--n", "0.5", *PAPER, code=EXIT_INFEASIBLE)
    assert (
        bad["feasible"] is False
        and bad["same_L"]["lam"] is None
        and "rho/(rho-1)" in bad["same_L"]["reason"]
    )
    text = run("rescale", "--lam", "1.6", "--n", "0.5", *PAPER, code=EXIT_INFEASIBLE).stdout
    assert "infeasible" in text and "use L >= 0.0862368 m, where lambda_tri = 2" in text
    gen = run_json("rescale", "--lam", "1.6", "--n", "0.5", "--to-L", "90mm", *PAPER)
    assert (
        gen["general"]["feasible"]
        and gen["feasible"]
        and gen["valid"]
        and gen["general"]["lam"] < 2
    )
    # below the hint's size a pre-stretch exists, beyond the substrate's fitted stretches
    gen = run_json(
        "rescale",
        "--lam",
        "1.6",
        "--n",
        "0.5",
        "--to-L",
        "60mm",
        *PAPER,
        code=EXIT_OUTSIDE_VALIDITY,
    )
    assert gen["general"]["feasible"] and not gen["valid"] and gen["general"]["lam"] > 2
    gen2 = run_json("rescale", "--lam", "1.3", "--to-lam", "1.5", *PAPER)
    r2 = k.rescale_to_trilayer(k.Design(SUB, KG, lam=1.3, stack="bilayer"), lam=1.5)
    assert gen2["general"]["L"] == r2.general.L


def test_design_both_directions():
    out = run_json("design", "--hl", "0.3", "--L", "40mm", *PAPER)
    sol = k.prestretch_for_height(k.Design(SUB, KG, L=0.04, lam=1.0), hl=0.3)
    assert out["lam"] == sol.lam and out["solve"] == "lam"
    out = run_json("design", "--height", "12mm", "--lam", "1.4", "--stack", "bilayer", *PAPER)
    sol = k.size_for_height(k.Design(SUB, KG, lam=1.4, stack="bilayer"), height=0.012)
    assert out["L"] == sol.L and out["solve"] == "L"
    inf = run_json("design", "--hl", "0.5", "--L", "40mm", *PAPER, code=EXIT_INFEASIBLE)
    assert inf["feasible"] is False and "1/2" in inf["reason"] and inf["lam"] is None
    assert (
        "infeasible"
        in run("design", "--hl", "0.45", "--L", "5mm", *PAPER, code=EXIT_INFEASIBLE).stdout
    )


def test_sweep_formats(tmp_path):
    out = run_json(
        "sweep", "--lam-range", "1:2:0.25", "--L", "40mm", "--L", "80mm", "--n", "0.5", *PAPER
    )
    assert len(out["rows"]) == 10
    p = k.Design(SUB, KG, L=0.08, eps=np.array([0.0, 0.25, 0.5, 0.75, 1.0]), n=0.5).predict()
    assert [r["hl"] for r in out["rows"][5:]] == p.hl.tolist()
    csv = run("sweep", "--lam-range", "1:1.2:0.1", "--format", "csv").stdout.splitlines()
    assert csv[0] == "L,n,lam,kL,hl,H,shape_valid,model,valid" and len(csv) == 4
    assert "H/L" in run("sweep").stdout
    png = tmp_path / "hl.png"
    run("sweep", "--plot", str(png))
    assert png.stat().st_size > 1000


def test_batch_good_and_bad_rows(tmp_path):
    f = tmp_path / "designs.csv"
    f.write_text(
        "kirigami,lam,L,n,stack,t_s\n"
        "kg,1.4,40mm,1,trilayer,\n"
        "kw,1.2,0.06,0.5,bilayer,1.2mm\n"
        "kg,0.9,40mm,1,trilayer,\n"
        "kg,1.3,40kPa,1,trilayer,\n"
    )
    res = runner.invoke(app, ["batch", str(f), "--json", "--model", "paper"])
    assert res.exit_code == EXIT_BAD_ROWS
    out = json.loads(res.stdout)
    assert out["good"] == 2
    assert [(b["row"], b["column"]) for b in out["bad"]] == [(3, "lam"), (4, "L")]
    assert "row 3, column lam" in res.stderr and "row 4, column L" in res.stderr
    p = k.Design(
        k.Material(SUB.C1, SUB.C2, 1.2e-3),
        KW,
        L=0.06,
        lam=1.2,
        n=0.5,
        stack="bilayer",
        thinning=True,
    ).predict()
    assert out["rows"][1]["hl"] == p.hl and out["rows"][2]["hl"] is None
    target = tmp_path / "out.csv"
    res = runner.invoke(app, ["batch", str(f), "-o", str(target)])
    assert res.exit_code == EXIT_BAD_ROWS
    lines = target.read_text().splitlines()
    assert lines[0].endswith("D,C_s,kappa,kL,hl,H,rho,shape_valid,valid,error") and len(lines) == 5
    assert lines[3].endswith("lam: column lam must be >= 1; got 0.9")


def test_a_batch_row_of_an_uncalibrated_pattern_takes_the_papers_law(tmp_path):
    f = tmp_path / "designs.csv"
    f.write_text("lam,pattern,model\n1.6,lotus,\n1.6,lotus,calibrated\n1.6,cross,\n")
    res = runner.invoke(app, ["batch", str(f), "--json"])
    assert res.exit_code == EXIT_BAD_ROWS
    out = json.loads(res.stdout)
    lotus = k.Design(SUB, KG, L=0.04, lam=1.6, n=k.area_fraction("lotus"), thinning=True)
    assert out["rows"][0]["hl"] == lotus.predict().hl  # the paper's, not the cross's law
    assert [(b["row"], b["column"]) for b in out["bad"]] == [(2, "model")]
    assert "no calibration for the lotus pattern" in res.stderr
    cross = k.Design(SUB, KG, L=0.04, lam=1.6, n=k.area_fraction("cross"), thinning=True)
    assert out["rows"][2]["hl"] == cross.replace(model="auto").predict().hl


def test_batch_all_good(tmp_path):
    f = tmp_path / "ok.csv"
    f.write_text("eps,L\n0.2,0.04\n0.4,50mm\n")
    out = run_json("batch", str(f))
    assert out["good"] == 2 and out["bad"] == []


def test_derive_and_materials():
    names = run_json("derive")["names"]
    assert {"stress", "bilayer", "trilayer", "rescale"} <= {n["name"] for n in names}
    d = run_json("derive", "trilayer")
    assert d["label"] == "be1" and d["latex"].startswith("D_")
    assert "result" in run("derive", "pyramid").stdout
    mats = run_json("materials")["presets"]
    assert mats["kw"]["C1"] == -2600.0
    assert "kg" in run("materials").stdout


def test_paper(tmp_path):
    out = run_json("paper", "--no-plots")
    ratios = [r["ratio"] for r in out["stiffness"] if r["lam"] == 1.0]
    assert 7.8 < min(ratios) and max(ratios) < 10.9
    assert {r["L"] for r in out["heights"]} == {0.04, 0.06, 0.08}
    assert any(not r["same_L_feasible"] for r in out["rescale"])
    text = run("paper", "--plots", str(tmp_path / "figs")).stdout
    assert "Stiffness ratio" in text and "rescaling" in text
    assert (tmp_path / "figs" / "height_vs_lambda.png").exists()


@pytest.mark.parametrize(
    "args,message",
    [
        (["predict", "--lam", "1.4", "--t-s", "3kPa"], "option --t-s takes a length"),
        (["predict", "--lam", "0.9"], "option --lam must be >= 1; got 0.9"),
        (["predict", "--eps", "-0.1"], "option --eps must be >= 0; got -0.1"),
        (["predict"], "give the pre-stretch"),
        (["predict", "--lam", "1.2", "--eps", "0.2"], "not both"),
        (["predict", "--lam", "1.2", "--L", "-4mm"], "option --L must be > 0 m; got -0.004"),
        (["predict", "--lam", "1.2", "--L", "abc"], "option --L takes a length"),
        (["predict", "--lam", "1.2", "--n", "1.5"], r"option --n must be in [0, 1]; got 1.5"),
        (["predict", "--lam", "1.2", "--nu", "0.7"], "option --nu must be in (-1, 0.5]"),
        (["predict", "--lam", "1.2", "--kirigami", "steel"], "must be one of"),
        (["predict", "--lam", "1.2", "--t-k", "0"], "option --t-k must be > 0 m"),
        (
            ["predict", "--lam", "1.2", "--c1-s", "-10kPa", "--c2-s", "1kPa"],
            "--c1-s + --c2-s must be > 0",
        ),
        (["predict", "--lam", "1.2", "--c1-k", "1mm"], "option --c1-k takes a modulus"),
        (["stiffness", "--layer", "1MPa"], "option --layer takes 'E,t'"),
        (["stiffness", "--layer", "1MPa,-1mm"], "must be > 0 m"),
        (["rescale"], "give the bilayer's pre-stretch"),
        (["rescale", "--lam", "1.2", "--to-L", "1m", "--to-lam", "2"], "not both"),
        (["design", "--L", "40mm"], "give one target"),
        (["design", "--hl", "0.2"], "give --L to solve the pre-stretch"),
        (["design", "--hl", "-0.2", "--L", "40mm"], "option --hl must be >= 0"),
        (["sweep", "--lam-range", "1:2"], "START:STOP:STEP"),
        (["sweep", "--lam-range", "2:1:0.1"], "STOP >= START"),
        (["batch", "/no/such/file.csv"], "cannot read"),
        (["derive", "nothing"], "must be one of"),
    ],
)
def test_bad_values_are_one_line_and_status_2(args, message):
    res = runner.invoke(app, args)
    assert res.exit_code == EXIT_BAD_INPUT, (args, res.exit_code, res.output)
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and err.startswith("kiricalc: error:"), err
    assert message in err, err
    assert res.exception is None or isinstance(res.exception, SystemExit)


def test_usage_errors_from_the_entry_point_are_one_line():
    res = subprocess.run(
        [sys.executable, "-m", "kiricalc", "predict", "--bogus"], capture_output=True, text=True
    )
    assert res.returncode == 2 and res.stderr.strip() == "kiricalc: error: No such option: --bogus"
    assert "Traceback" not in res.stderr


def test_closed_form_commands_do_not_import_heavy_modules():
    code = (
        "import sys\nfrom kiricalc.cli import main\nsys.argv = ['kiricalc', 'predict', '--lam', "
        "'1.4', "
        "'--L', '40mm', '--json']\ntry:\n    main()\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('scipy', 'sympy', 'skfem', 'matplotlib', 'rich') if m in "
        "sys.modules]\n"
        "print('HEAVY:' + ','.join(heavy))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip().splitlines()[-1] == "HEAVY:"


def d_calibrated_hl(lam):
    return (
        k.Design(
            k.preset("substrate-fe"),
            k.preset("kg-fe"),
            L=0.04,
            lam=lam,
            n=k.cross_area_fraction(),
            thinning=True,
            model="calibrated",
        )
        .predict()
        .hl
    )


def test_verify_reproduces_a_buckled_cross(tmp_path):
    vtu = tmp_path / "cross.vtu"
    # λ = 1.4: buckled (tests/test_fe_scene.py has 1.6)
    res = run(
        "verify",
        "--lam",
        "1.4",
        "--L",
        "40mm",
        "--substrate",
        "substrate-fe",
        "--kirigami",
        "kg-fe",
        "--vtu",
        str(vtu),
        "--json",
    )
    out = json.loads(res.stdout)
    r = out["results"][0]
    # stderr is not a terminal here: one line a converged continuation step, up to the target
    steps = [line for line in res.stderr.splitlines() if line.startswith("kiricalc: verify: step ")]
    assert len(steps) >= 2 and "lambda = 1.40000 of 1.4" in steps[-1]
    # with an estimate up front: none before the first check of its kind, then the record's
    assert res.stderr.startswith("kiricalc: verify: no estimate yet")
    again = run(
        "verify",
        "--lam",
        "1.4",
        "--L",
        "40mm",
        "--substrate",
        "substrate-fe",
        "--kirigami",
        "kg-fe",
    )
    assert (
        again.stderr.startswith("kiricalc: verify: estimate ")
        and "on this machine" in again.stderr.splitlines()[0]
    )
    # the calibrated law beside the paper's
    assert out["hl_calibrated"][0] == pytest.approx(d_calibrated_hl(1.4), rel=1e-14)
    assert out["command"] == "verify" and out["model"] == "eighth" and out["level"] == 1
    assert out["volumetric"] == "point" and out["element"] == "hex"
    assert r["buckled"] and r["state"] == "positive" and r["stable"] is True
    # the quick level's documented H/L (docs/accuracy.md), to 0.5 %
    assert r["hl_mid"] == pytest.approx(0.1612, rel=5e-3)
    # a trilayer leaves the flat state by bifurcation, at its threshold
    assert out["branch"] == "bifurcation" and out["lam_c"] == pytest.approx(1.3168, abs=1e-3)
    assert out["solver"] in ("pardiso", "superlu") and out["factorizations"] > 0
    # the closed form beside it is the design's own prediction, with the cross's coverage
    d = k.Design(
        k.preset("substrate-fe"),
        k.preset("kg-fe"),
        L=0.04,
        lam=1.4,
        n=k.cross_area_fraction(),
        thinning=True,
    )
    assert r["hl_closed_form"] == pytest.approx(d.predict().hl, rel=1e-12)
    assert vtu.stat().st_size > 1000
    assert "hl_mid" in out["height_definition"]
    # contact is on by default: the crease beside the arm stays out of the kirigami
    assert r["surface_overlap"] is False and out["trusted"] is True
    assert "contact" in out["effects"]


def test_verify_says_when_a_trilayer_s_state_came_by_the_imperfection_path():
    # Scene.run's fallback after a failed buckled branch (tests/test_fe_scene.py runs it): the
    # threshold is still the flat branch's, and the line must not call the trilayer asymmetric
    from kiricalc.cli.fe import _threshold_line

    line = _threshold_line("imperfection", 1.31673, None, "imperfection path")
    assert "lambda_c = 1.31673" in line and "buckled branch failed" in line
    assert "not symmetric" not in line
    assert "not symmetric" in _threshold_line("imperfection", None, None)


def test_threshold_command():
    # a bilayer needs no solve; tests/test_fe_stability.py solves the cross
    out = run_json(
        "threshold", "--stack", "bilayer", "--substrate", "substrate-fe", "--kirigami", "kg-fe"
    )
    assert out["command"] == "threshold" and out["symmetric"] is False and out["lam_c"] is None
    assert "no buckling threshold" in run("threshold", "--stack", "bilayer").output
    bad = run("threshold", "--lam-max", "0.5", code=2)
    assert "kiricalc: error: option --lam-max must be > 1; got 0.5" in bad.output
    run("threshold", "--solver", "mumps", code=2)


def test_verify_no_contact_and_the_overlap_warning(monkeypatch):
    # the solve itself is a coarse full cover (seconds); its states are then marked as
    # overlapping, to see the CLI pass --no-contact on and warn on stderr
    import kiricalc.fe as fe

    real, seen = fe.verify, {}

    def flagged(design, **kwargs):
        seen.update(kwargs)
        kwargs.update(pattern="full", mesh_size=1 / 3)
        res = real(design, **kwargs)
        for r in res.results:
            r.surface_overlap = True
        return res

    monkeypatch.setattr(fe, "verify", flagged)
    res = runner.invoke(
        app,
        [
            "verify",
            "--lam",
            "1.3",
            "--L",
            "20mm",
            "--stack",
            "bilayer",
            "--no-contact",
            "--substrate-layers",
            "4",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert "contact" not in seen["effects"] and "imperfection" in seen["effects"]
    assert seen["substrate_sublayers"] == 4
    assert json.loads(res.stdout)["trusted"] is False
    warnings_ = [line for line in res.stderr.splitlines() if line.startswith("kiricalc: warning:")]
    assert len(warnings_) == 1 and warnings_[0].startswith("kiricalc: warning: at lambda = 1.3")
    assert "drop --no-contact" in warnings_[0]


def test_verify_failure_is_one_line_and_status_5(monkeypatch):
    import kiricalc.fe as fe
    from kiricalc.cli import EXIT_FE_FAILED

    def starved(*args, **kwargs):
        raise fe.FESolveError("no convergence in 12 iterations", 1.5, 1.43, np.zeros(3), [])

    monkeypatch.setattr(fe, "verify", starved)
    res = runner.invoke(app, ["verify", "--lam", "1.6"])
    assert res.exit_code == EXIT_FE_FAILED
    # the estimate said up front, then the failure as one line
    lines = res.stderr.strip().splitlines()
    assert lines[0].startswith("kiricalc: verify: no estimate yet") and len(lines) == 2
    assert lines[1].startswith("kiricalc: error: FE solve failed at lam = 1.5")
    assert "last converged lam = 1.43" in lines[1]


def test_verify_bad_options():
    res = runner.invoke(app, ["verify", "--lam", "1.6", "--lam-range", "1:2:0.5"])
    assert res.exit_code == EXIT_BAD_INPUT and "not both" in res.stderr
    res = runner.invoke(app, ["verify", "--lam", "0.5"])
    assert res.exit_code == EXIT_BAD_INPUT and "lam" in res.stderr
    res = runner.invoke(app, ["verify", "--lam", "1.6", "--volumetric", "reduced"])
    assert res.exit_code == EXIT_BAD_INPUT and "--volumetric" in res.stderr
    # mean dilatation is for tetrahedra; the default element is the hexahedron
    res = runner.invoke(app, ["verify", "--lam", "1.6", "--substrate-layers", "0"])
    assert (
        res.exit_code == EXIT_BAD_INPUT
        and "option --substrate-layers must be a whole number >= 1; got 0" in res.stderr
    )
    assert len(res.stderr.strip().splitlines()) == 1
    res = runner.invoke(app, ["verify", "--lam", "1.6", "--volumetric", "mean"])
    assert res.exit_code == EXIT_BAD_INPUT and "'volumetric'" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


# -- the closed form's model: --model, its default, calibrate -----------------------------------

CROSS = (
    "--substrate",
    "substrate-fe",
    "--kirigami",
    "kg-fe",
    "--n",
    "0.25",
    "--L",
    "45mm",
    "--no-thinning",
)


def test_the_default_model_is_the_calibrated_law_inside_its_range():
    out = run_json("predict", "--lam", "1.6", *CROSS)
    d = k.Design(
        k.preset("substrate-fe"), k.preset("kg-fe"), L=0.045, lam=1.6, n=0.25, model="calibrated"
    )
    assert out["model"] == "calibrated" and out["results"]["trilayer"]["hl"] == d.predict().hl
    assert out["results"]["bilayer"]["hl"] == d.replace(stack="bilayer").predict().hl
    res = run("predict", "--lam", "1.6", *CROSS)
    assert "calibrated model" in res.stdout.splitlines()[0] and res.stderr == ""
    # --model paper: the paper's closed form
    paper = run_json("predict", "--lam", "1.6", *CROSS, "--model", "paper")
    assert paper["model"] == "paper"
    assert paper["results"]["trilayer"]["hl"] == d.replace(model="paper").predict().hl


def test_outside_its_range_the_default_is_the_paper_s_with_a_warning():
    res = run("predict", "--lam", "1.4", "--L", "40mm", "--json", "--n", "1", "--no-thinning")
    out = json.loads(res.stdout)
    assert out["model"] == "paper" and out["calibration"] is None
    assert out["results"]["trilayer"]["hl"] == k.Design(SUB, KG, L=0.04, lam=1.4).predict().hl
    assert res.stderr.startswith("kiricalc: warning: n = 1 is outside the fitted")
    # the paper's law bends from lambda = 1: no threshold beside its heights
    assert out["results"]["trilayer"]["lam_c"] is None
    # --model calibrated extrapolates, also with a warning
    res = run("predict", "--lam", "1.4", "--L", "40mm", "--model", "calibrated", "--n", "1")
    assert "calibrated model (fitted on the cross)" in res.stdout and "extrapolates" in res.stderr


def test_a_pattern_the_law_was_not_fitted_on_gets_the_papers_law_and_says_so(tmp_path, monkeypatch):
    monkeypatch.setenv("KIRICALC_CACHE", str(tmp_path))  # no calibration of the user's
    ell = ["--pattern", "polygon", "--pattern-file", "examples/patterns/ell.json"]
    for pattern in (["--pattern", "full"], ell):
        res = run("predict", "--lam", "1.8", "--json", *pattern)
        out = json.loads(res.stdout)
        assert out["model"] == "paper" and out["calibration"] is None
        assert out["results"]["trilayer"]["lam_c"] is None
        (line,) = res.stderr.splitlines()
        assert line.startswith(f"kiricalc: warning: no calibration for the {pattern[1]} pattern")
        assert "kiricalc calibrate --pattern" in line
        table = run("predict", "--lam", "1.8", *pattern).stdout
        assert "paper model" in table and "calibrated" not in table
    # asked for by name, the cross's law is not lent to another pattern
    res = run("predict", "--lam", "1.8", *ell, "--model", "calibrated", code=2)
    assert "no calibration for the polygon pattern" in res.stderr
    assert "fitted on the cross" in res.stderr
    # the cross's own answer names the calibration that gave it
    out = run_json("predict", "--lam", "1.6")
    assert out["model"] == "calibrated" and out["calibration"]["pattern"] == "cross"
    assert out["calibration"]["source"].endswith("calibration.json")
    assert out["results"]["trilayer"]["lam_c"] < 1.6


def test_design_sweep_rescale_and_batch_take_the_model(tmp_path):
    out = run_json("design", "--hl", "0.3", *CROSS)
    d = k.Design(
        k.preset("substrate-fe"), k.preset("kg-fe"), L=0.045, lam=1.0, n=0.25, model="auto"
    )
    assert out["model"] == "calibrated" and out["lam"] == k.prestretch_for_height(d, hl=0.3).lam
    assert d.replace(lam=out["lam"], model="calibrated").predict().hl == pytest.approx(
        0.3, rel=1e-12
    )
    rows = run_json("sweep", "--lam-range", "1.1:2.5:0.45", *CROSS)["rows"]
    assert [r["model"] for r in rows] == ["calibrated", "calibrated", "calibrated", "paper"]
    assert rows[0]["hl"] == 0.0  # below the threshold: flat
    r = run_json("rescale", "--lam", "1.3", *CROSS)
    assert r["model"] == "calibrated" and r["same_lam"]["feasible"]
    csv_file = tmp_path / "d.csv"
    csv_file.write_text(
        "substrate,kirigami,lam,L,n,model,thinning\nsubstrate-fe,kg-fe,1.6,45mm,0.25,,no\n"
        "substrate-fe,kg-fe,1.6,45mm,0.25,paper,no\n"
    )
    got = run_json("batch", str(csv_file))["rows"]
    assert got[0]["hl"] == d.replace(lam=1.6).predict().hl
    assert got[1]["hl"] == d.replace(lam=1.6, model="paper").predict().hl
    got = run_json("batch", str(csv_file), "--model", "paper")["rows"]
    assert got[0]["hl"] == got[1]["hl"]
    res = run("predict", "--lam", "1.6", "--model", "fe", code=EXIT_BAD_INPUT)
    assert "--model" in res.stderr


def test_calibrate_shows_the_law_in_use_and_refits_a_campaign(tmp_path, monkeypatch):
    from kiricalc import calibration as cal

    shown = run_json("calibrate")
    assert shown["constants"] == cal.calibration()["constants"]
    assert "held out: worst |H/L error|" in run("calibrate").stdout
    data = tmp_path / "shipped.csv"
    import os
    import shutil

    shutil.copy(
        os.path.join(
            os.path.dirname(cal.__file__), "data", cal.calibration()["provenance"]["source"]
        ),
        data,
    )
    out = tmp_path / "mine.json"
    refit = run_json("calibrate", str(data), "--out", str(out), "--folds", "4")
    assert out.exists() and json.loads(out.read_text())["constants"] == refit["constants"]
    # to the least-squares minimum's flatness across machines (tests/test_calibration.py)
    for key, value in shown["constants"].items():
        assert refit["constants"][key] == pytest.approx(value, rel=1e-5)
    assert refit["cross_validation"]["folds"] == 4
    # KIRICALC_CALIBRATION makes every command use it
    changed = dict(json.loads(out.read_text()))
    changed["constants"] = dict(
        changed["constants"], beta_trilayer=2 * changed["constants"]["beta_trilayer"]
    )
    out.write_text(json.dumps(changed))
    monkeypatch.setenv("KIRICALC_CALIBRATION", str(out))
    assert (
        run_json("predict", "--lam", "1.6", *CROSS)["results"]["trilayer"]["hl"]
        != run_json("predict", "--lam", "1.6", *CROSS, "--model", "paper")["results"]["trilayer"][
            "hl"
        ]
    )
    res = run("calibrate", str(tmp_path / "missing.csv"), code=EXIT_BAD_INPUT)
    assert "missing.csv" in res.stderr
    res = run("calibrate", "--out", str(out), code=EXIT_BAD_INPUT)
    assert "RESULTS" in res.stderr


# -- rough edges: help, presets and their roles, conflicting output options ---------------------


def test_h_is_help_and_a_bare_kiricalc_prints_it_with_status_0():
    assert "Usage:" in run("-h").stdout and "Usage:" in run("predict", "-h").stdout
    res = subprocess.run([sys.executable, "-m", "kiricalc"], capture_output=True, text=True)
    assert res.returncode == 0 and "Usage:" in res.stdout and res.stderr == ""


@pytest.mark.parametrize(
    "option, given, meant",
    [
        ("--kirigami", "kgg", "kg"),
        ("--kirigami", "KG", "kg"),
        ("--kirigami", "kg_fe", "kg-fe"),
        ("--substrate", "Substrate-FE", "substrate-fe"),
        ("--substrate", "substrat", "substrate"),
    ],
)
def test_a_mistyped_preset_gets_a_did_you_mean(option, given, meant):
    res = run("predict", "--lam", "1.4", option, given, code=EXIT_BAD_INPUT)
    assert (
        f"got {given!r} (did you mean {meant!r}?)" in res.stderr and "Traceback" not in res.output
    )


@pytest.mark.parametrize(
    "option, given",
    [
        ("--kirigami", "substrate"),
        ("--kirigami", "substrate-fe"),
        ("--substrate", "kw"),
        ("--substrate", "kg-fe"),
    ],
)
def test_a_preset_of_the_other_role_is_refused(option, given):
    for command in (["predict", "--lam", "1.4"], ["design", "--hl", "0.2", "--L", "40mm"]):
        res = run(*command, option, given, code=EXIT_BAD_INPUT)
        assert f"option {option}: {given!r} is a" in res.stderr


def test_a_batch_column_takes_presets_of_its_role_only(tmp_path):
    f = tmp_path / "b.csv"
    f.write_text("substrate,kirigami,lam\nsubstrate,KG,1.4\nkw,kg,1.4\nsubstrate,kg,1.4\n")
    res = run("batch", str(f), code=EXIT_BAD_ROWS)
    assert "row 1, column kirigami" in res.stderr and "(did you mean 'kg'?)" in res.stderr
    assert "row 2, column substrate" in res.stderr and "row 3" not in res.stderr


@pytest.mark.parametrize("command", [["sweep", "--lam-range", "1:1.2:0.1"], ["batch", "BATCH"]])
def test_json_and_another_format_together_are_refused(command, tmp_path):
    f = tmp_path / "b.csv"
    f.write_text("lam\n1.4\n")
    command = [str(f) if c == "BATCH" else c for c in command]
    res = run(*command, "--json", "--format", "csv", code=EXIT_BAD_INPUT)
    assert "give --json or --format csv, not both" in res.stderr
    # the same answer twice is no conflict
    assert json.loads(run(*command, "--json", "--format", "json").stdout)["command"] == command[0]


def test_materials_json_gives_each_preset_s_modulus():
    for name, m in run_json("materials")["presets"].items():
        assert m["E"] == k.mr_modulus(m["C1"], m["C2"]), name


# -- outputs that cannot be written; CSV as spreadsheets write it; JSON numbers -----------------


def _one_design(tmp_path):
    f = tmp_path / "one.csv"
    f.write_text("lam,L\n1.4,40mm\n")
    return str(f)


@pytest.mark.parametrize("where", ["dir", "missing/x.csv", "/dev/full"])
def test_an_output_that_cannot_be_written_is_one_line_and_nothing_half_written(tmp_path, where):
    target = {"dir": str(tmp_path), "missing/x.csv": str(tmp_path / "missing" / "x.csv")}.get(
        where, where
    )
    if where == "/dev/full" and not (
        sys.platform.startswith("linux") and __import__("os").path.exists(where)
    ):
        pytest.skip("no /dev/full here")
    res = run("batch", _one_design(tmp_path), "-o", target, code=EXIT_BAD_INPUT)
    assert f"kiricalc: error: option --output: cannot write {target!r}: " in res.stderr
    assert "Traceback" not in res.output and not list(tmp_path.glob("*.part"))


def test_plots_go_where_they_say_or_not_at_all(tmp_path):
    pytest.importorskip("matplotlib")
    res = run(
        "sweep",
        "--lam-range",
        "1:1.2:0.1",
        "--plot",
        str(tmp_path / "none" / "p.png"),
        code=EXIT_BAD_INPUT,
    )
    assert "option --plot: cannot write" in res.stderr and "No such file or directory" in res.stderr
    res = run(
        "sweep", "--lam-range", "1:1.2:0.1", "--plot", str(tmp_path / "noext"), code=EXIT_BAD_INPUT
    )
    assert "has no file extension" in res.stderr and not list(tmp_path.iterdir())
    res = run("sweep", "--lam-range", "1:1.2:0.1", "--plot", str(tmp_path / "p.png"))
    assert (
        f"plot written to {tmp_path / 'p.png'}" in res.stderr
        and (tmp_path / "p.png").stat().st_size > 0
    )
    afile = tmp_path / "afile"
    afile.write_text("")
    res = run("paper", "--plots", str(afile), code=EXIT_BAD_INPUT)
    assert "option --plots" in res.stderr and "is a file, not a directory" in res.stderr


def test_batch_reads_a_bom_semicolons_decimal_commas_and_standard_input(tmp_path):
    expected = (
        k.Design(SUB, KG, L=0.04, lam=1.4, n=k.cross_area_fraction(), thinning=True, model="auto")
        .predict()
        .hl
    )
    bom = tmp_path / "excel.csv"
    bom.write_bytes("\ufefflam;L\n1,4;40mm\n".encode())
    assert run_json("batch", str(bom))["rows"][0]["hl"] == expected
    tabs = tmp_path / "tabs.csv"
    tabs.write_text("lam\tL\n1.4\t40mm\n")
    assert run_json("batch", str(tabs))["rows"][0]["hl"] == expected
    res = runner.invoke(app, ["batch", "-", "--json"], input="lam,L\n1.4,40mm\n")
    assert res.exit_code == 0 and json.loads(res.stdout)["rows"][0]["hl"] == expected


def test_batch_names_the_file_and_line_of_bytes_that_are_not_utf8_and_refuses_ragged_rows(tmp_path):
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(b"lam,L\n1.4,40mm\n1.5,4\xb5m\n")
    res = run("batch", str(bad), code=EXIT_BAD_INPUT)
    assert "latin1.csv" in res.stderr and "is not UTF-8 text (line 3" in res.stderr
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("lam,L,n\n1.4,40mm,0.5\n1.5,40mm\n1.6,40mm,0.5,9\n")
    res = run("batch", str(ragged), code=EXIT_BAD_ROWS)
    assert "row 2, column (row): 2 cells for 3 columns" in res.stderr
    assert "row 3, column (row): 4 cells for 3 columns" in res.stderr


def test_json_numbers_are_numbers_or_null_never_strings():
    from kiricalc.output import to_jsonable

    assert to_jsonable({"a": float("inf"), "b": np.float64(-np.inf), "c": [1.5, np.nan]}) == {
        "a": None,
        "b": None,
        "c": [1.5, None],
    }


# -- repeated options; implausible lengths --------------------------------------------------------


@pytest.mark.parametrize(
    "args, shown",
    [
        (["predict", "--lam", "1.4", "--L", "40mm", "--L", "60mm"], "--L"),
        (["predict", "--lam", "1.4", "--lam=1.5"], "--lam"),
        (["predict", "--lam", "1.4", "-L", "40mm", "--L", "60mm"], "-L and --L"),
        (
            ["predict", "--lam", "1.4", "--thinning", "--no-thinning"],
            "--thinning and --no-thinning",
        ),
        (["design", "--hl", "0.2", "--hl", "0.3", "--L", "40mm"], "--hl"),
        (["rescale", "--lam", "1.2", "--to-L", "40mm", "--to-L", "50mm"], "--to-L"),
    ],
)
def test_an_option_that_takes_one_value_given_twice_is_refused(args, shown):
    res = run(*args, code=EXIT_BAD_INPUT)
    assert f"option {shown} given 2 times; it takes one value" in res.stderr


def test_options_that_take_lists_still_do():
    rows = run_json("sweep", "--lam-range", "1:1.1:0.1", "--L", "40mm", "--L", "60mm")["rows"]
    assert sorted({r["L"] for r in rows}) == [0.04, 0.06]


def test_a_batch_header_with_a_column_twice_is_refused(tmp_path):
    for header in ("lam,lam", "lam,--lam", "L,l"):
        f = tmp_path / "d.csv"
        f.write_text(f"{header}\n1.4,1.5\n")
        res = run("batch", str(f), code=EXIT_BAD_INPUT)
        assert "appear more than once in the header" in res.stderr


@pytest.mark.parametrize(
    "args, warning",
    [
        (
            ["predict", "--lam", "1.4", "--L", "40"],
            "--L 40 is read as 40 m, over a metre; did you mean 40mm?",
        ),
        (
            ["predict", "--lam", "1.4", "--t-s", "1.1"],
            "--t-s 1.1 is read as 1.1 m, a layer thicker than L/5",
        ),
        (
            ["predict", "--lam", "1.4", "--t-k", "9mm"],
            "--t-k 9mm is read as 0.009 m, a layer thicker than L/5",
        ),
        (
            ["design", "--height", "15", "--lam", "1.5"],
            "--height 15 is read as 15 m, a height over a metre; did you mean 15mm?",
        ),
        (["sweep", "--lam-range", "1:1.1:0.1", "--L", "2"], "--L 2 is read as 2 m"),
    ],
)
def test_implausible_lengths_are_answered_in_si_with_the_likely_intent_on_stderr(args, warning):
    res = runner.invoke(app, args + ["--model", "paper"])
    assert warning in res.stderr and "warning" not in res.stdout
    # a plausible design says nothing
    assert runner.invoke(app, ["predict", "--lam", "1.4", "--model", "paper"]).stderr == ""


# -- errors name the option the user gave; an impossible cap is not an answer -------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["rescale", "--lam", "1.2", "--to-lam", "0.5"], "option --to-lam must be >= 1; got 0.5"),
        (["rescale", "--lam", "1.2", "--to-L", "-1mm"], "option --to-L must be > 0 m; got -1mm"),
        (["stiffness", "--thinning-lam", "0.5"], "option --thinning-lam must be >= 1; got 0.5"),
        (
            ["sweep", "--lam-range", "0.5:1.5:0.5"],
            "option --lam-range must start at a pre-stretch >= 1",
        ),
        (["design", "--hl", "0.2", "--lam", "0.5"], "option --lam must be >= 1; got 0.5"),
    ],
)
def test_an_error_names_the_option_that_was_given(args, message):
    res = run(*args, code=EXIT_BAD_INPUT)
    assert message in res.stderr and "--eps" not in res.stderr.replace("--eps)", "")


def test_a_cap_taller_than_half_its_size_is_not_printed_as_an_answer():
    res = run("predict", "--lam", "3", "--shape", "cap", "--model", "paper", code=EXIT_INFEASIBLE)
    assert "no spherical cap is that tall" in res.stderr and "warning" not in res.stdout
    out = json.loads(
        run(
            "predict",
            "--lam",
            "3",
            "--shape",
            "cap",
            "--model",
            "paper",
            "--json",
            code=EXIT_INFEASIBLE,
        ).stdout
    )
    assert (
        out["results"]["trilayer"]["hl"] is None
        and out["results"]["trilayer"]["shape_valid"] is False
    )
    # the other stack's impossible cap is said, the design's own answer stands
    res = run("predict", "--lam", "1.05", "--shape", "cap", "--model", "paper")
    assert res.exit_code == 0
    rows = runner.invoke(
        app, ["sweep", "--lam-range", "1:3:1", "--shape", "cap", "--model", "paper"]
    )
    assert rows.exit_code == 0 and "rows have kappa L > 4" in rows.stderr


def test_verify_states_the_held_out_error_of_the_calibration_in_use(tmp_path, monkeypatch):
    from kiricalc.calibration import calibration
    from kiricalc.cli.fe import _held_out_percent

    shipped = calibration()["cross_validation"]["rms_rel_error"]
    assert _held_out_percent() == f"{100 * shipped:.1f} %"
    path = tmp_path / "my.json"
    path.write_text(json.dumps(dict(constants={}, cross_validation=dict(rms_rel_error=0.123))))
    monkeypatch.setenv("KIRICALC_CALIBRATION", str(path))
    assert _held_out_percent() == "12.3 %"
    other = tmp_path / "bare.json"  # a file without a held-out error
    other.write_text(json.dumps(dict(constants={})))
    monkeypatch.setenv("KIRICALC_CALIBRATION", str(other))
    assert _held_out_percent() == "unknown"


def test_verify_solves_a_thick_substrate():
    # a 3 mm substrate is a valid design: its fold check's sections once left the eighth, and
    # the failure came out as a usage error (status 2)
    out = run_json("verify", "--t-s", "3mm", "--lam", "1.6")
    (r,) = out["results"]
    assert out["lam_c"] == pytest.approx(1.4625, abs=2e-3) and r["buckled"] and r["stable"]
    assert r["surface_overlap"] is False


def test_an_internal_error_exits_1_with_one_line_not_as_bad_input(monkeypatch):
    import kiricalc.fe as fe
    from kiricalc._validate import InternalError

    def broken(design, **kwargs):
        raise InternalError("a test's fault")

    monkeypatch.setattr(fe, "verify", broken)
    res = run("verify", "--lam", "1.6", code=1)
    lines = res.stderr.strip().splitlines()  # after the estimate's line, one error line
    assert lines[-1] == ("kiricalc: error: internal error: a test's fault (a fault of "
                         "kiricalc's, not of the input: please report it)")  # fmt: skip
    assert not any("Traceback" in line for line in lines)


def test_threshold_rows_read_in_lambda_order_and_say_only_what_was_computed():
    # the square on a square: the search steps past λ_c and comes back, so it solves its
    # states out of order. The state it ends on lies within 1e-8 of λ_c; it locates the event,
    # so its inertia is read off its own factor, and agrees with μ's sign
    square = str(Path(__file__).parent.parent / "examples" / "patterns" / "square.json")
    out = run_json("threshold", "--pattern", "polygon", "--pattern-file", square)
    rows = out["flat_branch"]
    lams = [r["lam"] for r in rows]
    assert lams == sorted(lams) and len(lams) >= 3
    for r in rows:
        # the eigenvalue is the one nearest zero, the inertia counts all: a minimum has no
        # negative one, and a negative eigenvalue is counted
        if r["negative"] == 0:
            assert r["eigenvalue"] > 0, r
        if r["eigenvalue"] < 0:
            assert r["negative"] is None or r["negative"] >= 1, r
    nearest = min(rows, key=lambda r: abs(r["lam"] - out["lam_c"]))
    assert abs(nearest["lam"] - out["lam_c"]) < 1e-6 and nearest["negative"] is not None
    assert out["lam_c"] == pytest.approx(1.0584, abs=1e-3)
