"""The sheet's weight, and the mount at its centre that carries it (the ``gravity`` effect).

Gravity pulls every layer down (−z) with its density ρ times g. The substrate is meshed in its
bonded, stretched plan: its natural-state volume is the mesh volume divided by det M(λ)
(:func:`kiricalc.fe.model.prestretch_map`), so its mass per mesh volume is ρ_s/det M(λ) and its
weight follows the pre-stretch along the path. The potential of the weight is
E_g = g Σ_a m_a u_z,a, with m_a = ∫ ρ φ_a dV the node's share of the mass: linear in u, so
it has no tangent.

A weight on a sheet held at one node would hang on that node: a point load, whose local dent
has no limit under mesh refinement. The weight is carried instead by a mount under the centre,
the column of nodes within ``radius`` of the sheet's axis: a stiff spring ½ k c² on the mean
vertical displacement c of that column (:class:`kiricalc.fe.springs.HeightSpring`). It spreads
the reaction over the column, replaces the hold of the centre in z (the sheet's only vertical
rigid motion), and costs nothing where no net vertical force acts: a weightless state has
c = 0 exactly, so the weightless path is the same problem.

The column is mirror-symmetric about the substrate's mid-plane (a trilayer's mesh is), so the
mount keeps the up-down mirror of the strain energy; the weight breaks it
(``Effect.keeps_mirror`` False): the two states of a weighted sheet differ.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import prestretch_map
from .springs import HeightSpring, patch_nodes, volume_shares

__all__ = ["STANDARD_GRAVITY", "Gravity", "build_gravity"]

#: standard acceleration of free fall [m/s²] (the CGPM's conventional value)
STANDARD_GRAVITY = 9.80665


@dataclass
class Gravity:
    """The weight of every layer, g downward (an energy term without tangent).

    disc : the Discretisation; densities : layer index -> ρ [kg/m³] in its natural state;
    hyper : the HyperelasticLayers whose ``lam`` and ``thinning`` set the substrate's mass per
    mesh volume; g : the acceleration [m/s²] along −z (negative: the sheet upside down);
    scale : 0 while a path is solved weightless, 1 for the weighted states

    Examples
    --------
    The reference cross at λ = 1.6 weighs 1.3 g (the presets' 1070 kg/m³):

    >>> from kiricalc import Design, preset
    >>> from kiricalc.fe import Scene
    >>> from kiricalc.fe.build import build_model
    >>> d = Design(preset("substrate-fe"), preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    >>> scene = Scene.from_design(d, effects=Scene.from_design(d).effects | {"gravity"})
    >>> built = build_model(scene)
    >>> built.hyper.lam = 1.6
    >>> round(built.weight.mass() * built.pattern.copies * 1e3, 4)  # the whole cross [g]
    1.3169
    """

    disc: object
    densities: dict
    hyper: object
    g: float = STANDARD_GRAVITY
    scale: float = 1.0
    name: str = "gravity"
    _shares: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        for li, rho in self.densities.items():
            elements = np.flatnonzero(self.disc.layer == li)
            shares = np.zeros(self.disc.ndof)  # on the z dofs: the weight acts along z
            shares[2::3] = self.disc.node_volumes(elements) * float(rho)
            self._shares[li] = shares

    def _per_mesh_volume(self, li) -> float:
        """1/det M: the natural-state volume of a unit of layer ``li``'s mesh volume."""
        if li != self.hyper.substrate_layer:
            return 1.0
        return 1.0 / float(np.prod(prestretch_map(self.hyper.lam, self.hyper.thinning)))

    def nodal_masses(self) -> np.ndarray:
        """m_a on the z dofs (ndof,) [kg] at the current pre-stretch: the simulated part's."""
        return sum(m * self._per_mesh_volume(li) for li, m in self._shares.items())

    def mass(self) -> float:
        """Mass of the simulated part [kg] at the current pre-stretch (with thinning the
        substrate's natural piece is its bonded plan shrunk by λ: it weighs less at larger λ)."""
        return float(self.nodal_masses().sum())

    def potential(self, u) -> float:
        """g Σ m_a u_z,a [J]: the weight's potential against the flat mesh, whatever ``scale``."""
        return self.g * float(self.nodal_masses() @ u)

    def energy(self, u) -> float:
        return self.scale * self.potential(u)

    def residual(self, u) -> np.ndarray:
        return self.scale * self.g * self.nodal_masses()


def build_gravity(disc, hyper, densities: dict, g: float, radius: float, modulus: float,
                  L: float) -> list:  # fmt: skip
    """The gravity effect's terms: the weight and the mount that carries it.

    The mount's stiffness is 1e3 μ L (μ the substrate's shear modulus): its give under the
    weight of the reference cross is below 1e-7 of L, while its column's entries in the tangent
    stay within a few orders of the sheet's own.
    """
    weight = Gravity(disc, densities, hyper, g=g)
    nodes = patch_nodes(disc, (0.0, 0.0), radius)
    mount = HeightSpring(3 * nodes + 2, volume_shares(disc, nodes), 1e3 * modulus * L, disc.ndof,
                         name="mount", supports=True)  # fmt: skip
    return [weight, mount]
