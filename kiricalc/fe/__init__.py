"""FE spot-check of a predicted design: a 3D nonlinear hyperelastic laminate on scikit-fem.

Imported only by the commands that solve (``kiricalc verify``); ``import kiricalc``
does not load it, nor scipy or scikit-fem.

Examples
--------
>>> from kiricalc import Design, preset
>>> from kiricalc.fe import verify
>>> d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.6, n=0.263)
>>> result = verify(d, level="quick")        # doctest: +SKIP
>>> round(result.results[0].hl_mid, 2)       # doctest: +SKIP
0.26
"""

from .._validate import ArgumentError
from .geometry import Pattern, cross, full_cover
from .landscape import landscape
from .modes import modes
from .results import FEResult, LamResult, ThresholdResult
from .scene import DEFAULT_POISSON, EFFECTS, LEVELS, Scene
from .snap import snap
from .solve import FESolveError
from .states import State, StatesResult, states, states_of

__all__ = [
    "verify",
    "threshold",
    "ThresholdResult",
    "Scene",
    "FEResult",
    "LamResult",
    "FESolveError",
    "states",
    "states_of",
    "snap",
    "landscape",
    "modes",
    "State",
    "StatesResult",
    "EFFECTS",
    "LEVELS",
    "DEFAULT_POISSON",
    "Pattern",
    "cross",
    "full_cover",
]


def verify(
    design, level="quick", lams=None, *, vtu=None, progress=None, **scene_options
) -> FEResult:
    """Simulate ``design`` and report the FE heights beside the closed form.

    Parameters
    ----------
    design : kiricalc.Design
        One design (scalar fields). Its ``thinning`` flag sets the thinning effect.
    level : int or str
        Mesh level: 1-4 or "quick", "standard", "fine", "finest" (docs/fe.md, "Mesh levels").
    lams : sequence of float, optional
        Pre-stretches to report (default: the design's own).
    vtu : str, optional
        Write the last state to this VTU file (ParaView).
    progress : callable(lam), optional
        Called after each converged continuation step.
    **scene_options
        Any other :class:`Scene` field (pattern, w_over_L, effects, poisson, D1, ...).

    Returns
    -------
    FEResult

    Raises
    ------
    FESolveError
        if a solve does not converge; it carries the last converged λ and state.
    """
    if lams is not None:
        scene_options["lams"] = tuple(lams)
    scene = Scene.from_design(design, level=level, **scene_options)
    result = scene.run(progress=progress)
    if vtu:
        result.write_vtu(vtu)
    return result


def threshold(
    design, level="quick", *, lam_max: float = 3.0, vtu=None, progress=None, **scene_options
) -> ThresholdResult:
    """The critical pre-stretch λ_c below which ``design``'s sheet stays flat (FE).

    A trilayer's flat state is an equilibrium at every λ; it buckles where the smallest
    eigenvalue of the tangent on that flat branch crosses zero (:mod:`kiricalc.fe.stability`).
    A bilayer has no such threshold: it bends at once (``lam_c`` is None, ``symmetric`` False).

    Parameters
    ----------
    design : kiricalc.Design
        One design (scalar fields); its pre-stretch is not used.
    level : int or str
        Mesh level, as for :func:`verify`.
    lam_max : float
        Follow the flat branch up to this pre-stretch at most.
    vtu : str, optional
        Write the flat state at λ_c and the critical mode (point data "mode") to this file.
    progress : callable(lam), optional
        Called after each converged flat state.
    **scene_options
        Any other :class:`Scene` field.

    Returns
    -------
    ThresholdResult

    Raises
    ------
    FESolveError
        if a flat state does not converge.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    >>> r = threshold(d)                      # doctest: +SKIP
    >>> round(r.lam_c, 3)                     # doctest: +SKIP
    1.315
    """
    from .driver import run_threshold

    if not lam_max > 1:
        raise ArgumentError("lam_max", f"must be > 1; got {lam_max!r}")
    scene = Scene.from_design(design, level=level, **scene_options)
    result = run_threshold(scene, lam_max=lam_max, progress=progress)
    if vtu:
        result.write_vtu(vtu)
    return result
