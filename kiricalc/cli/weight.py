"""The --gravity options of the FE commands: the scene's effects and weight options from them,
and the line that says what the weight is and what carries it."""

from ..output import fmt
from ..units import parse_quantity
from ._app import Fail


def weight_options(d, pattern, *, contact, gravity, g, mount_radius, symmetry=None) -> dict:
    """The scene's effects and weight options from --contact, --gravity, --g, --mount-radius,
    and its simulated part from --symmetry (None: the highest the pattern has)."""
    if not gravity and (g is not None or mount_radius is not None):
        raise Fail("--g and --mount-radius need --gravity")
    options = {}
    from ..fe.scene import is_outline_pattern

    outline = is_outline_pattern(pattern.value)
    symmetry = None if symmetry is None else getattr(symmetry, "value", symmetry)
    if symmetry not in (None, "full"):
        if outline:
            raise Fail(
                f"--symmetry {symmetry} is a part of the cross or the full cover; the "
                f"{pattern.value} is simulated on the sector between two of its mirror lines, "
                "or whole with --symmetry full"
            )
        options["symmetry_model"] = symmetry
    if gravity:
        if g is not None:
            options["g"] = parse_quantity(g, "acceleration", "--g")
        if mount_radius is not None:
            options["mount_radius"] = parse_quantity(mount_radius, "length", "--mount-radius")
    if not contact or gravity or symmetry == "full":
        from ..fe import Scene

        effects = set(Scene.from_design(d).effects)
        if not contact or outline:
            effects.discard("contact")
        if gravity:
            effects.add("gravity")
        if symmetry == "full":
            effects.discard("symmetry")
        options["effects"] = frozenset(effects)
    return options


def weight_line(result) -> str:
    """What the weight is and what carries it, for a scene with the gravity effect ("" else)."""
    w = result.weight_options()
    if w is None:
        return ""
    mass = result.results[-1].mass
    return (
        f"\nweighed: g = {fmt(w['g'])} m/s^2 downward on {fmt(mass * 1e3)} g (the whole sheet at "
        f"lambda = {fmt(result.results[-1].lam)}), carried by a mount of radius "
        f"{fmt(w['mount_radius'])} m under the centre; the path is solved weightless and each "
        "state again with its weight"
    )
