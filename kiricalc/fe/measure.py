"""Measuring a solved state: its heights, its energy by layer, its sign, whether it is a
minimum, and whether its bare substrate folds through the kirigami (the cross)."""

from __future__ import annotations

import numpy as np

from .overlap import check_edges
from .results import LamResult

__all__ = ["axis_nodes", "measure_state"]


def axis_nodes(disc, lmesh, L):
    """The substrate mid-surface's centre node and the one farthest out on the x axis."""
    mid = np.abs(disc.nodes[2] - lmesh.substrate_mid) < 1e-9 * L
    centre = int(
        np.flatnonzero(
            mid & (np.abs(disc.nodes[0]) < 1e-9 * L) & (np.abs(disc.nodes[1]) < 1e-9 * L)
        )[0]
    )
    on_axis = np.flatnonzero(mid & (np.abs(disc.nodes[1]) < 1e-9 * L))
    return mid, centre, int(on_axis[np.argmax(disc.nodes[0, on_axis])])


def measure_state(built, lam: float, u, iterations: int, hl_closed_form: float, nodes=None):
    """The :class:`~kiricalc.fe.results.LamResult` of the state ``u`` of the model ``built``
    (:func:`kiricalc.fe.build.build_model`) at ``lam``, beside the closed form's H/L there.

    ``nodes`` are :func:`axis_nodes`' (mid-surface mask, centre, axis end), found when None.
    The sign is read along the x axis: "positive" when the mid-surface's node farthest out on
    it stands above the centre. The tangent's inertia says whether the state is a minimum (an
    equilibrium may be a saddle, e.g. past a symmetry-breaking bifurcation).
    """
    disc, pattern = built.disc, built.pattern
    L = float(pattern.L)
    mid, centre, axis_end = axis_nodes(disc, built.lmesh, L) if nodes is None else nodes
    x = disc.nodes + u.reshape(-1, 3).T
    H_nodes = float(np.ptp(x[2]))
    H_mid = float(np.ptp(x[2][mid]))
    rise = float(x[2][axis_end] - x[2][centre])
    buckled = H_mid > 0.5 * built.thickness
    state = "positive" if rise > 0 else "negative"
    by_layer = built.hyper.energy_by_layer(u)
    total = sum(by_layer.values())
    negative = built.problem.inertia(u)
    edges = check_edges(disc, u, pattern, built.layers)
    weight = built.weight
    return LamResult(
        lam,
        H_mid / L,
        H_nodes / L,
        H_mid,
        H_nodes,
        total,
        total * pattern.copies,
        by_layer,
        hl_closed_form,
        (H_mid / L) / hl_closed_form if hl_closed_form > 0 else None,
        iterations,
        bool(buckled),
        state if buckled else "flat",
        negative,
        None if negative is None else negative == 0,
        None if edges is None else edges.overlap,
        None if edges is None else edges.fold_depth,
        None if weight is None else weight.potential(u) * pattern.copies,
        None if weight is None else weight.mass() * pattern.copies,
        built.problem.linear.factorizations,
    )
