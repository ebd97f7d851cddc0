"""The effects a scene may simulate, as a registry: each one's default and what builds it.

An effect is a physical ingredient a scene switches on by name (``Scene.effects``). Some add an
energy term to the model: their ``build(scene, parts)`` returns the terms, and
:func:`kiricalc.fe.build.build_model` calls it only when the scene lists the effect, so a scene
without it never assembles it. The others change how the model is set up or solved, and are read
where that happens (``reads``). :data:`EFFECTS` lists them in the order they are built;
``default`` says whether :meth:`kiricalc.fe.Scene.from_design` switches one on. A new effect is
one :func:`register_effect` call (docs/architecture.md, "add an effect").

Builders import what they need when they run: this module is numpy-free at import.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

__all__ = ["Effect", "EFFECTS", "register_effect", "ModelParts", "refuse_effect"]


@dataclass
class ModelParts:
    """What an effect's builder may read of the model under construction.

    disc : the Discretisation; pattern : the fe.geometry.Pattern simulated; layers : the
    stack's LayerSpecs bottom up; laws : layer index -> MooneyRivlin; sub_index : the
    substrate's layer; thickness : the stack's mesh thickness [m]; L : the design's size [m];
    hyper : the HyperelasticLayers term (its ``lam`` is the path's pre-stretch)
    """

    disc: object
    pattern: object
    layers: list
    laws: dict
    sub_index: int
    thickness: float
    L: float
    hyper: object = None  # the HyperelasticLayers (its pre-stretch, set along the path)


@dataclass(frozen=True)
class Effect:
    """One effect: its name, whether scenes have it by default, what it does, and either the
    builder of its terms or where it is read."""

    name: str
    default: bool
    doc: str
    build: Callable | None = None  # (scene, ModelParts) -> list of terms
    reads: str = ""  # where an effect without terms is read
    #: whether the effect keeps a symmetric stack's up-down mirror symmetry in the reported
    #: states (the imperfection load is removed before measuring; gravity would not be)
    keeps_mirror: bool = True


def _imperfection(scene, parts: ModelParts) -> list:
    from .model import BodyLoad

    if not (scene.imperfection != 0 and scene.branch == "imperfection"):
        return []  # a trilayer's path leaves the flat branch at its threshold instead
    import numpy as np

    mu = parts.laws[parts.sub_index].mu
    # scaled by the plate's bending stiffness, so its deflection is a similar fraction of the
    # thickness for any L/t: q ~ μ t³/L⁴ per unit area, over the thickness t
    q = scene.imperfection * mu * (parts.thickness / parts.L) ** 3 / parts.L
    return [BodyLoad(parts.disc, np.array([0.0, 0.0, q]), name="imperfection load")]


def _contact(scene, parts: ModelParts) -> list:
    if not parts.pattern.edge_segments:
        return []  # the full cover: no kirigami edge over bare substrate
    from .contact import EdgeContact

    mu = parts.laws[parts.sub_index].mu
    return [EdgeContact(parts.disc, parts.pattern, parts.layers, modulus=mu)]


def _gravity(scene, parts: ModelParts) -> list:
    from .gravity import build_gravity

    design = scene.design
    densities = {
        i: (design.substrate if i == parts.sub_index else design.kirigami).density
        for i in range(len(parts.layers))
    }
    radius = scene.weight.radius(parts.L)
    mu = parts.laws[parts.sub_index].mu
    return build_gravity(parts.disc, parts.hyper, densities, scene.g, radius, mu,
                         parts.L)  # fmt: skip


def refuse_effect(scene_options: dict, name: str, why: str) -> None:
    """Raise when the scene options a study was given ask for the effect ``name``, which that
    study does not model (``why`` says so)."""
    effects = scene_options.get("effects")
    if effects is not None and name in effects:
        from .._validate import ArgumentError

        raise ArgumentError("effects", f"cannot hold {name!r} here: {why}; got {sorted(effects)}")


#: name -> Effect, in build order
EFFECTS: dict[str, Effect] = {}


def register_effect(effect: Effect) -> None:
    """Add ``effect`` to :data:`EFFECTS` (its name must be new).

    Examples
    --------
    >>> register_effect(Effect("nothing", False, "adds no term", build=lambda s, p: []))
    >>> EFFECTS["nothing"].default
    False
    >>> del EFFECTS["nothing"]
    """
    if effect.name in EFFECTS:
        raise ValueError(f"effect {effect.name!r} is registered already")
    if (effect.build is None) == (not effect.reads):
        raise ValueError(f"effect {effect.name!r} needs a builder or says where it is read")
    EFFECTS[effect.name] = effect


for _effect in (
    Effect("prestretch", True, "the substrate's elastic deformation F·M(λ), continued from λ = 1",
           reads="model.HyperelasticLayers.lam, set along the path (driver)"),
    Effect("thinning", True, "the substrate meshed at its natural thickness, thinned by λ",
           reads="model.HyperelasticLayers(thinning=...)"),
    Effect("imperfection", True, "a small upward load on a bilayer's path, removed before "
           "measuring", build=_imperfection),
    Effect("symmetry", True, "simulate the part between the pattern's mirror planes",
           reads="geometry (the model: eighth, quarter, sector or full)"),
    Effect("contact", True, "the bare substrate may not pass through itself or the kirigami's "
           "side face (the cross)", build=_contact),
    Effect("gravity", False, "the layers' weight (density x g, downward), carried by a mount "
           "under the centre; the path is solved weightless, each reported state with its "
           "weight", build=_gravity, keeps_mirror=False),
):  # fmt: skip
    register_effect(_effect)
