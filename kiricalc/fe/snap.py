"""Snap-through: pushing the positive state into the negative one, under displacement control.

The actuator holds one vertical displacement w of the sheet relative to its centre (which the
constraints hold in z): the ends of the arms on the axes ("apex": the apex pushed relative to the
arm tips), or points half-way along the arms ("arms", the paper's four points). It is a stiff
spring ½ k (u_z(p) − δ)² on that node's vertical dof, k about a thousand times the sheet's own
stiffness there, so the actuator's force F = −k (u_z(p) − δ) and the prescribed δ differ from
exact displacement control by F/k. δ goes from the positive state's own value to its mirror
image's in equal steps; each state is solved by Newton from the secant through the last two,
with the step halved where Newton fails. Displacement control passes the force's limit points
(the curve has a stretch of negative stiffness between the peak force and the unstable
equilibrium at F = 0), which force control could not.

The model keeps the simulated part's mirror planes (an eighth of the cross): the path is the
symmetric one, and a snap through an asymmetric mode, which a full model might find lower, is
not admitted; ``SnapResult.symmetric_path`` says so.

The work ∫ F dδ along the curve equals the change of the total energy (strain energy and the
actuator spring's) between its ends: the test of the curve.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .effects import refuse_effect
from .measure import axis_nodes
from .solve import FESolveError, NewtonFailure, newton, snap_budget

__all__ = ["Actuator", "SnapResult", "snap", "ACTUATIONS"]

ACTUATIONS = ("apex", "arms")


@dataclass
class Actuator:
    """A stiff spring that holds the vertical dof ``dof`` at ``target`` [m] (an energy term)."""

    dof: int
    stiffness: float  # [N/m]
    target: float = 0.0
    name: str = "actuator"

    def energy(self, u) -> float:
        g = u[self.dof] - self.target
        return 0.5 * self.stiffness * g * g

    def residual(self, u) -> np.ndarray:
        r = np.zeros(len(u))
        r[self.dof] = self.stiffness * (u[self.dof] - self.target)
        return r

    def sparse_tangent(self, u):
        from scipy.sparse import csr_matrix

        n = len(u)
        K = csr_matrix(([self.stiffness], ([self.dof], [self.dof])), shape=(n, n))
        return self.residual(u), K

    def force(self, u) -> float:
        """The force the actuator puts on the sheet, upward positive [N]."""
        return -self.stiffness * (u[self.dof] - self.target)


@dataclass
class SnapResult:
    """The snap-through curve of one design.

    displacement : δ, the actuated point's prescribed height relative to the centre [m];
    force : the actuator's force on the whole structure, upward positive [N]; energy : the
    strain energy of the whole structure [J]; hl_mid : H/L along the path; peak_force : the
    largest pushing (downward) force [N] and ``snap_displacement`` where it acts [m];
    barrier : the highest strain energy along the path minus the positive state's [J];
    unstable : the equilibrium between the states where the force changes sign (δ, energy);
    work, energy_change : ∫ F dδ (trapezoids) and the total energy's change between the ends
    [J]; work_error : the largest gap between the two along the curve, over the total energy's
    rise (the barrier's size) [-]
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

    def as_dict(self) -> dict:
        return dict(actuation=self.actuation, lam=self.lam,
                    curve=dict(displacement=self.displacement, force=self.force,
                               energy=self.energy, hl_mid=self.hl_mid),
                    peak_force=self.peak_force, snap_displacement=self.snap_displacement,
                    barrier=self.barrier, unstable=self.unstable, work=self.work,
                    energy_change=self.energy_change, work_error=self.work_error,
                    symmetric_path=self.symmetric_path,
                    seconds=self.seconds)  # fmt: skip


def _actuated_node(built, actuation: str, L: float, nodes) -> int:
    """The mid-surface node the actuator holds; ``nodes`` are :func:`axis_nodes`'."""
    mid, centre, axis_end = nodes
    if actuation == "apex":
        return axis_end
    X = built.disc.nodes
    on_axis = np.flatnonzero(mid & (np.abs(X[1]) < 1e-9 * L) & (X[0] > 0))
    half = 0.5 * X[0, axis_end]
    return int(on_axis[np.argmin(np.abs(X[0, on_axis] - half))])


def snap(design, actuation: str = "apex", steps: int = 40, level="quick", lam=None,
         max_halvings: int = 6, newton_iter: int = 25, **scene_options) -> SnapResult:  # fmt: skip
    """The snap-through curve of ``design`` at its pre-stretch (or ``lam``): the positive
    state pushed into the negative one under displacement control (see the module's text).

    Raises
    ------
    FESolveError
        when the positive state is not buckled, or a step fails even after ``max_halvings``
        halvings (Newton with ``newton_iter`` iterations a try); its ``curve`` holds the
        converged part (displacement, force, energy, hl_mid).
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
    node = _actuated_node(built, actuation, L, nodes)
    dof = 3 * node + 2
    problem = built.problem
    built.hyper.lam = lam
    if built.load is not None:
        built.load.scale = 0.0  # no imperfection on the snap
    u = result.states[lam]
    # the spring's stiffness: a thousand times the sheet's own at the actuated dof, from the
    # tangent's diagonal there (its free unknown)
    _, K = problem.residual_tangent(u)
    q = problem.index[dof]
    k = 1e3 * float(K[q, q])
    actuator = Actuator(dof, k, float(u[dof]))
    problem.terms.append(actuator)
    problem.assembled[actuator.name] = 0
    copies = built.pattern.copies
    mid = nodes[0]
    try:
        start = float(u[dof])
        deltas = list(np.linspace(start, -start, int(steps) + 1))
        curve = dict(displacement=[], force=[], energy=[], hl_mid=[], total=[])

        def record(d, state):
            xs = built.disc.nodes + state.reshape(-1, 3).T
            strain = sum(built.hyper.energy_by_layer(state).values())
            curve["displacement"].append(float(d))
            curve["force"].append(copies * actuator.force(state))
            curve["energy"].append(copies * float(strain))
            curve["hl_mid"].append(float(np.ptp(xs[2][mid])) / L)
            # the total potential (strain, contact, actuator): its change is the work
            curve["total"].append(copies * float(problem.energy(state)))

        record(start, u)
        prev = None
        i, d_now = 1, start
        while i < len(deltas):
            target = deltas[i]
            h = target - d_now
            for attempt in range(max_halvings + 1):
                trial = d_now + h
                actuator.target = trial
                guess = u if prev is None else u + (u - prev[1]) * (h / (d_now - prev[0]))
                # the last try lets Newton follow a local snap (a flap of bare substrate, the
                # crease) with the continuation's budget
                last = attempt == max_halvings
                budget = snap_budget(newton_iter) if last else newton_iter
                try:
                    u_new, _ = newton(problem, guess, max_iter=budget, patience=6 if not last
                                      else budget)  # fmt: skip
                    break
                except NewtonFailure:
                    h *= 0.5
            else:
                err = FESolveError(
                    f"snap: the step from delta = {d_now:.6g} m failed after {max_halvings} "
                    "halvings", lam, lam, u, result.path,
                )  # fmt: skip
                err.curve = {k_: v for k_, v in curve.items() if k_ != "total"}
                raise err
            prev, u, d_now = (d_now, u), u_new, trial
            record(trial, u)
            if abs(trial - target) <= 1e-12 * L:
                i += 1
    finally:
        problem.terms.remove(actuator)
        if built.load is not None:
            built.load.scale = 1.0
    d, F, E = (np.array(curve[k_]) for k_ in ("displacement", "force", "energy"))
    # ∫ F dδ by the trapezoid rule, against the total energy's change
    steps_work = np.r_[0.0, np.cumsum(0.5 * (F[1:] + F[:-1]) * np.diff(d))]
    total = np.array(curve["total"])
    work, change = float(steps_work[-1]), float(total[-1] - total[0])
    # the identity along the whole curve, against the barrier's size
    scale = max(float(total.max() - total[0]), 1e-300)
    work_error = float(np.max(np.abs(steps_work - (total - total[0]))) / scale)
    push = int(np.argmin(F))  # the largest downward force
    unstable = None
    sign = np.flatnonzero(np.diff(np.sign(F[push:])) != 0)
    if len(sign):
        j = push + int(sign[0])
        t = F[j] / (F[j] - F[j + 1])
        unstable = dict(displacement=float(d[j] + t * (d[j + 1] - d[j])),
                        energy=float(E[j] + t * (E[j + 1] - E[j])))  # fmt: skip
    return SnapResult(
        actuation, lam, d.tolist(), F.tolist(), E.tolist(), curve["hl_mid"],
        float(-F[push]), float(d[push]), float(E.max() - E[0]), unstable, work, change,
        work_error, built.pattern.model != "full", time.perf_counter() - t0, result,
    )  # fmt: skip
