"""Both states of a buckled sheet: a trilayer's mirror image, a bilayer's decided by a solve."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from kiricalc import Design, preset
from kiricalc.cli import app
from kiricalc.fe import states, states_of, verify
from kiricalc.fe.solve import newton
from kiricalc.fe.states import MIRRORED

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)


@pytest.fixture(scope="module")
def trilayer():
    return verify(REFERENCE, lams=(1.2, 1.6))


def test_a_trilayer_s_negative_state_is_its_positive_one_mirrored(trilayer):
    found = states_of(trilayer, 1.6)
    positive, negative = found.states
    assert (positive.name, negative.name) == ("positive", "negative") and found.bistable
    assert negative.how == MIRRORED and positive.stable and negative.stable
    # the mirror is exact: the same height and energy to round-off
    assert negative.hl_mid == pytest.approx(positive.hl_mid, rel=1e-13)
    assert negative.energy == pytest.approx(positive.energy, rel=1e-13)
    # and it is an equilibrium: Newton from it stays there, at the same energy to its tolerance
    built = trilayer.built
    built.hyper.lam = 1.6
    built.problem.freeze(negative.u)
    u, rep = newton(built.problem, negative.u, max_iter=10)
    assert rep.iterations <= 1
    by_layer = built.hyper.energy_by_layer(u)
    assert sum(by_layer.values()) * 8 == pytest.approx(positive.energy, rel=1e-9)
    # its mid-surface is the positive one's mirrored: the centre up, the arms' ends down
    x = built.disc.nodes + u.reshape(-1, 3).T
    x_pos = built.disc.nodes + positive.u.reshape(-1, 3).T
    assert np.ptp(x[2]) == pytest.approx(np.ptp(x_pos[2]), rel=1e-12)


def test_a_flat_sheet_has_no_buckled_state(trilayer):
    found = states_of(trilayer, 1.2)
    assert [s.name for s in found.states] == ["flat"] and found.bistable is False
    with pytest.raises(ValueError, match="'lam'"):
        states_of(trilayer, 1.4)


@pytest.mark.slow
def test_a_bilayer_s_second_state_is_decided_by_a_solve():
    found = states(REFERENCE.replace(stack="bilayer"), lam=1.4)
    assert found.bistable is not None  # decided, not left open
    if found.bistable:
        a, b = found.states
        assert {a.name, b.name} == {"positive", "negative"} and a.stable and b.stable
    else:
        # monostable: the path pushed downward came back; no second state is reported
        assert [s.name for s in found.states] == ["positive"]
        assert "monostable" in found.note or "saddle" in found.note


def test_verify_states_both_reports_them_in_json():
    res = CliRunner().invoke(
        app, ["verify", "--substrate", "substrate-fe", "--kirigami", "kg-fe", "--lam", "1.6",
              "--states", "both", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    names = [(s["name"], s["stable"]) for s in out["states"]]
    assert names == [("positive", True), ("negative", True)]
    assert {"name", "hl_mid", "energy", "stable"} <= set(out["states"][0])
    assert out["bistable"][0]["bistable"] is True
