"""Snap-through under displacement control: the curve, its work, its limit points."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kiricalc import Design, preset
from kiricalc.cli import app
from kiricalc.fe import FESolveError
from kiricalc.fe.snap import snap

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)


@pytest.fixture(scope="module")
def curve():
    return snap(REFERENCE, steps=40)


# the 40-step curve of the fixture takes half a minute: its tests are slow (the command's
# test below snaps a coarser curve in the default run)
@pytest.mark.slow
def test_the_work_along_the_curve_is_the_energy_change(curve):
    # ∫ F dδ (trapezoids) against the total potential's change, all along the curve: within
    # 0.5 % of the barrier at 40 steps (the rule's own error, O(step²))
    assert curve.work_error < 5e-3 and curve.jumps == []
    assert abs(curve.work - curve.energy_change) < 5e-3 * curve.barrier


@pytest.mark.slow
def test_the_symmetric_trilayer_s_curve_is_odd_and_passes_the_flat_state(curve):
    d, F, E = (np.array(x) for x in (curve.displacement, curve.force, curve.energy))
    # the ends: the positive state and its mirror image, no force on either
    assert d[-1] == pytest.approx(-d[0], rel=1e-12) and E[-1] == pytest.approx(E[0], rel=1e-9)
    assert abs(F[0]) < 1e-6 * curve.peak_force and abs(F[-1]) < 1e-6 * curve.peak_force
    # the mirror symmetry of the stack: F(−δ) = −F(δ), E(−δ) = E(δ)
    assert np.abs(F + F[::-1]).max() < 1e-4 * curve.peak_force
    assert np.abs(E - E[::-1]).max() < 1e-9 * E.max()
    # a stretch of negative stiffness between the peak push and the unstable equilibrium at
    # F = 0 in the middle, which is the flat sheet: the barrier is flat minus buckled energy
    assert curve.peak_force > 0 and 0 < curve.snap_displacement < d[0]
    assert abs(curve.unstable["displacement"]) < 1e-6 * d[0]
    middle = len(d) // 2
    assert curve.hl_mid[middle] < 1e-6 and curve.barrier == pytest.approx(E[middle] - E[0])
    assert curve.symmetric_path
    # and it is stable all along with the actuator holding it: no bifurcation in the eighth
    assert curve.controlled_stable and len(curve.negative_pivots) == len(d)


@pytest.mark.slow
def test_the_vtu_series_holds_every_state_in_order(curve, tmp_path):
    import xml.etree.ElementTree as ET

    import meshio

    files = curve.write_vtu(str(tmp_path / "snap.vtu"))
    assert len(files) == len(curve.displacement) + 1 and files[-1].endswith("snap.pvd")
    sets = ET.parse(files[-1]).getroot().find("Collection").findall("DataSet")
    assert [float(x.get("timestep")) for x in sets] == curve.displacement
    assert [x.get("file") for x in sets] == [f"snap_{i:03d}.vtu" for i in range(len(sets))]
    # the middle state is the flat one, mirrored halves apart: its displacement is the one
    # the curve recorded there, read back from the file
    middle = len(sets) // 2
    mesh = meshio.read(tmp_path / sets[middle].get("file"))
    u = curve.path_states[middle].reshape(-1, 3)[: len(mesh.points)]
    assert np.allclose(mesh.point_data["displacement"], u, rtol=0, atol=1e-15)
    z = mesh.points[:, 2] + mesh.point_data["displacement"][:, 2]
    assert np.ptp(z) < 1.2 * curve.result.built.thickness  # flat: no taller than the stack


@pytest.mark.slow
def test_the_quarter_model_follows_the_same_path_and_finds_it_stable(curve):
    # the quarter admits modes that break the eighth's diagonal mirror, and pushes two arms
    # with two pins: the same curve, every state stable under the pins, so no such mode
    # branches off the symmetric path
    quarter = snap(REFERENCE, steps=40, symmetry_model="quarter")
    assert quarter.result.model == "quarter" and quarter.controlled_stable
    assert np.allclose(quarter.force, curve.force, rtol=1e-8, atol=1e-9 * curve.peak_force)
    assert quarter.barrier == pytest.approx(curve.barrier, rel=1e-9)


@pytest.mark.slow
def test_a_snap_back_is_followed_round_its_two_limit_points():
    # the 60 mm cross at 1.6: past the flat sheet the push turns back (the crease at the arm's
    # long edge snaps): the arclength path follows it round a limit point, back across the
    # flat state with one unstable mode under the pins, and round its mirror image
    big = REFERENCE.replace(L=0.06)
    curve = snap(big, steps=40)
    assert [e["kind"] for e in curve.events] == ["limit point", "limit point"]
    first, second = (e["displacement"] for e in curve.events)
    assert first == pytest.approx(-4.03e-3, abs=2e-5) and second == pytest.approx(-first, rel=1e-6)
    assert [e["negative_pivots"] for e in curve.events] == [[0, 1], [1, 0]]
    assert curve.jumps == [] and curve.controlled_stable is False
    # the pins' largest push is on the stable part, before the turn
    assert curve.peak_force == pytest.approx(0.1579, rel=2e-3)
    # the barrier is the flat state's, which the unstable stretch passes
    middle = int(np.argmin(curve.hl_mid))
    assert curve.hl_mid[middle] < 5e-3 and curve.negative_pivots[middle] == 1
    assert curve.barrier == pytest.approx(curve.energy[middle] - curve.energy[0], rel=1e-3)
    pos, neg = curve.states
    assert pos["stable"] and neg["stable"] and neg["energy"] == pytest.approx(pos["energy"], 1e-9)
    assert curve.work_error < 5e-3


@pytest.mark.slow
def test_a_starved_snap_raises_with_its_converged_curve():
    with pytest.raises(FESolveError) as info:
        snap(REFERENCE, steps=4, max_halvings=1, newton_iter=1)
    err = info.value
    assert "snap" in err.reason and len(err.curve["displacement"]) >= 1
    assert err.curve["force"][0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="'actuation'"):
        snap(REFERENCE, actuation="tips")


def test_the_snap_command_writes_the_curve(tmp_path):
    out = tmp_path / "curve.csv"
    res = CliRunner().invoke(
        app, ["snap", "--substrate", "substrate-fe", "--kirigami", "kg-fe", "--lam", "1.4",
              "--steps", "12", "--actuation", "arms", "--csv", str(out), "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert set(payload["curve"]) >= {"displacement", "force", "energy"}
    assert payload["peak_force"] > 0 and payload["barrier"] > 0
    # the closed-form estimates beside it, at the FE's threshold and at the closed form's
    at_fe, closed = payload["closed_form"], payload["closed_form_threshold"]
    assert at_fe["lam_c"] == pytest.approx(1.3167, abs=1e-3) and 1.0 < closed["lam_c"] < 1.4
    assert at_fe["barrier"] > 0 and at_fe["peak_force"] > 0 and closed["peak_force"] > 0
    assert len(out.read_text().splitlines()) == 1 + len(payload["curve"]["force"])
    assert "contact" in payload["effects"]
    # the two end states, free: the positive one and its mirror image (the stack is
    # symmetric), both stable, at the same height and energy: the height to the solver's
    # tolerance (the positive state is the check's, solved to 1e-8 of the force scale), the
    # energy, stationary there, to its square
    pos, neg = payload["states"]
    assert (pos["state"], neg["state"]) == ("positive", "negative")
    assert pos["stable"] is True and neg["stable"] is True
    assert neg["hl_mid"] == pytest.approx(pos["hl_mid"], rel=1e-7)
    assert neg["energy"] == pytest.approx(pos["energy"], rel=1e-9)
    # every state of the curve at 1.4 is stable under the actuator: no limit point, no jump
    assert payload["controlled_stable"] is True and payload["events"] == []
    assert set(payload["curve"]["negative_pivots"]) == {0}
    # the grid of displacements is on the curve, from the positive state to its mirror
    d = payload["curve"]["displacement"]
    assert d[-1] == pytest.approx(-d[0], rel=1e-12) and len(d) == 13


def test_the_snap_command_runs_without_contact_when_told():
    res = CliRunner().invoke(
        app, ["snap", "--substrate", "substrate-fe", "--kirigami", "kg-fe", "--lam", "1.4",
              "--steps", "4", "--no-contact", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert "contact" not in payload["effects"] and "prestretch" in payload["effects"]


def test_the_quarter_snaps_the_eighths_path_and_says_no_path_breaks_a_plane():
    # the reference cross at 1.4: the quarter frees the diagonal mirror plane; no bifurcation
    # appears on the symmetric path in it, so it takes that path: the eighth's barrier and push
    # (3.9026e-5 J and 9.504e-3 N, measured on the eighth), to the solver's tolerance
    res = CliRunner().invoke(
        app, ["snap", "--substrate", "substrate-fe", "--kirigami", "kg-fe", "--lam", "1.4",
              "--steps", "12", "--symmetry", "quarter", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["symmetry"] == "quarter" and payload["symmetry_breaking"] is None
    assert payload["barrier"] == pytest.approx(3.902626e-05, rel=1e-6)
    assert payload["peak_force"] == pytest.approx(9.50409e-03, rel=1e-5)
    assert [e["kind"] for e in payload["events"]] == []
