"""What an FE check says while it runs: an estimate up front, then a progress bar on a terminal
or one line a converged step elsewhere."""

import sys

import typer

from ._app import EXIT_FE_FAILED, Fail


def _estimate_line(estimate) -> str:
    if estimate is None:
        return "no estimate yet: the first check of this kind on this machine"
    return f"estimate {estimate:.0f} s (the median of the last such checks on this machine)"


def solve_with_progress(fe_verify, design, lams, options):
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
