"""The commands of bistability: ``snap`` (the snap-through curve) and ``landscape`` (the flat
and buckled states' energies over λ)."""

from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import fmt, table
from ._app import EXIT_FE_FAILED, Fail
from .fe import (
    ContactOpt,
    D1Opt,
    FeThinOpt,
    Level,
    LevelOpt,
    PoissonOpt,
    SolverOpt,
    _fe_options,
)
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
    PatternFileOpt,
    PatternName,
    PatternOpt,
    PatternParamOpt,
    Shape,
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
    lam_values,
    pre_stretches,
)
from .scene import scene_command
from .weight import weight_options

#: the pre-stretches of landscape and modes
LamRangeOpt = Annotated[
    str, typer.Option("--lam-range", help="START:STOP:STEP of the pre-stretches (e.g. 1.2:2:0.2).")
]


def _landscape(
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
    lam_range: LamRangeOpt = "1.2:2:0.2",
    poisson: PoissonOpt = None,
    d1: D1Opt = None,
    solver: SolverOpt = None,
    plot: Annotated[
        Optional[str],
        typer.Option("--plot", help="Draw the energies against lambda to FILE (matplotlib)."),
    ] = None,
    json: JsonOpt = False,
    scene_record: dict | None = None,
):
    """The energy landscape over lambda: the flat and the buckled states' strain energies.

    A trilayer's flat state is an equilibrium at every lambda: a minimum below the buckling
    threshold lambda_c, a saddle above it, where the buckled states (the positive one and its
    mirror image) lie lower. A bilayer has no flat equilibrium: its buckled states only. Exit
    status 5 when a solve does not converge.
    """
    from ..fe import FESolveError
    from ..fe.landscape import landscape

    lams = lam_values(lam_range)
    d = build_design(
        **design_options(
            dict(locals(), lam=str(lams[-1]), eps=None, n=None, nu="0.5", shape=Shape.pyramid,
                 energy=Energy.linear)
        )
    )  # fmt: skip
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=None, solver=solver)
    try:
        land = landscape(
            d, lams, level=level.value, **fe_pattern(pattern, pattern_file, pattern_param),
            **options,
        )  # fmt: skip
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    result = land.result
    payload = dict(command="landscape", **land.as_dict(), scene=scene_record)
    rows = [
        [p.lam, p.flat_energy, p.flat_negative_pivots, p.buckled_energy, p.hl_mid, p.saving]
        for p in land.points
    ]
    text = table(
        ["lambda", "flat energy [J]", "flat: negative eigenvalues", "buckled energy [J]",
         "H/L buckled", "buckling saves [J]"],
        rows,
        title=f"energy landscape: {d.stack} {d.substrate.name} + {d.kirigami.name}, "
        f"{pattern.value} L = {fmt(d.L)} m, level {result.level} ({result.dofs} dofs)",
    )  # fmt: skip
    if land.lam_c is not None:
        text += (
            f"\nthe flat and buckled states part at lambda_c = {land.lam_c:.5f}: below it the "
            "flat state is the minimum, above it a saddle (one negative eigenvalue) and the "
            "buckled states (positive and its mirror image, equal energies) lie lower"
        )
    elif not result.scene.symmetric:
        text += "\na bilayer has no flat equilibrium: it bends at once"
    if plot:
        _plot(land, plot, d)
        text += f"\nwrote {plot}"
    emit(json, payload, text)


def _plot(land, path: str, d):
    try:
        from ..plots import landscape_figure, pyplot
    except ImportError:
        raise Fail("--plot needs matplotlib: pip install 'kiricalc[plot]'") from None
    fig = landscape_figure(land.as_dict(), f"{d.stack} {d.substrate.name} + {d.kirigami.name}")
    fig.savefig(path, dpi=90)
    pyplot().close(fig)


class Actuation(str, Enum):
    apex = "apex"
    arms = "arms"


def _snap(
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
    lam: Annotated[str, typer.Option("--lam", help="Pre-stretch of the sheet.")] = "1.6",
    stack: StackOpt = Stack.trilayer,
    thinning: FeThinOpt = True,
    level: LevelOpt = Level.quick,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    actuation: Annotated[
        Actuation,
        typer.Option(
            "--actuation",
            help="apex: the arms' ends pushed relative to the centre; arms: points half-way "
            "along the arms (the paper's four points).",
        ),
    ] = Actuation.apex,
    steps: Annotated[
        int, typer.Option("--steps", help="Equal steps of the displacement from state to state.")
    ] = 40,
    contact: ContactOpt = True,
    symmetry: SymmetryOpt = None,
    poisson: PoissonOpt = None,
    d1: D1Opt = None,
    solver: SolverOpt = None,
    csv: Annotated[
        Optional[str], typer.Option("--csv", help="Write the curve to FILE (CSV).")
    ] = None,
    plot: Annotated[
        Optional[str],
        typer.Option("--plot", help="Draw force and energy against the displacement to FILE."),
    ] = None,
    vtu: Annotated[
        Optional[str],
        typer.Option(
            "--vtu",
            help="Write each state of the path to FILE_NNN.vtu and their series to FILE.pvd "
            "(ParaView).",
        ),
    ] = None,
    json: JsonOpt = False,
    scene_record: dict | None = None,
):
    """Snap-through: the positive state pushed into the negative one (displacement control).

    The curve of force against the actuated point's displacement relative to the centre, with
    the peak force, the displacement at snap, the energy barrier and the unstable equilibrium
    between the states. The path keeps the simulated part's mirror planes. Exit status 5 when a
    step does not converge.
    """
    from ..fe import FESolveError
    from ..fe.snap import snap

    if isinstance(lam, list):  # a scene file's [design] lam: the last of its values
        lam = lam[-1]
    d = build_design(
        **design_options(
            dict(locals(), eps=None, n=None, nu="0.5", shape=Shape.pyramid, energy=Energy.linear)
        )
    )
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=None, solver=solver)
    options |= weight_options(d, pattern, contact=contact, gravity=False, g=None, mount_radius=None,
                              symmetry=symmetry)  # fmt: skip
    try:
        r = snap(d, actuation=actuation.value, steps=steps, level=level.value,
                 **fe_pattern(pattern, pattern_file, pattern_param), **options)  # fmt: skip
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(command="snap", **r.as_dict(), scene=scene_record)
    text = (
        f"snap-through: {d.stack} {d.substrate.name} + {d.kirigami.name}, {pattern.value} "
        f"L = {fmt(d.L)} m, lambda = {fmt(r.lam)}, {actuation.value} actuation "
        f"({len(r.displacement)} states, {r.seconds:.1f} s)\n"
        f"peak force {fmt(r.peak_force)} N at displacement {fmt(r.snap_displacement)} m "
        f"(from {fmt(r.displacement[0])} m); energy barrier {fmt(r.barrier)} J"
    )
    if r.unstable is not None:
        text += (f"\nunstable equilibrium at displacement {fmt(r.unstable['displacement'])} m, "
                 f"energy {fmt(r.unstable['energy'])} J")  # fmt: skip
    if d.stack == "trilayer":
        from ..barrier import barrier_estimate, peak_force_estimate
        from ..threshold import threshold_estimate

        cf = d.replace(model="calibrated", lam=r.lam)
        # beside the FE's: the estimates at the FE's threshold (where the path found one) and
        # at the closed form's, which is all a design without the FE has
        closed = float(threshold_estimate(cf))
        thresholds = [("closed_form_threshold", "the closed form's", closed)]
        if r.result.lam_c is not None:
            thresholds.insert(0, ("closed_form", "the FE's", float(r.result.lam_c)))
        for key, which, lam_c in thresholds:
            e = dict(lam_c=lam_c, barrier=float(barrier_estimate(cf, lam_c=lam_c)),
                     peak_force=float(peak_force_estimate(cf, lam_c=lam_c)))  # fmt: skip
            payload[key] = e
            text += (f"\nclosed form (kiricalc.barrier) at {which} threshold lambda_c = "
                     f"{fmt(lam_c)}: barrier {fmt(e['barrier'])} J, peak force "
                     f"{fmt(e['peak_force'])} N")  # fmt: skip
        payload.setdefault("closed_form", payload["closed_form_threshold"])
    for jump in r.jumps:
        x, y, z = (fmt(c * 1e3) for c in jump["at"])
        text += (f"\njump at displacement {fmt(jump['displacement'])} m: a local snap releases "
                 f"{fmt(jump['released'])} J, moving most at ({x}, {y}, {z}) mm")  # fmt: skip
    text += (f"\nwork along the curve against the energy change: within "
             f"{100 * r.work_error:.3f} % of the barrier"
             + (", the jumps' released energy counted" if r.jumps else ""))  # fmt: skip
    for event in r.events:
        where = f"displacement {fmt(event['displacement'])} m"
        if event["kind"] == "limit point":
            text += (f"\nlimit point of the push at {where} (force {fmt(event['force'])} N): the "
                     "displacement turns back there, and the sheet snaps under it")  # fmt: skip
        elif event["kind"] == "bifurcation":
            text += (
                f"\nbifurcation at {where}: the negative eigenvalues under the actuator go "
                f"from {event['negative_pivots'][0]} to {event['negative_pivots'][1]}"
            )
    if r.controlled_stable is False:
        bad = sum(1 for p in r.negative_pivots if p)
        text += (f"\n{bad} of {len(r.negative_pivots)} states are not stable under the actuator "
                 "(between the events above): a real pusher leaves them")  # fmt: skip
    elif r.controlled_stable:
        text += "\nevery state of the curve is stable with the actuator holding it"
    for end in r.states:
        stable = {True: "stable", False: "NOT stable", None: "stability unknown"}[end["stable"]]
        text += (
            f"\n{end['state']} state (actuator released): H/L {fmt(end['hl_mid'])} at the "
            f"mid-surface, strain energy {fmt(end['energy'])} J, {stable}"
        )
    text += _symmetry_line(r)
    if csv:
        with open(csv, "w") as f:
            f.write("displacement_m,force_N,energy_J,hl_mid\n")
            for row in zip(r.displacement, r.force, r.energy, r.hl_mid):
                f.write(",".join(repr(float(v)) for v in row) + "\n")
        text += f"\nwrote {csv}"
    if vtu:
        files = r.write_vtu(vtu)
        text += f"\nwrote {len(files) - 1} states and their series {files[-1]}"
    if plot:
        try:
            from ..plots import pyplot, snap_figure
        except ImportError:
            raise Fail("--plot needs matplotlib: pip install 'kiricalc[plot]'") from None
        fig = snap_figure(r.as_dict(), f"{d.stack} {d.substrate.name} + {d.kirigami.name}")
        fig.savefig(plot, dpi=90)
        pyplot().close(fig)
        text += f"\nwrote {plot}"
    emit(json, payload, text)


def _symmetry_line(r) -> str:
    """What the snap's simulated part admits, and what a path breaking a mirror plane found."""
    b = r.symmetry_breaking
    if b is not None:
        verdict = "lower than" if b["lower"] else "not lower than"
        return (f"\na path that breaks a mirror plane leaves the symmetric one at a bifurcation at "
                f"displacement {fmt(b['bifurcation_at'])} m: barrier {fmt(b['barrier'])} J, "
                f"{verdict} the symmetric path's {fmt(r.barrier)} J (a freer path can only be "
                f"lower or equal), peak force {fmt(b['peak_force'])} N")  # fmt: skip
    if r.symmetry == "eighth":
        return (
            "\nthe eighth keeps the cross's mirror planes: a snap through a mode that breaks "
            "them is not admitted (--symmetry quarter, half or full admit them)"
        )
    if r.symmetry == "sector":
        return (
            "\nthe sector keeps the pattern's mirror lines: a snap through a mode that "
            "breaks them is not admitted (--symmetry full admits them)"
        )
    return (f"\nno path that breaks a mirror plane branches off the symmetric one in the "
            f"{r.symmetry} model: that is the path it takes")  # fmt: skip


snap_command = scene_command(_snap, "snap")
landscape = scene_command(_landscape, "landscape")


class SymmetryModel(str, Enum):
    eighth = "eighth"
    quarter = "quarter"


def _modes(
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
    thinning: FeThinOpt = True,
    level: LevelOpt = Level.quick,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    lam: LamsOpt = None,
    lam_range: LamsRangeOpt = None,
    seeds: Annotated[
        int,
        typer.Option("--seeds", help="How many of the flat state's unstable modes seed a search."),
    ] = 2,
    seed_at: Annotated[
        Optional[str],
        typer.Option(
            "--seed-at",
            help="Pre-stretches to seed at, comma-separated (default: half-way between where "
            "the flap goes slack and the highest lambda).",
        ),
    ] = None,
    symmetry_model: Annotated[
        SymmetryModel,
        typer.Option(
            "--symmetry-model",
            help="The simulated part: eighth (keeps the cross's mirror planes) or quarter "
            "(admits modes that break its diagonal one).",
        ),
    ] = SymmetryModel.eighth,
    poisson: PoissonOpt = None,
    d1: D1Opt = None,
    solver: SolverOpt = None,
    csv: Annotated[
        Optional[str], typer.Option("--csv", help="Write the states to FILE (CSV).")
    ] = None,
    json: JsonOpt = False,
    scene_record: dict | None = None,
):
    """The buckling modes of a trilayer: every stable state the seeds reach, each positive and
    negative, and the lambda where each mode beyond the first appears.

    Mode 1 is the state the path from the flat sheet finds. The seeds are the flat state's
    unstable modes, each solved by a damped Newton, at a lambda where the flap between two
    arms is slack (or --seed-at); a landing unlike every known state is a new mode, followed
    by arclength down in lambda until it ends (where it appears), and up. Each negative
    state is its positive one mirrored. Exit status 5 when the path finds no buckled state.
    """
    from ..fe import FESolveError
    from ..fe.modes import modes

    lams = pre_stretches(lam, lam_range, "1.2:2:0.2")
    d = build_design(
        **design_options(
            dict(locals(), lam=str(lams[-1]), stack=Stack.trilayer, eps=None, n=None, nu="0.5",
                 shape=Shape.pyramid, energy=Energy.linear)
        )
    )  # fmt: skip
    options = _fe_options(poisson=poisson, d1=d1, substrate_layers=None, solver=solver)
    at = None
    if seed_at is not None:
        from ..units import parse_quantity

        try:
            at = [parse_quantity(x, "dimensionless", "--seed-at") for x in seed_at.split(",")]
        except ValueError as err:
            raise Fail(str(err)) from None
    try:
        m = modes(d, lams, level=level.value, seeds=seeds, seed_at=at,
                  symmetry_model=symmetry_model.value,
                  **fe_pattern(pattern, pattern_file, pattern_param), **options)  # fmt: skip
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(command="modes", **m.as_dict(), scene=scene_record)
    rows = [
        [p.lam, s.mode, s.name, s.hl_mid, p.slack_hl, s.energy, s.stable, p.apart.get(s.mode)]
        for p in m.points
        for s in p.states
    ]
    text = table(
        ["lambda", "mode", "state", "H/L", "flap slack H/L", "energy [J]", "stable",
         "apart from mode 1 [m]"],
        rows,
        title=f"buckling modes: {d.stack} {d.substrate.name} + {d.kirigami.name}, "
        f"{pattern.value} L = {fmt(d.L)} m, {symmetry_model.value} ({m.dofs} unknowns, "
        f"{m.seconds:.0f} s)",
    )  # fmt: skip
    if m.points:
        last = m.points[-1]
        text += (f"\n{m.count} mode(s); {sum(bool(x.stable) for x in last.states)} stable "
                 f"states at lambda = {last.lam:g}")  # fmt: skip
    for mode, onset in sorted(m.onsets.items()):
        if onset is None:
            text += f"\nmode {mode} stands down to the threshold lambda_c"
        else:
            text += (f"\nmode {mode} appears at lambda = {onset.lam:.5f} +- {onset.tol:.0e} "
                     f"(followed down, it ends there at a {onset.kind})")  # fmt: skip
    if m.slack_onset is not None:
        text += (f"\nclosed form (kiricalc.flap): the flap's edge between two arms goes slack, "
                 f"so a second mode can exist, where mode 1's H/L exceeds 1/2 sqrt(s^2 - "
                 f"lambda^-2): from lambda = {m.slack_onset:.4f} on this path")  # fmt: skip
    last = m.points[-1] if m.points else None
    for mode, at in last.differs_at.items() if last else ():
        x, y, z = (fmt(c * 1e3) for c in at)
        text += (f"\nat lambda = {last.lam:g} mode {mode} differs most from mode 1 at "
                 f"({x}, {y}, {z}) mm, by {fmt(last.apart[mode])} m")  # fmt: skip
    for s in m.seeds:
        where = "no stable state" if s.mode is None else f"mode {s.mode} ({s.name})"
        text += (f"\nseed {s.index} at lambda = {s.lam:g} (eigenvalue {fmt(s.eigenvalue)}): "
                 f"{where}; {s.note}")  # fmt: skip
    if m.agree is not None:
        text += "\nthe seeds that reached a mode agree" if m.agree else (
            "\nthe seeds that reached one mode disagree")  # fmt: skip
    for lam, why in m.failed:
        text += f"\nmode 1 not solved at lambda = {lam:g}: {why}"
    if csv:
        with open(csv, "w") as f:
            f.write("lam,mode,state,hl_mid,hl_nodes,energy_J,stable,negative_pivots\n")
            for p in m.points:
                for s in p.states:
                    f.write(f"{p.lam!r},{s.mode},{s.name},{s.hl_mid!r},{s.hl_nodes!r},"
                            f"{s.energy!r},{s.stable},{s.negative_pivots}\n")  # fmt: skip
        text += f"\nwrote {csv}"
    emit(json, payload, text)


modes_command = scene_command(_modes, "modes")
