"""The command group, its exit statuses and the one place errors become stderr lines.

Exit status: 0 success; 2 bad option value or usage; 3 the design asked for is infeasible (an
answer, explained in the output); 4 ``batch`` finished but some rows were bad; 5 an FE solve
failed; 6 answered, but outside the model's validity (a pre-stretch beyond the substrate's
fitted stretch range: the answer is printed, flagged, with the reason on stderr).
"""

import inspect
import sys
from typing import Annotated

import typer
import typer.core

from .. import __version__
from .._validate import InternalError

#: a fault of kiricalc's own (an InternalError), whatever the input
EXIT_INTERNAL = 1
EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_BAD_ROWS, EXIT_FE_FAILED, EXIT_OUTSIDE_VALIDITY = (
    2,
    3,
    4,
    5,
    6,
)

#: library argument -> the option that sets it, where a command does not say otherwise
OPTION_OF_ARGUMENT = {
    "L": "--L",
    "level": "--level",
    "n": "--n",
    "nu": "--nu",
    "lam": "--lam",
    "eps": "--eps",
    "lam_max": "--lam-max",
    "solver": "--solver",
    "hl": "--hl",
    "height": "--height",
    "pattern": "--pattern",
    "poisson": "--poisson",
    "D1": "--D1",
    "substrate_sublayers": "--substrate-layers",
    "g": "--g",
    "mount_radius": "--mount-radius",
}


class Fail(Exception):
    """A user-facing error: one line on stderr, then the exit status."""

    def __init__(self, message: str, code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.code = code


class _Commands(typer.core.TyperGroup):
    """The command group: an option that takes one value, given twice, is a usage error (click
    would silently keep the last one)."""

    def resolve_command(self, ctx, args):
        name, cmd, rest = super().resolve_command(ctx, args)
        if cmd is not None:
            _refuse_repeats(cmd, rest)
        return name, cmd, rest


def _usage_error():
    try:
        from typer._click.exceptions import UsageError
    except ImportError:  # typer releases that use the external click
        from click.exceptions import UsageError
    return UsageError


def _refuse_repeats(cmd, args):
    single = {}
    for param in cmd.params:
        if getattr(param, "param_type_name", "") == "option" and not param.multiple:
            for opt in param.opts + param.secondary_opts:
                single[opt] = param
    seen: dict = {}
    for arg in args:
        if arg == "--":
            break
        opt = arg.split("=", 1)[0]
        if opt in single:
            seen.setdefault(single[opt].name, []).append(opt)
    for given in seen.values():
        if len(given) > 1:
            shown = " and ".join(dict.fromkeys(given))
            raise _usage_error()(
                f"option {shown} given {len(given)} times; it takes one value (give it once)"
            )


app = typer.Typer(
    name="kiricalc",
    no_args_is_help=True,
    rich_markup_mode=None,
    cls=_Commands,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
    help="Design calculator for bistable kirigami laminates (Mungekar et al.). "
    "Lengths and moduli take plain SI numbers or units: 40mm, 1.1 mm, 22.1kPa, 1.2MPa.",
)


def _fail_line(message: str, code: int):
    typer.echo(f"kiricalc: error: {message}", err=True)
    raise typer.Exit(code)


def said_as_option(err, options: dict | None = None) -> str:
    """A library error in the command's words: its argument named as the option that set it."""
    from .._validate import ArgumentError

    if isinstance(err, ArgumentError):
        option = (options or {}).get(err.argument) or OPTION_OF_ARGUMENT.get(err.argument)
        if option is not None:
            return err.phrased(f"option {option}")
    return str(err)


def command(func=None, *, options: dict | None = None):
    """Register a command: its ``Fail`` and ``ValueError`` become one stderr line (a library
    argument named as the option that set it: ``options`` maps the command's own), its warnings
    one stderr line each, a missing optional package a line saying what to install."""

    def register(func):
        def run(**kwargs):
            import warnings

            from .calibrated import command_scope

            try:
                with warnings.catch_warnings(record=True) as caught, command_scope():
                    warnings.simplefilter("always", UserWarning)
                    try:
                        return func(**kwargs)
                    finally:
                        seen = set()
                        for w in caught:
                            if issubclass(w.category, UserWarning) and str(w.message) not in seen:
                                seen.add(str(w.message))
                                typer.echo(f"kiricalc: warning: {w.message}", err=True)
            except Fail as err:
                _fail_line(str(err), err.code)
            except InternalError as err:
                _fail_line(f"internal error: {err} (a fault of kiricalc's, not of the input: "
                           "please report it)", EXIT_INTERNAL)  # fmt: skip
            except ValueError as err:
                _fail_line(said_as_option(err, options), EXIT_BAD_INPUT)
            except ImportError as err:
                _fail_line(
                    f"this command needs the package '{err.name}': pip install {err.name}", 1
                )

        run.__signature__ = inspect.signature(func)
        run.__annotations__ = dict(func.__annotations__)
        run.__name__, run.__doc__ = func.__name__, func.__doc__
        return app.command(func.__name__)(run)

    return register if func is None else register(func)


def _version(value: bool):
    if value:
        typer.echo(f"kiricalc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
):
    """Design calculator for bistable kirigami laminates."""


def main():
    """Entry point: usage errors as one line on stderr (status 2), never a traceback."""
    try:
        from typer._click.exceptions import ClickException
    except ImportError:  # typer releases that use the external click
        from click.exceptions import ClickException
    if len(sys.argv) == 1:
        # no command: the help, as a successful answer (not a usage error)
        sys.argv.append("--help")
    wanted = [c for c in app.registered_commands if c.name == sys.argv[1]]
    if wanted:
        # typer builds the options of every registered command before it runs one: with only
        # the one asked for, a closed-form query starts in a fraction of the time
        app.registered_commands[:] = wanted
    try:
        code = app(standalone_mode=False)  # returns the status of a typer.Exit
    except ClickException as err:
        typer.echo(f"kiricalc: error: {err.format_message()}", err=True)
        sys.exit(err.exit_code)
    except typer.Exit as err:
        sys.exit(err.exit_code)
    except KeyboardInterrupt:
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)
