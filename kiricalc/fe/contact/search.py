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

    strips = _strips(surface)
    # faces: the slave's foot on the triangle's plane lies in the triangle
    centre = (A + B + C) / 3.0
    radius2 = np.max([np.sum((V - centre) ** 2, axis=0) for V in (A, B, C)], axis=0)
    # the strips' slaves (S, m, 3), each strip about its mean point: that keeps the round-off
    # of the candidates' products small
    P = np.moveaxis(x[:, strips.slaves], 0, -1)
    origin = P.mean(axis=1, keepdims=True)
    P = P - origin
    sl, tr = _face_candidates(
        strips, P, origin, A, B, C, n, reach, deepest, surface.outline_index[T], exclusion
    )
    p = x[:, sl]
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
    sl_e, ed = _edge_candidates(
        strips, P, origin, x, A, n, t1, t2, E, surface.outline_index[E], exclusion
    )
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


@dataclass
class _Strips:
    """The surface by strips (the triangles between two neighbouring rows): each strip's
    triangles (S, t) and candidate slaves, its two rows' points (S, m), and each triangle's
    strip and place in it."""

    triangles: np.ndarray
    slaves: np.ndarray
    strip: np.ndarray
    place: np.ndarray
    index: np.ndarray  # each point's index along its outline


def _strips(surface) -> _Strips:
    cached = getattr(surface, "_strips", None)
    if cached is not None:
        return cached
    bases, strip = np.unique(surface.row_start, return_inverse=True)
    order = np.lexsort((np.arange(len(strip)), strip))
    counts = np.bincount(strip)
    if not np.all(counts == counts[0]):
        raise ValueError("contact surface: every strip must hold as many triangles")
    triangles = order.reshape(len(bases), counts[0])
    place = np.empty(len(strip), dtype=int)
    place[triangles] = np.arange(counts[0])[None, :]
    slaves = bases[:, None] + np.arange(2 * surface.samples)[None, :]
    out = _Strips(triangles, slaves, strip, place, surface.outline_index)
    surface._strips = out
    return out


def _excluded(lo, hi, index, exclusion):
    """Whether a part of the outline between the indices lo and hi along it lies wholly within
    ``exclusion`` samples of a slave at ``index`` (with a margin above the foot's round-off):
    no foot on it can pair the slave."""
    return (lo > index - exclusion + 1e-6) & (hi < index + exclusion - 1e-6)


def _face_candidates(strips, P, origin, A, B, C, n, reach, deepest, corners, exclusion):
    """(slave, triangle) pairs that the face test might keep, in the order of the exhaustive
    list (triangle, then slave: each triangle with the slaves of its strip).

    The test's quantities are affine in the slave's position p: its distance to the plane
    g = n·(p − A) and its foot's barycentric weights w₁ = α·(p − A), w₂ = β·(p − A) (α, β
    from the triangle's edges), so for all of a strip's pairs at once they are one matrix
    product. Kept: g within (−deepest, reach) and every weight above −10⁻⁹, each with a margin
    far above the product's round-off; the exact test follows on these. So does the outline's
    exclusion: a foot lies between its triangle's corners along the outline (``corners``,
    (T, 3) their indices along it), so a triangle whose corners all lie within ``exclusion``
    samples of the slave cannot pair it.
    """
    tri = strips.triangles
    a = np.moveaxis(A[:, tri], 0, -1) - origin  # (S, t, 3)
    e1 = np.moveaxis(B[:, tri] - A[:, tri], 0, -1)
    e2 = np.moveaxis(C[:, tri] - A[:, tri], 0, -1)
    d11, d12, d22 = (e1 * e1).sum(-1), (e1 * e2).sum(-1), (e2 * e2).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = (d11 * d22 - d12**2)[..., None]
        alpha = (d22[..., None] * e1 - d12[..., None] * e2) / det
        beta = (d11[..., None] * e2 - d12[..., None] * e1) / det
    rows = np.stack([np.moveaxis(n[:, tri], 0, -1), alpha, beta], axis=2)  # (S, t, 3, 3)
    S, t = tri.shape
    Y = (rows.reshape(S, 3 * t, 3) @ np.swapaxes(P, 1, 2)).reshape(S, t, 3, -1)
    Y = Y - np.einsum("stkj,stj->stk", rows, a)[..., None]
    g, w1, w2 = Y[:, :, 0], Y[:, :, 1], Y[:, :, 2]
    slack = 1e-9 * max(float(np.max(np.abs(P))), 1e-300)
    index = strips.index[strips.slaves][:, None, :]  # (S, 1, m)
    lo = corners.min(axis=1)[tri][:, :, None]
    hi = corners.max(axis=1)[tri][:, :, None]
    inside = _excluded(lo, hi, index, exclusion)
    w_min = -1e-9 - 1e-7
    keep = (
        ~inside
        & (g < reach + slack)
        & (g > -deepest - slack)
        & (w1 >= w_min)
        & (w2 >= w_min)
        & (1.0 - w1 - w2 >= w_min)
    )
    s, k, m = np.nonzero(keep)
    tr, sl = tri[s, k], strips.slaves[s, m]
    order = np.lexsort((sl, tr))
    return sl[order], tr[order]


def _edge_candidates(strips, P, origin, x, A, n, t1, t2, E, ends, exclusion):
    """(slave, edge) pairs that the edge test might keep, in the order of the exhaustive list
    (edge, then the slaves of its first triangle's strip): the slave behind both faces' planes
    (t1, t2 the edges' triangles), its nearest point on the edge's line between the ends E
    (edges, 2), and more than ``exclusion`` samples from the edge along the outline (``ends``:
    the ends' indices along it); each with a margin far above round-off. P, origin: the
    strips' slaves about their strips' origins, as for :func:`_face_candidates`."""
    strip = strips.strip[t1]
    o = origin[strip, 0].T  # (3, edges)
    xa = x[:, E[:, 0]] - o
    d = x[:, E[:, 1]] - o - xa
    rows = np.stack([n[:, t1].T, n[:, t2].T, (d / np.sum(d * d, axis=0)).T], axis=1)  # (e, 3, 3)
    base = np.stack([A[:, t1] - o, A[:, t2] - o, xa], axis=1).T  # (e, 3, 3)
    Y = rows @ np.swapaxes(P[strip], 1, 2) - np.einsum("ekj,ekj->ek", rows, base)[..., None]
    g1, g2, tau = Y[:, 0], Y[:, 1], Y[:, 2]
    slack = 1e-9 * max(float(np.max(np.abs(P))) if P.size else 0.0, 1e-300)
    slaves = strips.slaves[strip]  # (edges, m)
    index = strips.index[slaves]
    inside = _excluded(ends.min(axis=1)[:, None], ends.max(axis=1)[:, None], index, exclusion)
    keep = ~inside & (g1 < slack) & (g2 < slack) & (tau >= -1e-7) & (tau <= 1.0 + 1e-7)
    e, m = np.nonzero(keep)
    return slaves[e, m], e
