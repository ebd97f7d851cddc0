"""Both stable states of a buckled sheet: the positive one the path finds, and the negative one.

A trilayer is mirror-symmetric about its substrate's mid-plane, and so is its strain energy:
the mirror image M u of an equilibrium u is an equilibrium with the same energy and the same
inertia (M is orthogonal and K(M u) = M K(u) M). For such a stack, with no effect that breaks
the symmetry (``Effect.keeps_mirror``), the negative state is derived from the positive one with
no second solve, and its inertia is checked by one factorisation. For any other scene (a
bilayer; a sheet with its weight, ``gravity``, whose two states differ) the negative state is
solved for: by Newton from the mirrored positive state where the mesh has a mirror image, else
(a bilayer, whose kirigami is on one side) by the path again with the imperfection load pushing
down instead of up, removed before measuring. It may not exist: the solve then returns to the
positive state, ends flat or finds a saddle, and the result says so (``bistable`` False)
instead of reporting a second state. A weighed sheet's states are compared by their total
potential (strain energy plus the weight's, ``State.potential``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .effects import EFFECTS
from .measure import axis_nodes, measure_state
from .solve import NewtonFailure, newton
from .stability import mirror_map
from .threads import one_blas_thread

__all__ = ["State", "StatesResult", "states_of", "states"]

#: how a reported state was found
SOLVED, MIRRORED, FROM_MIRROR = "solved", "mirror image (no solve)", "solved from the mirror image"
PUSHED = "the path pushed downward"


@dataclass
class State:
    """One equilibrium of the sheet at a pre-stretch.

    name : "positive" (the sheet's end on the x axis above its centre), "negative" or "flat";
    hl_mid, hl_nodes : H/L of the substrate mid-surface and over all nodes;
    energy : strain energy of the whole structure [J]; stable : no negative eigenvalue of the
    reduced tangent (a local minimum; None: unknown); negative_pivots : how many there are;
    how : "solved", "mirror image (no solve)", "solved from the mirror image" or "the path
    pushed downward"; weight_energy : the potential of the weight [J] (None: weightless), so
    that ``energy + weight_energy`` is the total potential the states compare by
    """

    name: str
    hl_mid: float
    hl_nodes: float
    energy: float
    stable: bool | None
    negative_pivots: int | None
    how: str
    u: np.ndarray = field(default=None, repr=False)
    weight_energy: float | None = None

    @property
    def potential(self) -> float:
        """Strain energy plus the weight's potential [J] (the strain energy when weightless)."""
        return self.energy + (self.weight_energy or 0.0)

    def as_dict(self) -> dict:
        return dict(name=self.name, hl_mid=self.hl_mid, hl_nodes=self.hl_nodes,
                    energy=self.energy, weight_energy=self.weight_energy,
                    potential=self.potential, stable=self.stable,
                    negative_pivots=self.negative_pivots, how=self.how)  # fmt: skip


@dataclass
class StatesResult:
    """The states of one pre-stretch.

    lam : the pre-stretch; states : the distinct equilibria found, positive first; bistable :
    whether there are two stable buckled states (None: not decided, e.g. a solve failed);
    note : how that was decided, in words
    """

    lam: float
    states: list
    bistable: bool | None
    note: str

    def as_dict(self) -> dict:
        return dict(lam=self.lam, bistable=self.bistable, note=self.note,
                    states=[s.as_dict() for s in self.states])  # fmt: skip


def _state(built, lam, u, how, closed_hl, nodes):
    if built.problem.pairs:
        built.problem.freeze(u)  # the contact pairing of this state, not the last one's
    r = measure_state(built, lam, u, 0, closed_hl, nodes)
    return State(r.state, r.hl_mid, r.hl_nodes, r.energy_full, r.stable, r.negative_pivots, how, u,
                 r.weight_energy)  # fmt: skip


@one_blas_thread
def states_of(result, lam=None, max_iter: int = 80) -> StatesResult:
    """Both states of ``result`` (an :class:`~kiricalc.fe.FEResult`) at ``lam`` (its last
    reported pre-stretch by default): its own state, and the other one (see the module's text).

    Raises
    ------
    ValueError
        when ``lam`` is not one of the result's pre-stretches.
    """
    from .._validate import ArgumentError

    lam = result.results[-1].lam if lam is None else float(lam)
    if lam not in result.states:
        raise ArgumentError("lam", f"must be a reported pre-stretch {sorted(result.states)}; "
                            f"got {lam!r}")  # fmt: skip
    built, scene = result.built, result.scene
    reported = next(r for r in result.results if r.lam == lam)
    closed_hl = reported.hl_closed_form
    L = float(scene.design.L)
    nodes = axis_nodes(built.disc, built.lmesh, L)
    built.hyper.lam = lam
    own = State(reported.state, reported.hl_mid, reported.hl_nodes, reported.energy_full,
                reported.stable, reported.negative_pivots, SOLVED, result.states[lam],
                reported.weight_energy)  # fmt: skip
    if reported.state == "flat":
        return StatesResult(lam, [own], False, "the sheet is flat here: no buckled state")
    mirror = mirror_map(built.disc.nodes, built.lmesh.substrate_mid, L)
    keeps = all(EFFECTS[e].keeps_mirror for e in scene.effects if e in EFFECTS)
    u = own.u
    if scene.symmetric and mirror is not None and keeps:
        source, sign = mirror
        other = _state(built, lam, sign * u[source], MIRRORED, closed_hl, nodes)
        return StatesResult(
            lam,
            [own, other],
            bool(own.stable and other.stable),
            "the stack is mirror-symmetric about the substrate's mid-plane: the "
            f"{other.name} state is the {own.name} one mirrored (its inertia checked)",
        )
    if mirror is None:
        # no mirror image of the mesh (a bilayer): the path again, pushed down by the
        # imperfection load instead of up; the load is removed before the state is measured
        from .solve import FESolveError

        pushed = scene.replace(lams=(lam,), imperfection=-scene.imperfection)
        try:
            down = pushed.run()
        except FESolveError as err:
            return StatesResult(lam, [own], None, f"the path pushed downward failed ({err}): the "
                                "other state was not found, nor shown not to exist")  # fmt: skip
        x = down.results[0]
        other = State(x.state, x.hl_mid, x.hl_nodes, x.energy_full, x.stable, x.negative_pivots,
                      PUSHED, down.states[lam], x.weight_energy)  # fmt: skip
        return _verdict(lam, own, other, "the path pushed downward")
    source, sign = mirror
    guess = sign * u[source]
    load = built.load
    if load is not None:
        load.scale = 0.0  # the imperfection picked the positive state; the other has none
    try:
        u_other, rep = newton(built.problem, guess, max_iter=max_iter, patience=max_iter)
    except NewtonFailure as err:
        return StatesResult(lam, [own], None, f"Newton from the mirrored state failed ({err}): "
                            "the other state was not found, nor shown not to exist")  # fmt: skip
    finally:
        if load is not None:
            load.scale = 1.0
    other = _state(built, lam, u_other, FROM_MIRROR, closed_hl, nodes)
    return _verdict(lam, own, other, "Newton from the mirrored state")


def _verdict(lam, own: State, other: State, how: str) -> StatesResult:
    """Whether ``other``, found by ``how``, is a second stable state beside ``own``."""
    if other.name == own.name:
        return StatesResult(lam, [own], False, f"monostable: {how} returned to the {own.name} "
                            "state")  # fmt: skip
    if other.name == "flat":
        return StatesResult(lam, [own], False, f"monostable: {how} ended flat")
    if not other.stable:
        return StatesResult(lam, [own, other], False, f"the {other.name} equilibrium found by "
                            f"{how} is a saddle, not a stable state")  # fmt: skip
    return StatesResult(lam, [own, other], bool(own.stable), f"the {other.name} state, found by "
                        f"{how}, is a second minimum")  # fmt: skip


def states(design, level="quick", lam=None, **scene_options) -> StatesResult:
    """Both stable states of ``design`` at ``lam`` (its own pre-stretch by default): the FE
    check (:func:`kiricalc.fe.verify`) and :func:`states_of` on it.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    >>> s = states(d)                                       # doctest: +SKIP
    >>> [(x.name, round(x.hl_mid, 4), x.stable) for x in s.states]   # doctest: +SKIP
    [('positive', 0.2738, True), ('negative', 0.2738, True)]
    """
    from . import verify

    lams = None if lam is None else [float(lam)]
    result = verify(design, level=level, lams=lams, **scene_options)
    return states_of(result)
