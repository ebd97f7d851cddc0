"""Many designs from a CSV table, evaluated vectorised; bad rows reported, good rows kept.

Columns are named like the CLI options (``t_s``, ``t-s`` and ``--t-s`` are the
same column); cells may carry units ("40mm"). A missing column takes the
option's default; an empty cell too.
"""

from __future__ import annotations

import csv
import itertools
import re
from dataclasses import dataclass

import numpy as np

from ._validate import ArgumentError
from .design import ENERGIES, MODELS, STACKS, Design
from .materials import Material, _did_you_mean, presets
from .patterns import PATTERNS, area_fraction
from .shapes import SHAPES
from .units import parse_quantity

__all__ = [
    "COLUMNS",
    "RESULT_COLUMNS",
    "FLAG_COLUMNS",
    "BadCell",
    "BatchResult",
    "read_csv",
    "evaluate",
]

# column -> (dimension or kind, default)
NUMERIC = {
    "c1_s": ("modulus", None),
    "c2_s": ("modulus", None),
    "t_s": ("length", None),
    "c1_k": ("modulus", None),
    "c2_k": ("modulus", None),
    "t_k": ("length", None),
    "lam": ("dimensionless", None),
    "eps": ("dimensionless", None),
    "L": ("length", 0.04),
    "n": ("dimensionless", None),
    "nu": ("dimensionless", 0.5),
}
CHOICES = {
    "substrate": (None, "substrate"),
    "kirigami": (None, "kg"),
    "shape": (SHAPES, "pyramid"),
    "stack": (STACKS, "trilayer"),
    # a polygon needs its outline file: one design a file, not a column's worth
    "pattern": (tuple(p for p in PATTERNS if p != "polygon"), "cross"),
    "thinning": (("true", "false", "1", "0", "yes", "no"), "true"),
    "energy": (ENERGIES, "linear"),
    "model": (MODELS, "auto"),
}
COLUMNS = tuple(NUMERIC) + tuple(CHOICES)
RESULT_COLUMNS = ("D", "C_s", "kappa", "kL", "hl", "H", "rho", "shape_valid", "valid")
#: the result columns that are flags (1 true, 0 false)
FLAG_COLUMNS = ("shape_valid", "valid")


@dataclass(frozen=True)
class BadCell:
    row: int  # 1-based data row (the header is row 0)
    column: str
    message: str


@dataclass
class BatchResult:
    header: list[str]
    rows: list[list[str]]
    results: dict[str, np.ndarray]
    good: np.ndarray
    bad: list[BadCell]


def _canonical(name: str) -> str:
    key = name.strip().lstrip("-").replace("-", "_")
    return "L" if key in ("L", "l") else key


_DECIMAL_COMMA = re.compile(r"^(\s*[-+]?\d+),(\d)")


def read_csv(path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file as spreadsheets write it: UTF-8 with or without a byte-order
    mark, comma, semicolon or tab separated (read off the header line; with semicolons a
    decimal comma, 1,4, is read as 1.4); ``-`` is standard input. Blank lines are skipped.

    Raises
    ------
    ValueError
        naming the file (and the line) when it is empty or not UTF-8 text.
    OSError
        when it cannot be read.
    """
    import io
    import sys

    name = "standard input" if path == "-" else repr(str(path))
    data = sys.stdin.buffer.read() if path == "-" else open(path, "rb").read()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise ArgumentError(
            "FILE",
            f": {name} is not UTF-8 text (line {line}, byte {err.start}: "
            f"{data[err.start : err.start + 1]!r}); save it as CSV UTF-8",
        ) from None
    first = text.split("\n", 1)[0]
    delimiter = max((",", ";", "\t"), key=first.count) if first else ","
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    try:
        header = next(reader)
    except StopIteration:
        raise ArgumentError(
            "FILE", f"must be a CSV file with a header row; {name} is empty"
        ) from None
    rows = [row for row in reader if row and any(cell.strip() for cell in row)]
    if delimiter == ";":
        # a semicolon-separated sheet is a locale whose decimal mark is the comma: 1,4 is 1.4
        rows = [[_DECIMAL_COMMA.sub(r"\1.\2", cell) for cell in row] for row in rows]
    return header, rows


def _numeric_column(name, cells, dimension):
    """Floats of a column of non-empty cells; NaN and a message where a cell is bad."""
    option = "--" + name.replace("_", "-")
    try:
        values = cells.astype(float)  # fast path: plain SI numbers, parsed in C
    except ValueError:
        values = None  # some cell has a unit or is bad: parse one by one
    if values is not None and np.isfinite(values).all():
        return values, {}
    values = np.empty(len(cells))
    errors = {}
    for i, cell in enumerate(cells.tolist()):
        try:
            values[i] = parse_quantity(cell, dimension, option)
            if not np.isfinite(values[i]):
                raise ValueError(f"option {option} must be finite; got {cell!r}")
        except ValueError as err:
            values[i] = np.nan
            errors[i] = str(err)
    return values, errors


def _lookup(names: np.ndarray, table: dict, key: str) -> np.ndarray:
    """table[name][key] for every row, looked up once per distinct name."""
    uniq, inverse = np.unique(names, return_inverse=True)
    fallback = next(iter(table.values()))
    return np.array([table.get(u, fallback)[key] for u in uniq.tolist()], dtype=float)[inverse]


def evaluate(
    header: list[str], rows: list[list[str]], model: str = "auto", materials: dict | None = None
) -> BatchResult:
    """Parse, validate and predict every row; one :class:`BadCell` per bad row.

    ``model`` is the closed form of rows whose ``model`` cell is empty or absent ("auto": the
    calibrated law inside its fitted range, the paper's outside it). ``materials`` (as
    :func:`kiricalc.materials.read_materials` returns them) may be named beside the presets.
    A row without n takes its pattern's coverage (:func:`kiricalc.patterns.area_fraction`). The
    ``valid`` result is 0 where the pre-stretch is beyond the substrate's fitted stretch range.
    """
    names = [_canonical(h) for h in header]
    unknown = [h for h, c in zip(header, names) if c not in COLUMNS]
    if unknown:
        raise ValueError(f"unknown column(s) {unknown}; columns must be among {list(COLUMNS)}")
    twice = sorted({c for c in names if names.count(c) > 1})
    if twice:
        raise ValueError(
            f"column(s) {twice} appear more than once in the header {header}; each "
            "takes one value a row"
        )
    count = len(rows)
    width = len(header)
    lengths = np.array([len(r) for r in rows], dtype=int)
    # transpose once; short rows are padded with empty cells
    columns = list(itertools.zip_longest(*rows, fillvalue="")) if count else [()] * width
    cols = {
        c: np.char.strip(np.array(columns[j] if j < len(columns) else [""] * count, dtype=str))
        for j, c in enumerate(names)
    }
    rows_ok = np.ones(count, dtype=bool)
    bad: list[BadCell] = []

    def flag(mask, column, message):
        for i in np.flatnonzero(mask & rows_ok):
            bad.append(BadCell(int(i) + 1, column, message(int(i))))
        rows_ok[mask] = False

    # a row with more or fewer cells than the header is misaligned: its cells cannot be trusted
    flag(lengths != width, "(row)", lambda i: f"{lengths[i]} cells for {width} columns")

    numeric = {}
    for name, (dim, default) in NUMERIC.items():
        cells = cols.get(name)
        if cells is None:
            numeric[name] = None if default is None else np.full(count, default)
            continue
        filled = np.flatnonzero(cells != "")
        values = np.full(count, np.nan if default is None else default)
        parsed, errors = _numeric_column(name, cells[filled], dim)
        values[filled] = parsed
        bad_rows = np.zeros(count, dtype=bool)
        messages = {}
        for i, msg in errors.items():
            bad_rows[filled[i]] = True
            messages[int(filled[i])] = msg
        flag(bad_rows, name, messages.__getitem__)
        numeric[name] = values

    choice = {}
    table = presets() | (materials or {})
    for name, (allowed, default) in CHOICES.items():
        default = model if name == "model" else default
        cells = cols.get(name)
        values = (
            np.full(count, default, dtype=object if cells is None else cells.dtype)
            if cells is None
            else np.where(cells == "", default, cells)
        )
        if allowed is None:
            # a substrate column takes substrate presets only, a kirigami column kirigami ones
            allowed = tuple(k for k, m in table.items() if m.get("role") in (None, name))
        allowed = tuple(allowed)  # a registry (the height laws) is read as it is now
        good = np.isin(values.astype(str), np.array(allowed)) if count else np.zeros(0, bool)
        flag(
            ~good,
            name,
            lambda i, vals=values, name=name, allowed=allowed: (
                f"column {name} must be one of {list(allowed)}; got {str(vals[i])!r}"
                f"{_did_you_mean(str(vals[i]), dict.fromkeys(allowed))}"
            ),
        )
        choice[name] = values.astype(str)

    # pre-stretch: exactly one of lam, eps per row
    lam, eps = numeric["lam"], numeric["eps"]
    has_lam = np.zeros(count, bool) if lam is None else ~np.isnan(lam)
    has_eps = np.zeros(count, bool) if eps is None else ~np.isnan(eps)
    flag(
        has_lam == has_eps,
        "lam",
        lambda i: (
            f"give exactly one of columns lam and eps (got {'both' if has_lam[i] else 'neither'})"
        ),
    )
    strain = np.where(
        has_eps,
        np.nan_to_num(eps if eps is not None else 0.0),
        np.nan_to_num(lam if lam is not None else 1.0) - 1.0,
    )
    flag(has_lam & (strain < 0), "lam", lambda i: f"column lam must be >= 1; got {float(lam[i]):g}")
    flag(has_eps & (strain < 0), "eps", lambda i: f"column eps must be >= 0; got {float(eps[i]):g}")

    # materials: the row's preset, overridden by any constant given
    mats = {}
    for role, c1, c2, t in (
        ("substrate", "c1_s", "c2_s", "t_s"),
        ("kirigami", "c1_k", "c2_k", "t_k"),
    ):
        base = {k: _lookup(choice[role], table, k) for k in ("C1", "C2", "thickness")}
        for key, col in (("C1", c1), ("C2", c2), ("thickness", t)):
            given = numeric[col]
            if given is not None:
                base[key] = np.where(np.isnan(given), base[key], given)
        mats[role] = base
        flag(
            ~(base["C1"] + base["C2"] > 0),
            c1,
            lambda i, b=base: f"C1 + C2 must be > 0 Pa; got {float(b['C1'][i] + b['C2'][i]):g}",
        )
        flag(
            ~(base["thickness"] > 0),
            t,
            lambda i, b=base, t=t: f"column {t} must be > 0 m; got {float(b['thickness'][i]):g}",
        )
    # n: the row's own, or its pattern's coverage
    coverage = {p: {"n": area_fraction(p)} for p in CHOICES["pattern"][0]}
    cover = np.where(
        np.isin(choice["pattern"], list(coverage)),
        _lookup(choice["pattern"], coverage, "n"),
        np.nan,
    )
    numeric["n"] = (
        cover if numeric["n"] is None else np.where(np.isnan(numeric["n"]), cover, numeric["n"])
    )
    flag(
        ~(numeric["L"] > 0),
        "L",
        lambda i: f"column L must be > 0 m; got {float(numeric['L'][i]):g}",
    )
    n = numeric["n"]
    flag(~((n >= 0) & (n <= 1)), "n", lambda i: f"column n must be in [0, 1]; got {float(n[i]):g}")
    nu = numeric["nu"]
    flag(
        ~((nu > -1) & (nu <= 0.5)),
        "nu",
        lambda i: f"column nu must be in (-1, 0.5]; got {float(nu[i]):g}",
    )

    # the calibrated law answers for the patterns its calibration was fitted on; a row of
    # another pattern takes the paper's law (asked for the calibrated one by name: an error)
    from .calibration import calibrated_patterns

    foreign = ~np.isin(choice["pattern"], list(calibrated_patterns()))
    flag(
        foreign & (choice["model"] == "calibrated"),
        "model",
        lambda i: (
            f"no calibration for the {choice['pattern'][i]} pattern; got "
            "calibrated (give paper, or auto for the paper's law there)"
        ),
    )
    choice["model"] = np.where(foreign, "paper", choice["model"])

    results = {c: np.full(count, np.nan) for c in RESULT_COLUMNS}
    thin = np.isin(choice["thinning"], np.array(["true", "1", "yes"]))
    groups = np.char.add(
        np.char.add(np.char.add(choice["shape"], "|"), np.char.add(choice["stack"], "|")),
        np.char.add(
            np.char.add(np.where(thin, "1|", "0|"), choice["energy"]),
            np.char.add("|", choice["model"]),
        ),
    )
    for key in np.unique(groups[rows_ok]).tolist():
        idx = np.flatnonzero(rows_ok & (groups == key))
        shape, stack, thinning, energy, model_ = key.split("|")
        s, k_ = mats["substrate"], mats["kirigami"]
        design = Design(
            Material(s["C1"][idx], s["C2"][idx], s["thickness"][idx]),
            Material(k_["C1"][idx], k_["C2"][idx], k_["thickness"][idx]),
            L=numeric["L"][idx],
            eps=strain[idx],
            n=n[idx],
            nu=nu[idx],
            shape=shape,
            stack=stack,
            thinning=thinning == "1",
            energy=energy,
            model=model_,
        )
        p = design.predict()
        for c in RESULT_COLUMNS[:-1]:
            results[c][idx] = np.broadcast_to(getattr(p, c), idx.shape)
    # the top of each substrate's fitted stretch range (none known: no bound)
    tops = {k: {"top": np.inf if m.get("stretch_range") is None else m["stretch_range"][1]}
            for k, m in table.items()}  # fmt: skip
    top = _lookup(choice["substrate"], tops, "top")
    results["valid"] = np.where(rows_ok, (1.0 + strain <= top).astype(float), np.nan)
    bad.sort(key=lambda b: b.row)
    return BatchResult(header, rows, results, rows_ok, bad)
