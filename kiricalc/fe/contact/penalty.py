"""The penalty that keeps the bare substrate's surface out of itself and the kirigami's edge.

Beside a kirigami edge over bare substrate (:mod:`kiricalc.fe.edges`) the bare substrate's
surface folds into a crease under the edge (docs/fe.md); without contact a fine mesh lets the
fold's lip pass through the kirigami's side face and through the surface beside it
(:mod:`kiricalc.fe.overlap`). This term forbids that on the sampled surface
(:mod:`kiricalc.fe.contact.surface`): a slave behind the surface
(:mod:`kiricalc.fe.contact.search`) is pushed out with the energy ½ k A g², g < 0 its gap and A
the area it stands for.

The gap's derivative is exact for a fixed pairing (the foot's sliding and the normal's
turning drop out at the foot), so the energy and the residual agree. The tangent of a frozen
pairing (below) is exact too, k A (∇g ∇gᵀ + g ∂²g); a pairing found afresh gets only the
Gauss-Newton part.

Where a slave's pairing changes the energy jumps, and near the fold's tip such a change can
pair a point with a surface it is already far behind: no step along a Newton direction then
lowers the energy (docs/fe.md). So Newton works on a frozen pairing (:meth:`EdgeContact.freeze`):
each slave keeps its triangle, or for an edge the nearer of its two faces, and its gap to that
triangle's plane, which is smooth in the state. :func:`kiricalc.fe.solve.newton` finds the
pairing afresh once Newton converges, and the state counts only if the residual is still below
tolerance with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .search import Pairs, find_pairs, plane_gaps
from .surface import ContactSurface

__all__ = ["EdgeContact"]


@dataclass
class EdgeContact:
    """The penalty contact term (see the module's text); an energy term of a Problem.

    Parameters
    ----------
    disc : the Discretisation
    pattern : the simulated pattern (:class:`kiricalc.fe.geometry.Pattern`); one without
        kirigami edges over bare substrate (a full cover) makes an empty term
    layers : the stack's LayerSpecs bottom up, with their mesh thicknesses
    modulus : a shear modulus [Pa] that scales the penalty (the substrate's)
    stiffness : penalty k = stiffness · modulus / spacing, the outline's finest sample spacing
        (a contact pressure p leaves a penetration of about p·spacing/(stiffness·modulus))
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
    spacing: float = 0.01
    ratio: float = 1.25
    exclusion: float = 6.0
    reach: float = 1.0
    hysteresis: float = 0.5
    name: str = "edge contact"
    active: int = field(default=0, init=False)
    _last: object = field(default=None, init=False, repr=False)
    _frozen: object = field(default=None, init=False, repr=False)
    #: pairs the last freeze found deep behind the surface that no earlier pairing held
    _crossed: object = field(default=None, init=False, repr=False)
    #: pairs every freeze keeps until :meth:`release` (:meth:`hold_crossed`)
    _held: object = field(default=None, init=False, repr=False)

    def __post_init__(self):
        from ..edges import edge_bands
        from ..overlap import substrate_thickness

        self.surface = None
        self.bands = edge_bands(self.pattern, substrate_thickness(self.layers))
        if not self.bands:
            self.k = 0.0  # no surface: an empty term
            return
        self.surface = ContactSurface.build(
            self.disc, self.bands, self.layers, self.spacing, self.ratio
        )
        self.k = self.stiffness * self.modulus / self.surface.spacing
        self._gmax = 0.5 * self.surface.t_s

    # -- the pairing -------------------------------------------------------------------------

    def find_pairs(self, u, reach=0.0) -> Pairs:
        """The pairing at ``u`` found afresh (:func:`kiricalc.fe.contact.search.find_pairs`),
        slaves up to ``reach`` [m] in front of the surface included."""
        return find_pairs(self.surface, u, reach=reach, deepest=self._gmax,
                          exclusion=self.exclusion)  # fmt: skip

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
        if self.surface is None:
            self._frozen = None
            return False
        reach = self.reach * self.surface.spacing
        found = self.find_pairs(u, reach=reach)
        sl, tri = found.slave, found.triangle
        changed = True
        self._crossed = None
        if self._frozen is not None:
            old_sl, old_tri = self._frozen
            gap, W, _ = plane_gaps(self.surface, u, old_sl, old_tri)
            kept = (gap < reach) & (W.min(axis=1) >= -self.hysteresis)
            fresh = ~np.isin(sl, old_sl[kept])
            changed = not (kept.all() and not fresh.any())
            # a fresh slave already deep behind the surface passed through it unpaired
            missed = fresh & ~np.isin(sl, old_sl) & (found.gap < -reach)
            if missed.any():
                self._crossed = (sl[missed], tri[missed])
            sl = np.concatenate([old_sl[kept], sl[fresh]])
            tri = np.concatenate([old_tri[kept], tri[fresh]])
        if self._held is not None:
            extra = ~np.isin(self._held[0], sl)
            sl = np.concatenate([sl, self._held[0][extra]])
            tri = np.concatenate([tri, self._held[1][extra]])
        self._frozen = (sl, tri)
        self._frozen_at = self.surface.positions(u)
        return changed

    def stale(self, u) -> bool:
        """Whether the pairing must be found again at ``u``: there is none, or some grid point has
        moved by more than a quarter of ``reach`` since it was frozen. Below that no two points
        out of reach at the freeze can have met, so a fresh pairing would pair the same slaves.
        """
        if self._frozen is None:
            return True
        if self.surface is None:
            return False
        moved = np.linalg.norm(self.surface.positions(u) - self._frozen_at, axis=0).max()
        return bool(moved > 0.25 * self.reach * self.surface.spacing)

    def thaw(self):
        """Forget the frozen pairing: the pairing is found afresh at every state."""
        self._frozen, self._last = None, None

    def hold_crossed(self) -> bool:
        """Keep the pairs of the slaves the last freeze found deep behind the surface (which no
        earlier pairing held: they passed through it between two pairings) in every freeze
        until :meth:`release`; returns whether there were any. A solve started again from
        before they crossed then has them paired as they reach the surface."""
        if self._crossed is None:
            return False
        sl, tri = self._crossed
        if self._held is not None:
            new = ~np.isin(sl, self._held[0])
            sl = np.concatenate([self._held[0], sl[new]])
            tri = np.concatenate([self._held[1], tri[new]])
        self._held, self._crossed = (sl, tri), None
        return True

    def release(self):
        """Stop keeping the pairs :meth:`hold_crossed` kept."""
        self._held, self._crossed = None, None

    def pairs(self, u) -> Pairs:
        """The active contacts at ``u``: of the frozen pairing, else found afresh."""
        if self.surface is None:
            return Pairs.none()
        # the energy and the tangent of one state are asked for in turn
        if self._last is not None and np.array_equal(self._last[0], u):
            return self._last[1]
        pairs = self.find_pairs(u) if self._frozen is None else self._frozen_pairs(u)
        self._last = (np.array(u, copy=True), pairs)
        return pairs

    def _frozen_pairs(self, u, everyone=False) -> Pairs:
        """The frozen pairs that are in contact at ``u`` (with ``everyone``: all of them): the gap
        to the triangle's plane, the foot's weights on it (unclamped: the foot may slide past its
        edges within a solve)."""
        sl, tri = self._frozen
        g, W, n = plane_gaps(self.surface, u, sl, tri)
        on = np.ones(len(g), dtype=bool) if everyone else g < 0
        return Pairs(sl[on], self.surface.triangles[tri[on]], W[on], n[:, on].T, g[on], tri[on])

    def gap_gradient(self, pairs: Pairs):
        """B: the gaps' derivatives with respect to the dofs, (active, ndof), sparse."""
        from scipy.sparse import coo_matrix, csr_matrix

        sl, T, W, n = pairs.slave, pairs.masters, pairs.weights, pairs.normal
        m = len(sl)
        rows = np.arange(m)
        # x_slave − Σ w_k x_k, as combinations of the probe rows
        comb = coo_matrix(
            (
                np.concatenate([np.ones(m), -W[:, 0], -W[:, 1], -W[:, 2]]),
                (np.tile(rows, 4), np.concatenate([sl, T[:, 0], T[:, 1], T[:, 2]])),
            ),
            shape=(m, self.surface.P.shape[1]),
        ).tocsr()
        C = (comb @ self.surface.M).tocoo()  # (active, nodes)
        r = np.repeat(C.row, 3)
        c = 3 * np.repeat(C.col, 3) + np.tile(np.arange(3), C.nnz)
        val = (C.data[:, None] * n[C.row]).ravel()
        return csr_matrix((val, (r, c)), shape=(m, self.disc.ndof))

    # -- the term's interface ---------------------------------------------------------------

    def _area(self, pairs: Pairs):
        return self.surface.area[pairs.slave]

    def energy(self, u) -> float:
        pairs = self.pairs(u)
        if not len(pairs):
            return 0.0
        return float(0.5 * self.k * np.sum(self._area(pairs) * pairs.gap**2))

    def residual(self, u) -> np.ndarray:
        pairs = self.pairs(u)
        if not len(pairs):
            return np.zeros(self.disc.ndof)
        B = self.gap_gradient(pairs)
        return B.T @ (self.k * self._area(pairs) * pairs.gap)

    def _plane_gap_hessians(self, u, pairs):
        """∂²g of each face pair's gap g = n·(p − A) to its triangle's plane, over the positions
        of its four points (slave, A, B, C): (m, 12, 12).

        The normal turns with the triangle (∂n = P ∂N/|N|, P = I − n nᵀ) and the foot slides on it
        (∂w from w = G⁻¹ Eᵀ(p − A), E = [B − A, C − A], G = EᵀE). On the grid's thin triangles
        (0.011 mm across at the corner) k A g ∂²g is as large as the Gauss-Newton part, and
        without it Newton converges only linearly.
        """
        sl, T, W, n, g = pairs.slave, pairs.masters, pairs.weights, pairs.normal, pairs.gap
        x = self.surface.positions(u)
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

        if self.surface is None:
            self.active = 0
            return np.zeros(self.disc.ndof), None
        if self._frozen is None:
            pairs = self.pairs(u)
            on = np.ones(len(pairs), dtype=bool)
        else:
            # every frozen pair, in contact or not: the tangent's sparsity pattern then stays the
            # same through a Newton solve, and a factorisation may keep its analysis. The pairs not
            # in contact get a stiffness 1e-30 of the penalty's (scipy's products drop exact
            # zeros), far below round-off
            pairs = self._frozen_pairs(u, everyone=True)
            on = pairs.gap < 0
        self.active = int(on.sum())
        if not len(pairs):
            return np.zeros(self.disc.ndof), None
        B = self.gap_gradient(pairs)
        area = self._area(pairs)
        ka = self.k * area * on
        r = B.T @ (ka * pairs.gap)
        K = B.T @ diags(np.where(on, ka, 1e-30 * self.k * area)) @ B
        if self._frozen is not None:
            H = self._plane_gap_hessians(u, pairs) * (ka * pairs.gap)[:, None, None]
            points = np.c_[pairs.slave, pairs.masters]  # (m, 4)
            idx = (3 * points[:, :, None] + np.arange(3)).reshape(len(points), 12)
            rows = np.broadcast_to(idx[:, :, None], H.shape).ravel()
            cols = np.broadcast_to(idx[:, None, :], H.shape).ravel()
            npts = self.surface.P.shape[1]
            Hp = coo_matrix((H.ravel(), (rows, cols)), shape=(3 * npts, 3 * npts)).tocsr()
            K = K + self.surface.Mx.T @ Hp @ self.surface.Mx
        return r, K.tocsr()
