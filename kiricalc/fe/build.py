"""Building a scene's model: its pattern's geometry, the mesh, the layers' laws, the terms its
effects ask for, and the constrained problem (:func:`build_model`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .constraints import mirror_constraints
from .effects import EFFECTS, ModelParts
from .geometry import PATTERNS
from .material import MooneyRivlin, bulk_modulus_for_poisson
from .mesh import LayerSpec, build_mesh
from .model import Discretisation, HyperelasticLayers
from .solve import Problem

__all__ = ["Model", "build_model", "stack_layers", "layer_law", "thinning_shift"]


def stack_layers(design):
    t_s = float(design.substrate.thickness)
    t_k = float(design.kirigami.thickness)
    layers = [LayerSpec("kirigami_bottom", t_k, True), LayerSpec("substrate", t_s, False)]
    if design.stack == "trilayer":
        layers.append(LayerSpec("kirigami_top", t_k, True))
    return layers


def layer_law(material, scene):
    C1, C2 = float(material.C1), float(material.C2)
    K = 2.0 / scene.D1 if scene.D1 is not None else bulk_modulus_for_poisson(C1, C2, scene.poisson)
    return MooneyRivlin(C1, C2, K)


def thinning_shift(disc, lmesh, layers, sub_index):
    """Displacement increment of the flat bonded state when thinning takes λ_a to λ_b.

    The mesh holds the substrate at its natural thickness t_s; bonded at λ it is
    about t_s/λ² thick, and the layers above move down with it. Starting Newton
    from that affine state instead of the last one saves the many damped
    iterations a sudden through-thickness strain would cost.
    """
    bottom = sum(s.thickness for s in layers[:sub_index])
    t_s = layers[sub_index].thickness
    Z = disc.nodes[2]
    inside = np.clip(Z - bottom, 0.0, t_s)  # depth into the substrate, clipped to it

    def z_of(lam):
        z = Z - inside * (1.0 - lam**-2)  # compress the substrate, carry the top down
        return z - (lmesh.substrate_mid - 0.5 * t_s * (1.0 - lam**-2))

    def shift(lam_a, lam_b):
        du = np.zeros((disc.n_nodes, 3))
        du[:, 2] = z_of(lam_b) - z_of(lam_a)
        return du.ravel()

    return shift


@dataclass
class Model:
    """One discretisation of a scene: mesh, terms and the problem they make."""

    pattern: object
    plan: object
    layers: list
    sub_index: int
    lmesh: object
    disc: object
    hyper: object
    load: object
    problem: object
    thickness: float
    weight: object = None  # the gravity effect's weight term (None: a weightless scene)


def build_model(scene) -> Model:
    design = scene.design
    L = float(design.L)
    effects = scene.effects
    model = scene.symmetry_model if "symmetry" in effects else "full"
    if scene.geometry is not None:
        from .geometry import from_outlines

        pattern = from_outlines(scene.geometry, L, symmetry="symmetry" in effects)
    elif scene.pattern == "full":
        pattern = PATTERNS["full"](L, model=model)
    else:
        pattern = PATTERNS["cross"](L, w_over_L=scene.w_over_L, model=model)
    plan = scene.mesh_plan()
    layers = [
        dataclasses.replace(
            s, sublayers=plan.substrate_sublayers if s.name == "substrate" else plan.sublayers
        )
        for s in stack_layers(design)
    ]
    strips = None
    if plan.kind == "strips":
        from .strips import room_beside_the_tip

        # the rows run to the arm's tip, where the substrate's edge passes close by
        plan = dataclasses.replace(
            plan, rows=tuple(r for r in plan.rows if r < 0.8 * room_beside_the_tip(pattern))
        )
        strips = (plan.across, plan.rows)
    lmesh = build_mesh(pattern, layers, plan.h, plan.edge, strips, element=scene.element)
    disc = Discretisation(lmesh)
    sub_index = [i for i, s in enumerate(layers) if s.name == "substrate"][0]
    kir_law, sub_law = layer_law(design.kirigami, scene), layer_law(design.substrate, scene)
    materials = {i: (sub_law if i == sub_index else kir_law) for i in range(len(layers))}
    hyper = HyperelasticLayers(
        disc, materials, sub_index, thinning="thinning" in effects, volumetric=scene.volumetric
    )
    thickness = sum(s.thickness for s in layers)
    parts = ModelParts(disc, pattern, layers, materials, sub_index, thickness, L, hyper)
    terms, by_effect = [hyper], {}
    for name, effect in EFFECTS.items():
        # an effect's terms exist only in a scene that names it
        if effect.build is not None and name in effects:
            by_effect[name] = effect.build(scene, parts)
            terms.extend(by_effect[name])
    load = (by_effect.get("imperfection") or [None])[0]
    weight = (by_effect.get("gravity") or [None])[0]
    # a term that holds the sheet vertically (the gravity effect's mount) replaces the hold of
    # the centre in z
    supported = any(getattr(t, "supports", False) for t in terms)
    free, weights = mirror_constraints(
        disc, lmesh, pattern.model, pattern.angle, hold_centre=not supported
    )
    # residual tolerance relative to μ t²: small enough to resolve the imperfection load and
    # bending forces of thin stacks (which scale with t³), large enough to reach in float64
    problem = Problem(
        disc,
        terms,
        free,
        force_scale=sub_law.mu * thickness**2,
        length_scale=L,
        solver=scene.solver,
        weights=weights,
    )
    return Model(
        pattern, plan, layers, sub_index, lmesh, disc, hyper, load, problem, thickness, weight
    )
