"""Snap-through: pushing the positive state into the negative one, under displacement control.

The actuator holds the mean height δ of a patch on each arm relative to the sheet's centre
(which the constraints hold in z), like the pins of one pusher: at the arm's end ("apex": the
apex pushed relative to the arm tips) or half-way along it ("arms", the paper's four points),
each patch the nodes within L/24 of that point through the stack. Each pin is a stiff spring
½ k (c − δ)² on its patch's mean vertical displacement c
(:class:`kiricalc.fe.springs.HeightSpring`), k about a thousand times the sheet's own
stiffness for it, so its force −k (c − δ) and the prescribed δ differ from exact displacement
control by that force over k; the force F is the pins' sum, and it spreads over each patch (a
push on one node would fold the soft substrate under it before the sheet snaps).

The path is followed by the engine (:mod:`kiricalc.fe.solve.engine`) in δ, from the positive
state's own value to its mirror image's: pseudo-arclength steps, each solved at the next δ of
an equal grid (``steps`` intervals) wherever the path moves along δ, so that the curve has a
state at each of those δ. Displacement control passes the force's limit points (the curve has
a stretch of negative stiffness between the peak force and the unstable equilibrium at
F = 0), which force control could not; where δ itself turns back (a local snap-back, a flap of
bare substrate), the arclength steps follow it round, and the engine reports the limit points.
Where even that fails (a turn too sharp to follow), the sheet jumps: a damped Newton descent
at a quarter-step further δ finds the state it lands in (``jumps``, with the energy released).
At the end the actuator is released and the sheet settles into its negative state; both end
states are reported free (``states``: H/L, energy, stability by the free tangent's inertia).

The model keeps the simulated part's mirror planes (an eighth of the cross by default): the path
is the symmetric one, and ``SnapResult.symmetric_path`` says so. Each state's inertia with the
pins holding it is recorded: a negative eigenvalue would mark a bifurcation of the controlled
path into a mode the simulated part admits. The quarter (``symmetry_model="quarter"``) or the
whole sheet (without the ``symmetry`` effect) admit modes that break the eighth's mirrors, so a
snap there tells whether the symmetric path is the one the sheet takes.

The work ∫ F dδ along the curve equals the change of the total energy (strain energy and the
actuator spring's) between its ends: the test of the curve.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .effects import refuse_effect
from .measure import axis_nodes
from .solve import FESolveError, NewtonFailure, newton, snap_budget
from .solve.adapter import ProblemSystem
from .solve.engine import PathFailure, PathOptions, follow, switch_branch
from .solve.strategies import Damped, ProblemNewton
from .springs import HeightSpring, patch_nodes, volume_shares
from .threads import one_blas_thread

__all__ = ["SnapResult", "snap", "ACTUATIONS", "actuated_patches"]

ACTUATIONS = ("apex", "arms")


@dataclass
class SnapResult:
    """The snap-through curve of one design.

    displacement : δ, the actuated patch's prescribed mean height relative to the centre [m];
    force : the actuator's force on the whole structure, upward positive [N]; energy : the
    strain energy of the whole structure [J]; hl_mid : H/L along the path; peak_force : the
    largest pushing (downward) force [N] and ``snap_displacement`` where it acts [m];
    barrier : the highest strain energy along the path minus the positive state's [J];
    unstable : the equilibrium between the states where the force changes sign (δ, energy);
    work, energy_change : ∫ F dδ (trapezoids) and the total energy's change between the ends
    [J]; work_error : the largest gap between the two along the curve, over the total energy's
    rise (the barrier's size) [-], the jumps' released energy counted; jumps : the steps where
    the sheet jumps at (nearly) fixed δ to a state of lower energy, a local snap the
    displacement control cannot follow: each with its
    ``displacement`` [m], the energy it ``released`` [J] (dissipated, in a real sheet) and
    the point (x, y, z) of the flat mesh that moved most in it, ``at`` [m]; negative_pivots :
    each state's negative eigenvalues of the tangent with the actuator (``controlled_stable``:
    all none)
    """

    actuation: str
    lam: float
    displacement: list
    force: list
    energy: list
    hl_mid: list
    peak_force: float
    snap_displacement: float
    barrier: float
    unstable: dict | None
    work: float
    energy_change: float
    work_error: float
    symmetric_path: bool
    seconds: float
    result: object = field(default=None, repr=False)
    jumps: list = field(default_factory=list)
    negative_pivots: list = field(default_factory=list)
    path_states: list = field(default_factory=list, repr=False)  # each state's dofs
    states: list = field(default_factory=list)  # the two stable end states (records)
    events: list = field(default_factory=list)  # the path's limit points and bifurcations
    factorizations: int = 0
    symmetry: str = "eighth"  # the part simulated
    symmetry_breaking: dict | None = None  # the path that leaves at a bifurcation, if any

    def write_vtu(self, path: str) -> list:
        """Write every state of the curve for ParaView: state i to ``path``
        with ``.vtu`` replaced by ``_iii.vtu``, and ``path`` with ``.pvd`` as the collection
        that lists them with the displacement δ [m] as their time. Returns the files written,
        the collection last."""
        from pathlib import Path

        from .results import write_vtu_fields

        base = Path(path)
        stem = base.with_suffix("") if base.suffix == ".vtu" else base
        disc = self.result.built.disc
        written, rows = [], []
        for i, (d, u) in enumerate(zip(self.displacement, self.path_states)):
            out = stem.parent / f"{stem.name}_{i:03d}.vtu"
            write_vtu_fields(disc, str(out), displacement=u)
            written.append(str(out))
            rows.append(f'    <DataSet timestep="{d!r}" part="0" file="{out.name}"/>')
        collection = stem.with_suffix(".pvd")
        collection.write_text(
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
            "  <Collection>\n" + "\n".join(rows) + "\n  </Collection>\n</VTKFile>\n"
        )
        return written + [str(collection)]

    @property
    def controlled_stable(self) -> bool | None:
        """Whether every state of the curve is stable with the actuator holding it (no negative
        eigenvalue of the tangent with the actuator's spring; None: not known). A state that is
        not lies past a bifurcation of the controlled path: the sheet would leave it, by a mode
        the simulated part admits."""
        if any(p is None for p in self.negative_pivots):
            return None
        return all(p == 0 for p in self.negative_pivots)

    def as_dict(self) -> dict:
        return dict(actuation=self.actuation, lam=self.lam,
                    curve=dict(displacement=self.displacement, force=self.force,
                               energy=self.energy, hl_mid=self.hl_mid,
                               negative_pivots=self.negative_pivots),
                    controlled_stable=self.controlled_stable,
                    peak_force=self.peak_force, snap_displacement=self.snap_displacement,
                    barrier=self.barrier, unstable=self.unstable, work=self.work,
                    energy_change=self.energy_change, work_error=self.work_error,
                    jumps=self.jumps, states=self.states, events=self.events,
                    factorizations=self.factorizations,
                    symmetric_path=self.symmetric_path, symmetry=self.symmetry,
                    symmetry_breaking=self.symmetry_breaking,
                    effects=sorted(self.result.scene.effects),
                    seconds=self.seconds)  # fmt: skip


def actuated_patches(built, actuation: str, L: float, nodes, radius: float | None = None):
    """The patches the actuator pushes, one per arm of the cross inside the simulated part (the
    eighth holds one, the quarter two, the whole four): the nodes within ``radius`` (default
    L/24, the cross's arm half-width) of the arm's end ("apex") or of the point half-way along it
    ("arms"), through the stack; ``nodes`` are :func:`axis_nodes`'."""
    _, _, axis_end = nodes
    X = built.disc.nodes
    reach = float(X[0, axis_end]) * (1.0 if actuation == "apex" else 0.5)
    radius = L / 24.0 if radius is None else radius
    patches = []
    for cx, cy in ((reach, 0.0), (0.0, reach), (-reach, 0.0), (0.0, -reach)):
        if np.min(np.hypot(X[0] - cx, X[1] - cy)) <= radius:
            patches.append(patch_nodes(built.disc, (cx, cy), radius))
    return patches


@one_blas_thread
def snap(design, actuation: str = "apex", steps: int = 40, level="quick", lam=None,
         max_halvings: int = 6, newton_iter: int = 25, **scene_options) -> SnapResult:  # fmt: skip
    """The snap-through curve of ``design`` at its pre-stretch (or ``lam``): the positive
    state pushed into the negative one under displacement control (see the module's text).

    ``max_halvings`` bounds how far a step is cut (to 2^-max_halvings of the first) before
    the sheet is taken to jump; ``newton_iter`` is each corrector's iterations.

    Raises
    ------
    FESolveError
        when the positive state is not buckled, or the path fails and the jump finds no stable
        state; its ``curve`` holds the converged part (displacement, force, energy, hl_mid).
    """
    import time

    from .._validate import ArgumentError
    from . import verify

    if actuation not in ACTUATIONS:
        raise ArgumentError("actuation", f"must be one of {ACTUATIONS}; got {actuation!r}")
    if int(steps) != steps or steps < 4:
        raise ArgumentError("steps", f"must be a whole number >= 4; got {steps!r}")
    refuse_effect(scene_options, "gravity", "the snap's actuator pushes relative to the "
                  "centre, which the weight's mount lets move (not modelled)")  # fmt: skip
    t0 = time.perf_counter()
    lams = None if lam is None else [float(lam)]
    result = verify(design, level=level, lams=lams, **scene_options)
    x = result.results[-1]
    lam = x.lam
    if x.state != "positive":
        raise FESolveError(f"the sheet is {x.state} at this pre-stretch: nothing to snap", lam,
                           lam, result.states[lam], result.path)  # fmt: skip
    built = result.built
    L = float(design.L)
    nodes = axis_nodes(built.disc, built.lmesh, L)
    patches = actuated_patches(built, actuation, L, nodes)
    problem = built.problem
    built.hyper.lam = lam
    if built.load is not None:
        built.load.scale = 0.0  # no imperfection on the snap
    u = result.states[lam]
    # one stiff spring a patch (the pins of one pusher), each a thousand times the sheet's own
    # stiffness for that patch's mean height (the tangent's quadratic form on its weights)
    _, K = problem.residual_tangent(u)
    actuators = []
    for patch in patches:
        dofs, w = 3 * patch + 2, volume_shares(built.disc, patch)
        wq = np.zeros(problem.unknowns)
        np.add.at(wq, problem.index[dofs], w)
        actuators.append(HeightSpring(dofs, w, 1e3 * float(wq @ (K @ wq)), len(u),
                                      name="actuator"))  # fmt: skip
    start = float(np.mean([a.mean_displacement(u) for a in actuators]))
    for a in actuators:
        a.target = start
    problem.terms.extend(actuators)
    problem.assembled["actuator"] = 0
    problem.factored_state = None  # the last factor is of the tangent without the pins

    def push_force(state):
        return sum(a.force(state) for a in actuators)

    copies = built.pattern.copies
    mid = nodes[0]

    def set_target(delta):
        for a in actuators:
            a.target = delta

    system = ProblemSystem(problem, set_target)
    design_t_k = float(design.kirigami.thickness)
    f0 = problem.linear.factorizations
    grid = np.linspace(start, -start, int(steps) + 1)
    spacing = abs(grid[1] - grid[0])
    # the step is in the path's arclength (rms displacement and δ together, in m): a step
    # of 1.5 spacings reaches the next δ of the grid wherever the path moves along δ, and is
    # solved there at fixed δ; near a limit point of δ (a local snap) it steps in s instead
    options = PathOptions(method="arclength", step=1.5 * spacing, max_step=4 * spacing,
                          min_step=1.5 * spacing / 2.0**max_halvings, max_iter=newton_iter,
                          event_tol=1e-6 * spacing, easy=4, hard=10,
                          jump_step=0.25 * spacing, reuse=1e-6, max_turns=2)  # fmt: skip
    strategy = ProblemNewton(max_iter=newton_iter)
    curve = dict(displacement=[], force=[], energy=[], hl_mid=[], negative_pivots=[],
                 total=[])  # fmt: skip
    path_states = []  # each state's displacement (dofs), for the VTU series

    def record(state):
        system.set_parameter(state.p)  # the engine may have solved elsewhere since (an event)
        u_ = system.u(state.x)
        hl, strain = _height_and_strain(built, u_, mid, L)
        curve["displacement"].append(float(state.p))
        curve["force"].append(copies * push_force(u_))
        curve["energy"].append(strain)
        curve["hl_mid"].append(hl)
        # stable under the actuator's control: no negative eigenvalue of the tangent with its
        # springs (the engine factors it at every state)
        curve["negative_pivots"].append(state.negative)
        # the total potential (strain, contact, actuator): its change is the work
        curve["total"].append(copies * float(state.energy))
        path_states.append(u_)

    try:
        jump = Damped(max_iter=12 * newton_iter, max_move=0.25 * design_t_k)

        def push_through(opts):
            return follow(system, system.q(u), start, p_end=-start, targets=grid[1:-1].tolist(),
                          options=opts, strategy=strategy, direction=-1.0, on_state=record,
                          jump=jump)  # fmt: skip

        try:
            try:
                path = push_through(options)
            except PathFailure as failure:
                if failure.kind != "loop":
                    raise
                # round its limit points the path circles a closed loop (the 80 mm cross at
                # 1.6 does): under displacement control the sheet snaps at the first, so the
                # path is followed again by steps in the push that jump
                for key in curve:
                    curve[key].clear()
                path_states.clear()
                path = push_through(
                    dataclasses.replace(
                        options, method="natural", step=spacing, max_step=spacing, max_turns=None
                    )
                )
        except PathFailure as failure:
            err = FESolveError(
                f"snap: the path from delta = {failure.last.p:.6g} m failed ({failure.reason})",
                lam, lam, system.u(failure.last.x), result.path,
            )  # fmt: skip
            err.curve = {k_: v for k_, v in curve.items() if k_ != "total"}
            raise err from None
        breaking = None
        forks = [e for e in path.events if e.kind == "bifurcation"]
        if forks:
            breaking = _broken_path(system, forks[0], path, options, -start, spacing, copies,
                                    push_force, built, mid, L)  # fmt: skip
        events = []
        for e in path.events:
            set_target(e.p)
            events.append(dict(kind=e.kind, displacement=float(e.p), negative_pivots=list(
                e.negative), force=copies * push_force(system.u(e.state.x))))  # fmt: skip
        # where the sheet moved most in each step (where a jump would happen)
        moved = [int(np.argmax(np.linalg.norm((b_ - a_).reshape(-1, 3), axis=1)))
                 for a_, b_ in zip(path_states[:-1], path_states[1:])]  # fmt: skip
        factorizations = problem.linear.factorizations - f0
    finally:
        for a in actuators:
            problem.terms.remove(a)
        problem.factored_state = None  # its last factor held the pins
        if built.load is not None:
            built.load.scale = 1.0
    # the two stable states at the ends, the actuator released: the positive one the check
    # found, and the state the pushed-through sheet settles into
    ends = [_end_state(built, u, mid, L, "positive")]
    try:
        u_end, _ = newton(problem, path_states[-1], max_iter=snap_budget(newton_iter))
    except NewtonFailure as failure:
        raise FESolveError(f"snap: the released end state does not converge ({failure})", lam,
                           lam, path_states[-1], result.path) from None  # fmt: skip
    ends.append(_end_state(built, u_end, mid, L, "negative"))
    d, F, E = (np.array(curve[k_]) for k_ in ("displacement", "force", "energy"))
    # ∫ F dδ by the trapezoid rule, against the total energy's change
    steps_work = np.r_[0.0, np.cumsum(0.5 * (F[1:] + F[:-1]) * np.diff(d))]
    total = np.array(curve["total"])
    work, change = float(steps_work[-1]), float(total[-1] - total[0])
    # the identity along the whole curve, against the barrier's size; a step whose work falls
    # short of its energy change by more than 1 % of that is a jump, its gap the energy released
    scale = max(float(total.max() - total[0]), 1e-300)
    gap = np.diff(steps_work) - np.diff(total)
    jumped = np.flatnonzero(gap > 0.01 * scale)
    X = built.disc.nodes
    jumps = [dict(displacement=float(d[j + 1]), released=float(gap[j]),
                  at=[float(c) for c in X[:, moved[j]]]) for j in jumped]  # fmt: skip
    released = np.r_[0.0, np.cumsum(np.where(gap > 0.01 * scale, gap, 0.0))]
    work_error = float(np.max(np.abs(steps_work - released - (total - total[0]))) / scale)
    push = int(np.argmin(F))  # the largest downward force
    unstable = None
    sign = np.flatnonzero(np.diff(np.sign(F[push:])) != 0)
    if len(sign):
        j = push + int(sign[0])
        t = F[j] / (F[j] - F[j + 1])
        unstable = dict(displacement=float(d[j] + t * (d[j + 1] - d[j])),
                        energy=float(E[j] + t * (E[j + 1] - E[j])))  # fmt: skip
    if breaking is not None:
        breaking["lower"] = bool(breaking["barrier"] < float(E.max() - E[0]) * (1 - 1e-9))
    return SnapResult(
        actuation, lam, d.tolist(), F.tolist(), E.tolist(), curve["hl_mid"],
        float(-F[push]), float(d[push]), float(E.max() - E[0]), unstable, work, change,
        work_error, built.pattern.model != "full", time.perf_counter() - t0, result, jumps,
        curve["negative_pivots"], path_states, ends, events, factorizations,
        built.pattern.model, breaking,
    )  # fmt: skip


def _broken_path(system, fork, path, options, end, spacing, copies, push_force, built, mid, L):
    """The path that leaves the symmetric one at its bifurcation ``fork`` along the critical
    mode (which breaks a mirror plane the simulated part does not hold), followed to the push
    ``end``: its barrier and peak push over the symmetric path's states before the fork and its
    own; None where the switch does not converge."""
    try:
        branch = switch_branch(system, fork, spacing, options=options, p_end=end)
    except PathFailure:
        return None
    before = [s for s in path.states if (s.p - fork.p) * (path.states[0].p - fork.p) > 0]
    energies, pushes = [], []
    for s in before + branch.states:
        system.set_parameter(s.p)
        u_ = system.u(s.x)
        energies.append(_height_and_strain(built, u_, mid, L)[1])
        pushes.append(-copies * push_force(u_))
    return dict(bifurcation_at=float(fork.p), barrier=max(energies) - energies[0],
                peak_force=max(pushes), reached=float(branch.last.p),
                states=len(branch.states))  # fmt: skip


def _height_and_strain(built, u, mid, L: float) -> tuple[float, float]:
    """H/L of the state ``u`` at the substrate's mid-surface (nodes ``mid``) and the strain
    energy of the whole sheet [J]."""
    z = built.disc.nodes[2, mid] + u.reshape(-1, 3)[mid, 2]
    strain = float(sum(built.hyper.energy_by_layer(u).values())) * built.pattern.copies
    return float(np.ptp(z)) / L, strain


def _end_state(built, u, mid, L: float, sign: str) -> dict:
    """A free state's record: H/L at the mid-surface, strain energy of the whole sheet [J],
    stable (no negative pivot of the free tangent), its sign."""
    hl, strain = _height_and_strain(built, u, mid, L)
    negative = built.problem.inertia(u)
    return dict(state=sign, hl_mid=hl, energy=strain,
                stable=None if negative is None else negative == 0)  # fmt: skip
