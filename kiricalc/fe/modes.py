"""The buckling modes of a sheet: the stable states beside the one the path finds.

A large cross (L = 80 mm on the paper's materials) has more than one buckled shape of each
sign. The path from the flat sheet finds one of them, **mode 1**. The others are reached from
**seeds**: at the highest pre-stretch where mode 1 stands, the flat state (an equilibrium of
the trilayer at every λ, a saddle past λ_c) plus one of its tangent's unstable modes (the most
unstable first), scaled to L/16 at its largest vertical displacement (halved until no element
inverts), and solved by a damped Newton, a descent to a minimum
(:func:`~kiricalc.fe.solve.newton` with ``damped``). A seed that lands on a stable state which
differs from every state already known (mirror images included) by more than ``1e-3·L`` at
some node is a new mode, numbered in the order found (where no seed lands on a stable buckled
state, the seeds are tried again at the path's next λ below). Each new mode is then followed
down in λ by Newton, from state to state on a grid of at most 0.05 in λ, until it falls onto
mode 1: it **appears** between that λ and the last one where it stood, a bracket that
bisection narrows. It is also followed up in λ past where mode 1 stopped (a damped Newton
from the last state where Newton fails).

Each mode's negative state is its positive one mirrored about the substrate's mid-plane (no
solve; its inertia checked): the modes are computed for the trilayer, whose flat state is the
seeds' origin. Every reported state is a checked minimum (the inertia of the reduced tangent).

On the eighth of the cross (the default) the modes keep the cross's mirror planes; a quarter
(``symmetry_model="quarter"``) admits those that break its diagonal one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .solve import FESolveError, NewtonFailure, newton
from .states import State
from .threads import one_blas_thread

__all__ = ["ModeState", "ModesPoint", "Seed", "ModesResult", "modes", "PAPER_LAMS"]

#: the pre-stretches of the paper's study of the modes (its Fig. 5)
PAPER_LAMS = (1.2, 1.4, 1.6, 1.8, 2.0)
#: the finest spacing in λ on which the modes are followed
GRID = 0.05


@dataclass
class ModeState(State):
    """One stable state (a :class:`~kiricalc.fe.State`) and its ``mode`` (1: the path's)."""

    mode: int = 1

    def as_dict(self) -> dict:
        return dict(mode=self.mode, **super().as_dict())


@dataclass
class ModesPoint:
    """The states at one pre-stretch: mode 1 first, each mode positive then negative, and the
    largest distance [m] between a node's positions in each mode and in mode 1 there
    (``apart``, mode -> metres; where the mode differs, ``differs_at``: that node's reference
    position [m])."""

    lam: float
    states: list
    apart: dict = field(default_factory=dict)
    differs_at: dict = field(default_factory=dict)
    slack_hl: float | None = None  # the flap's slack height there (kiricalc.flap)

    def as_dict(self) -> dict:
        return dict(
            lam=self.lam,
            slack_hl=self.slack_hl,
            states=[s.as_dict() for s in self.states],
            apart={str(k): v for k, v in self.apart.items()},
            differs_at={str(k): list(v) for k, v in self.differs_at.items()},
        )


@dataclass
class Seed:
    """One seed: the flat state's unstable mode ``index`` (0: the most unstable; its
    eigenvalue) at ``lam``, the amplitude it was scaled to [m], and where the damped Newton
    landed (``mode``: the mode's number, None when it found no stable state; the landing's
    sign, H/L and energy)."""

    lam: float
    index: int
    eigenvalue: float
    amplitude: float
    mode: int | None
    name: str | None = None
    hl_mid: float | None = None
    energy: float | None = None
    note: str = ""

    def as_dict(self) -> dict:
        return dict(lam=self.lam, index=self.index, eigenvalue=self.eigenvalue,
                    amplitude=self.amplitude, mode=self.mode, name=self.name,
                    hl_mid=self.hl_mid, energy=self.energy, note=self.note)  # fmt: skip


@dataclass
class ModesResult:
    """The modes of a design over the pre-stretches ``lams``.

    points : one :class:`ModesPoint` per λ reached; onsets : mode -> (λ where following it
    down fell onto mode 1, λ where it last stood), the bracket of where it appears (None: it
    stood at the lowest λ followed); seeds : the :class:`Seed` s; agree : whether the seeds
    that reached one mode reached the same state (energies within 1e-9 relative, heights
    within 1e-6); failed : (λ, why) where mode 1 could not be solved; result : the FE check of
    the path (:class:`~kiricalc.fe.FEResult`, None when the path failed part-way); seconds :
    the wall time; slack_onset : the λ where mode 1's H/L first exceeds the flap's slack height
    (:func:`kiricalc.flap.flap_slack_height_of`), interpolated between the path's states: the
    closed form's estimate of where a second mode can appear (None: not on the path followed)
    """

    lams: list
    points: list
    onsets: dict
    seeds: list
    agree: bool | None
    failed: list
    result: object = field(default=None, repr=False)
    dofs: int = 0
    seconds: float = 0.0
    slack_onset: float | None = None

    @property
    def count(self) -> int:
        """How many modes were found (each with its positive and negative state)."""
        return max((s.mode for p in self.points for s in p.states), default=0)

    def as_dict(self) -> dict:
        return dict(
            lams=self.lams,
            modes=self.count,
            points=[p.as_dict() for p in self.points],
            onsets=[
                dict(mode=m, lam_without=b[0], lam_with=b[1])
                for m, b in sorted(self.onsets.items())
            ],  # fmt: skip
            seeds=[s.as_dict() for s in self.seeds],
            seeds_agree=self.agree,
            failed=[dict(lam=lam, reason=why) for lam, why in self.failed],
            slack_onset=self.slack_onset,
            dofs=self.dofs,
            seconds=self.seconds,
        )


def _distance(u, v) -> tuple[float, int]:
    """The largest distance between a node's positions in two states [m], and that node."""
    d = np.linalg.norm((u - v).reshape(-1, 3), axis=1)
    k = int(np.argmax(d))
    return float(d[k]), k


def _grid(lams) -> list:
    """The reported pre-stretches with points added so that none is more than GRID apart."""
    out = [lams[0]]
    for a, b in zip(lams[:-1], lams[1:]):
        pieces = int(np.ceil((b - a) / GRID - 1e-9))
        out += [float(x) for x in np.linspace(a, b, pieces + 1)[1:]]
    return out


class _Solver:
    """The model's states at a λ: Newton from a guess (damped as a fallback), measured."""

    def __init__(self, built, L):
        from .measure import axis_nodes
        from .stability import mirror_map

        self.built, self.L = built, L
        self.nodes = axis_nodes(built.disc, built.lmesh, L)
        self.mirror = mirror_map(built.disc.nodes, built.lmesh.substrate_mid, L)

    def solve(self, lam, guess, damped_from=None, max_iter=40):
        """Newton from ``guess`` at ``lam``; failing that, a damped Newton from
        ``damped_from`` (when given). Returns (u, how) or raises NewtonFailure."""
        self.built.hyper.lam = lam
        try:
            u, _ = newton(self.built.problem, guess, max_iter=max_iter)
            return u, "Newton"
        except NewtonFailure:
            if damped_from is None:
                raise
        return self.descend(lam, damped_from), "damped Newton"

    def descend(self, lam, start):
        """A damped Newton from ``start`` at ``lam``: the minimum it descends to."""
        self.built.hyper.lam = lam
        u, _ = newton(self.built.problem, start, max_iter=300, patience=300, damped=True)
        return u

    def measure(self, lam, u, mode, how):
        from .measure import measure_state

        built = self.built
        built.hyper.lam = lam
        if built.problem.pairs:
            built.problem.freeze(u)
        r = measure_state(built, lam, u, 0, 1.0, self.nodes)
        return ModeState(r.state, float(r.hl_mid), float(r.hl_nodes), float(r.energy_full),
                         r.stable, r.negative_pivots, how, u, mode=mode)  # fmt: skip

    def mirrored(self, u):
        source, sign = self.mirror
        return sign * u[source]

    def positive(self, lam, state):
        """The state itself when positive, else its mirror image (measured)."""
        if state.name == "positive":
            return state
        return self.measure(lam, self.mirrored(state.u), state.mode, state.how)


def _check_design(design, scene_options):
    from .._validate import ArgumentError
    from .effects import refuse_effect

    refuse_effect(scene_options, "gravity", "the modes are seeded from the flat state, which a "
                  "weighed sheet does not have")  # fmt: skip
    if design.stack != "trilayer":
        raise ArgumentError("stack", "must be 'trilayer' for the modes (they are seeded from "
                            "the flat state, which a bilayer does not have); got "
                            f"{design.stack!r}")  # fmt: skip
    if scene_options.get("path", "auto") not in ("auto", "bifurcation"):
        raise ArgumentError("path", "must be 'auto' or 'bifurcation' for the modes (the seeds "
                            f"need the flat branch); got {scene_options['path']!r}")  # fmt: skip


@one_blas_thread
def modes(
    design,
    lams=None,
    level="quick",
    *,
    seeds: int = 2,
    refine: int = 3,
    tries: int = 3,
    seed_at=None,
    progress=None,
    **scene_options,
) -> ModesResult:
    """The stable buckled states of ``design`` (a trilayer) at the pre-stretches ``lams``: mode 1
    (the path's) and every other mode the seeds reach, each positive and negative, and the λ
    where each new mode appears (see the module's text).

    Parameters
    ----------
    design : Design
        A trilayer. ``lams`` defaults to the paper's 1.2, 1.4, ..., 2.0 up to the design's own
        pre-stretch (and that one).
    seeds : int
        How many of the flat state's unstable modes seed a search (the most unstable first).
    refine : int
        Bisections of each bracket of where a mode appears.
    seed_at : sequence of float, optional
        The pre-stretches to seed at (each moved to the nearest one on the path): all are
        seeded, and the modes found at each are added. By default the seeds go where the
        flap is well slack: half-way from where mode 1's height passes the flap's slack
        height (:func:`kiricalc.flap.flap_slack_height_of`) to the highest λ (without a
        slack flap, at the highest λ).
    tries : int
        With the default ``seed_at``: at how many pre-stretches the seeds are tried, from
        that one down the path, until one lands on a stable buckled state.
    progress : callable(str), optional
        Told each stage as it starts.
    scene_options :
        As for :func:`kiricalc.fe.verify` (not ``gravity``).

    Raises
    ------
    ValueError
        for a bilayer, a weighed sheet or a path without the flat branch.
    FESolveError
        when the path finds no buckled state at all.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.08, lam=1.75, thinning=True)
    >>> m = modes(d, lams=[1.3, 1.75])                                     # doctest: +SKIP
    >>> [(s.mode, s.name, round(s.hl_mid, 4)) for s in m.points[-1].states]  # doctest: +SKIP
    [(1, 'positive', 0.418), (1, 'negative', 0.418), (2, 'positive', 0.4146), ...]
    """
    from .._validate import ArgumentError
    from ..flap import flap_slack_height_of
    from . import verify
    from .landscape import FlatBranch

    t0 = time.perf_counter()
    _check_design(design, scene_options)
    if lams is None:
        top = float(design.lam)
        lams = sorted({x for x in PAPER_LAMS if x < top - 1e-12} | {top})
    lams = sorted(float(x) for x in lams)
    if not lams or lams[0] <= 1.0:
        raise ArgumentError("lams", f"must be pre-stretches > 1; got {lams!r}")
    if int(seeds) < 1:
        raise ArgumentError("seeds", f"must be a whole number >= 1; got {seeds!r}")
    say = progress or (lambda text: None)
    grid = _grid(lams)
    L = float(design.L)

    if str(level) in ("1", "quick") and not {"sublayers", "substrate_sublayers"} & {
        k for k, x in scene_options.items() if x is not None
    }:
        # a failed path is continued here (mode 1 by a damped Newton), not solved again on
        # the quick level's second mesh: every state is one of the same mesh
        scene_options = dict(scene_options, substrate_sublayers=1)
    say(f"path: mode 1 at {len(grid)} pre-stretches")
    try:
        result = verify(design, level=level, lams=grid, **scene_options)
        built, reached, threshold = result.built, result.states, result.threshold
        path_failed = None
    except FESolveError as err:
        if getattr(err, "built", None) is None or not err.states:
            raise
        result, built, reached, threshold = None, err.built, dict(err.states), err.threshold
        path_failed = err
    if threshold is None or threshold.lam_c is None:
        raise FESolveError("no buckling threshold below the pre-stretches asked for: the sheet "
                           "stays flat", lams[-1], 1.0, None, [])  # fmt: skip
    solver = _Solver(built, L)
    load = built.load
    if load is not None:
        load.scale = 0.0  # the imperfection picked the path's sign; the modes are solved free
    failed = []
    try:
        mode1 = {lam: u for lam, u in reached.items() if lam > threshold.lam_c}
        # mode 1 past where the path stopped: from state to state, damped where Newton fails
        done = sorted(mode1)
        for lam in [x for x in grid if x > threshold.lam_c and x not in mode1]:
            if not done or lam < done[-1]:
                continue
            prev = mode1[done[-1]]
            guess = prev if len(done) < 2 else prev + (prev - mode1[done[-2]]) * (
                (lam - done[-1]) / (done[-1] - done[-2]))  # fmt: skip
            try:
                u, _ = solver.solve(lam, guess, damped_from=prev)
            except NewtonFailure as err:
                failed.append((lam, f"mode 1 past the path's last state: {err}"))
                break
            mode1[lam] = u
            done.append(lam)
        if path_failed is not None and not failed and len(done) < len(
                [x for x in grid if x > threshold.lam_c]):  # fmt: skip
            failed.append((path_failed.lam_failed, path_failed.reason))
        buckled = sorted(mode1)
        if not buckled:
            raise FESolveError("the path found no buckled state", lams[-1], 1.0, None, [])
        states1 = {}
        for lam in buckled:
            s = solver.positive(lam, solver.measure(lam, mode1[lam], 1, "the path"))
            states1[lam] = s
            mode1[lam] = s.u

        slack = {lam: float(flap_slack_height_of(design.replace(lam=lam))) for lam in buckled}
        slack_onset = _crossing([(x, states1[x].hl_mid - slack[x]) for x in buckled])

        # the seeds' λ: as given; else where the flap is well slack (half-way from where mode
        # 1 passes the slack height to the highest λ), or the highest λ; where no seed lands
        # on a stable buckled state (the damped descent fails), the path's next λ below
        starts = _seed_lams(seed_at, buckled, slack_onset, tries)
        by_mode = {1: states1}
        onsets, seed_records, landed = {}, [], {}
        flat = None
        for at in starts:
            if seed_at is None and any(r.mode is not None for r in seed_records):
                break
            say(f"seeds: the flat state's unstable modes at lambda = {at:g}")
            if flat is None or flat.lam > at:
                flat = FlatBranch(built, threshold, L)
            flat.at(at)
            known = {m: st[at] for m, st in by_mode.items() if at in st}
            records, new = _seed(solver, built, flat.u, at, seeds, known, max(by_mode) + 1,
                                 landed, L, say)  # fmt: skip
            seed_records += records
            for mode in new:
                say(f"mode {mode}: followed down and up from lambda = {at:g}")
                states_m, onsets[mode] = _follow_mode(
                    solver,
                    at,
                    known[mode],
                    mode,
                    mode1,
                    buckled,
                    grid,
                    threshold.lam_c,
                    L,
                    refine,
                )
                by_mode[mode] = states_m
        agree = None
        if any(len(v) > 1 for v in landed.values()):
            agree = all(
                abs(e - v[0][0]) <= 1e-9 * abs(v[0][0]) and abs(h - v[0][1]) <= 1e-6
                for v in landed.values()
                for e, h in v
            )
    finally:
        if load is not None:
            load.scale = 1.0
    points = []
    for lam in [x for x in lams if any(x in by_mode[m] for m in by_mode)]:
        states, apart, where = [], {}, {}
        for mode in sorted(by_mode):
            s = by_mode[mode].get(lam)
            if s is None:
                continue
            mirrored = solver.measure(lam, solver.mirrored(s.u), mode, "mirror image (no solve)")
            states += [s, mirrored]
            if mode > 1 and lam in states1:
                d, k = _distance(s.u, states1[lam].u)
                apart[mode], where[mode] = d, tuple(float(c) for c in built.disc.nodes[:, k])
        points.append(ModesPoint(lam, states, apart, where, slack.get(lam)))
    return ModesResult(
        lams,
        points,
        onsets,
        seed_records,
        agree,
        failed,
        result,
        built.problem.unknowns,
        time.perf_counter() - t0,
        slack_onset,
    )


def _seed(solver, built, flat_u, lam, count, found, first_new, landed, L, say):
    """Seed from the flat state ``flat_u`` at ``lam`` along its ``count`` most unstable modes.
    Each stable landing is one of the modes ``found`` there (mode -> positive state), or a new
    one, numbered from ``first_new`` and added to ``found``; ``landed`` collects each mode's
    landings ((mode, λ) -> [(energy, H/L)]). Returns the :class:`Seed` records and the new
    modes' numbers."""
    from .stability import unstable_modes

    built.hyper.lam = lam
    values, vectors = unstable_modes(built.problem, flat_u, count)
    records, new = [], []
    for i, (value, phi) in enumerate(zip(values, vectors)):
        phi = phi / np.abs(phi.reshape(-1, 3)[:, 2]).max()
        a = L / 16
        while not np.isfinite(built.problem.energy(flat_u + a * phi)) and a > 1e-6 * L:
            a /= 2
        say(f"seed {i}: unstable mode {i} (eigenvalue {value:.4g}), amplitude {a:.3g} m")
        try:
            u = solver.descend(lam, flat_u + a * phi)
        except NewtonFailure as err:
            records.append(Seed(lam, i, float(value), a, None, note=f"no state: {err}"))
            continue
        s = solver.measure(lam, u, 0, f"seed {i} (damped Newton)")
        if not s.stable or s.hl_mid * L < 0.5 * built.thickness:
            what = "a saddle" if not s.stable else "the flat state"
            records.append(Seed(lam, i, float(value), a, None, s.name, s.hl_mid, s.energy,
                                f"landed on {what}"))  # fmt: skip
            continue
        s = solver.positive(lam, s)
        mode = next((m for m, f in found.items() if _distance(s.u, f.u)[0] < 1e-3 * L), None)
        if mode is None:
            mode = max([first_new - 1, *found]) + 1
            s.mode = mode
            found[mode] = s
            new.append(mode)
        first = (mode, lam) not in landed
        landed.setdefault((mode, lam), []).append((s.energy, s.hl_mid))
        note = (
            "a new mode" if mode in new and first else f"mode {mode}" + ("" if first else " again")
        )
        records.append(Seed(lam, i, float(value), a, mode, s.name, s.hl_mid, s.energy, note))
    return records, new


def _seed_lams(seed_at, buckled, slack_onset, tries):
    """The λ to seed at, in order: each of ``seed_at`` moved to the path's nearest λ; else the
    path's λ nearest half-way from ``slack_onset`` (or from the lowest λ) to the highest one,
    then the next ones below it, ``tries`` in all."""
    if seed_at is not None:
        return sorted({min(buckled, key=lambda x: abs(x - float(a))) for a in seed_at},
                      reverse=True)  # fmt: skip
    top = buckled[-1]
    aim = top if slack_onset is None else 0.5 * (slack_onset + top)
    first = min(buckled, key=lambda x: abs(x - aim))
    return [x for x in reversed(buckled) if x <= first][: int(tries)]


def _follow_mode(solver, at, state, mode, mode1, buckled, grid, lam_c, L, refine):
    """Mode ``mode``, standing at ``at`` as ``state``, followed down in λ until it falls onto
    mode 1 (``mode1``: λ -> its state, filled in below the path's λ as needed) and up through
    the ``grid`` above ``at``. Returns (λ -> its positive state, the bracket of where it
    appears, bisected ``refine`` times; None when it stands down to λ_c)."""
    states_m = {at: state}
    # below the lowest λ asked for, on down towards λ_c (mode 1 there by Newton)
    below = [float(x) for x in np.arange(buckled[0] - GRID, lam_c, -GRID)]
    last, prev, bracket = at, None, None
    for lam in [x for x in reversed(buckled) if x < at] + below:
        if lam not in mode1:
            try:
                mode1[lam], _ = solver.solve(lam, mode1[min(mode1)])
            except NewtonFailure:
                break
        s = _follow(solver, states_m, last, prev, lam, mode, mode1[lam], L)
        if s is None:
            # a whole step may jump off the mode: bisect towards λ, and where every midpoint
            # stands, step onto λ from the last of them before concluding
            lo, hi, near = _bisect(solver, (lam, last), states_m, mode1, mode, L, refine)
            if lo == lam:
                s = _follow(solver, {hi: near}, hi, None, lam, mode, mode1[lam], L)
            if s is None:
                bracket = (lo, hi)
                break
            prev = None
        else:
            prev = last
        states_m[lam] = s
        last = lam
    # and up, past where mode 1 stopped (a damped Newton where Newton fails; compared with
    # mode 1 where it is known)
    last, prev = at, None
    for lam in [x for x in grid if x > at]:
        s = _follow(solver, states_m, last, prev, lam, mode, mode1.get(lam), L, damped=True)
        if s is None:
            break
        states_m[lam] = s
        prev, last = last, lam
    return states_m, bracket


def _crossing(differences):
    """The first λ where the (λ, difference) pairs cross from <= 0 to > 0, interpolated
    linearly; None when they do not (or are > 0 from the first)."""
    for (a, da), (b, db) in zip(differences[:-1], differences[1:]):
        if da <= 0 < db:
            return a + (b - a) * (-da) / (db - da)
    return None


def _follow(solver, states_m, last, prev, lam, mode, u1, L, damped=False):
    """Mode ``mode`` at ``lam`` by Newton from its states at ``last`` (and ``prev``: a secant;
    with ``damped``, a damped Newton from the last state where Newton fails), or None when it
    falls onto mode 1 (``u1`` there; None: mode 1 is not known there), fails or is no minimum.
    """
    u = states_m[last].u
    guess = u if prev is None else u + (u - states_m[prev].u) * (lam - last) / (last - prev)
    try:
        x, how = solver.solve(lam, guess, damped_from=u if damped else None)
    except NewtonFailure:
        try:
            x, how = solver.solve(lam, u)
        except NewtonFailure:
            return None
    if u1 is not None and _distance(x, u1)[0] < 1e-3 * L:
        return None
    s = solver.positive(lam, solver.measure(lam, x, mode, f"followed from lambda = {last:g}"))
    return s if s.stable else None


def _bisect(solver, bracket, states_m, mode1, mode, L, refine):
    """Narrow (λ without the mode, λ with it) by ``refine`` bisections; mode 1 at each midpoint
    by Newton from its nearest state. Returns (lo, hi, the mode's state at hi)."""
    lo, hi = bracket
    states_m = dict(states_m)  # the bisection's states carry it on but are not reported
    for _ in range(int(refine)):
        mid = 0.5 * (lo + hi)
        near = min(mode1, key=lambda x: abs(x - mid))
        try:
            u1, _ = solver.solve(mid, mode1[near])
        except NewtonFailure:
            break
        s = _follow(solver, states_m, hi, None, mid, mode, u1, L)
        if s is None:
            lo = mid
        else:
            hi = mid
            states_m[mid] = s
    return lo, hi, states_m[hi]
