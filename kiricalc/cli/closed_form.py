"""The closed-form commands: predict, stiffness, rescale, design, sweep."""

import math
from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import dumps, fmt, table
from ..units import parse_quantity
from ._app import EXIT_INFEASIBLE, EXIT_OUTSIDE_VALIDITY, Fail, command
from .options import (C1kOpt, C1sOpt, C2kOpt, C2sOpt, Energy, EnergyOpt, EpsOpt, JsonOpt, KirigamiOpt,
                      LamOpt, LOpt, MaterialsOpt, ModelOpt, NOpt, NuOpt, PatternName, PatternOpt,
                      Shape, ShapeOpt, Stack, StackOpt, SubstrateOpt, ThinOpt, TkOpt, TsOpt,
                      build_design, checked, describe, design_json, design_options, emit,
                      lam_values, looks_like_metres, model_name, outside_validity, output_format,
                      write_output)

PREDICTION_ROWS = (("D", "bending stiffness D", "N m"), ("C_s", "membrane stiffness C_s", "N/m"),
                   ("kappa", "curvature kappa", "1/m"), ("kL", "kappa L", "-"),
                   ("hl", "H/L", "-"), ("H", "height H", "m"))


def _predict_payload(d, pattern):
    from ..calibration import calibration, in_range
    from ..threshold import threshold_estimate
    from ..validity import validity

    other = d.replace(stack="bilayer" if d.stack == "trilayer" else "trilayer")
    p, q = d.predict(), other.predict()
    by_stack = {d.stack: p, other.stack: q}
    results = {s: {k: getattr(by_stack[s], k) for k, _, _ in PREDICTION_ROWS}
               | {"shape_valid": by_stack[s].shape_valid} for s in ("trilayer", "bilayer")}
    for r in results.values():
        if r["shape_valid"] is False:
            # a cap past κL = 4 does not exist: no height, rather than one taller than L/2
            r["hl"] = r["H"] = None
    for stack in ("trilayer", "bilayer"):
        lam_c = threshold_estimate(d.replace(stack=stack))
        # a bilayer bends at once (λ_c = 1); inf: the law has no threshold at any pre-stretch
        results[stack]["lam_c"] = float(lam_c) if math.isfinite(lam_c) else None
        results[stack]["model"] = model_name(by_stack[stack].model)
    lo, hi = calibration()["range"]["n"]
    outside = "" if in_range(d, keys=("n",))[0] else f"at n = {fmt(d.n)} it is an extrapolation; "
    note = (f"buckling threshold: the plate law fitted to FE thresholds of the cross (n = {lo:.3f}-{hi:.3f}); "
            f"{outside}a bilayer bends at once (1)")
    reason = validity(d)
    return p, dict(command="predict", design=design_json(d, pattern), stack=d.stack, rho=p.rho,
                   t_s_model=p.t_s, model=model_name(p.model), results=results, threshold_note=note,
                   valid=not reason, validity=reason or None)


def _or_none(x):
    return "none" if x is None else x


@command
def predict(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
            materials: MaterialsOpt = None,
            c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
            c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
            lam: LamOpt = None, eps: EpsOpt = None, L: LOpt = "40mm",
            pattern: PatternOpt = PatternName.cross, n: NOpt = None,
            nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, stack: StackOpt = Stack.trilayer,
            thinning: ThinOpt = True, energy: EnergyOpt = Energy.linear,
            model: ModelOpt = None, json: JsonOpt = False):
    """D, C_s, kappa, kappa L, H/L and H of a design and of its other-stack counterpart.

    Exit status 3 when the cap law has no shape at the design (kappa L > 4); 6 when the
    pre-stretch is beyond the substrate's fitted stretch range (the answer is printed).
    """
    if lam is None and eps is None:
        raise Fail("give the pre-stretch: --lam (>= 1) or --eps (>= 0)")
    d = build_design(**design_options(locals()))
    p, payload = _predict_payload(d, pattern)
    res = payload["results"]
    rows = [[label, unit, res["trilayer"][k], res["bilayer"][k]] for k, label, unit in PREDICTION_ROWS]
    rows.append(["rho = sqrt(D_tri/D_bi)", "-", p.rho, p.rho])
    rows.append(["buckling threshold lambda_c", "-", _or_none(res["trilayer"]["lam_c"]),
                 _or_none(res["bilayer"]["lam_c"])])
    text = table(["quantity", "unit", "trilayer", "bilayer"], rows,
                 title=f"{d.substrate.name} + {d.kirigami.name}, L = {fmt(d.L)} m, lambda = {fmt(d.lam)}, "
                       f"{describe(d, pattern, payload['model'])} (design: {d.stack})")
    emit(json, payload, text + "\n" + payload["threshold_note"])
    impossible = [stack for stack in ("trilayer", "bilayer") if not res[stack]["shape_valid"]]
    for stack in impossible:
        typer.echo(f"kiricalc: warning: {stack}: kappa L = {fmt(res[stack]['kL'])} > 4: no spherical cap is "
                   "that tall (H/L would exceed 1/2); the cap law does not apply (its H/L and H are "
                   "left out)", err=True)
    if d.stack in impossible:
        raise typer.Exit(EXIT_INFEASIBLE)
    if outside_validity(payload["validity"]):
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)


LayerOpt = Annotated[Optional[list[str]], typer.Option(
    "--layer", help="A layer 'E,t' (bottom to top), repeated: a general stack.")]


def _layer_stiffness(layer, nu_v, as_json):
    from .._validate import ArgumentError
    from ..laminate import laminate_stiffness

    E, t = [], []
    for i, spec in enumerate(layer):
        parts = spec.split(",")
        if len(parts) != 2:
            raise Fail(f"option --layer takes 'E,t' (e.g. 614kPa,1.6mm); got {spec!r}")
        E.append(parse_quantity(parts[0], "modulus", f"--layer #{i + 1} E"))
        t.append(parse_quantity(parts[1], "length", f"--layer #{i + 1} t"))
    try:
        D = laminate_stiffness(E, t, nu_v)
    except ArgumentError as err:
        if err.element is None:
            raise
        raise Fail(err.phrased(f"option --layer #{err.element + 1} {err.argument}")) from None
    payload = dict(command="stiffness", layers=[dict(E=e, t=x) for e, x in zip(E, t)], nu=nu_v, D=D)
    rows = [[f"layer {i + 1}", e, x] for i, (e, x) in enumerate(zip(E, t))]
    text = table(["layer (bottom to top)", "E [Pa]", "t [m]"], rows) + \
        f"\n\nD = {fmt(D)} N m (about the neutral axis)"
    emit(as_json, payload, text)


@command
def stiffness(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
              materials: MaterialsOpt = None,
              c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
              c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
              pattern: PatternOpt = PatternName.cross, n: NOpt = None, nu: NuOpt = "0.5",
              thinning_lam: Annotated[Optional[str], typer.Option(
                  "--thinning-lam", help="Thin the substrate to t_s/lambda^2 for this lambda "
                                         "(default: natural t_s, lambda = 1).")] = None,
              layer: LayerOpt = None, json: JsonOpt = False):
    """Neutral axis, D_bi, D_tri, their ratio and rho; or D of any --layer stack."""
    from ..laminate import neutral_axis
    if layer:
        return _layer_stiffness(layer, parse_quantity(nu, "dimensionless", "--nu"), json)
    lam = None if thinning_lam is None else checked(thinning_lam, "dimensionless", "--thinning-lam", lo=1.0)
    d = build_design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s, c1_k=c1_k,
                     c2_k=c2_k, t_k=t_k, lam=lam if lam is not None else 1.0, eps=None, L="1", n=n, nu=nu,
                     shape=Shape.pyramid, stack=Stack.trilayer, thinning=lam is not None,
                     energy=Energy.linear, pattern=pattern, materials=materials)
    p = d.predict()
    zbar = neutral_axis(d.substrate.E, p.t_s, d.kirigami.E, d.kirigami.thickness)
    payload = dict(command="stiffness", design=design_json(d, pattern), t_s_model=p.t_s, zbar=zbar,
                   D_bi=p.D_bi, D_tri=p.D_tri, ratio=p.D_tri / p.D_bi, rho=p.rho, C_s=p.C_s)
    rows = [["neutral axis zbar (from substrate free face)", "m", zbar], ["D_bi", "N m", p.D_bi],
            ["D_tri", "N m", p.D_tri], ["D_tri / D_bi", "-", p.D_tri / p.D_bi],
            ["rho = sqrt(D_tri/D_bi)", "-", p.rho], ["C_s", "N/m", p.C_s]]
    text = table(["quantity", "unit", "value"], rows,
                 title=f"{d.substrate.name} (t_s = {fmt(p.t_s)} m) + {d.kirigami.name}, "
                       f"{pattern.value} pattern, n = {fmt(d.n)}")
    emit(json, payload, text)


def _solution_json(s, reason_outside="") -> dict:
    return dict(feasible=s.feasible, reason=s.reason, L=s.L, lam=s.lam, eps=s.eps,
                valid=bool(s.feasible) and not reason_outside, validity=reason_outside or None)


def _route_validity(d, sol) -> str:
    """Why a route's answer is outside the model's validity ("" inside; an infeasible route has
    no answer to judge)."""
    from ..validity import validity

    return validity(d, lam=sol.lam) if sol is not None and sol.feasible else ""


@command
def rescale(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
            materials: MaterialsOpt = None,
            c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
            c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
            lam: LamOpt = None, eps: EpsOpt = None, L: LOpt = "40mm",
            pattern: PatternOpt = PatternName.cross, n: NOpt = None,
            nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, thinning: ThinOpt = True,
            energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
            to_L: Annotated[Optional[str], typer.Option("--to-L", help="Trilayer size: solve its lambda.")] = None,
            to_lam: Annotated[Optional[str], typer.Option("--to-lam", help="Trilayer lambda: solve its size.")] = None,
            verify: Annotated[bool, typer.Option(
                "--verify", help="Solve the bilayer and both trilayer routes in the FE (the pattern, "
                                 "quick level) and print each H/L beside the prediction.")] = False,
            json: JsonOpt = False):
    """Move a bilayer design (--lam, --L) to a trilayer with the same H/L: both routes.

    Exit status 3 when the route asked for (--to-L/--to-lam, else same L) is infeasible; 6 when
    its answer is beyond the substrate's fitted stretch range; 5 when an FE solve of --verify
    fails.
    """
    from ..design import rescale_to_trilayer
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
    outside = {k: _route_validity(tri, s) for k, s in (("same_L", r.same_L), ("same_lam", r.same_lam),
                                                        ("general", r.general))}
    outside["bilayer"] = _route_validity(d, r.same_lam)
    asked_key = "general" if r.general is not None else "same_L"
    used = model_name(r.model)
    payload = dict(command="rescale", bilayer=design_json(d, pattern), model=used, rho=r.rho, kL=r.kL,
                   hl=r.hl, lam_bound=r.lam_bound, L_min=r.L_min, condition=r.condition,
                   same_L=_solution_json(r.same_L, outside["same_L"]),
                   same_lam=_solution_json(r.same_lam, outside["same_lam"]),
                   general=None if r.general is None else _solution_json(r.general, outside["general"]),
                   feasible=asked.feasible, valid=bool(asked.feasible) and not outside[asked_key]
                   and not outside["bilayer"])
    rows = [["same L (change lambda)", r.same_L.feasible, r.same_L.L, r.same_L.lam,
             "no" if outside["same_L"] else ("yes" if r.same_L.feasible else "-")],
            ["same lambda (change L)", r.same_lam.feasible, r.same_lam.L, r.same_lam.lam,
             "no" if outside["same_lam"] else ("yes" if r.same_lam.feasible else "-")]]
    if r.general is not None:
        rows.append(["asked (--to-L / --to-lam)", r.general.feasible, r.general.L, r.general.lam,
                     "no" if outside["general"] else ("yes" if r.general.feasible else "-")])
    text = table(["route", "feasible", "L_tri [m]", "lambda_tri", "within fitted stretches"], rows,
                 title=f"bilayer {d.substrate.name} + {d.kirigami.name}: L = {fmt(d.L)} m, lambda = "
                       f"{fmt(d.lam)}, {describe(d, pattern)} -> H/L = {fmt(r.hl)}, "
                       f"kappa L = {fmt(r.kL)}; rho = {fmt(r.rho)} ({used} model)")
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

        checks = rescale_verified(d, r, json, pattern)
        payload["verify"] = checks
        rows = [[c["design"], c["L"], c["lam"], c["hl_fe"], c["hl_predicted"],
                 None if c["hl_fe"] is None else c["hl_fe"] / checks[0]["hl_fe"]] for c in checks]
        notes.append(table(["FE check", "L [m]", "lambda", "H/L (FE, mid-surface)", "H/L predicted",
                            "FE H/L over the bilayer's"], rows,
                           title="FE check of the rescaling (quick level; the rule: every route keeps "
                                 "the bilayer's H/L)"))
    emit(json, payload, text + ("\n" + "\n".join(notes) if notes else ""))
    if not asked.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)
    # every route outside is said; the status is the asked route's (and the bilayer's own)
    outside_validity([outside["bilayer"], outside["same_L"], outside["same_lam"], outside["general"]])
    if outside["bilayer"] or outside[asked_key]:
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)


@command
def design(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
           materials: MaterialsOpt = None,
           c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
           c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
           hl: Annotated[Optional[str], typer.Option("--hl", help="Target H/L.")] = None,
           height: Annotated[Optional[str], typer.Option("--height", help="Target height H [m].")] = None,
           lam: LamOpt = None, eps: EpsOpt = None,
           L: Annotated[Optional[str], typer.Option("--L", "-L", help="Size L [m].")] = None,
           pattern: PatternOpt = PatternName.cross, n: NOpt = None,
           nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid,
           stack: StackOpt = Stack.trilayer, thinning: ThinOpt = True,
           energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
           verify: Annotated[bool, typer.Option(
               "--verify", help="Iterate the FE check (the pattern, quick level unless --level) until "
                                "its H/L is within 1 % of the target; prints each FE solve.")] = False,
           level: Annotated[Optional[str], typer.Option(
               "--level", help="Mesh level of --verify: quick, standard, fine, finest or 1-4.")] = None,
           json: JsonOpt = False):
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
        raise Fail("give --L to solve the pre-stretch, or --lam/--eps to solve the size (one of them)")
    if verify and fixed_strain:
        raise Fail("--verify solves the pre-stretch: give --L (and no --lam/--eps)")
    if level is not None and not verify:
        raise Fail("--level sets the mesh of --verify; add --verify")
    scope = dict(locals())
    scope["lam" if not fixed_strain else "L"] = "1"
    d = build_design(**design_options(scope))
    target = {"hl": parse_quantity(hl, "dimensionless", "--hl")} if hl is not None else \
        {"height": parse_quantity(height, "length", "--height")}
    if "height" in target:
        looks_like_metres(height, target["height"], "--height", 1.0, "a height over a metre")
    if verify:
        from .verified import design_verified

        return design_verified(d, target, int(level) if level and level.isdigit() else (level or "quick"),
                               pattern, json)
    sol = (size_for_height if fixed_strain else prestretch_for_height)(d, **target)
    used = model_name(sol.model)
    reason = validity(d, lam=sol.lam) if sol.feasible else ""
    payload = dict(command="design", solve="L" if fixed_strain else "lam", target=target,
                   design=design_json(d, pattern) | ({"L": None} if fixed_strain else {"lam": None, "eps": None}),
                   model=used, **_solution_json(sol, reason), kL=sol.kL)
    what = "size L" if fixed_strain else "pre-stretch lambda"
    if sol.feasible:
        rows = [["lambda", "-", sol.lam], ["eps", "-", sol.eps], ["L", "m", sol.L], ["kappa L", "-", sol.kL]]
        text = table(["quantity", "unit", "value"], rows,
                     title=f"{d.stack} {d.substrate.name} + {d.kirigami.name}, {describe(d, pattern, used)}: "
                           f"{what} for {next(iter(target))} = {fmt(next(iter(target.values())))}")
    else:
        text = f"infeasible: {sol.reason}"
    emit(json, payload, text)
    if not sol.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)
    if outside_validity(reason):
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)


class SweepFormat(str, Enum):
    text = "text"
    csv = "csv"
    json = "json"


@command
def sweep(substrate: SubstrateOpt = "substrate", kirigami: KirigamiOpt = "kg",
          materials: MaterialsOpt = None,
          c1_s: C1sOpt = None, c2_s: C2sOpt = None, t_s: TsOpt = None,
          c1_k: C1kOpt = None, c2_k: C2kOpt = None, t_k: TkOpt = None,
          lam_range: Annotated[str, typer.Option("--lam-range", help="START:STOP:STEP of lambda.")] = "1:2:0.1",
          L: Annotated[Optional[list[str]], typer.Option("--L", "-L", help="Size(s) L, repeated.")] = None,
          pattern: PatternOpt = PatternName.cross,
          n: Annotated[Optional[list[str]], typer.Option(
              "--n", help="Coverage(s) n, repeated (default: the pattern's).")] = None,
          nu: NuOpt = "0.5", shape: ShapeOpt = Shape.pyramid, stack: StackOpt = Stack.trilayer,
          thinning: ThinOpt = True, energy: EnergyOpt = Energy.linear, model: ModelOpt = None,
          format: Annotated[Optional[SweepFormat], typer.Option("--format", help="text (default), csv or json.")] = None,
          plot: Annotated[Optional[str], typer.Option("--plot", help="Draw H/L against lambda to FILE.png.")] = None,
          json: JsonOpt = False):
    """A table of kappa L, H/L and H over lambda (and optionally several L and n).

    Rows beyond the substrate's fitted stretch range are flagged (valid false, a warning on
    stderr); the table is still printed and the status is 0.
    """
    import numpy as np

    from ..validity import validity
    lams = lam_values(lam_range)
    rows = []
    for size in L or ["40mm"]:
        for cover in n or [None]:
            base = build_design(substrate=substrate, kirigami=kirigami, c1_s=c1_s, c2_s=c2_s, t_s=t_s,
                                c1_k=c1_k, c2_k=c2_k, t_k=t_k, lam="1", eps=None, L=size, n=cover,
                                nu=nu, shape=shape, stack=stack, thinning=thinning, energy=energy,
                                model=model, pattern=pattern, materials=materials)
            at = base.with_prestretch(eps=lams - 1.0)
            p = at.predict()
            used = np.broadcast_to(np.asarray(p.model, dtype=object), lams.shape)
            reasons = np.broadcast_to(np.asarray(validity(at), dtype=object), lams.shape)
            for i, lm in enumerate(lams):
                rows.append(dict(L=base.L, n=base.n, lam=float(lm), kL=float(p.kL[i]),
                                 hl=float(p.hl[i]), H=float(p.H[i]),
                                 shape_valid=bool(np.asarray(p.shape_valid)[i]), model=str(used[i]),
                                 valid=not reasons[i]))
    bad = [r for r in rows if not r["shape_valid"]]
    if bad:
        typer.echo(f"kiricalc: warning: {len(bad)} of {len(rows)} rows have kappa L > 4, where no spherical "
                   f"cap exists (from lambda = {fmt(bad[0]['lam'])} at L = {fmt(bad[0]['L'])} m): their H/L "
                   "is the cap law's, not a shape's (shape_valid false)", err=True)
    beyond = [r for r in rows if not r["valid"]]
    if beyond:
        top = base.substrate.stretch_range[1]
        typer.echo(f"kiricalc: warning: {len(beyond)} of {len(rows)} rows are outside the model's validity: "
                   f"lambda beyond {fmt(top)}, the top of the substrate's fitted stretch range "
                   "(valid false)", err=True)
    title = f"{stack.value} {base.substrate.name} + {base.kirigami.name}, {describe(base, pattern)}"
    if plot:
        _plot_sweep(plot, rows, title)
    fmt_ = output_format(json, format, SweepFormat.text, SweepFormat.json)
    if fmt_ is SweepFormat.json:
        typer.echo(dumps(dict(command="sweep", stack=stack.value, shape=shape.value, pattern=pattern.value,
                              thinning=thinning, rows=rows)))
    elif fmt_ is SweepFormat.csv:
        cols = list(rows[0])
        typer.echo(",".join(cols))
        for r in rows:
            typer.echo(",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c]) for c in cols))
    else:
        typer.echo(table(["L [m]", "n", "lambda", "kappa L", "H/L", "H [m]", "model", "valid"],
                         [[r["L"], r["n"], r["lam"], r["kL"], r["hl"], r["H"], r["model"],
                           "yes" if r["valid"] else "no"] for r in rows], title=title))


def _plot_sweep(path: str, rows: list[dict], title: str):
    import os

    if not os.path.splitext(path)[1]:
        raise Fail(f"option --plot: {path!r} has no file extension; give one (e.g. {path}.png) so the "
                   "format is not guessed")
    try:
        from ..plots import pyplot, sweep_figure
        fig = sweep_figure(rows, title)
    except ImportError:
        raise Fail("plots need matplotlib: pip install 'kiricalc[plot]'") from None
    try:
        write_output(path, lambda f: fig.savefig(f, dpi=120, format=os.path.splitext(path)[1][1:]), "--plot")
    except ValueError as err:        # a format matplotlib does not write
        raise Fail(f"option --plot: {err}") from None
    finally:
        pyplot().close(fig)
    typer.echo(f"kiricalc: plot written to {path}", err=True)
