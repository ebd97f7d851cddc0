"""Which closed form answers for a pattern: the calibrated law only where its calibration was
fitted on that pattern; elsewhere the paper's, said once a command."""

from contextlib import contextmanager

import typer

from ._app import Fail


def answering_model(pattern, model, stack: str = "trilayer"):
    """The model that answers for ``pattern`` (a :class:`kiricalc.patterns.Pattern`).

    The cross answers with the shipped calibration. Any other pattern with a calibration of its
    own (``kiricalc calibrate --pattern``: the user's cache, then the shipped ones) has it put in
    force for the rest of the command. Where the calibration was fitted on another pattern, or
    does not cover ``stack``, the paper's law answers (said in one line on stderr), and an
    explicit ``--model calibrated`` is refused rather than answered with another pattern's law.
    """
    from .. import calibration as cal

    name = pattern.name
    if name != "cross":
        _put_in_force(pattern)
    fitted = cal.calibrated_patterns()
    covered = name in fitted and stack in cal.stacks()
    if covered or (model is not None and model.value == "paper"):
        return model
    what = f"the {stack} of the {name}" if name in fitted else f"the {name} pattern"
    if model is not None and model.value == "calibrated":
        raise Fail(
            f"--model calibrated: no calibration for {what} (the one in force was fitted on the "
            f"{', '.join(fitted)}, {' and '.join(cal.stacks())}); give --model paper, leave "
            f"--model out, or fit one with kiricalc calibrate --pattern {name}"
        )
    _warn_uncalibrated(what)
    from .options import Model

    return Model.paper


#: a pattern's calibration whose held-out rms H/L error passes this is said to be rough
ROUGH = 0.10
#: what the running command has said it has no calibration for (once a command: sweep and
#: batch build a design a row)
_SAID: set = set()


@contextmanager
def command_scope():
    """A command's calibrations: those put in force and the warnings given end with it."""
    from .. import calibration as cal

    said = set(_SAID)
    try:
        with cal.scope():
            yield
    finally:
        _SAID.clear()
        _SAID.update(said)


def _put_in_force(pattern) -> None:
    """Put ``pattern``'s own calibration in force until the command ends, where it has one."""
    from .. import calibration as cal
    from ..calibration_store import find

    path = find(pattern)
    if path is not None and cal._path() != path:
        cal.put_in_force(path)
        held_out = cal.calibration().get("cross_validation", {})
        rms, dlam = held_out.get("rms_rel_error"), held_out.get("threshold_max_abs_error")
        if rms is not None and rms > ROUGH:
            key = f"rough {path}"
            if key not in _SAID:
                _SAID.add(key)
                typer.echo(
                    f"kiricalc: warning: the {pattern.name} pattern's calibration ({path}) is "
                    f"rough: held out, its H/L is off by {rms:.0%} rms and its lambda_c by up "
                    f"to {dlam:.3g}",
                    err=True,
                )


def _warn_uncalibrated(what: str) -> None:
    if what in _SAID:
        return
    _SAID.add(what)
    typer.echo(
        f"kiricalc: warning: no calibration for {what}: the paper's law answers, which has no "
        "threshold (kiricalc calibrate --pattern fits one)",
        err=True,
    )


def answered_by(pattern_name: str, models) -> dict | None:
    """The JSON ``calibration`` of an answer: the record of the calibration in force
    (:func:`kiricalc.calibration.calibration_record`) where any of ``models`` (the model names
    that answered) is the calibrated law, else None."""
    from ..calibration import calibration_record

    names = {models} if isinstance(models, str) else set(models)
    return calibration_record(pattern_name) if "calibrated" in names else None
