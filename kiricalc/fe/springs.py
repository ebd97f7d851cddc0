"""A stiff spring on the mean height of a patch of nodes: the mount that carries a sheet's
weight (:mod:`kiricalc.fe.gravity`) and the actuator that pushes it through
(:mod:`kiricalc.fe.snap`).

Holding a single node spreads nothing: the whole force enters the sheet there, a point load
whose local dent has no limit under mesh refinement (and which folds the soft substrate under
it before the sheet snaps). The spring ½ k (c − δ)² acts on the mean vertical displacement
c = Σ w_a u_z,a of a patch instead, with w_a each node's share ∫φ_a dV of the patch's volume
(Σ w_a = 1): its force spreads over the patch like a uniform body force, and c is the patch's
mean height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HeightSpring", "patch_nodes", "volume_shares"]


def patch_nodes(disc, centre_xy, radius: float) -> np.ndarray:
    """The nodes within ``radius`` [m] of the vertical line through ``centre_xy`` (x, y) [m],
    through the whole stack."""
    r = np.hypot(disc.nodes[0] - centre_xy[0], disc.nodes[1] - centre_xy[1])
    nodes = np.flatnonzero(r <= radius * (1.0 + 1e-9))
    if len(nodes) == 0:
        x, y = centre_xy
        raise ValueError(f"no node lies within {radius:g} m of ({x:g}, {y:g})")
    return nodes


def volume_shares(disc, nodes) -> np.ndarray:
    """Each node's share of the mesh volume, ∫φ_a dV [m³], normalised to sum 1 over ``nodes``
    (equal shares where a node has none of its own: a 10-node tetrahedron's vertices)."""
    share = disc.node_volumes()[nodes]
    if not np.all(share > 0):
        share = np.ones(len(nodes))
    return share / share.sum()


@dataclass
class HeightSpring:
    """½ k (c − target)² with c = Σ w_a u_z,a over the patch (an energy term with a rank-one
    tangent).

    dofs : the patch's z dofs; weights : w_a (Σ w_a = 1); stiffness : k [N/m]; ndof : the
    length of a dof vector; target : δ [m]; supports : whether it holds the sheet up (the
    constraints then leave the centre free in z)
    """

    dofs: np.ndarray
    weights: np.ndarray
    stiffness: float
    ndof: int
    target: float = 0.0
    name: str = "height spring"
    supports: bool = False

    def mean_displacement(self, u) -> float:
        """c = Σ w_a u_z,a [m]."""
        return float(self.weights @ u[self.dofs])

    def force(self, u) -> float:
        """The force the spring puts on the sheet, upward positive [N]."""
        return -self.stiffness * (self.mean_displacement(u) - self.target)

    def energy(self, u) -> float:
        g = self.mean_displacement(u) - self.target
        return 0.5 * self.stiffness * g * g

    def residual(self, u) -> np.ndarray:
        r = np.zeros(self.ndof)
        r[self.dofs] = -self.force(u) * self.weights
        return r

    def sparse_tangent(self, u):
        from scipy.sparse import coo_matrix

        n = len(self.dofs)
        rows, cols = np.repeat(self.dofs, n), np.tile(self.dofs, n)
        vals = self.stiffness * np.outer(self.weights, self.weights).ravel()
        K = coo_matrix((vals, (rows, cols)), shape=(self.ndof, self.ndof)).tocsr()
        return self.residual(u), K
