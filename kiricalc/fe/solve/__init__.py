"""Solving the FE's equilibrium equations.

- :mod:`.newton`: :class:`Problem` (the sum of a scene's energy terms on its unknowns), Newton
  with its line search, chord steps and damped descent, and honest failures
  (:class:`FESolveError`).
- :mod:`.engine`: the path-following engine, which knows nothing of kirigami: natural and
  pseudo-arclength continuation in a scalar parameter, events (bifurcations by a change of the
  tangent's inertia, limit points where the parameter turns back) located by bisection, and
  branch switching along a critical mode; typed :class:`State` and :class:`Path`.
- :mod:`.strategies`: the Newton strategies a study picks for the engine's natural corrector.
- :mod:`.adapter`: a :class:`Problem` as the engine's :class:`System`.
"""

from .engine import (
    Event,
    Path,
    PathFailure,
    PathOptions,
    State,
    System,
    critical_mode,
    follow,
    switch_branch,
)
from .newton import (
    CHORD_CONTRACTION,
    CHORD_LEAD,
    MAX_RESTARTS,
    ContinuationOptions,
    FESolveError,
    NewtonFailure,
    NewtonReport,
    Problem,
    Step,
    continuation,
    dof_index,
    newton,
    newton_fixed,
    snap_budget,
)

__all__ = [
    "CHORD_CONTRACTION",
    "CHORD_LEAD",
    "MAX_RESTARTS",
    "ContinuationOptions",
    "Event",
    "FESolveError",
    "NewtonFailure",
    "NewtonReport",
    "Path",
    "PathFailure",
    "PathOptions",
    "Problem",
    "State",
    "Step",
    "System",
    "continuation",
    "critical_mode",
    "dof_index",
    "follow",
    "newton",
    "newton_fixed",
    "snap_budget",
    "switch_branch",
]
