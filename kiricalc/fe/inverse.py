"""FE-verified inverse design: the pre-stretch whose FE H/L is a target, by a few FE checks.

The first pre-stretch λ₀ is the calibrated law's for the target (:mod:`kiricalc.calibration`,
with its threshold law). Each FE check at λ_k returns H/L_k and, for a trilayer, the FE's own
threshold λ_c. Between checks the FE curve is modelled by the calibrated law with the FE's
threshold in place of the law's,

    m(λ) = c · (H/L)_cal(λ; s_c = 1 − 1/λ_c),

its factor c refitted to the latest check, and the next λ is the model's first root for the
target. Once two checks bracket the target, the step is a secant on the FE points themselves.
It stops when the FE H/L is within ``rtol`` of the target, or says why not: the target lies
above what the FE reaches (the plateau), or the solves ran out.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

from .._validate import ArgumentError

__all__ = ["VerifiedDesign", "prestretch_for_fe_height"]


@dataclass
class VerifiedDesign:
    """The outcome of :func:`prestretch_for_fe_height`.

    converged : the last FE H/L is within ``rtol`` of the target
    lam : that check's pre-stretch (the answer when converged) [-]
    hl : its FE H/L at the mid-surface [-]
    lam_c : the FE threshold (None for a bilayer)
    lam_closed_form : the calibrated closed form's pre-stretch for the target [-]
    solves : every FE check, in order: dicts of lam, hl, seconds
    reason : why not converged ("" when converged)
    seconds : wall time of the whole search [s]
    result : the last check's :class:`~kiricalc.fe.FEResult`
    """

    converged: bool
    lam: float
    hl: float
    lam_c: float | None
    lam_closed_form: float
    solves: list
    reason: str
    seconds: float
    result: object = field(default=None, repr=False)

    def as_dict(self) -> dict:
        return {
            f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "result"
        }


def _shape(design, lam, lam_c):
    """The model's shape at λ: the calibrated law's H/L, with the FE's threshold λ_c once it is
    known (a bilayer has none)."""
    from ..calibration import calibrated

    lc = lam_c if design.stack == "trilayer" else None
    return float(calibrated(design, lam - 1.0, design.stack, design.L, lam_c=lc)[1])


def _model_root(design, target, c, lam_c, lam_lo, lam_hi):
    """The smallest λ in (lam_lo, lam_hi) with c·shape(λ) = target (a scan, then bisection: a
    bilayer's H/L has a maximum), or None when the model does not reach the target there."""
    f = lambda lam: c * _shape(design, lam, lam_c) - target  # noqa: E731
    grid = [lam_lo + (lam_hi - lam_lo) * k / 200 for k in range(201)]
    above = next((k for k, lam in enumerate(grid) if f(lam) >= 0), None)
    if above is None:
        return None
    if above == 0:
        return grid[0]
    lo, hi = grid[above - 1], grid[above]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def prestretch_for_fe_height(
    design,
    *,
    hl,
    rtol: float = 0.01,
    max_solves: int = 6,
    lam_max: float = 2.5,
    level="quick",
    progress=None,
    **scene_options,
) -> VerifiedDesign:
    """The pre-stretch at which the FE's H/L (mid-surface) of ``design`` is ``hl``.

    Parameters
    ----------
    design : kiricalc.Design
        One design (scalar fields); its size, materials, stack and coverage are kept, its
        pre-stretch is what is solved for.
    hl : float
        Target H/L [-], in (0, ½).
    rtol : float
        Relative tolerance on the FE H/L [-].
    max_solves : int
        FE checks at most.
    lam_max : float
        Largest pre-stretch tried [-].
    level : int or str
        Mesh level of the checks (:func:`kiricalc.fe.verify`).
    progress : callable(dict), optional
        Called after each FE check with its lam, hl and seconds.
    **scene_options
        Any other :class:`~kiricalc.fe.Scene` field.

    Returns
    -------
    VerifiedDesign

    Raises
    ------
    ValueError
        for a target outside (0, ½) or one the closed form cannot reach.
    FESolveError
        when an FE check does not converge.

    Examples
    --------
    >>> from kiricalc import Design, preset, cross_area_fraction
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.5,
    ...            n=cross_area_fraction(), thinning=True)
    >>> v = prestretch_for_fe_height(d, hl=0.25)      # doctest: +SKIP
    >>> v.converged, round(v.lam, 2), len(v.solves)   # doctest: +SKIP
    (True, 1.5, 2)
    """
    from ..design import prestretch_for_height
    from . import verify

    if not 0.0 < hl < 0.5:
        raise ArgumentError("hl", f"must be in (0, 0.5); got {hl!r}")
    if not 0.0 < rtol < 1.0:
        raise ArgumentError("rtol", f"must be in (0, 1); got {rtol!r}")
    if max_solves < 1:
        raise ArgumentError("max_solves", f"must be at least 1; got {max_solves!r}")
    t0 = time.perf_counter()
    sol = prestretch_for_height(design.replace(model="_calibrated"), hl=hl)
    if not sol.feasible:
        raise ArgumentError(
            "hl", f": the calibrated closed form cannot reach H/L = {hl:g} ({sol.reason})"
        )
    lam_cf = float(sol.lam)
    lam = min(lam_cf, lam_max)
    solves, lam_c, result = [], None, None
    reason = ""
    while True:
        t = time.perf_counter()
        result = verify(design.with_prestretch(lam=lam), level=level, lams=[lam], **scene_options)
        r = result.results[0]
        solves.append(dict(lam=lam, hl=r.hl_mid, seconds=time.perf_counter() - t))
        if progress is not None:
            progress(solves[-1])
        lam_c = result.lam_c
        if abs(r.hl_mid - hl) <= rtol * hl:
            return VerifiedDesign(
                True, lam, r.hl_mid, lam_c, lam_cf, solves, "", time.perf_counter() - t0, result
            )
        if len(solves) >= max_solves:
            reason = f"no FE check within {rtol:.0%} of the target in {max_solves} solves"
            break
        lower = [s for s in solves if s["hl"] < hl]
        upper = [s for s in solves if s["hl"] > hl]
        if lower and upper:
            # the target is bracketed: a secant between the nearest checks either side
            a = max(lower, key=lambda s: s["lam"])
            b = min(upper, key=lambda s: s["lam"])
            new = a["lam"] + (hl - a["hl"]) * (b["lam"] - a["lam"]) / (b["hl"] - a["hl"])
        else:
            floor = (lam_c if lam_c is not None else 1.0) + 1e-6
            shape = _shape(design, lam, lam_c)
            if r.hl_mid <= 0 or shape <= 0:
                # flat at this λ, below the FE's threshold: the model with c = 1 from there
                new = (
                    _model_root(design, hl, 1.0, lam_c, floor, lam_max)
                    if lam_c is not None
                    else None
                )
                if new is None:
                    new = min(lam_max, lam + 0.1)
            else:
                c = r.hl_mid / shape
                new = _model_root(design, hl, c, lam_c, floor, lam_max)
                if new is None:
                    if lam >= lam_max - 1e-12:
                        reason = (
                            f"the target is above the FE's plateau: H/L = {r.hl_mid:.4f} at "
                            f"lambda = {lam:g}, the largest tried"
                        )
                        break
                    new = lam_max
        if abs(new - lam) < 1e-9:
            reason = "the search stalled"
            break
        lam = float(new)
    last = solves[-1]
    return VerifiedDesign(
        False,
        last["lam"],
        last["hl"],
        lam_c,
        lam_cf,
        solves,
        reason,
        time.perf_counter() - t0,
        result,
    )
