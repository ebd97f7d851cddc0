"""The FE campaign commands: campaign (the FE check over a grid, on Dask) and calibrate (the
height law fitted to a campaign)."""

import sys
from typing import Annotated, Optional

import typer

from ..output import fmt, table
from ._app import EXIT_FE_FAILED, Fail, command
from .fe import Level, LevelOpt
from .options import (
    C1kOpt,
    C1sOpt,
    C2kOpt,
    C2sOpt,
    JsonOpt,
    KirigamiOpt,
    MaterialsOpt,
    PatternFileOpt,
    PatternName,
    PatternParamOpt,
    SubstrateOpt,
    ThinOpt,
    TkOpt,
    TsOpt,
    design_options,
    emit,
    write_output,
)

WorkersOpt = Annotated[
    int,
    typer.Option("--workers", help="Worker processes of the local Dask cluster (one thread each)."),
]
SchedulerOpt = Annotated[
    Optional[str],
    typer.Option(
        "--scheduler",
        help="Use the Dask scheduler at tcp://HOST:PORT instead of a local "
        "cluster (its workers must see the cache directory).",
    ),
]


@command
def campaign(
    file: Annotated[
        str, typer.Argument(help="Campaign TOML file: a [grid] of designs (docs/cli.md).")
    ],
    out: Annotated[str, typer.Option("--out", "-o", help="Write one CSV row per design here.")],
    workers: WorkersOpt = 2,
    scheduler: SchedulerOpt = None,
    cache: Annotated[
        Optional[str],
        typer.Option(
            "--cache",
            help="Cache directory, one file a solved point (default "
            "$KIRICALC_CACHE or .kiricalc-cache).",
        ),
    ] = None,
    retry_failed: Annotated[
        bool,
        typer.Option("--retry-failed", help="Solve again the points the cache holds as failed."),
    ] = False,
    materials: MaterialsOpt = None,
    json: JsonOpt = False,
):
    """FE campaign: the FE check over every design of a grid, in parallel on Dask, cached.

    Each point's result is cached under a content hash of its scene and kiricalc's version, so
    a repeated or interrupted campaign resumes and a repeated point is a lookup. A point that
    fails is written with its error. Exit status 5 when some point failed (the CSV holds all).
    """

    from ..campaign import load_campaign, run_campaign, write_csv

    if workers < 1:
        raise Fail(f"option --workers must be at least 1; got {workers}")
    try:
        plan = load_campaign(file, materials=materials)
    except ValueError as err:
        raise Fail(str(err)) from None  # its own wording: the file's keys, not options
    from ..config import campaign_cache

    cache_dir = cache or campaign_cache()
    total = len(plan.points)
    tty = sys.stderr.isatty()

    def line(done, total_, row):
        what = (
            "failed: " + row["error"]
            if row.get("error")
            else f"H/L {row['hl_mid']:.4f}" + (" (cached)" if row.get("cached") else "")
        )
        typer.echo(
            f"{done}/{total_} {row['stack']} {row['kirigami']} L = {fmt(row['L'])} m "
            f"lambda = {fmt(row['lam'])}: {what}",
            err=True,
        )

    options = dict(
        cache_dir=cache_dir, workers=workers, scheduler=scheduler, retry_failed=retry_failed
    )
    try:
        if tty:
            from rich.console import Console
            from rich.progress import Progress

            with Progress(transient=True, console=Console(stderr=True)) as bar:
                task = bar.add_task("campaign", total=total)
                rows, solved = run_campaign(
                    plan, **options, progress=lambda done, t, row: bar.update(task, completed=done)
                )
        else:
            rows, solved = run_campaign(plan, **options, progress=line)
    except ConnectionError as err:
        raise Fail(f"option --scheduler: {err}") from None
    except KeyboardInterrupt:
        typer.echo(
            f"kiricalc: interrupted: the points solved so far are in {cache_dir}; run the "
            "same command again to resume (nothing was written to --out)",
            err=True,
        )
        raise typer.Exit(130) from None
    try:
        write_csv(rows, out)
    except OSError as err:
        raise Fail(f"option --out: cannot write {out!r}: {err.strerror}") from None
    failed = [r for r in rows if r.get("error")]
    payload = dict(
        command="campaign",
        file=file,
        out=out,
        cache=cache_dir,
        points=total,
        solved=solved,
        cached=total - solved,
        failed=len(failed),
        rows=rows,
    )
    text = table(
        ["points", "solved", "from the cache", "failed", "written to"],
        [[total, solved, total - solved, len(failed), out]],
        title=f"FE campaign {file}",
    )
    emit(json, payload, text)
    for r in failed:
        typer.echo(
            f"kiricalc: point {r['key']} ({r['stack']} {r['kirigami']} L = {fmt(r['L'])} m "
            f"lambda = {fmt(r['lam'])}): {r['error']}",
            err=True,
        )
    if failed:
        raise typer.Exit(EXIT_FE_FAILED)


@command
def calibrate(
    results: Annotated[
        Optional[str],
        typer.Argument(
            help="A campaign's CSV (kiricalc campaign --out); omit to show the calibration in use."
        ),
    ] = None,
    out: Annotated[
        Optional[str],
        typer.Option(
            "--out",
            help="Write the refitted calibration (JSON) here; use it with "
            "KIRICALC_CALIBRATION=FILE.",
        ),
    ] = None,
    folds: Annotated[
        int, typer.Option("--folds", help="Groups of designs for the held-out error.")
    ] = 8,
    pattern: Annotated[
        Optional[PatternName],
        typer.Option(
            "--pattern",
            help="Fit the law to the FE on this pattern (not the cross) for the trilayer of the "
            "materials given, and write it into the user's cache.",
        ),
    ] = None,
    pattern_file: PatternFileOpt = None,
    pattern_param: PatternParamOpt = None,
    substrate: SubstrateOpt = "substrate",
    kirigami: KirigamiOpt = "kg",
    materials: MaterialsOpt = None,
    c1_s: C1sOpt = None,
    c2_s: C2sOpt = None,
    t_s: TsOpt = None,
    c1_k: C1kOpt = None,
    c2_k: C2kOpt = None,
    t_k: TkOpt = None,
    thinning: ThinOpt = True,
    L_min: Annotated[
        Optional[str], typer.Option("--L-min", help="The box's smallest size (default 0.75 L).")
    ] = None,
    L_max: Annotated[
        Optional[str], typer.Option("--L-max", help="The box's largest size (default 1.5 L).")
    ] = None,
    lam_max: Annotated[
        float, typer.Option("--lam-max", help="The box's largest pre-stretch.")
    ] = 2.0,
    budget: Annotated[
        int, typer.Option("--budget", help="At most this many FE points (paths' targets).")
    ] = 40,
    level: LevelOpt = Level.quick,
    workers: WorkersOpt = 2,
    scheduler: SchedulerOpt = None,
    json: JsonOpt = False,
):
    """Fit the calibrated height law to an FE campaign, or to a pattern of one's own.

    Without RESULTS: the calibration in use (the shipped one, or KIRICALC_CALIBRATION's). With
    --pattern: the FE threshold and heights at points chosen where the fit is least sure, the
    law's constants for that pattern, written where predict, design, sweep, batch and rescale
    find them; an interrupted run resumes from its cached FE points.
    """
    from .. import calibration as cal

    if pattern is not None:
        if results is not None or out is not None:
            raise Fail("--pattern fits from the FE: give no RESULTS file and no --out")
        from .calibrate_pattern import run

        return run(
            design_options(locals()), L_min=L_min, L_max=L_max, lam_max=lam_max, budget=budget,
            level=level.value, workers=workers, scheduler=scheduler, json=json,
        )  # fmt: skip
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

            write_output(out, lambda f: f.write(json_mod.dumps(doc, indent=1).encode()), "--out")
    c, cv, fitted = doc["constants"], doc["cross_validation"], doc["fit"]
    rows = [[k, v] for k, v in c.items()]
    rows += [
        ["fit: designs (rows)", fitted["points"]],
        ["fit: worst |H/L error|", fitted["max_rel_error"]],
        ["held out: worst |H/L error|", cv["max_rel_error"]],
        ["held out: rms H/L error", cv["rms_rel_error"]],
        ["held out: worst |lambda_c error|", cv["threshold_max_abs_error"]],
    ]
    inside = cv.get("threshold_in_range")
    if inside and inside["geometries"]:
        # a threshold past the campaign's λ decides none of its designs
        where = f"lambda_c <= {fmt(inside['lam_max'])}"
        rows += [
            [f"held out, {where}: worst |lambda_c error|", inside["max_abs_error"]],
            [f"held out, {where}: rms lambda_c error", inside["rms_error"]],
            [
                f"held out, {where}: within 0.03",
                f"{inside['within_003']} of {inside['geometries']}",
            ],
        ]
    rows += [[f"range: {k}", f"{fmt(lo)} - {fmt(hi)}"] for k, (lo, hi) in doc["range"].items()]
    prov = doc["provenance"]
    text = table(
        ["quantity", "value"],
        rows,
        title=f"calibrated height law ({prov['source']}: {prov['rows']} FE rows, level "
        f"{', '.join(prov['fe_level'])}, kiricalc {prov['package_version']}, {prov['date']})",
    )
    text += f"\n{doc['law']}"
    if out is not None:
        text += f"\nwritten to {out}"
    emit(json, dict(command="calibrate", out=out) | doc, text)
