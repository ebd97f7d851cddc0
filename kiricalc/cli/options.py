"""The options the commands share, and the design they describe.

One design model for every command: ``--pattern`` (the paper's cross by default) sets the
coverage n unless ``--n`` is given; the substrate is thinned by the pre-stretch unless
``--no-thinning``; ``--materials FILE`` adds named materials to the presets.
"""

import functools
from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import dumps
from ..units import parse_quantity
from ._app import Fail
from .calibrated import answering_model
from .pattern import fe_pattern, pattern_of, pattern_parameters  # noqa: F401 (the commands')


def _shape_names():
    from ..shapes import HEIGHT_LAWS

    return {name: name for name in HEIGHT_LAWS}


#: the height laws of kiricalc.shapes' registry (--shape)
Shape = Enum("Shape", _shape_names(), type=str)


class Stack(str, Enum):
    trilayer = "trilayer"
    bilayer = "bilayer"


class Energy(str, Enum):
    linear = "linear"
    exact = "exact"


class Symmetry(str, Enum):
    eighth = "eighth"
    quarter = "quarter"
    half = "half"
    full = "full"


class Model(str, Enum):
    paper = "paper"
    calibrated = "calibrated"


def _pattern_names():
    from ..patterns import PATTERNS

    return {name: name for name in PATTERNS}


#: --pattern's choices: the patterns of kiricalc.patterns' registry
PatternName = Enum("PatternName", _pattern_names(), type=str)


JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]
SubstrateOpt = Annotated[str, typer.Option(help="Substrate preset (see `kiricalc materials`).")]
KirigamiOpt = Annotated[str, typer.Option(help="Kirigami preset (see `kiricalc materials`).")]
MaterialsOpt = Annotated[
    Optional[str],
    typer.Option(
        "--materials",
        envvar="KIRICALC_MATERIALS",
        help="A TOML file of named materials ([[material]] tables, docs/cli.md) to use beside the "
        "presets; default $KIRICALC_MATERIALS.",
    ),
]
C1sOpt = Annotated[
    Optional[str], typer.Option("--c1-s", help="Substrate C1 [Pa], overrides the preset.")
]
C2sOpt = Annotated[Optional[str], typer.Option("--c2-s", help="Substrate C2 [Pa].")]
TsOpt = Annotated[Optional[str], typer.Option("--t-s", help="Substrate thickness [m].")]
C1kOpt = Annotated[Optional[str], typer.Option("--c1-k", help="Kirigami C1 [Pa].")]
C2kOpt = Annotated[Optional[str], typer.Option("--c2-k", help="Kirigami C2 [Pa].")]
TkOpt = Annotated[Optional[str], typer.Option("--t-k", help="Kirigami thickness [m].")]
LamOpt = Annotated[Optional[str], typer.Option("--lam", help="Pre-stretch lambda >= 1.")]
SymmetryOpt = Annotated[
    Optional[Symmetry],
    typer.Option(
        "--symmetry",
        help="The part simulated: eighth (the cross's mirror planes y = 0 and x = y), quarter "
        "(x = 0 and y = 0), half (y = 0) or full (no mirror plane). Default: the highest the "
        "pattern has (the lotus and polygons: their sector between two mirror lines).",
    ),
]
LamsOpt = Annotated[
    Optional[list[str]], typer.Option("--lam", help="Pre-stretch(es) to report, repeated.")
]
LamsRangeOpt = Annotated[
    Optional[str], typer.Option("--lam-range", help="START:STOP:STEP instead of --lam.")
]
EpsOpt = Annotated[
    Optional[str], typer.Option("--eps", help="Pre-strain lambda - 1 >= 0 (precise near 1).")
]
LOpt = Annotated[
    Optional[str],
    typer.Option(
        "--L",
        "-L",
        help="Tip-to-tip size L [m] (default: the pattern's, 40 mm but for a polygon file's own).",
    ),
]
PatternOpt = Annotated[
    PatternName,
    typer.Option(
        "--pattern",
        help="The kirigami pattern: cross (the paper's, coverage n = 0.263), full (n = 1), "
        "lotus (the flytrap's flower, n = 0.596) or polygon (outlines from --pattern-file). Sets "
        "n unless --n is given, and the FE's geometry (the FE meshes each one, between two of "
        "its mirror lines where it has them).",
    ),
]
PatternFileOpt = Annotated[
    Optional[str],
    typer.Option(
        "--pattern-file",
        help="The outlines of --pattern polygon: a JSON file (units, substrate, kirigami, holes; "
        "docs/cli.md).",
    ),
]
PatternParamOpt = Annotated[
    Optional[list[str]],
    typer.Option(
        "--pattern-param",
        help="A parameter of the pattern as NAME=VALUE, repeated (the lotus: R, inner, petals, "
        "cut, substrate_scale; the cross: w_over_L, substrate_scale; lengths with units, "
        "e.g. R=25mm).",
    ),
]
NOpt = Annotated[
    Optional[str],
    typer.Option(
        "--n", help="Area fraction covered by kirigami, in [0, 1] (default: the pattern's)."
    ),
]
NuOpt = Annotated[
    str, typer.Option("--nu", help="Poisson's ratio of the plate model, in (-1, 0.5].")
]
ShapeOpt = Annotated[Shape, typer.Option(help="Height law: pyramid (eq50) or spherical cap (rel).")]
StackOpt = Annotated[Stack, typer.Option(help="trilayer (kirigami on both faces) or bilayer.")]
ThinOpt = Annotated[
    bool,
    typer.Option(
        "--thinning/--no-thinning",
        help="The substrate thinned to t_s/lambda^2 by the pre-stretch (as in the FE and the "
        "calibrated law); --no-thinning: the paper's formulas, natural t_s.",
    ),
]
EnergyOpt = Annotated[
    Energy,
    typer.Option(
        help="Energy balance: linear (paper, 1/2 C_s eps^2) or exact (Mooney-Rivlin W t_s)."
    ),
]
ModelOpt = Annotated[
    Optional[Model],
    typer.Option(
        "--model",
        help="paper (the paper's closed form) or calibrated (the height law fitted to the FE: "
        "threshold, pitchfork, thinned substrate; `kiricalc calibrate` shows it). Default: "
        "calibrated inside its fitted range, the paper's outside it (with a warning).",
    ),
]

MATERIAL_FIELDS = (("substrate", "c1_s", "c2_s", "t_s"), ("kirigami", "c1_k", "c2_k", "t_k"))
#: the options of a design, as a command's locals() name them
DESIGN_KEYS = (
    "substrate",
    "kirigami",
    "c1_s",
    "c2_s",
    "t_s",
    "c1_k",
    "c2_k",
    "t_k",
    "lam",
    "eps",
    "L",
    "n",
    "nu",
    "shape",
    "stack",
    "thinning",
    "energy",
    "model",
    "pattern",
    "pattern_file",
    "pattern_param",
    "materials",
)


def design_options(scope: dict) -> dict:
    """The design options out of a command's locals()."""
    return {k: scope[k] for k in DESIGN_KEYS if k in scope}


def material_table(path) -> dict:
    """The presets, with the materials of ``--materials`` beside them; a copy the caller may
    change. The file is read again only when it changed (``sweep`` builds a design a size and
    coverage)."""
    import os

    try:
        stamp = None if path is None else (os.stat(path).st_mtime_ns, os.stat(path).st_size)
        table = _read_table(path, stamp)
    except OSError as err:
        raise Fail(f"option --materials: cannot read {path!r}: {err.strerror}") from None
    return {name: dict(row) for name, row in table.items()}


@functools.lru_cache(maxsize=4)
def _read_table(path, stamp) -> dict:
    from ..materials import presets

    return presets(path)


def material(role: str, name: str, overrides: dict, table: dict):
    """The ``role`` sheet named ``name`` (an entry of ``table``, :func:`material_table`), with
    any constant given on the command line in place of its own."""
    from .._validate import ArgumentError
    from ..materials import Material, _did_you_mean, preset

    fitting = {k: m for k, m in table.items() if m.get("role") in (None, role)}
    if name not in table:
        raise Fail(
            f"option --{role} must be one of {sorted(fitting)}; got {name!r}"
            f"{_did_you_mean(name, fitting)}"
        )
    if name not in fitting:
        raise Fail(
            f"option --{role}: {name!r} is a {table[name]['role']} preset; a {role} is one of "
            f"{sorted(fitting)}"
        )
    base = preset(name, table)
    _, c1o, c2o, to = next(m for m in MATERIAL_FIELDS if m[0] == role)
    option = {"C1": c1o, "C2": c2o, "thickness": to}
    values = {}
    for field, dim in (("C1", "modulus"), ("C2", "modulus"), ("thickness", "length")):
        raw = overrides.get(option[field])
        values[field] = (
            getattr(base, field) if raw is None else parse_quantity(raw, dim, _flag(option[field]))
        )
    overridden = any(overrides.get(k) is not None for k in option.values())
    try:
        return Material(
            values["C1"],
            values["C2"],
            values["thickness"],
            name=f"{base.name}*" if overridden else base.name,
            density=base.density,
            stretch_range=base.stretch_range,
        )
    except ArgumentError as err:
        flags = " + ".join(_flag(option[a]) for a in err.argument.split(" + "))
        raise Fail(
            err.phrased(("options " if " + " in err.argument else "option ") + flags)
        ) from None


def _flag(key: str) -> str:
    return "--" + key.replace("_", "-")


def build_design(
    *,
    substrate,
    kirigami,
    lam,
    eps,
    L,
    n,
    nu,
    shape,
    stack,
    thinning,
    energy,
    model=Model.paper,
    pattern=PatternName.cross,
    pattern_file=None,
    pattern_param=None,
    materials=None,
    **overrides,
):
    """The design of a command's options; ``model`` None (no --model given) is "auto", ``n``
    and ``L`` None the pattern's coverage and size."""
    from ..design import Design

    if lam is not None and eps is not None:
        raise Fail(f"give one of --lam and --eps, not both; got --lam {lam} --eps {eps}")
    table = material_table(materials)
    shape_of = pattern_of(pattern, pattern_file, pattern_param)  # once: a polygon's file is I/O
    model = answering_model(shape_of, model, stack.value)
    d = Design(
        material("substrate", substrate, overrides, table),
        material("kirigami", kirigami, overrides, table),
        L=shape_of.L if L is None else parse_quantity(L, "length", "--L"),
        lam=None if lam is None else parse_quantity(lam, "dimensionless", "--lam"),
        eps=None if eps is None else parse_quantity(eps, "dimensionless", "--eps"),
        n=shape_of.n if n is None else parse_quantity(n, "dimensionless", "--n"),
        nu=parse_quantity(nu, "dimensionless", "--nu"),
        shape=shape.value,
        stack=stack.value,
        thinning=thinning,
        energy=energy.value,
        model="auto" if model is None else model.value,
    )
    check_plausible(d, dict(L=L, t_s=overrides.get("t_s"), t_k=overrides.get("t_k")))
    return d


def checked(raw: str, dim: str, option: str, *, lo: float, lo_open: bool = False, unit: str = ""):
    """A command-line quantity in SI, checked against its lower bound under its own option name
    (the library's own check would name its argument, not this option)."""
    value = parse_quantity(raw, dim, option)
    if not (value > lo if lo_open else value >= lo):
        raise Fail(f"option {option} must be {'>' if lo_open else '>='} {lo:g}{unit}; got {raw}")
    return value


def looks_like_metres(raw, value, option: str, limit: float, what: str):
    """Warn (stderr) when a length is implausibly large: SI is kept, the likely intent said."""
    import warnings

    if raw is None or not value > limit:
        return
    plain = str(raw).strip().replace(".", "", 1).isdigit()
    hint = f"; did you mean {str(raw).strip()}mm?" if plain else ""
    warnings.warn(
        f"{option} {str(raw).strip()} is read as {value:g} m, {what}{hint}",
        UserWarning,
        stacklevel=2,
    )


def check_plausible(d, raw: dict):
    """The design's lengths against what a kirigami laminate is: L up to a metre, layers thinner
    than L/5 (warnings, not errors: SI is the contract)."""
    L = float(d.L) if d.L is not None and getattr(d.L, "ndim", 0) == 0 else None
    looks_like_metres(raw.get("L"), L or 0.0, "--L", 1.0, "over a metre")
    for key, layer in (("t_s", d.substrate), ("t_k", d.kirigami)):
        t = float(layer.thickness)
        if L is not None and t > L / 5:
            looks_like_metres(
                raw.get(key) or f"{t:g}",
                t,
                _flag(key),
                L / 5,
                f"a layer thicker than L/5 (L = {L:g} m)",
            )


def lam_values(text: str, option: str = "--lam-range"):
    """START:STOP:STEP of pre-stretches, as an array (:func:`kiricalc.units.stretch_range`)."""
    from ..units import stretch_range

    try:
        return stretch_range(text, f"option {option}")
    except ValueError as err:
        raise Fail(str(err)) from None


def pre_stretches(lam, lam_range, default: str) -> list:
    """The sorted pre-stretches of ``--lam`` (repeated) or ``--lam-range`` (not both), else of
    ``default`` (a START:STOP:STEP range, or one value)."""
    if lam and lam_range:
        raise Fail("give --lam values or --lam-range, not both")
    if lam_range:
        values = lam_values(lam_range)
    elif lam:
        values = [parse_quantity(x, "dimensionless", "--lam") for x in lam]
    elif ":" in default:
        values = lam_values(default)
    else:
        values = [parse_quantity(default, "dimensionless", "--lam")]
    return sorted(set(float(x) for x in values))


def design_json(d, pattern=None) -> dict:
    out = dict(
        substrate=material_json(d.substrate),
        kirigami=material_json(d.kirigami),
        L=d.L,
        lam=d.lam,
        eps=d.eps,
        n=d.n,
        nu=d.nu,
        shape=d.shape,
        stack=d.stack,
        thinning=d.thinning,
        energy=d.energy,
        model=d.model,
    )
    return out if pattern is None else out | {"pattern": pattern.value}


def material_json(m) -> dict:
    return dict(
        name=m.name,
        C1=m.C1,
        C2=m.C2,
        thickness=m.thickness,
        E=m.E,
        density=m.density,
        stretch_range=None if m.stretch_range is None else list(m.stretch_range),
    )


def describe(d, pattern=None, model=None) -> str:
    """The design a command evaluated, in the words of its title: pattern and n, thinning, law,
    model."""
    where = f"{pattern.value} pattern, " if pattern is not None else ""
    from ..output import fmt

    text = f"{where}n = {fmt(d.n)}, thinning {on(d.thinning)}, {d.shape} law"
    if model == "calibrated":
        from ..calibration import calibrated_patterns

        return text + f", calibrated model (fitted on the {', '.join(calibrated_patterns())})"
    return text + (f", {model} model" if model else "")


def model_name(model) -> str:
    """The model that answered, as one word (an array of them: "mixed" unless all agree)."""
    if isinstance(model, str):
        return model
    names = set(map(str, model.ravel().tolist()))
    return names.pop() if len(names) == 1 else "mixed"


def on(flag) -> str:
    return "on" if flag else "off"


def output_format(as_json: bool, given, default, json_format):
    """--format and --json together: the same answer, or an error (never one silently winning)."""
    if as_json and given is not None and given is not json_format:
        raise Fail(f"give --json or --format {given.value}, not both")
    return json_format if as_json else (given or default)


def emit(as_json: bool, payload: dict, text: str):
    typer.echo(dumps(payload) if as_json else text)


def write_output(path: str, write, option: str) -> str:
    """Write a file whole or not at all (a temporary file beside it, renamed into place; a
    device such as /dev/stdout written directly); an OSError becomes one line naming the
    option, the path and the reason. ``write(f)`` writes to the open binary file. Returns the
    path written."""
    import os

    special = os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path)
    target = path if special else f"{path}.{os.getpid()}.part"
    try:
        if os.path.isdir(path):
            raise IsADirectoryError(21, "Is a directory")
        with open(target, "wb") as f:
            write(f)
        if not special:
            os.replace(target, path)
    except OSError as err:
        if not special and os.path.exists(target):
            os.remove(target)
        raise Fail(f"option {option}: cannot write {path!r}: {err.strerror or err}") from None
    return path


def outside_validity(reasons) -> list[str]:
    """The non-empty reasons among ``reasons`` (one string or an array), each said once on
    stderr as a warning; the caller exits with status 6 when any remain."""
    import numpy as np

    found = list(
        dict.fromkeys(
            r for r in np.atleast_1d(np.asarray(reasons, dtype=object)).ravel().tolist() if r
        )
    )
    for r in found:
        typer.echo(f"kiricalc: warning: outside the model's validity: {r}", err=True)
    return found
