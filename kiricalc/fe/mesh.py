"""Planar triangulation of a pattern with its kirigami region marked, extruded into a layered tet mesh.

Each triangle of the 2D mesh becomes a prism per sub-layer, and each prism
three tetrahedra. The split follows the smallest-global-index rule of
Dompierre et al. (1999), which makes neighbouring prisms agree on their shared
quadrilateral faces, so the mesh is conforming and the layers are perfectly
bonded (shared nodes). Kirigami layers exist only above kirigami triangles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Pattern

__all__ = ["LayerSpec", "LaminateMesh", "triangulate_pattern", "mirror", "extrude", "build_mesh"]

# Prism vertex orderings that bring each of the six vertices to position 0
# (bottom 0, 1, 2; top 3, 4, 5 above them).
_ROTATE = np.array([[0, 1, 2, 3, 4, 5], [1, 2, 0, 4, 5, 3], [2, 0, 1, 5, 3, 4],
                    [3, 5, 4, 0, 2, 1], [4, 3, 5, 1, 0, 2], [5, 4, 3, 2, 1, 0]])
_SPLIT_A = np.array([[0, 1, 2, 5], [0, 1, 5, 4], [0, 4, 5, 3]])
_SPLIT_B = np.array([[0, 1, 2, 4], [0, 4, 2, 5], [0, 4, 5, 3]])


@dataclass(frozen=True)
class LayerSpec:
    """One layer of the stack, bottom to top."""

    name: str          # "kirigami_bottom", "substrate", "kirigami_top"
    thickness: float   # [m] in the mesh (reference) configuration
    covered_only: bool  # True for kirigami: exists only over the kirigami region
    sublayers: int = 1


@dataclass
class LaminateMesh:
    """A layered tetrahedral mesh and what each part of it is.

    Attributes
    ----------
    points : (3, N) node coordinates of the reference configuration [m]
    tets : (4, E) vertex indices
    layer : (E,) index into ``layers`` of each tet
    layers : the stack
    z_levels : (K,) heights of the sub-layer interfaces [m]
    substrate_mid : height of the substrate's mid-plane [m]
    n_triangles, n_covered : 2D triangles in all and under kirigami
    model : the part of the pattern it covers, "eighth", "quarter" or "full" (geometry.MODELS)
    """

    points: np.ndarray
    tets: np.ndarray
    layer: np.ndarray
    layers: tuple
    z_levels: np.ndarray
    substrate_mid: float
    n_triangles: int
    n_covered: int
    model: str

    def skfem(self):
        from skfem import MeshTet
        return MeshTet(self.points, self.tets)


def _split_edges(pattern: Pattern, edge: float):
    """The pattern's vertices and segments with its kirigami edges cut into pieces of about ``edge``."""
    vertices = [np.asarray(v, float) for v in pattern.vertices]
    segments = []
    for k, (a, b) in enumerate(pattern.segments):
        if k not in pattern.edge_segments:
            segments.append((a, b))
            continue
        pa, pb = vertices[a], vertices[b]
        pieces = max(1, int(np.ceil(np.linalg.norm(pb - pa) / edge - 1e-9)))
        chain = [a]
        for t in np.arange(1, pieces) / pieces:
            vertices.append(pa + t * (pb - pa))
            chain.append(len(vertices) - 1)
        chain.append(b)
        segments.extend(zip(chain[:-1], chain[1:]))
    return np.array(vertices), np.array(segments)


def triangulate_pattern(pattern: Pattern, h: float, edge: float | None = None):
    """Constrained quality triangulation with maximum edge about ``h``.

    With ``edge``, the kirigami's edges over bare substrate (``pattern.edge_segments``)
    are cut into pieces of about ``edge`` first; the 30° minimum-angle rule then grades
    the mesh from there to ``h`` over a few element rows. That is where the solution
    varies fastest: the soft, thin bare substrate leaves the stiff kirigami there
    (docs/fe.md, "Mesh levels").

    Returns
    -------
    vertices : (N, 2); triangles : (T, 3); covered : (T,) bool
    """
    import triangle

    if edge is not None and not 0 < edge:
        raise ValueError(f"argument 'edge' must be > 0 m; got {edge!r}")
    vertices, segments = (pattern.vertices, pattern.segments) if edge is None else \
        _split_edges(pattern, edge)
    area = np.sqrt(3.0) / 4.0 * h * h
    regions = np.column_stack([pattern.seeds, pattern.covered.astype(float) + 1.0,
                               np.full(len(pattern.seeds), area)])
    out = triangle.triangulate({"vertices": vertices, "segments": segments,
                                "regions": regions}, f"pq30Aa{area:.20f}")  # no exponent: "e" is a switch
    tri = out["triangles"]
    attr = out["triangle_attributes"].ravel()
    if np.any(attr == 0):
        raise RuntimeError("the triangulator left triangles outside every region: the "
                           "pattern's outline is not closed")
    return out["vertices"], tri, attr > 1.5


#: the mirror images that grow the eighth 0 <= y <= x into the quarter (x = y), and the
#: quarter into the whole (x = 0, y = 0), as 2x2 maps of (x, y)
_DIAGONAL = (np.eye(2), np.array([[0.0, 1.0], [1.0, 0.0]]))
_AXES = (np.eye(2), np.diag([-1.0, 1.0]), np.diag([-1.0, -1.0]), np.diag([1.0, -1.0]))


def snap_to_mirrors(vertices, tol):
    """Put vertices within ``tol`` of y = 0 or x = y exactly on it, so their images coincide."""
    v = np.array(vertices, dtype=float)
    v[np.abs(v[:, 1]) < tol, 1] = 0.0
    on_diagonal = np.abs(v[:, 0] - v[:, 1]) < tol
    v[on_diagonal] = v[on_diagonal].mean(axis=1)[:, None]
    return v


def mirror(vertices, triangles, covered, origin, maps):
    """The 2D mesh and its images under ``maps`` (shared nodes merged).

    ``origin`` gives each vertex's original in the eighth; it is carried to the images, so
    that splitting prisms by it makes every image the exact mirror of the original mesh.
    """
    tol = 1e-9 * np.abs(vertices).max()
    v = np.vstack([vertices @ m.T for m in maps])
    t = np.vstack([triangles + k * len(vertices) for k in range(len(maps))])
    key = np.round(v / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    origin = np.tile(origin, len(maps))[first]
    return v[first], inverse.ravel()[t], np.tile(covered, len(maps)), origin


def extrude(vertices, triangles, covered, layers, model: str, order=None) -> LaminateMesh:
    """Extrude the 2D mesh through ``layers`` (bottom to top) into tetrahedra.

    ``order`` ranks the 2D vertices for the prism split (default: their index).
    """
    nv = len(vertices)
    z = [0.0]
    level_layer = []
    for li, spec in enumerate(layers):
        for _ in range(spec.sublayers):
            z.append(z[-1] + spec.thickness / spec.sublayers)
            level_layer.append(li)
    z = np.array(z)
    prisms, prism_layer = [], []
    for k, li in enumerate(level_layer):
        tris = triangles[covered] if layers[li].covered_only else triangles
        bottom = tris + k * nv
        prisms.append(np.hstack([bottom, bottom + nv]))
        prism_layer.append(np.full(len(tris), li))
    prisms = np.vstack(prisms)
    prism_layer = np.concatenate(prism_layer)
    # Dompierre split by a vertex order that is mirrored about the substrate's mid-plane:
    # ordering every level bottom-up would split all prisms the same way up, a systematic
    # top/bottom asymmetry that acts like a bending imperfection on coarse meshes. Any order
    # works as long as all prisms of one level share it (their quad faces must agree).
    sub = [i for i, s in enumerate(layers) if s.name == "substrate"][0]
    mid_z = sum(s.thickness for s in layers[:sub]) + 0.5 * layers[sub].thickness
    level, vert = np.divmod(prisms, nv)
    prism_mid = 0.5 * (z[level[:, 0]] + z[level[:, 3]])
    upper = prism_mid > mid_z * (1 + 1e-12)
    rank = vert if order is None else np.asarray(order)[vert]
    keys = np.where(upper[:, None], (len(z) - 1 - level) * nv + rank, level * nv + rank)
    first = np.argmin(keys, axis=1)
    order = _ROTATE[first]
    rows = np.arange(len(prisms))[:, None]
    rot, rkey = prisms[rows, order], keys[rows, order]
    use_a = np.minimum(rkey[:, 1], rkey[:, 5]) < np.minimum(rkey[:, 2], rkey[:, 4])
    tets = np.where(use_a[:, None, None], rot[:, _SPLIT_A], rot[:, _SPLIT_B])
    tets = tets.reshape(-1, 4)
    tet_layer = np.repeat(prism_layer, 3)
    used, tets = np.unique(tets, return_inverse=True)
    tets = tets.reshape(-1, 4)
    level, vert = np.divmod(used, nv)
    points = np.vstack([vertices[vert, 0], vertices[vert, 1], z[level]])
    # positive orientation
    p = points[:, tets.T]
    vol = np.einsum("ij,ij->j", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], axis=0), p[:, 3] - p[:, 0])
    flip = vol < 0
    tets[flip, 1], tets[flip, 2] = tets[flip, 2].copy(), tets[flip, 1].copy()
    return LaminateMesh(points, tets.T.copy(), tet_layer, tuple(layers), z, float(mid_z),
                        len(triangles), int(covered.sum()), model)


def build_mesh(pattern: Pattern, layers, h: float, edge: float | None = None) -> LaminateMesh:
    """Triangulate ``pattern``'s eighth at size ``h`` (``edge`` along the kirigami's edges),
    mirror it to the pattern's model and extrude it."""
    vertices, triangles, covered = triangulate_pattern(pattern, h, edge)
    vertices = snap_to_mirrors(vertices, 1e-9 * pattern.L)
    origin = np.arange(len(vertices))
    if pattern.model in ("quarter", "full"):
        vertices, triangles, covered, origin = mirror(vertices, triangles, covered, origin, _DIAGONAL)
    if pattern.model == "full":
        vertices, triangles, covered, origin = mirror(vertices, triangles, covered, origin, _AXES)
    return extrude(vertices, triangles, covered, layers, pattern.model, origin)
