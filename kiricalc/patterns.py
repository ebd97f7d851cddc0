"""Area fractions of the paper's kirigami patterns (the ``n`` of eqs. be1 and be3)."""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = ["cross_area_fraction", "area_fraction", "PATTERNS"]

#: the patterns a design can name: the paper's cross, or kirigami over the whole substrate
PATTERNS = ("cross", "full")


def cross_area_fraction(w_over_L=1.0 / 12.0, substrate_scale=1.1):
    r"""Area fraction of the diamond substrate covered by the paper's cross.

    The cross has two arms of width w along x and y whose tip corners lie on
    the circle of radius L/2 (so each arm is :math:`\sqrt{L^2 - w^2}` long);
    the substrate is a square rotated 45° with its vertices on the axes at
    ``substrate_scale``·L/2 (the geometry of the paper's FE model).

    .. math:: n = \frac{2w\sqrt{L^2 - w^2} - w^2}{2\,(\tfrac12 \mathrm{scale}\,L)^2}

    Parameters
    ----------
    w_over_L : float or array_like, optional
        Arm width over tip-to-tip length, in (0, 1/√2]; the paper's 1/12 by default.
    substrate_scale : float or array_like, optional
        Substrate vertex distance over L/2, >= 1; the paper's 1.1 by default.

    Returns
    -------
    n : float or ndarray
        Covered area fraction [-].

    Examples
    --------
    >>> round(cross_area_fraction(), 12)
    0.263045471605
    """
    w = v.check("w_over_L", w_over_L, lo=0.0, hi=2**-0.5, lo_open=True)
    scale = v.check("substrate_scale", substrate_scale, lo=1.0)
    cross = 2.0 * w * np.sqrt((1.0 - w) * (1.0 + w)) - w * w
    return v.scalar_or_array(cross / (0.5 * scale * scale))


def area_fraction(pattern: str = "cross") -> float:
    """The coverage n of a named pattern at the paper's proportions.

    Parameters
    ----------
    pattern : {"cross", "full"}
        The paper's cross (arms of width L/12 on the diamond substrate of scale 1.1, as its FE
        model has them), or kirigami over the whole substrate.

    Returns
    -------
    n : float
        Covered area fraction [-].

    Examples
    --------
    >>> round(area_fraction("cross"), 12), area_fraction("full")
    (0.263045471605, 1.0)
    """
    if pattern not in PATTERNS:
        raise v.ArgumentError("pattern", f"must be one of {list(PATTERNS)}; got {pattern!r}")
    return float(cross_area_fraction()) if pattern == "cross" else 1.0
