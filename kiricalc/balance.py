"""Energy balance: the curvature released stretching energy buys in bending.

The paper sets the substrate's stretching energy equal to the composite's
bending energy on the same area, ½Dκ², and measures the mismatch strain
against the stretched (bonded) length, s = ε/(1 + ε) = 1 − 1/λ.
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = ["mismatch_strain", "curvature", "curvature_from_energy"]


def mismatch_strain(*, lam=None, eps=None):
    r"""Mismatch strain measured against the bonded length, s = ε/(1 + ε).

    Parameters
    ----------
    lam, eps : float or array_like
        Stretch λ >= 1 or pre-strain ε >= 0 [-]; exactly one.

    Returns
    -------
    s : float or ndarray
        s in [0, 1) [-]. Formed from ε, not as 1 − 1/λ, so it keeps full
        relative precision as λ → 1.

    Examples
    --------
    >>> mismatch_strain(lam=1.25)
    0.2
    """
    e = v.prestrain(lam, eps)
    return v.scalar_or_array(e / (1.0 + e))


def curvature(C_s, D, *, lam=None, eps=None):
    r"""Curvature from the balance of stretching and bending energy, eq. part1.

    .. math:: \kappa = \sqrt{\frac{C_s}{D}}\,\frac{\varepsilon}{1+\varepsilon}

    Parameters
    ----------
    C_s : float or array_like
        Substrate membrane stiffness E_s t_s/(1 − ν²) [N/m], > 0.
    D : float or array_like
        Bending stiffness of the stack (D_bi or D_tri) [N·m], > 0.
    lam, eps : float or array_like
        Stretch λ >= 1 or pre-strain ε >= 0 [-]; exactly one.

    Returns
    -------
    kappa : float or ndarray
        Curvature [1/m].

    Notes
    -----
    This is ½C_sε² = ½Dκ² with ε replaced by s = ε/(1 + ε). For the exact
    Mooney-Rivlin energy instead, see :func:`curvature_from_energy`.

    Examples
    --------
    Paper substrate (C_s = 209.44 N/m) on a kg trilayer (D = 4.60992e-3 N·m), λ = 1.4:

    >>> round(curvature(209.44, 4.60992e-3, lam=1.4), 9)
    60.89968915
    """
    C_s = v.positive("C_s", C_s, "N/m")
    D = v.positive("D", D, "N m")
    e = v.prestrain(lam, eps)
    return v.scalar_or_array(np.sqrt(C_s / D) * (e / (1.0 + e)))


def curvature_from_energy(U, D, *, lam=None, eps=None):
    r"""Curvature from a given stretching energy per unit area.

    .. math:: \kappa = \frac{1}{1+\varepsilon}\sqrt{\frac{2U}{D}}

    With U = ½C_sε² this is :func:`curvature` exactly; with U = W·t_s (the
    exact Mooney-Rivlin energy, :func:`kiricalc.mr_energy`) it is the
    "exact-energy" option of :class:`kiricalc.Design`, about √3 times larger
    at small strain (W ≈ 2Eε² against ½(C_s/t_s)ε² = ⅔Eε² for ν = ½).

    Parameters
    ----------
    U : float or array_like
        Stretching energy per unit area [J/m²], >= 0.
    D : float or array_like
        Bending stiffness [N·m], > 0.
    lam, eps : float or array_like
        Stretch λ >= 1 or pre-strain ε >= 0 [-]; exactly one.

    Returns
    -------
    kappa : float or ndarray
        Curvature [1/m].

    Examples
    --------
    >>> round(curvature_from_energy(0.5 * 209.44 * 0.4**2, 4.60992e-3, lam=1.4), 9)
    60.89968915
    """
    U = v.nonnegative("U", U, "J/m^2")
    D = v.positive("D", D, "N m")
    e = v.prestrain(lam, eps)
    return v.scalar_or_array(np.sqrt(2.0 * U / D) / (1.0 + e))
