"""Reading quantities such as "40mm", "22.1kPa" or "1.1e-3" into SI floats (CLI only).

A bare number is taken as SI. A unit must match the option's dimension:
"--t-s 3kPa" is an error naming the option.
"""

from __future__ import annotations

import re
from decimal import Decimal

__all__ = ["parse_quantity", "UNITS", "DIMENSIONS"]

# unit -> power of ten; scaling the decimal text (not multiplying floats) makes
# "1.1mm" the same double as 1.1e-3
UNITS = {
    "length": {"m": 0, "cm": -2, "mm": -3, "um": -6, "µm": -6, "μm": -6},
    "modulus": {"Pa": 0, "kPa": 3, "MPa": 6, "GPa": 9},
    "density": {"kg/m3": 0, "kg/m^3": 0, "g/cm3": 3, "g/cm^3": 3},
    "acceleration": {"m/s2": 0, "m/s^2": 0},
    "dimensionless": {},
}
DIMENSIONS = tuple(UNITS)

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*?)?\s*$")


def _unit_dimension(unit: str) -> str | None:
    for dim, table in UNITS.items():
        if unit in table:
            return dim
    return None


def parse_quantity(text, dimension: str, option: str, *, subject: str | None = None) -> float:
    """Parse ``text`` as a quantity of ``dimension``; SI float back.

    Parameters
    ----------
    text : str or float
        "40mm", "40 mm", "0.04", "22.1kPa", 1.5 ...
    dimension : {"length", "modulus", "dimensionless"}
    option : str
        The option's name, for the error message (e.g. "--t-s").
    subject : str, optional
        What the error message names instead of "option OPTION" (e.g. a file's key).

    Raises
    ------
    ValueError
        naming the option when the text is not a number with a unit of the
        right dimension.

    Examples
    --------
    >>> parse_quantity("40mm", "length", "--L")
    0.04
    >>> parse_quantity("22.1kPa", "modulus", "--c1-s")
    22100.0
    >>> parse_quantity("3kPa", "length", "--t-s")
    Traceback (most recent call last):
    ...
    ValueError: option --t-s takes a length (m, cm, mm, um); got '3kPa', a modulus
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return float(text)
    match = _QUANTITY.match(str(text))
    allowed = [u for u in UNITS[dimension] if u not in ("µm", "μm", "kg/m^3", "g/cm^3", "m/s^2")]
    article = "an" if dimension[0] in "aeiou" else "a"
    kind = f"{article} {dimension} ({', '.join(allowed)})" if allowed else "a plain number"
    named = subject or f"option {option}"
    if not match:
        raise ValueError(f"{named} takes {kind}; got {text!r}")
    number, unit = match.group(1), match.group(2)
    if not unit:
        return float(number)
    unit = unit.strip()
    if unit in UNITS[dimension]:
        return float(Decimal(number).scaleb(UNITS[dimension][unit]))
    other = _unit_dimension(unit)
    if other is not None:
        raise ValueError(
            f"{named} takes {kind}; got {text!r}, {'an' if other[0] in 'aeiou' else 'a'} {other}"
        )
    raise ValueError(f"{named} takes {kind}; got {text!r}, unknown unit {unit!r}")


def stretch_range(text: str, where: str):
    """The pre-stretches START:STOP:STEP names, as an array (at most 100000 of them).

    ``where`` names the source in the error (e.g. "option --lam-range").

    Examples
    --------
    >>> stretch_range("1.2:1.6:0.2", "option --lam-range").tolist()
    [1.2, 1.4, 1.6]
    """
    import numpy as np

    parts = str(text).split(":")
    if len(parts) != 3:
        raise ValueError(f"{where} takes START:STOP:STEP (e.g. 1:2:0.1); got {text!r}")
    a, b, step = (parse_quantity(x, "dimensionless", where, subject=where) for x in parts)
    if not step > 0 or b < a:
        raise ValueError(f"{where} needs STEP > 0 and STOP >= START; got {text!r}")
    if a < 1:
        raise ValueError(
            f"{where} must start at a pre-stretch >= 1; got START = {parts[0]} in {text!r}"
        )
    count = int(np.floor((b - a) / step + 1e-9)) + 1
    if count > 100_000:
        raise ValueError(f"{where} gives {count} values; at most 100000")
    return np.round(a + step * np.arange(count), 12)
