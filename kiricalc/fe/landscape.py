"""The energy landscape over the pre-stretch: the flat and the buckled states' energies against λ.

A trilayer's flat state is an equilibrium at every λ. Below the threshold λ_c it is the only
one, and a minimum; above it the flat state is a saddle and the buckled states (the positive one
and its mirror image, the same energy) lie below it: the two curves part at λ_c, and the
buckled sheet's energy saving grows from there (the paper's Fig. 3F). The buckled branch comes
from the FE check (:func:`kiricalc.fe.verify`), the flat one from its threshold search below
λ_c and, above it, from Newton on the flat branch continued past λ_c, each state made exactly
mirror-symmetric (the odd part that would let it fall off the saddle removed). A bilayer has
no flat equilibrium: its landscape has the buckled states only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .solve import FESolveError
from .solve.adapter import ProblemSystem
from .solve.engine import PathFailure, PathOptions, State, follow
from .solve.strategies import ProblemNewton
from .threads import one_blas_thread

__all__ = ["LandscapePoint", "LandscapeResult", "landscape"]


@dataclass
class LandscapePoint:
    """The states at one pre-stretch.

    lam; flat_energy : the flat state's strain energy [J], whole structure (None: no flat
    equilibrium, a bilayer); flat_negative_pivots : its tangent's negative eigenvalues (0: a
    minimum; >= 1 past λ_c: a saddle); buckled_energy, hl_mid : the buckled state's energy [J]
    and H/L (None where the sheet is flat); buckled_stable : whether that state is a minimum
    """

    lam: float
    flat_energy: float | None
    flat_negative_pivots: int | None
    buckled_energy: float | None
    hl_mid: float | None
    buckled_stable: bool | None

    @property
    def saving(self) -> float | None:
        """How much lower the buckled state's energy is than the flat one's [J]."""
        if self.flat_energy is None or self.buckled_energy is None:
            return None
        return self.flat_energy - self.buckled_energy


@dataclass
class LandscapeResult:
    """The landscape: the points in λ, the threshold where the curves part, the FE check."""

    points: list
    lam_c: float | None
    result: object  # the FEResult of the buckled branch

    def as_dict(self) -> dict:
        return dict(
            lam_c=self.lam_c,
            lam=[p.lam for p in self.points],
            flat_energy=[p.flat_energy for p in self.points],
            flat_negative_pivots=[p.flat_negative_pivots for p in self.points],
            buckled_energy=[p.buckled_energy for p in self.points],
            hl_mid=[p.hl_mid for p in self.points],
            buckled_stable=[p.buckled_stable for p in self.points],
            saving=[p.saving for p in self.points],
        )


class _Polished:
    """The flat branch's corrector past λ_c, where the flat state is a saddle: Newton, the
    state made mirror-symmetric (the system's projection: round-off grows along the unstable
    odd mode), Newton again."""

    def __init__(self, max_iter: int):
        self.newton = ProblemNewton(max_iter=max_iter)

    def solve(self, eng, x, p):
        for _ in range(2):
            x, p, it = self.newton.solve(eng, eng.sys.project(x), p)
        return x, p, it


class FlatBranch:
    """The flat branch continued past λ_c: states at increasing λ, followed by the engine
    (:mod:`kiricalc.fe.solve.engine`) in natural steps of at most ``step`` in λ, each made
    mirror-symmetric and polished; energies of the whole structure and inertia. ``built`` is
    the model, ``th`` its :class:`~kiricalc.fe.stability.Threshold`, ``L`` the pattern's size
    [m]."""

    def __init__(self, built, th, L: float, step: float = 0.05, max_iter: int = 25):
        from .stability import even_part, mirror_map

        self.built = built
        self.mirror = mirror_map(self.built.disc.nodes, self.built.lmesh.substrate_mid, L)

        def set_lam(lam):
            built.hyper.lam = lam

        self.system = ProblemSystem(built.problem, set_lam,
                                    symmetrize=lambda u: even_part(self.mirror, u))  # fmt: skip
        self.options = PathOptions(method="natural", step=step, max_step=step,
                                   min_step=1e-3 * step, events=False, reuse=1e-6)  # fmt: skip
        self.strategy = _Polished(max_iter)
        self.lam, self.u, self.lam_c = th.lam_c, th.state, th.lam_c
        # the first state: the threshold's, with its tangent du/dλ
        q, dq = built.problem.restrict(th.state), built.problem.restrict(th.du_dlam)
        norm = np.sqrt(self.system.inner(dq, dq) + 1.0)
        self._state = State(q, self.lam, float("nan"), None, kind="start",
                            tangent=(dq / norm, 1.0 / norm))  # fmt: skip

    def at(self, lam: float):
        """(energy [J], negative eigenvalues) of the flat state at ``lam`` >= the last one."""
        problem = self.built.problem
        if lam > self.lam:
            # equal steps of at most ``step`` from the last state, as the engine lands on them
            pieces = max(1, int(np.ceil((lam - self.lam) / self.options.step - 1e-9)))
            grid = np.linspace(self.lam, lam, pieces + 1)[1:]
            try:
                path = follow(self.system, self._state.x, self.lam, p_end=float(lam),
                              targets=[float(x) for x in grid[:-1]], options=self.options,
                              strategy=self.strategy, start=self._state)  # fmt: skip
            except PathFailure as err:
                raise FESolveError(
                    f"flat state past the threshold ({err.reason})", err.p_failed, err.last.p,
                    problem.expand(err.last.x), [],
                ) from None  # fmt: skip
            self._state = path.last
            self.lam, self.u = float(lam), problem.expand(path.last.x)
        built = self.built
        built.hyper.lam = self.lam
        energy = sum(built.hyper.energy_by_layer(self.u).values()) * built.pattern.copies
        return float(energy), built.problem.inertia(self.u)


@one_blas_thread
def landscape(design, lams, level="quick", **scene_options) -> LandscapeResult:
    """The energies of the flat and the buckled states of ``design`` at the pre-stretches
    ``lams`` (increasing), and the threshold λ_c where they part.

    Raises
    ------
    FESolveError
        when a solve does not converge.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    >>> land = landscape(d, [1.2, 1.4, 1.6])                    # doctest: +SKIP
    >>> [round(p.saving * 1e3, 3) for p in land.points]         # doctest: +SKIP
    [0.0, ..., ...]
    """
    from . import verify
    from .effects import refuse_effect

    refuse_effect(scene_options, "gravity", "the landscape compares the flat and buckled "
                  "states of a weightless sheet (a weighed one is never flat)")  # fmt: skip
    lams = [float(x) for x in lams]
    result = verify(design, level=level, lams=lams, **scene_options)
    th = result.threshold
    flat_branch = None
    points = []
    for r in result.results:
        if not result.scene.symmetric:
            flat, flat_neg = None, None  # a bilayer: no flat equilibrium
        elif r.state == "flat":
            flat, flat_neg = r.energy_full, r.negative_pivots
        else:
            flat_branch = flat_branch or FlatBranch(result.built, th, float(result.scene.design.L))
            flat, flat_neg = flat_branch.at(r.lam)
        buckled = r.state != "flat"
        points.append(LandscapePoint(
            r.lam, flat, flat_neg, r.energy_full if buckled else None,
            r.hl_mid if buckled else None, r.stable if buckled else None,
        ))  # fmt: skip
    return LandscapeResult(points, None if th is None else th.lam_c, result)
