"""Where calibrations live: a pattern's key, the user's cache, the shipped ones.

A calibration fitted by ``kiricalc calibrate --pattern NAME`` is a JSON record of the law's
constants for that pattern, the design box it was fitted over, its held-out error, the FE points
it used and their provenance (:func:`kiricalc.pattern_fit.calibrate_pattern`). It is found by
the pattern's key, a hash of the pattern's geometry: its outlines scaled to unit size, so the
same shape at another size has the same key (the size is a coordinate of the box). The lookup
tries the user's cache first (``$KIRICALC_CACHE/calibrations``, else
``$XDG_CACHE_HOME/kiricalc/calibrations``, else ``~/.cache/kiricalc/calibrations``), then the
calibrations shipped in ``kiricalc/data/calibrations``. The cross's own calibration
(``kiricalc/data/calibration.json``) answers for the cross family at any arm width and is not
keyed.

numpy only.
"""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np

__all__ = ["pattern_key", "user_dir", "shipped_dir", "find", "write", "read"]

_SHIPPED = os.path.join(os.path.dirname(__file__), "data", "calibrations")


def pattern_key(pattern) -> str:
    """The key of ``pattern`` (:class:`kiricalc.patterns.Pattern`): its name and its outlines
    scaled to unit size L, to 1e-9, hashed (16 hex digits).

    Examples
    --------
    >>> from kiricalc import patterns
    >>> pattern_key(patterns.lotus()) == pattern_key(patterns.lotus(R=0.03))
    True
    >>> pattern_key(patterns.lotus()) == pattern_key(patterns.lotus(petals=8))
    False
    """
    scale = 1.0 / float(pattern.L)

    def rounded(poly):
        return np.round(np.asarray(poly, dtype=float) * scale, 9).tolist()

    doc = {
        "name": pattern.name,
        "substrate": rounded(pattern.substrate),
        "kirigami": [rounded(p) for p in pattern.kirigami],
        "holes": [rounded(p) for p in pattern.holes],
    }
    text = json.dumps(doc, sort_keys=True).replace("-0.0", "0.0")
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def user_dir() -> str:
    """The user's calibrations: ``$KIRICALC_CACHE/calibrations``, else the platform's cache."""
    from .config import cache_root

    return os.path.join(cache_root(), "calibrations")


def shipped_dir() -> str:
    """The calibrations that ship with kiricalc."""
    return _SHIPPED


def find(pattern) -> str | None:
    """The file of ``pattern``'s calibration: the user's first, then the shipped one; None when
    neither has one."""
    key = pattern_key(pattern)
    for folder in (user_dir(), shipped_dir()):
        path = os.path.join(folder, f"{key}.json")
        if os.path.isfile(path):
            return path
    return None


def read(path: str) -> dict:
    """A calibration record from ``path``."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as err:
        raise ValueError(f"calibration file {path!r} cannot be read: {err}") from None


def write(record: dict, folder: str | None = None) -> str:
    """Write ``record`` (with its ``pattern_key``) into ``folder`` (the user's by default), whole
    or not at all; returns its path."""
    folder = user_dir() if folder is None else folder
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{record['pattern_key']}.json")
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        json.dump(record, f, indent=1)
    os.replace(tmp, path)
    return path
