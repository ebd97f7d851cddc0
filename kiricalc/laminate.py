"""Layer stacks: membrane stiffness, neutral axis and bending stiffness.

The bilayer is kirigami bonded on one face of the substrate, the trilayer on
both faces. Where the kirigami covers only an area fraction ``n`` of the
substrate, the paper mixes the covered and bare regions in parallel (a Voigt
average, eqs. be1 and be3), each region bending about its own neutral axis.

Every stiffness is written as a sum of non-negative terms (parallel-axis
terms in their pairwise form), so no result is a difference of large numbers
even at extreme modulus ratios, tiny thicknesses or tiny ``n``.
"""

from __future__ import annotations

import numpy as np

from . import _validate as v

__all__ = [
    "membrane_stiffness",
    "neutral_axis",
    "bending_stiffness_bilayer",
    "bending_stiffness_trilayer",
    "trilayer_excess_stiffness",
    "stiffness_ratio_sqrt",
    "laminate_stiffness",
]


def membrane_stiffness(E, t, nu=0.5):
    r"""In-plane (membrane) stiffness of an isotropic sheet.

    .. math:: C = \frac{E t}{1 - \nu^2}

    Parameters
    ----------
    E : float or array_like
        Young's modulus [Pa], > 0.
    t : float or array_like
        Thickness [m], > 0.
    nu : float or array_like, optional
        Poisson's ratio, in (−1, ½]; ½ (incompressible) by default.

    Returns
    -------
    C : float or ndarray
        Membrane stiffness [N/m]. The paper's C_s (below its eq. for E_s).

    Examples
    --------
    The paper's substrate, E = 6(C1 + C2) = 142.8 kPa, t = 1.1 mm:

    >>> round(membrane_stiffness(142.8e3, 1.1e-3), 6)
    209.44
    """
    E = v.positive("E", E, "Pa")
    t = v.positive("t", t, "m")
    nu = v.poisson(nu)
    return v.scalar_or_array(E * t / ((1.0 - nu) * (1.0 + nu)))


def _bilayer_inputs(E_s, t_s, E_k, t_k):
    return (
        v.positive("E_s", E_s, "Pa"),
        v.positive("t_s", t_s, "m"),
        v.positive("E_k", E_k, "Pa"),
        v.positive("t_k", t_k, "m"),
    )


def neutral_axis(E_s, t_s, E_k, t_k):
    r"""Neutral axis of the fully covered bilayer, from the substrate's free face.

    .. math:: \bar z = \frac{a_s t_s/2 + a_k (t_s + t_k/2)}{a_s + a_k},\qquad a = E t

    the paper's eq. be2 multiplied through by E_k (so that E_k → 0 is harmless).

    Parameters
    ----------
    E_s, t_s : float or array_like
        Substrate modulus [Pa] and thickness [m].
    E_k, t_k : float or array_like
        Kirigami modulus [Pa] and thickness [m].

    Returns
    -------
    zbar : float or ndarray
        Height of the neutral axis above the substrate's free face [m];
        between t_s/2 and t_s + t_k/2.

    Examples
    --------
    The paper's substrate under the kg kirigami:

    >>> round(neutral_axis(142.8e3, 1.1e-3, 614.4e3, 1.6e-3) * 1e3, 12)  # mm
    1.714003789075
    """
    E_s, t_s, E_k, t_k = _bilayer_inputs(E_s, t_s, E_k, t_k)
    a_s, a_k = E_s * t_s, E_k * t_k
    # Weighted mean of the two centroids written so both weights stay in [0, 1].
    w_k = 1.0 / (1.0 + a_s / a_k)
    w_s = 1.0 / (1.0 + a_k / a_s)
    return v.scalar_or_array(w_s * (0.5 * t_s) + w_k * (t_s + 0.5 * t_k))


def _checked(E_s, t_s, E_k, t_k, n, nu):
    E_s, t_s, E_k, t_k = _bilayer_inputs(E_s, t_s, E_k, t_k)
    return E_s, t_s, E_k, t_k, v.fraction("n", n), v.poisson(nu)


def stack_stiffnesses(E_s, t_s, E_k, t_k, n, nu):
    """D_bi, D_tri − D_bi and D_tri [N·m] for already validated float arrays.

    The shared kernel of the public functions and of :class:`kiricalc.Design`
    (which validates once, then evaluates many designs).
    """
    plate = 1.0 / ((1.0 - nu) * (1.0 + nu))
    d = 0.5 * (t_s + t_k)  # distance between the two layers' mid-planes
    a_s, a_k = E_s * t_s, E_k * t_k
    bare = E_s * t_s**3 / 12.0
    own_k = E_k * t_k**3 / 12.0
    shift = a_k * d * d
    ratio_k = 1.0 / (1.0 + a_s / a_k)  # a_k/(a_s + a_k), in [0, 1]
    # bilayer parallel-axis term a_s a_k d^2/(a_s + a_k) = shift * a_s/(a_s + a_k)
    D_bi = plate * (bare + n * (own_k + shift * (1.0 - ratio_k)))
    # (a_s + 2 a_k)/(a_s + a_k) = 1 + a_k/(a_s + a_k)
    dD = plate * n * (own_k + shift * (1.0 + ratio_k))
    D_tri = plate * (bare + 2.0 * n * (own_k + shift))
    return D_bi, dD, D_tri


def bending_stiffness_bilayer(E_s, t_s, E_k, t_k, n=1.0, nu=0.5):
    r"""Bending stiffness of the bilayer (kirigami on one face), eq. be3.

    .. math:: D_\mathrm{bi} = \frac{1}{1-\nu^2}\Big[\frac{E_s t_s^3}{12}
              + n\Big(\frac{E_k t_k^3}{12} + \frac{a_s a_k}{a_s + a_k}
              \Big(\frac{t_s + t_k}{2}\Big)^2\Big)\Big]

    which equals the paper's parallel-axis form about the neutral axis z̄ of
    eq. be2 (checked symbolically in :mod:`kiricalc.symbolic`).

    Parameters
    ----------
    E_s, t_s : float or array_like
        Substrate Young's modulus [Pa] and thickness [m].
    E_k, t_k : float or array_like
        Kirigami Young's modulus [Pa] and thickness [m].
    n : float or array_like, optional
        Area fraction of the substrate covered by kirigami, in [0, 1]; 1 by default.
    nu : float or array_like, optional
        Shared Poisson's ratio, in (−1, ½]; ½ by default.

    Returns
    -------
    D_bi : float or ndarray
        Bending stiffness per unit width [N·m].

    Examples
    --------
    Paper substrate with kg kirigami, fully covered:

    >>> D = bending_stiffness_bilayer(142.8e3, 1.1e-3, 614.4e3, 1.6e-3)
    >>> print(f"{D:.12e}")
    6.298538873382e-04
    """
    D_bi, _, _ = stack_stiffnesses(*_checked(E_s, t_s, E_k, t_k, n, nu))
    return v.scalar_or_array(D_bi)


def bending_stiffness_trilayer(E_s, t_s, E_k, t_k, n=1.0, nu=0.5):
    r"""Bending stiffness of the symmetric trilayer (kirigami on both faces), eq. be1.

    .. math:: D_\mathrm{tri} = \frac{1}{1-\nu^2}\Big[\frac{E_s t_s^3}{12}
              + 2n E_k\Big(\frac{t_k^3}{12} + t_k\Big(\frac{t_k + t_s}{2}\Big)^2\Big)\Big]

    The neutral axis is the substrate's mid-plane by symmetry.

    Parameters
    ----------
    E_s, t_s, E_k, t_k, n, nu
        As in :func:`bending_stiffness_bilayer`.

    Returns
    -------
    D_tri : float or ndarray
        Bending stiffness per unit width [N·m].

    Examples
    --------
    >>> D = bending_stiffness_trilayer(142.8e3, 1.1e-3, 614.4e3, 1.6e-3)
    >>> print(f"{D:.12e}")
    5.357933466667e-03
    """
    _, _, D_tri = stack_stiffnesses(*_checked(E_s, t_s, E_k, t_k, n, nu))
    return v.scalar_or_array(D_tri)


def trilayer_excess_stiffness(E_s, t_s, E_k, t_k, n=1.0, nu=0.5):
    r"""D_tri − D_bi, as a sum of positive terms.

    .. math:: D_\mathrm{tri} - D_\mathrm{bi} = \frac{n}{1-\nu^2}\Big[\frac{E_k t_k^3}{12}
              + a_k d^2\,\frac{a_s + 2a_k}{a_s + a_k}\Big],\qquad d = \frac{t_s + t_k}{2}

    Subtracting the two stiffnesses directly loses all digits when n is tiny.

    Returns
    -------
    dD : float or ndarray
        Excess bending stiffness of the trilayer over the bilayer [N·m].

    Examples
    --------
    >>> dD = trilayer_excess_stiffness(142.8e3, 1.1e-3, 614.4e3, 1.6e-3, n=1e-12)
    >>> print(f"{dD:.12e}")
    4.728079579328e-15
    """
    _, dD, _ = stack_stiffnesses(*_checked(E_s, t_s, E_k, t_k, n, nu))
    return v.scalar_or_array(dD)


def stiffness_ratio_sqrt(E_s, t_s, E_k, t_k, n=1.0, nu=0.5):
    r"""The size rescaling factor ρ = √(D_tri/D_bi) and ρ − 1.

    Computed as ρ − 1 = r/(1 + √(1 + r)) with r = (D_tri − D_bi)/D_bi, so that
    ρ − 1 keeps its relative precision when n → 0 (where ρ − 1 ∝ n).

    Returns
    -------
    rho, rho_minus_1 : float or ndarray
        ρ [-] (ρ = 1 at n = 0) and ρ − 1 [-].

    Examples
    --------
    >>> rho, rm1 = stiffness_ratio_sqrt(142.8e3, 1.1e-3, 614.4e3, 1.6e-3)
    >>> round(rho, 12), round(rm1, 12)
    (2.916612623418, 1.916612623418)
    """
    D_bi, dD, _ = stack_stiffnesses(*_checked(E_s, t_s, E_k, t_k, n, nu))
    rm1 = rho_minus_one(D_bi, dD)
    return v.scalar_or_array(1.0 + rm1), v.scalar_or_array(rm1)


def rho_minus_one(D_bi, dD):
    """ρ − 1 = √(1 + r) − 1 with r = dD/D_bi, without cancellation."""
    r = dD / D_bi
    return r / (1.0 + np.sqrt(1.0 + r))


def laminate_stiffness(E, t, nu=0.5):
    r"""Bending stiffness of any stack of bonded isotropic layers about its neutral axis.

    Classical laminate theory's :math:`D - B^2/A` for one direction, with
    :math:`Q_i = E_i/(1-\nu_i^2)`, :math:`A = \sum Q_i t_i`,
    :math:`B = \sum Q_i t_i z_i`, :math:`D = \sum Q_i(t_i^3/12 + t_i z_i^2)`,
    evaluated in the cancellation-free pairwise form

    .. math:: D - \frac{B^2}{A} = \sum_i \frac{Q_i t_i^3}{12}
              + \frac{1}{A}\sum_{i<j} Q_i t_i\, Q_j t_j\,(z_i - z_j)^2

    where :math:`z_i` are the layers' mid-plane heights.

    Parameters
    ----------
    E : sequence of float or array_like
        Young's modulus of each layer, bottom to top [Pa], > 0.
    t : sequence of float or array_like
        Thickness of each layer, bottom to top [m], > 0; same length as ``E``.
    nu : float or sequence, optional
        Poisson's ratio, shared or per layer, in (−1, ½]; ½ by default.

    Returns
    -------
    D : float or ndarray
        Bending stiffness per unit width [N·m]. Each layer's entries broadcast
        against each other, so one call evaluates many stacks.

    Examples
    --------
    The trilayer of eq. be1 as a stack kirigami/substrate/kirigami:

    >>> D = laminate_stiffness([614.4e3, 142.8e3, 614.4e3], [1.6e-3, 1.1e-3, 1.6e-3])
    >>> print(f"{D:.12e}")
    5.357933466667e-03
    """
    if not (hasattr(E, "__len__") and hasattr(t, "__len__")):
        raise ValueError(
            "arguments 'E' and 't' must be sequences, one entry per layer "
            f"bottom to top; got E={E!r}, t={t!r}"
        )
    if len(E) != len(t) or len(E) == 0:
        raise ValueError(
            f"arguments 'E' and 't' must have the same, non-zero number of layers; "
            f"got {len(E)} and {len(t)}"
        )
    layers = len(E)
    nus = list(nu) if isinstance(nu, (list, tuple)) else [nu] * layers
    if len(nus) != layers:
        raise v.ArgumentError("nu", f"must be one value or one per layer ({layers}); got {nu!r}")
    Es = [_layer("E", i, e, "Pa") for i, e in enumerate(E)]
    ts = [_layer("t", i, x, "m") for i, x in enumerate(t)]
    Qs = [e / ((1.0 - p) * (1.0 + p)) for e, p in zip(Es, (v.poisson(p) for p in nus))]
    a = [q * x for q, x in zip(Qs, ts)]
    own = sum(q * x**3 / 12.0 for q, x in zip(Qs, ts))
    A = sum(a)
    pairs = 0.0
    for i in range(layers):
        for j in range(i + 1, layers):
            # mid-plane gap summed from thicknesses, not as z_j - z_i (no cancellation)
            gap = 0.5 * ts[i] + sum(ts[i + 1 : j], 0.0) + 0.5 * ts[j]
            pairs = pairs + a[i] * a[j] * gap * gap
    return v.scalar_or_array(own + pairs / A)


def _layer(name: str, index: int, value, unit: str):
    """One layer's entry, > 0; an error names the argument and the layer (0-based)."""
    try:
        return v.positive(name, value, unit)
    except v.ArgumentError as err:
        raise v.ArgumentError(name, err.detail, element=index) from None
