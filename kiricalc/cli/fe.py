"""The FE commands: verify (the FE spot-check) and threshold (the buckling threshold)."""

import sys
from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import fmt, table
from ..units import parse_quantity
from ._app import EXIT_FE_FAILED, Fail, command
from .options import (
    C1kOpt,
    C1sOpt,
    C2kOpt,
    C2sOpt,
    Energy,
    JsonOpt,
    KirigamiOpt,
    LOpt,
    MaterialsOpt,
    NuOpt,
    PatternFileOpt,
    PatternName,
    PatternOpt,
    Shape,
    ShapeOpt,
    Stack,
    StackOpt,
    SubstrateOpt,
    TkOpt,
    TsOpt,
    build_design,
    emit,
    fe_pattern,
    lam_values,
    on,
)


class Level(str, Enum):
    quick = "quick"
    standard = "standard"
    fine = "fine"
    finest = "finest"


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


FeThinOpt = Annotated[
    bool,
    typer.Option(
        "--thinning/--no-thinning",
        help="Substrate of natural thickness t_s, thinned by the stretch (the paper's FE).",
    ),
]
LevelOpt = Annotated[Level, typer.Option(help="Mesh level (docs/accuracy.md).")]
PoissonOpt = Annotated[
    Optional[str], typer.Option("--poisson", help="Small-strain Poisson ratio of the layers.")
]
D1Opt = Annotated[
    Optional[str], typer.Option("--D1", help="Abaqus compressibility D1 [1/Pa] (K = 2/D1).")
]
SolverOpt = Annotated[
    Optional[SolverName],
    typer.Option(
        "--solver",
        help="Sparse factorisation: pardiso (MKL, x86-64), superlu, or auto (pardiso where "
        "it installs); default $KIRICALC_SOLVER or auto.",
    ),
]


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


def _estimate_line(estimate) -> str:
    if estimate is None:
        return "no estimate yet: the first check of this kind on this machine"
    return f"estimate {estimate:.0f} s (the median of the last such checks on this machine)"


def _solve_with_progress(fe_verify, design, lams, options):
    """Run the FE check, saying up front what it is expected to take: on a terminal a progress
    bar that moves with the pre-stretch reached, elsewhere (a log, a pipe, CI) one line a
    converged continuation step."""
    import time

    from ..fe import FESolveError, Scene, timings

    scene = Scene.from_design(
        design, lams=tuple(lams), **{k: v for k, v in options.items() if k != "vtu"}
    )
    expected = timings.estimate(scene)
    top = lams[-1]

    def run(progress):
        try:
            result = fe_verify(design, lams=lams, progress=progress, **options)
        except FESolveError as err:
            raise Fail(str(err), EXIT_FE_FAILED) from None
        timings.record(result.scene, result.seconds["total"])
        return result

    t0 = time.perf_counter()
    if not sys.stderr.isatty():
        typer.echo(f"kiricalc: verify: {_estimate_line(expected)}", err=True)
        count = [0]

        def line(lam_now):
            count[0] += 1
            typer.echo(
                f"kiricalc: verify: step {count[0]}: lambda = {lam_now:.5f} of {top:g} "
                f"({time.perf_counter() - t0:.1f} s)",
                err=True,
            )

        return run(line)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    steps = 1000
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("lambda {task.fields[lam]:.4f} of " + f"{top:g}"),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        bar.console.print(f"kiricalc: verify: {_estimate_line(expected)}")
        task = bar.add_task("solving", total=steps, lam=1.0)

        def progress(lam_now):
            done = min(steps, int(steps * (lam_now - 1.0) / max(top - 1.0, 1e-12)))
            bar.update(task, completed=done, lam=lam_now)

        return run(progress)


def _verify(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    lam: Annotated[
        Optional[list[str]], typer.Option("--lam", help="Pre-stretch(es) to report, repeated.")
    ] = None,
    lam_range: Annotated[
        Optional[str], typer.Option("--lam-range", help="START:STOP:STEP instead of --lam.")
    ] = None,
    L: LOpt = None,
    n: Annotated[
        Optional[str],
        typer.Option("--n", help="Coverage for the closed form (default: the pattern's own)."),
    ] = None,
    nu: NuOpt = "0.5",
    shape: ShapeOpt = Shape.pyramid,
    stack: StackOpt = Stack.trilayer,
    thinning: FeThinOpt = True,
    level: LevelOpt = Level.quick,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    poisson: PoissonOpt = None,
    d1: D1Opt = None,
    element: Annotated[
        ElementName,
        typer.Option(
            help="Quadratic hexahedra (27 nodes) or tetrahedra (10 nodes; cheaper per cell, "
            "docs/fe.md)."
        ),
    ] = ElementName.hex,
    volumetric: Annotated[
        Volumetric,
        typer.Option(
            help="Bulk term at every quadrature point, or at each element's mean dilatation "
            "(tetrahedra only, for comparison, docs/fe.md)."
        ),
    ] = Volumetric.point,
    substrate_layers: Annotated[
        Optional[int],
        typer.Option(
            "--substrate-layers",
            help="Element layers through the substrate instead of the level's (the quick "
            "level has 1; 2 resolves the crease at the arm's edge; docs/accuracy.md).",
        ),
    ] = None,
    contact: Annotated[
        bool,
        typer.Option(
            "--contact/--no-contact",
            help="Keep the bare substrate's surface from folding through itself and the kirigami's "
            "edge (a penalty, docs/fe.md); --no-contact for comparison only.",
        ),
    ] = True,
    solver: SolverOpt = None,
    vtu: Annotated[
        Optional[str], typer.Option("--vtu", help="Write the last state to FILE.vtu.")
    ] = None,
    json: JsonOpt = False,
    scene_record: dict | None = None,
):
    """FE spot-check (scikit-fem): the buckled shape of a design beside the closed form.

    H/L is reported at the substrate mid-surface (default) and over all nodes (the paper's).
    Exit status 5 when a solve does not converge (the last converged lambda is reported).
    """
    import numpy as np

    if lam and lam_range:
        raise Fail("give --lam values or --lam-range, not both")
    lams = (
        lam_values(lam_range)
        if lam_range
        else np.array([parse_quantity(x, "dimensionless", "--lam") for x in (lam or ["1.6"])])
    )
    lams = sorted(set(float(x) for x in lams))
    from ..fe import verify as fe_verify

    d = build_design(
        substrate=substrate,
        kirigami=kirigami,
        c1_s=c1_s,
        c2_s=c2_s,
        t_s=t_s,
        c1_k=c1_k,
        c2_k=c2_k,
        t_k=t_k,
        lam=str(lams[-1]),
        eps=None,
        L=L,
        n=n,
        nu=nu,
        shape=shape,
        stack=stack,
        thinning=thinning,
        energy=Energy.linear,
        pattern=pattern,
        pattern_file=pattern_file,
        materials=materials,
    )
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    if not contact:
        from ..fe import Scene

        options["effects"] = Scene.from_design(d).effects - {"contact"}
    result = _solve_with_progress(
        fe_verify,
        d,
        lams,
        dict(
            level=level.value,
            pattern=fe_pattern(pattern),
            element=element.value,
            volumetric=volumetric.value,
            vtu=vtu,
            **options,
        ),
    )
    import warnings

    from ..calibration import in_range

    at_fe = d.replace(model="calibrated").with_prestretch(
        lam=np.array([r.lam for r in result.results])
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # said below, in the footer, when outside its range
        calibrated = np.atleast_1d(at_fe.predict().hl)
    inside = bool(np.all(in_range(at_fe)[0]))
    payload = dict(command="verify", **result.as_dict(), hl_calibrated=calibrated.tolist())
    rows = [
        [r.lam, r.hl_mid, r.hl_nodes, r.hl_closed_form, r.ratio, float(c), r.buckled, r.energy_full]
        for r, c in zip(result.results, calibrated)
    ]
    text = table(
        [
            "lambda",
            "H/L mid-surface",
            "H/L all nodes",
            "H/L paper",
            "FE/paper",
            "H/L calibrated",
            "buckled",
            "strain energy [J]",
        ],
        rows,
        title=f"FE check: {d.stack} {d.substrate.name} + {d.kirigami.name}, {pattern.value} "
        f"L = {fmt(d.L)} m, level {result.level} ({result.dofs} dofs, "
        f"{result.model} model, {result.scene.element}), "
        f"{sum(s.iterations for s in result.path)} Newton iterations, "
        f"{result.seconds['total']:.1f} s",
    )
    thinned = "thinning" in result.scene.effects
    t_sub = float(d.substrate.thickness) / (lams[-1] ** 2 if thinned else 1.0)
    stack_t = t_sub + (2 if d.stack == "trilayer" else 1) * float(d.kirigami.thickness)
    copies = {"eighth": 8, "quarter": 4, "full": 1}.get(result.model, 1)
    text += (
        f"\nclosed forms with n = {fmt(d.n)}: the paper's (thinning {on(d.thinning)}) is "
        f"14-98 % above the FE where the sheet buckles, and has no threshold; the calibrated law "
        f"(docs/calibration.md, held-out rms error 8 %) is "
        + (
            "inside its fitted range"
            if inside
            else "outside its fitted range here: an extrapolation"
        )
    )
    text += (
        f"\nH/L mid-surface: max z - min z of the substrate mid-surface over L; all nodes includes "
        f"the stack's thickness (a flat sheet reads {stack_t / float(d.L):.3f} there); the FE's "
        "substrate "
        f"is {'thinned to t_s/lambda^2' if thinned else 'not thinned'}; strain energy: the whole "
        "cross "
        f"({copies} times the simulated {result.model})"
    )
    text += "\n" + _threshold_line(result.branch, result.lam_c, result.threshold)
    if vtu:
        text += f"\nwrote {vtu}"
    overlapping = [r for r in result.results if r.surface_overlap]
    if overlapping:
        typer.echo(
            "kiricalc: warning: at lambda = "
            + ", ".join(fmt(r.lam) for r in overlapping)
            + " the bare substrate's surface folds through itself or the kirigami's edge"
            + (
                ""
                if "contact" in result.scene.effects
                else " (the model has no contact: drop --no-contact)"
            )
            + ": those H/L are not trusted",
            err=True,
        )
    payload["scene"] = scene_record
    emit(json, payload, text)


def _threshold_line(branch, lam_c, th) -> str:
    if branch == "imperfection":
        return (
            "no buckling threshold: the stack is not symmetric, "
            "it bends at once (imperfection path)"
        )
    if branch == "static":
        return "no pre-stretch: no threshold"
    if lam_c is None:
        return f"buckling threshold: none up to lambda = {fmt(th.lam_max)} (the sheet stays flat)"
    return f"buckling threshold lambda_c = {lam_c:.5f}: flat below it (bifurcation path)"


def _threshold(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    L: LOpt = None,
    stack: StackOpt = Stack.trilayer,
    thinning: FeThinOpt = True,
    level: LevelOpt = Level.quick,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    poisson: PoissonOpt = None,
    d1: D1Opt = None,
    element: Annotated[
        ElementName, typer.Option(help="Quadratic hexahedra or tetrahedra.")
    ] = ElementName.hex,
    substrate_layers: Annotated[
        Optional[int],
        typer.Option(
            "--substrate-layers",
            help="Element layers through the substrate instead of the level's.",
        ),
    ] = None,
    lam_max: Annotated[
        str, typer.Option("--lam-max", help="Follow the flat branch up to this lambda.")
    ] = "3",
    solver: SolverOpt = None,
    vtu: Annotated[
        Optional[str],
        typer.Option(
            "--vtu", help="Write the flat state at lambda_c and the critical mode to FILE.vtu."
        ),
    ] = None,
    json: JsonOpt = False,
    scene_record: dict | None = None,
):
    """FE buckling threshold: the pre-stretch lambda_c below which the sheet stays flat.

    A trilayer's flat state is an equilibrium at every lambda; it buckles where the smallest
    eigenvalue of the tangent on that flat branch crosses zero. A bilayer has no threshold
    (it bends at once): said so, exit 0. Exit status 5 when a flat state does not converge.
    """
    from ..fe import FESolveError
    from ..fe import threshold as fe_threshold

    top = parse_quantity(lam_max, "dimensionless", "--lam-max")
    d = build_design(
        substrate=substrate,
        kirigami=kirigami,
        c1_s=c1_s,
        c2_s=c2_s,
        t_s=t_s,
        c1_k=c1_k,
        c2_k=c2_k,
        t_k=t_k,
        lam="1.0",
        eps=None,
        L=L,
        n=None,
        nu="0.5",
        shape=Shape.pyramid,
        stack=stack,
        thinning=thinning,
        energy=Energy.linear,
        pattern=pattern,
        pattern_file=pattern_file,
        materials=materials,
    )
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    if not top > 1:
        raise Fail(f"option --lam-max must be > 1; got {lam_max}")
    try:
        result = fe_threshold(
            d,
            level=level.value,
            lam_max=top,
            pattern=fe_pattern(pattern),
            element=element.value,
            vtu=vtu,
            **options,
        )
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(command="threshold", **result.as_dict())
    title = (
        f"FE threshold: {d.stack} {d.substrate.name} + {d.kirigami.name}, {pattern.value} "
        f"L = {fmt(d.L)} m, level {result.scene.level} ({result.dofs} dofs, {result.solver}), "
        f"{result.factorizations} factorisations, {result.seconds['total']:.1f} s"
    )
    if not result.symmetric:
        text = (
            f"FE threshold: {d.stack} {d.substrate.name} + {d.kirigami.name}, L = {fmt(d.L)} m\n"
            f"no buckling threshold: a {d.stack} is not symmetric about the substrate's "
            f"mid-plane, so it bends at once as the pre-stretch is released"
        )
    else:
        rows = [[q.lam, q.eigenvalue, q.negative] for q in result.points]
        text = table(
            ["lambda", "smallest eigenvalue [N/m]", "negative eigenvalues"], rows, title=title
        )
        text += "\n" + _threshold_line("bifurcation", result.lam_c, result.threshold)
    if vtu:
        text += f"\nwrote {vtu}"
    payload["scene"] = scene_record
    emit(json, payload, text)


#: (table, key) of a scene file -> the command's parameter it sets ([design]'s keys are the
#: options' own names: kiricalc.fe.scenefile.SCENE_KEYS, not imported here, which would load
#: the FE package on every call of the CLI)
DESIGN_KEYS = ("substrate", "kirigami", "materials", "c1_s", "c2_s", "t_s", "c1_k", "c2_k", "t_k",
               "lam", "lam_range", "L", "n", "nu", "shape", "stack", "thinning")  # fmt: skip
SCENE_PARAMS = {("design", key): key for key in DESIGN_KEYS} | {
    ("pattern", "name"): "pattern",
    ("pattern", "file"): "pattern_file",
    ("mesh", "level"): "level",
    ("mesh", "element"): "element",
    ("mesh", "volumetric"): "volumetric",
    ("mesh", "substrate_layers"): "substrate_layers",
    ("effects", "contact"): "contact",
    ("solver", "solver"): "solver",
    ("solver", "poisson"): "poisson",
    ("solver", "D1"): "d1",
    ("solver", "lam_max"): "lam_max",
    ("outputs", "vtu"): "vtu",
}

SceneArg = Annotated[
    Optional[str],
    typer.Argument(
        help="A scene file (TOML: [design], [pattern], [mesh], [effects], [solver], [outputs]; "
        "or a result's JSON); options given on the command line override it."
    ),
]


def _as_param(hint, raw, where: str):
    """A scene file's value as the command's parameter holds it (an enum member for a choice)."""
    import enum
    import typing

    base = typing.get_args(hint)[0] if typing.get_origin(hint) is typing.Annotated else hint
    args = [a for a in typing.get_args(base) if a is not type(None)]
    base = args[0] if typing.get_origin(base) is typing.Union and args else base
    if isinstance(base, type) and issubclass(base, enum.Enum):
        try:
            return base(raw)
        except ValueError:
            raise Fail(f"{where} must be one of {[m.value for m in base]}; got {raw!r}") from None
    return raw


def _scene_values(impl, ctx, path: str, values: dict) -> dict:
    """``values`` with what the scene file at ``path`` sets, where the command line did not."""
    import typing

    from ..fe.scenefile import read_scene_file

    try:
        doc = read_scene_file(path)
    except OSError as err:
        raise Fail(f"argument SCENE: cannot read {path!r}: {err.strerror}") from None
    hints = typing.get_type_hints(impl, include_extras=True)
    for group, keys in doc.items():
        for key, raw in keys.items():
            name = SCENE_PARAMS[(group, key)]
            # a key this command does not take (verify's lam in threshold) is left out
            if name in values and ctx.get_parameter_source(name).name == "DEFAULT":
                values[name] = _as_param(hints[name], raw, f"scene file {path!r}: [{group}] {key}")
    return values


def _scene_record(values: dict) -> dict:
    """The scene a run used, as a scene file's tables (what ``kiricalc verify FILE`` reads)."""
    import enum

    out: dict = {}
    for (group, key), name in SCENE_PARAMS.items():
        value = values.get(name)
        if value is None:
            continue
        out.setdefault(group, {})[key] = value.value if isinstance(value, enum.Enum) else value
    return out


def _scene_command(impl, name: str):
    """Register ``impl`` as the command ``name`` that also takes a scene file: its values fill
    the options not given on the command line, and the JSON records the scene that ran."""
    import inspect

    def run(ctx: typer.Context, scene: SceneArg = None, **values):
        if scene is not None:
            values = _scene_values(impl, ctx, scene, values)
        return impl(**values, scene_record=_scene_record(values))

    own = [p for p in inspect.signature(impl).parameters.values() if p.name != "scene_record"]
    head = [
        inspect.Parameter("ctx", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=typer.Context),
        inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None,
                          annotation=SceneArg),
    ]  # fmt: skip
    run.__signature__ = inspect.Signature(head + own)
    run.__annotations__ = {p.name: p.annotation for p in head + own}
    run.__name__, run.__doc__ = name, impl.__doc__
    return command(run)


verify = _scene_command(_verify, "verify")
threshold = _scene_command(_threshold, "threshold")
