"""Which slave touches which part of the contact surface: the pairs of a state.

A slave (a grid point) is in contact when it lies behind the surface (on the material's side
of a triangle, its foot inside the triangle), or behind both faces of an edge where the surface
bends toward the void (its nearest surface point is then on the edge). Points fewer than
``exclusion`` samples apart along the outline do not touch each other: the fold's tip, where
the surface turns sharply and meets itself continuously, is left to the elements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Pairs", "foot", "plane_gaps", "find_pairs"]


@dataclass
class Pairs:
    """Contacts, one a row.

    slave : (m,) point indices; masters : (m, 3) the points whose combination is the foot (an
    edge's: its two ends and the first again); weights : (m, 3) the foot's weights on them;
    normal : (m, 3) unit vectors from the slave toward its foot's outside; gap : (m,) signed
    distance (< 0: behind); triangle : (m,) the triangle a frozen pairing keeps (an edge's:
    its nearer face), or None
    """

    slave: np.ndarray
    masters: np.ndarray
    weights: np.ndarray
    normal: np.ndarray
    gap: np.ndarray
    triangle: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.slave)

    def take(self, keep) -> "Pairs":
        """The pairs at ``keep`` (a mask or indices)."""
        tri = None if self.triangle is None else self.triangle[keep]
        return Pairs(self.slave[keep], self.masters[keep], self.weights[keep],
                     self.normal[keep], self.gap[keep], tri)  # fmt: skip

    @classmethod
    def none(cls) -> "Pairs":
        return cls(np.zeros(0, dtype=int), np.zeros((0, 3), dtype=int), np.zeros((0, 3)),
                   np.zeros((0, 3)), np.zeros(0))  # fmt: skip


def foot(p, a, e1, e2, n):
    """Points p over the planes through a spanned by e1, e2 with unit normals n (all (3, m)):
    their gaps n·(p − a) and their feet's barycentric weights (m, 3), unclamped."""
    g = np.einsum("ij,ij->j", n, p - a)
    q = p - a - g * n
    d11, d12, d22 = (e1 * e1).sum(0), (e1 * e2).sum(0), (e2 * e2).sum(0)
    q1, q2 = (q * e1).sum(0), (q * e2).sum(0)
    det = d11 * d22 - d12**2
    w1 = (d22 * q1 - d12 * q2) / det
    w2 = (d11 * q2 - d12 * q1) / det
    return g, np.stack([1.0 - w1 - w2, w1, w2], 1)


def plane_gaps(surface, u, slave, triangle):
    """Each slave's gap to its triangle's plane at ``u``, its foot's weights there (unclamped)
    and the plane's unit normal toward the void (3, m)."""
    x = surface.positions(u)
    A, B, C, n = surface.planes(x)
    n = n[:, triangle]
    g, W = foot(x[:, slave], A[:, triangle], B[:, triangle] - A[:, triangle],
                C[:, triangle] - A[:, triangle], n)  # fmt: skip
    return g, W, n


def find_pairs(surface, u, *, reach=0.0, deepest=np.inf, exclusion=6.0) -> Pairs:
    """The pairing at ``u``: each slave behind the surface (or within ``reach`` [m] in front of
    it, when no part of the surface has it behind), no deeper than ``deepest`` [m], with its
    nearest foot, more than ``exclusion`` samples from it along the outline; with each pair's
    triangle."""
    x = surface.positions(u)
    A, B, C, n = surface.planes(x)
    T = surface.triangles
    ns = surface.samples

    def candidates(base):
        # the slaves of a strip's two rows
        sl = (base[:, None] + np.arange(2 * ns)[None, :]).ravel()
        return sl, np.repeat(np.arange(len(base)), 2 * ns)

    # faces: the slave's foot on the triangle's plane lies in the triangle
    sl, tr = candidates(surface.row_start)
    p = x[:, sl]
    centre = (A + B + C) / 3.0
    radius2 = np.max([np.sum((V - centre) ** 2, axis=0) for V in (A, B, C)], axis=0)
    rel = p - centre[:, tr]
    g = np.einsum("ij,ij->j", n[:, tr], rel)  # the plane passes through the centroid
    # a foot inside the triangle lies within its vertices' largest distance from the centroid:
    # the in-plane distance |p − centre|² − g² rules most candidates out before foot()
    near = (
        (g < reach)
        & (g > -deepest)
        & (np.einsum("ij,ij->j", rel, rel) - g * g <= radius2[tr] * (1.0 + 1e-6))
    )
    sl, tr, p = sl[near], tr[near], p[:, near]
    g, W = foot(p, A[:, tr], B[:, tr] - A[:, tr], C[:, tr] - A[:, tr], n[:, tr])
    ok = W.min(axis=1) >= -1e-9
    face = Pairs(sl[ok], T[tr[ok]], W[ok], n[:, tr[ok]].T, g[ok], tr[ok])

    # edges where the surface bends toward the void: behind both planes a slave's nearest
    # surface point is on the edge itself, which no face's foot reaches
    E, ET = surface.edges, surface.edge_triangles
    t1, t2 = ET[:, 0], ET[:, 1]
    reflex = np.einsum("ij,ij->j", n[:, t1], x[:, surface.edge_far[:, 1]] - A[:, t1]) > 0
    E, t1, t2, F = E[reflex], t1[reflex], t2[reflex], surface.edge_far[reflex]
    sl_e, ed = candidates(surface.row_start[t1])
    p = x[:, sl_e]
    g1 = np.einsum("ij,ij->j", n[:, t1[ed]], p - A[:, t1[ed]])
    g2 = np.einsum("ij,ij->j", n[:, t2[ed]], p - A[:, t2[ed]])
    behind = (g1 < 0) & (g2 < 0)
    # a frozen edge pair keeps the face whose plane is nearer
    nearer = np.where(g1 >= g2, t1[ed], t2[ed])
    sl_e, ed, p, nearer = sl_e[behind], ed[behind], p[:, behind], nearer[behind]
    xa, xb = x[:, E[ed, 0]], x[:, E[ed, 1]]
    d = xb - xa
    tau = np.einsum("ij,ij->j", p - xa, d) / np.einsum("ij,ij->j", d, d)
    c = xa + tau * d
    dist = np.linalg.norm(p - c, axis=0)
    # and the foot on neither face: from the edge the slave lies off both faces' sides
    off = np.ones(len(ed), dtype=bool)
    for k in (0, 1):
        f = x[:, F[ed, k]] - xa
        m = f - np.einsum("ij,ij->j", f, d) / np.einsum("ij,ij->j", d, d) * d
        off &= np.einsum("ij,ij->j", p - c, m) <= 0
    ok = (tau >= 0) & (tau <= 1) & (dist < deepest) & (dist > 0) & off
    sl_e, ed, tau, c, p, dist = sl_e[ok], ed[ok], tau[ok], c[:, ok], p[:, ok], dist[ok]
    edge = Pairs(sl_e, np.c_[E[ed], E[ed, 0]], np.c_[1.0 - tau, tau, np.zeros_like(tau)],
                 ((c - p) / dist).T, -dist, nearer[ok])  # fmt: skip

    fields = ("slave", "masters", "weights", "normal", "gap", "triangle")
    both = Pairs(*(np.concatenate([getattr(face, k), getattr(edge, k)]) for k in fields))
    # a surface may turn sharply within a few samples (the fold's tip) without touching
    # itself: the foot must lie more than ``exclusion`` samples from the slave along the
    # outline, and never on the slave's own triangles
    index = surface.outline_index
    i_foot = np.einsum("ij,ij->i", both.weights, index[both.masters])
    far = ~np.any(both.masters == both.slave[:, None], axis=1) & (
        np.abs(i_foot - index[both.slave]) > exclusion
    )
    both = both.take(far)
    # one contact per slave: its nearest surface point among those it is behind, else
    # (within reach) the nearest in front of it
    g = both.gap
    both = both.take(np.lexsort((np.where(g < 0, -g, 1.0 + g), both.slave)))
    sl = both.slave
    first = np.r_[True, sl[1:] != sl[:-1]] if len(sl) else np.zeros(0, dtype=bool)
    return both.take(first)
