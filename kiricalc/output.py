"""Rendering results for people (aligned text tables) and for scripts (JSON, CSV).

Plain text on purpose: importing rich would slow every CLI call (benchmarks/cli_latency.py).
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

__all__ = ["fmt", "table", "to_jsonable", "dumps"]


def fmt(value, digits: int = 6) -> str:
    """A number for a table: 6 significant digits; booleans and text as they are.

    Examples
    --------
    >>> fmt(0.123456789), fmt(1234567.0), fmt(None), fmt(True)
    ('0.123457', '1.23457e+06', '-', 'yes')
    """
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(value)
    if isinstance(value, (float, np.floating)):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{float(value):.{digits}g}"
    return str(value)


def table(headers: list[str], rows: list[list], title: str | None = None) -> str:
    """An aligned text table; numbers right-aligned, text left-aligned.

    Examples
    --------
    >>> print(table(["q", "value"], [["D", 1.5], ["rho", 2.0]]))
    q    value
    ---  -----
    D      1.5
    rho      2
    """
    cells = [[fmt(c) for c in row] for row in rows]
    numeric = [
        all(
            isinstance(r[i], (int, float, np.floating, np.integer))
            and not isinstance(r[i], (bool, np.bool_))
            for r in rows
        )
        if rows
        else False
        for i in range(len(headers))
    ]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]

    def line(items):
        parts = [(s.rjust(w) if num else s.ljust(w)) for s, w, num in zip(items, widths, numeric)]
        return "  ".join(parts).rstrip()

    out = [title] if title else []
    out.append(line(headers))
    out.append("  ".join("-" * w for w in widths))
    out.extend(line(r) for r in cells)
    return "\n".join(out)


def to_jsonable(obj):
    """numpy scalars, arrays and masked values to plain JSON types: masked and non-finite
    values (an infinite bound: there is none) are null, so a number field holds a number or
    null, never a string."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(val) for k, val in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(x) for x in obj]
    if obj is None:
        return None
    # a masked value can only exist once numpy.ma is loaded: importing it costs the CLI 30 ms
    ma = sys.modules.get("numpy.ma")
    if ma is not None and obj is ma.masked:
        return None
    if ma is not None and isinstance(obj, ma.MaskedArray):
        return [to_jsonable(x) for x in obj.tolist()]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


def dumps(obj) -> str:
    """JSON text of a result (full float precision)."""
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
