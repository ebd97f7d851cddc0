"""The buckling modes: the seeds, the second mode of the large cross and where it appears."""

import numpy as np
import pytest
from typer.testing import CliRunner

from kiricalc import Design, preset
from kiricalc.cli import app
from kiricalc.fe.modes import GRID, _crossing, _distance, _grid, _seed_lams, modes

REFERENCE = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
LARGE = REFERENCE.replace(L=0.08, lam=1.75)
runner = CliRunner()


def test_the_grid_keeps_the_asked_pre_stretches_and_fills_the_gaps():
    g = _grid([1.2, 1.4, 1.43])
    assert g[0] == 1.2 and 1.4 in g and g[-1] == 1.43
    assert np.all(np.diff(g) <= GRID + 1e-12) and np.all(np.diff(g) > 0)


def test_the_distance_is_the_largest_node_displacement_between_states():
    u, v = np.zeros(12), np.zeros(12)
    v[3:6] = [3.0, 0.0, 4.0]
    v[9] = 1.0
    assert _distance(u, v) == (5.0, 1)


def test_the_crossing_is_interpolated_where_the_difference_turns_positive():
    assert _crossing([(1.2, -0.02), (1.3, -0.01), (1.4, 0.03)]) == pytest.approx(1.325)
    assert _crossing([(1.2, 0.01), (1.3, 0.02)]) is None  # positive from the first
    assert _crossing([(1.2, -0.01), (1.3, -0.02)]) is None


def test_the_seeds_go_half_way_into_the_slack_range_then_down():
    path = [1.3, 1.35, 1.4, 1.45, 1.5, 1.55, 1.6]
    assert _seed_lams(None, path, 1.3, 3) == [1.45, 1.4, 1.35]
    assert _seed_lams(None, path, None, 2) == [1.6, 1.55]  # no slack flap: the highest λ
    assert _seed_lams([1.52, 1.33, 1.34], path, 1.3, 3) == [1.5, 1.35]  # given: all, on the path


@pytest.mark.parametrize(
    "design, options, name",
    [
        (REFERENCE.replace(stack="bilayer"), {}, "stack"),
        (REFERENCE, dict(effects=frozenset({"prestretch", "symmetry", "gravity"})), "effects"),
        (REFERENCE, dict(path="continuation"), "path"),
    ],
)
def test_what_the_modes_cannot_model_is_refused(design, options, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        modes(design, **options)


@pytest.mark.parametrize("lams, seeds, name", [([1.0, 1.4], 2, "lams"), ([1.4], 0, "seeds")])
def test_bad_arguments_name_themselves(lams, seeds, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        modes(REFERENCE, lams=lams, seeds=seeds)


def test_the_cli_refuses_a_bad_seed_count_in_one_line():
    r = runner.invoke(app, ["modes", "--seeds", "0"])
    assert r.exit_code != 0 and "seeds" in r.output and "Traceback" not in r.output


def test_unstable_modes_are_the_flat_states_negative_eigenpairs():
    from kiricalc.fe import verify
    from kiricalc.fe.landscape import FlatBranch
    from kiricalc.fe.stability import unstable_modes

    result = verify(REFERENCE, lams=[1.4])
    built = result.built
    flat = FlatBranch(built, result.threshold, 0.04)
    _, negative = flat.at(1.4)
    values, vectors = unstable_modes(built.problem, flat.u, 3)
    # past λ_c the flat state is a saddle with one unstable mode: no more are returned
    assert negative == 1 and len(values) == 1 and values[0] < 0
    # the eigenpair is one of the tangent: K φ = μ φ on the unknowns, checked by a product
    _, K = built.problem.residual_tangent(flat.u)
    q = built.problem.restrict(vectors[0])
    assert np.linalg.norm(K @ q - values[0] * q) < 1e-4 * abs(values[0]) * np.linalg.norm(q)
    # and it is the buckling mode: it lifts the arm's end against the centre
    z = vectors[0].reshape(-1, 3)[:, 2]
    assert np.abs(z).max() > 0.5 * np.abs(vectors[0]).max()


@pytest.fixture(scope="module")
def large():
    return modes(LARGE, lams=[1.3, 1.75])


@pytest.mark.slow
def test_the_large_cross_has_two_modes_each_positive_and_negative(large):
    assert large.count == 2 and large.failed == []
    for p in large.points:
        names = [(s.mode, s.name) for s in p.states]
        assert names == [(1, "positive"), (1, "negative"), (2, "positive"), (2, "negative")]
        assert all(s.stable and s.negative_pivots == 0 for s in p.states)
        # each negative state is the positive one mirrored: the same energy and height
        for pos, neg in (p.states[:2], p.states[2:]):
            assert neg.energy == pytest.approx(pos.energy, rel=1e-10)
            assert neg.hl_mid == pytest.approx(pos.hl_mid, rel=1e-10)
        # mode 2 differs from mode 1 at the bare substrate's edge between the arms (a flap
        # folded outward instead of inward), by millimetres
        assert p.apart[2] > 0.05 * 0.08
        x, y, _ = p.differs_at[2]
        assert x == pytest.approx(y, abs=1e-9) and np.hypot(x, y) > 0.35 * 0.08
    top = large.points[-1]
    m1, m2 = top.states[0], top.states[2]
    assert m1.hl_mid == pytest.approx(0.41797, rel=5e-3)
    assert m2.hl_mid == pytest.approx(0.41458, rel=5e-3)
    assert m2.hl_mid < m1.hl_mid and m2.energy > m1.energy


@pytest.mark.slow
def test_two_seeds_reach_the_same_second_mode(large):
    reached = [s for s in large.seeds if s.mode == 2]
    assert len(reached) == 2 and large.agree
    assert {s.index for s in reached} == {0, 1}
    assert reached[0].energy == pytest.approx(reached[1].energy, rel=1e-9)
    # seeded half-way into the range where mode 1 is taller than the flap's slack height
    assert 1.29 < large.slack_onset < 1.32
    assert reached[0].lam == pytest.approx(1.55)


@pytest.mark.slow
def test_mode_two_appears_at_a_limit_point(large):
    onset = large.onsets[2]
    # followed down by arclength, mode 2 turns back at a fold (a saddle-node), located to
    # its tolerance in λ, between the grid's states where it stood and where it did not
    assert onset.kind == "limit point" and onset.tol == 1e-5
    assert 1.2 < onset.lam < 1.3
    lo, hi = onset.bracket
    assert hi - lo == pytest.approx(2e-5)


def test_the_cli_takes_lam_as_verify_does(monkeypatch):
    import importlib

    from kiricalc._validate import ArgumentError

    module = importlib.import_module("kiricalc.fe.modes")  # the package's name is the function

    seen = {}

    def stand_in(design, lams, **options):
        seen["lams"], seen["lam"] = lams, float(design.lam)
        raise ArgumentError("lams", "a stand-in stops here")

    monkeypatch.setattr(module, "modes", stand_in)
    r = runner.invoke(app, ["modes", "--lam", "1.5", "--lam", "1.3"])
    assert seen == {"lams": [1.3, 1.5], "lam": 1.5} and "stand-in" in r.output
    runner.invoke(app, ["modes"])
    assert seen["lams"] == pytest.approx([1.2, 1.4, 1.6, 1.8, 2.0], rel=1e-12)
    r = runner.invoke(app, ["modes", "--lam", "1.5", "--lam-range", "1.2:2:0.2"])
    assert r.exit_code != 0 and "not both" in r.output and "Traceback" not in r.output
