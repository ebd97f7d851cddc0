"""Which closed form answers for a pattern: the calibrated law only where its calibration was
fitted on that pattern; elsewhere the paper's, said once a command."""

import typer

from ._app import Fail


def answering_model(pattern: str, model):
    """The model that answers for ``pattern``: as asked where the calibration was fitted on the
    pattern; else the paper's (said in one line on stderr), and an explicit ``--model
    calibrated`` is refused rather than answered with another pattern's law."""
    from ..calibration import calibrated_patterns

    fitted = calibrated_patterns()
    if pattern in fitted or (model is not None and model.value == "paper"):
        return model
    if model is not None and model.value == "calibrated":
        raise Fail(
            f"--model calibrated: the calibration was fitted on the {', '.join(fitted)} pattern, "
            f"not the {pattern}; give --model paper or leave --model out"
        )
    _warn_uncalibrated(pattern, fitted)
    from .options import Model

    return Model.paper


def _warn_uncalibrated(pattern: str, fitted: tuple) -> None:
    import click

    # once a command: sweep and batch build a design per row
    context = click.get_current_context(silent=True)
    said = context.meta.setdefault("kiricalc.uncalibrated", set()) if context else set()
    if pattern in said:
        return
    said.add(pattern)
    typer.echo(
        f"kiricalc: warning: no calibration for the {pattern} pattern (the calibrated law is "
        f"fitted on the {', '.join(fitted)}): the paper's law answers, which has no threshold",
        err=True,
    )
