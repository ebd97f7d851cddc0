"""How long FE checks took on this machine, kept so that the next one can say what to expect.

A check's time depends on the machine, the mesh and the path far more than on the materials,
so the record is kept per kind of check (:func:`kind`): level, element, pattern, stack, the
effects and substrate layers, and the top pre-stretch to a tenth. The file is a small JSON
map under ``$KIRICALC_TIMINGS``, else ``$XDG_CACHE_HOME/kiricalc/fe-timings.json`` (by default
``~/.cache/kiricalc/fe-timings.json``). Reading or writing it never fails a check: a file
that cannot be used is ignored.
"""

from __future__ import annotations

import json
import os

__all__ = ["kind", "estimate", "record", "timings_path"]

#: how many past times of one kind are kept (the estimate is their median)
KEPT = 5


def timings_path() -> str:
    """Where the record is kept."""
    from ..config import timings_file

    return timings_file()


def kind(scene) -> str:
    """The kind of check a scene is, as a key of the record.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> from kiricalc.fe import Scene
    >>> kind(Scene.from_design(Design(preset("substrate"), preset("kg"), lam=1.62, thinning=True)))
    'level 1|hex|cross|trilayer|contact,imperfection,prestretch,symmetry,thinning|sub None|lam 1.6'
    """
    return (
        f"level {scene.level}|{scene.element}|{scene.pattern}|{scene.design.stack}|"
        f"{','.join(sorted(scene.effects))}|sub {scene.substrate_sublayers}|"
        f"lam {max(scene.lams):.1f}"
    )


def _load() -> dict:
    try:
        with open(timings_path()) as f:
            doc = json.load(f)
        return doc if isinstance(doc, dict) else {}
    except (OSError, ValueError):
        return {}


def estimate(scene) -> float | None:
    """The median of the past times of this kind of check [s], or None when there are none."""
    times = [t for t in _load().get(kind(scene), []) if isinstance(t, (int, float)) and t > 0]
    if not times:
        return None
    times.sort()
    mid = len(times) // 2
    return float(times[mid] if len(times) % 2 else 0.5 * (times[mid - 1] + times[mid]))


def record(scene, seconds: float) -> None:
    """Add a finished check's time to the record (the last :data:`KEPT` of its kind are kept)."""
    doc = _load()
    key = kind(scene)
    doc[key] = (list(doc.get(key, [])) + [round(float(seconds), 3)])[-KEPT:]
    path = timings_path()
    try:
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        part = f"{path}.{os.getpid()}.part"
        with open(part, "w") as f:
            json.dump(doc, f, indent=0, sort_keys=True)
        os.replace(part, path)
    except OSError:
        return
