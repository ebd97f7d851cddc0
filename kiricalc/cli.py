"""The ``kiricalc`` command: design queries as tables or JSON. No physics here.

Exit status: 0 success; 2 bad option value or usage; 3 the design asked for
is infeasible (an answer, explained in the output); 4 ``batch`` finished but
some rows were bad; 5 an FE solve failed (``verify``; ``campaign``: some point failed).
"""

import inspect
import math
import sys
from enum import Enum
from typing import Annotated, Optional

import typer
import typer.core

from . import __version__
from .output import dumps, fmt, table
from .units import parse_quantity

EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_BAD_ROWS, EXIT_FE_FAILED = 2, 3, 4, 5

class _Commands(typer.core.TyperGroup):
    """The command group: an option that takes one value, given twice, is a usage error (click
    would silently keep the last one)."""

    def resolve_command(self, ctx, args):
        name, cmd, rest = super().resolve_command(ctx, args)
        if cmd is not None:
            _refuse_repeats(cmd, rest)
        return name, cmd, rest


def _refuse_repeats(cmd, args):
    try:
        from typer._click.exceptions import UsageError
    except ImportError:  # typer releases that use the external click
        from click.exceptions import UsageError

    single = {}
    for param in cmd.params:
        if getattr(param, "param_type_name", "") == "option" and not param.multiple:
            for opt in param.opts + param.secondary_opts:
                single[opt] = param
    seen: dict = {}
    for arg in args:
        if arg == "--":
            break
        opt = arg.split("=", 1)[0]
        if opt in single:
            seen.setdefault(single[opt].name, []).append(opt)
    for name, given in seen.items():
        if len(given) > 1:
            shown = " and ".join(dict.fromkeys(given))
            raise UsageError(f"option {shown} given {len(given)} times; it takes one value (give it "
                             "once)")


app = typer.Typer(
    name="kiricalc", no_args_is_help=True, rich_markup_mode=None, cls=_Commands,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
    help="Design calculator for bistable kirigami laminates (Mungekar et al.). "
         "Lengths and moduli take plain SI numbers or units: 40mm, 1.1 mm, 22.1kPa, 1.2MPa.")


class Shape(str, Enum):
    pyramid = "pyramid"
    cap = "cap"


class Stack(str, Enum):
    trilayer = "trilayer"
    bilayer = "bilayer"


class Energy(str, Enum):
    linear = "linear"
    exact = "exact"


class Model(str, Enum):
    paper = "paper"
    calibrated = "calibrated"


class Fail(Exception):
    """A user-facing error: one line on stderr, then the exit status."""

    def __init__(self, message: str, code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.code = code


def _fail_line(message: str, code: int):
    typer.echo(f"kiricalc: error: {message}", err=True)
    raise typer.Exit(code)


def _command(func):
    """Register a command whose ValueErrors become one stderr line and exit status 2, and whose
    warnings (e.g. a design outside the calibrated range) one stderr line each."""
    def run(**kwargs):
        import warnings

        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", UserWarning)
                try:
                    return func(**kwargs)
                finally:
                    seen = set()
                    for w in caught:
                        if issubclass(w.category, UserWarning) and str(w.message) not in seen:
                            seen.add(str(w.message))
                            typer.echo(f"kiricalc: warning: {w.message}", err=True)
        except Fail as err:
            _fail_line(str(err), err.code)
        except ValueError as err:
            _fail_line(_option_names(str(err)), EXIT_BAD_INPUT)
        except ImportError as err:
            _fail_line(f"this command needs the package '{err.name}': pip install {err.name}", 1)
    run.__signature__ = inspect.signature(func)
    run.__annotations__ = dict(func.__annotations__)
    run.__name__, run.__doc__ = func.__name__, func.__doc__
    return app.command(func.__name__)(run)


_ARGUMENT_TO_OPTION = {"'L'": "--L", "'level'": "--level", "'n'": "--n", "'nu'": "--nu", "'lam'": "--lam", "'lam_max'": "--lam-max",
                       "'solver'": "--solver",
                       "'eps'": "--eps", "'hl'": "--hl", "'height'": "--height"}


def _option_names(message: str) -> str:
    """Say "option --L" where the library said "argument 'L'"."""
    for arg, option in _ARGUMENT_TO_OPTION.items():
        message = message.replace(f"argument {arg}", f"option {option}")
    return message


# -- shared options --------------------------------------------------------------------------

JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]
SubstrateOpt = Annotated[str, typer.Option(help="Substrate preset (see `kiricalc materials`).")]
KirigamiOpt = Annotated[str, typer.Option(help="Kirigami preset (see `kiricalc materials`).")]
C1sOpt = Annotated[Optional[str], typer.Option("--c1-s", help="Substrate C1 [Pa], overrides the preset.")]
C2sOpt = Annotated[Optional[str], typer.Option("--c2-s", help="Substrate C2 [Pa].")]
TsOpt = Annotated[Optional[str], typer.Option("--t-s", help="Substrate thickness [m].")]
C1kOpt = Annotated[Optional[str], typer.Option("--c1-k", help="Kirigami C1 [Pa].")]
C2kOpt = Annotated[Optional[str], typer.Option("--c2-k", help="Kirigami C2 [Pa].")]
TkOpt = Annotated[Optional[str], typer.Option("--t-k", help="Kirigami thickness [m].")]
LamOpt = Annotated[Optional[str], typer.Option("--lam", help="Pre-stretch lambda >= 1.")]
EpsOpt = Annotated[Optional[str], typer.Option("--eps", help="Pre-strain lambda - 1 >= 0 (precise near 1).")]
LOpt = Annotated[str, typer.Option("--L", "-L", help="Tip-to-tip size L [m].")]
NOpt = Annotated[str, typer.Option("--n", help="Area fraction covered by kirigami, in [0, 1].")]
NuOpt = Annotated[str, typer.Option("--nu", help="Poisson's ratio of the plate model, in (-1, 0.5].")]
ShapeOpt = Annotated[Shape, typer.Option(help="Height law: pyramid (eq50) or spherical cap (rel).")]
StackOpt = Annotated[Stack, typer.Option(help="trilayer (kirigami on both faces) or bilayer.")]
ThinOpt = Annotated[bool, typer.Option("--thinning/--no-thinning",
                                       help="Substrate thickness t_s/lambda^2 in C_s and D.")]
EnergyOpt = Annotated[Energy, typer.Option(help="Energy balance: linear (paper, 1/2 C_s eps^2) "
                                                "or exact (Mooney-Rivlin W t_s).")]

ModelOpt = Annotated[Optional[Model], typer.Option(
    "--model", help="paper (the paper's closed form) or calibrated (the height law fitted to the FE: "
                    "threshold, pitchfork, thinned substrate; `kiricalc calibrate` shows it). Default: "
                    "calibrated inside its fitted range, the paper's outside it (with a warning).")]

MATERIAL_FIELDS = (("substrate", "c1_s", "c2_s", "t_s"), ("kirigami", "c1_k", "c2_k", "t_k"))


def _material(role: str, name: str, overrides: dict):
    from .materials import Material, _did_you_mean, preset, presets
    table_ = presets()
    fitting = {k: m for k, m in table_.items() if m.get("role") in (None, role)}
    if name not in table_:
        raise Fail(f"option --{role} must be one of {sorted(fitting)}; got {name!r}"
                   f"{_did_you_mean(name, fitting)}")
    if name not in fitting:
        raise Fail(f"option --{role}: {name!r} is a {table_[name]['role']} preset; a {role} is one of "
                   f"{sorted(fitting)}")
    base = preset(name)
    _, c1o, c2o, to = next(m for m in MATERIAL_FIELDS if m[0] == role)
    values = {}
    for field, key, dim in (("C1", c1o, "modulus"), ("C2", c2o, "modulus"),
                            ("thickness", to, "length")):
        raw = overrides.get(key)
        values[field] = getattr(base, field) if raw is None else \
            parse_quantity(raw, dim, "--" + key.replace("_", "-"))
    try:
        return Material(values["C1"], values["C2"], values["thickness"],
                        name=base.name if all(overrides.get(k) is None for k in (c1o, c2o, to))
                        else f"{base.name}*")
    except ValueError as err:
        msg = str(err)
        for field, key in (("'thickness'", to), ("'C1' + 'C2'", f"{c1o}' + '{c2o}"),
                           ("'C1'", c1o), ("'C2'", c2o)):
            msg = msg.replace(f"argument {field}", f"option --{key.replace('_', '-')}")
            msg = msg.replace(f"arguments {field}", f"options --{key.replace('_', '-')}")
        raise ValueError(msg.replace("' + '", " + --").replace("_", "-")) from None


def _design(*, substrate, kirigami, lam, eps, L, n, nu, shape, stack, thinning, energy,
            model=Model.paper, **materials):
    """The design of a command's options; ``model`` None (no --model given) is "auto"."""
    from .design import Design
    if lam is not None and eps is not None:
        raise Fail(f"give one of --lam and --eps, not both; got --lam {lam} --eps {eps}")
    d = Design(
        _material("substrate", substrate, materials), _material("kirigami", kirigami, materials),
        L=parse_quantity(L, "length", "--L"),
        lam=None if lam is None else parse_quantity(lam, "dimensionless", "--lam"),
        eps=None if eps is None else parse_quantity(eps, "dimensionless", "--eps"),
        n=parse_quantity(n, "dimensionless", "--n"), nu=parse_quantity(nu, "dimensionless", "--nu"),
        shape=shape.value, stack=stack.value, thinning=thinning, energy=energy.value,
        model="auto" if model is None else model.value)
    _check_plausible(d, dict(L=L, t_s=materials.get("t_s"), t_k=materials.get("t_k")))
    return d


def _checked(raw: str, dim: str, option: str, *, lo: float, lo_open: bool = False, unit: str = ""):
    """A command-line quantity in SI, checked against its lower bound under its own option name
    (the library's own check would name its argument, not this option)."""
    value = parse_quantity(raw, dim, option)
    if not (value > lo if lo_open else value >= lo):
        raise Fail(f"option {option} must be {'>' if lo_open else '>='} {lo:g}{unit}; got {raw}")
    return value


def _looks_like_metres(raw, value, option: str, limit: float, what: str):
    """Warn (stderr) when a length is implausibly large: SI is kept, the likely intent said."""
    import warnings

    if raw is None or not value > limit:
        return
    plain = str(raw).strip().replace(".", "", 1).isdigit()
    hint = f"; did you mean {str(raw).strip()}mm?" if plain else ""
    warnings.warn(f"{option} {str(raw).strip()} is read as {value:g} m, {what}{hint}", UserWarning, stacklevel=2)


def _check_plausible(d, raw: dict):
    """The design's lengths against what a kirigami laminate is: L up to a metre, layers thinner
    than L/5 (warnings, not errors: SI is the contract)."""
    L = float(d.L) if d.L is not None and getattr(d.L, "ndim", 0) == 0 else None
    _looks_like_metres(raw.get("L"), L or 0.0, "--L", 1.0, "over a metre")
    for key, layer in (("t_s", d.substrate), ("t_k", d.kirigami)):
        t = float(layer.thickness)
        if L is not None and t > L / 5:
            _looks_like_metres(raw.get(key) or f"{t:g}", t, "--" + key.replace("_", "-"), L / 5,
                               f"a layer thicker than L/5 (L = {L:g} m)")


def _verify_defaults(n, thinning, verify: bool):
    """--n and --thinning when not given: the closed form's (full cover, no thinning), or with
    --verify the FE's (the cross's own coverage, the substrate thinned)."""
    if n is None:
        from .patterns import cross_area_fraction
        n = repr(cross_area_fraction()) if verify else "1"
    return n, verify if thinning is None else thinning


def _design_json(d) -> dict:
    return dict(substrate=_material_json(d.substrate), kirigami=_material_json(d.kirigami),
                L=d.L, lam=d.lam, eps=d.eps, n=d.n, nu=d.nu, shape=d.shape, stack=d.stack,
                thinning=d.thinning, energy=d.energy, model=d.model)


def _material_json(m) -> dict:
    return dict(name=m.name, C1=m.C1, C2=m.C2, thickness=m.thickness, E=m.E)


def _write_output(path: str, write, option: str) -> str:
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


def _on(flag) -> str:
    return "on" if flag else "off"


def _output_format(as_json: bool, given, default, json_format):
    """--format and --json together: the same answer, or an error (never one silently winning)."""
    if as_json and given is not None and given is not json_format:
        raise Fail(f"give --json or --format {given.value}, not both")
    return json_format if as_json else (given or default)


def _emit(as_json: bool, payload: dict, text: str):
    typer.echo(dumps(payload) if as_json else text)


def _version(value: bool):
    if value:
        typer.echo(f"kiricalc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                help="Print the version and exit.")] = False):
    """Design calculator for bistable kirigami laminates."""


# -- commands ----------------------------------------------------------------------------------

PREDICTION_ROWS = (("D", "bending stiffness D", "N m"), ("C_s", "membrane stiffness C_s", "N/m"),
                   ("kappa", "curvature kappa", "1/m"), ("kL", "kappa L", "-"),
                   ("hl", "H/L", "-"), ("H", "height H", "m"))


def _predict_payload(d):
    other = d.replace(stack="bilayer" if d.stack == "trilayer" else "trilayer")
    p, q = d.predict(), other.predict()
    by_stack = {d.stack: p, other.stack: q}
    results = {s: {k: getattr(by_stack[s], k) for k, _, _ in PREDICTION_ROWS}
               | {"shape_valid": by_stack[s].shape_valid} for s in ("trilayer", "bilayer")}
    for r in results.values():
        if r["shape_valid"] is False:
            # a cap past κL = 4 does not exist: no height, rather than one taller than L/2
            r["hl"] = r["H"] = None
    from .threshold import threshold_estimate

    for stack in ("trilayer", "bilayer"):
        lam_c = threshold_estimate(d.replace(stack=stack))
        # a bilayer bends at once (λ_c = 1); inf: the law has no threshold at any pre-stretch
        results[stack]["lam_c"] = float(lam_c) if math.isfinite(lam_c) else None
    from .calibration import calibration, in_range

    lo, hi = calibration()["range"]["n"]
    outside = "" if in_range(d, keys=("n",))[0] else f"at n = {fmt(d.n)} it is an extrapolation; "
    note = (f"buckling threshold: the plate law fitted to FE thresholds of the cross (n = {lo:.3f}-{hi:.3f}); "
            f"{outside}a bilayer bends at once (1)")
    used = _model_name(p.model)
    results[d.stack]["model"] = used
    results[other.stack]["model"] = _model_name(q.model)
    return p, dict(command="predict", design=_design_json(d), stack=d.stack, rho=p.rho,
                   t_s_model=p.t_s, model=used, results=results, threshold_note=note)


def _model_name(model) -> str:
    """The model that answered, as one word (an array of them: "mixed" unless all agree)."""
    if isinstance(model, str):
        return model
    names = set(map(str, model.ravel().tolist()))
    return names.pop() if len(names) == 1 else "mixed"


def _or_none(x):
    return "none" if x is None else x


@_command
def predict(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
            c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
            c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
            lam: LamOpt = None, eps: EpsOpt = None, L: LOpt = "40mm", n: NOpt = "1",
            nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, stack: StackOpt = Stack.trilayer,
            thinning: ThinOpt = False, energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
            json: JsonOpt = False):
    """D, C_s, kappa, kappa L, H/L and H of a design and of its other-stack counterpart."""
    if lam is None and eps is None:
        raise Fail("give the pre-stretch: --lam (>= 1) or --eps (>= 0)")
    d = _design(**_design_options(locals()))
    p, payload = _predict_payload(d)
    res = payload["results"]
    rows = [[label, unit, res["trilayer"][k], res["bilayer"][k]] for k, label, unit in PREDICTION_ROWS]
    rows.append(["rho = sqrt(D_tri/D_bi)", "-", p.rho, p.rho])
    rows.append(["buckling threshold lambda_c", "-", _or_none(res["trilayer"]["lam_c"]),
                 _or_none(res["bilayer"]["lam_c"])])
    note = payload["threshold_note"]
    text = table(["quantity", "unit", "trilayer", "bilayer"], rows,
                 title=f"{d.substrate.name} + {d.kirigami.name}, L = {fmt(d.L)} m, lambda = {fmt(d.lam)}, "
                       f"n = {fmt(d.n)}, thinning {_on(d.thinning)}, {d.shape} law, {payload['model']} model "
                       f"(design: {d.stack})")
    text += f"\n{note}"
    _emit(json, payload, text)
    impossible = [stack for stack in ("trilayer", "bilayer") if not res[stack]["shape_valid"]]
    for stack in impossible:
        typer.echo(f"kiricalc: warning: {stack}: kappa L = {fmt(res[stack]['kL'])} > 4: no spherical cap is "
                   "that tall (H/L would exceed 1/2); the cap law does not apply (its H/L and H are "
                   "left out)", err=True)
    if d.stack in impossible:
        raise typer.Exit(EXIT_INFEASIBLE)


def _design_options(scope: dict) -> dict:
    """The design options out of a command's locals()."""
    keys = ("substrate", "kirigami", "c1_s", "c2_s", "t_s", "c1_k", "c2_k", "t_k", "lam", "eps",
            "L", "n", "nu", "shape", "stack", "thinning", "energy", "model")
    return {k: scope[k] for k in keys if k in scope}


LayerOpt = Annotated[Optional[list[str]], typer.Option(
    "--layer", help="A layer 'E,t' (bottom to top), repeated: a general stack.")]


@_command
def stiffness(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
              c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
              c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
              n: NOpt = "1", nu: NuOpt = "0.5", thinning_lam: Annotated[Optional[str], typer.Option(
                  "--thinning-lam", help="Thin the substrate to t_s/lambda^2 for this lambda.")] = None,
              layer: LayerOpt = None, json: JsonOpt = False):
    """Neutral axis, D_bi, D_tri, their ratio and rho; or D of any --layer stack."""
    from .laminate import laminate_stiffness, neutral_axis
    nu_v = parse_quantity(nu, "dimensionless", "--nu")
    if layer:
        E, t = [], []
        for i, spec in enumerate(layer):
            parts = spec.split(",")
            if len(parts) != 2:
                raise Fail(f"option --layer takes 'E,t' (e.g. 614kPa,1.6mm); got {spec!r}")
            E.append(parse_quantity(parts[0], "modulus", f"--layer #{i + 1} E"))
            t.append(parse_quantity(parts[1], "length", f"--layer #{i + 1} t"))
        try:
            D = laminate_stiffness(E, t, nu_v)
        except ValueError as err:
            import re
            raise Fail(re.sub(r"argument '([Et])\[(\d+)\]'",
                              lambda m: f"option --layer #{int(m.group(2)) + 1} {m.group(1)}", str(err))) from None
        payload = dict(command="stiffness", layers=[dict(E=e, t=x) for e, x in zip(E, t)], nu=nu_v, D=D)
        rows = [[f"layer {i + 1}", e, x] for i, (e, x) in enumerate(zip(E, t))]
        text = table(["layer (bottom to top)", "E [Pa]", "t [m]"], rows) + f"\n\nD = {fmt(D)} N m (about the neutral axis)"
        return _emit(json, payload, text)
    lam = None if thinning_lam is None else _checked(thinning_lam, "dimensionless", "--thinning-lam", lo=1.0)
    d = _design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s, c1_k=c1_k,
                c2_k=c2_k, t_k=t_k, lam=lam if lam is not None else 1.0, eps=None, L="1", n=n, nu=nu,
                shape=Shape.pyramid, stack=Stack.trilayer, thinning=lam is not None, energy=Energy.linear)
    p = d.predict()
    zbar = neutral_axis(d.substrate.E, p.t_s, d.kirigami.E, d.kirigami.thickness)
    payload = dict(command="stiffness", design=_design_json(d), t_s_model=p.t_s, zbar=zbar,
                   D_bi=p.D_bi, D_tri=p.D_tri, ratio=p.D_tri / p.D_bi, rho=p.rho, C_s=p.C_s)
    rows = [["neutral axis zbar (from substrate free face)", "m", zbar], ["D_bi", "N m", p.D_bi],
            ["D_tri", "N m", p.D_tri], ["D_tri / D_bi", "-", p.D_tri / p.D_bi],
            ["rho = sqrt(D_tri/D_bi)", "-", p.rho], ["C_s", "N/m", p.C_s]]
    text = table(["quantity", "unit", "value"], rows,
                 title=f"{d.substrate.name} (t_s = {fmt(p.t_s)} m) + {d.kirigami.name}, n = {fmt(d.n)}")
    _emit(json, payload, text)


def _solution_json(s) -> dict:
    return dict(feasible=s.feasible, reason=s.reason, L=s.L, lam=s.lam, eps=s.eps)


@_command
def rescale(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
            c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
            c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
            lam: LamOpt = None, eps: EpsOpt = None, L: LOpt = "40mm",
            n: Annotated[Optional[str], typer.Option(
                "--n", help="Area fraction covered by kirigami, in [0, 1] (default 1; with --verify "
                            "the cross's own).")] = None,
            nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid,
            thinning: Annotated[Optional[bool], typer.Option(
                "--thinning/--no-thinning", help="Substrate thickness t_s/lambda^2 in C_s and D "
                                                 "(default off; with --verify on, as in the FE).")] = None,
            energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
            to_L: Annotated[Optional[str], typer.Option("--to-L", help="Trilayer size: solve its lambda.")] = None,
            to_lam: Annotated[Optional[str], typer.Option("--to-lam", help="Trilayer lambda: solve its size.")] = None,
            verify: Annotated[bool, typer.Option(
                "--verify", help="Solve the bilayer and both trilayer routes in the FE (the cross, "
                                 "quick level) and print each H/L beside the prediction.")] = False,
            json: JsonOpt = False):
    """Move a bilayer design (--lam, --L) to a trilayer with the same H/L: both routes.

    Exit status 3 when the route asked for (--to-L/--to-lam, else same L) is infeasible; 5 when
    an FE solve of --verify fails.
    """
    from .design import rescale_to_trilayer
    if lam is None and eps is None:
        raise Fail("give the bilayer's pre-stretch: --lam (>= 1) or --eps (>= 0)")
    n, thinning = _verify_defaults(n, thinning, verify)
    scope = dict(locals(), stack=Stack.bilayer)
    d = _design(**_design_options(scope))
    kwargs = {}
    if to_L is not None:
        kwargs["L"] = _checked(to_L, "length", "--to-L", lo=0.0, lo_open=True, unit=" m")
    if to_lam is not None:
        kwargs["lam"] = _checked(to_lam, "dimensionless", "--to-lam", lo=1.0)
    if len(kwargs) > 1:
        raise Fail("give one of --to-L and --to-lam, not both")
    r = rescale_to_trilayer(d, **kwargs)
    asked = r.general if r.general is not None else r.same_L
    payload = dict(command="rescale", bilayer=_design_json(d), model=_model_name(r.model), rho=r.rho, kL=r.kL, hl=r.hl,
                   lam_bound=r.lam_bound, L_min=r.L_min, condition=r.condition,
                   same_L=_solution_json(r.same_L), same_lam=_solution_json(r.same_lam),
                   general=None if r.general is None else _solution_json(r.general),
                   feasible=asked.feasible)
    rows = [["same L (change lambda)", r.same_L.feasible, r.same_L.L, r.same_L.lam],
            ["same lambda (change L)", r.same_lam.feasible, r.same_lam.L, r.same_lam.lam]]
    if r.general is not None:
        rows.append(["asked (--to-L / --to-lam)", r.general.feasible, r.general.L, r.general.lam])
    text = table(["route", "feasible", "L_tri [m]", "lambda_tri"], rows,
                 title=f"bilayer {d.substrate.name} + {d.kirigami.name}: L = {fmt(d.L)} m, lambda = "
                       f"{fmt(d.lam)}, n = {fmt(d.n)}, thinning {_on(d.thinning)} -> H/L = {fmt(r.hl)}, "
                       f"kappa L = {fmt(r.kL)}; rho = {fmt(r.rho)} ({payload['model']} model)")
    notes = []
    if r.lam_bound is not None:
        notes.append(f"same-L bound: lambda_bi < rho/(rho-1) = {fmt(r.lam_bound)}")
    if r.condition is not None and r.same_L.feasible:
        notes.append(f"condition number of lambda_tri in rho: {fmt(r.condition)}")
    for s in (r.same_L, r.general):
        if s is not None and not s.feasible:
            notes.append(f"infeasible: {s.reason}")
    if verify:
        checks = _rescale_verified(d, r, json)
        payload["verify"] = checks
        rows = [[c["design"], c["L"], c["lam"], c["hl_fe"], c["hl_predicted"],
                 None if c["hl_fe"] is None else c["hl_fe"] / checks[0]["hl_fe"]] for c in checks]
        notes.append(table(["FE check", "L [m]", "lambda", "H/L (FE, mid-surface)", "H/L predicted",
                            "FE H/L over the bilayer's"], rows,
                           title="FE check of the rescaling (quick level; the rule: every route keeps "
                                 "the bilayer's H/L)"))
    _emit(json, payload, text + ("\n" + "\n".join(notes) if notes else ""))
    if not asked.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)


def _rescale_verified(d, r, as_json) -> list[dict]:
    """``rescale --verify``: the bilayer and each feasible trilayer route in the FE."""
    from .fe import FESolveError
    from .fe import verify as fe_verify

    cases = [("bilayer", d.L, d.lam, "bilayer")]
    if r.same_L.feasible:
        cases.append(("trilayer, same L", r.same_L.L, r.same_L.lam, "trilayer"))
    # the paper's model always has a same-lambda route; the calibrated law may not (no size
    # lets the trilayer at that lambda reach the bilayer's H/L)
    if r.same_lam.feasible:
        cases.append(("trilayer, same lambda", r.same_lam.L, r.same_lam.lam, "trilayer"))
    checks = []
    for label, L_, lam_, stack in cases:
        design = d.replace(lam=float(lam_), L=float(L_), stack=stack)
        try:
            res = fe_verify(design, lams=[float(lam_)])
        except FESolveError as err:
            raise Fail(f"{label}: {err}", EXIT_FE_FAILED) from None
        x = res.results[0]
        checks.append(dict(design=label, L=float(L_), lam=float(lam_), hl_fe=x.hl_mid,
                           hl_predicted=float(r.hl), lam_c=res.lam_c, trusted=res.trusted,
                           seconds=res.seconds["total"]))
        if not as_json:
            typer.echo(f"FE check {len(checks)}/{len(cases)} ({label}): H/L = {x.hl_mid:.4f} "
                       f"({res.seconds['total']:.1f} s)", err=True)
    return checks


@_command
def design(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
           c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
           c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
           hl: Annotated[Optional[str], typer.Option("--hl", help="Target H/L.")] = None,
           height: Annotated[Optional[str], typer.Option("--height", help="Target height H [m].")] = None,
           lam: LamOpt = None, eps: EpsOpt = None,
           L: Annotated[Optional[str], typer.Option("--L", "-L", help="Size L [m].")] = None,
           n: Annotated[Optional[str], typer.Option(
               "--n", help="Area fraction covered by kirigami, in [0, 1] (default 1; with --verify "
                           "the cross's own).")] = None,
           nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid,
           stack: StackOpt = Stack.trilayer,
           thinning: Annotated[Optional[bool], typer.Option(
               "--thinning/--no-thinning", help="Substrate thickness t_s/lambda^2 in C_s and D "
                                                "(default off; with --verify on, as in the FE).")] = None,
           energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
           verify: Annotated[bool, typer.Option(
               "--verify", help="Iterate the FE check (the cross, quick level unless --level) until "
                                "its H/L is within 1 % of the target; prints each FE solve.")] = False,
           level: Annotated[Optional[str], typer.Option(
               "--level", help="Mesh level of --verify: quick, standard, fine, finest or 1-4.")] = None,
           json: JsonOpt = False):
    """Inverse design: target --hl or --height to lambda (give --L) or to L (give --lam/--eps).

    Exit status 3 when the target is infeasible (the reason is printed); with --verify also
    when the FE does not reach it, and 5 when an FE solve fails.
    """
    from .design import prestretch_for_height, size_for_height
    if (hl is None) == (height is None):
        raise Fail("give one target: --hl (H/L) or --height (H)")
    fixed_strain = lam is not None or eps is not None
    if fixed_strain == (L is not None):
        raise Fail("give --L to solve the pre-stretch, or --lam/--eps to solve the size (one of them)")
    if verify and fixed_strain:
        raise Fail("--verify solves the pre-stretch: give --L (and no --lam/--eps)")
    if level is not None and not verify:
        raise Fail("--level sets the mesh of --verify; add --verify")
    n, thinning = _verify_defaults(n, thinning, verify)
    scope = dict(locals())
    if not fixed_strain:
        scope["lam"] = "1"
    else:
        scope["L"] = "1"
    d = _design(**_design_options(scope))
    target = {"hl": parse_quantity(hl, "dimensionless", "--hl")} if hl is not None else \
        {"height": parse_quantity(height, "length", "--height")}
    if "height" in target:
        _looks_like_metres(height, target["height"], "--height", 1.0, "a height over a metre")
    if verify:
        return _design_verified(d, target, int(level) if level and level.isdigit() else (level or "quick"),
                                json)
    sol = (size_for_height if fixed_strain else prestretch_for_height)(d, **target)
    used = _model_name(sol.model)
    payload = dict(command="design", solve="L" if fixed_strain else "lam", target=target,
                   design=_design_json(d) | ({"L": None} if fixed_strain else {"lam": None, "eps": None}),
                   model=used, **_solution_json(sol), kL=sol.kL)
    what = "size L" if fixed_strain else "pre-stretch lambda"
    if sol.feasible:
        rows = [["lambda", "-", sol.lam], ["eps", "-", sol.eps], ["L", "m", sol.L], ["kappa L", "-", sol.kL]]
        text = table(["quantity", "unit", "value"], rows,
                     title=f"{d.stack} {d.substrate.name} + {d.kirigami.name}, n = {fmt(d.n)}, thinning "
                           f"{_on(d.thinning)}, {d.shape} law, {used} model: "
                           f"{what} for {next(iter(target))} = {fmt(next(iter(target.values())))}")
    else:
        text = f"infeasible: {sol.reason}"
    _emit(json, payload, text)
    if not sol.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)


def _design_verified(d, target, level, as_json):
    """``design --verify``: FE checks until the FE's H/L is the target (kiricalc.fe.inverse)."""
    from .fe import FESolveError
    from .fe.inverse import prestretch_for_fe_height

    hl = target["hl"] if "hl" in target else target["height"] / d.L
    lines = []

    def report(s):
        lines.append(s)
        if not as_json:
            typer.echo(f"FE solve {len(lines)}: lambda = {s['lam']:.5f} -> H/L = {s['hl']:.4f} "
                       f"({s['seconds']:.1f} s)", err=True)

    try:
        v = prestretch_for_fe_height(d, hl=hl, level=level, progress=report)
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(command="design", solve="lam", verify=True, target=target,
                   design=_design_json(d) | {"lam": None, "eps": None}, level=level, **v.as_dict())
    rows = [[i + 1, s["lam"], s["hl"], s["seconds"]] for i, s in enumerate(v.solves)]
    text = table(["FE solve", "lambda", "H/L (FE, mid-surface)", "time [s]"], rows,
                 title=f"FE-verified design: {d.stack} {d.substrate.name} + {d.kirigami.name}, "
                       f"L = {fmt(d.L)} m, n = {fmt(d.n)}, thinning {'on' if d.thinning else 'off'}, "
                       f"target H/L = {fmt(hl)}")
    if v.converged:
        text += (f"\nlambda = {v.lam:.5f} gives FE H/L = {v.hl:.4f} (within 1 % of {fmt(hl)}) after "
                 f"{len(v.solves)} FE solves; the calibrated closed form alone says lambda = "
                 f"{v.lam_closed_form:.5f}")
    else:
        text += f"\nnot reached: {v.reason}"
    if v.lam_c is not None:
        text += f"\nFE buckling threshold lambda_c = {v.lam_c:.5f}: flat below it"
    _emit(as_json, payload, text)
    if not v.converged:
        raise typer.Exit(EXIT_INFEASIBLE)


class SweepFormat(str, Enum):
    text = "text"
    csv = "csv"
    json = "json"


def _lam_range(text: str):
    import numpy as np
    parts = text.split(":")
    if len(parts) != 3:
        raise Fail(f"option --lam-range takes START:STOP:STEP (e.g. 1:2:0.1); got {text!r}")
    a, b, step = (parse_quantity(x, "dimensionless", "--lam-range") for x in parts)
    if not step > 0 or b < a:
        raise Fail(f"option --lam-range needs STEP > 0 and STOP >= START; got {text!r}")
    if a < 1:
        raise Fail(f"option --lam-range must start at a pre-stretch >= 1; got START = {parts[0]} in {text!r}")
    count = int(np.floor((b - a) / step + 1e-9)) + 1
    if count > 100_000:
        raise Fail(f"option --lam-range gives {count} values; at most 100000")
    return np.round(a + step * np.arange(count), 12)


@_command
def sweep(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
          c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
          c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
          lam_range: Annotated[str, typer.Option("--lam-range", help="START:STOP:STEP of lambda.")] = "1:2:0.1",
          L: Annotated[Optional[list[str]], typer.Option("--L", "-L", help="Size(s) L, repeated.")] = None,
          n: Annotated[Optional[list[str]], typer.Option("--n", help="Coverage(s) n, repeated.")] = None,
          nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, stack: StackOpt = Stack.trilayer,
          thinning: ThinOpt = False, energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
          format: Annotated[Optional[SweepFormat], typer.Option("--format", help="text (default), csv or json.")] = None,
          plot: Annotated[Optional[str], typer.Option("--plot", help="Draw H/L against lambda to FILE.png.")] = None,
          json: JsonOpt = False):
    """A table of kappa L, H/L and H over lambda (and optionally several L and n)."""
    import numpy as np
    lams = _lam_range(lam_range)
    sizes = L or ["40mm"]
    covers = n or ["1"]
    rows = []
    for size in sizes:
        for cover in covers:
            base = _design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s,
                           c1_k=c1_k, c2_k=c2_k, t_k=t_k, lam="1", eps=None, L=size, n=cover,
                           nu=nu, shape=shape, stack=stack, thinning=thinning, energy=energy,
                           model=model)
            p = base.with_prestretch(eps=lams - 1.0).predict()
            used = np.broadcast_to(np.asarray(p.model, dtype=object), lams.shape)
            for i, lm in enumerate(lams):
                rows.append(dict(L=base.L, n=base.n, lam=float(lm), kL=float(p.kL[i]),
                                 hl=float(p.hl[i]), H=float(p.H[i]), shape_valid=bool(np.asarray(p.shape_valid)[i]),
                                 model=str(used[i])))
    bad = [r for r in rows if not r["shape_valid"]]
    if bad:
        typer.echo(f"kiricalc: warning: {len(bad)} of {len(rows)} rows have kappa L > 4, where no spherical "
                   f"cap exists (from lambda = {fmt(bad[0]['lam'])} at L = {fmt(bad[0]['L'])} m): their H/L "
                   "is the cap law's, not a shape's (shape_valid false)", err=True)
    if plot:
        _plot_sweep(plot, rows, f"{stack.value} {substrate} + {kirigami}, {shape.value} law")
    fmt_ = _output_format(json, format, SweepFormat.text, SweepFormat.json)
    if fmt_ is SweepFormat.json:
        typer.echo(dumps(dict(command="sweep", stack=stack.value, shape=shape.value, rows=rows)))
    elif fmt_ is SweepFormat.csv:
        cols = list(rows[0])
        typer.echo(",".join(cols))
        for r in rows:
            typer.echo(",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c]) for c in cols))
    else:
        typer.echo(table(["L [m]", "n", "lambda", "kappa L", "H/L", "H [m]", "model"],
                         [[r["L"], r["n"], r["lam"], r["kL"], r["hl"], r["H"], r["model"]] for r in rows],
                         title=f"{stack.value} {substrate} + {kirigami}, thinning {_on(thinning)}, "
                               f"{shape.value} law"))


def _matplotlib():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise Fail("plots need matplotlib: pip install 'kiricalc[plot]'") from None
    return plt


def _plot_sweep(path: str, rows: list[dict], title: str):
    import os

    if not os.path.splitext(path)[1]:
        raise Fail(f"option --plot: {path!r} has no file extension; give one (e.g. {path}.png) so the "
                   "format is not guessed")
    plt = _matplotlib()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    groups = {}
    for r in rows:
        groups.setdefault((r["L"], r["n"]), []).append(r)
    for (size, cover), rs in groups.items():
        ax.plot([r["lam"] for r in rs], [r["hl"] for r in rs], marker="o", ms=3,
                label=f"L = {size * 1e3:g} mm, n = {cover:.3g}")
    ax.set_xlabel("pre-stretch λ")
    ax.set_ylabel("H/L")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    try:
        _write_output(path, lambda f: fig.savefig(f, dpi=120, format=os.path.splitext(path)[1][1:]), "--plot")
    except ValueError as err:        # a format matplotlib does not write
        raise Fail(f"option --plot: {err}") from None
    finally:
        plt.close(fig)
    typer.echo(f"kiricalc: plot written to {path}", err=True)


class BatchFormat(str, Enum):
    csv = "csv"
    json = "json"


@_command
def batch(file: Annotated[str, typer.Argument(help="CSV file: one design per row (- reads standard input).")],
          output: Annotated[Optional[str], typer.Option("--output", "-o", help="Write results here (default stdout).")] = None,
          format: Annotated[Optional[BatchFormat], typer.Option("--format", help="csv (default) or json.")] = None,
          model: ModelOpt = None, json: JsonOpt = False):
    """Evaluate every design of a CSV file; results appended as columns.

    Columns are named like the options (substrate, kirigami, c1_s, ..., t_k, lam or eps, L, n,
    nu, shape, stack, thinning, energy, model); cells may carry units; --model is the model of
    rows with no model cell. Bad rows are reported on
    stderr by row and column (exit status 4); the good rows are still written.
    """
    import csv as csv_mod
    import io
    import itertools


    from .batch import RESULT_COLUMNS, evaluate, read_csv
    try:
        header, rows = read_csv(file)
    except OSError as err:
        raise Fail(f"argument FILE: cannot read {file!r}: {err.strerror}") from None
    result = evaluate(header, rows, model="auto" if model is None else model.value)
    fmt_ = _output_format(json, format, BatchFormat.csv, BatchFormat.json)
    good = result.good
    res = result.results
    if fmt_ is BatchFormat.json:
        import json as json_mod

        from .output import to_jsonable

        def chunks():
            # streamed a row at a time: 10^5 rows as one dict of lists would hold them all twice
            yield '{\n  "command": "batch",\n  "rows": [\n'
            values = {c: res[c].tolist() for c in RESULT_COLUMNS}
            for i, row in enumerate(rows):
                rec = dict(zip(header, row))
                rec.update({c: ((bool(values[c][i]) if c == "shape_valid" else values[c][i])
                                if good[i] else None) for c in RESULT_COLUMNS})
                yield ("    " if i == 0 else ",\n    ") + json_mod.dumps(to_jsonable(rec), allow_nan=False)
            bad = [dict(row=b.row, column=b.column, error=b.message) for b in result.bad]
            yield f'\n  ],\n  "good": {int(good.sum())},\n  "bad": {json_mod.dumps(bad)}\n}}\n'

        pieces = chunks()
    else:
        buf = io.StringIO()
        writer = csv_mod.writer(buf, lineterminator="\n")
        writer.writerow(list(header) + list(RESULT_COLUMNS) + ["error"])
        # repr is the shortest round-trip text; map over tolist() is the fastest way to it
        cols = [list(map(repr, res[c].tolist())) for c in RESULT_COLUMNS[:-1]]
        cols.append(["True" if v else "False" for v in (res["shape_valid"] == 1).tolist()])
        errors = [""] * len(rows)
        for b in result.bad:
            errors[b.row - 1] = f"{b.column}: {b.message}"
            for c in cols:
                c[b.row - 1] = ""
        width = len(header)
        pad = [[""] * (width - len(r)) if len(r) < width else [] for r in rows] \
            if any(len(r) < width for r in rows) else itertools.repeat([])
        writer.writerows(row + p_ + list(vals) for row, p_, vals in
                         zip(rows, pad, zip(*cols, errors)))
        pieces = [buf.getvalue().rstrip("\n") + "\n"]
    if output:
        _write_output(output, lambda f: [f.write(c.encode()) for c in pieces], "--output")
    else:
        for c in pieces:
            sys.stdout.write(c)
        sys.stdout.flush()
    for b in result.bad:
        typer.echo(f"kiricalc: row {b.row}, column {b.column}: {b.message}", err=True)
    if output:
        typer.echo(f"{int(good.sum())} rows computed, {len(result.bad)} bad -> {output}", err=True)
    if result.bad:
        raise typer.Exit(EXIT_BAD_ROWS)


@_command
def derive(name: Annotated[Optional[str], typer.Argument(help="Formula name; omit to list them.")] = None,
           json: JsonOpt = False):
    """The symbolic derivation (sympy) and LaTeX of a formula of the model."""
    from . import symbolic
    if name is None:
        items = [(n_, symbolic.derive(n_).label) for n_ in symbolic.NAMES]
        return _emit(json, dict(command="derive", names=[dict(name=a, label=b) for a, b in items]),
                     table(["name", "paper label"], [list(x) for x in items]))
    dv = symbolic.derive(name)
    payload = dict(command="derive", name=dv.name, label=dv.label, latex=dv.latex,
                   steps=[dict(text=t, latex=x) for t, x in dv.steps_latex()])
    lines = [f"{dv.name} ({dv.label})"] + [f"  {t}:\n    {x}" for t, x in dv.steps_latex()]
    lines.append(f"result:\n    {dv.latex}")
    _emit(json, payload, "\n".join(lines))


@_command
def materials(json: JsonOpt = False):
    """The material presets (the paper's table) with their constants."""
    from .materials import mr_modulus, presets
    table_ = presets()
    for m in table_.values():
        m["E"] = mr_modulus(m["C1"], m["C2"])
    rows = [[name, m["role"], m["C1"], m["C2"], m["thickness"], m["E"], m["description"]]
            for name, m in table_.items()]
    _emit(json, dict(command="materials", presets=table_),
          table(["name", "role", "C1 [Pa]", "C2 [Pa]", "t [m]", "E [Pa]", "description"], rows))


@_command
def paper(plots: Annotated[Optional[str], typer.Option(
              "--plots", help="Directory for the figures (needs matplotlib).")] = "kiricalc-paper",
          no_plots: Annotated[bool, typer.Option("--no-plots", help="Tables only.")] = False,
          json: JsonOpt = False):
    """The paper's analyses on its own materials: stiffness ratios, H/L against lambda, rescaling."""
    from . import paper as analyses
    stiff = analyses.stiffness_table()
    heights = analyses.height_sweep()
    heights_n1 = analyses.height_sweep(n=1.0)
    res = analyses.rescale_examples()
    figures = []
    if not no_plots and plots:
        figures = _paper_plots(plots, stiff, heights, heights_n1)
    if json:
        return typer.echo(dumps(dict(command="paper", stiffness=stiff, heights=heights,
                                     heights_full_cover=heights_n1, rescale=res, figures=figures)))
    out = []
    out.append(table(["kirigami", "n", "lambda", "t_s [m]", "D_bi [N m]", "D_tri [N m]", "D_tri/D_bi", "rho"],
                     [[r["kirigami"], r["n"], r["lam"], r["t_s"], r["D_bi"], r["D_tri"], r["ratio"], r["rho"]]
                      for r in stiff],
                     title="1. Stiffness ratio against coverage n and substrate thinning t_s/lambda^2 "
                           "(lambda = 1: the paper's unthinned formulas)"))
    lams = sorted({r["lam"] for r in heights})
    for label, data in (("cross coverage n = %.3f" % heights[0]["n"], heights), ("full cover n = 1", heights_n1)):
        grid = [[lm] + [next(r["hl"] for r in data if r["L"] == s and r["lam"] == lm)
                        for s in (0.04, 0.06, 0.08)] for lm in lams]
        out.append(table(["lambda", "H/L L=40mm", "H/L L=60mm", "H/L L=80mm"], grid,
                         title=f"2. Trilayer kg cross, pyramid law, {label} (analytic Fig. 3C-E)"))
    out.append(table(["kirigami", "lambda_bi", "H/L", "rho", "bound rho/(rho-1)", "same L: lambda_tri",
                      "same lambda: L_tri [m]"],
                     [[r["kirigami"], r["lam_bi"], r["hl"], r["rho"], r["lam_bound"],
                       r["lam_tri"] if r["same_L_feasible"] else "infeasible", r["L_tri"]] for r in res],
                     title=f"3. Bilayer -> trilayer rescaling at L_bi = 40 mm, n = {res[0]['n']:.3f} (Fig. 4's design step)"))
    for r in res:
        if not r["same_L_feasible"]:
            out.append(f"   {r['kirigami']} at lambda_bi = {r['lam_bi']}: {r['reason']}")
    if figures:
        out.append("figures: " + ", ".join(figures))
    elif not no_plots:
        out.append("(no figures: install matplotlib, e.g. pip install 'kiricalc[plot]')")
    typer.echo("\n\n".join(out))


def _paper_plots(directory: str, stiff, heights, heights_n1) -> list[str]:
    import os
    try:
        plt = _matplotlib()
    except Fail:
        return []
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise Fail(f"option --plots: {directory!r} is a file, not a directory")
    try:
        os.makedirs(directory, exist_ok=True)
    except OSError as err:
        raise Fail(f"option --plots: cannot create {directory!r}: {err.strerror}") from None
    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, data, label in ((axes[0], heights, f"n = {heights[0]['n']:.3f} (cross)"), (axes[1], heights_n1, "n = 1")):
        for size in (0.04, 0.06, 0.08):
            rs = [r for r in data if r["L"] == size]
            ax.plot([r["lam"] for r in rs], [r["hl"] for r in rs], marker="o", ms=3, label=f"L = {size * 1e3:g} mm")
        ax.set_xlabel("pre-stretch λ")
        ax.set_title(f"trilayer kg cross, {label}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("H/L (pyramid law)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    paths.append(os.path.join(directory, "height_vs_lambda.png"))
    _write_output(paths[-1], lambda f: fig.savefig(f, dpi=120, format="png"), "--plots")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for name in ("kg", "kw"):
        for nn in sorted({r["n"] for r in stiff}):
            rs = [r for r in stiff if r["kirigami"] == name and r["n"] == nn]
            ax.plot([r["lam"] for r in rs], [r["ratio"] for r in rs], marker="o", ms=3, label=f"{name}, n = {nn:.3g}")
    ax.set_xlabel("λ (substrate thinned to t_s/λ²)")
    ax.set_ylabel("D_tri / D_bi")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    paths.append(os.path.join(directory, "stiffness_ratio.png"))
    _write_output(paths[-1], lambda f: fig.savefig(f, dpi=120, format="png"), "--plots")
    plt.close(fig)
    return paths


class Level(str, Enum):
    quick = "quick"
    standard = "standard"
    fine = "fine"
    finest = "finest"


class PatternName(str, Enum):
    cross = "cross"
    full = "full"


class Volumetric(str, Enum):
    point = "point"
    mean = "mean"


class ElementName(str, Enum):
    hex = "hex"
    tet = "tet"


class SolverName(str, Enum):
    auto = "auto"
    pardiso = "pardiso"
    superlu = "superlu"


FeThinOpt = Annotated[bool, typer.Option("--thinning/--no-thinning",
                                         help="Substrate of natural thickness t_s, thinned by the stretch "
                                              "(the paper's FE).")]
LevelOpt = Annotated[Level, typer.Option(help="Mesh level (docs/accuracy.md).")]
PatternOpt = Annotated[PatternName, typer.Option(help="cross (the paper's) or full cover.")]
PoissonOpt = Annotated[Optional[str], typer.Option("--poisson", help="Small-strain Poisson ratio of the layers.")]
D1Opt = Annotated[Optional[str], typer.Option("--D1", help="Abaqus compressibility D1 [1/Pa] (K = 2/D1).")]
SolverOpt = Annotated[Optional[SolverName], typer.Option(
    "--solver", help="Sparse factorisation: pardiso (MKL, x86-64), superlu, or auto (pardiso where "
                     "it installs); default $KIRICALC_SOLVER or auto.")]


def _fe_options(*, poisson, d1, substrate_layers, solver) -> dict:
    """Scene options shared by the FE commands, from their CLI values."""
    options = {}
    if poisson is not None:
        options["poisson"] = parse_quantity(poisson, "dimensionless", "--poisson")
    if d1 is not None:
        options["D1"] = parse_quantity(d1, "dimensionless", "--D1")
    if substrate_layers is not None:
        options["substrate_sublayers"] = substrate_layers
    if solver is not None:
        options["solver"] = solver.value
    return options


def _solve_with_progress(fe_verify, design, lams, options):
    """Run the FE check with a progress bar on a terminal's stderr (nothing when piped)."""
    from .fe import FESolveError

    def run(progress):
        try:
            return fe_verify(design, lams=lams, progress=progress, **options)
        except FESolveError as err:
            raise Fail(str(err), EXIT_FE_FAILED) from None

    if not sys.stderr.isatty():
        # a log, a pipe, CI: one line a converged continuation step
        import time

        t0, count = time.perf_counter(), [0]

        def line(lam_now):
            count[0] += 1
            typer.echo(f"kiricalc: verify: step {count[0]}: lambda = {lam_now:.5f} of {lams[-1]:g} "
                       f"({time.perf_counter() - t0:.1f} s)", err=True)

        return run(line)
    steps = 1000
    with typer.progressbar(length=steps, label="solving", file=sys.stderr) as bar:
        done = [0]

        def progress(lam_now):
            target = min(steps, int(steps * (lam_now - 1.0) / max(lams[-1] - 1.0, 1e-12)))
            if target > done[0]:
                bar.update(target - done[0])
                done[0] = target

        result = run(progress)
        bar.update(steps - done[0])
    return result


@_command
def verify(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
           c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
           c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
           lam: Annotated[Optional[list[str]], typer.Option("--lam", help="Pre-stretch(es) to report, repeated.")] = None,
           lam_range: Annotated[Optional[str], typer.Option("--lam-range", help="START:STOP:STEP instead of --lam.")] = None,
           L: LOpt = "40mm", n: Annotated[Optional[str], typer.Option(
               "--n", help="Coverage for the closed form (default: the pattern's own).")] = None,
           nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, stack: StackOpt = Stack.trilayer,
           thinning: FeThinOpt = True, level: LevelOpt = Level.quick, pattern: PatternOpt = PatternName.cross,
           poisson: PoissonOpt = None, d1: D1Opt = None,
           element: Annotated[ElementName, typer.Option(
               help="Quadratic hexahedra (27 nodes) or tetrahedra (10 nodes; cheaper per cell, "
                    "docs/fe.md).")] = ElementName.hex,
           volumetric: Annotated[Volumetric, typer.Option(
               help="Bulk term at every quadrature point, or at each element's mean dilatation "
                    "(tetrahedra only, for comparison, docs/fe.md).")] = Volumetric.point,
           substrate_layers: Annotated[Optional[int], typer.Option(
               "--substrate-layers",
               help="Element layers through the substrate instead of the level's (the quick "
                    "level has 1; 2 resolves the crease at the arm's edge; docs/accuracy.md).")] = None,
           contact: Annotated[bool, typer.Option(
               "--contact/--no-contact",
               help="Keep the bare substrate's surface from folding through itself and the kirigami's "
                    "edge (a penalty, docs/fe.md); --no-contact for comparison only.")] = True,
           solver: SolverOpt = None,
           vtu: Annotated[Optional[str], typer.Option("--vtu", help="Write the last state to FILE.vtu.")] = None,
           json: JsonOpt = False):
    """FE spot-check (scikit-fem): the buckled shape of a design beside the closed form.

    H/L is reported at the substrate mid-surface (default) and over all nodes (the paper's).
    Exit status 5 when a solve does not converge (the last converged lambda is reported).
    """
    import numpy as np
    if lam and lam_range:
        raise Fail("give --lam values or --lam-range, not both")
    lams = _lam_range(lam_range) if lam_range else \
        np.array([parse_quantity(x, "dimensionless", "--lam") for x in (lam or ["1.6"])])
    lams = sorted(set(float(x) for x in lams))
    from .fe import verify as fe_verify
    from .fe.geometry import cross, full_cover
    area = (cross(1.0) if pattern is PatternName.cross else full_cover(1.0)).area_fraction
    d = _design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s, c1_k=c1_k,
                c2_k=c2_k, t_k=t_k, lam=str(lams[-1]), eps=None, L=L,
                n=n if n is not None else repr(area), nu=nu, shape=shape, stack=stack,
                thinning=thinning, energy=Energy.linear)
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    if not contact:
        from .fe import Scene
        options["effects"] = Scene.from_design(d).effects - {"contact"}
    result = _solve_with_progress(fe_verify, d, lams, dict(level=level.value, pattern=pattern.value,
                                                           element=element.value, volumetric=volumetric.value,
                                                           vtu=vtu, **options))
    import warnings

    from .calibration import in_range

    at_fe = d.replace(model="calibrated").with_prestretch(lam=np.array([r.lam for r in result.results]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # said below, in the footer, when outside its range
        calibrated = np.atleast_1d(at_fe.predict().hl)
    inside = bool(np.all(in_range(at_fe)[0]))
    payload = dict(command="verify", **result.as_dict(), hl_calibrated=calibrated.tolist())
    rows = [[r.lam, r.hl_mid, r.hl_nodes, r.hl_closed_form, r.ratio, float(c), r.buckled, r.energy_full]
            for r, c in zip(result.results, calibrated)]
    text = table(["lambda", "H/L mid-surface", "H/L all nodes", "H/L paper", "FE/paper", "H/L calibrated",
                  "buckled", "strain energy [J]"], rows,
                 title=f"FE check: {d.stack} {d.substrate.name} + {d.kirigami.name}, {pattern.value} "
                       f"L = {fmt(d.L)} m, level {result.level} ({result.dofs} dofs, "
                       f"{result.model} model, {result.scene.element}), "
                       f"{sum(s.iterations for s in result.path)} Newton iterations, "
                       f"{result.seconds['total']:.1f} s")
    thinned = "thinning" in result.scene.effects
    t_sub = float(d.substrate.thickness) / (lams[-1] ** 2 if thinned else 1.0)
    stack_t = t_sub + (2 if d.stack == "trilayer" else 1) * float(d.kirigami.thickness)
    copies = {"eighth": 8, "quarter": 4, "full": 1}.get(result.model, 1)
    text += (f"\nclosed forms with n = {fmt(d.n)}: the paper's (thinning {_on(d.thinning)}) is "
             f"14-98 % above the FE where the sheet buckles, and has no threshold; the calibrated law "
             f"(docs/calibration.md, held-out rms error 8 %) is "
             + ("inside its fitted range" if inside else "outside its fitted range here: an extrapolation"))
    text += (f"\nH/L mid-surface: max z - min z of the substrate mid-surface over L; all nodes includes "
             f"the stack's thickness (a flat sheet reads {stack_t / float(d.L):.3f} there); the FE's substrate "
             f"is {'thinned to t_s/lambda^2' if thinned else 'not thinned'}; strain energy: the whole cross "
             f"({copies} times the simulated {result.model})")
    text += "\n" + _threshold_line(result.branch, result.lam_c, result.threshold)
    if vtu:
        text += f"\nwrote {vtu}"
    overlapping = [r for r in result.results if r.surface_overlap]
    if overlapping:
        typer.echo("kiricalc: warning: at lambda = " + ", ".join(fmt(r.lam) for r in overlapping)
                   + " the bare substrate's surface folds through itself or the kirigami's edge"
                   + ("" if "contact" in result.scene.effects else " (the model has no contact: drop --no-contact)")
                   + ": those H/L are not trusted", err=True)
    _emit(json, payload, text)


def _threshold_line(branch, lam_c, th) -> str:
    if branch == "imperfection":
        return "no buckling threshold: the stack is not symmetric, it bends at once (imperfection path)"
    if branch == "static":
        return "no pre-stretch: no threshold"
    if lam_c is None:
        return f"buckling threshold: none up to lambda = {fmt(th.lam_max)} (the sheet stays flat)"
    return f"buckling threshold lambda_c = {lam_c:.5f}: flat below it (bifurcation path)"


@_command
def threshold(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
              c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
              c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
              L: LOpt = "40mm", stack: StackOpt = Stack.trilayer,
              thinning: FeThinOpt = True, level: LevelOpt = Level.quick, pattern: PatternOpt = PatternName.cross,
              poisson: PoissonOpt = None, d1: D1Opt = None,
              element: Annotated[ElementName, typer.Option(help="Quadratic hexahedra or tetrahedra.")] = ElementName.hex,
              substrate_layers: Annotated[Optional[int], typer.Option(
                  "--substrate-layers", help="Element layers through the substrate instead of the level's.")] = None,
              lam_max: Annotated[str, typer.Option("--lam-max", help="Follow the flat branch up to this lambda.")] = "3",
              solver: SolverOpt = None,
              vtu: Annotated[Optional[str], typer.Option(
                  "--vtu", help="Write the flat state at lambda_c and the critical mode to FILE.vtu.")] = None,
              json: JsonOpt = False):
    """FE buckling threshold: the pre-stretch lambda_c below which the sheet stays flat.

    A trilayer's flat state is an equilibrium at every lambda; it buckles where the smallest
    eigenvalue of the tangent on that flat branch crosses zero. A bilayer has no threshold
    (it bends at once): said so, exit 0. Exit status 5 when a flat state does not converge.
    """
    from .fe import FESolveError
    from .fe import threshold as fe_threshold
    from .fe.geometry import cross, full_cover
    area = (cross(1.0) if pattern is PatternName.cross else full_cover(1.0)).area_fraction
    top = parse_quantity(lam_max, "dimensionless", "--lam-max")
    d = _design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s, c1_k=c1_k,
                c2_k=c2_k, t_k=t_k, lam="1.0", eps=None, L=L, n=repr(area), nu="0.5",
                shape=Shape.pyramid, stack=stack, thinning=thinning, energy=Energy.linear)
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    if not top > 1:
        raise ValueError(f"argument 'lam_max' must be > 1; got {top!r}")
    try:
        result = fe_threshold(d, level=level.value, lam_max=top, pattern=pattern.value,
                              element=element.value, vtu=vtu, **options)
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(command="threshold", **result.as_dict())
    title = (f"FE threshold: {d.stack} {d.substrate.name} + {d.kirigami.name}, {pattern.value} "
             f"L = {fmt(d.L)} m, level {result.scene.level} ({result.dofs} dofs, {result.solver}), "
             f"{result.factorizations} factorisations, {result.seconds['total']:.1f} s")
    if not result.symmetric:
        text = (f"FE threshold: {d.stack} {d.substrate.name} + {d.kirigami.name}, L = {fmt(d.L)} m\n"
                f"no buckling threshold: a {d.stack} is not symmetric about the substrate's "
                f"mid-plane, so it bends at once as the pre-stretch is released")
    else:
        rows = [[q.lam, q.eigenvalue, q.negative] for q in result.points]
        text = table(["lambda", "smallest eigenvalue [N/m]", "negative eigenvalues"], rows, title=title)
        text += "\n" + _threshold_line("bifurcation", result.lam_c, result.threshold)
    if vtu:
        text += f"\nwrote {vtu}"
    _emit(json, payload, text)


@_command
def campaign(file: Annotated[str, typer.Argument(help="Campaign TOML file: a [grid] of designs (docs/cli.md).")],
             out: Annotated[str, typer.Option("--out", "-o", help="Write one CSV row per design here.")],
             workers: Annotated[int, typer.Option(
                 "--workers", help="Worker processes of the local Dask cluster (one thread each).")] = 2,
             scheduler: Annotated[Optional[str], typer.Option(
                 "--scheduler", help="Use the Dask scheduler at tcp://HOST:PORT instead of a local "
                                     "cluster (its workers must see the cache directory).")] = None,
             cache: Annotated[Optional[str], typer.Option(
                 "--cache", help="Cache directory, one file a solved point (default "
                                 "$KIRICALC_CACHE or .kiricalc-cache).")] = None,
             retry_failed: Annotated[bool, typer.Option(
                 "--retry-failed", help="Solve again the points the cache holds as failed.")] = False,
             json: JsonOpt = False):
    """FE campaign: the FE check over every design of a grid, in parallel on Dask, cached.

    Each point's result is cached under a content hash of its scene and kiricalc's version, so
    a repeated or interrupted campaign resumes and a repeated point is a lookup. A point that
    fails is written with its error. Exit status 5 when some point failed (the CSV holds all).
    """
    import os

    from .campaign import load_campaign, run_campaign, write_csv

    if workers < 1:
        raise Fail(f"option --workers must be at least 1; got {workers}")
    try:
        plan = load_campaign(file)
    except ValueError as err:
        raise Fail(str(err)) from None     # its own wording: the file's keys, not options
    cache_dir = cache or os.environ.get("KIRICALC_CACHE") or ".kiricalc-cache"
    total = len(plan.points)
    tty = sys.stderr.isatty()

    def line(done, total_, row):
        what = "failed: " + row["error"] if row.get("error") else \
            f"H/L {row['hl_mid']:.4f}" + (" (cached)" if row.get("cached") else "")
        typer.echo(f"{done}/{total_} {row['stack']} {row['kirigami']} L = {fmt(row['L'])} m "
                   f"lambda = {fmt(row['lam'])}: {what}", err=True)

    options = dict(cache_dir=cache_dir, workers=workers, scheduler=scheduler, retry_failed=retry_failed)
    try:
        if tty:
            from rich.console import Console
            from rich.progress import Progress

            with Progress(transient=True, console=Console(stderr=True)) as bar:
                task = bar.add_task("campaign", total=total)
                rows, solved = run_campaign(plan, **options,
                                            progress=lambda done, t, row: bar.update(task, completed=done))
        else:
            rows, solved = run_campaign(plan, **options, progress=line)
    except ConnectionError as err:
        raise Fail(f"option --scheduler: {err}") from None
    except KeyboardInterrupt:
        typer.echo(f"kiricalc: interrupted: the points solved so far are in {cache_dir}; run the "
                   "same command again to resume (nothing was written to --out)", err=True)
        raise typer.Exit(130) from None
    try:
        write_csv(rows, out)
    except OSError as err:
        raise Fail(f"option --out: cannot write {out!r}: {err.strerror}") from None
    failed = [r for r in rows if r.get("error")]
    payload = dict(command="campaign", file=file, out=out, cache=cache_dir, points=total,
                   solved=solved, cached=total - solved, failed=len(failed), rows=rows)
    text = table(["points", "solved", "from the cache", "failed", "written to"],
                 [[total, solved, total - solved, len(failed), out]], title=f"FE campaign {file}")
    _emit(json, payload, text)
    for r in failed:
        typer.echo(f"kiricalc: point {r['key']} ({r['stack']} {r['kirigami']} L = {fmt(r['L'])} m "
                   f"lambda = {fmt(r['lam'])}): {r['error']}", err=True)
    if failed:
        raise typer.Exit(EXIT_FE_FAILED)


@_command
def calibrate(results: Annotated[Optional[str], typer.Argument(
                  help="A campaign's CSV (kiricalc campaign --out); omit to show the calibration in use.")] = None,
              out: Annotated[Optional[str], typer.Option(
                  "--out", help="Write the refitted calibration (JSON) here; use it with "
                                "KIRICALC_CALIBRATION=FILE.")] = None,
              folds: Annotated[int, typer.Option("--folds", help="Groups of designs for the held-out error.")] = 8,
              json: JsonOpt = False):
    """Fit the calibrated height law to an FE campaign: constants, held-out error, range.

    Without RESULTS: the calibration in use (the shipped one, or KIRICALC_CALIBRATION's).
    """
    from . import calibration as cal

    if results is None:
        if out is not None:
            raise Fail("--out writes a refit: give the campaign's RESULTS file")
        doc = cal.calibration()
    else:
        if folds < 2:
            raise Fail(f"option --folds must be at least 2; got {folds}")
        doc = cal.calibrate(cal.read_rows(results), source=results, folds=folds)
        if out is not None:
            import json as json_mod

            _write_output(out, lambda f: f.write(json_mod.dumps(doc, indent=1).encode()), "--out")
    c, cv, fitted = doc["constants"], doc["cross_validation"], doc["fit"]
    rows = [[k, v] for k, v in c.items()]
    rows += [["fit: designs (rows)", fitted["points"]], ["fit: worst |H/L error|", fitted["max_rel_error"]],
             ["held out: worst |H/L error|", cv["max_rel_error"]], ["held out: rms H/L error", cv["rms_rel_error"]],
             ["held out: worst |lambda_c error|", cv["threshold_max_abs_error"]]]
    rows += [[f"range: {k}", f"{fmt(lo)} - {fmt(hi)}"] for k, (lo, hi) in doc["range"].items()]
    prov = doc["provenance"]
    text = table(["quantity", "value"], rows,
                 title=f"calibrated height law ({prov['source']}: {prov['rows']} FE rows, level "
                       f"{', '.join(prov['fe_level'])}, kiricalc {prov['package_version']}, {prov['date']})")
    text += f"\n{doc['law']}"
    if out is not None:
        text += f"\nwritten to {out}"
    _emit(json, dict(command="calibrate", out=out) | doc, text)


def main():
    """Entry point: usage errors as one line on stderr (status 2), never a traceback."""
    try:
        from typer._click.exceptions import ClickException
    except ImportError:  # typer releases that use the external click
        from click.exceptions import ClickException
    if len(sys.argv) == 1:
        # no command: the help, as a successful answer (not a usage error)
        sys.argv.append("--help")
    try:
        code = app(standalone_mode=False)  # returns the status of a typer.Exit
    except ClickException as err:
        typer.echo(f"kiricalc: error: {err.format_message()}", err=True)
        sys.exit(err.exit_code)
    except typer.Exit as err:
        sys.exit(err.exit_code)
    except KeyboardInterrupt:
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
