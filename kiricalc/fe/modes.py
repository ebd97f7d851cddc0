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
by the path-following engine (:mod:`kiricalc.fe.solve.engine`), in pseudo-arclength steps in
λ, down until it ends: it **appears** at that event, located to ``onset_tol`` in λ. Generically
the event is a limit point, where λ turns back and the mode meets a saddle branch (a
saddle-node); a bifurcation (its tangent losing definiteness without a turn of λ) ends it too.
It is also followed up in λ through the asked pre-stretches, until it ends or they do. Where
the path from the flat sheet stops short of the highest λ, mode 1 is continued from its last
state by the engine's natural steps in λ, and where a step cannot go on, a damped descent
finds the state the sheet falls into.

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

__all__ = ["ModeState", "ModesPoint", "Seed", "Onset", "ModesResult", "modes", "PAPER_LAMS"]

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
class Onset:
    """Where a mode appears: followed down in λ by arclength, it ends at ``lam`` (located to
    ``tol``) at a ``kind`` of event: a "limit point" (it meets a saddle branch and both end,
    the fold of a saddle-node) or a "bifurcation" (its tangent loses definiteness without a
    turn of λ). Below ``lam`` the mode does not exist; above it, it is a stable state."""

    lam: float
    kind: str
    tol: float

    @property
    def bracket(self) -> tuple[float, float]:
        """(a λ without the mode, a λ with it)."""
        return (self.lam - self.tol, self.lam + self.tol)


@dataclass
class ModesResult:
    """The modes of a design over the pre-stretches ``lams``.

    points : one :class:`ModesPoint` per λ reached; onsets : mode -> its :class:`Onset`, where
    it appears (None: it stands down to λ_c); seeds : the :class:`Seed` s; agree : whether the seeds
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
                dict(mode=m, lam_onset=None, kind=None, lam_without=None, lam_with=None)
                if o is None
                else dict(
                    mode=m,
                    lam_onset=o.lam,
                    kind=o.kind,
                    lam_without=o.bracket[0],
                    lam_with=o.bracket[1],
                )  # fmt: skip
                for m, o in sorted(self.onsets.items())
            ],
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


class _Model:
    """The model at a λ: its equilibrium as an engine :class:`System` (the pre-stretch as the
    parameter), the damped descent of a seed, and measured states with their mirror images."""

    def __init__(self, built, L):
        from .measure import axis_nodes
        from .solve.adapter import ProblemSystem
        from .stability import mirror_map

        self.built, self.L = built, L
        self.nodes = axis_nodes(built.disc, built.lmesh, L)
        self.mirror = mirror_map(built.disc.nodes, built.lmesh.substrate_mid, L)

        def set_lam(lam):
            built.hyper.lam = lam

        self.system = ProblemSystem(built.problem, set_lam)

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
        from .stability import mirror_image

        return mirror_image(self.mirror, u)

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
    onset_tol: float = 1e-5,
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
    onset_tol : float
        How closely (in λ) the λ where each mode appears is located.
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
    if not 0 < float(onset_tol) < 0.01:
        raise ArgumentError("onset_tol", f"must lie in (0, 0.01); got {onset_tol!r}")
    if int(seeds) < 1:
        raise ArgumentError("seeds", f"must be a whole number >= 1; got {seeds!r}")
    say = progress or (lambda text: None)
    grid = _grid(lams)
    L = float(design.L)

    if str(level) in ("1", "quick") and not {"sublayers", "substrate_sublayers"} & {
        k for k, x in scene_options.items() if x is not None
    }:
        # a failed path is continued here (mode 1 by a damped Newton), not solved again on
        # the quick level's second mesh: every state is one of the same mesh, the level's own
        from .scene import Scene

        own = Scene.from_design(design, level=1, **scene_options).mesh_plan()
        scene_options = dict(scene_options, substrate_sublayers=own.substrate_sublayers)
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
    model = _Model(built, L)
    load = built.load
    if load is not None:
        load.scale = 0.0  # the imperfection picked the path's sign; the modes are solved free
    failed = []
    try:
        mode1 = {lam: u for lam, u in reached.items() if lam > threshold.lam_c}
        # mode 1 past where the path stopped: the engine's natural steps in λ from its last
        # state, jumping by a damped descent where a step cannot go on
        above = [x for x in grid if x > max(mode1, default=np.inf)]
        if above:
            top = max(mode1)
            more, why = _mode1_beyond(model, top, mode1[top], above)
            mode1.update(more)
            if why is not None:
                failed.append((why[0], f"mode 1 past the path's last state: {why[1]}"))
        if path_failed is not None and not failed and len(mode1) < len(
                [x for x in grid if x > threshold.lam_c]):  # fmt: skip
            failed.append((path_failed.lam_failed, path_failed.reason))
        buckled = sorted(mode1)
        if not buckled:
            raise FESolveError("the path found no buckled state", lams[-1], 1.0, None, [])
        states1 = {}
        for lam in buckled:
            s = model.positive(lam, model.measure(lam, mode1[lam], 1, "the path"))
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
            records, new = _seed(model, built, flat.u, at, seeds, known, max(by_mode) + 1,
                                 landed, L, say)  # fmt: skip
            seed_records += records
            for mode in new:
                say(f"mode {mode}: followed down and up from lambda = {at:g}")
                states_m, onsets[mode] = _follow_mode(
                    model, at, known[mode], mode, grid, threshold.lam_c, L, onset_tol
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
            mirrored = model.measure(lam, model.mirrored(s.u), mode, "mirror image (no solve)")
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


def _seed(model, built, flat_u, lam, count, found, first_new, landed, L, say):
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
            u = model.descend(lam, flat_u + a * phi)
        except NewtonFailure as err:
            records.append(Seed(lam, i, float(value), a, None, note=f"no state: {err}"))
            continue
        s = model.measure(lam, u, 0, f"seed {i} (damped Newton)")
        if not s.stable or s.hl_mid * L < 0.5 * built.thickness:
            what = "a saddle" if not s.stable else "the flat state"
            records.append(Seed(lam, i, float(value), a, None, s.name, s.hl_mid, s.energy,
                                f"landed on {what}"))  # fmt: skip
            continue
        s = model.positive(lam, s)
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


def _mode1_beyond(model, lam0, u0, lams):
    """Mode 1 from its state ``u0`` at ``lam0`` up through ``lams``: the engine's natural steps
    in λ, a damped descent where a step cannot go on (the state the sheet falls into). Returns
    (λ -> state, None) or, where the path fails, the states reached and (λ, why)."""
    from .solve.engine import PathFailure, PathOptions, follow
    from .solve.strategies import Damped, ProblemNewton

    system = model.system
    options = PathOptions(method="natural", predictor="tangent2", step=GRID, max_step=GRID,
                          min_step=GRID / 64, events=False, reuse=1e-6,
                          jump_step=GRID / 4)  # fmt: skip
    states = {}

    def keep(state):
        if state.kind == "target" or state.p == lams[-1]:
            states[float(state.p)] = system.u(state.x)

    try:
        follow(system, system.q(u0), lam0, p_end=lams[-1], targets=lams[:-1], options=options,
               strategy=ProblemNewton(max_iter=40), on_state=keep,
               jump=Damped(max_iter=300))  # fmt: skip
    except PathFailure as err:
        return states, (float(err.p_failed), err.reason)
    return states, None


def _follow_mode(model, at, state, mode, lams, lam_c, L, tol):
    """Mode ``mode``, standing at ``at`` as ``state``, followed by the engine's pseudo-arclength
    continuation in λ: down until it ends (a limit point or a bifurcation: its
    :class:`Onset`) or reaches λ_c, and up through the ``lams`` above ``at`` until it ends or
    the grid does. Returns (λ -> its positive state at each of ``lams`` it stands at, the
    onset; None when it stands down to λ_c)."""
    from .solve.engine import PathFailure, PathOptions, follow
    from .solve.strategies import ProblemNewton

    system = model.system
    # the arclength in metres: the unknowns' rms displacement and L times λ's change, so that
    # a step of GRID·L is one grid spacing where the path moves along λ
    options = PathOptions(method="arclength", step=GRID * L, max_step=GRID * L,
                          min_step=1e-5 * GRID * L, theta=L, max_iter=25, easy=4, hard=10,
                          event_tol=tol, reuse=1e-6, max_turns=1)  # fmt: skip
    strategy = ProblemNewton(max_iter=25)
    states_m, onset = {at: state}, None

    def ended(s):
        return s.kind != "start" and s.negative not in (0, None)

    for direction, goals, end in (
        (-1.0, [x for x in reversed(lams) if lam_c < x < at], lam_c + tol),
        (1.0, [x for x in lams if x > at], None),
    ):
        if direction > 0 and not goals:
            continue
        p_end = goals[-1] if end is None else end
        targets = goals if end is not None else goals[:-1]
        try:
            path = follow(system, system.q(state.u), at, p_end=p_end, targets=targets,
                          options=options, strategy=strategy, direction=direction,
                          stop=ended)  # fmt: skip
        except PathFailure as err:
            path = err.path
        if direction < 0 and path.events:
            first = path.events[0]
            onset = Onset(float(first.p), first.kind, tol)
        for s in path.states:
            lam = float(s.p)
            if s.kind != "target" and lam != p_end or lam not in lams:
                continue
            if onset is not None and lam < onset.lam:
                continue  # past the end of the mode: the saddle branch it met
            m = model.measure(lam, system.u(s.x), mode, f"followed from lambda = {at:g}")
            if not m.stable:
                break
            states_m[lam] = model.positive(lam, m)
    return states_m, onset


def _crossing(differences):
    """The first λ where the (λ, difference) pairs cross from <= 0 to > 0, interpolated
    linearly; None when they do not (or are > 0 from the first)."""
    for (a, da), (b, db) in zip(differences[:-1], differences[1:]):
        if da <= 0 < db:
            return a + (b - a) * (-da) / (db - da)
    return None
