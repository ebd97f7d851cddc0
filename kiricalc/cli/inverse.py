"""The inverse commands: rescale (a bilayer design to a trilayer) and design (a target to lambda
or L)."""

from typing import Annotated, Optional

import typer

from ..output import fmt, table
from ..units import parse_quantity
from ._app import EXIT_INFEASIBLE, EXIT_OUTSIDE_VALIDITY, Fail, command
from .calibrated import answered_by
from .options import (
    C1kOpt,
    C1sOpt,
    C2kOpt,
    C2sOpt,
    Energy,
    EnergyOpt,
    EpsOpt,
    JsonOpt,
    KirigamiOpt,
    LamOpt,
    LOpt,
    MaterialsOpt,
    ModelOpt,
    NOpt,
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
    ThinOpt,
    TkOpt,
    TsOpt,
    build_design,
    checked,
    describe,
    design_json,
    design_options,
    emit,
    looks_like_metres,
    model_name,
    outside_validity,
)


def _solution_json(s, reason_outside="") -> dict:
    return dict(
        feasible=s.feasible,
        reason=s.reason,
        L=s.L,
        lam=s.lam,
        eps=s.eps,
        valid=bool(s.feasible) and not reason_outside,
        validity=reason_outside or None,
    )


def _route_validity(d, sol) -> str:
    """Why a route's answer is outside the model's validity ("" inside; an infeasible route has
    no answer to judge)."""
    from ..validity import validity

    return validity(d, lam=sol.lam) if sol is not None and sol.feasible else ""


@command
def rescale(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    lam: LamOpt = None,
    eps: EpsOpt = None,
    L: LOpt = None,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    n: NOpt = None,
    nu: NuOpt = "0.5",
    shape: ShapeOpt = Shape.pyramid,
    thinning: ThinOpt = True,
    energy: EnergyOpt = Energy.linear,
    model: ModelOpt = None,
    to_L: Annotated[
        Optional[str], typer.Option("--to-L", help="Trilayer size: solve its lambda.")
    ] = None,
    to_lam: Annotated[
        Optional[str], typer.Option("--to-lam", help="Trilayer lambda: solve its size.")
    ] = None,
    verify: Annotated[
        bool,
        typer.Option(
            "--verify",
            help="Solve the bilayer and both trilayer routes in the FE (the pattern, "
            "quick level) and print each H/L beside the prediction.",
        ),
    ] = False,
    json: JsonOpt = False,
):
    """Move a bilayer design (--lam, --L) to a trilayer with the same H/L: both routes.

    Exit status 3 when the route asked for (--to-L/--to-lam, else same L) is infeasible; 6 when
    its answer is beyond the substrate's fitted stretch range; 5 when an FE solve of --verify
    fails.
    """
    from ..design import rescale_to_trilayer
    from ..validity import validity

    if lam is None and eps is None:
        raise Fail("give the bilayer's pre-stretch: --lam (>= 1) or --eps (>= 0)")
    d = build_design(**design_options(dict(locals(), stack=Stack.bilayer)))
    kwargs = {}
    if to_L is not None:
        kwargs["L"] = checked(to_L, "length", "--to-L", lo=0.0, lo_open=True, unit=" m")
    if to_lam is not None:
        kwargs["lam"] = checked(to_lam, "dimensionless", "--to-lam", lo=1.0)
    if len(kwargs) > 1:
        raise Fail("give one of --to-L and --to-lam, not both")
    r = rescale_to_trilayer(d, **kwargs)
    asked = r.general if r.general is not None else r.same_L
    tri = d.replace(stack="trilayer")
    outside = {
        k: _route_validity(tri, s)
        for k, s in (("same_L", r.same_L), ("same_lam", r.same_lam), ("general", r.general))
    }
    outside["bilayer"] = validity(d)  # the bilayer's own pre-stretch
    asked_key = "general" if r.general is not None else "same_L"
    used = model_name(r.model)
    payload = dict(
        command="rescale",
        bilayer=design_json(d, pattern),
        model=used,
        calibration=answered_by(pattern.value, used),
        rho=r.rho,
        kL=r.kL,
        hl=r.hl,
        lam_bound=r.lam_bound,
        L_min=r.L_min,
        condition=r.condition,
        same_L=_solution_json(r.same_L, outside["same_L"]),
        same_lam=_solution_json(r.same_lam, outside["same_lam"]),
        general=None if r.general is None else _solution_json(r.general, outside["general"]),
        feasible=asked.feasible,
        valid=bool(asked.feasible) and not outside[asked_key] and not outside["bilayer"],
    )
    rows = [
        [
            "same L (change lambda)",
            r.same_L.feasible,
            r.same_L.L,
            r.same_L.lam,
            "no" if outside["same_L"] else ("yes" if r.same_L.feasible else "-"),
        ],
        [
            "same lambda (change L)",
            r.same_lam.feasible,
            r.same_lam.L,
            r.same_lam.lam,
            "no" if outside["same_lam"] else ("yes" if r.same_lam.feasible else "-"),
        ],
    ]
    if r.general is not None:
        rows.append(
            [
                "asked (--to-L / --to-lam)",
                r.general.feasible,
                r.general.L,
                r.general.lam,
                "no" if outside["general"] else ("yes" if r.general.feasible else "-"),
            ]
        )
    text = table(
        ["route", "feasible", "L_tri [m]", "lambda_tri", "within fitted stretches"],
        rows,
        title=f"bilayer {d.substrate.name} + {d.kirigami.name}: L = {fmt(d.L)} m, lambda = "
        f"{fmt(d.lam)}, {describe(d, pattern)} -> H/L = {fmt(r.hl)}, "
        f"kappa L = {fmt(r.kL)}; rho = {fmt(r.rho)} ({used} model)",
    )
    notes = []
    if r.lam_bound is not None:
        notes.append(f"same-L bound: lambda_bi < rho/(rho-1) = {fmt(r.lam_bound)}")
    if r.condition is not None and r.same_L.feasible:
        notes.append(f"condition number of eps_tri in rho: {fmt(r.condition)}")
    for s in (r.same_L, r.general):
        if s is not None and not s.feasible:
            notes.append(f"infeasible: {s.reason}")
    if verify:
        from .verified import rescale_verified

        checks = rescale_verified(d, r, json, pattern, pattern_file, pattern_param)
        payload["verify"] = checks
        rows = [
            [
                c["design"],
                c["L"],
                c["lam"],
                c["hl_fe"],
                c["hl_predicted"],
                None if c["hl_fe"] is None else c["hl_fe"] / checks[0]["hl_fe"],
            ]
            for c in checks
        ]
        notes.append(
            table(
                [
                    "FE check",
                    "L [m]",
                    "lambda",
                    "H/L (FE, mid-surface)",
                    "H/L predicted",
                    "FE H/L over the bilayer's",
                ],
                rows,
                title="FE check of the rescaling (quick level; the rule: every route keeps "
                "the bilayer's H/L)",
            )
        )
    emit(json, payload, text + ("\n" + "\n".join(notes) if notes else ""))
    if not asked.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)
    # every route outside is said; the status is the asked route's (and the bilayer's own)
    outside_validity(
        [outside["bilayer"], outside["same_L"], outside["same_lam"], outside["general"]]
    )
    if outside["bilayer"] or outside[asked_key]:
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)


@command
def design(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    hl: Annotated[Optional[str], typer.Option("--hl", help="Target H/L.")] = None,
    height: Annotated[Optional[str], typer.Option("--height", help="Target height H [m].")] = None,
    lam: LamOpt = None,
    eps: EpsOpt = None,
    L: Annotated[Optional[str], typer.Option("--L", "-L", help="Size L [m].")] = None,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    n: NOpt = None,
    nu: NuOpt = "0.5",
    shape: ShapeOpt = Shape.pyramid,
    stack: StackOpt = Stack.trilayer,
    thinning: ThinOpt = True,
    energy: EnergyOpt = Energy.linear,
    model: ModelOpt = None,
    verify: Annotated[
        bool,
        typer.Option(
            "--verify",
            help="Iterate the FE check (the pattern, quick level unless --level) until "
            "its H/L is within 1 % of the target; prints each FE solve.",
        ),
    ] = False,
    level: Annotated[
        Optional[str],
        typer.Option(
            "--level", help="Mesh level of --verify: quick, standard, fine, finest or 1-4."
        ),
    ] = None,
    json: JsonOpt = False,
):
    """Inverse design: target --hl or --height to lambda (give --L) or to L (give --lam/--eps).

    Exit status 3 when the target is infeasible (the reason is printed); with --verify also
    when the FE does not reach it; 6 when the answer is beyond the substrate's fitted stretch
    range; 5 when an FE solve fails.
    """
    from ..design import prestretch_for_height, size_for_height
    from ..validity import validity

    if (hl is None) == (height is None):
        raise Fail("give one target: --hl (H/L) or --height (H)")
    fixed_strain = lam is not None or eps is not None
    if fixed_strain == (L is not None):
        raise Fail(
            "give --L to solve the pre-stretch, or --lam/--eps to solve the size (one of them)"
        )
    if verify and fixed_strain:
        raise Fail("--verify solves the pre-stretch: give --L (and no --lam/--eps)")
    if level is not None and not verify:
        raise Fail("--level sets the mesh of --verify; add --verify")
    scope = dict(locals())
    scope["lam" if not fixed_strain else "L"] = "1"
    d = build_design(**design_options(scope))
    target = (
        {"hl": parse_quantity(hl, "dimensionless", "--hl")}
        if hl is not None
        else {"height": parse_quantity(height, "length", "--height")}
    )
    if "height" in target:
        looks_like_metres(height, target["height"], "--height", 1.0, "a height over a metre")
    if verify:
        from .verified import design_verified

        return design_verified(
            d,
            target,
            int(level) if level and level.isdigit() else (level or "quick"),
            pattern,
            json,
            pattern_file,
            pattern_param,
        )
    sol = (size_for_height if fixed_strain else prestretch_for_height)(d, **target)
    used = model_name(sol.model)
    reason = validity(d, lam=sol.lam) if sol.feasible else ""
    payload = dict(
        command="design",
        solve="L" if fixed_strain else "lam",
        target=target,
        design=design_json(d, pattern)
        | ({"L": None} if fixed_strain else {"lam": None, "eps": None}),
        model=used,
        calibration=answered_by(pattern.value, used),
        **_solution_json(sol, reason),
        kL=sol.kL,
    )
    what = "size L" if fixed_strain else "pre-stretch lambda"
    if sol.feasible:
        rows = [
            ["lambda", "-", sol.lam],
            ["eps", "-", sol.eps],
            ["L", "m", sol.L],
            ["kappa L", "-", sol.kL],
        ]
        text = table(
            ["quantity", "unit", "value"],
            rows,
            title=f"{d.stack} {d.substrate.name} + {d.kirigami.name}, "
            f"{describe(d, pattern, used)}: {what} for {next(iter(target))} = "
            f"{fmt(next(iter(target.values())))}",
        )
    else:
        text = f"infeasible: {sol.reason}"
    emit(json, payload, text)
    if not sol.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)
    if outside_validity(reason):
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)
