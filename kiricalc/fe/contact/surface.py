"""The contact surface beside the kirigami's edges over bare substrate: a grid of sample points
per kirigami corner and edge band, cut into triangles.

Per kirigami corner (top and bottom of a trilayer) and per band in the simulated part
(:func:`kiricalc.fe.edges.edge_bands`: the cross's eighth holds one, the +x arm's side y > 0; an
outline pattern one per run of its edges) the surface is a grid: rows across the edge, each
following the outline from the kirigami's far face down its side to the corner and out along the
bare surface, cut into triangles between neighbouring rows. Every grid point is a slave, every
triangle a master (:mod:`kiricalc.fe.contact.search`). The points are sampled with the elements'
own shape functions, so the surface is piecewise flat between them: their spacing is the
contact's resolution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..overlap import stack_corners, substrate_thickness

__all__ = ["ContactSurface", "graded"]


def graded(length, first, ratio):
    """0, then points to ``length`` spaced ``first``, ``first``·ratio, ...; the last stretched to
    fit.

    >>> graded(1.0, 0.25, 2.0)
    array([0.  , 0.25, 1.  ])
    """
    steps = [first]
    while sum(steps) + steps[-1] * ratio < length * (1 - 1e-9):
        steps.append(steps[-1] * ratio)
    x = np.r_[0.0, np.cumsum(steps)]
    x[-1] = length
    return x


@dataclass
class ContactSurface:
    """The sampled surface: its points, triangles and the topology the search needs.

    Attributes
    ----------
    P : (3, n) the points' reference positions [m]
    M : (n, nodes) sparse, the probes: positions x = P + (M U)ᵀ for nodal displacements U
    Mx : (3n, ndof) sparse, M per component (x = P + Mx u, interleaved)
    triangles : (T, 3) point indices of the masters
    sign : (T,) the side of each triangle's normal that faces the void
    outline_index : (n,) each point's index along its outline (neighbourhoods count samples)
    row_start : (T,) the first point of each triangle's row
    edges, edge_triangles, edge_far : the interior edges, their two triangles and each
        triangle's corner off the edge
    samples : points along one outline
    area : (n,) the area each point stands for [m²]
    t_s : the substrate's thickness as the mesh holds it [m]
    spacing : the outline's finest sample spacing (at the corner) [m]
    """

    P: np.ndarray
    M: object
    Mx: object
    triangles: np.ndarray
    sign: np.ndarray
    outline_index: np.ndarray
    row_start: np.ndarray
    edges: np.ndarray
    edge_triangles: np.ndarray
    edge_far: np.ndarray
    samples: int
    area: np.ndarray
    t_s: float
    spacing: float

    @classmethod
    def build(cls, disc, bands, layers, spacing=0.01, ratio=1.25):
        """The surface beside the ``bands`` (:func:`kiricalc.fe.edges.edge_bands`) on ``disc``:
        each band's ``rows`` rows along its contact stretch, the outline sampled
        ``spacing``·t_s apart at the corner and ``ratio`` times further per sample away from it
        (the crease is finest at the corner). A row reaches the band's width out over the bare
        substrate, or less where the band has less room."""
        t_s = substrate_thickness(layers)
        eps = 1e-7 * max(float(np.abs(b.points).max()) for b in bands)
        grids, points, step = [], [], spacing * t_s
        # every outline has as many samples (the search works on strips of equal size): the
        # widest band's, each narrower band's outline scaled down to its width
        widest = max(b.width for b in bands)
        offset = 0
        for band in bands:
            ss = np.linspace(*band.contact, band.rows)
            xy, _, normal = band.at(ss)
            fit = np.minimum(1.0, band.room(ss) / band.width) * (band.width / widest)
            for near, far in stack_corners(layers):
                inward = np.sign(far - near)
                t_k = abs(far - near)
                # the outline's arc length: −t_k at the far face, 0 at the corner, out at the end
                s_side = -graded(t_k, step, ratio)[::-1]
                s_bare = graded(widest, step, ratio)[1:]
                s = np.r_[s_side, s_bare]
                # each row's offsets from the edge toward the bare substrate
                o = np.r_[np.full(s_side.size, -eps), s_bare][None, :] * np.where(
                    np.arange(s.size) < s_side.size, 1.0, fit[:, None]
                )
                z = np.r_[near - inward * s_side, np.full(s_bare.size, near - inward * eps)]
                z[0] -= inward * eps  # the far face itself, just inside
                X = np.empty((3, ss.size, s.size))
                X[0] = xy[:, 0, None] + o * normal[:, 0, None]
                X[1] = xy[:, 1, None] + o * normal[:, 1, None]
                X[2] = z[None, :]
                # sample areas: trapezoid weights along the edge times along each row's outline
                ds = np.gradient(ss) if ss.size > 1 else np.ones(1)
                row_s = np.where(s > 0, s[None, :] * fit[:, None], s[None, :])
                area = ds[:, None] * np.gradient(row_s, axis=1)
                grids.append(dict(offset=offset, X=X, s=s, area=area,
                                  void=np.array([0.0, 0.0, inward])))  # fmt: skip
                offset += X.shape[1] * X.shape[2]
                points.append(X.reshape(3, -1))
        P = np.hstack(points)
        M = disc.probes(P)
        from scipy.sparse import eye, kron

        topology = _triangulate(grids)
        return cls(P, M, kron(M, eye(3), format="csr"), *topology, t_s=t_s, spacing=step)

    def positions(self, u) -> np.ndarray:
        """The points' positions at the state ``u`` (3, n) [m]."""
        return self.P + (self.M @ u.reshape(-1, 3)).T

    def planes(self, x):
        """The triangles' corners A, B, C (3, T each) at positions ``x`` and their unit normals
        toward the void."""
        T = self.triangles
        A, B, C = x[:, T[:, 0]], x[:, T[:, 1]], x[:, T[:, 2]]
        n = np.cross(B - A, C - A, axis=0)
        size = np.linalg.norm(n, axis=0)
        return A, B, C, n / np.where(size > 0, size, 1.0) * self.sign


def _triangulate(grids):
    """Master triangles of every grid (point indices), their void sides, each point's index along
    its outline, each triangle's row start, the interior edges, the samples per outline and the
    points' areas."""
    tris, base, sign = [], [], []
    for g in grids:
        na, ns = g["X"].shape[1:]
        idx = g["offset"] + np.arange(na * ns).reshape(na, ns)
        a, b = idx[:-1, :-1], idx[:-1, 1:]  # row j: outline points i, i+1
        c, d = idx[1:, 1:], idx[1:, :-1]  # row j+1
        t = np.concatenate(
            [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
        )
        tris.append(t)
        rows = np.repeat(np.arange(na - 1), ns - 1)
        base.append(np.tile(g["offset"] + rows * ns, 2))
        # the void's side of a triangle from its orientation in the flat reference state
        X = g["X"].reshape(3, -1)
        loc = t - g["offset"]
        n = np.cross(X[:, loc[:, 1]] - X[:, loc[:, 0]], X[:, loc[:, 2]] - X[:, loc[:, 0]], axis=0)
        bare = np.flatnonzero(g["s"][loc[:, 0] % ns] > 0)[0]
        sign.append(np.full(len(t), np.sign(n[:, bare] @ g["void"])))
    T = np.vstack(tris)
    outline_index = np.concatenate(
        [np.tile(np.arange(g["X"].shape[2], dtype=float), g["X"].shape[1]) for g in grids]
    )
    # the interior edges, each with its two triangles
    pairs = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    owner = np.tile(np.arange(len(T)), 3)
    key = np.sort(pairs, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, owner = key[order], owner[order]
    i = np.flatnonzero(np.all(key[1:] == key[:-1], axis=1))
    edges, edge_tris = key[i], np.c_[owner[i], owner[i + 1]]
    # each triangle's corner off the edge
    edge_far = T[edge_tris].sum(axis=2) - edges.sum(axis=1)[:, None]
    area = np.concatenate([g["area"].ravel() for g in grids])
    return (T, np.concatenate(sign), outline_index, np.concatenate(base), edges, edge_tris,
            edge_far, grids[0]["X"].shape[2], area)  # fmt: skip
