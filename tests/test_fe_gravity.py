"""The gravity effect: the layers' weight, the mount that carries it, and the two states it
tells apart."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kiricalc import Design, Material, preset
from kiricalc.cli import app
from kiricalc.fe import Scene, states_of, verify
from kiricalc.fe.build import build_model
from kiricalc.fe.landscape import landscape
from kiricalc.fe.snap import snap
from kiricalc.patterns import pattern

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
WEIGHED = Scene.from_design(REFERENCE).effects | {"gravity"}


def _area(polygon) -> float:
    x, y = np.asarray(polygon, float).T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@pytest.fixture(scope="module")
def weighed():
    return verify(REFERENCE, effects=WEIGHED)


@pytest.fixture(scope="module")
def turned_over():
    return verify(REFERENCE, effects=WEIGHED, g=-9.80665)


def test_a_scene_without_gravity_never_builds_its_terms():
    assert "gravity" not in Scene.from_design(REFERENCE).effects
    built = build_model(Scene.from_design(REFERENCE))
    assert built.weight is None
    assert not {"gravity", "mount"} & {t.name for t in built.problem.terms}


@pytest.mark.parametrize("thinning, lam", [(True, 1.6), (False, 1.6), (True, 1.0)])
def test_the_sheet_weighs_its_layers_natural_volumes(thinning, lam):
    design = REFERENCE.replace(thinning=thinning)
    scene = Scene.from_design(design, effects=Scene.from_design(design).effects | {"gravity"})
    built = build_model(scene)
    built.hyper.lam = lam
    cross = pattern("cross")
    # the substrate's natural piece: its bonded plan, t_s thick, shrunk by λ in plane when
    # thinned (else t_s thick as bonded); two kirigami layers over the kirigami's area
    a_s = _area(cross.substrate)
    a_k = sum(_area(p) for p in cross.kirigami)
    t_s, t_k = float(design.substrate.thickness), float(design.kirigami.thickness)
    expected = 1070.0 * (t_s * a_s / (lam**2 if thinning else 1.0) + 2 * t_k * a_k)
    assert built.weight.mass() * built.pattern.copies == pytest.approx(expected, rel=1e-12)


def test_the_mount_carries_the_whole_weight_and_gravity_lowers_the_arms(weighed):
    x = weighed.results[-1]
    mount = next(t for t in weighed.built.problem.terms if t.name == "mount")
    w = weighed.built.weight
    # equilibrium: the mount pushes up with the simulated part's weight
    assert mount.force(weighed.states[1.6]) == pytest.approx(w.g * w.mass(), rel=1e-6)
    # the weight pulls the arms' ends down: the positive state (ends up) is lower than weightless
    assert x.state == "positive" and x.stable
    assert x.hl_mid < 0.2737590330 * (1 - 0.005)
    assert x.weight_energy > 0 and x.mass == pytest.approx(w.mass() * 8, rel=1e-12)


# two full paths to λ = 1.6 for one identity: slow
@pytest.mark.slow
def test_without_g_the_mount_gives_the_weightless_answer():
    free = verify(REFERENCE)
    none = verify(REFERENCE, effects=WEIGHED, g=0.0)
    assert none.results[-1].hl_mid == pytest.approx(free.results[-1].hl_mid, rel=1e-9)
    assert none.results[-1].energy_full == pytest.approx(free.results[-1].energy_full, rel=1e-9)


def test_the_weighed_states_differ_and_turning_the_sheet_over_swaps_them(weighed, turned_over):
    up = states_of(weighed)
    down = states_of(turned_over)
    assert up.bistable and down.bistable
    pos, neg = up.states
    assert (pos.name, neg.name) == ("positive", "negative")
    assert neg.how == "solved from the mirror image" and pos.stable and neg.stable
    # the weight lowers the arms of the one and raises the sag of the other
    assert neg.hl_mid > pos.hl_mid * 1.01
    # the hanging state (ends down) has the lower total potential
    assert neg.potential < pos.potential
    # g → −g is the mirror about the substrate's mid-plane: the states trade places
    pos2, neg2 = down.states
    assert pos2.hl_mid == pytest.approx(neg.hl_mid, rel=1e-6)
    assert neg2.hl_mid == pytest.approx(pos.hl_mid, rel=1e-6)
    assert pos2.potential == pytest.approx(neg.potential, rel=1e-7)


def test_gravity_needs_densities_and_is_refused_where_not_modelled():
    bare = Material(22.06e3, 1.656e3, 1.1e-3, name="nodensity")
    design = REFERENCE.replace(substrate=bare)
    with pytest.raises(ValueError, match="'effects'.*density.*'nodensity'"):
        Scene.from_design(design, effects=WEIGHED)
    with pytest.raises(ValueError, match="mount_radius"):
        Scene.from_design(REFERENCE, effects=WEIGHED, mount_radius=0.03)
    with pytest.raises(ValueError, match="'g'"):
        Scene.from_design(REFERENCE, effects=WEIGHED, g=float("nan"))
    with pytest.raises(ValueError, match="'effects'.*'gravity'"):
        snap(REFERENCE, effects=WEIGHED)
    with pytest.raises(ValueError, match="'effects'.*'gravity'"):
        landscape(REFERENCE, [1.6], effects=WEIGHED)


@pytest.mark.slow
def test_verify_gravity_on_the_command_line():
    runner = CliRunner()
    base = ["verify", "--lam", "1.6", "--L", "40mm", "--substrate", "substrate-fe",
            "--kirigami", "kg-fe"]  # fmt: skip
    out = runner.invoke(app, base + ["--gravity", "--states", "both", "--json"])
    assert out.exit_code == 0, out.output
    payload = json.loads(out.stdout)
    assert "gravity" in payload["effects"] and payload["weight"]["g"] == 9.80665
    assert payload["weight"]["mount_radius"] == pytest.approx(0.04 / 24)
    pos, neg = payload["states"]
    assert neg["hl_mid"] > pos["hl_mid"] and neg["potential"] < pos["potential"]
    assert payload["results"][0]["mass"] == pytest.approx(1.3169e-3, rel=1e-3)
    bad = runner.invoke(app, base + ["--g", "9.81m/s2"])
    assert bad.exit_code != 0 and "--g and --mount-radius need --gravity" in bad.output
    assert "Traceback" not in bad.output
    wide = runner.invoke(app, base + ["--gravity", "--mount-radius", "30mm"])
    assert wide.exit_code != 0 and "option --mount-radius must be < L/2 = 0.02 m" in wide.output
    unit = runner.invoke(app, base + ["--gravity", "--g", "9.81kPa"])
    assert unit.exit_code != 0 and "option --g takes an acceleration (m/s2)" in unit.output


def test_a_scene_file_weighs_the_sheet(tmp_path):
    from kiricalc.fe.scenefile import read_scene_file

    path = tmp_path / "weighed.toml"
    path.write_text('[effects]\ngravity = true\ng = "9.81m/s2"\nmount_radius = "2mm"\n')
    assert read_scene_file(path) == {
        "effects": {"gravity": True, "g": "9.81m/s2", "mount_radius": "2mm"}
    }
