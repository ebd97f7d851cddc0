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

__all__ = [
    "mr_modulus",
    "mr_energy",
    "mr_stress",
    "Material",
    "preset",
    "presets",
    "read_materials",
    "ROLES",
]

#: what a sheet is in a laminate: the pre-stretched substrate or a kirigami layer
ROLES = ("substrate", "kirigami")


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
    density : float, optional
        Mass density [kg/m³], > 0; None when not known (no closed form uses it).
    stretch_range : (float, float), optional
        The stretches over which C1 and C2 were fitted, 1 <= low < high; None when not
        known. A design pre-stretching this sheet beyond it is outside the model's
        validity (:func:`kiricalc.validity.validity`).

    Examples
    --------
    >>> kg = preset("kg")
    >>> kg.E
    614400.0
    >>> kg.thickness
    0.0016
    >>> kg.stretch_range
    (1.0, 2.0)
    """

    C1: object
    C2: object
    thickness: object
    name: str = "custom"
    density: object = None
    stretch_range: object = None

    def __post_init__(self):
        c1, c2 = v.mooney_rivlin(self.C1, self.C2)
        t = v.positive("thickness", self.thickness, "m")
        object.__setattr__(self, "C1", v.scalar_or_array(c1))
        object.__setattr__(self, "C2", v.scalar_or_array(c2))
        object.__setattr__(self, "thickness", v.scalar_or_array(t))
        if self.density is not None:
            object.__setattr__(self, "density", float(v.positive("density", self.density, "kg/m3")))
        if self.stretch_range is not None:
            object.__setattr__(self, "stretch_range", _stretch_range(self.stretch_range))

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


def presets(path=None) -> dict[str, dict]:
    """The material presets: name -> {C1, C2, thickness, role, description, stretch_range}.

    Parameters
    ----------
    path : str or os.PathLike, optional
        A materials file (:func:`read_materials`) whose entries join the shipped ones.

    Examples
    --------
    >>> sorted(presets())
    ['kg', 'kg-fe', 'kw', 'substrate', 'substrate-fe']
    """
    shipped = {
        k: dict(val) | {"stretch_range": tuple(val["stretch_range"])} for k, val in _table().items()
    }
    return shipped if path is None else shipped | read_materials(path)


def _did_you_mean(name, table) -> str:
    """ " (did you mean 'kg'?)" for a near miss: another case, _ for -, a typo."""
    import difflib

    folded = {k.lower().replace("_", "-"): k for k in table}
    key = str(name).strip().lower().replace("_", "-")
    if key in folded:
        return f" (did you mean {folded[key]!r}?)"
    close = difflib.get_close_matches(key, list(folded), n=1, cutoff=0.6)
    return f" (did you mean {folded[close[0]]!r}?)" if close else ""


def preset(name: str, table: dict | None = None) -> Material:
    """The named preset as a :class:`Material` (SI units).

    Parameters
    ----------
    name : str
        A shipped preset, or an entry of ``table``.
    table : dict, optional
        Materials beside the presets, as :func:`read_materials` returns them.

    Examples
    --------
    >>> kw = preset("kw")
    >>> kw.C1, kw.C2, kw.thickness, kw.stretch_range
    (-2600.0, 185800.0, 0.0014, (1.0, 2.0))
    """
    table = _table() | (table or {})
    if name not in table:
        raise v.ArgumentError(
            "name", f"must be one of {sorted(table)}; got {name!r}{_did_you_mean(name, table)}"
        )
    row = table[name]
    return Material(
        row["C1"],
        row["C2"],
        row["thickness"],
        name=name,
        density=row.get("density"),
        stretch_range=row.get("stretch_range"),
    )


def _stretch_range(value) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise v.ArgumentError(
            "stretch_range", f"must be two stretches [low, high]; got {value!r}"
        ) from None
    if not (1.0 <= lo < hi < float("inf")):
        raise v.ArgumentError(
            "stretch_range", f"must satisfy 1 <= low < high (finite); got [{lo:g}, {hi:g}]"
        )
    return lo, hi


#: the keys of a materials file's [[material]] entry: key -> dimension (None: text or a pair)
MATERIAL_KEYS = {
    "name": None,
    "role": None,
    "C1": "modulus",
    "C2": "modulus",
    "thickness": "length",
    "density": "density",
    "stretch_range": None,
    "description": None,
}


def read_materials(path) -> dict[str, dict]:
    """The materials of a TOML file, in the form :func:`presets` gives (SI units).

    The file holds one ``[[material]]`` table a material::

        [[material]]
        name = "mysil"
        role = "kirigami"            # or "substrate"
        C1 = "30kPa"                 # a number (SI) or a quantity with a unit
        C2 = "5kPa"
        thickness = "1.2mm"
        density = "1070kg/m3"        # optional
        stretch_range = [1.0, 2.5]   # optional: where C1 and C2 were fitted
        description = "..."          # optional

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    dict
        name -> {C1, C2, thickness, role, description, density, stretch_range}.

    Raises
    ------
    ValueError
        naming the file, the material (by position and name) and the key when an entry is
        bad: a key not listed above, a missing one, a value of the wrong unit or out of
        range, a name given twice or the name of a shipped preset.
    OSError
        when the file cannot be read.
    """
    from ._toml import toml_reader
    from .units import parse_quantity

    reader = toml_reader()
    with open(path, "rb") as f:
        try:
            doc = reader.load(f)
        except reader.TOMLDecodeError as err:
            raise ValueError(f"materials file {str(path)!r} is not valid TOML: {err}") from None
    entries = doc.get("material")
    other = sorted(set(doc) - {"material"})
    if other or not isinstance(entries, list) or not entries:
        raise ValueError(
            f"materials file {str(path)!r} must hold [[material]] tables (one a "
            f"material){f'; unknown top-level key(s) {other}' if other else ''}"
        )
    shipped, out = _table(), {}
    for i, entry in enumerate(entries, start=1):
        where = f"materials file {str(path)!r}, material {i}"
        if "name" in entry:
            where += f" ({entry['name']!r})"
        unknown = sorted(set(entry) - set(MATERIAL_KEYS))
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {unknown}; keys are {list(MATERIAL_KEYS)}")
        missing = [k for k in ("name", "role", "C1", "C2", "thickness") if k not in entry]
        if missing:
            raise ValueError(f"{where}: missing key(s) {missing}")
        name = entry["name"]
        if not isinstance(name, str) or not name.strip() or name != name.strip():
            raise ValueError(
                f"{where}: key name must be a non-empty name without surrounding "
                f"spaces; got {name!r}"
            )
        if name in shipped:
            raise ValueError(
                f"{where}: {name!r} is a shipped preset; give the material another name"
            )
        if name in out:
            raise ValueError(f"{where}: the name {name!r} is given twice")
        if entry["role"] not in ROLES:
            raise ValueError(
                f"{where}: key role must be one of {list(ROLES)}; got {entry['role']!r}"
            )
        row = {"role": entry["role"], "description": str(entry.get("description", f"from {path}"))}
        for key in ("C1", "C2", "thickness", "density"):
            if key in entry:
                row[key] = parse_quantity(
                    entry[key], str(MATERIAL_KEYS[key]), key, subject=f"{where}: key {key}"
                )
        try:
            m = Material(
                row["C1"],
                row["C2"],
                row["thickness"],
                name=name,
                density=row.get("density"),
                stretch_range=entry.get("stretch_range"),
            )
        except v.ArgumentError as err:
            raise ValueError(err.phrased(f"{where}: key {err.argument}")) from None
        out[name] = row | {"density": m.density, "stretch_range": m.stretch_range}
    return out
