"""The FE commands: verify (the FE spot-check) and threshold (the buckling threshold)."""

from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import fmt, table
from ..units import parse_quantity
from ._app import EXIT_FE_FAILED, Fail
from .options import (
    C1kOpt,
    C1sOpt,
    C2kOpt,
    C2sOpt,
    Energy,
    JsonOpt,
    KirigamiOpt,
    LamsOpt,
    LamsRangeOpt,
    LOpt,
    MaterialsOpt,
    NuOpt,
    PatternFileOpt,
    PatternName,
    PatternOpt,
    PatternParamOpt,
    Shape,
    ShapeOpt,
    Stack,
    StackOpt,
    SubstrateOpt,
    SymmetryOpt,
    TkOpt,
    TsOpt,
    build_design,
    design_options,
    emit,
    fe_pattern,
    on,
    pre_stretches,
)
from .progress import solve_with_progress
from .scene import scene_command
from .weight import weight_line, weight_options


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
ContactOpt = Annotated[
    bool,
    typer.Option(
        "--contact/--no-contact",
        help="Keep the bare substrate's surface from folding through itself and the kirigami's "
        "edge (a penalty, docs/fe.md); --no-contact for comparison only.",
    ),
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


class StatesChoice(str, Enum):
    positive = "positive"
    both = "both"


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
    lam: LamsOpt = None,
    lam_range: LamsRangeOpt = None,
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
    pattern_param: PatternParamOpt = None,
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
    contact: ContactOpt = True,
    symmetry: SymmetryOpt = None,
    solver: SolverOpt = None,
    gravity: Annotated[
        bool,
        typer.Option(
            "--gravity/--no-gravity",
            help="Weigh the sheet (the materials' density x g, downward), carried by a mount "
            "under its centre: the two states then differ (docs/bistability.md).",
        ),
    ] = False,
    g: Annotated[
        Optional[str],
        typer.Option(
            "--g",
            help="With --gravity: g [m/s^2] (default 9.80665; negative: the sheet upside down).",
        ),
    ] = None,
    mount_radius: Annotated[
        Optional[str],
        typer.Option(
            "--mount-radius",
            help="With --gravity: radius of the mount under the centre (default L/24).",
        ),
    ] = None,
    states: Annotated[
        StatesChoice,
        typer.Option(
            "--states",
            help="positive: the state the path finds; both: also the other state (a trilayer's "
            "mirror image, a bilayer's solved for, or shown not to exist; docs/fe.md).",
        ),
    ] = StatesChoice.positive,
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

    lams = pre_stretches(lam, lam_range, "1.6")
    from ..fe import verify as fe_verify

    d = build_design(
        **design_options(dict(locals(), lam=str(lams[-1]), eps=None, energy=Energy.linear))
    )
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    options |= weight_options(d, pattern, contact=contact, gravity=gravity, g=g,
                               mount_radius=mount_radius, symmetry=symmetry)  # fmt: skip
    result = solve_with_progress(
        fe_verify,
        d,
        lams,
        dict(
            level=level.value,
            **fe_pattern(pattern, pattern_file, pattern_param),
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
    copies = result.copies
    text += (
        f"\nclosed forms with n = {fmt(d.n)}: the paper's (thinning {on(d.thinning)}) is "
        f"14-98 % above the FE where the sheet buckles, and has no threshold; the calibrated law "
        f"(docs/calibration.md, held-out rms error {_held_out_percent()}) is "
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
        f"{pattern.value} ({copies} times the simulated {result.model})"
    )
    if not result.overlap_checked:
        text += (
            f"\nfolds not checked everywhere: some of the {pattern.value}'s kirigami edges over "
            "bare substrate have no room for the contact surface and the fold check; where the "
            "bare substrate folds there, it may pass through the kirigami unseen"
        )
    text += "\n" + _threshold_line(result.branch, result.lam_c, result.threshold, result.fallback)
    text += weight_line(result)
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
    if states is StatesChoice.both:
        text += _both_states(result, payload)
    payload["scene"] = scene_record
    emit(json, payload, text)


def _both_states(result, payload) -> str:
    """Both states of every reported λ: into ``payload`` (``states``, ``bistable``), as text."""
    from ..fe.states import states_of

    found = [states_of(result, r.lam) for r in result.results]
    payload["states"] = [dict(lam=f.lam, **s.as_dict()) for f in found for s in f.states]
    payload["bistable"] = [dict(lam=f.lam, bistable=f.bistable, note=f.note) for f in found]
    weighed = result.weight_options() is not None
    rows = [
        [f.lam, s.name, s.hl_mid, s.energy] + ([s.potential] if weighed else []) + [s.stable, s.how]
        for f in found
        for s in f.states
    ]
    text = "\n" + table(
        ["lambda", "state", "H/L mid-surface", "strain energy [J]"]
        + (["strain + weight [J]"] if weighed else [])
        + ["stable", "found as"],
        rows,
        title="both states",
    )
    for f in found:
        text += (
            f"\nlambda = {fmt(f.lam)}: "
            + ("bistable" if f.bistable else "not bistable" if f.bistable is False else "undecided")
            + f" ({f.note})"
        )
    return text


def _threshold_line(branch, lam_c, th, fallback=None) -> str:
    if fallback == "imperfection path":
        # a trilayer whose buckled branch failed, solved again along the imperfection path
        found = (
            f"buckling threshold lambda_c = {lam_c:.5f}: flat below it"
            if lam_c is not None
            else "buckling threshold not found"
        )
        return f"{found} (the buckled branch failed past it: the state is the imperfection path's)"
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
    pattern_param: PatternParamOpt = None,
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
    symmetry: SymmetryOpt = None,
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
        **design_options(
            dict(locals(), lam="1.0", eps=None, n=None, nu="0.5", shape=Shape.pyramid,
                 energy=Energy.linear)
        )
    )  # fmt: skip
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=substrate_layers, solver=solver)
    options |= weight_options(d, pattern, contact=True, gravity=False, g=None, mount_radius=None,
                              symmetry=symmetry)  # fmt: skip
    if not top > 1:
        raise Fail(f"option --lam-max must be > 1; got {lam_max}")
    try:
        result = fe_threshold(
            d,
            level=level.value,
            lam_max=top,
            **fe_pattern(pattern, pattern_file, pattern_param),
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
        rows = [[q.lam, q.eigenvalue, "-" if q.negative is None else str(q.negative)]
                for q in result.points]  # fmt: skip
        text = table(
            ["lambda", "eigenvalue nearest 0 [N/m]", "negative eigenvalues"], rows, title=title
        )
        if any(q.negative is None for q in result.points):
            text += (
                "\nnegative eigenvalues -: not read at that state (no factorisation of its own, "
                "or an eigenvalue too near 0 for the inertia to tell its sign)"
            )
        text += "\n" + _threshold_line("bifurcation", result.lam_c, result.threshold)
    if vtu:
        text += f"\nwrote {vtu}"
    payload["scene"] = scene_record
    emit(json, payload, text)


verify = scene_command(_verify, "verify")
threshold = scene_command(_threshold, "threshold")


def _held_out_percent() -> str:
    """The calibration's held-out rms error of H/L, as the file in use states it."""
    from ..calibration import calibration

    rms = calibration().get("cross_validation", {}).get("rms_rel_error")
    return "unknown" if rms is None else f"{100 * rms:.1f} %"
