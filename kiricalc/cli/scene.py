"""Commands that take a scene file: its values fill the options the command line does not give,
and the JSON records the scene that ran (verify, threshold; the file's format:
:mod:`kiricalc.fe.scenefile`)."""

from typing import Annotated, Optional

import typer

from ._app import Fail, command

#: (table, key) of a scene file -> the command's parameter it sets ([design]'s keys are the
#: options' own names: kiricalc.fe.scenefile.SCENE_KEYS, not imported here, which would load
#: the FE package on every call of the CLI)
DESIGN_KEYS = ("substrate", "kirigami", "materials", "c1_s", "c2_s", "t_s", "c1_k", "c2_k", "t_k",
               "lam", "lam_range", "L", "n", "nu", "shape", "stack", "thinning")  # fmt: skip
SCENE_PARAMS = {("design", key): key for key in DESIGN_KEYS} | {
    ("pattern", "name"): "pattern",
    ("pattern", "file"): "pattern_file",
    ("mesh", "level"): "level",
    ("mesh", "element"): "element",
    ("mesh", "volumetric"): "volumetric",
    ("mesh", "substrate_layers"): "substrate_layers",
    ("effects", "contact"): "contact",
    ("effects", "gravity"): "gravity",
    ("effects", "g"): "g",
    ("effects", "mount_radius"): "mount_radius",
    ("solver", "solver"): "solver",
    ("solver", "poisson"): "poisson",
    ("solver", "D1"): "d1",
    ("solver", "lam_max"): "lam_max",
    ("outputs", "vtu"): "vtu",
    ("outputs", "states"): "states",
}

SceneArg = Annotated[
    Optional[str],
    typer.Argument(
        help="A scene file (TOML: [design], [pattern], [mesh], [effects], [solver], [outputs]; "
        "or a result's JSON); options given on the command line override it."
    ),
]


def _as_param(hint, raw, where: str):
    """A scene file's value as the command's parameter holds it (an enum member for a choice)."""
    import enum
    import typing

    base = typing.get_args(hint)[0] if typing.get_origin(hint) is typing.Annotated else hint
    args = [a for a in typing.get_args(base) if a is not type(None)]
    base = args[0] if typing.get_origin(base) is typing.Union and args else base
    if isinstance(base, type) and issubclass(base, enum.Enum):
        try:
            return base(raw)
        except ValueError:
            raise Fail(f"{where} must be one of {[m.value for m in base]}; got {raw!r}") from None
    return raw


def _scene_values(impl, ctx, path: str, values: dict) -> dict:
    """``values`` with what the scene file at ``path`` sets, where the command line did not."""
    import typing

    from ..fe.scenefile import read_scene_file

    try:
        doc = read_scene_file(path)
    except OSError as err:
        raise Fail(f"argument SCENE: cannot read {path!r}: {err.strerror}") from None
    hints = typing.get_type_hints(impl, include_extras=True)
    for group, keys in doc.items():
        for key, raw in keys.items():
            if (group, key) not in SCENE_PARAMS:
                # [pattern]'s parameters: --pattern-param NAME=VALUE, unless that was given
                if ctx.get_parameter_source("pattern_param").name == "DEFAULT":
                    values["pattern_param"] = (values.get("pattern_param") or []) + [f"{key}={raw}"]
                continue
            name = SCENE_PARAMS[(group, key)]
            # a key this command does not take (verify's lam in threshold) is left out
            if name in values and ctx.get_parameter_source(name).name == "DEFAULT":
                values[name] = _as_param(hints[name], raw, f"scene file {path!r}: [{group}] {key}")
    return values


def _scene_record(values: dict) -> dict:
    """The scene a run used, as a scene file's tables (what ``kiricalc verify FILE`` reads)."""
    import enum

    out: dict = {}
    for (group, key), name in SCENE_PARAMS.items():
        value = values.get(name)
        if value is None:
            continue
        out.setdefault(group, {})[key] = value.value if isinstance(value, enum.Enum) else value
    for item in values.get("pattern_param") or []:
        key, _, raw = str(item).partition("=")
        out.setdefault("pattern", {})[key.strip()] = raw.strip()
    return out


def scene_command(impl, name: str):
    """Register ``impl`` as the command ``name`` that also takes a scene file: its values fill
    the options not given on the command line, and the JSON records the scene that ran."""
    import inspect

    def run(ctx: typer.Context, scene: SceneArg = None, **values):
        if scene is not None:
            values = _scene_values(impl, ctx, scene, values)
        return impl(**values, scene_record=_scene_record(values))

    own = [p for p in inspect.signature(impl).parameters.values() if p.name != "scene_record"]
    head = [
        inspect.Parameter("ctx", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=typer.Context),
        inspect.Parameter("scene", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None,
                          annotation=SceneArg),
    ]  # fmt: skip
    run.__signature__ = inspect.Signature(head + own)
    run.__annotations__ = {p.name: p.annotation for p in head + own}
    run.__name__, run.__doc__ = name, impl.__doc__
    return command(run)
