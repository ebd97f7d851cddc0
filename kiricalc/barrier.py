r"""Closed-form estimates of a trilayer's snap-through: the energy barrier and the peak force.

Both are estimates of the symmetric path (:mod:`kiricalc.fe.snap`), which pushes the positive
state through the flat sheet into its mirror image, so its barrier is the flat state's energy
minus the buckled one's.

**The barrier.** The threshold's plate model (a free disc of radius a = L/2 whose natural
metric has the Gaussian curvature K₀ that the mismatch implies; ``kiricalc derive threshold``)
stores πYa⁶K₀²/384 of membrane energy when held flat, and past its threshold K₀c the buckled
cap keeps πYa⁶K₀c(2K₀ − K₀c)/384 of stretching and bending: the flat state lies
ΔE = πYa⁶(K₀ − K₀c)²/384 above it (``kiricalc derive snap``). With K₀ = 4βs/a², s = 1 − 1/λ
the mismatch strain, this is πβ²YL²(s − s_c)²/96, with the substrate's stretching stiffness
Y = E_s t_s and the pattern's share β set by the fit. The disc has no room for the kirigami's
own stiffness; the FE's barriers do: at 40 mm, where s_c = 0.24, those of kw (whose layers are
1.57 times as stiff in-plane as kg-fe's) are 24 % above kg-fe's at the same λ and λ_c, at
60-70 mm, where s_c is 0.08-0.11, 5-7 %. So the barrier carries a factor that grows with the
kirigami's in-plane stiffness against the substrate's, ρ = 2nE_k t_k/(E_s t_s), and vanishes
with the threshold strain s_c (a large sheet, whose threshold is near 1, is the disc again):

.. math:: \Delta E = c_E\, E_s t_s L^2 \left(\frac{1}{\lambda_c} - \frac{1}{\lambda}\right)^2
          \bigl(1 + c_K\, \rho\, s_c\bigr)

(s − s_c = 1/λ_c − 1/λ). Its form is read off the FE, not derived: only one pattern (the cross
at w/L = 1/12) and one substrate were fitted, so the coverage in ρ is untested.

**The peak force.** The same disc pushed at its apex along the symmetric path has an energy
U(δ) of the apex height δ above its rim, and the push F = dU/dδ is a cubic with roots at the
flat state and the buckled states ±δ*: F = (4ΔE/δ*⁴) δ (δ² − δ*²). Its largest value lies at
δ*/√3, F_max = (8/(3√3)) ΔE/δ*, with δ* the height H. The FE's snap curves of the cross bear
this out while the sheet is shallow (F_max H/ΔE = 1.54-1.51 up to H/L ≈ 0.29). A deeper sheet
leaves the disc's path: its centre inverts before its arms do, the unstable state moves past
the flat sheet and the crease beside the arm snaps there, and the push is spread over a longer,
flatter stretch; F_max H/ΔE falls to about 1.1 at H/L ≈ 0.37 and 1.03 at 0.40. So the disc's
constant falls linearly past a knee h₀:

.. math:: F_\max = \frac{8}{3\sqrt 3}\,
          \bigl(1 - a \max(0, H/L - h_0)\bigr) \frac{\Delta E}{H}

with h₀ and a fitted to the FE's peak forces (:data:`STEEP_KNEE`, :data:`STEEP_SLOPE`), H/L
held at :data:`STEEP_LIMIT` (the deepest sheet fitted) above it.

λ_c is the closed-form threshold (:func:`kiricalc.threshold_estimate`) unless a threshold is
given (``lam_c``, e.g. the FE's from ``kiricalc threshold``); H is the calibrated height law's
at the same threshold. c_E and c_K are fitted to the FE's barriers of the paper's cross
(landscapes and snap curves, 40-80 mm, kg-fe and kw, λ = 1.4-2.0) at their FE thresholds, h₀
and a to the FE's snap curves (λ = 1.4-1.8); ``python benchmarks/barrier_fit.py`` prints the
fits and their errors, with either threshold (docs/bistability.md). Assumptions: a trilayer (a
bilayer has no flat equilibrium to pass), the symmetric path, the pre-stretch past the
threshold; below it there is no barrier (0).
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = [
    "BARRIER_CONSTANT",
    "KIRIGAMI_CONSTANT",
    "FORCE_CONSTANT",
    "STEEP_KNEE",
    "STEEP_SLOPE",
    "STEEP_LIMIT",
    "barrier_estimate",
    "peak_force_factor",
    "peak_force_estimate",
]

#: c_E, fitted with c_K to the FE's barriers of the paper's cross at the FE's thresholds
#: (benchmarks/barrier_fit.py)
BARRIER_CONSTANT = 0.06393
#: c_K: how the kirigami's in-plane stiffness raises the barrier, per unit ρ s_c
KIRIGAMI_CONSTANT = 0.3661
#: c_F = 8/(3√3), the threshold's disc pushed through (``kiricalc derive snap``): not fitted
FORCE_CONSTANT = 8.0 / (3.0 * np.sqrt(3.0))
#: h₀: the H/L past which the FE's peak force falls below the disc's (benchmarks/barrier_fit.py)
STEEP_KNEE = 0.3058
#: a: how fast F_max H/ΔE falls, relative to the disc's, per unit H/L past h₀ (fitted with h₀)
STEEP_SLOPE = 5.293
#: the largest calibrated H/L among the fitted snaps: the factor is held at its value there
STEEP_LIMIT = 0.368


def _trilayer(design):
    if design.stack != "trilayer":
        raise v.ArgumentError(
            "design", f"must be a trilayer (a bilayer has no flat state to snap through); got "
            f"stack={design.stack!r}"
        )  # fmt: skip


def _threshold(design, lam_c):
    """λ_c: the one given (checked, >= 1) or the closed form's."""
    if lam_c is not None:
        return v.check("lam_c", lam_c, lo=1.0)
    from .threshold import threshold_estimate

    return np.asarray(threshold_estimate(design), dtype=float)


def barrier_estimate(design, *, constant=None, kirigami_constant=None, lam_c=None):
    r"""The energy barrier of the symmetric snap-through [J] (module text):
    :math:`c_E E_s t_s L^2 (1/\lambda_c - 1/\lambda)^2 (1 + c_K \rho s_c)`, 0 below the
    threshold.

    Parameters
    ----------
    design : kiricalc.Design
        A trilayer; every field broadcasts.
    constant : float, optional
        c_E; by default :data:`BARRIER_CONSTANT`.
    kirigami_constant : float, optional
        c_K (>= 0; 0 is the disc's barrier); by default :data:`KIRIGAMI_CONSTANT`.
    lam_c : float or array_like, optional
        The threshold λ_c [-], >= 1 (e.g. the FE's); by default the closed form's
        (:func:`kiricalc.threshold_estimate`).

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction(), thinning=True)
    >>> 2e-4 < barrier_estimate(d) < 6e-4
    True
    >>> barrier_estimate(d, lam_c=1.7)    # flat below its threshold: no barrier
    0.0
    """
    from .threshold import kirigami_share

    _trilayer(design)
    c = BARRIER_CONSTANT if constant is None else float(v.positive("constant", constant))
    c_k = (
        KIRIGAMI_CONSTANT
        if kirigami_constant is None
        else float(v.check("kirigami_constant", kirigami_constant, lo=0.0))
    )
    lam = 1.0 + np.asarray(design.eps, dtype=float)
    # a threshold so high that nothing buckles (inf) has 1/λ_c = 0: no excess, s_c = 1
    inverse = 1.0 / np.asarray(_threshold(design, lam_c), dtype=float)
    excess = np.clip(inverse - 1.0 / lam, 0.0, None)
    E_s = np.asarray(design.substrate.E, dtype=float)
    t_s = np.asarray(design.substrate.thickness, dtype=float)
    L = np.asarray(design.L, dtype=float)
    rho = np.asarray(kirigami_share(design), dtype=float)
    stiffening = 1.0 + c_k * rho * (1.0 - inverse)  # s_c = 1 − 1/λ_c
    return v.scalar_or_array(c * E_s * t_s * L * L * excess * excess * stiffening)


def peak_force_factor(hl, *, constant=None, knee=None, slope=None):
    r"""F_max H/ΔE of the snap-through at the height H/L [-] (module text): the disc's
    :math:`c_F` up to :data:`STEEP_KNEE`, falling by :data:`STEEP_SLOPE` c_F per unit H/L past
    it, held at its value at :data:`STEEP_LIMIT` beyond.

    Parameters
    ----------
    hl : float or array_like
        H/L of the buckled state [-], in [0, ½].
    constant : float, optional
        c_F, the shallow sheet's value; by default :data:`FORCE_CONSTANT`, the disc's 8/(3√3).
    knee, slope : float, optional
        h₀ and a; by default the fitted :data:`STEEP_KNEE` and :data:`STEEP_SLOPE` (a fit passes
        its own).

    Examples
    --------
    >>> f"{peak_force_factor(0.2):.4f}"     # a shallow sheet: the disc's 8/(3 sqrt 3)
    '1.5396'
    >>> f"{peak_force_factor(0.36):.4f}"
    '1.0979'
    """
    c = FORCE_CONSTANT if constant is None else float(v.positive("constant", constant))
    h0 = STEEP_KNEE if knee is None else float(v.check("knee", knee, lo=0.0, hi=STEEP_LIMIT))
    a = STEEP_SLOPE if slope is None else float(v.check("slope", slope, lo=0.0))
    hl = np.asarray(v.check("hl", hl, lo=0.0, hi=0.5), dtype=float)
    depth = np.clip(hl - h0, 0.0, STEEP_LIMIT - h0)
    return v.scalar_or_array(c * (1.0 - a * depth))


def peak_force_estimate(design, *, constant=None, barrier_constant=None, lam_c=None):
    r"""The peak force of the snap-through on the whole sheet [N] (module text):
    :math:`c(H/L)\, \Delta E / H`, c the disc's 8/(3√3) falling past H/L = h₀
    (:func:`peak_force_factor`), H the calibrated height law's at the same threshold; 0 where
    the sheet is flat.

    Parameters
    ----------
    design : kiricalc.Design
        A trilayer; every field broadcasts.
    constant : float, optional
        c_F of a shallow sheet; by default :data:`FORCE_CONSTANT`, the disc's 8/(3√3).
    barrier_constant : float, optional
        c_E of :func:`barrier_estimate`.
    lam_c : float or array_like, optional
        The threshold λ_c [-] (e.g. the FE's); by default the closed form's.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction(), thinning=True)
    >>> 0.02 < peak_force_estimate(d) < 0.08
    True
    """
    from .calibration import calibrated

    _trilayer(design)
    threshold = _threshold(design, lam_c)  # once, for the barrier and the height
    barrier = np.asarray(
        barrier_estimate(design, constant=barrier_constant, lam_c=threshold), dtype=float
    )
    L = np.asarray(design.L, dtype=float)
    _, hl = calibrated(design, design.eps, "trilayer", L, lam_c=threshold)
    hl = np.asarray(hl, dtype=float)
    c = np.asarray(peak_force_factor(hl, constant=constant), dtype=float)
    H = hl * L
    with np.errstate(divide="ignore", invalid="ignore"):
        force = np.where(H > 0, c * barrier / np.where(H > 0, H, 1.0), 0.0)
    return v.scalar_or_array(force)
