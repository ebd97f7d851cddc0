"""``kiricalc calibrate --pattern NAME``: the law fitted to the FE on a pattern of one's own,
written into the user's cache where every closed-form command finds it."""

import os

import typer

from ..output import fmt, table
from ._app import Fail
from .options import emit


def run(
    design_options: dict,
    *,
    L_min,
    L_max,
    lam_max: float,
    budget: int,
    level: str,
    workers: int,
    scheduler,
    json: bool,
):
    from ..calibration_store import pattern_key, user_dir, write
    from ..pattern_fit import calibrate_pattern
    from ..units import parse_quantity
    from .calibrated import ROUGH
    from .options import Energy, Model, Shape, Stack, build_design, pattern_of

    pattern = design_options["pattern"]
    if pattern.value == "cross":
        raise Fail(
            "the cross's calibration ships with kiricalc; refit it from a campaign with "
            "kiricalc calibrate RESULTS.csv"
        )
    if budget < 4:
        raise Fail(f"option --budget must be at least 4 FE points; got {budget}")
    if workers < 1:
        raise Fail(f"option --workers must be at least 1; got {workers}")
    shape = pattern_of(pattern, design_options["pattern_file"], design_options["pattern_param"])
    # the trilayer of the materials given, with the pattern's own n and L
    d = build_design(
        **design_options,
        lam=str(lam_max),
        eps=None,
        L=None,
        n=None,
        nu="0.5",
        shape=Shape.pyramid,
        stack=Stack.trilayer,
        energy=Energy.linear,
        model=Model.paper,
    )
    lo = 0.75 * shape.L if L_min is None else parse_quantity(L_min, "length", "--L-min")
    hi = 1.5 * shape.L if L_max is None else parse_quantity(L_max, "length", "--L-max")
    if not 0 < lo < hi:
        raise Fail(f"options --L-min and --L-max must satisfy 0 < L-min < L-max; got {lo}, {hi}")
    points = os.path.join(os.path.dirname(user_dir()), "fe-points")

    def say(message):
        typer.echo(f"kiricalc: calibrate: {message}", err=True)

    say(f"the {shape.name} pattern (key {pattern_key(shape)}), FE points cached in {points}")
    try:
        record = calibrate_pattern(
            shape, d, L_range=(lo, hi), lam_max=lam_max, budget=budget, level=level,
            workers=workers, scheduler=scheduler, cache_dir=points, progress=say,
        )  # fmt: skip
    except ConnectionError as err:
        raise Fail(f"option --scheduler: {err}") from None
    except KeyboardInterrupt:
        say(f"interrupted: the FE points solved so far are in {points}; the same command resumes")
        raise typer.Exit(130) from None
    path = write(record)
    rms = record["cross_validation"]["rms_rel_error"]
    if rms is not None and rms > ROUGH:
        say(
            f"warning: held out by {record['cross_validation']['by']}, the fit's H/L is off by "
            f"{rms:.0%} rms: the law's form does not follow this pattern's FE well; the "
            "commands that use it will say so"
        )
    c, cv = record["constants"], record["cross_validation"]
    rows = [
        ["threshold c", c["threshold_constant"]],
        ["threshold h", c["threshold_thickness_constant"]],
        ["beta_t", c["beta_trilayer"]],
        ["q_t", c["q_trilayer"]],
        ["r_t", c["r_trilayer"]],
        ["FE points (sizes)", f"{record['fit']['points']} ({record['fit']['sizes']})"],
        [f"held out by {cv['by']}: rms H/L error", cv["rms_rel_error"]],
        [f"held out by {cv['by']}: worst |H/L error|", cv["max_rel_error"]],
        [f"held out by {cv['by']}: worst |lambda_c error|", cv["threshold_max_abs_error"]],
    ]
    rows += [[f"box: {k}", f"{fmt(a)} - {fmt(b)}"] for k, (a, b) in record["range"].items()]
    text = table(
        ["quantity", "value"],
        rows,
        title=f"the {shape.name} pattern's calibrated law (trilayer, {d.substrate.name} + "
        f"{d.kirigami.name}, FE level {level})",
    )
    text += f"\n{record['law']}\nwritten to {path}"
    emit(json, dict(command="calibrate", out=path) | record, text)
