"""The pattern a command's options describe: ``--pattern``, ``--pattern-file`` and
``--pattern-param``, for the closed form (its coverage and size) and for the FE (its
geometry)."""

import functools
import os

from ..units import parse_quantity
from ._app import Fail


def pattern_parameters(name: str, items) -> dict:
    """``--pattern-param NAME=VALUE`` items as the pattern factory's keyword arguments: each
    NAME one of its parameters, lengths (R, L) with units, whole numbers where the default
    is one."""
    import inspect

    from .. import patterns

    if not items:
        return {}
    factory = patterns.PATTERNS[name]
    known = {
        p.name: p.default
        for p in inspect.signature(factory).parameters.values()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in ("name", "where")
    }
    if name == "polygon":
        known = {}  # a polygon's outlines come from --pattern-file
    out = {}
    for item in items:
        key, sep, raw = str(item).partition("=")
        key = key.strip()
        if not sep or not key or not raw.strip():
            raise Fail(f"option --pattern-param takes NAME=VALUE; got {item!r}")
        if key not in known:
            hint = (
                f"; the {name} pattern takes {sorted(known)}"
                if known
                else (f"; the {name} pattern takes none")
            )
            raise Fail(f"option --pattern-param: unknown parameter {key!r}{hint}")
        default = known[key]
        if key in ("R", "L"):
            value = parse_quantity(raw, "length", f"--pattern-param {key}")
        else:
            value = parse_quantity(raw, "dimensionless", f"--pattern-param {key}")
            if isinstance(default, int) and not isinstance(default, bool):
                if value != int(value):
                    raise Fail(f"option --pattern-param {key} must be a whole number; got {raw}")
                value = int(value)
        out[key] = value
    return out


def pattern_of(pattern, pattern_file=None, pattern_param=None):
    """The :class:`kiricalc.patterns.Pattern` of ``--pattern``, ``--pattern-file`` and
    ``--pattern-param``."""
    name = pattern.value
    if (name == "polygon") != (pattern_file is not None):
        raise Fail(
            "--pattern polygon takes its outlines from --pattern-file FILE.json"
            if name == "polygon"
            else f"--pattern-file is the outline of --pattern polygon; got --pattern {name}"
        )
    params = pattern_parameters(name, pattern_param)
    try:
        # a command asks for its pattern twice (the design's n and L, the FE's geometry): the
        # file is read again only when it changed
        stamp = None
        if pattern_file is not None:
            st = os.stat(pattern_file)
            stamp = (st.st_mtime_ns, st.st_size)
        return _made(name, pattern_file, tuple(sorted(params.items())), stamp)
    except OSError as err:
        raise Fail(f"option --pattern-file: cannot read {pattern_file!r}: {err.strerror}") from None


@functools.lru_cache(maxsize=8)
def _made(name, pattern_file, params, stamp):
    from .. import patterns

    if name != "polygon":
        return patterns.pattern(name, **dict(params))
    return patterns.read_polygon(pattern_file)


def fe_pattern(pattern, pattern_file=None, pattern_param=None) -> dict:
    """The scene options of ``--pattern`` for an FE command: its name, and for an outline
    pattern (the lotus, a polygon) its outlines, which the FE meshes; the cross's arm width."""
    if pattern.value == "full":
        return {"pattern": "full"}
    if pattern.value == "cross":
        params = pattern_parameters("cross", pattern_param)
        if params.get("substrate_scale", 1.1) != 1.1:
            raise Fail(
                "the FE's cross has the paper's substrate (substrate_scale = 1.1); got "
                f"--pattern-param substrate_scale={params['substrate_scale']:g}"
            )
        return {"pattern": "cross"} | (
            {"w_over_L": params["w_over_L"]} if "w_over_L" in params else {}
        )
    return {
        "pattern": pattern.value,
        "geometry": pattern_of(pattern, pattern_file, pattern_param),
    }
