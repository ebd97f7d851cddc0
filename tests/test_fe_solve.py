"""Newton on a frozen pairing (a contact's), re-paired at convergence."""

import numpy as np
import pytest

from kiricalc.fe.solve import NewtonFailure, newton


class DenseSolver:
    """The factorisation's protocol for small dense stand-ins: solve, the last factor reused,
    its inertia and counters."""

    def __init__(self):
        self.A, self.negative, self.factorizations = None, None, 0

    def solve(self, K, r):
        self.A = K.toarray() if hasattr(K, "toarray") else np.asarray(K, dtype=float)
        self.factorizations += 1
        self.negative = int(np.sum(np.linalg.eigvalsh(self.A) < 0))
        return np.linalg.solve(self.A, r)

    def solve_with_last_factor(self, r):
        return None if self.A is None else np.linalg.solve(self.A, r)


class Wall:
    """A point pulled toward (3, 0) by ½|u − (3, 0)|², and a wall filling x > 1 that pushes it
    out by ½ k g² (g = 1 − x < 0), but only while it is paired with the point. ``freeze`` pairs
    it when the point is behind the wall (or, with ``toggle``, flips the pairing every call)."""

    pairs = True
    force_scale = 1.0
    length_scale = 1.0

    def __init__(self, k=100.0, toggle=False):
        self.k, self.toggle, self.paired, self.freezes = k, toggle, False, 0
        self.linear, self.factored_state = DenseSolver(), None

    def freeze(self, u):
        self.freezes += 1
        self.paired = (not self.paired) if self.toggle else bool(u[0] > 1.0)
        self.factored_state = None  # the factor was the other pairing's

    def _push(self, u):
        return self.paired and u[0] > 1.0

    def energy(self, u):
        g = 1.0 - u[0]
        return 0.5 * float((u - [3.0, 0.0]) @ (u - [3.0, 0.0])) + (
            0.5 * self.k * g * g if self._push(u) else 0.0
        )

    def residual(self, u):
        r = u - np.array([3.0, 0.0])
        if self._push(u):
            r[0] -= self.k * (1.0 - u[0])
        return r

    def residual_tangent(self, u):
        K = np.eye(2)
        if self._push(u):
            K[0, 0] += self.k
        return self.residual(u), K

    def expand(self, q):
        return q


def test_a_pairing_found_at_convergence_is_solved_for_too():
    # frozen at the start (in front of the wall) nothing pushes: Newton reaches (3, 0), inside
    # the wall. Re-paired there, the residual is large, so it goes on with the wall, to
    # x = (3 + k)/(1 + k), where the pairing found afresh is the one it solved with
    wall = Wall(k=100.0)
    u, rep = newton(wall, np.zeros(2), rtol=1e-12)
    assert u[0] == pytest.approx(103.0 / 101.0, rel=1e-12) and abs(u[1]) < 1e-12
    assert wall.freezes == 3 and wall.paired and rep.residual <= 1e-12


def test_a_pairing_that_never_settles_fails():
    with pytest.raises(NewtonFailure, match="pairing did not settle in 4 re-pairings"):
        newton(Wall(toggle=True), np.zeros(2), rtol=1e-12, max_rounds=4)


class CrossedWall(Wall):
    """The wall of :class:`Wall`, whose ``freeze`` also tells a point it finds deep behind the
    wall's face (more than 0.1) that no earlier pairing held: it passed through unpaired
    (``hold_crossed`` says so, and keeps the pairing for a solve started afresh, until
    ``release``)."""

    def __init__(self, k=100.0):
        super().__init__(k)
        self.crossed = self.held = False
        self.starts = []

    def freeze(self, u):
        self.freezes += 1
        self.crossed = u[0] > 1.1 and not self.paired
        self.paired = bool(u[0] > 1.0) or self.held
        self.factored_state = None
        self.starts.append(float(u[0]))

    def hold_crossed(self):
        if not self.crossed:
            return False
        self.held, self.crossed = True, False
        return True

    def release(self):
        self.held = self.crossed = False


def test_a_point_that_passed_through_a_surface_unpaired_is_solved_again_paired():
    # frozen at the start (in front of the wall) nothing pushes: Newton's first step takes the
    # point to (3, 0), deep behind the wall. Pushing it back out from there is not trusted (on
    # a folded surface the nearest face need not be the one it passed): the solve starts again
    # from (0, 0) with the point paired from the first step, and ends at the wall,
    # x = (3 + k)/(1 + k)
    wall = CrossedWall(k=100.0)
    u, rep = newton(wall, np.zeros(2), rtol=1e-12)
    assert u[0] == pytest.approx(103.0 / 101.0, rel=1e-12) and rep.residual <= 1e-12
    assert wall.starts[:3] == [0.0, 3.0, 0.0]  # the restart froze its pairing at the start
    assert not wall.held  # what the solve held is released with it


class DoubleWell:
    """E = (x² − 1)² + ½ y²: minima at (±1, 0), a saddle at the origin, where the tangent is
    indefinite (d²E/dx² = 12x² − 4 < 0 for |x| < 1/√3)."""

    pairs = False
    force_scale = 1.0
    length_scale = 1.0

    def __init__(self):
        self.linear, self.factored_state = DenseSolver(), None

    def energy(self, u):
        return float((u[0] ** 2 - 1.0) ** 2 + 0.5 * u[1] ** 2)

    def residual(self, u):
        return np.array([4.0 * u[0] * (u[0] ** 2 - 1.0), u[1]])

    def residual_tangent(self, u):
        from scipy.sparse import csc_matrix

        return self.residual(u), csc_matrix(np.diag([12.0 * u[0] ** 2 - 4.0, 1.0]))

    def expand(self, q):
        return q


def test_a_damped_newton_descends_from_an_unstable_state_to_a_minimum():
    well = DoubleWell()
    u, rep = newton(well, np.array([1e-3, 0.3]), rtol=1e-12, max_iter=60, patience=60,
                    damped=True)  # fmt: skip
    assert abs(u[0]) == pytest.approx(1.0, abs=1e-12) and abs(u[1]) < 1e-12
    assert well.linear.negative == 0  # the last factor was K's own: positive definite
    # where the tangent is positive definite already, it is Newton itself
    plain, rep_plain = newton(DoubleWell(), np.array([1.2, 0.1]), rtol=1e-12)
    damped, rep_damped = newton(DoubleWell(), np.array([1.2, 0.1]), rtol=1e-12, damped=True)
    assert rep_damped.iterations == rep_plain.iterations
    assert np.array_equal(plain, damped)


def test_chord_steps_reach_the_same_minimum_with_fewer_factorisations():
    # near the minimum at (1, 0) the tangent barely changes: steps that shrink the residual
    # fourfold hand their factor on, and the chord converges to the same state
    full, rep_full = newton(DoubleWell(), np.array([1.3, 0.2]), rtol=1e-13)
    well = DoubleWell()
    chord, rep_chord = newton(well, np.array([1.3, 0.2]), rtol=1e-13, chord=0.25)
    assert chord == pytest.approx(full, abs=1e-13) and rep_chord.residual <= 1e-13
    assert rep_chord.chords > 0 and rep_full.chords == 0
    assert well.linear.factorizations == rep_chord.newton_steps < rep_full.iterations


def test_a_chord_that_stalls_hands_back_to_newton():
    # a chord kept while the residual shrinks by a quarter: from far out the stale factor
    # soon shrinks it less (or needs a shorter step), and a fresh factor takes over each time
    well = DoubleWell()
    u, rep = newton(well, np.array([6.0, 1.0]), rtol=1e-12, max_iter=80, patience=80,
                    chord=0.75)  # fmt: skip
    assert abs(u[0]) == pytest.approx(1.0, abs=1e-12) and abs(u[1]) < 1e-12
    assert rep.chords > 0 and well.linear.factorizations > 1


def test_a_loose_lead_tries_the_chord_after_a_slow_newton_step():
    # from far out Newton's steps on the double well shrink the residual less than fourfold: a
    # lead of 0.75 lets such a step hand its factor on (one back-substitution on trial), and the
    # chord, held to fourfold, lands on the same minimum with a factorisation fewer
    start = np.array([6.0, 1.0])
    strict, loose = DoubleWell(), DoubleWell()
    u_strict, _ = newton(strict, start, rtol=1e-12, max_iter=80, patience=80, chord=0.25)
    u, rep = newton(loose, start, rtol=1e-12, max_iter=80, patience=80, chord=0.25,
                    chord_lead=0.75)  # fmt: skip
    assert u == pytest.approx(u_strict, abs=1e-12) and u == pytest.approx([1.0, 0.0], abs=1e-12)
    assert loose.linear.factorizations < strict.linear.factorizations
    assert rep.chords > 0


class WalledWell(DoubleWell):
    """The double well with states past x = 1.02 impossible (infinite energy, like inverted
    elements)."""

    def energy(self, u):
        return np.inf if u[0] > 1.02 else super().energy(u)


def test_a_damped_step_the_energy_rejects_is_damped_more():
    # just past the inflection x = 1/√3 the tangent is positive but tiny: the undamped step
    # leaps about 5000 past the wall, so that even a 1024th of it is impossible. Cutting it
    # further would stall; raising σ turns it toward the gradient, and the descent goes on
    u0 = np.array([0.57737, 0.3])
    assert 0 < 12 * u0[0] ** 2 - 4 < 1e-3
    u, rep = newton(WalledWell(), u0, rtol=1e-12, max_iter=80, patience=80, damped=True)
    assert u[0] == pytest.approx(1.0, abs=1e-12) and abs(u[1]) < 1e-12
    with pytest.raises(NewtonFailure, match="line search stalled"):
        newton(WalledWell(), u0, rtol=1e-12, max_iter=80, patience=80)  # plain Newton


def test_a_polished_chord_ends_as_far_below_the_tolerance_as_newton():
    # a chord stops just below the tolerance; one Newton step from there lands far below it
    # (Newton's quadratic convergence), on the same minimum
    start = np.array([1.3, 0.2])
    _, rep_chord = newton(DoubleWell(), start, rtol=1e-6, chord=0.25)
    well = DoubleWell()
    u, rep = newton(well, start, rtol=1e-6, chord=0.25, polish=True)
    assert rep_chord.chords > 0 and 1e-9 < rep_chord.residual <= 1e-6
    assert rep.residual < 1e-12 and u == pytest.approx([1.0, 0.0], abs=1e-13)
    assert well.linear.factorizations == rep.newton_steps + 1  # the polishing step's
