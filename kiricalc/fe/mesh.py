"""Planar mesh of a pattern with its kirigami region marked, extruded into a layered 3D mesh.

Hexahedra (the default): every planar cell is cut into quadrilaterals at its edge
midpoints and centre (a triangle into three, a quadrilateral into four), so that
neighbours still share their edges, and each quadrilateral becomes a hexahedron per
sub-layer. Tetrahedra: each triangle becomes a prism per sub-layer, and each prism
three tetrahedra. The split follows the smallest-global-index rule of Dompierre et
al. (1999), which makes neighbouring prisms agree on their shared quadrilateral
faces. Either way the mesh is conforming and the layers are perfectly bonded (shared
nodes). Kirigami layers exist only above kirigami cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import ArgumentError
from .geometry import Pattern

__all__ = [
    "LayerSpec",
    "LaminateMesh",
    "triangulate_pattern",
    "mirror",
    "split_into_quads",
    "extrude",
    "extrude_hex",
    "build_mesh",
    "ELEMENTS",
]

#: the 3D elements on offer: quadratic hexahedra (27 nodes) or quadratic tetrahedra (10 nodes)
ELEMENTS = ("hex", "tet")

# Prism vertex orderings that bring each of the six vertices to position 0
# (bottom 0, 1, 2; top 3, 4, 5 above them).
_ROTATE = np.array(
    [
        [0, 1, 2, 3, 4, 5],
        [1, 2, 0, 4, 5, 3],
        [2, 0, 1, 5, 3, 4],
        [3, 5, 4, 0, 2, 1],
        [4, 3, 5, 1, 0, 2],
        [5, 4, 3, 2, 1, 0],
    ]
)
_SPLIT_A = np.array([[0, 1, 2, 5], [0, 1, 5, 4], [0, 4, 5, 3]])
_SPLIT_B = np.array([[0, 1, 2, 4], [0, 4, 2, 5], [0, 4, 5, 3]])


@dataclass(frozen=True)
class LayerSpec:
    """One layer of the stack, bottom to top."""

    name: str  # "kirigami_bottom", "substrate", "kirigami_top"
    thickness: float  # [m] in the mesh (reference) configuration
    covered_only: bool  # True for kirigami: exists only over the kirigami region
    sublayers: int = 1


@dataclass
class LaminateMesh:
    """A layered tetrahedral mesh and what each part of it is.

    Attributes
    ----------
    points : (3, N) node coordinates of the reference configuration [m]
    cells : (4, E) tetrahedra or (8, E) hexahedra, vertex indices (hexahedra in scikit-fem's
        order: corners (0,0,0), (0,1,0), (1,0,0), (0,0,1), (1,1,0), (0,1,1), (1,0,1), (1,1,1))
    layer : (E,) index into ``layers`` of each cell
    layers : the stack
    z_levels : (K,) heights of the sub-layer interfaces [m]
    substrate_mid : height of the substrate's mid-plane [m]
    n_triangles, n_covered : planar cells in all and under kirigami
    model : the part of the pattern it covers, "eighth", "quarter" or "full" (geometry.MODELS)
    """

    points: np.ndarray
    cells: np.ndarray
    layer: np.ndarray
    layers: tuple
    z_levels: np.ndarray
    substrate_mid: float
    n_triangles: int
    n_covered: int
    model: str

    @property
    def element(self) -> str:
        return "hex" if self.cells.shape[0] == 8 else "tet"

    def skfem(self):
        from skfem import MeshHex, MeshTet

        if self.element == "hex":
            return MeshHex(self.points, self.cells, sort_t=False)
        return MeshTet(self.points, self.cells)


def _split_edges(pattern: Pattern, edge: float):
    """The pattern's vertices and segments, its kirigami edges cut into pieces of about ``edge``."""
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
        raise ArgumentError("edge", f"must be > 0 m; got {edge!r}")
    vertices, segments = (
        (pattern.vertices, pattern.segments) if edge is None else _split_edges(pattern, edge)
    )
    area = np.sqrt(3.0) / 4.0 * h * h
    if pattern.kirigami_polygons:
        return _triangulate_outlines(pattern, vertices, segments, area)
    regions = np.column_stack(
        [pattern.seeds, pattern.covered.astype(float) + 1.0, np.full(len(pattern.seeds), area)]
    )
    out = triangle.triangulate(
        {"vertices": vertices, "segments": segments, "regions": regions}, f"pq30Aa{area:.20f}"
    )  # no exponent: "e" is a switch
    tri = out["triangles"]
    attr = out["triangle_attributes"].ravel()
    if np.any(attr == 0):
        raise RuntimeError(
            "the triangulator left triangles outside every region: the "
            "pattern's outline is not closed"
        )
    return out["vertices"], tri, attr > 1.5


def _interior_point(poly) -> np.ndarray:
    """A point strictly inside a simple polygon: the centroid of one of its own triangles."""
    import triangle

    m = len(poly)
    ring = np.column_stack([np.arange(m), (np.arange(m) + 1) % m])
    t = triangle.triangulate({"vertices": poly, "segments": ring}, "p")
    return t["vertices"][t["triangles"][0]].mean(axis=0)


def _triangulate_outlines(pattern: Pattern, vertices, segments, area):
    """An outline pattern's quality triangulation, holes left out, each triangle kirigami when
    its centroid lies in a kirigami polygon."""
    import triangle

    from ..patterns import _inside

    data = {"vertices": vertices, "segments": segments}
    if pattern.holes:
        data["holes"] = np.array([_interior_point(q) for q in pattern.holes])
    out = triangle.triangulate(data, f"pq30a{area:.20f}")
    tri = out["triangles"]
    centres = out["vertices"][tri].mean(axis=1)
    covered = np.zeros(len(tri), dtype=bool)
    for poly in pattern.kirigami_polygons:
        covered |= _inside(centres, poly)
    return out["vertices"], tri, covered


#: the mirror images that grow the eighth 0 <= y <= x into the quarter (x = y), and the
#: quarter into the whole (x = 0, y = 0), as 2x2 maps of (x, y)
_DIAGONAL = (np.eye(2), np.array([[0.0, 1.0], [1.0, 0.0]]))
_AXES = (np.eye(2), np.diag([-1.0, 1.0]), np.diag([-1.0, -1.0]), np.diag([1.0, -1.0]))
#: the quarter into the half y >= 0 (its mirror image in x = 0)
_HALF = (np.eye(2), np.diag([-1.0, 1.0]))


def snap_to_mirrors(vertices, tol, angle=None):
    """Put vertices within ``tol`` of y = 0 or x = y (or, given ``angle``, of the line at that
    angle instead of x = y) exactly on it, so their images coincide and the constraints hold."""
    v = np.array(vertices, dtype=float)
    v[np.abs(v[:, 1]) < tol, 1] = 0.0
    if angle is None:
        on_diagonal = np.abs(v[:, 0] - v[:, 1]) < tol
        v[on_diagonal] = v[on_diagonal].mean(axis=1)[:, None]
        return v
    t = np.array([np.cos(angle), np.sin(angle)])
    along = v @ t
    on_line = np.abs(v @ np.array([-t[1], t[0]])) < tol
    v[on_line] = along[on_line, None] * t[None, :]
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


def _levels(layers):
    """Heights of the sub-layer interfaces, bottom up, and the layer index of each sub-layer."""
    z, level_layer = [0.0], []
    for li, spec in enumerate(layers):
        for _ in range(spec.sublayers):
            z.append(z[-1] + spec.thickness / spec.sublayers)
            level_layer.append(li)
    return np.array(z), level_layer


def _substrate_mid(layers) -> float:
    """Height of the substrate's mid-plane in the stack."""
    sub = [i for i, s in enumerate(layers) if s.name == "substrate"][0]
    return sum(s.thickness for s in layers[:sub]) + 0.5 * layers[sub].thickness


def _signed_area(p):
    """Signed areas (positive counter-clockwise) of polygons p (cells, corners, 2)."""
    return 0.5 * np.sum(
        p[:, :, 0] * np.roll(p[:, :, 1], -1, axis=1) - np.roll(p[:, :, 0], -1, axis=1) * p[:, :, 1],
        axis=1,
    )


def extrude(vertices, triangles, covered, layers, model: str, order=None) -> LaminateMesh:
    """Extrude the 2D mesh through ``layers`` (bottom to top) into tetrahedra.

    ``order`` ranks the 2D vertices for the prism split (default: their index).
    """
    nv = len(vertices)
    z, level_layer = _levels(layers)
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
    mid_z = _substrate_mid(layers)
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
    vol = np.einsum(
        "ij,ij->j", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], axis=0), p[:, 3] - p[:, 0]
    )
    flip = vol < 0
    tets[flip, 1], tets[flip, 2] = tets[flip, 2].copy(), tets[flip, 1].copy()
    return LaminateMesh(
        points,
        tets.T.copy(),
        tet_layer,
        tuple(layers),
        z,
        float(mid_z),
        len(triangles),
        int(covered.sum()),
        model,
    )


def split_into_quads(vertices, triangles, triangle_covered, quads=None, quad_covered=None):
    """Cut each triangle into three and each quadrilateral into four at edge midpoints and centre.

    Every edge is cut at its midpoint whichever cell it belongs to, so a conforming mesh stays
    conforming. Returns vertices (N, 2), quadrilaterals (Q, 4) counter-clockwise, covered (Q,).
    """
    vertices = np.asarray(vertices, dtype=float)
    cells = [np.asarray(triangles, dtype=np.int64).reshape(-1, 3)]
    covered = [np.asarray(triangle_covered, dtype=bool)]
    if quads is not None and len(quads):
        cells.append(np.asarray(quads, dtype=np.int64))
        covered.append(np.asarray(quad_covered, dtype=bool))
    nv = len(vertices)
    # edge midpoints numbered after the vertices, once per edge; row-major, edge (i, i+1) of
    # each cell in turn (stacking the two corner lists side by side would pair them wrongly)
    all_edges = np.vstack(
        [
            np.sort(np.stack([c, np.roll(c, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
            for c in cells
        ]
    )
    edges, edge_id = np.unique(all_edges, axis=0, return_inverse=True)
    edge_id = edge_id.ravel()
    points = [vertices, 0.5 * (vertices[edges[:, 0]] + vertices[edges[:, 1]])]
    quads_out, cov_out = [], []
    start, offset = 0, nv + len(edges)
    for c, cov in zip(cells, covered):
        k = c.shape[1]
        # orient counter-clockwise (signed area of the polygon)
        p = vertices[c]
        area = _signed_area(p)
        mids = nv + edge_id[start : start + k * len(c)].reshape(-1, k)  # mid of edge (i, i+1)
        start += k * len(c)
        centre = offset + np.arange(len(c))
        offset += len(c)
        points.append(p.mean(axis=1))
        for i in range(k):
            q = np.column_stack([c[:, i], mids[:, i], centre, mids[:, i - 1]])
            q[area < 0] = q[area < 0][:, ::-1]
            quads_out.append(q)
            cov_out.append(cov)
    return np.vstack(points), np.vstack(quads_out), np.concatenate(cov_out)


def extrude_hex(vertices, quads, covered, layers, model: str) -> LaminateMesh:
    """Extrude counter-clockwise quadrilaterals through ``layers`` (bottom to top) to hexahedra."""
    nv = len(vertices)
    z, level_layer = _levels(layers)
    p = vertices[quads]
    area = _signed_area(p)
    quads = np.where((area < 0)[:, None], quads[:, ::-1], quads)
    hexes, hex_layer = [], []
    for k, li in enumerate(level_layer):
        q = (quads[covered] if layers[li].covered_only else quads) + k * nv
        a, b, c, d = q.T
        # scikit-fem's corner order for the local axes a->b, a->d and up
        hexes.append(np.column_stack([a, d, b, a + nv, c, d + nv, b + nv, c + nv]))
        hex_layer.append(np.full(len(q), li))
    hexes = np.vstack(hexes)
    used, cells = np.unique(hexes, return_inverse=True)
    cells = cells.reshape(-1, 8)
    level, vert = np.divmod(used, nv)
    points = np.vstack([vertices[vert, 0], vertices[vert, 1], z[level]])
    mid_z = _substrate_mid(layers)
    return LaminateMesh(
        points,
        cells.T.copy(),
        np.concatenate(hex_layer),
        tuple(layers),
        z,
        float(mid_z),
        len(quads),
        int(covered.sum()),
        model,
    )


def build_mesh(
    pattern: Pattern,
    layers,
    h: float,
    edge: float | None = None,
    strips: tuple | None = None,
    element: str = "hex",
) -> LaminateMesh:
    """Mesh ``pattern``'s eighth at size ``h`` (``edge`` along the kirigami's edges), mirror it
    to the pattern's model and extrude it into ``element`` cells ("hex" or "tet").

    With ``strips = (across, rows)`` the cross's eighth is meshed by
    :func:`kiricalc.fe.strips.strip_cells` instead: a structured arm of cells ``edge`` long
    and ``across`` across its half width, and rows of bare substrate beside it whose outer
    edges lie ``rows`` [m] from the arm. For hexahedra every planar cell is then cut into
    quadrilaterals (:func:`split_into_quads`), which halves all these lengths.
    """
    if element not in ELEMENTS:
        raise ArgumentError("element", f"must be one of {ELEMENTS}; got {element!r}")
    quads = quad_covered = None
    if strips is None:
        vertices, triangles, covered = triangulate_pattern(pattern, h, edge)
    else:
        from .strips import strip_cells, strip_triangulation

        if edge is None:
            raise ArgumentError("edge", "must be given (> 0 m) for a strip mesh; got None")
        if element == "tet":
            vertices, triangles, covered = strip_triangulation(pattern, h, edge, *strips)
        else:
            vertices, triangles, covered, quads, quad_covered = strip_cells(
                pattern, h, edge, *strips
            )
    if element == "hex":
        vertices, triangles, covered = split_into_quads(
            vertices, triangles, covered, quads, quad_covered
        )
    origin = np.arange(len(vertices))
    # an outline pattern's vertices span its sector or its whole already; the built-in
    # patterns' are the eighth, mirrored into the model
    if not (pattern.outlined and pattern.model == "full"):
        vertices = snap_to_mirrors(vertices, 1e-9 * pattern.L, pattern.angle)
    if not pattern.outlined and pattern.model in ("quarter", "half", "full"):
        vertices, triangles, covered, origin = mirror(
            vertices, triangles, covered, origin, _DIAGONAL
        )
        if pattern.model == "half":
            vertices, triangles, covered, origin = mirror(
                vertices, triangles, covered, origin, _HALF
            )
        if pattern.model == "full":
            vertices, triangles, covered, origin = mirror(
                vertices, triangles, covered, origin, _AXES
            )
    if element == "hex":
        return extrude_hex(vertices, triangles, covered, layers, pattern.model)
    return extrude(vertices, triangles, covered, layers, pattern.model, origin)
