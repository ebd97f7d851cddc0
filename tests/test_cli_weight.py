"""The scene options of the FE commands' --contact, --gravity and --symmetry."""

import pytest
from typer.testing import CliRunner

import kiricalc as k
from kiricalc.cli import app
from kiricalc.cli._app import Fail
from kiricalc.cli.options import PatternName, Symmetry
from kiricalc.cli.weight import weight_options

runner = CliRunner()
DESIGN = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6, thinning=True)


def options(pattern="cross", **kw):
    base = dict(contact=True, gravity=False, g=None, mount_radius=None)
    return weight_options(DESIGN, PatternName(pattern), **(base | kw))


def test_symmetry_picks_the_simulated_part_or_drops_the_mirror_planes():
    assert options() == {}
    assert options(symmetry=None) == {}
    for part in ("eighth", "quarter", "half"):
        assert options(symmetry=Symmetry(part)) == {"symmetry_model": part}
    full = options(symmetry=Symmetry.full)
    assert "symmetry" not in full["effects"] and {"contact", "prestretch"} <= full["effects"]
    # and with contact off too: both said in the effects
    both = options(symmetry=Symmetry.full, contact=False)
    assert not {"symmetry", "contact"} & both["effects"]


def test_a_part_of_the_cross_on_an_outline_pattern_is_refused():
    with pytest.raises(Fail, match="sector"):
        options("lotus", symmetry=Symmetry.half)
    lotus_full = options("lotus", symmetry=Symmetry.full)
    assert "symmetry" not in lotus_full["effects"]


@pytest.mark.parametrize("command", ["verify", "threshold", "snap"])
def test_the_fe_commands_refuse_it_in_one_line(command):
    r = runner.invoke(app, [command, "--pattern", "lotus", "--symmetry", "quarter"])
    assert r.exit_code != 0 and "--symmetry quarter" in r.output and "Traceback" not in r.output
