"""The mirror planes of the simulated part as constraints: the map of dofs to unknowns."""

from __future__ import annotations

import numpy as np

__all__ = ["mirror_constraints"]


def mirror_constraints(disc, lmesh, model: str, angle: float | None = None,
                       hold_centre: bool = True):  # fmt: skip
    """The dof -> unknown map of the model's mirror planes, with no rigid motion left, and the
    dofs' weights on their unknowns (None: all 1).

    Eighth: u_y = 0 on y = 0 and u_x = u_y (a tie) on x = y. Sector: u_y = 0 on y = 0 and, on
    the plane at ``angle`` to the x axis, no displacement across it: u_x = cos α·s and
    u_y = sin α·s with one unknown s (a weighted tie). Quarter: u_x = 0 on x = 0 and u_y = 0
    on y = 0. Half (y >= 0): u_y = 0 on y = 0 and u_x = 0 on the centre line. Full: the
    centre line held in plane and one axis node held in y. In all five the centre of the
    substrate's mid-plane is held in z, unless ``hold_centre`` is False (a term then holds
    the sheet vertically: the gravity effect's mount).
    """
    from .solve import dof_index

    X = disc.nodes
    L = np.ptp(X[0]) + np.ptp(X[1])
    tol = 1e-9 * L
    fixed = np.zeros((disc.n_nodes, 3), dtype=bool)
    on_x0 = np.abs(X[0]) < tol
    on_y0 = np.abs(X[1]) < tol
    if model == "sector":
        on_diagonal = np.abs(-np.sin(angle) * X[0] + np.cos(angle) * X[1]) < tol
    else:
        on_diagonal = np.abs(X[0] - X[1]) < tol
    centre = np.flatnonzero(on_x0 & on_y0 & (np.abs(X[2] - lmesh.substrate_mid) < tol))
    if len(centre) != 1:
        raise RuntimeError("the mesh has no node at the centre of the substrate's mid-plane")
    tie = np.zeros(disc.n_nodes, dtype=bool)
    if model in ("eighth", "sector"):
        fixed[on_y0, 1] = True
        fixed[on_x0 & on_y0, 0] = True  # on both planes: u_x = u_y = 0
        tie = on_diagonal & ~on_y0
    elif model == "quarter":
        fixed[on_x0, 0] = True
        fixed[on_y0, 1] = True
    elif model == "half":
        # the plane y = 0 holds y and the spins about x and z; the centre line x = y = 0
        # (through the stack) holds x and the spin about y
        fixed[on_y0, 1] = True
        fixed[on_x0 & on_y0, 0] = True
    else:
        line = on_x0 & on_y0
        fixed[line, 0] = True
        fixed[line, 1] = True
        axis = np.flatnonzero(on_y0 & (X[0] > tol) & (np.abs(X[2] - lmesh.substrate_mid) < tol))
        fixed[axis[np.argmax(X[0, axis])], 1] = True  # no spin about z
    fixed[centre, 2] = hold_centre
    fixed[tie, 1] = True  # numbered below as its node's u_x
    index = dof_index(~fixed.ravel()).reshape(-1, 3)
    index[tie, 1] = index[tie, 0]
    weights = None
    if model == "sector" and abs(angle - 0.5 * np.pi) < 1e-15:
        # the far plane is x = 0: u_x = 0 there, no tie (cos α would be round-off, not 0)
        fixed[tie, 1] = False
        fixed[tie, 0] = True
        index = dof_index(~fixed.ravel())
    elif model == "sector" and abs(angle - 0.25 * np.pi) > 1e-15:
        weights = np.ones((disc.n_nodes, 3))
        weights[tie, 0] = np.cos(angle)
        weights[tie, 1] = np.sin(angle)
        weights = weights.ravel()
    return index.ravel(), weights
