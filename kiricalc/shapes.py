"""Height laws: normalised height H/L of the buckled shape from κL, and back.

Both laws are strictly increasing in x = κL, so "the same H/L" always means
"the same κL"; this is what makes the bilayer → trilayer rescaling work.
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = [
    "SHAPES",
    "height_ratio",
    "height_deficit",
    "curvature_length",
    "curvature_length_for_height",
    "CAP_LIMIT",
]

SHAPES = ("pyramid", "cap")
#: κL beyond which the spherical cap cannot exist (H/L would exceed ½).
CAP_LIMIT = 4.0


def _shape(shape: str) -> str:
    if shape not in SHAPES:
        raise v.ArgumentError("shape", f"must be one of {SHAPES}; got {shape!r}")
    return shape


def height_ratio(kL, shape="pyramid"):
    r"""Normalised height H/L of the buckled shape, eqs. eq50 and rel.

    Pyramid (eq50, typo fixed: the paper's middle term lacks the ½):

    .. math:: \frac{H}{L} = \frac{1}{2}\sin\Big[\arctan\frac{\kappa L}{4}\Big]
              = \frac{\kappa L}{2\sqrt{(\kappa L)^2 + 16}}

    Spherical cap (eq. rel / spherickappa): :math:`H/L = \kappa L/8`.

    Parameters
    ----------
    kL : float or array_like
        Dimensionless curvature κL >= 0 [-].
    shape : {"pyramid", "cap"}
        Which height law.

    Returns
    -------
    hl : float or ndarray
        H/L [-]. The pyramid law saturates at ½. The cap law is geometrically
        possible only for κL <= 4 (H/L <= ½); it is returned past that
        unchanged, and :class:`kiricalc.Design` flags such results.

    Examples
    --------
    >>> height_ratio(4.0)
    0.35355339059327373
    >>> height_ratio(4.0, "cap")
    0.5
    """
    x = v.nonnegative("kL", kL)
    if _shape(shape) == "cap":
        return v.scalar_or_array(x / 8.0)
    return v.scalar_or_array(x / (2.0 * np.hypot(x, 4.0)))


def height_deficit(kL):
    r"""½ − H/L of the pyramid law, accurate where H/L rounds to ½.

    .. math:: \frac12 - \frac{H}{L} = \frac{8}{h\,(h + \kappa L)},\qquad h = \sqrt{(\kappa L)^2 +
    16}

    Parameters
    ----------
    kL : float or array_like
        Dimensionless curvature κL >= 0 [-].

    Returns
    -------
    gap : float or ndarray
        ½ − H/L [-], with full relative precision up to κL ≈ 1e150.

    Examples
    --------
    >>> height_deficit(1e12)
    4e-24
    """
    x = v.nonnegative("kL", kL)
    h = np.hypot(x, 4.0)
    return v.scalar_or_array((8.0 / h) / (h + x))


def curvature_length(hl, shape="pyramid"):
    r"""Inverse of :func:`height_ratio`: the κL that gives the target H/L.

    Pyramid: :math:`\kappa L = 8h/\sqrt{(1-2h)(1+2h)}` for 0 <= h < ½;
    cap: :math:`\kappa L = 8h` for 0 <= h <= ½.

    Parameters
    ----------
    hl : float or array_like
        Target H/L [-].
    shape : {"pyramid", "cap"}

    Returns
    -------
    kL : float or ndarray
        Dimensionless curvature κL [-].

    Raises
    ------
    ValueError
        if the target is outside the law's range (the pyramid never reaches ½;
        a cap taller than L/2 does not exist). The inverse-design functions of
        :mod:`kiricalc.design` report such targets as infeasible instead.

    Examples
    --------
    >>> curvature_length(0.35355339059327373)
    3.9999999999999996
    >>> curvature_length(0.25, "cap")
    2.0
    """
    if _shape(shape) == "cap":
        h = v.check("hl", hl, lo=0.0, hi=0.5)
        return v.scalar_or_array(8.0 * h)
    h = v.check("hl", hl, lo=0.0, hi=0.5, hi_open=True)
    return v.scalar_or_array(8.0 * h / np.sqrt((1.0 - 2.0 * h) * (1.0 + 2.0 * h)))


def curvature_length_for_height(kappa_H, shape="pyramid"):
    r"""κL that gives a target absolute height H when κ is fixed and L is free.

    With y = κH: since H = L·f(κL), y = x·f(x) with x = κL. For the pyramid
    :math:`x = \sqrt{2y\,(y + \sqrt{y^2 + 16})}`; for the cap :math:`x = \sqrt{8y}`.

    Parameters
    ----------
    kappa_H : float or array_like
        The product κH >= 0 [-].
    shape : {"pyramid", "cap"}

    Returns
    -------
    kL : float or ndarray
        κL [-]. For the cap the result may exceed 4 (check before trusting it).

    Examples
    --------
    >>> x = curvature_length_for_height(0.5)
    >>> round(x * height_ratio(x), 15)
    0.5
    """
    y = v.nonnegative("kappa_H", kappa_H)
    if _shape(shape) == "cap":
        return v.scalar_or_array(np.sqrt(8.0 * y))
    return v.scalar_or_array(np.sqrt(2.0 * y * (y + np.hypot(y, 4.0))))
