"""The FE checks behind ``rescale --verify`` and ``design --verify``."""

import typer

from ..output import fmt, table
from ._app import EXIT_FE_FAILED, EXIT_INFEASIBLE, Fail
from .options import design_json, emit, fe_pattern


def rescale_verified(
    d, r, as_json, pattern=None, pattern_file=None, pattern_param=None
) -> list[dict]:
    """The bilayer and each feasible trilayer route of ``r`` in the FE (quick level)."""
    from ..fe import FESolveError
    from ..fe import verify as fe_verify

    cases = [("bilayer", d.L, d.lam, "bilayer")]
    if r.same_L.feasible:
        cases.append(("trilayer, same L", r.same_L.L, r.same_L.lam, "trilayer"))
    # the paper's model always has a same-lambda route; the calibrated law may not (no size
    # lets the trilayer at that lambda reach the bilayer's H/L)
    if r.same_lam.feasible:
        cases.append(("trilayer, same lambda", r.same_lam.L, r.same_lam.lam, "trilayer"))
    options = {} if pattern is None else fe_pattern(pattern, pattern_file, pattern_param)
    checks = []
    for label, L_, lam_, stack in cases:
        design = d.replace(lam=float(lam_), L=float(L_), stack=stack)
        try:
            res = fe_verify(design, lams=[float(lam_)], **options)
        except FESolveError as err:
            raise Fail(f"{label}: {err}", EXIT_FE_FAILED) from None
        x = res.results[0]
        checks.append(
            dict(
                design=label,
                L=float(L_),
                lam=float(lam_),
                hl_fe=x.hl_mid,
                hl_predicted=float(r.hl),
                lam_c=res.lam_c,
                trusted=res.trusted,
                seconds=res.seconds["total"],
            )
        )
        if not as_json:
            typer.echo(
                f"FE check {len(checks)}/{len(cases)} ({label}): H/L = {x.hl_mid:.4f} "
                f"({res.seconds['total']:.1f} s)",
                err=True,
            )
    return checks


def design_verified(d, target, level, pattern, as_json, pattern_file=None, pattern_param=None):
    """FE checks until the FE's H/L is the target (:mod:`kiricalc.fe.inverse`)."""
    from ..fe import FESolveError
    from ..fe.inverse import prestretch_for_fe_height

    hl = target["hl"] if "hl" in target else target["height"] / d.L
    lines = []

    def report(s):
        lines.append(s)
        if not as_json:
            typer.echo(
                f"FE solve {len(lines)}: lambda = {s['lam']:.5f} -> H/L = {s['hl']:.4f} "
                f"({s['seconds']:.1f} s)",
                err=True,
            )

    try:
        shape = fe_pattern(pattern, pattern_file, pattern_param)
        v = prestretch_for_fe_height(d, hl=hl, level=level, progress=report, **shape)
    except FESolveError as err:
        raise Fail(str(err), EXIT_FE_FAILED) from None
    payload = dict(
        command="design",
        solve="lam",
        verify=True,
        target=target,
        design=design_json(d, pattern) | {"lam": None, "eps": None},
        level=level,
        **v.as_dict(),
    )
    rows = [[i + 1, s["lam"], s["hl"], s["seconds"]] for i, s in enumerate(v.solves)]
    text = table(
        ["FE solve", "lambda", "H/L (FE, mid-surface)", "time [s]"],
        rows,
        title=f"FE-verified design: {d.stack} {d.substrate.name} + {d.kirigami.name}, "
        f"{pattern.value} L = {fmt(d.L)} m, n = {fmt(d.n)}, thinning "
        f"{'on' if d.thinning else 'off'}, target H/L = {fmt(hl)}",
    )
    if v.converged:
        text += (
            f"\nlambda = {v.lam:.5f} gives FE H/L = {v.hl:.4f} (within 1 % of {fmt(hl)}) after "
            f"{len(v.solves)} FE solves; the calibrated closed form alone says lambda = "
            f"{v.lam_closed_form:.5f}"
        )
    else:
        text += f"\nnot reached: {v.reason}"
    if v.lam_c is not None:
        text += f"\nFE buckling threshold lambda_c = {v.lam_c:.5f}: flat below it"
    emit(as_json, payload, text)
    if not v.converged:
        raise typer.Exit(EXIT_INFEASIBLE)
