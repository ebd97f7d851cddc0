"""Scene files: an FE check written down as TOML (or as the ``scene`` of a result's JSON).

::

    [design]                 # keys named as the command line's options; values with units
    substrate = "substrate-fe"
    kirigami = "kg-fe"
    L = "40mm"
    lam = [1.4, 1.6]
    stack = "trilayer"
    thinning = true

    [pattern]
    name = "cross"           # a registered pattern: cross, full, lotus, polygon, ...
    w_over_L = 0.0833        # its parameters (the lotus: R = "20mm", petals = 10, ...)

    [mesh]
    level = "quick"
    element = "hex"
    substrate_layers = 2

    [effects]
    contact = true
    gravity = false          # the sheet's weight; with it g = "9.81m/s2", mount_radius = "2mm"

    [solver]
    solver = "auto"

    [outputs]
    vtu = "cross.vtu"
    states = "both"          # verify: also the other stable state

Every key is optional; an unknown table or key is refused with a did-you-mean. A result's JSON
holds its scene as such a document under ``scene``, so ``kiricalc verify result.json`` runs it
again.
"""

from __future__ import annotations

import difflib
import json

__all__ = ["SCENE_KEYS", "read_scene_file"]

#: table -> key -> what a value must be: "text" (a name or a quantity with units), "texts" (one
#: or a list of them), "flag" (true or false) or "count" (a whole number >= 1)
SCENE_KEYS = {
    "design": {
        "substrate": "text",
        "kirigami": "text",
        "materials": "text",
        "c1_s": "text",
        "c2_s": "text",
        "t_s": "text",
        "c1_k": "text",
        "c2_k": "text",
        "t_k": "text",
        "lam": "texts",
        "lam_range": "text",
        "L": "text",
        "n": "text",
        "nu": "text",
        "shape": "text",
        "stack": "text",
        "thinning": "flag",
    },
    "pattern": {"name": "text", "file": "text"},
    "mesh": {"level": "text", "element": "text", "volumetric": "text", "substrate_layers": "count"},
    "effects": {"contact": "flag", "gravity": "flag", "g": "text", "mount_radius": "text"},
    "solver": {"solver": "text", "poisson": "text", "D1": "text", "lam_max": "text"},
    "outputs": {"vtu": "text", "states": "text"},
}


def pattern_parameter_keys() -> dict:
    """The [pattern] keys a scene file may hold: ``name``, ``file`` (a polygon's outlines) and
    the parameters of every registered pattern (kiricalc.patterns.PATTERNS), as texts."""
    import inspect

    from ..patterns import PATTERNS

    keys = {"name": "text", "file": "text"}
    for factory in PATTERNS.values():
        for p in inspect.signature(factory).parameters.values():
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in (
                "name", "where", "substrate", "kirigami", "holes", "file",
            ):  # fmt: skip
                keys.setdefault(p.name, "text")
    return keys


def _hint(word: str, known) -> str:
    close = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _checked(kind: str, value, where: str):
    if kind == "flag":
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false; got {value!r}")
        return value
    if kind == "count":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{where} must be a whole number >= 1; got {value!r}")
        return value
    if kind == "texts" and isinstance(value, list):
        if not value:
            raise ValueError(f"{where} must hold at least one value")
        return [_checked("text", v, where) for v in value]
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise ValueError(f"{where} must be a number or a text (a name, or a value with units); "
                         f"got {value!r}")  # fmt: skip
    return [str(value)] if kind == "texts" else str(value)


def read_scene_file(path) -> dict[str, dict]:
    """The tables of a scene file (TOML, or a result's JSON with a ``scene`` key), checked.

    Returns
    -------
    dict
        table -> key -> value: texts as strings (units still to parse), ``lam`` a list of
        them, flags as bools, counts as ints.

    Raises
    ------
    ValueError
        naming the file, the table and the key: an unknown table or key (with a did-you-mean),
        a value of the wrong kind, a file that is not TOML or JSON.
    OSError
        when the file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "scene.toml")
    >>> _ = open(path, "w").write('[design]\\nL = "40mm"\\nlam = 1.6\\n[mesh]\\nlevel = "quick"\\n')
    >>> read_scene_file(path)
    {'design': {'L': '40mm', 'lam': ['1.6']}, 'mesh': {'level': 'quick'}}
    """
    name = str(path)
    where = f"scene file {name!r}"
    if name.endswith(".json"):
        with open(path) as f:
            try:
                doc = json.load(f)
            except json.JSONDecodeError as err:
                raise ValueError(f"{where} is not valid JSON: {err}") from None
        if isinstance(doc, dict) and "scene" in doc:
            doc = doc["scene"]
    else:
        from .._toml import toml_reader

        reader = toml_reader()
        with open(path, "rb") as f:
            try:
                doc = reader.load(f)
            except reader.TOMLDecodeError as err:
                raise ValueError(f"{where} is not valid TOML: {err}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{where} must hold tables {list(SCENE_KEYS)}")
    out: dict = {}
    for table, keys in doc.items():
        if table not in SCENE_KEYS:
            raise ValueError(f"{where}: unknown table [{table}]{_hint(table, SCENE_KEYS)}; tables "
                             f"are {list(SCENE_KEYS)}")  # fmt: skip
        if not isinstance(keys, dict):
            raise ValueError(f"{where}: [{table}] must be a table of keys; got {keys!r}")
        known = pattern_parameter_keys() if table == "pattern" else SCENE_KEYS[table]
        for key, value in keys.items():
            if key not in known:
                raise ValueError(f"{where}: unknown key {key!r} in [{table}]{_hint(key, known)}; "
                                 f"keys are {list(known)}")  # fmt: skip
            out.setdefault(table, {})[key] = _checked(
                known[key], value, f"{where}: [{table}] {key}"
            )
    design = out.get("design", {})
    if "lam" in design and "lam_range" in design:
        raise ValueError(f"{where}: [design] takes lam or lam_range, not both")
    return out
