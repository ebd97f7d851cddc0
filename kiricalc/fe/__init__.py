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

from .geometry import Pattern, cross, full_cover
from .report import FEResult, LamResult
from .scene import DEFAULT_POISSON, EFFECTS, LEVELS, Scene
from .solve import FESolveError

__all__ = ["verify", "Scene", "FEResult", "LamResult", "FESolveError", "EFFECTS", "LEVELS",
           "DEFAULT_POISSON", "Pattern", "cross", "full_cover"]


def verify(design, level="quick", lams=None, *, vtu=None, progress=None, **scene_options) -> FEResult:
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
