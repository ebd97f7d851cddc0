"""Contact of the bare substrate's surface with itself and with the kirigami's edge.

Beside a kirigami arm's long side the bare substrate's surface folds into a crease under
the arm's edge (docs/fe.md); without contact a fine mesh lets the fold's lip pass through
the kirigami's side face and through the surface beside it (:mod:`kiricalc.fe.overlap`).
This term forbids that with a penalty on the surfaces themselves, sampled with the elements'
own shape functions.

Per kirigami corner (top and bottom of a trilayer) and per arm's long side in the simulated part
(the eighth holds one: the +x arm's side y > 0; the quarter two, the whole cross eight) the
contact surface is a grid: rows across the side, each following the outline from the kirigami's far
face
down its side to the corner and out along the bare surface, cut into triangles between
neighbouring rows. Every grid point is a slave, every triangle a master; a slave behind a
triangle (on the material's side of it, its foot inside the triangle) is pushed out with
the energy ½ k A g², g < 0 its gap and A the area it stands for. Points fewer than
``exclusion`` samples apart along the outline do not touch each other: the fold's tip, where
the surface turns sharply and meets itself continuously, is left to the elements. The sampled
surface is piecewise flat
between grid points, so its spacing is the contact's resolution.

The gap's derivative is exact for a fixed pairing (the foot's sliding and the normal's
turning drop out at the foot), so the energy and the residual agree. The tangent of a frozen
pairing (below) is exact too, k A (∇g ∇gᵀ + g ∂²g); a pairing found afresh gets only the
Gauss-Newton part.

Where a slave's pairing changes the energy jumps, and near the fold's tip such a change can
pair a point with a surface it is already far behind: no step along a Newton direction then
lowers the energy (docs/fe.md). So Newton works on a frozen pairing (:meth:`EdgeContact.freeze`):
each slave keeps its triangle, or for an edge the nearer of its two faces, and its gap to that
triangle's plane, which is smooth in the state. Once Newton converges the pairing is found
afresh at the converged state, and the state counts only if the residual is still below
tolerance with it (:func:`kiricalc.fe.solve.newton`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .overlap import _corners, arm_geometry

__all__ = ["EdgeContact"]


def _graded(length, first, ratio):
    """0, then points to ``length`` spaced ``first``, ``first``·ratio, ...; the last stretched to
    fit.

    >>> _graded(1.0, 0.25, 2.0)
    array([0.  , 0.25, 1.  ])
    """
    steps = [first]
    while sum(steps) + steps[-1] * ratio < length * (1 - 1e-9):
        steps.append(steps[-1] * ratio)
    x = np.r_[0.0, np.cumsum(steps)]
    x[-1] = length
    return x


def _arm_sides(model):
    """The long sides of the arms that the simulated part holds, as (quarter turns about z of the
    +x arm, side: +1 for y > 0 before the turn, −1 for y < 0).

    >>> _arm_sides("eighth"), _arm_sides("quarter")
    ([(0, 1.0)], [(0, 1.0), (1, -1.0)])
    """
    if model == "eighth":
        return [(0, 1.0)]
    if model == "quarter":
        # the +x arm's side y > 0 and the +y arm's side x > 0 (the +x arm's y < 0 turned by 90°)
        return [(0, 1.0), (1, -1.0)]
    return [(turns, side) for turns in range(4) for side in (1.0, -1.0)]


def _foot(p, a, e1, e2, n):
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


@dataclass
class EdgeContact:
    """The penalty contact term (see the module's text); an energy term of a Problem.

    Parameters
    ----------
    disc : the Discretisation
    pattern : the cross (another pattern has no such edges: the term is then empty)
    layers : the stack's LayerSpecs bottom up, with their mesh thicknesses
    modulus : a shear modulus [Pa] that scales the penalty (the substrate's)
    stiffness : penalty k = stiffness · modulus / spacing, the outline's finest sample spacing
        (a contact pressure p leaves a penetration of about p·spacing/(stiffness·modulus))
    along : grid rows along the arm
    spacing : the outline's sample spacing at the corner, as a fraction of the substrate's
        thickness; it grows by ``ratio`` per sample away from the corner, up the side face
        and out along the bare surface, since the crease is finest at the corner
    exclusion : how many samples along the outline from a slave its foot must lie
    reach : a frozen pairing also holds the slaves up to ``reach`` finest spacings in front of
        the surface, so that a contact about to close during a solve is already paired
    hysteresis : how far (in a triangle's barycentric coordinates) a slave's foot may leave its
        frozen triangle before a new pairing hands the slave to another (:meth:`freeze`)
    """

    disc: object
    pattern: object
    layers: list
    modulus: float
    stiffness: float = 10.0
    along: int = 25
    spacing: float = 0.01
    ratio: float = 1.25
    exclusion: float = 6.0
    reach: float = 1.0
    hysteresis: float = 0.5
    name: str = "edge contact"
    active: int = field(default=0, init=False)
    _last: object = field(default=None, init=False, repr=False)
    _frozen: object = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self._grids = []
        if self.pattern.name != "cross":
            self.k, self._area = 0.0, np.zeros(0)  # no surface: an empty term
            return
        half_w, tip, a, t_s = arm_geometry(self.pattern, self.layers)
        eps = 1e-7 * self.pattern.L
        out = min(2.0 * t_s, 0.4 * (tip - half_w))
        # along the arm from where the bare band beside it clears the mirror plane x = y to
        # where it still clears the substrate's edge x + y = a
        x0, x1 = half_w + out, min(tip, a - half_w - 1.25 * out)
        xs = np.linspace(x0, x1, self.along)
        points, spacing = [], self.spacing * t_s
        for turns, sy in _arm_sides(self.pattern.model):
            for near, far in _corners(self.layers):
                inward = np.sign(far - near)
                t_k = abs(far - near)
                # the outline's arc length: −t_k at the far face, 0 at the corner, out at the end
                s_side = -_graded(t_k, spacing, self.ratio)[::-1]
                s_bare = _graded(out, spacing, self.ratio)[1:]
                s = np.r_[s_side, s_bare]
                y = np.r_[np.full(s_side.size, half_w - eps), half_w + s_bare]
                z = np.r_[near - inward * s_side, np.full(s_bare.size, near - inward * eps)]
                z[0] -= inward * eps  # the far face itself, just inside
                ns = len(s)
                X = np.empty((3, self.along, ns))
                c, sn = np.cos(0.5 * np.pi * turns), np.sin(0.5 * np.pi * turns)
                X[0] = c * xs[:, None] - sn * sy * y[None, :]
                X[1] = sn * xs[:, None] + c * sy * y[None, :]
                X[2] = z[None, :]
                # sample areas: trapezoid weights along the arm times along the outline
                wx = np.gradient(xs) if self.along > 1 else np.ones(1)
                ws = np.gradient(s)
                grid = dict(
                    offset=sum(g["X"].shape[1] * g["X"].shape[2] for g in self._grids),
                    X=X,
                    s=s,
                    area=wx[:, None] * ws[None, :],
                    void=np.array([0.0, 0.0, inward]),
                )
                self._grids.append(grid)
                points.append(X.reshape(3, -1))
        P = np.hstack(points)
        self._P = P
        self._M = self.disc.probes(P)  # (points, nodes): x = P + M U
        from scipy.sparse import eye, kron

        self._Mx = kron(self._M, eye(3), format="csr")  # the same per component: x = P + Mx u
        self.k = self.stiffness * self.modulus / spacing
        self._gmax = 0.5 * t_s
        self._t_s = t_s
        self._triangles()

    def _triangles(self):
        """Master triangles of every grid (point indices), their void sides and interior edges."""
        tris, base, sign = [], [], []
        for g in self._grids:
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
            n = np.cross(
                X[:, loc[:, 1]] - X[:, loc[:, 0]], X[:, loc[:, 2]] - X[:, loc[:, 0]], axis=0
            )
            bare = np.flatnonzero(g["s"][loc[:, 0] % ns] > 0)[0]
            sign.append(np.full(len(t), np.sign(n[:, bare] @ g["void"])))
        self._tri = np.vstack(tris)
        self._sign = np.concatenate(sign)
        # each point's index along its outline: neighbourhoods are counted in samples
        self._slave_i = np.concatenate(
            [np.tile(np.arange(g["X"].shape[2], dtype=float), g["X"].shape[1]) for g in self._grids]
        )
        self._base = np.concatenate(base)  # a triangle's row's first point
        # the interior edges, each with its two triangles
        T = self._tri
        pairs = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
        owner = np.tile(np.arange(len(T)), 3)
        key = np.sort(pairs, axis=1)
        order = np.lexsort((key[:, 1], key[:, 0]))
        key, owner = key[order], owner[order]
        same = np.all(key[1:] == key[:-1], axis=1)
        i = np.flatnonzero(same)
        self._edges = key[i]
        self._edge_tris = np.c_[owner[i], owner[i + 1]]
        # each triangle's corner off the edge
        self._edge_far = T[self._edge_tris].sum(axis=2) - self._edges.sum(axis=1)[:, None]
        self._ns = self._grids[0]["X"].shape[2]
        self._area = np.concatenate([g["area"].ravel() for g in self._grids])

    # -- the active pairs of a state -------------------------------------------------------

    def freeze(self, u):
        """Pair every slave that is behind the surface at ``u``, or within ``reach`` of it, with
        its triangle, until the next call; energy, residual and tangent then use that pairing.

        A slave keeps the triangle it had while its foot on that triangle's plane stays within
        ``hysteresis`` (in the triangle's own coordinates) of it: where the surface bends
        between two triangles a slave converged against one would otherwise be handed to the
        other and back, and the pairing would never settle.

        Returns whether the pairing changed (a new one always has).
        """
        self._last = None
        if not self._grids:
            self._frozen = None
            return False
        reach = self.reach * self.spacing * self._t_s
        sl, _, _, _, _, tri = self._find_pairs(u, reach=reach)
        changed = True
        if self._frozen is not None:
            old_sl, old_tri = self._frozen
            gap, W, _ = self._plane_gaps(u, old_sl, old_tri)
            kept = (gap < reach) & (W.min(axis=1) >= -self.hysteresis)
            fresh = ~np.isin(sl, old_sl[kept])
            changed = not (kept.all() and not fresh.any())
            sl = np.concatenate([old_sl[kept], sl[fresh]])
            tri = np.concatenate([old_tri[kept], tri[fresh]])
        self._frozen = (sl, tri)
        self._frozen_at = self._grid_positions(u)
        return changed

    def _grid_positions(self, u):
        return self._P + (self._M @ u.reshape(-1, 3)).T

    def stale(self, u) -> bool:
        """Whether the pairing must be found again at ``u``: there is none, or some grid point has
        moved by more than a quarter of ``reach`` since it was frozen. Below that no two points
        out of reach at the freeze can have met, so a fresh pairing would pair the same slaves.
        """
        if self._frozen is None:
            return True
        if not self._grids:
            return False
        moved = np.linalg.norm(self._grid_positions(u) - self._frozen_at, axis=0).max()
        return bool(moved > 0.25 * self.reach * self.spacing * self._t_s)

    def thaw(self):
        """Forget the frozen pairing: the pairing is found afresh at every state."""
        self._frozen, self._last = None, None

    def _pairs(self, u):
        """Active contacts: slave, its foot's master points (n, 3) and weights (n, 3), the unit
        vector from the slave to its foot (n, 3), and the gap (< 0)."""
        if not self._grids:
            return (
                np.zeros(0, dtype=int),
                np.zeros((0, 3), dtype=int),
                np.zeros((0, 3)),
                np.zeros((0, 3)),
                np.zeros(0),
            )
        # the energy and the tangent of one state are asked for in turn
        if self._last is not None and np.array_equal(self._last[0], u):
            return self._last[1]
        pairs = self._find_pairs(u)[:5] if self._frozen is None else self._frozen_pairs(u)
        self._last = (np.array(u, copy=True), pairs)
        return pairs

    def _positions(self, u):
        x = self._P + (self._M @ u.reshape(-1, 3)).T  # (3, points)
        T = self._tri
        A, B, C = x[:, T[:, 0]], x[:, T[:, 1]], x[:, T[:, 2]]
        n = np.cross(B - A, C - A, axis=0)
        area2 = np.linalg.norm(n, axis=0)
        n = n / np.where(area2 > 0, area2, 1.0) * self._sign  # toward the void
        return x, A, B, C, n

    def _plane_gaps(self, u, sl, tri):
        """Each slave's gap to its triangle's plane, its foot's weights there (unclamped) and
        the plane's unit normal toward the void (3, n)."""
        x, A, B, C, n = self._positions(u)
        n = n[:, tri]
        g, W = _foot(x[:, sl], A[:, tri], B[:, tri] - A[:, tri], C[:, tri] - A[:, tri], n)
        return g, W, n

    def _frozen_pairs(self, u, everyone=False):
        """The frozen pairs that are in contact at ``u`` (with ``everyone``: all of them): the gap
        to the triangle's plane, the foot's weights on it (unclamped: the foot may slide past its
        edges within a solve)."""
        sl, tri = self._frozen
        g, W, n = self._plane_gaps(u, sl, tri)
        on = np.ones(len(g), dtype=bool) if everyone else g < 0
        return sl[on], self._tri[tri[on]], W[on], n[:, on].T, g[on]

    def _find_pairs(self, u, reach=0.0):
        """The pairing at ``u``: each slave behind the surface (or within ``reach`` in front of
        it, when no part of the surface has it behind) with its nearest foot; the pairs as
        :meth:`_pairs` has them plus each one's triangle (an edge's: its nearer face)."""
        x, A, B, C, n = self._positions(u)
        T = self._tri
        ns = self._ns

        def candidates(base):
            # the slaves of a strip's two rows
            sl = (base[:, None] + np.arange(2 * ns)[None, :]).ravel()
            return sl, np.repeat(np.arange(len(base)), 2 * ns)

        # faces: the slave's foot on the triangle's plane lies in the triangle
        sl, tr = candidates(self._base)
        p = x[:, sl]
        centre = (A + B + C) / 3.0
        radius2 = np.max([np.sum((V - centre) ** 2, axis=0) for V in (A, B, C)], axis=0)
        rel = p - centre[:, tr]
        g = np.einsum("ij,ij->j", n[:, tr], rel)  # the plane passes through the centroid
        # a foot inside the triangle lies within its vertices' largest distance from the centroid:
        # the in-plane distance |p − centre|² − g² rules most candidates out before _foot
        near = (
            (g < reach)
            & (g > -self._gmax)
            & (np.einsum("ij,ij->j", rel, rel) - g * g <= radius2[tr] * (1.0 + 1e-6))
        )
        sl, tr, p = sl[near], tr[near], p[:, near]
        g, W = _foot(p, A[:, tr], B[:, tr] - A[:, tr], C[:, tr] - A[:, tr], n[:, tr])
        ok = W.min(axis=1) >= -1e-9
        face = (sl[ok], T[tr[ok]], W[ok], n[:, tr[ok]].T, g[ok], tr[ok])

        # edges where the surface bends toward the void: behind both planes a slave's nearest
        # surface point is on the edge itself, which no face's foot reaches
        E, ET = self._edges, self._edge_tris
        t1, t2 = ET[:, 0], ET[:, 1]
        reflex = np.einsum("ij,ij->j", n[:, t1], x[:, self._edge_far[:, 1]] - A[:, t1]) > 0
        E, t1, t2, F = E[reflex], t1[reflex], t2[reflex], self._edge_far[reflex]
        sl_e, ed = candidates(self._base[t1])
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
        ok = (tau >= 0) & (tau <= 1) & (dist < self._gmax) & (dist > 0) & off
        sl_e, ed, tau, c, p, dist = sl_e[ok], ed[ok], tau[ok], c[:, ok], p[:, ok], dist[ok]
        edge = (
            sl_e,
            np.c_[E[ed], E[ed, 0]],
            np.c_[1.0 - tau, tau, np.zeros_like(tau)],
            ((c - p) / dist).T,
            -dist,
            nearer[ok],
        )

        sl, M, W, nn, g, tri = (np.concatenate([f, e]) for f, e in zip(face, edge))
        # a surface may turn sharply within a few samples (the fold's tip) without touching
        # itself: the foot must lie more than ``exclusion`` samples from the slave along the
        # outline, and never on the slave's own triangles
        i_foot = np.einsum("ij,ij->i", W, self._slave_i[M])
        far = ~np.any(M == sl[:, None], axis=1) & (
            np.abs(i_foot - self._slave_i[sl]) > self.exclusion
        )
        sl, M, W, nn, g, tri = sl[far], M[far], W[far], nn[far], g[far], tri[far]
        # one contact per slave: its nearest surface point among those it is behind, else
        # (within reach) the nearest in front of it
        keep = np.lexsort((np.where(g < 0, -g, 1.0 + g), sl))
        sl, M, W, nn, g, tri = sl[keep], M[keep], W[keep], nn[keep], g[keep], tri[keep]
        first = np.r_[True, sl[1:] != sl[:-1]] if len(sl) else np.zeros(0, dtype=bool)
        sl, M, W, nn, g, tri = sl[first], M[first], W[first], nn[first], g[first], tri[first]
        return sl, M, W, nn, g, tri

    def _gap_gradient(self, pairs):
        """B: the gaps' derivatives with respect to the dofs, (active, ndof), sparse."""
        from scipy.sparse import coo_matrix, csr_matrix

        sl, T, W, n, g = pairs
        m = len(sl)
        rows = np.arange(m)
        # x_slave − Σ w_k x_k, as combinations of the probe rows
        comb = coo_matrix(
            (
                np.concatenate([np.ones(m), -W[:, 0], -W[:, 1], -W[:, 2]]),
                (np.tile(rows, 4), np.concatenate([sl, T[:, 0], T[:, 1], T[:, 2]])),
            ),
            shape=(m, self._P.shape[1]),
        ).tocsr()
        C = (comb @ self._M).tocoo()  # (active, nodes)
        r = np.repeat(C.row, 3)
        c = 3 * np.repeat(C.col, 3) + np.tile(np.arange(3), C.nnz)
        val = (C.data[:, None] * n[C.row]).ravel()
        return csr_matrix((val, (r, c)), shape=(m, self.disc.ndof))

    # -- the term's interface ---------------------------------------------------------------

    def energy(self, u) -> float:
        pairs = self._pairs(u)
        return float(0.5 * self.k * np.sum(self._area[pairs[0]] * pairs[4] ** 2))

    def _force(self, pairs):
        """(B, the gaps' gradients; the residual Bᵀ k A g over the dofs)."""
        B = self._gap_gradient(pairs)
        return B, B.T @ (self.k * self._area[pairs[0]] * pairs[4])

    def residual(self, u) -> np.ndarray:
        pairs = self._pairs(u)
        return self._force(pairs)[1] if len(pairs[0]) else np.zeros(self.disc.ndof)

    def _plane_gap_hessians(self, u, pairs):
        """∂²g of each face pair's gap g = n·(p − A) to its triangle's plane, over the positions
        of its four points (slave, A, B, C): (m, 12, 12).

        The normal turns with the triangle (∂n = P ∂N/|N|, P = I − n nᵀ) and the foot slides on it
        (∂w from w = G⁻¹ Eᵀ(p − A), E = [B − A, C − A], G = EᵀE). On the grid's thin triangles
        (0.011 mm across at the corner) k A g ∂²g is as large as the Gauss-Newton part, and
        without it Newton converges only linearly.
        """
        sl, T, W, n, g = pairs
        x = self._P + (self._M @ u.reshape(-1, 3)).T
        A, B, C = x[:, T[:, 0]].T, x[:, T[:, 1]].T, x[:, T[:, 2]].T
        e1, e2 = B - A, C - A
        N = np.cross(e1, e2)
        size = np.linalg.norm(N, axis=1)
        sign = np.sign(np.einsum("ij,ij->i", N, n))
        m = len(sl)
        eye = np.broadcast_to(np.eye(3), (m, 3, 3))

        def cross_matrix(v):
            z = np.zeros(len(v))
            return np.stack(
                [
                    np.stack([z, -v[:, 2], v[:, 1]], 1),
                    np.stack([v[:, 2], z, -v[:, 0]], 1),
                    np.stack([-v[:, 1], v[:, 0], z], 1),
                ],
                1,
            )

        Pn = (eye - n[:, :, None] * n[:, None, :]) * (sign / size)[:, None, None]
        Mb, Mc = -Pn @ cross_matrix(e2), Pn @ cross_matrix(e1)
        Mn = np.concatenate([np.zeros((m, 3, 3)), -(Mb + Mc), Mb, Mc], axis=2)  # ∂n
        D = np.concatenate(
            [
                eye,
                -W[:, 0, None, None] * eye,
                -W[:, 1, None, None] * eye,
                -W[:, 2, None, None] * eye,
            ],
            axis=2,
        )  # ∂g = D ᵀn
        G = np.stack(
            [
                np.stack([(e1 * e1).sum(1), (e1 * e2).sum(1)], 1),
                np.stack([(e1 * e2).sum(1), (e2 * e2).sum(1)], 1),
            ],
            1,
        )
        beta = np.linalg.inv(G)  # columns: β for w1, w2
        omega = []
        for j in (0, 1):
            b1, b2 = beta[:, 0, j], beta[:, 1, j]
            v = b1[:, None] * e1 + b2[:, None] * e2
            gn = g[:, None] * n
            omega.append(
                np.concatenate(
                    [
                        v,
                        -(b1 + b2)[:, None] * gn - W[:, 0, None] * v,
                        b1[:, None] * gn - W[:, 1, None] * v,
                        b2[:, None] * gn - W[:, 2, None] * v,
                    ],
                    axis=1,
                )
            )
        omega = [-omega[0] - omega[1], omega[0], omega[1]]  # ∂W_A, ∂W_B, ∂W_C
        H = np.einsum("mai,maj->mij", D, Mn)
        for k in range(3):
            H[:, 3 * (k + 1) : 3 * (k + 2), :] -= n[:, :, None] * omega[k][:, None, :]
        return 0.5 * (H + H.transpose(0, 2, 1))

    def sparse_tangent(self, u):
        """(residual over the dofs, tangent over the dofs as a sparse matrix or None).

        Gauss-Newton (k A ∇g ∇gᵀ) for a pairing found afresh; with a frozen pairing (all pairs
        are then faces) also k A g ∂²g, the exact tangent of the frozen energy.
        """
        from scipy.sparse import coo_matrix, diags

        if self._frozen is None:
            pairs = self._pairs(u)
            on = np.ones(len(pairs[0]), dtype=bool)
        else:
            # every frozen pair, in contact or not: the tangent's sparsity pattern then stays the
            # same through a Newton solve, and a factorisation may keep its analysis. The pairs not
            # in contact get a stiffness 1e-30 of the penalty's (scipy's products drop exact
            # zeros), far below round-off
            pairs = self._frozen_pairs(u, everyone=True)
            on = pairs[4] < 0
        self.active = int(on.sum())
        if not len(pairs[0]):
            return np.zeros(self.disc.ndof), None
        B = self._gap_gradient(pairs)
        ka = self.k * self._area[pairs[0]] * on
        r = B.T @ (ka * pairs[4])
        K = B.T @ diags(np.where(on, ka, 1e-30 * self.k * self._area[pairs[0]])) @ B
        if self._frozen is not None:
            H = self._plane_gap_hessians(u, pairs) * (ka * pairs[4])[:, None, None]
            points = np.c_[pairs[0], pairs[1]]  # (m, 4)
            idx = (3 * points[:, :, None] + np.arange(3)).reshape(len(points), 12)
            rows = np.broadcast_to(idx[:, :, None], H.shape).ravel()
            cols = np.broadcast_to(idx[:, None, :], H.shape).ravel()
            npts = self._P.shape[1]
            Hp = coo_matrix((H.ravel(), (rows, cols)), shape=(3 * npts, 3 * npts)).tocsr()
            K = K + self._Mx.T @ Hp @ self._Mx
        return r, K.tocsr()
