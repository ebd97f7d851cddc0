"""Incompressible Mooney-Rivlin sheets under equibiaxial stretch, and the paper's presets.

Stretches are (λ, λ, λ⁻²) with λ = 1 + ε. Everything is computed from the
pre-strain ε so that designs with λ close to 1 keep full relative precision.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from functools import lru_cache


from . import _validate as v

__all__ = ["mr_modulus", "mr_energy", "mr_stress", "Material", "preset", "presets"]


def mr_modulus(C1, C2):
    r"""Small-strain Young's modulus of an incompressible Mooney-Rivlin solid.

    .. math:: E = 6 (C_1 + C_2)

    Parameters
    ----------
    C1, C2 : float or array_like
        Mooney-Rivlin constants [Pa]; ``C1 + C2 > 0``.

    Returns
    -------
    E : float or ndarray
        Young's modulus [Pa]; the matching Poisson ratio is 1/2.

    Notes
    -----
    The shear modulus is μ = 2(C1 + C2) and E = 2μ(1 + ν) with ν = 1/2.
    The paper uses this E in C_s and in the bending stiffnesses (eqs. be1, be3).

    Examples
    --------
    The paper's substrate (C1 = 22.1 kPa, C2 = 1.7 kPa):

    >>> mr_modulus(22.1e3, 1.7e3)
    142800.0
    """
    c1, c2 = v.mooney_rivlin(C1, C2)
    return v.scalar_or_array(6.0 * (c1 + c2))


def _inverse_squares(eps):
    lam = 1.0 + eps
    return lam, 1.0 / (lam * lam)


def mr_energy(C1, C2, *, lam=None, eps=None):
    r"""Equibiaxial strain energy per reference volume of incompressible Mooney-Rivlin.

    .. math:: W = C_1(2\lambda^2 + \lambda^{-4} - 3) + C_2(\lambda^4 + 2\lambda^{-2} - 3)

    evaluated as :math:`W = q^2[C_1(2\lambda^{-2} + \lambda^{-4}) + C_2(1 + 2\lambda^{-2})]`
    with :math:`q = \varepsilon(2 + \varepsilon) = \lambda^2 - 1`, which has no
    cancellation as ε → 0 (the textbook form returns 0 at ε = 1e-9).

    Parameters
    ----------
    C1, C2 : float or array_like
        Mooney-Rivlin constants [Pa]; ``C1 + C2 > 0``.
    lam : float or array_like, optional
        Equibiaxial stretch λ >= 1 [-].
    eps : float or array_like, optional
        Pre-strain ε = λ − 1 >= 0 [-]. Give exactly one of ``lam`` and ``eps``.

    Returns
    -------
    W : float or ndarray
        Strain energy per unit reference (unstretched) volume [J/m³].

    Notes
    -----
    The paper's stretching energy (eq. above ``part1``, bold E_s) is W·A·t_s.
    For small ε, W ≈ 12(C1 + C2)ε² = 2Eε², three times the paper's ½·(C_s/t_s)·ε²
    with C_s = E t_s/(1 − ν²) and ν = ½ (see ``docs/theory.md``).

    Examples
    --------
    >>> round(mr_energy(22.1e3, 1.7e3, lam=1.4), 6)
    29250.225206
    >>> mr_energy(22.1e3, 1.7e3, eps=1e-9)  # ≈ 12 (C1 + C2) ε² = 2.856e-13
    2.8559999955120006e-13
    """
    c1, c2 = v.mooney_rivlin(C1, C2)
    e = v.prestrain(lam, eps)
    _, inv2 = _inverse_squares(e)
    q = e * (2.0 + e)
    bracket = c1 * (inv2 * (2.0 + inv2)) + c2 * (1.0 + 2.0 * inv2)
    return v.scalar_or_array(q * q * bracket)


def mr_stress(C1, C2, *, lam=None, eps=None):
    r"""Equibiaxial in-plane Cauchy stress of incompressible Mooney-Rivlin (plane stress).

    .. math:: \sigma = 2C_1(\lambda^2 - \lambda^{-4}) - 2C_2(\lambda^{-2} - \lambda^4)
              = \frac{\lambda}{2}\frac{dW}{d\lambda}

    evaluated as :math:`\sigma = 2q(1 + \lambda^{-2} + \lambda^{-4})(C_1 + C_2\lambda^2)`,
    with :math:`q = \varepsilon(2 + \varepsilon)`.

    Parameters
    ----------
    C1, C2 : float or array_like
        Mooney-Rivlin constants [Pa]; ``C1 + C2 > 0``.
    lam, eps : float or array_like
        Stretch λ >= 1 or pre-strain ε = λ − 1 >= 0 [-]; exactly one.

    Returns
    -------
    sigma : float or ndarray
        True (Cauchy) stress in each in-plane direction [Pa]; the normal stress is 0.

    Notes
    -----
    This is the initial stress the paper's Abaqus model puts in the substrate
    (the unlabelled equation of its FE section).

    Examples
    --------
    >>> round(mr_stress(22.1e3, 1.7e3, lam=1.4), 3)
    86453.123
    """
    c1, c2 = v.mooney_rivlin(C1, C2)
    e = v.prestrain(lam, eps)
    lam_, inv2 = _inverse_squares(e)
    q = e * (2.0 + e)
    return v.scalar_or_array(2.0 * q * (1.0 + inv2 * (1.0 + inv2)) * (c1 + c2 * lam_ * lam_))


@dataclass(frozen=True)
class Material:
    """An elastomer sheet: Mooney-Rivlin constants and its thickness.

    Parameters
    ----------
    C1, C2 : float or array_like
        Mooney-Rivlin constants [Pa]; ``C1 + C2 > 0`` (``C1`` may be negative).
    thickness : float or array_like
        Sheet thickness before any stretch [m], > 0.
    name : str
        A label (the preset's name, or "custom").

    Examples
    --------
    >>> kg = preset("kg")
    >>> kg.E
    614400.0
    >>> kg.thickness
    0.0016
    """

    C1: object
    C2: object
    thickness: object
    name: str = "custom"

    def __post_init__(self):
        c1, c2 = v.mooney_rivlin(self.C1, self.C2)
        t = v.positive("thickness", self.thickness, "m")
        object.__setattr__(self, "C1", v.scalar_or_array(c1))
        object.__setattr__(self, "C2", v.scalar_or_array(c2))
        object.__setattr__(self, "thickness", v.scalar_or_array(t))

    @property
    def E(self):
        """Small-strain Young's modulus 6(C1 + C2) [Pa]."""
        return mr_modulus(self.C1, self.C2)


@lru_cache(maxsize=1)
def _table() -> dict:
    # a plain path, not importlib.resources: that import alone costs the CLI ~5 ms
    with open(os.path.join(os.path.dirname(__file__), "data", "materials.json")) as fh:
        text = fh.read()
    return {k: val for k, val in json.loads(text).items() if not k.startswith("_")}


def presets() -> dict[str, dict]:
    """The shipped material presets: name -> {C1, C2, thickness, role, description}.

    Examples
    --------
    >>> sorted(presets())
    ['kg', 'kg-fe', 'kw', 'substrate', 'substrate-fe']
    """
    return {k: dict(val) for k, val in _table().items()}


def _did_you_mean(name, table) -> str:
    """" (did you mean 'kg'?)" for a near miss: another case, _ for -, a typo."""
    import difflib

    folded = {k.lower().replace("_", "-"): k for k in table}
    key = str(name).strip().lower().replace("_", "-")
    if key in folded:
        return f" (did you mean {folded[key]!r}?)"
    close = difflib.get_close_matches(key, list(folded), n=1, cutoff=0.6)
    return f" (did you mean {folded[close[0]]!r}?)" if close else ""


def preset(name: str) -> Material:
    """The named preset as a :class:`Material` (SI units).

    Examples
    --------
    >>> preset("kw")
    Material(C1=-2600.0, C2=185800.0, thickness=0.0014, name='kw')
    """
    table = _table()
    if name not in table:
        raise v.ArgumentError("name", f"must be one of {sorted(table)}; got {name!r}"
                         f"{_did_you_mean(name, table)}")
    row = table[name]
    return Material(row["C1"], row["C2"], row["thickness"], name=name)
