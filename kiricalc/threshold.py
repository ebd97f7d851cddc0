"""The buckling threshold of a symmetric trilayer: below λ_c the sheet stays flat.

A trilayer is mirror-symmetric, so the mismatch bends nothing by itself: the flat state is an
equilibrium, and the sheet leaves it by a bifurcation. The bare substrate between the arms
shrinks more than the covered arms, so the sheet's natural metric has a positive Gaussian
curvature, which a flat plate can only hold by stretching. It buckles where bending into that
curvature costs less than the stretching it saves: for a free plate of size L with bending
stiffness D and stretching stiffness Y (per unit width), at a mismatch strain

    s_c = c · n^b · D / (Y L²),        s = 1 − 1/λ,   so   λ_c = 1/(1 − s_c),

(the derivation, with its assumptions: ``kiricalc.symbolic.derive("threshold")``), D and Y of
the unstretched stack with the design's coverage n. The plate model fixes the form and the
exponent 2 of √(D/Y)/L. How the mismatch is spread over the pattern it does not say: the FE
thresholds of the cross rise with the arm width much faster than D/Y does, as a power b of the
coverage. c and b are fitted to FE thresholds of the cross (L = 30-80 mm, arm widths 1/16 and
1/10 of L, two kirigami thicknesses, kg and kw: ``kiricalc calibrate``); they ship with the
calibrated height law in ``kiricalc/data/calibration.json`` (:mod:`kiricalc.calibration`).

Only numpy is imported.
"""

from __future__ import annotations

import numpy as np

from . import _validate as v
from .laminate import stack_stiffnesses

__all__ = [
    "threshold_estimate",
    "critical_mismatch",
    "stiffness_ratio",
    "threshold_constant",
    "coverage_exponent",
]


def threshold_constant() -> float:
    """The fitted constant c of s_c = c n^b D/(Y L²) [-] (``kiricalc/data/calibration.json``).

    Examples
    --------
    >>> threshold_constant() > 0
    True
    """
    from .calibration import calibration

    return float(calibration()["constants"]["threshold_constant"])


def coverage_exponent() -> float:
    """The fitted exponent b of the coverage n in s_c = c n^b D/(Y L²) [-].

    Examples
    --------
    >>> 0 < coverage_exponent() < 3
    True
    """
    from .calibration import calibration

    return float(calibration()["constants"]["threshold_coverage_exponent"])


def _ratio(design):
    """D/Y [m²] of the design's unstretched stack (the substrate at its own thickness)."""
    t_s = np.asarray(design.substrate.thickness, dtype=float)
    E_s, E_k, t_k = design.substrate.E, design.kirigami.E, design.kirigami.thickness
    n, nu = np.asarray(design.n, dtype=float), np.asarray(design.nu, dtype=float)
    D_bi, _, D_tri = stack_stiffnesses(E_s, t_s, E_k, t_k, n, nu)
    layers = 2.0 if design.stack == "trilayer" else 1.0
    Y = E_s * t_s + layers * n * E_k * t_k
    return (D_tri if design.stack == "trilayer" else D_bi) / Y


def stiffness_ratio(design):
    """D/Y of ``design``'s unstretched stack [m²]: the squared length that sets s_c.

    D is the laminate's bending stiffness (eq. be1 for a trilayer, be3 for a bilayer, with the
    design's coverage n and Poisson's ratio), Y = E_s t_s + 2 n E_k t_k its stretching
    stiffness (one kirigami layer for a bilayer), with the substrate at its own thickness t_s
    whatever the design's ``thinning``: fitted so, the FE thresholds follow the law's exponent
    2 of √(D/Y)/L (2.04; with the thinned t_s/λ_c², about 2.3).

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.3, n=0.263)
    >>> f"{stiffness_ratio(d):.6e}"
    '2.114615e-06'
    """
    return v.scalar_or_array(_ratio(design))


def critical_mismatch(design, *, constant=None, exponent=None):
    """s_c = c n^b D/(Y L²): the mismatch strain 1 − 1/λ at which the trilayer buckles [-].

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.3, n=0.263)
    >>> s = critical_mismatch(d, constant=30.0, exponent=1.0)
    >>> abs(s - 30.0 * 0.263 * stiffness_ratio(d) / 0.04 ** 2) < 1e-15
    True
    """
    c = threshold_constant() if constant is None else float(v.positive("constant", constant))
    b = coverage_exponent() if exponent is None else float(v.check("exponent", exponent, lo=0.0))
    n = np.asarray(design.n, dtype=float)
    return v.scalar_or_array(c * n**b * _ratio(design) / np.asarray(design.L, dtype=float) ** 2)


def threshold_estimate(design, *, constant=None, exponent=None):
    """The closed-form buckling threshold λ_c = 1/(1 − s_c) of ``design`` [-] (module text).

    A bilayer has no threshold: it bends as soon as the pre-stretch is released, and its λ_c
    is 1. Where s_c >= 1 (a plate so thick for its size that no pre-stretch buckles it) λ_c is
    inf.

    Parameters
    ----------
    design : kiricalc.Design
        Its pre-stretch is not used; every other field broadcasts.
    constant, exponent : float, optional
        c and b; by default the ones fitted to the FE (:func:`threshold_constant`,
        :func:`coverage_exponent`).

    Returns
    -------
    lam_c : float or ndarray

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction(), thinning=True)
    >>> 1.28 < threshold_estimate(d) < 1.35
    True
    >>> threshold_estimate(d.replace(stack="bilayer"))
    1.0
    """
    s_c = np.asarray(critical_mismatch(design, constant=constant, exponent=exponent), dtype=float)
    if design.stack != "trilayer":
        return v.scalar_or_array(np.ones(s_c.shape))
    # 1/(1 − s) as s/(1 − s) + 1 loses nothing as s → 0; no pre-stretch reaches s >= 1
    safe = np.where(s_c < 1.0, s_c, 0.0)
    return v.scalar_or_array(np.where(s_c < 1.0, 1.0 + safe / (1.0 - safe), np.inf))
