"""Height laws: normalised height H/L of the buckled shape from κL, and back.

Every law is strictly increasing in x = κL, so "the same H/L" always means
"the same κL"; this is what makes the bilayer → trilayer rescaling work. The laws are
registered in :data:`HEIGHT_LAWS` (``pyramid``, ``cap``); :func:`register_height_law` adds one,
and every function here, :class:`kiricalc.Design`'s ``shape`` and the CLI's ``--shape`` take it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import _validate as v

__all__ = [
    "SHAPES",
    "HEIGHT_LAWS",
    "HeightLaw",
    "register_height_law",
    "height_ratio",
    "height_deficit",
    "curvature_length",
    "curvature_length_for_height",
    "CAP_LIMIT",
]

#: κL beyond which the spherical cap cannot exist (H/L would exceed ½).
CAP_LIMIT = 4.0


@dataclass(frozen=True)
class HeightLaw:
    """A height law H/L = f(κL), increasing, and what bounds it.

    Attributes
    ----------
    name : str
        The ``shape`` that names it.
    height : callable
        f: κL (ndarray >= 0) -> H/L.
    curvature : callable
        f⁻¹: H/L (ndarray in [0, ``hl_max``]) -> κL.
    hl_max : float
        The largest H/L the law gives (½ for both built-in laws).
    reaches_max : bool
        Whether ``hl_max`` itself is reached (the cap, at κL = 4) or only approached (the
        pyramid saturates).
    kl_max : float
        The largest κL at which the shape exists (the cap's 4; inf for the pyramid).
    curvature_for_height : callable, optional
        y = κH -> κL solving x·f(x) = y (fixed κ, free L); None: solved by bisection.
    """

    name: str
    height: Callable
    curvature: Callable
    hl_max: float
    reaches_max: bool
    kl_max: float = np.inf
    curvature_for_height: Callable | None = None


#: name -> HeightLaw; ``SHAPES`` is the same registry (membership and iteration give names)
HEIGHT_LAWS: dict[str, HeightLaw] = {}
SHAPES = HEIGHT_LAWS


def register_height_law(law: HeightLaw) -> None:
    """Add ``law`` to :data:`HEIGHT_LAWS` (its name must be new).

    Examples
    --------
    A law that saturates at H/L = 1, h = x/(x + 8), with its inverse x = 8h/(1 − h):

    >>> soft = HeightLaw("soft", lambda x: x / (x + 8.0), lambda h: 8.0 * h / (1.0 - h),
    ...                  hl_max=1.0, reaches_max=False)
    >>> register_height_law(soft)
    >>> height_ratio(8.0, "soft"), curvature_length(0.5, "soft")
    (0.5, 8.0)
    >>> x = curvature_length_for_height(2.0, "soft")    # x·f(x) = κH, by bisection
    >>> round(x * height_ratio(x, "soft"), 12)
    2.0
    >>> del HEIGHT_LAWS["soft"]
    """
    if not isinstance(law, HeightLaw):
        raise v.ArgumentError("law", f"must be a HeightLaw; got {law!r}")
    if law.name in HEIGHT_LAWS:
        raise v.ArgumentError("law", f"must have a new name; {law.name!r} is registered already")
    HEIGHT_LAWS[law.name] = law


def _law(shape: str) -> HeightLaw:
    if shape not in HEIGHT_LAWS:
        raise v.ArgumentError("shape", f"must be one of {tuple(HEIGHT_LAWS)}; got {shape!r}")
    return HEIGHT_LAWS[shape]


def _shape(shape: str) -> str:
    return _law(shape).name


def _solve_x_f(law: HeightLaw, y):
    """x >= 0 with x·f(x) = y, by bisection (x·f(x) is increasing); to the last bit."""
    y = np.asarray(y, dtype=float)
    hi = np.maximum(1.0, y)
    while True:  # a bracket: grow hi until x·f(x) reaches y
        short = hi * law.height(hi) < y
        if not short.any():
            break
        hi = np.where(short, 2.0 * hi, hi)
    lo = np.zeros_like(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        below = mid * law.height(mid) < y
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        if np.all(hi - lo <= 4 * np.finfo(float).eps * hi):
            break
    return 0.5 * (lo + hi)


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
    return v.scalar_or_array(_law(shape).height(x))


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
    law = _law(shape)
    h = v.check("hl", hl, lo=0.0, hi=law.hl_max, hi_open=not law.reaches_max)
    return v.scalar_or_array(law.curvature(h))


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
    law = _law(shape)
    if law.curvature_for_height is None:
        return v.scalar_or_array(_solve_x_f(law, y))
    return v.scalar_or_array(law.curvature_for_height(y))


register_height_law(
    HeightLaw(
        "pyramid",  # eq50, its typo fixed: x / (2 sqrt(x² + 16))
        lambda x: x / (2.0 * np.hypot(x, 4.0)),
        lambda h: 8.0 * h / np.sqrt((1.0 - 2.0 * h) * (1.0 + 2.0 * h)),
        hl_max=0.5,
        reaches_max=False,
        curvature_for_height=lambda y: np.sqrt(2.0 * y * (y + np.hypot(y, 4.0))),
    )
)
register_height_law(
    HeightLaw(
        "cap",  # eq. rel: x / 8, up to the hemisphere at x = 4
        lambda x: x / 8.0,
        lambda h: 8.0 * h,
        hl_max=0.5,
        reaches_max=True,
        kl_max=CAP_LIMIT,
        curvature_for_height=lambda y: np.sqrt(8.0 * y),
    )
)
