"""The bare flap between two arms of a cross: the height at which its free edge goes slack.

The cross's substrate is a square whose corners lie on the arms' axes, beyond the arms' ends.
Between two neighbouring arms its edge is bare substrate, and released it would shrink by 1/λ:
its natural length is the stretched plan's over λ. When the arms stand up, their ends, and the
corners with them, come closer together. Once the chord between two neighbouring corners is
shorter than the edge's natural length, the edge is slack and the flap must fold, in towards
the axis or out. The two folds are the cross's two buckling modes of each sign at large L
(``kiricalc.fe.modes`` finds them): a second mode can exist only where the first one's height
exceeds the slack height.

Assumptions: each arm is straight, from the centre to the corner on its axis, at the corner's
distance a from the centre times the arm's in-plane stretch s; neighbouring arms are 90° apart.
The corner then lies at a horizontal distance a√(s² − (2H/L)²) from the axis, and the chord
between two neighbouring corners is √2 times that. The edge's natural length is √2 a/λ. So the
edge goes slack above

    H/L = ½ √(s² − λ⁻²),

which does not depend on a. The arm's stretch s is that of the bonded stack in linear balance:
the substrate's membrane stiffness C_s pulls it towards 1/λ, the kirigami's C_k holds it at 1:

    s = (C_s + C_k) / (λ C_s + C_k).

Arms that curve (they do) bring the corners closer than straight ones, so the edge goes slack a
little below this height.

Only numpy is imported.
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = ["arm_stretch", "flap_slack_height", "flap_slack_height_of"]


def arm_stretch(C_s, C_k, *, lam=None, eps=None):
    r"""In-plane stretch of a covered arm, from the stretched plan [-].

    .. math::

        s = \frac{C_s + C_k}{\lambda C_s + C_k}
          = 1 - \frac{\varepsilon C_s}{(1 + \varepsilon) C_s + C_k}

    Parameters
    ----------
    C_s : float or array_like
        Membrane stiffness of the substrate [N/m], > 0.
    C_k : float or array_like
        Membrane stiffness of the kirigami layers together [N/m], >= 0 (two layers in a
        trilayer).
    lam, eps : float or array_like
        The pre-stretch λ >= 1, or the pre-strain ε = λ − 1 >= 0 (exactly one).

    Returns
    -------
    s : float or ndarray
        In (1/λ, 1]: 1 when there is no mismatch or no substrate, 1/λ with no kirigami.

    Examples
    --------
    >>> arm_stretch(100.0, 300.0, lam=2.0)
    0.8
    >>> arm_stretch(100.0, 0.0, lam=2.0)
    0.5
    """
    e = v.prestrain(lam, eps)
    C_s = v.positive("C_s", C_s, "N/m")
    C_k = v.nonnegative("C_k", C_k, "N/m")
    return v.scalar_or_array(1.0 - e * C_s / ((1.0 + e) * C_s + C_k))


def flap_slack_height(s, *, lam=None, eps=None):
    r"""Height ratio H/L above which the flap's edge between two arms is slack [-].

    .. math:: \frac{H}{L} = \tfrac12 \sqrt{s^2 - \lambda^{-2}}

    Parameters
    ----------
    s : float or array_like
        The arms' in-plane stretch (:func:`arm_stretch`), in (0, 1].
    lam, eps : float or array_like
        The pre-stretch λ >= 1, or the pre-strain ε = λ − 1 >= 0 (exactly one).

    Returns
    -------
    hl : float or ndarray
        0 where s <= 1/λ (the edge is slack in the flat sheet); at most ½.

    Examples
    --------
    Rigid arms (s = 1) at λ = 2: ½ √(3/4)

    >>> round(flap_slack_height(1.0, lam=2.0), 12)
    0.433012701892
    """
    e = v.prestrain(lam, eps)
    s = v.check("s", s, lo=0.0, hi=1.0, lo_open=True)
    # s² − λ⁻² = (sλ − 1)(sλ + 1)/λ², and sλ − 1 cancels near s = 1/λ. It is formed from
    # exact products: for s >= ½ as (s − 1) + s·ε (s − 1 exact; near the cancellation fl(s·ε)
    # lies within a factor 2 of 1 − s, so their sum is exact too), which keeps the digits of a
    # small ε; below ½ (λ > 2, where 1 + ε is exact) as sλ − 1 (fl(sλ) − 1 exact likewise)
    lam_ = 1.0 + e
    q, q_err = _two_product(s, e)
    p, p_err = _two_product(s, lam_)
    gap = np.where(s >= 0.5, ((s - 1.0) + q) + q_err, (p - 1.0) + p_err)
    gap = np.maximum(gap, 0.0)
    return v.scalar_or_array(0.5 * np.sqrt(gap * (s * lam_ + 1.0)) / lam_)


def _two_product(a, b):
    """(p, err) with p = fl(a·b) and p + err = a·b exactly (Dekker, Veltkamp's split)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    p = a * b
    split = 134217729.0  # 2**27 + 1

    def halves(x):
        t = split * x
        hi = t - (t - x)
        return hi, x - hi

    ah, al = halves(a)
    bh, bl = halves(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def flap_slack_height_of(design):
    """:func:`flap_slack_height` of a :class:`~kiricalc.Design` at its pre-stretch [-]: C_s
    of its substrate (thinned to t_s/λ² when the design says so), C_k of its kirigami layers
    (two in a trilayer, one in a bilayer), E t / (1 − ν²) each.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.08, lam=1.3, thinning=True)
    >>> round(flap_slack_height_of(d), 4)
    0.309
    """
    e = np.asarray(design.lam, dtype=float) - 1.0
    t_s = design._substrate_thickness(e)
    nu = np.asarray(design.nu, dtype=float)
    C_s = design.substrate.E * t_s / (1.0 - nu * nu)
    layers = 2 if design.stack == "trilayer" else 1
    C_k = layers * design.kirigami.E * np.asarray(design.kirigami.thickness) / (1.0 - nu * nu)
    return flap_slack_height(arm_stretch(C_s, C_k, eps=e), eps=e)
