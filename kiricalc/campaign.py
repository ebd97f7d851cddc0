"""FE campaigns: the FE check over a grid of designs, in parallel on Dask, cached on disk.

A campaign is a TOML file. ``[grid]`` lists values per key; the campaign is every combination
of them (a scalar is a list of one). ``[fe]`` holds options of every point's FE scene (any
:class:`kiricalc.fe.Scene` field that is a number or a string, e.g. ``substrate_sublayers``,
``solver``, ``max_iter``). Values take units as on the command line ("40mm", "22.1kPa")::

    [grid]
    lam = [1.4, 1.6, 1.8]
    L = ["40mm", "60mm"]
    kirigami = ["kg-fe", "kw"]
    substrate = "substrate-fe"
    stack = "trilayer"           # or "bilayer"
    level = "quick"              # mesh level: quick, standard, fine, finest or 1-4
    # optional: t_s, t_k (thicknesses overriding the presets'), w_over_L (arm width, the cross's
    # 1/12 by default), thinning (true by default), pattern ("cross" or "full")

    [fe]
    substrate_sublayers = 2

Each point is one FE check (:func:`kiricalc.fe.verify` at its λ); points that differ only in λ
are solved along one continuation path, the one the check of the largest of them walks, each λ
a target on it (:func:`solve_path`): a λ sweep costs about as much as its last point. A point's
row is stored under a
content hash of its scene, the package's version and its source code (``Campaign.key``: a
change to the model is a new key, never a stale result), one JSON file a point
in the cache directory: a repeated point is a lookup, and an interrupted campaign resumes
where it stopped. A point whose design is invalid or whose solve fails is recorded with its
error (``error``, and ``trusted`` false), never dropped; failed points are cached too, and
solved again with ``retry_failed``. A bad file (an unknown key, an empty list, a value outside
a design's range) is one error before anything runs.

Rows (:data:`COLUMNS`): the point's values in SI, then the FE's H/L (mid-surface and all nodes),
its λ_c, energy of the whole structure, Newton iterations to its λ, the path's factorisations
and wall time (and how many points shared it, ``path_points``), whether
the state is trusted and stable, and the closed forms beside it: the paper's H/L (eq50, with the
pattern's area fraction) and the threshold law's λ_c (:func:`kiricalc.threshold_estimate`).

Needs ``dask[distributed]`` (``pip install 'kiricalc[campaign]'``).
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import dataclass

from ._toml import toml_reader
from ._validate import ArgumentError

__all__ = [
    "Campaign",
    "COLUMNS",
    "GRID_KEYS",
    "code_fingerprint",
    "load_campaign",
    "run_campaign",
    "scene_key",
    "solve_path",
    "solve_point",
    "write_csv",
]

#: the keys of ``[grid]``: name -> (dimension for units or None for a name, default)
GRID_KEYS = {
    "lam": ("dimensionless", None),
    "L": ("length", None),
    "substrate": (None, "substrate-fe"),
    "kirigami": (None, "kg-fe"),
    "stack": (None, "trilayer"),
    "t_s": ("length", None),
    "t_k": ("length", None),
    "w_over_L": ("dimensionless", 1.0 / 12.0),
    "thinning": (None, True),
    "pattern": (None, "cross"),
    "level": (None, "quick"),
}

#: the columns of a campaign's rows, in order
COLUMNS = (
    "key",
    "lam",
    "L",
    "substrate",
    "kirigami",
    "stack",
    "t_s",
    "t_k",
    "w_over_L",
    "thinning",
    "pattern",
    "level",
    "n",
    "hl_mid",
    "hl_nodes",
    "lam_c",
    "energy_full",
    "state",
    "stable",
    "trusted",
    "branch",
    "dofs",
    "iterations",
    "factorizations",
    "seconds",
    "path_points",
    "hl_closed_form",
    "lam_c_estimate",
    "fe_over_closed",
    "error",
    "cached",
)


@dataclass(frozen=True)
class Campaign:
    """A grid of FE checks: its points (dicts of SI values and names) and the scene options.

    ``points`` are in the grid's order: the last key of ``[grid]`` varies fastest.
    """

    points: tuple
    fe_options: dict
    keys: tuple = ()  # each point's scene_key, in the same order (load_campaign fills it)

    def key(self, point: dict) -> str:
        """The content hash of ``point``'s scene with the package version (a hex string)."""
        return scene_key(point, self.fe_options)


def _value(key: str, raw, where: str, names: dict | None = None):
    """One grid value in SI (a quantity) or as given (a name or a flag); ``names``: the
    materials a substrate or kirigami may name (the presets by default)."""
    from .units import parse_quantity

    dim, _ = GRID_KEYS[key]
    if dim is None:
        if key == "thinning":
            if not isinstance(raw, bool):
                raise ValueError(f"{where}: 'thinning' must be true or false; got {raw!r}")
            return raw
        if key == "level" and isinstance(raw, int):
            return raw
        if not isinstance(raw, str):
            raise ValueError(f"{where}: {key!r} must be a name (a string); got {raw!r}")
        if key in ("substrate", "kirigami"):
            from .materials import presets

            names = names if names is not None else presets()
            if raw not in names:
                raise ValueError(
                    f"{where}: {key!r} must be a preset, one of {sorted(names)}; got "
                    f"{raw!r}{_did_you_mean({raw}, names)}"
                )
            if names[raw].get("role") not in (None, key):
                raise ValueError(f"{where}: {key!r} is {raw!r}, a {names[raw]['role']} preset")
        return raw
    if isinstance(raw, bool):
        raise ValueError(
            f"{where}: {key!r} must be a number or a quantity with a unit; got {raw!r}"
        )
    return parse_quantity(raw, dim, f"{where} {key!r}")


#: a scene file's tables (kiricalc.fe.scenefile): such a file is a campaign over its λ values
_SCENE_TABLES = ("design", "pattern", "mesh", "effects", "solver", "outputs")
#: scene key -> campaign key: ([design] and [pattern] keys go to [grid], the others to [fe])
_SCENE_TO_GRID = {
    ("design", k): k
    for k in ("lam", "L", "substrate", "kirigami", "stack", "t_s", "t_k", "thinning")
} | {
    ("pattern", "name"): "pattern",
    ("pattern", "w_over_L"): "w_over_L",
    ("mesh", "level"): "level",
}
_SCENE_TO_FE = {("mesh", "element"): "element", ("mesh", "volumetric"): "volumetric",
                ("mesh", "substrate_layers"): "substrate_sublayers", ("solver", "solver"): "solver",
                ("solver", "poisson"): "poisson", ("solver", "D1"): "D1"}  # fmt: skip


def _campaign_of_scene(doc: dict, path: str) -> dict:
    """A scene file (``kiricalc verify``'s) as a campaign: every λ of its ``[design] lam`` a
    point, the rest of the scene the same for all; L by default the pattern's own size."""
    from .fe.scenefile import read_scene_file

    scene = read_scene_file(path)  # checked as verify checks it: unknown keys with a hint
    grid, fe = {}, {}
    for table, keys in scene.items():
        for key, value in keys.items():
            if (table, key) in _SCENE_TO_GRID:
                grid[_SCENE_TO_GRID[(table, key)]] = value
            elif (table, key) in _SCENE_TO_FE:
                fe[_SCENE_TO_FE[(table, key)]] = value
            elif (table, key) == ("design", "materials"):
                continue  # below
            elif (table, key) == ("design", "lam_range"):
                from .units import stretch_range

                where = f"campaign file {path!r}: [design] lam_range"
                grid["lam"] = [float(x) for x in stretch_range(value, where)]
            else:
                raise ValueError(
                    f"campaign file {path!r}: the scene key [{table}] {key} has no campaign "
                    "counterpart (a campaign varies lam and the design; use a [grid] file for more)"
                )
    if "lam" not in grid:
        raise ValueError(f"campaign file {path!r}: the scene gives no [design] lam to run")
    if "L" not in grid:
        from .patterns import pattern as make_pattern

        grid["L"] = make_pattern(grid.get("pattern", "cross")).L
    out = {"grid": grid, "fe": fe}
    if "materials" in scene.get("design", {}):
        out["materials"] = scene["design"]["materials"]
    return out


def load_campaign(path: str, materials: str | None = None) -> Campaign:
    """Read a campaign file (module text) into its points. A scene file (``kiricalc verify``'s
    tables) is read as the campaign over its λ values.

    ``materials`` (or the file's own top-level ``materials = "FILE"`` key, a path relative to
    the campaign file) is a materials file (:func:`kiricalc.materials.read_materials`) whose
    names the grid's substrate and kirigami may use; a point carries the constants of the
    materials it names from it (``point["materials"]``), so a worker needs no file.

    Raises
    ------
    ValueError
        naming the file and the key, for an unknown key, a missing ``lam`` or ``L``, or a value
        that is not of the key's kind.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "grid.toml")
    >>> text = '[grid]\\nlam = [1.4, 1.6]\\nL = "40mm"\\nkirigami = ["kg-fe", "kw"]\\n'
    >>> _ = open(path, "w").write(text)
    >>> c = load_campaign(path)
    >>> [(p["lam"], p["L"], p["kirigami"]) for p in c.points]
    [(1.4, 0.04, 'kg-fe'), (1.4, 0.04, 'kw'), (1.6, 0.04, 'kg-fe'), (1.6, 0.04, 'kw')]
    """
    try:
        with open(path, "rb") as f:
            doc = toml_reader().load(f)
    except OSError as err:
        raise ValueError(f"campaign file {path!r}: {err.strerror}") from None
    except toml_reader().TOMLDecodeError as err:
        raise ValueError(f"campaign file {path!r} is not valid TOML: {err}") from None
    if "grid" not in doc and set(doc) & set(_SCENE_TABLES):
        doc = _campaign_of_scene(doc, path)
    unknown = set(doc) - {"grid", "fe", "materials"}
    if unknown:
        raise ValueError(
            f"campaign file {path!r}: unknown table(s) {sorted(unknown)}; "
            'expected [grid] and optionally [fe] and materials = "FILE"'
        )
    from .materials import presets

    if materials is None and "materials" in doc:
        if not isinstance(doc["materials"], str):
            raise ValueError(
                f"campaign file {path!r}: materials must be a file name; got {doc['materials']!r}"
            )
        materials = os.path.join(os.path.dirname(os.path.abspath(path)), doc["materials"])
    try:
        extra = {} if materials is None else presets(materials)
    except OSError as err:
        raise ValueError(
            f"campaign file {path!r}: materials file {materials!r}: {err.strerror}"
        ) from None
    names = extra or None
    own = {k: v for k, v in extra.items() if k not in presets()}
    grid = doc.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ValueError(f"campaign file {path!r} has no [grid] table")
    bad = set(grid) - set(GRID_KEYS)
    if bad:
        raise ValueError(
            f"campaign file {path!r}: unknown [grid] key(s) {sorted(bad)}"
            f"{_did_you_mean(bad, GRID_KEYS)}; known: {list(GRID_KEYS)}"
        )
    for needed in ("lam", "L"):
        if needed not in grid:
            raise ValueError(f"campaign file {path!r}: [grid] needs {needed!r}")
    axes = []
    for key in GRID_KEYS:
        raw = grid.get(key, GRID_KEYS[key][1])
        values = raw if isinstance(raw, list) else [raw]
        if not values:
            raise ValueError(f"campaign file {path!r}: [grid] {key!r} is an empty list")
        axes.append(
            [
                (key, None if v is None else _value(key, v, f"campaign file {path!r}", names))
                for v in values
            ]
        )
    points = tuple(_with_materials(dict(combo), own) for combo in itertools.product(*axes))
    fe = doc.get("fe", {})
    if not isinstance(fe, dict):
        raise ValueError(f"campaign file {path!r}: [fe] must be a table")
    _check_fe_options(fe, path)
    # every point's scene is built (no solve) so that a bad value stops the campaign before
    # anything runs, naming the first point that has it
    keys = []
    for i, p in enumerate(points):
        try:
            keys.append(_key_of(_scene(p, fe)))
        except ValueError as err:
            values = ", ".join(f"{k} = {v!r}" for k, v in p.items() if v is not None)
            said = err.phrased(repr(err.argument)) if isinstance(err, ArgumentError) else str(err)
            raise ValueError(f"campaign file {path!r}, point {i + 1} ({values}): {said}") from None
    return Campaign(points, dict(fe), tuple(keys))


def _with_materials(point: dict, own: dict) -> dict:
    """The point, carrying the constants of the materials-file entries it names."""
    used = {point[k]: own[point[k]] for k in ("substrate", "kirigami") if point.get(k) in own}
    if used:
        point["materials"] = {
            name: dict(
                row,
                stretch_range=None
                if row.get("stretch_range") is None
                else list(row["stretch_range"]),
            )
            for name, row in used.items()
        }
    return point


def _did_you_mean(bad, known) -> str:
    import difflib

    hints = [
        f"{m[0]!r} for {b!r}"
        for b in sorted(bad)
        if (m := difflib.get_close_matches(b, list(known), 1))
    ]
    return f" (did you mean {', '.join(hints)}?)" if hints else ""


def _check_fe_options(fe: dict, path: str):
    from .fe.scene import Scene

    fields = set(Scene.option_names()) - {
        "design",
        "lams",
        "level",
        "pattern",
        "w_over_L",
    }
    bad = set(fe) - fields
    if bad:
        raise ValueError(
            f"campaign file {path!r}: unknown [fe] key(s) {sorted(bad)}"
            f"{_did_you_mean(bad, fields | set(GRID_KEYS))}; known: {sorted(fields)} "
            "(level, pattern and w_over_L belong in [grid])"
        )
    for key, value in fe.items():
        if not isinstance(value, (int, float, str, bool)):
            raise ValueError(
                f"campaign file {path!r}: [fe] {key!r} must be a number, a string "
                f"or a flag; got {value!r}"
            )


def _design(point: dict):
    from .design import Design
    from .materials import Material, preset
    from .patterns import cross_area_fraction

    own = point.get("materials")
    sub, kir = preset(point["substrate"], own), preset(point["kirigami"], own)
    if point.get("t_s") is not None:
        sub = Material(sub.C1, sub.C2, point["t_s"], name=f"{sub.name}*")
    if point.get("t_k") is not None:
        kir = Material(kir.C1, kir.C2, point["t_k"], name=f"{kir.name}*")
    if point.get("n") is not None:  # an outline pattern's own coverage
        n = float(point["n"])
    else:
        n = 1.0 if point["pattern"] == "full" else cross_area_fraction(point["w_over_L"])
    return Design(
        sub,
        kir,
        L=point["L"],
        lam=point["lam"],
        n=n,
        stack=point["stack"],
        thinning=point["thinning"],
    )


def _canonical(obj):
    """Plain JSON values of a scene's fields (dataclasses, sets and numpy numbers included)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (set, frozenset)):
        return sorted(_canonical(x) for x in obj)
    if isinstance(obj, (list, tuple)):
        return [_canonical(x) for x in obj]
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in obj.items()}
    if getattr(obj, "ndim", 0) > 0:  # an outline pattern's coordinates
        return _canonical(obj.tolist())
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        return obj.item()
    if isinstance(obj, float):
        return repr(obj)  # every bit of the double
    return obj


def _scene(point: dict, fe_options: dict):
    from .fe.scene import Scene

    return Scene.from_design(
        _design(point),
        level=point["level"],
        lams=(float(point["lam"]),),
        pattern=point["pattern"],
        w_over_L=point["w_over_L"],
        **fe_options,
    )


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of kiricalc's own source files: a change to the model changes every key, also
    between releases that share a version number."""
    root = os.path.dirname(os.path.abspath(__file__))
    h = hashlib.sha256()
    for folder, _, files in sorted(os.walk(root)):
        for name in sorted(files):
            if name.endswith((".py", ".json")):
                path = os.path.join(folder, name)
                h.update(os.path.relpath(path, root).encode())
                with open(path, "rb") as f:
                    h.update(f.read())
    return h.hexdigest()[:16]


def scene_key(point: dict, fe_options: dict) -> str:
    """The content hash of a point's scene: every field of it (the design's materials and sizes,
    the mesh level, the effects, the solver's options), kiricalc's version and its code
    (:func:`code_fingerprint`). A point whose design is invalid is keyed by its values."""
    try:
        scene = _scene(point, fe_options)
    except ValueError:
        return _key_of({"invalid point": point, "fe": fe_options})
    return _key_of(scene)


def _key_of(scene) -> str:
    from . import __version__

    text = json.dumps(
        {"kiricalc": __version__, "code": code_fingerprint(), "scene": _canonical(scene)},
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _row(point: dict, key: str) -> dict:
    row = {c: None for c in COLUMNS}
    row.update(point)
    row.update(key=key, trusted=False, cached=False)
    return row


def _fill_design_columns(row: dict, design):
    from .threshold import threshold_estimate

    row["n"] = float(design.n)
    est = float(threshold_estimate(design))
    row["lam_c_estimate"] = est if math.isfinite(est) else None
    row["hl_closed_form"] = float(design.predict().hl)


def solve_point(
    point: dict,
    fe_options: dict,
    cache_dir: str | None = None,
    retry_failed: bool = False,
    key: str | None = None,
) -> dict:
    """One point's row: from the cache, else solved (and stored there).

    Runs in a Dask worker (one thread: MKL and the assembly are held to one thread unless the
    environment says otherwise). Never raises for a bad design or a failed solve: the row
    carries the error.
    """
    return solve_path([point], fe_options, cache_dir, retry_failed, [key])[0]


def solve_path(
    points: list,
    fe_options: dict,
    cache_dir: str | None = None,
    retry_failed: bool = False,
    keys: list | None = None,
) -> list:
    """The rows of points that differ only in λ, solved along one continuation path.

    The path is the one a single check of the largest λ walks (:meth:`kiricalc.fe.Scene.run`
    with every λ as a target), so each point's answer is its single check's, to the solver's
    tolerance, at the cost of one path. ``iterations`` of a row counts the Newton iterations
    from λ = 1 to its λ; ``factorizations`` and ``seconds`` are the whole path's, shared by
    its rows (``path_points`` says by how many). Where the path fails part-way, the points it
    reached keep their answers and the others carry the error. Cached points are looked up,
    not solved. Never raises for a bad design or a failed solve.
    """
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    os.environ.setdefault("KIRICALC_THREADS", "1")
    keys = [k or scene_key(p, fe_options) for p, k in zip(points, keys or [None] * len(points))]
    rows: list = [None] * len(points)
    todo = []
    for i, key in enumerate(keys):
        rows[i] = _lookup(cache_dir, key, retry_failed)
        if rows[i] is None:
            rows[i] = _row(points[i], key)
            todo.append(i)
    # an invalid design is its own row's error; the valid ones share the path
    valid = []
    for i in todo:
        try:
            _fill_design_columns(rows[i], _design(points[i]))
            valid.append(i)
        except ValueError as err:
            rows[i]["error"] = f"invalid point: {err}"
            rows[i]["seconds"] = 0.0
    valid.sort(key=lambda i: points[i]["lam"])
    if valid:
        t0 = time.perf_counter()
        lams = tuple(float(points[i]["lam"]) for i in valid)
        results, result, error, failure, scene = {}, None, None, None, None
        try:
            scene = _scene(points[valid[-1]], fe_options).replace(lams=lams)
            result = scene.run()
            results = {r.lam: r for r in result.results}
        except ValueError as err:
            error = f"invalid point: {err}"
        except Exception as err:  # noqa: BLE001 - a failed point is recorded, never dropped
            error, failure = f"{type(err).__name__}: {err}", err
            results = {r.lam: r for r in getattr(err, "results", [])}
        seconds = time.perf_counter() - t0
        steps = result.path if result is not None else getattr(failure, "path", [])
        for i in valid:
            row, lam = rows[i], float(points[i]["lam"])
            row["seconds"], row["path_points"] = seconds, len(valid)
            r = results.get(lam)
            if r is None:
                row["error"] = error
                continue
            # a point the path reached converged there and passed the state's checks, also
            # when the path failed further on: it is the single check's answer
            row.update(
                hl_mid=r.hl_mid,
                hl_nodes=r.hl_nodes,
                energy_full=r.energy_full,
                state=r.state,
                stable=r.stable,
                trusted=not r.surface_overlap,
                fe_over_closed=r.ratio,
                iterations=sum(s.iterations for s in steps if s.lam <= lam),
            )
            if result is not None:
                row.update(
                    lam_c=result.lam_c,
                    branch=result.branch,
                    dofs=result.dofs,
                    factorizations=result.factorizations,
                )
            else:
                row.update(lam_c=getattr(failure, "lam_c", None), branch=scene.branch)
    for i in todo:
        _write_cached(cache_dir, keys[i], rows[i])
    return rows


def _cache_path(cache_dir: str, key: str) -> str:
    return os.path.join(cache_dir, f"{key}.json")


def _lookup(cache_dir, key, retry_failed):
    """The cached row of ``key`` marked as such, or None (also for a failed one to retry)."""
    cached = _read_cached(cache_dir, key)
    if cached is None or (retry_failed and cached.get("error")):
        return None
    cached["cached"] = True
    return cached


def _read_cached(cache_dir, key):
    if cache_dir is None:
        return None
    try:
        with open(_cache_path(cache_dir, key)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _write_cached(cache_dir, key, row):
    if cache_dir is None:
        return
    os.makedirs(cache_dir, exist_ok=True)
    path = _cache_path(cache_dir, key)
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        json.dump(row, f)
    os.replace(tmp, path)  # a reader never sees half a row


def run_campaign(
    campaign: Campaign,
    *,
    cache_dir: str | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress=None,
    connect_timeout: float = 5.0,
):
    """Every point's row, in the grid's order, and how many were solved (not looked up).

    Points found in ``cache_dir`` are not sent to the cluster. Points that differ only in λ are
    one task, solved along one continuation path (:func:`solve_path`). The tasks run on a
    ``LocalCluster`` of ``workers`` processes with one thread each, or on the Dask scheduler at
    ``scheduler`` ("tcp://HOST:PORT"; its workers must see ``cache_dir`` for the cache to fill).
    ``progress(done, total, row)`` is called as each row arrives. Every finished point is in the
    cache as soon as it is solved, so an interrupted campaign (Ctrl-C) loses none of them.

    Raises
    ------
    ConnectionError
        when the scheduler cannot be reached within ``connect_timeout`` seconds.

    Returns
    -------
    rows, solved : list of dict (:data:`COLUMNS`), int
    """
    if workers < 1:
        raise ArgumentError("workers", f"must be at least 1; got {workers}")
    points = list(campaign.points)
    rows: list = [None] * len(points)
    todo = []
    done = 0
    keys = campaign.keys or tuple(campaign.key(p) for p in points)
    for i, key in enumerate(keys):
        cached = _lookup(cache_dir, key, retry_failed)
        if cached is not None:
            rows[i] = cached
            done += 1
            if progress is not None:
                progress(done, len(points), cached)
        else:
            todo.append(i)
    if todo:
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = None
        if scheduler is None:
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        try:
            client = Client(cluster if cluster is not None else scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as err:
            if cluster is not None:
                cluster.close()
            raise ConnectionError(
                f"cannot reach the Dask scheduler {scheduler or 'of the local cluster'} "
                f"within {connect_timeout:g} s ({err})"
            ) from None
        try:
            # the largest paths first: the longest tasks do not end up alone at the end
            paths = sorted(_paths(points, todo), key=lambda g: -max(points[i]["lam"] for i in g))
            futures = {
                client.submit(
                    solve_path,
                    [points[i] for i in group],
                    campaign.fe_options,
                    cache_dir,
                    retry_failed,
                    [keys[i] for i in group],
                    pure=False,
                ): group
                for group in paths
            }
            for future in as_completed(futures):
                for i, row in zip(futures[future], future.result()):
                    rows[i] = row
                    done += 1
                    if progress is not None:
                        progress(done, len(points), row)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return rows, len(todo)


def _paths(points, indices):
    """``indices`` grouped by everything but λ: the points of one group share a path."""
    groups: dict = {}
    for i in indices:
        rest = json.dumps(
            {k: v for k, v in points[i].items() if k != "lam"}, sort_keys=True, default=str
        )
        groups.setdefault(rest, []).append(i)
    return list(groups.values())


def write_csv(rows, path: str):
    """The rows as CSV (:data:`COLUMNS`; empty cells for missing values), written whole or not
    at all (a temporary file renamed into place)."""
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: ("" if r.get(k) is None else r[k]) for k in COLUMNS})
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
