"""The path-following engine on problems with exact answers: a fold, a pitchfork and an
imperfect pitchfork (one unknown each, and a two-unknown pitchfork with a non-trivial
fundamental branch)."""

import numpy as np
import pytest

from kiricalc.fe.solve.engine import PathFailure, PathOptions, follow, switch_branch
from kiricalc.fe.solve.strategies import Damped, LineSearch, Newton


class Fold:
    """R = x² + p: the branches x = ±√(−p) meet at the limit point p = 0."""

    def residual(self, x, p):
        return x**2 + p

    def tangent(self, x, p):
        return x**2 + p, np.diag(2 * x)

    def energy(self, x, p):
        return float(x[0] ** 3 / 3 + p * x[0])


class Pitchfork:
    """E = x⁴/4 − p x²/2 − ε x, R = x³ − p x − ε (the pitchfork p x − x³ = 0 of a buckling
    problem, written as an energy's gradient: the trivial branch is stable for p < 0)."""

    def __init__(self, eps=0.0):
        self.eps = eps

    def residual(self, x, p):
        return x**3 - p * x - self.eps

    def tangent(self, x, p):
        return self.residual(x, p), np.diag(3 * x**2 - p)

    def energy(self, x, p):
        return float(x[0] ** 4 / 4 - p * x[0] ** 2 / 2 - self.eps * x[0])


class Coupled:
    """Two unknowns: a fundamental branch y = p/2 that is not trivial, and a pitchfork in x at
    p = 1: E = x⁴/4 + (1 − p) x²/2 + (y − p/2)²/2 + x² (y − p/2)/4 ... kept simple: the y part
    is decoupled at the fundamental branch, so the bifurcation is exactly at p = 1."""

    def energy(self, z, p):
        x, y = z
        return float(x**4 / 4 + (1 - p) * x**2 / 2 + (y - p / 2) ** 2 / 2)

    def residual(self, z, p):
        x, y = z
        return np.array([x**3 + (1 - p) * x, y - p / 2])

    def tangent(self, z, p):
        x, _ = z
        return self.residual(z, p), np.diag([3 * x**2 + (1 - p), 1.0])


def test_the_fold_is_a_limit_point_at_zero_and_the_path_turns_onto_the_other_branch():
    path = follow(
        Fold(), np.array([-1.0]), -1.0, p_end=-1.0, options=PathOptions(step=0.1, tol=1e-13)
    )
    assert [e.kind for e in path.events] == ["limit point"]
    assert abs(path.events[0].p) < 1e-6
    for s in path.states:
        assert abs(s.x[0] ** 2 + s.p) < 1e-12
        # x < 0: K = 2x < 0, one negative pivot; x > 0: none
        assert s.negative == (1 if s.x[0] < -1e-9 else 0) or abs(s.x[0]) < 1e-3
    assert path.last.p == -1.0 and abs(path.last.x[0] - 1.0) < 1e-12
    assert path.states[0].stable is False and path.last.stable is True


@pytest.mark.parametrize("theta", [0.01, 1.0, 4.0])
def test_the_arclength_metric_weighs_the_parameter_and_keeps_the_tangent_on_the_path(theta):
    # the tangent is the path's whatever the parameter's weight θ: dx/dp = −1/(2x) on the
    # fold, and one predictor step of ds moves (x, p) by ds in the metric ⟨dx,dx⟩ + θ²dp²
    opts = PathOptions(step=0.02, max_step=0.02, tol=1e-13, theta=theta)
    path = follow(Fold(), np.array([-1.0]), -1.0, p_end=-1.0, options=opts)
    assert [e.kind for e in path.events] == ["limit point"]
    assert abs(path.events[0].p) < 1e-6
    for s in path.states:
        tx, tp = s.tangent
        assert float(tx[0]) ** 2 + theta**2 * tp**2 == pytest.approx(1.0, rel=1e-12)
        if abs(s.x[0]) > 1e-2:
            assert float(tx[0]) / tp == pytest.approx(-0.5 / s.x[0], rel=1e-6)
    assert path.last.p == -1.0 and abs(path.last.x[0] - 1.0) < 1e-12
    # a step of 0.02 (the largest too) is a chord of about that length in the metric
    a, b = path.states[0], path.states[1]
    assert np.hypot(b.x[0] - a.x[0], theta * (b.p - a.p)) == pytest.approx(0.02, rel=1e-3)


def test_natural_continuation_stops_at_the_fold_with_its_last_state():
    opts = PathOptions(method="natural", step=0.1, min_step=1e-4, tol=1e-13)
    with pytest.raises(PathFailure) as err:
        follow(Fold(), np.array([-1.0]), -1.0, p_end=1.0, options=opts)
    last = err.value.last
    assert -1e-3 < last.p < 0 and abs(last.x[0] ** 2 + last.p) < 1e-12


def test_the_pitchfork_bifurcates_at_zero_and_the_switch_finds_both_branches():
    opts = PathOptions(step=0.1, event_tol=1e-8, tol=1e-13)
    path = follow(Pitchfork(), np.array([0.0]), -1.0, p_end=1.0, options=opts)
    assert [e.kind for e in path.events] == ["bifurcation"]
    event = path.events[0]
    assert abs(event.p) <= 1e-8 and event.negative == (0, 1)
    assert abs(abs(event.mode[0]) - 1.0) < 1e-12
    # the trivial branch stays trivial and loses stability past p = 0
    assert all(abs(s.x[0]) < 1e-12 for s in path.states)
    assert path.last.negative == 1
    for sign in (1.0, -1.0):
        branch = switch_branch(Pitchfork(), event, 0.05, options=opts, p_end=1.0, sign=sign)
        assert branch.states[0].kind == "switch"
        for s in branch.states:
            assert abs(s.x[0] ** 2 - s.p) < 1e-12 and np.sign(s.x[0]) == sign * np.sign(
                event.mode[0]
            )
            assert s.stable
        assert branch.last.p == 1.0 and abs(abs(branch.last.x[0]) - 1.0) < 1e-12


@pytest.mark.parametrize("eps", [1e-3, 0.05])
def test_the_imperfect_pitchfork_has_no_bifurcation_and_its_other_branch_a_fold(eps):
    sys = Pitchfork(eps)
    opts = PathOptions(step=0.1, tol=1e-13)
    x0 = np.array([eps])  # near the root at p = −1, corrected by the engine
    path = follow(sys, x0, -1.0, p_end=1.0, options=opts)
    assert path.events == []
    for s in path.states:
        assert abs(s.p - (s.x[0] ** 2 - eps / s.x[0])) < 1e-10 and s.stable
    # the root of x³ − x − ε near 1 + ε/2, by mpmath-free Newton on the exact cubic
    root = np.roots([1.0, 0.0, -1.0, -eps]).real.max()
    assert abs(path.last.x[0] - root) < 1e-12
    # the disconnected branch, from x ≈ −1 at p = 1 downward: a limit point where
    # dp/dx = 2x + ε/x² = 0, at x = −(ε/2)^(1/3), p = 3 (ε/2)^(2/3)
    other = follow(sys, np.array([-1.0]), 1.0, direction=-1.0, p_end=1.0, options=opts)
    assert [e.kind for e in other.events] == ["limit point"]
    fold = other.events[0]
    assert abs(fold.p - 3 * (eps / 2) ** (2 / 3)) < 1e-6
    assert abs(fold.state.x[0] + (eps / 2) ** (1 / 3)) < 1e-2 * (eps / 2) ** (1 / 3)
    assert other.states[0].stable and not other.last.stable  # the middle branch is a saddle


def test_a_bifurcation_off_a_non_trivial_branch_is_located_to_the_tolerance():
    opts = PathOptions(step=0.13, event_tol=1e-9, tol=1e-13)
    path = follow(Coupled(), np.array([0.0, 0.3]), 0.0, p_end=2.0, options=opts)
    assert [e.kind for e in path.events] == ["bifurcation"]
    assert abs(path.events[0].p - 1.0) <= 1e-9
    mode = path.events[0].mode
    assert abs(abs(mode[0]) / np.hypot(*mode) - 1.0) < 1e-12
    branch = switch_branch(Coupled(), path.events[0], 0.1, options=opts, p_end=2.0)
    x, y = branch.last.x
    assert branch.last.p == 2.0 and abs(x * x - 1.0) < 1e-12 and abs(y - 1.0) < 1e-12


def test_targets_are_landed_on_exactly_in_either_method():
    for method in ("natural", "arclength"):
        opts = PathOptions(method=method, step=0.07, tol=1e-13)
        path = follow(Pitchfork(0.01), np.array([0.01]), -1.0, targets=[-0.5, 0.25, 0.5],
                      p_end=0.6, options=opts)  # fmt: skip
        assert [s.p for s in path.targets()] == [-0.5, 0.25, 0.5]
        for s in path.targets():
            assert abs(s.x[0] ** 3 - s.p * s.x[0] - 0.01) < 1e-12


@pytest.mark.parametrize("strategy", [Newton(), LineSearch(), Damped()])
def test_each_newton_strategy_corrects_the_natural_path(strategy):
    opts = PathOptions(method="natural", step=0.1, tol=1e-13)
    path = follow(Pitchfork(0.02), np.array([0.5]), 0.2, p_end=1.0, options=opts,
                  strategy=strategy)  # fmt: skip
    root = np.roots([1.0, 0.0, -1.0, -0.02]).real.max()
    assert abs(path.last.x[0] - root) < 1e-12


def test_the_damped_descent_falls_from_a_saddle_into_a_minimum():
    # at p = 1 the trivial state x = 0 is a saddle; a start just off it falls to x = +1
    opts = PathOptions(method="natural", step=0.1, tol=1e-13)
    path = follow(Pitchfork(), np.array([1e-3]), 1.0, p_end=1.1, options=opts, strategy=Damped())
    assert abs(path.states[0].x[0] - 1.0) < 1e-12 and path.states[0].stable
    # plain Newton from the same start converges on the saddle instead
    plain = follow(Pitchfork(), np.array([1e-3]), 1.0, p_end=1.1, options=opts)
    assert abs(plain.states[0].x[0]) < 1e-12 and plain.states[0].stable is False


def test_bad_options_are_refused_with_their_value():
    with pytest.raises(ValueError, match="method"):
        PathOptions(method="arc")
    with pytest.raises(ValueError, match="min_step"):
        PathOptions(step=1e-9, min_step=1e-6)


def test_past_a_fold_the_path_jumps_to_the_minimum_a_descent_finds():
    # the imperfect pitchfork's disconnected branch, followed down in p by natural steps, ends
    # at its fold; the descent at a further p lands on the main branch, which is stable there
    eps = 0.05
    fold = 3 * (eps / 2) ** (2 / 3)
    opts = PathOptions(method="natural", step=0.1, min_step=1e-4, tol=1e-13, jump_step=0.01)
    path = follow(Pitchfork(eps), np.array([-1.0]), 1.0, direction=-1.0, p_end=-0.5,
                  options=opts, jump=Damped())  # fmt: skip
    jumps = [e for e in path.events if e.kind == "jump"]
    assert len(jumps) == 1
    landed = jumps[0].state
    assert fold - 0.011 < landed.p < fold - 0.0099 and landed.x[0] > 0 and landed.stable
    assert abs(landed.x[0] ** 3 - landed.p * landed.x[0] - eps) < 1e-12
    assert path.last.p == -0.5 and path.last.x[0] > 0


def test_a_jump_that_finds_no_equilibrium_fails_with_the_last_state():
    # past the fold x² + p = 0 there is no equilibrium at all: the descent cannot converge
    opts = PathOptions(method="natural", step=0.1, min_step=1e-3, tol=1e-13)
    with pytest.raises(PathFailure) as err:
        follow(Fold(), np.array([1.0]), -1.0, p_end=1.0, options=opts, jump=Damped(max_iter=30))
    assert -1e-2 < err.value.last.p < 0


class PitchforkWithItsTest(Pitchfork):
    """The pitchfork with its test function: the tangent's eigenvalue 3x² − p and its slope
    along the path (6x dx/dp − 1)."""

    def __init__(self):
        super().__init__(0.0)
        self.tests = 0

    def test(self, x, p, tangent):
        self.tests += 1
        tx, tp = tangent
        return 3 * x[0] ** 2 - p, 6 * x[0] * tx[0] / tp - 1.0, np.ones(1)


def test_a_test_function_guides_the_steps_onto_the_bifurcation_and_locates_it():
    sys = PitchforkWithItsTest()
    opts = PathOptions(method="natural", step=0.3, max_step=0.4, event_tol=1e-6, tol=1e-13)
    path = follow(sys, np.array([0.0]), -1.0, p_end=2.0, options=opts, until="bifurcation")
    [event] = path.events
    # the test function is linear along the trivial branch: one Newton step on it is exact
    assert event.kind == "bifurcation" and abs(event.p) <= 1e-12
    assert event.mode is not None and path.last.p < 0.4
    # the path stopped there: it did not go on to p_end
    assert all(s.p <= 1e-6 for s in path.states)


def test_without_a_test_function_the_same_bifurcation_is_bisected():
    opts = PathOptions(method="natural", step=0.3, max_step=0.4, event_tol=1e-6, tol=1e-13)
    path = follow(Pitchfork(), np.array([0.0]), -1.0, p_end=2.0, options=opts,
                  until="bifurcation")  # fmt: skip
    [event] = path.events
    assert abs(event.p) <= 1e-6 and event.located is None


class TwoModes(Coupled):
    """Coupled's pitchfork at p = 1 in x, with a test function that watches another mode:
    y's eigenvalue stand-in 2 − p (the eigenvalue nearest zero can be a stable mode's while
    the critical one has already turned negative)."""

    def test(self, z, p, tangent):
        return 2.0 - p, -1.0, np.array([0.0, 1.0])


def test_a_crossing_the_test_function_misses_is_bracketed_by_the_inertia():
    opts = PathOptions(method="natural", step=0.3, max_step=0.3, event_tol=1e-7, tol=1e-13)
    path = follow(TwoModes(), np.array([0.0, 0.0]), 0.0, p_end=1.95, options=opts,
                  until="bifurcation")  # fmt: skip
    [event] = path.events
    assert event.kind == "bifurcation" and abs(event.p - 1.0) <= 1e-7
    assert path.last.p < 1.95  # it stopped there
    # the critical mode is the one that crossed (x), not the one the test function watched (y)
    assert abs(event.mode[0]) == pytest.approx(1.0, abs=1e-9) and abs(event.mode[1]) < 1e-9


class Circle:
    """R = x² + p² − 1: the path is the unit circle, a closed loop with limit points at
    p = ±1."""

    def residual(self, x, p):
        return x**2 + p**2 - 1.0

    def tangent(self, x, p):
        return self.residual(x, p), np.diag(2 * x)

    def energy(self, x, p):
        return float(x[0] ** 3 / 3 + (p**2 - 1.0) * x[0])


def test_a_path_round_a_closed_loop_fails_at_the_limit_point_it_passed():
    opts = PathOptions(step=0.1, max_step=0.2, tol=1e-13)
    with pytest.raises(PathFailure, match="closed loop") as err:
        follow(Circle(), np.array([-1.0]), 0.0, p_end=5.0, options=opts)
    assert err.value.kind == "loop"
    turns = [e for e in err.value.path.events if e.kind == "limit point"]
    # round the circle: p = 1, p = −1, and p = 1 again
    assert [round(e.p, 6) for e in turns] == [1.0, -1.0, 1.0]
    for s in err.value.path.states:
        assert abs(s.x[0] ** 2 + s.p**2 - 1.0) < 1e-12


class Parabola:
    """R = x − (a + b p + c p²): the path is a parabola in p, its curvature 2c everywhere."""

    a, b, c = np.array([0.3, -1.0]), np.array([2.0, 0.5]), np.array([-1.5, 4.0])

    def residual(self, x, p):
        return x - (self.a + self.b * p + self.c * p * p)

    def tangent(self, x, p):
        return self.residual(x, p), np.eye(2)

    def energy(self, x, p):
        r = self.residual(x, p)
        return float(r @ r / 2)


def test_the_curvature_predictor_is_exact_on_a_parabolic_path():
    # a second-order predictor from the path's own curvature lands on a parabola exactly: no
    # corrector iteration after the start; the first-order tangent needs one on every step.
    # (The tolerance sits above the tangent's own round-off: ∂R/∂p is a difference.)
    for predictor, iterations in (("curvature", 0), ("tangent", 1)):
        opts = PathOptions(method="natural", predictor=predictor, step=0.25, max_step=0.25,
                           tol=1e-8, events=False)  # fmt: skip
        path = follow(Parabola(), np.zeros(2), 0.0, p_end=1.0, options=opts)
        assert [round(s.p, 12) for s in path.states] == [0.0, 0.25, 0.5, 0.75, 1.0]
        assert [s.iterations for s in path.states[1:]] == [iterations] * 4
    np.testing.assert_allclose(path.states[2].x, Parabola.a + Parabola.b / 2 + Parabola.c / 4,
                               atol=1e-12)  # fmt: skip


def test_a_path_resumed_from_its_last_state_goes_on_with_its_next_step():
    opts = PathOptions(method="natural", step=0.01, max_step=0.2, tol=1e-13, events=False)
    first = follow(Pitchfork(0.01), np.array([0.01]), -1.0, p_end=-0.5, options=opts)
    # the steps grew from 0.01 on easy corrections; the resumed path starts at that length
    assert 0.01 < first.next_step <= 0.2
    resumed = follow(Pitchfork(0.01), None, None, p_end=0.5, start=first.last,
                     options=PathOptions(method="natural", step=first.next_step, max_step=0.2,
                                         tol=1e-13, events=False))  # fmt: skip
    assert resumed.states[0] is first.last
    assert resumed.states[1].p - first.last.p == pytest.approx(first.next_step, rel=1e-12)
    x = resumed.last.x[0]
    assert resumed.last.p == 0.5 and abs(x**3 - 0.5 * x - 0.01) < 1e-12
