r"""Closed-form estimates of a trilayer's snap-through: the energy barrier and the peak force.

Both are estimates of the symmetric path (:mod:`kiricalc.fe.snap`), which pushes the positive
state through the flat sheet into its mirror image, so its barrier is the flat state's energy
minus the buckled one's.

**The barrier.** The threshold's plate model (a free disc of radius a = L/2 whose natural
metric has the Gaussian curvature K₀ that the mismatch implies; ``kiricalc derive threshold``)
stores πYa⁶K₀²/384 of membrane energy when held flat, and past its threshold K₀c the buckled
cap keeps πYa⁶K₀c(2K₀ − K₀c)/384 of stretching and bending: the flat state lies
ΔE = πYa⁶(K₀ − K₀c)²/384 above it (``kiricalc derive snap``). With K₀ = 4βs/a², s = 1 − 1/λ
the mismatch strain, this is πβ²YL²(s − s_c)²/96. The stretching stiffness Y is the
substrate's, E_s t_s, and the pattern's share β is what the fit sets:

.. math:: \Delta E = c_E\, E_s t_s L^2 \left(\frac{1}{\lambda_c} - \frac{1}{\lambda}\right)^2

(s − s_c = 1/λ_c − 1/λ).

**The peak force.** The same disc pushed at its apex along the symmetric path has an energy
U(δ) of the apex height δ above its rim, and the push F = dU/dδ is a cubic with roots at the
flat state and the buckled states ±δ*: F = (4ΔE/δ*⁴) δ (δ² − δ*²). Its largest value lies at
δ*/√3:

.. math:: F_\max = \frac{8}{3\sqrt 3} \frac{\Delta E}{H}

with δ* the height H. No constant is fitted here; the FE's snap curves of the cross bear the
relation out (``python benchmarks/barrier_fit.py`` prints F_max δ*/ΔE and the peak's δ/δ* for
each).

λ_c is the closed-form threshold (:func:`kiricalc.threshold_estimate`) unless a threshold is
given (``lam_c``, e.g. the FE's from ``kiricalc threshold``); H is the calibrated height law's
at the same threshold. c_E is fitted to FE landscapes of the paper's cross at their FE
thresholds (``python benchmarks/barrier_fit.py`` prints the fit and its errors, with either
threshold; docs/bistability.md). Assumptions: a trilayer (a bilayer has no flat equilibrium to
pass), the symmetric path, the pre-stretch past the threshold; below it there is no barrier (0).
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = ["BARRIER_CONSTANT", "FORCE_CONSTANT", "barrier_estimate", "peak_force_estimate"]

#: c_E, fitted to the FE's barriers of the paper's cross at the FE's thresholds
#: (benchmarks/barrier_fit.py)
BARRIER_CONSTANT = 0.07892
#: c_F = 8/(3√3), the threshold's disc pushed through (``kiricalc derive snap``): not fitted
FORCE_CONSTANT = 8.0 / (3.0 * np.sqrt(3.0))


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


def barrier_estimate(design, *, constant=None, lam_c=None):
    r"""The energy barrier of the symmetric snap-through [J] (module text):
    :math:`c_E E_s t_s L^2 (1/\lambda_c - 1/\lambda)^2`, 0 below the threshold.

    Parameters
    ----------
    design : kiricalc.Design
        A trilayer; every field broadcasts.
    constant : float, optional
        c_E; by default :data:`BARRIER_CONSTANT`.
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
    _trilayer(design)
    c = BARRIER_CONSTANT if constant is None else float(v.positive("constant", constant))
    lam = 1.0 + np.asarray(design.eps, dtype=float)
    excess = np.clip(1.0 / _threshold(design, lam_c) - 1.0 / lam, 0.0, None)
    E_s = np.asarray(design.substrate.E, dtype=float)
    t_s = np.asarray(design.substrate.thickness, dtype=float)
    L = np.asarray(design.L, dtype=float)
    return v.scalar_or_array(c * E_s * t_s * L * L * excess * excess)


def peak_force_estimate(design, *, constant=None, barrier_constant=None, lam_c=None):
    r"""The peak force of the symmetric snap-through on the whole sheet [N] (module text):
    :math:`c_F \Delta E / H`, c_F = 8/(3√3), H the calibrated height law's at the same
    threshold; 0 where the sheet is flat.

    Parameters
    ----------
    design : kiricalc.Design
        A trilayer; every field broadcasts.
    constant : float, optional
        c_F; by default :data:`FORCE_CONSTANT`, the disc's 8/(3√3).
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
    c = FORCE_CONSTANT if constant is None else float(v.positive("constant", constant))
    threshold = _threshold(design, lam_c)  # once, for the barrier and the height
    barrier = np.asarray(
        barrier_estimate(design, constant=barrier_constant, lam_c=threshold), dtype=float
    )
    L = np.asarray(design.L, dtype=float)
    _, hl = calibrated(design, design.eps, "trilayer", L, lam_c=threshold)
    H = np.asarray(hl, dtype=float) * L
    with np.errstate(divide="ignore", invalid="ignore"):
        force = np.where(H > 0, c * barrier / np.where(H > 0, H, 1.0), 0.0)
    return v.scalar_or_array(force)
