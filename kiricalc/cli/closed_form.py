"""The closed-form commands: predict, stiffness, sweep."""

import math
from enum import Enum
from typing import Annotated, Optional

import typer

from ..output import dumps, fmt, table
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
    lam_values,
    model_name,
    output_format,
    outside_validity,
    write_output,
)

PREDICTION_ROWS = (
    ("D", "bending stiffness D", "N m"),
    ("C_s", "membrane stiffness C_s", "N/m"),
    ("kappa", "curvature kappa", "1/m"),
    ("kL", "kappa L", "-"),
    ("hl", "H/L", "-"),
    ("H", "height H", "m"),
)


def _predict_payload(d, pattern):
    from ..calibration import calibration, calibration_record, in_range, stacks
    from ..threshold import threshold_estimate
    from ..validity import validity

    other = d.replace(stack="bilayer" if d.stack == "trilayer" else "trilayer")
    if other.stack not in stacks():
        other = other.replace(model="paper")  # a pattern's own calibration: its trilayer only
    p, q = d.predict(), other.predict()
    by_stack = {d.stack: p, other.stack: q}
    results = {
        s: {k: getattr(by_stack[s], k) for k, _, _ in PREDICTION_ROWS}
        | {"shape_valid": by_stack[s].shape_valid}
        for s in ("trilayer", "bilayer")
    }
    for r in results.values():
        if r["shape_valid"] is False:
            # a cap past κL = 4 does not exist: no height, rather than one taller than L/2
            r["hl"] = r["H"] = None
    for stack in ("trilayer", "bilayer"):
        results[stack]["model"] = model_name(by_stack[stack].model)
        # the paper's law bends from lambda = 1: a threshold beside its heights would say the
        # sheet is flat where the table gives it a height
        paper = results[stack]["model"] != "calibrated"
        lam_c = math.inf if paper else threshold_estimate(d.replace(stack=stack))
        # a bilayer bends at once (λ_c = 1); inf: the law has no threshold at any pre-stretch
        results[stack]["lam_c"] = float(lam_c) if math.isfinite(lam_c) else None
    lo, hi = calibration()["range"]["n"]
    outside = "" if in_range(d, keys=("n",))[0] else f"at n = {fmt(d.n)} it is an extrapolation; "
    note = (
        "buckling threshold: the plate law fitted to FE thresholds of the cross (n = "
        f"{lo:.3f}-{hi:.3f}); "
        f"{outside}a bilayer bends at once (1)"
    )
    if results[d.stack]["model"] != "calibrated":
        note = "buckling threshold: none: the paper's law bends from lambda = 1"
    reason = validity(d)
    return p, dict(
        command="predict",
        design=design_json(d, pattern),
        stack=d.stack,
        rho=p.rho,
        t_s_model=p.t_s,
        model=model_name(p.model),
        calibration=calibration_record(pattern.value) if model_name(p.model) != "paper" else None,
        results=results,
        threshold_note=note,
        valid=not reason,
        validity=reason or None,
    )


def _or_none(x):
    return "none" if x is None else x


@command
def predict(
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
    stack: StackOpt = Stack.trilayer,
    thinning: ThinOpt = True,
    energy: EnergyOpt = Energy.linear,
    model: ModelOpt = None,
    json: JsonOpt = False,
):
    """D, C_s, kappa, kappa L, H/L and H of a design and of its other-stack counterpart.

    Exit status 3 when the cap law has no shape at the design (kappa L > 4); 6 when the
    pre-stretch is beyond the substrate's fitted stretch range (the answer is printed).
    """
    if lam is None and eps is None:
        raise Fail("give the pre-stretch: --lam (>= 1) or --eps (>= 0)")
    d = build_design(**design_options(locals()))
    p, payload = _predict_payload(d, pattern)
    res = payload["results"]
    rows = [
        [label, unit, res["trilayer"][k], res["bilayer"][k]] for k, label, unit in PREDICTION_ROWS
    ]
    rows.append(["rho = sqrt(D_tri/D_bi)", "-", p.rho, p.rho])
    rows.append(
        [
            "buckling threshold lambda_c",
            "-",
            _or_none(res["trilayer"]["lam_c"]),
            _or_none(res["bilayer"]["lam_c"]),
        ]
    )
    text = table(
        ["quantity", "unit", "trilayer", "bilayer"],
        rows,
        title=f"{d.substrate.name} + {d.kirigami.name}, L = {fmt(d.L)} m, lambda = {fmt(d.lam)}, "
        f"{describe(d, pattern, payload['model'])} (design: {d.stack})",
    )
    emit(json, payload, text + "\n" + payload["threshold_note"])
    impossible = [stack for stack in ("trilayer", "bilayer") if not res[stack]["shape_valid"]]
    for stack in impossible:
        typer.echo(
            f"kiricalc: warning: {stack}: kappa L = {fmt(res[stack]['kL'])} > 4: no spherical cap "
            "is "
            "that tall (H/L would exceed 1/2); the cap law does not apply (its H/L and H are "
            "left out)",
            err=True,
        )
    if d.stack in impossible:
        raise typer.Exit(EXIT_INFEASIBLE)
    if outside_validity(payload["validity"]):
        raise typer.Exit(EXIT_OUTSIDE_VALIDITY)


LayerOpt = Annotated[
    Optional[list[str]],
    typer.Option("--layer", help="A layer 'E,t' (bottom to top), repeated: a general stack."),
]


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
    text = (
        table(["layer (bottom to top)", "E [Pa]", "t [m]"], rows)
        + f"\n\nD = {fmt(D)} N m (about the neutral axis)"
    )
    emit(as_json, payload, text)


@command
def stiffness(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    n: NOpt = None,
    nu: NuOpt = "0.5",
    thinning_lam: Annotated[
        Optional[str],
        typer.Option(
            "--thinning-lam",
            help="Thin the substrate to t_s/lambda^2 for this lambda "
            "(default: natural t_s, lambda = 1).",
        ),
    ] = None,
    layer: LayerOpt = None,
    json: JsonOpt = False,
):
    """Neutral axis, D_bi, D_tri, their ratio and rho; or D of any --layer stack."""
    from ..laminate import neutral_axis

    if layer:
        return _layer_stiffness(layer, parse_quantity(nu, "dimensionless", "--nu"), json)
    lam = (
        None
        if thinning_lam is None
        else checked(thinning_lam, "dimensionless", "--thinning-lam", lo=1.0)
    )
    d = build_design(
        **design_options(
            dict(locals(), lam=1.0 if lam is None else lam, eps=None, L="1", shape=Shape.pyramid,
                 stack=Stack.trilayer, thinning=lam is not None, energy=Energy.linear)
        )
    )  # fmt: skip
    p = d.predict()
    zbar = neutral_axis(d.substrate.E, p.t_s, d.kirigami.E, d.kirigami.thickness)
    payload = dict(
        command="stiffness",
        design=design_json(d, pattern),
        t_s_model=p.t_s,
        zbar=zbar,
        D_bi=p.D_bi,
        D_tri=p.D_tri,
        ratio=p.D_tri / p.D_bi,
        rho=p.rho,
        C_s=p.C_s,
    )
    rows = [
        ["neutral axis zbar (from substrate free face)", "m", zbar],
        ["D_bi", "N m", p.D_bi],
        ["D_tri", "N m", p.D_tri],
        ["D_tri / D_bi", "-", p.D_tri / p.D_bi],
        ["rho = sqrt(D_tri/D_bi)", "-", p.rho],
        ["C_s", "N/m", p.C_s],
    ]
    text = table(
        ["quantity", "unit", "value"],
        rows,
        title=f"{d.substrate.name} (t_s = {fmt(p.t_s)} m) + {d.kirigami.name}, "
        f"{pattern.value} pattern, n = {fmt(d.n)}",
    )
    emit(json, payload, text)


class SweepFormat(str, Enum):
    text = "text"
    csv = "csv"
    json = "json"


@command
def sweep(
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    lam_range: Annotated[
        str, typer.Option("--lam-range", help="START:STOP:STEP of lambda.")
    ] = "1:2:0.1",
    L: Annotated[
        Optional[list[str]], typer.Option("--L", "-L", help="Size(s) L, repeated.")
    ] = None,
    pattern: PatternOpt = PatternName.cross,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    n: Annotated[
        Optional[list[str]],
        typer.Option("--n", help="Coverage(s) n, repeated (default: the pattern's)."),
    ] = None,
    nu: NuOpt = "0.5",
    shape: ShapeOpt = Shape.pyramid,
    stack: StackOpt = Stack.trilayer,
    thinning: ThinOpt = True,
    energy: EnergyOpt = Energy.linear,
    model: ModelOpt = None,
    format: Annotated[
        Optional[SweepFormat], typer.Option("--format", help="text (default), csv or json.")
    ] = None,
    plot: Annotated[
        Optional[str], typer.Option("--plot", help="Draw H/L against lambda to FILE.png.")
    ] = None,
    json: JsonOpt = False,
):
    """A table of kappa L, H/L and H over lambda (and optionally several L and n).

    Rows beyond the substrate's fitted stretch range are flagged (valid false, a warning on
    stderr); the table is still printed and the status is 0.
    """
    import numpy as np

    from ..validity import validity

    lams = lam_values(lam_range)
    rows = []
    scope = dict(locals())
    for size in L or [None]:
        for cover in n or [None]:
            base = build_design(**design_options(dict(scope, lam="1", eps=None, L=size, n=cover)))
            at = base.with_prestretch(eps=lams - 1.0)
            p = at.predict()
            used = np.broadcast_to(np.asarray(p.model, dtype=object), lams.shape)
            reasons = np.broadcast_to(np.asarray(validity(at), dtype=object), lams.shape)
            for i, lm in enumerate(lams):
                rows.append(
                    dict(
                        L=base.L,
                        n=base.n,
                        lam=float(lm),
                        kL=float(p.kL[i]),
                        hl=float(p.hl[i]),
                        H=float(p.H[i]),
                        shape_valid=bool(np.asarray(p.shape_valid)[i]),
                        model=str(used[i]),
                        valid=not reasons[i],
                    )
                )
    bad = [r for r in rows if not r["shape_valid"]]
    if bad:
        typer.echo(
            f"kiricalc: warning: {len(bad)} of {len(rows)} rows have kappa L > 4, where no "
            "spherical "
            f"cap exists (from lambda = {fmt(bad[0]['lam'])} at L = {fmt(bad[0]['L'])} m): their "
            "H/L "
            "is the cap law's, not a shape's (shape_valid false)",
            err=True,
        )
    beyond = [r for r in rows if not r["valid"]]
    if beyond:
        top = base.substrate.stretch_range[1]
        typer.echo(
            f"kiricalc: warning: {len(beyond)} of {len(rows)} rows are outside the model's "
            "validity: "
            f"lambda beyond {fmt(top)}, the top of the substrate's fitted stretch range "
            "(valid false)",
            err=True,
        )
    title = f"{stack.value} {base.substrate.name} + {base.kirigami.name}, {describe(base, pattern)}"
    if plot:
        _plot_sweep(plot, rows, title)
    fmt_ = output_format(json, format, SweepFormat.text, SweepFormat.json)
    if fmt_ is SweepFormat.json:
        typer.echo(
            dumps(
                dict(
                    command="sweep",
                    stack=stack.value,
                    shape=shape.value,
                    pattern=pattern.value,
                    thinning=thinning,
                    calibration=answered_by(pattern.value, [r["model"] for r in rows]),
                    rows=rows,
                )
            )
        )
    elif fmt_ is SweepFormat.csv:
        cols = list(rows[0])
        typer.echo(",".join(cols))
        for r in rows:
            typer.echo(",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c]) for c in cols))
    else:
        typer.echo(
            table(
                ["L [m]", "n", "lambda", "kappa L", "H/L", "H [m]", "model", "valid"],
                [
                    [
                        r["L"],
                        r["n"],
                        r["lam"],
                        r["kL"],
                        r["hl"],
                        r["H"],
                        r["model"],
                        "yes" if r["valid"] else "no",
                    ]
                    for r in rows
                ],
                title=title,
            )
        )


def _plot_sweep(path: str, rows: list[dict], title: str):
    import os

    if not os.path.splitext(path)[1]:
        raise Fail(
            f"option --plot: {path!r} has no file extension; give one (e.g. {path}.png) so the "
            "format is not guessed"
        )
    try:
        from ..plots import pyplot, sweep_figure

        fig = sweep_figure(rows, title)
    except ImportError:
        raise Fail("plots need matplotlib: pip install 'kiricalc[plot]'") from None
    try:
        write_output(
            path, lambda f: fig.savefig(f, dpi=120, format=os.path.splitext(path)[1][1:]), "--plot"
        )
    except ValueError as err:  # a format matplotlib does not write
        raise Fail(f"option --plot: {err}") from None
    finally:
        pyplot().close(fig)
    typer.echo(f"kiricalc: plot written to {path}", err=True)
