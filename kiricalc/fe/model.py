"""Energy terms of the laminate and their vectorised assembly on quadratic elements.

The unknown is the displacement u of the quadratic nodes (interleaved: node·3 + component)
from the mesh (bonded reference) configuration. Each term gives its energy,
residual (gradient) and tangent (Hessian); a scene assembles only the terms it
asks for. The element loops are numpy contractions over all elements at once;
the sparse pattern and the map from element entries to matrix entries are
computed once per mesh.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._validate import ArgumentError
from .mesh import LaminateMesh
from .threads import map_batches

__all__ = ["Discretisation", "HyperelasticLayers", "BodyLoad", "prestretch_map", "VOLUMETRIC"]

#: how HyperelasticLayers integrates the bulk term (see its docstring)
VOLUMETRIC = ("point", "mean")
#: elements per batch of the tangent's assembly: the (point, 81 x 81) intermediates of a few
#: elements stay in cache, which halves the time of one batch over all elements
TANGENT_CHUNK = 32


class Discretisation:
    """Quadratic elements on a :class:`LaminateMesh`: gradients, weights and the sparse pattern.

    Hexahedra get the 27-node triquadratic element with 3x3x3 Gauss points (intorder 4:
    exact for the stiffness of an affine cell); tetrahedra the 10-node element with the
    4-point rule (intorder 2).
    """

    def __init__(self, lmesh: LaminateMesh, intorder: int | None = None):
        from skfem import CellBasis, ElementHex2, ElementTetP2

        self.lmesh = lmesh
        hex_ = lmesh.element == "hex"
        element = ElementHex2() if hex_ else ElementTetP2()
        intorder = (4 if hex_ else 2) if intorder is None else intorder
        self.basis = CellBasis(lmesh.skfem(), element, intorder=intorder)
        b = self.basis
        self.nb = len(b.basis)
        self.dphi = np.stack([b.basis[a][0].grad for a in range(self.nb)])  # (nb, 3, E, Q)
        # a DiscreteField is the value array itself in recent scikit-fem, a tuple before
        self.phi = np.stack(
            [
                np.asarray(f) if isinstance(f, np.ndarray) else np.asarray(f.value)
                for f in (b.basis[a][0] for a in range(self.nb))
            ]
        )  # (nb, E, Q)
        self.dx = np.asarray(b.dx)  # (E, Q)
        self.edofs = np.asarray(b.element_dofs)  # (nb, E)
        self.nodes = b.doflocs  # (3, N)
        self.n_nodes = self.nodes.shape[1]
        self.ndof = 3 * self.n_nodes
        # vector dofs of each element, local order (a, i)
        self.vdofs = (3 * self.edofs[:, None, :] + np.arange(3)[None, :, None]).reshape(
            -1, self.edofs.shape[1]
        )
        self.layer = lmesh.layer
        self._pattern = None
        self._scale = None
        # the gradients element-major for batched products: (E, nb, Q·3) with the point index
        # outer, that times the weights, and (E, Q, 3, nb); the assembly's loops are matrix
        # products over these instead of einsums over (nb, 3, E, Q)
        E, Q = self.dx.shape
        self.dphi_e = np.ascontiguousarray(self.dphi.transpose(2, 0, 3, 1)).reshape(
            E, self.nb, Q * 3
        )
        self.wdphi_e = (self.dphi_e.reshape(E, self.nb, Q, 3) * self.dx[:, None, :, None]).reshape(
            E, self.nb, Q * 3
        )
        self.dphi_t = np.ascontiguousarray(self.dphi.transpose(2, 3, 1, 0))

    def gradient(self, u, elements=slice(None)):
        """∇u at the quadrature points, shape (3, 3, E, Q)."""
        U = u.reshape(-1, 3)[self.edofs[:, elements]]  # (nb, E, 3)
        G = np.matmul(U.transpose(1, 2, 0), self.dphi_e[_rows(elements)])  # (E, i, q J)
        E = G.shape[0]
        return np.ascontiguousarray(G.reshape(E, 3, -1, 3).transpose(1, 3, 0, 2))

    def integrate_stress(self, P, elements):
        """Σ_q P_iJ ∂φ_a/∂X_J dx per element, (E, nb, 3), for a stress P (3, 3, E, Q)."""
        E = P.shape[2]
        W = self.wdphi_e[_rows(elements)]
        return np.matmul(W, P.transpose(2, 3, 1, 0).reshape(E, -1, 3))

    def probes(self, points):
        """The basis functions at ``points`` (3, n): a sparse (n, nodes) matrix M, so that a nodal
        field f takes the values M f there.

        Hexahedra are searched here: the candidates of each point by bounding box, its reference
        coordinates by Newton on the cell's trilinear map (exact on the laminate's cells in one
        or two steps). scikit-fem's general ``probes`` builds a search structure that costs more
        than the rest of a scene's set-up; tetrahedra still use it.

        Raises
        ------
        ValueError
            when a point lies in no cell.
        """
        from scipy.sparse import csr_matrix

        P = np.asarray(points, dtype=float).reshape(3, -1)
        if self.lmesh.element != "hex":
            return self.basis.probes(P).tocsr()
        from skfem import ElementHex1

        mesh = self.basis.mesh
        corners = mesh.p[:, mesh.t]  # (3, 8, E)
        lo, hi = corners.min(axis=1), corners.max(axis=1)
        pad = 1e-9 * np.ptp(mesh.p, axis=1).max()
        n = P.shape[1]
        cell = np.full(n, -1)
        X = np.zeros((3, n))
        geometry = ElementHex1()
        for start in range(0, n, 512):
            part = np.arange(start, min(start + 512, n))
            inside = np.all(
                (P[:, part, None] >= lo[:, None, :] - pad)
                & (P[:, part, None] <= hi[:, None, :] + pad),
                axis=0,
            )  # (points, E)
            pt, el = np.nonzero(inside)
            if not len(pt):
                continue
            ref = np.full((3, len(pt)), 0.5)
            target = P[:, part[pt]]
            for _ in range(8):
                x = np.zeros_like(target)
                J = np.zeros((len(pt), 3, 3))
                for k in range(8):
                    phi, dphi = geometry.lbasis(ref, k)
                    V = corners[:, k, el]
                    x += phi * V
                    J += V.T[:, :, None] * dphi.T[:, None, :]
                step = np.linalg.solve(J, (target - x).T[:, :, None])[:, :, 0].T
                ref += step
                if np.abs(step).max() < 1e-13:
                    break
            x = sum(geometry.lbasis(ref, k)[0] * corners[:, k, el] for k in range(8))
            # a cell that does not hold the point may leave Newton unconverged inside [0, 1]³
            ok = np.all((ref >= -1e-9) & (ref <= 1 + 1e-9), axis=0) & (
                np.linalg.norm(x - target, axis=0) <= pad
            )
            pt, el, ref = pt[ok], el[ok], ref[:, ok]
            first = np.unique(pt, return_index=True)[1]  # one cell for each point
            cell[part[pt[first]]] = el[first]
            X[:, part[pt[first]]] = np.clip(ref[:, first], 0.0, 1.0)
        if np.any(cell < 0):
            i = int(np.flatnonzero(cell < 0)[0])
            raise ArgumentError(
                "points", f"must lie in the mesh; point {i} at {P[:, i].tolist()} lies in no cell"
            )
        values = np.stack([self.basis.elem.lbasis(X, a)[0] for a in range(self.nb)])  # (nb, n)
        rows = np.broadcast_to(np.arange(n), values.shape)
        return csr_matrix(
            (values.ravel(), (rows.ravel(), self.edofs[:, cell].ravel())), shape=(n, self.n_nodes)
        )

    def node_volumes(self, elements=slice(None)) -> np.ndarray:
        """∫ φ_a dV of every node over ``elements`` (all by default), shape (n_nodes,) [m³]."""
        local = np.einsum("aeq,eq->ea", self.phi[:, elements], self.dx[elements])  # (E, nb)
        return np.bincount(
            self.edofs[:, elements].T.ravel(), weights=local.ravel(), minlength=self.n_nodes
        )

    def scatter(self, local, elements):
        """Sum element vectors (E, nb·3) into a global vector."""
        return np.bincount(
            self.vdofs[:, elements].T.ravel(), weights=local.ravel(), minlength=self.ndof
        )

    def set_dofs(self, index: np.ndarray, weights: np.ndarray | None = None):
        """Prepare the reduced sparse pattern for a map of dofs to unknowns.

        ``index[d]`` is the unknown of dof ``d``, or −1 where the dof is held at 0. Dofs
        that share an unknown are tied, e.g. u_x = u_y on a mirror plane x = y: their rows
        and columns add up, the reduced tangent is Tᵀ K T for u = T q. ``weights[d]`` (1 when
        None) is dof d's factor on its unknown: T[d, index[d]] = weights[d].
        """
        index = np.asarray(index)
        self.index = index
        nloc = self.vdofs.shape[0]
        rows = np.repeat(index[self.vdofs], nloc, axis=0)  # (nloc·nloc, E)
        cols = np.tile(index[self.vdofs], (nloc, 1))
        # element-major order to match the (E, a, i, b, k) layout of the element matrices
        rows, cols = rows.T.ravel(), cols.T.ravel()
        keep = (rows >= 0) & (cols >= 0)
        nfree = int(index.max()) + 1
        key = rows[keep].astype(np.int64) * nfree + cols[keep]
        uniq, inverse = np.unique(key, return_inverse=True)
        r, c = np.divmod(uniq, nfree)
        indptr = np.zeros(nfree + 1, dtype=np.int64)
        np.add.at(indptr, r + 1, 1)
        scale = None
        if weights is not None:
            w = np.asarray(weights, dtype=float)[self.vdofs]  # (nloc, E)
            scale = (w.T[:, :, None] * w.T[:, None, :]).ravel()[keep]
        self._pattern = (keep, inverse, len(uniq), c.astype(np.int32), np.cumsum(indptr), nfree)
        self._scale = scale

    def sparse(self, element_matrices):
        """The reduced tangent (unknowns x unknowns) as scipy CSC (symmetric, so CSR = CSC)."""
        from scipy.sparse import csc_matrix

        keep, inverse, nnz, indices, indptr, nfree = self._pattern
        entries = element_matrices.ravel()[keep]
        if self._scale is not None:
            entries = entries * self._scale
        data = np.bincount(inverse, weights=entries, minlength=nnz)
        return csc_matrix((data, indices, indptr), shape=(nfree, nfree))


def prestretch_map(lam: float, thinning: bool) -> np.ndarray:
    """Diagonal of the map M from the substrate's natural state to the mesh.

    The elastic deformation of the substrate is F_e = F·M. Without thinning the
    mesh is the stretched, thinned reference itself: M = diag(λ, λ, λ⁻²), so at
    F = I the substrate is stretched by λ from its natural state.
    With thinning the substrate is meshed at its natural thickness t_s and the
    solve finds the thinned thickness: M = diag(λ, λ, 1). Either way the
    natural-state volume is the mesh volume divided by det M.
    """
    return np.array([lam, lam, 1.0 if thinning else lam**-2])


@dataclass
class HyperelasticLayers:
    """Strain energy of every layer; the substrate carries the pre-stretch map M(λ).

    ``volumetric="point"`` (the default) integrates the bulk term K/2 (J − 1)² at every
    quadrature point: the plain displacement formulation. ``volumetric="mean"``
    evaluates it at each element's mean dilatation J̄ = ∫J dV / ∫dV: one volume
    constraint per tetrahedron (the P2/P0 displacement-pressure pair) instead of four.
    On the laminate's thin, flat tetrahedra it is softer than the displacement form even
    where nothing can lock (ν = 0.3) and its answers move erratically with the number of
    element layers (docs/fe.md), so it is offered for comparison only. The isochoric part
    is always integrated pointwise.
    """

    disc: Discretisation
    materials: dict  # layer index -> MooneyRivlin
    substrate_layer: int
    thinning: bool
    lam: float = 1.0
    volumetric: str = "point"

    name = "hyperelastic layers (pre-stretch in the substrate)"

    def __post_init__(self):
        if self.volumetric not in VOLUMETRIC:
            raise ArgumentError(
                "volumetric", f"must be one of {VOLUMETRIC}; got {self.volumetric!r}"
            )
        if self.volumetric == "mean" and self.disc.lmesh.element != "tet":
            # one volume constraint per 27-node hexahedron leaves it deformation modes the
            # bulk term does not see: a free substrate then misses its natural state
            raise ArgumentError(
                "volumetric", "must be 'point' on hexahedra ('mean' is for tetrahedra); got 'mean'"
            )
        self._volume = self.disc.dx.sum(axis=1)  # (E,) mesh volumes

    def _groups(self):
        for li, law in self.materials.items():
            elements = np.flatnonzero(self.disc.layer == li)
            if len(elements):
                m = (
                    prestretch_map(self.lam, self.thinning)
                    if li == self.substrate_layer
                    else np.ones(3)
                )
                pointwise = law if self.volumetric == "point" else dataclasses.replace(law, K=0.0)
                yield li, elements, pointwise, law.K, m, 1.0 / np.prod(m)

    def _chunks(self, size):
        """The groups' elements in runs of at most ``size``, each with its group's law and map."""
        for _, elements, law, K, m, w in self._groups():
            for part in np.array_split(elements, max(1, -(-len(elements) // size))):
                yield part, law, K, m, w

    def _deformation(self, u, elements, m):
        F = self.disc.gradient(u, elements) + np.eye(3)[:, :, None, None]
        return F * m[None, :, None, None]

    def _element_mean(self, J, elements):
        """J̄ = ∫J dV / ∫dV per element (E,) from J at the quadrature points (E, Q)."""
        return (J * self.disc.dx[elements]).sum(axis=1) / self._volume[elements]

    def energy(self, u) -> float:
        return sum(self.energy_by_layer(u).values())

    def energy_by_layer(self, u) -> dict:
        """Strain energy of each layer [J], by layer name."""
        out = {}
        for li, elements, law, K, m, w in self._groups():
            Fe = self._deformation(u, elements, m)
            W = law.energy(Fe)
            total = float(np.sum(W * self.disc.dx[elements]))
            if self.volumetric == "mean" and np.isfinite(total):
                Jbar = self._element_mean(
                    np.linalg.det(np.moveaxis(Fe, (0, 1), (-2, -1))), elements
                )
                total += float(np.sum(0.5 * K * (Jbar - 1.0) ** 2 * self._volume[elements]))
            out[self.disc.lmesh.layers[li].name] = w * total
        return out

    def _volumetric_parts(self, Fe, elements, m, K):
        """U'(J̄) (E,), J (E, Q) and B_aiq = Σ_J (Fe⁻ᵀ)_iJ m_J ∂φ_a/∂X_J (nb, 3, E, Q)."""
        from .material import _inv_t

        G, J = _inv_t(Fe)
        Gm = G * m[None, :, None, None]
        B = np.einsum("iJeq,aJeq->aieq", Gm, self.disc.dphi[:, :, elements])
        return K * (self._element_mean(J, elements) - 1.0), J, B

    def residual(self, u) -> np.ndarray:
        d = self.disc
        R = np.zeros(d.ndof)
        for _, elements, law, K, m, w in self._groups():
            Fe = self._deformation(u, elements, m)
            P = law.stress(Fe) * (w * m)[None, :, None, None]
            local = d.integrate_stress(P, elements)
            if self.volumetric == "mean":
                # δ(V U(J̄)) = U'(J̄) ∫ J Fe⁻ᵀ : δFe dV
                dU, J, B = self._volumetric_parts(Fe, elements, m, K)
                local = local + w * dU[:, None, None] * np.einsum(
                    "aieq,eq->eai", B, J * d.dx[elements]
                )
            R += d.scatter(local.reshape(len(elements), -1), elements)
        return R

    def tangent(self, u):
        """Residual and element tangents (E, nb·3, nb·3) in mesh element order."""
        d = self.disc
        R = np.zeros(d.ndof)
        Ke = np.empty((d.edofs.shape[1], d.nb * 3, d.nb * 3))
        batches = list(self._chunks(TANGENT_CHUNK))
        for (elements, *_), (local, ke) in zip(
            batches, map_batches(lambda b: self._batch_tangent(u, *b), batches)
        ):
            R += d.scatter(local.reshape(len(elements), -1), elements)
            Ke[elements] = ke
        return R, Ke

    def _batch_tangent(self, u, elements, law, K, m, w):
        """One batch's element residuals (E, nb, 3) and tangents (E, nb·3, nb·3)."""
        d = self.disc
        n = d.nb * 3
        Fe = self._deformation(u, elements, m)
        P, A = law.stress_and_tangent(Fe)
        P = P * (w * m)[None, :, None, None]
        A = A * (w * np.einsum("j,l->jl", m, m))[None, :, None, :, None, None]
        local = d.integrate_stress(P, elements)
        rows = _rows(elements)
        ke = _element_stiffness(A, d.dphi_t[rows], d.wdphi_e[rows])
        if self.volumetric == "mean":
            dU, J, B = self._volumetric_parts(Fe, elements, m, K)
            wJ = J * d.dx[elements]
            g = np.einsum("aieq,eq->eai", B, wJ).reshape(len(elements), n)  # ∫ ∂J/∂u
            local = local + w * dU[:, None, None] * g.reshape(len(elements), d.nb, 3)
            # V U''(J̄) (∂J̄/∂u)(∂J̄/∂u)ᵀ + U'(J̄) ∫ ∂²J/∂u², ∂²J/∂F_iJ∂F_kL = J (G_iJ G_kL −
            # G_iL G_kJ)
            # X_eaibk = Σ_q J B_ai B_bk dx as one batched product; the second term is X with i,
            # k swapped
            Bt = np.moveaxis(B, (2, 3), (0, 1)).reshape(len(elements), -1, n)  # (E, Q, n)
            X = np.matmul(np.swapaxes(Bt * wJ[:, :, None], 1, 2), Bt).reshape(
                len(elements), d.nb, 3, d.nb, 3
            )
            second = (X - X.transpose(0, 1, 4, 3, 2)).reshape(len(elements), n, n)
            ke = (
                ke
                + w * (K / self._volume[elements])[:, None, None] * g[:, :, None] * g[:, None, :]
                + w * dU[:, None, None] * second
            )
        return local, ke


def _rows(elements):
    """A run of consecutive element indices as a slice (a view, not a copy, of the arrays it
    indexes), other indices as they are."""
    if (
        isinstance(elements, np.ndarray)
        and len(elements)
        and (elements[-1] - elements[0] == len(elements) - 1)
        and np.all(np.diff(elements) == 1)
    ):
        return slice(int(elements[0]), int(elements[-1]) + 1)
    return elements


def _element_stiffness(A, G, W):
    """K_e[a i, b k] = Σ_q Σ_JL w ∂φ_a/∂X_J A_iJkL ∂φ_b/∂X_L, shape (E, nb·3, nb·3), from
    A (3, 3, 3, 3, E, Q), G = ∂φ_b/∂X_L as (E, Q, 3, nb) and W = w ∂φ_a/∂X_J as (E, nb, Q·3).

    Two batched matrix products over (element, point) instead of one einsum: numpy's
    einsum spends most of its time transposing the large intermediate here.
    """
    E, Q, _, nb = G.shape
    # A with J first among (J, i, k): the first product's rows then run (q J)(i k b) as the
    # second needs them, without a transposing copy of the large intermediate
    Am = np.ascontiguousarray(A.transpose(4, 5, 1, 0, 2, 3)).reshape(E, Q, 27, 3)  # (E, Q, Jik, L)
    T = np.matmul(Am, G).reshape(E, Q * 3, 9 * nb)  # (E, qJ, ikb)
    ke = np.matmul(W, T).reshape(E, nb, 3, 3, nb)  # (E, a, i, k, b)
    return ke.transpose(0, 1, 2, 4, 3).reshape(E, nb * 3, nb * 3)


@dataclass
class BodyLoad:
    """A uniform body force density f [N/m³] (the imperfection, or gravity): energy −∫ f·u."""

    disc: Discretisation
    force: np.ndarray  # (3,)
    scale: float = 1.0
    name: str = "body load"

    def __post_init__(self):
        volumes = self.disc.node_volumes()  # ∫ φ_a
        self._load = (volumes[:, None] * np.asarray(self.force, float)[None, :]).ravel()

    def energy(self, u) -> float:
        return -self.scale * float(self._load @ u)

    def residual(self, u) -> np.ndarray:
        return -self.scale * self._load
