"""The energy landscape over λ: the flat and the buckled states part at the threshold."""

import json

import pytest
from typer.testing import CliRunner

from kiricalc import Design, preset
from kiricalc.cli import app
from kiricalc.fe.landscape import landscape

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)


@pytest.fixture(scope="module")
def trilayer():
    return landscape(REFERENCE, [1.2, 1.4, 1.6])


def test_below_the_threshold_the_flat_state_is_the_minimum(trilayer):
    below = trilayer.points[0]
    assert below.lam < trilayer.lam_c and below.flat_negative_pivots == 0
    assert below.buckled_energy is None and below.saving is None


def test_above_it_the_flat_state_is_a_saddle_and_the_buckled_one_lies_lower(trilayer):
    for p in trilayer.points[1:]:
        assert p.lam > trilayer.lam_c and p.flat_negative_pivots == 1 and p.buckled_stable
        assert 0 < p.saving < 0.2 * p.flat_energy
    # a supercritical pitchfork: the saving grows like (λ − λ_c)² near the threshold
    a, b = trilayer.points[1:]
    pitchfork = ((a.lam - trilayer.lam_c) / (b.lam - trilayer.lam_c)) ** 2
    assert 0.5 * pitchfork < a.saving / b.saving < 2.0 * pitchfork
    # the flat energy rises with the pre-stretch: the sheet stores more the more it is stretched
    energies = [p.flat_energy for p in trilayer.points]
    assert energies == sorted(energies)


@pytest.mark.slow
def test_a_bilayer_has_no_flat_equilibrium():
    land = landscape(REFERENCE.replace(stack="bilayer"), [1.2, 1.4])
    assert land.lam_c is None
    assert all(p.flat_energy is None and p.buckled_energy > 0 for p in land.points)


@pytest.mark.slow
def test_the_landscape_command_reports_its_curves(tmp_path):
    res = CliRunner().invoke(
        app, ["landscape", "--substrate", "substrate-fe", "--kirigami", "kg-fe",
              "--lam-range", "1.2:1.6:0.4", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["lam"] == [1.2, 1.6] and out["buckled_energy"][0] is None
    assert out["flat_energy"][1] > out["buckled_energy"][1] and 1.3 < out["lam_c"] < 1.33
