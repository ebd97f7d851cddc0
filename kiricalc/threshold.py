"""The buckling threshold of a symmetric trilayer: below λ_c the sheet stays flat.

A trilayer is mirror-symmetric, so the mismatch bends nothing by itself: the flat state is an
equilibrium, and the sheet leaves it by a bifurcation. The bare substrate between the arms
shrinks more than the covered arms, so the sheet's natural metric has a positive Gaussian
curvature, which a flat plate can only hold by stretching. It buckles where bending into that
curvature costs less than the stretching it saves: for a free plate of size L with bending
stiffness D and stretching stiffness Y (per unit width), at a mismatch strain

    s_c = c · D / (Y L²),        s = 1 − 1/λ,   so   λ_c = 1/(1 − s_c),

(the derivation, with its assumptions: ``kiricalc.symbolic.derive("threshold")``), D and Y of
the unstretched stack with the design's coverage n. The plate model fixes the form and the
exponent 2 of √(D/Y)/L. How the mismatch is spread over the pattern it does not say, and the
FE thresholds of the cross depart from the bare plate in three ways, each given a factor:

    q = c · n^b · (1 + k ρ) · D / (Y L²),     s_c = q / (1 + h T + g q),
    T = (n E_k / E_s) · (t_s / L)²,

* they rise with the arm width much faster than D/Y does, as a power b of the coverage n;
* they rise with the kirigami's share of the in-plane stiffness, ρ = 2 n E_k t_k / (E_s t_s)
  (stiffer arms hold the bare substrate's shrinkage back and take more of the mismatch as
  stretch before the sheet bends);
* on a small sheet (L = 30 mm against t_s = 1.1 mm) they fall below 1/L² by a share that grows
  with the arms' stiffness and width, n E_k/E_s, and does not depend on the kirigami's
  thickness (kw at w/L = 1/10: 20 % at t_k = 1.0 mm and at 1.6 mm, where λ_c is 1.36 and 2.40),
  so not with the threshold's own size: as 1/(1 + h T) with T the substrate's thickness over
  the size, squared, times n E_k/E_s. That form is read off the FE, with one substrate
  thickness; the plate model gives none of the three factors.

c, b, k and h are fitted to FE thresholds of the cross (L = 30-80 mm, arm widths 1/16, 1/12
and 1/10 of L, two kirigami thicknesses, kg and kw: ``kiricalc calibrate``); they ship with the
calibrated height law in ``kiricalc/data/calibration.json`` (:mod:`kiricalc.calibration`).
With k = h = g = 0 the law is the bare plate's (with the coverage factor). g, a saturation in
the threshold's own size, is what an earlier calibration used in place of h T (0 in the
shipped one; a file that has it reads with it).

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
    "kirigami_share",
    "thickness_share",
    "mismatch_law",
    "threshold_constant",
    "coverage_exponent",
]


def _fitted(name: str, optional: bool = False) -> float:
    from .calibration import calibration

    constants = calibration()["constants"]
    # a calibration written before a factor existed has none: the factor is then 1
    return float(constants.get(name, 0.0) if optional else constants[name])


def _factor(argument: str, value, name: str) -> float:
    """One of the law's optional factors: ``value`` (checked >= 0) if given, else the fitted
    constant ``name`` (0 where the calibration has none)."""
    if value is None:
        return _fitted(name, optional=True)
    return float(v.nonnegative(argument, value))


def mismatch_law(ratio, n, rho, c, b, k, g, h=0.0, thick=0.0):
    """s_c = q/(1 + h T + g q), q = c n^b (1 + k ρ) · ``ratio`` with ``ratio`` = D/(Y L²) and
    T = ``thick``: the threshold law on its ingredients [-] (module text; arrays broadcast).

    >>> float(mismatch_law(1e-3, 0.25, 2.0, 400.0, 1.0, 0.1, 0.0))   # 400 · 0.25 · 1.2 · 1e-3
    0.12
    >>> float(mismatch_law(1e-3, 0.25, 2.0, 400.0, 1.0, 0.1, 0.0, 100.0, 2e-3))  # 0.12/1.2
    0.1
    """
    q = c * n**b * (1.0 + k * rho) * ratio
    return q / (1.0 + h * thick + g * q)


def threshold_constant() -> float:
    """The fitted constant c of q = c n^b (1 + k ρ) D/(Y L²) [-]
    (``kiricalc/data/calibration.json``).

    Examples
    --------
    >>> threshold_constant() > 0
    True
    """
    return _fitted("threshold_constant")


def coverage_exponent() -> float:
    """The fitted exponent b of the coverage n in the threshold law [-].

    Examples
    --------
    >>> 0 < coverage_exponent() < 3
    True
    """
    return _fitted("threshold_coverage_exponent")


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


def kirigami_share(design):
    """ρ = 2 n E_k t_k / (E_s t_s): the two kirigami layers' stretching stiffness over the
    substrate's [-] (both unstretched), the threshold law's measure of how stiff the arms are.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.3, n=0.25)
    >>> s, kg = k.preset("substrate-fe"), k.preset("kg-fe")
    >>> abs(kirigami_share(d) - 0.5 * kg.E * kg.thickness / (s.E * s.thickness)) < 1e-15
    True
    """
    n = np.asarray(design.n, dtype=float)
    E_s, t_s = design.substrate.E, np.asarray(design.substrate.thickness, dtype=float)
    return v.scalar_or_array(2.0 * n * design.kirigami.E * design.kirigami.thickness / (E_s * t_s))


def thickness_share(design):
    """T = (n E_k/E_s)(t_s/L)²: the substrate's thickness over the size, squared, weighted by
    the arms' stiffness and width [-] (both layers unstretched), the threshold law's measure of
    how small the sheet is for its substrate.

    Examples
    --------
    >>> import kiricalc as k
    >>> s, kg = k.preset("substrate-fe"), k.preset("kg-fe")
    >>> d = k.Design(s, kg, L=0.03, lam=1.3, n=0.25)
    >>> abs(thickness_share(d) - 0.25 * kg.E / s.E * (s.thickness / 0.03) ** 2) < 1e-17
    True
    """
    n = np.asarray(design.n, dtype=float)
    t_s = np.asarray(design.substrate.thickness, dtype=float)
    L = np.asarray(design.L, dtype=float)
    return v.scalar_or_array(n * design.kirigami.E / design.substrate.E * (t_s / L) ** 2)


def critical_mismatch(
    design, *, constant=None, exponent=None, kirigami=None, saturation=None, thickness=None
):
    """s_c = q/(1 + h T + g q), q = c n^b (1 + k ρ) D/(Y L²), T = (n E_k/E_s)(t_s/L)²: the
    mismatch strain 1 − 1/λ at which the trilayer buckles [-] (module text).

    Parameters
    ----------
    design : kiricalc.Design
    constant, exponent, kirigami, saturation, thickness : float, optional
        c, b, k, g and h; by default the ones fitted to the FE.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.3, n=0.263)
    >>> s = critical_mismatch(d, constant=30.0, exponent=1.0, kirigami=0.0, saturation=0.0,
    ...                       thickness=0.0)
    >>> abs(s - 30.0 * 0.263 * stiffness_ratio(d) / 0.04 ** 2) < 1e-15
    True
    """
    c = threshold_constant() if constant is None else float(v.nonnegative("constant", constant))
    b = coverage_exponent() if exponent is None else float(v.check("exponent", exponent, lo=0.0))
    k = _factor("kirigami", kirigami, "threshold_kirigami_constant")
    g = _factor("saturation", saturation, "threshold_saturation")
    h = _factor("thickness", thickness, "threshold_thickness_constant")
    n = np.asarray(design.n, dtype=float)
    rho = np.asarray(kirigami_share(design), dtype=float)
    thick = np.asarray(thickness_share(design), dtype=float)
    ratio = _ratio(design) / np.asarray(design.L, dtype=float) ** 2
    return v.scalar_or_array(mismatch_law(ratio, n, rho, c, b, k, g, h, thick))


def threshold_estimate(
    design, *, constant=None, exponent=None, kirigami=None, saturation=None, thickness=None
):
    """The closed-form buckling threshold λ_c = 1/(1 − s_c) of ``design`` [-] (module text).

    A bilayer has no threshold: it bends as soon as the pre-stretch is released, and its λ_c
    is 1. Where s_c >= 1 (a plate so thick for its size that no pre-stretch buckles it) λ_c is
    inf.

    Parameters
    ----------
    design : kiricalc.Design
        Its pre-stretch is not used; every other field broadcasts.
    constant, exponent, kirigami, saturation, thickness : float, optional
        c, b, k, g and h of :func:`critical_mismatch`; by default the ones fitted to the FE.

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
    s_c = np.asarray(
        critical_mismatch(
            design,
            constant=constant,
            exponent=exponent,
            kirigami=kirigami,
            saturation=saturation,
            thickness=thickness,
        ),
        dtype=float,
    )
    if design.stack != "trilayer":
        return v.scalar_or_array(np.ones(s_c.shape))
    # 1/(1 − s) as s/(1 − s) + 1 loses nothing as s → 0; no pre-stretch reaches s >= 1
    safe = np.where(s_c < 1.0, s_c, 0.0)
    return v.scalar_or_array(np.where(s_c < 1.0, 1.0 + safe / (1.0 - safe), np.inf))
