r"""Closed-form estimates of a trilayer's snap-through: the energy barrier and the peak force.

Both are estimates of the symmetric path (:mod:`kiricalc.fe.snap`), which pushes the positive
state through the flat sheet into its mirror image, so its barrier is the flat state's energy
minus the buckled one's.

**The barrier.** Past the threshold λ_c the flat sheet stores membrane energy that the buckled
one releases. Near λ_c a supercritical pitchfork's saving grows like (λ − λ_c)²; the energy is
the substrate's membrane energy, of stiffness E_s t_s over an area ∝ L², and the strain in
excess of the threshold's, measured in the bonded sheet, is (λ − λ_c)/λ. So

.. math:: \Delta E = c_E\, E_s t_s L^2 \left(\frac{\lambda - \lambda_c}{\lambda}\right)^2

with λ_c the closed-form threshold (:func:`kiricalc.threshold_estimate`).

**The peak force.** The actuator does the barrier's work over a travel of the order of the
height H: F_max = c_F ΔE / H, with H the closed-form height (the design's model).

The constants c_E and c_F are fitted to FE snap curves and landscapes of the paper's cross
(``python benchmarks/barrier_fit.py`` prints the fit and its errors; docs/bistability.md).
Assumptions: a trilayer (a bilayer has no flat equilibrium to pass), the symmetric path, the
pre-stretch past the threshold; below it there is no barrier (0).
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = ["BARRIER_CONSTANT", "FORCE_CONSTANT", "barrier_estimate", "peak_force_estimate"]

#: c_E, fitted to the FE's barriers of the paper's cross (benchmarks/barrier_fit.py)
BARRIER_CONSTANT = 0.05192
#: c_F, fitted to the FE's peak forces of the paper's cross (benchmarks/barrier_fit.py)
FORCE_CONSTANT = 1.638


def _trilayer(design):
    if design.stack != "trilayer":
        raise v.ArgumentError(
            "design", f"must be a trilayer (a bilayer has no flat state to snap through); got "
            f"stack={design.stack!r}"
        )  # fmt: skip


def barrier_estimate(design, *, constant=None):
    r"""The energy barrier of the symmetric snap-through [J] (module text):
    :math:`c_E E_s t_s L^2 ((\lambda - \lambda_c)/\lambda)^2`, 0 below the threshold.

    Parameters
    ----------
    design : kiricalc.Design
        A trilayer; every field broadcasts.
    constant : float, optional
        c_E; by default :data:`BARRIER_CONSTANT`.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction(), thinning=True)
    >>> 2e-4 < barrier_estimate(d) < 6e-4
    True
    """
    from .threshold import threshold_estimate

    _trilayer(design)
    c = BARRIER_CONSTANT if constant is None else float(constant)
    lam = 1.0 + np.asarray(design.eps, dtype=float)
    lam_c = np.asarray(threshold_estimate(design), dtype=float)
    excess = np.clip((lam - lam_c) / lam, 0.0, None)
    E_s = np.asarray(design.substrate.E, dtype=float)
    t_s = np.asarray(design.substrate.thickness, dtype=float)
    L = np.asarray(design.L, dtype=float)
    return v.scalar_or_array(c * E_s * t_s * L * L * excess * excess)


def peak_force_estimate(design, *, constant=None, barrier_constant=None):
    r"""The peak force of the symmetric snap-through on the whole sheet [N] (module text):
    :math:`c_F \Delta E / H`, H the design's closed-form height; 0 where it is flat.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction(), thinning=True, model="calibrated")
    >>> 0.02 < peak_force_estimate(d) < 0.08
    True
    """
    c = FORCE_CONSTANT if constant is None else float(constant)
    barrier = np.asarray(barrier_estimate(design, constant=barrier_constant), dtype=float)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the model's range is the caller's to check
        H = np.asarray(design.predict().hl, dtype=float) * np.asarray(design.L, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        force = np.where(H > 0, c * barrier / np.where(H > 0, H, 1.0), 0.0)
    return v.scalar_or_array(force)
