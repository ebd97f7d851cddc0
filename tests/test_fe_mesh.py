import numpy as np
import pytest

import kiricalc as k
from kiricalc.fe.geometry import cross, full_cover
from kiricalc.fe.mesh import LayerSpec, build_mesh, split_into_quads, triangulate_pattern

TRI = (
    LayerSpec("kirigami_bottom", 1.6e-3, True),
    LayerSpec("substrate", 1.1e-3, False),
    LayerSpec("kirigami_top", 1.6e-3, True),
)


def _volumes(m):
    p = m.points[:, m.cells]
    if m.element == "tet":
        return (
            np.einsum(
                "ij,ij->j",
                np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], axis=0),
                p[:, 3] - p[:, 0],
            )
            / 6
        )
    # extruded hexahedra: right prisms over a planar quadrilateral, corners a, b, c, d of the
    # bottom face at scikit-fem's positions 0, 2, 4, 1, and 3 right above 0
    x, y = p[0][[0, 2, 4, 1]], p[1][[0, 2, 4, 1]]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0)
    return area * (p[2, 3] - p[2, 0])


@pytest.mark.parametrize("element", ["hex", "tet"])
@pytest.mark.parametrize("model", ["eighth", "quarter", "full"])
def test_cross_area_fraction_and_volumes(model, element):
    L = 0.04
    pat = cross(L, model=model)
    assert pat.area_fraction == pytest.approx(k.cross_area_fraction(), rel=1e-14)
    m = build_mesh(pat, TRI, L / 12, element=element)
    assert m.element == element
    vol = _volumes(m)
    assert (vol > 0).all()
    substrate_area = 2 * (0.55 * L) ** 2 / pat.copies
    expected = substrate_area * (1.1e-3 + 2 * 1.6e-3 * pat.area_fraction)
    assert vol.sum() == pytest.approx(expected, rel=1e-12)
    for li, t in enumerate((1.6e-3, 1.1e-3, 1.6e-3)):
        frac = 1.0 if li == 1 else pat.area_fraction
        assert vol[m.layer == li].sum() == pytest.approx(substrate_area * t * frac, rel=1e-12)


#: the faces of each cell, as corner positions (scikit-fem's hexahedron order)
FACES = {
    "tet": [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]],
    "hex": [[0, 2, 4, 1], [3, 6, 7, 5], [0, 2, 6, 3], [1, 4, 7, 5], [0, 1, 5, 3], [2, 4, 7, 6]],
}


@pytest.mark.parametrize("element", ["hex", "tet"])
@pytest.mark.parametrize("sublayers", [1, 2])
def test_mesh_is_conforming(sublayers, element):
    layers = tuple(LayerSpec(s.name, s.thickness, s.covered_only, sublayers) for s in TRI)
    m = build_mesh(cross(0.04), layers, 0.04 / 10, element=element)
    assert (_volumes(m) > 0).all()
    corners = np.vstack([m.cells[f].T for f in FACES[element]])  # (faces, k)
    owner = np.tile(np.arange(m.cells.shape[1]), len(FACES[element]))
    _, first, inverse, counts = np.unique(
        np.sort(corners, axis=1), axis=0, return_index=True, return_inverse=True, return_counts=True
    )
    assert counts.max() == 2  # no face shared by three cells; each interior face by exactly two
    assert len(np.unique(m.points[2])) == 3 * sublayers + 1
    # the boundary faces close: by the divergence theorem for the field (0, 0, z), the sum over
    # them of z n_z dA is the volume, which a hanging face or a hole would spoil
    boundary = first[counts[inverse[first]] == 1]
    P = m.points[:, corners[boundary]]  # (3, faces, k)
    k = P.shape[2]
    normal = 0.5 * sum(
        np.cross(P[:, :, i] - P[:, :, 0], P[:, :, i + 1] - P[:, :, 0], axis=0)
        for i in range(1, k - 1)
    )
    centroid = m.points[:, m.cells[:, owner[boundary]]].mean(axis=1)
    normal *= np.sign(np.einsum("ij,ij->j", normal, P.mean(axis=2) - centroid))  # outward
    # the extruded faces are horizontal (z constant) or vertical (n_z = 0)
    flux = np.sum(normal[2] * P[2].mean(axis=1))
    assert flux == pytest.approx(_volumes(m).sum(), rel=1e-12)


def test_full_cover_and_bad_geometry():
    assert full_cover(0.02, model="full").area_fraction == 1.0
    with pytest.raises(ValueError, match="'model'"):
        cross(0.04, model="third")
    with pytest.raises(ValueError, match="'w_over_L'"):
        cross(0.04, w_over_L=0.9)
    with pytest.raises(ValueError, match="tip corners inside the substrate"):
        cross(0.04, w_over_L=0.4, substrate_scale=1.0)
    # one validity rule with the closed form's coverage (it once gave 0.843 at w/L = 0.7)
    with pytest.raises(ValueError, match="tip corners inside the substrate"):
        cross(0.04, w_over_L=0.2)
    with pytest.raises(ValueError, match="tip corners inside the substrate"):
        k.cross_area_fraction(0.7)


def test_edge_refinement_cuts_the_kirigami_edges_and_keeps_the_geometry():
    L, edge = 0.04, 0.04 / 48
    pat = cross(L)
    coarse, fine = (
        build_mesh(pat, TRI, L / 12, element="tet"),
        build_mesh(pat, TRI, L / 12, edge, element="tet"),
    )
    vol = _volumes(fine)
    assert (vol > 0).all() and vol.sum() == pytest.approx(_volumes(coarse).sum(), rel=1e-12)
    for li in range(3):
        assert vol[fine.layer == li].sum() == pytest.approx(
            _volumes(coarse)[coarse.layer == li].sum(), rel=1e-12
        )
    # bottom-face edges of the kirigami lying on the arm's long side y = w/2: none longer than edge
    w2 = L / 24
    p = fine.points
    bottom = np.abs(p[2]) < 1e-12
    on_side = bottom & (np.abs(p[1] - w2) < 1e-12) & (p[0] > w2 - 1e-12)
    xs = np.sort(p[0, on_side])
    assert np.diff(xs).max() <= edge * (1 + 1e-9)
    # the bare substrate far from the kirigami keeps the coarse size: refinement is local
    assert fine.n_triangles < 6 * coarse.n_triangles
    assert (
        np.diff(
            np.sort(
                coarse.points[
                    0,
                    (np.abs(coarse.points[2]) < 1e-12)
                    & (np.abs(coarse.points[1] - w2) < 1e-12)
                    & (coarse.points[0] > w2 - 1e-12),
                ]
            )
        ).max()
        > 2 * edge
    )


@pytest.mark.parametrize("element", ["hex", "tet"])
@pytest.mark.parametrize("model", ["quarter", "full"])
def test_larger_models_are_exact_mirror_images_of_the_eighth(model, element):
    # nodes and cells (each as its set of node positions) map onto themselves under the
    # mirrors x = y, and x = 0 and y = 0 for the whole: one discretisation for all models
    L = 0.04
    m = build_mesh(cross(L, model=model), TRI, L / 12, L / 24, element=element)
    eighth = build_mesh(cross(L), TRI, L / 12, L / 24, element=element)
    assert m.cells.shape[1] == eighth.cells.shape[1] * (8 if model == "full" else 2)
    maps = [np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1]])]
    if model == "full":
        maps += [np.diag([-1, 1, 1]), np.diag([1, -1, 1])]

    def tet_keys(points):
        p = np.round(points[:, m.cells] / (1e-9 * L)).astype(np.int64)  # (3, corners, E)
        return {tuple(sorted(map(tuple, p[:, :, e].T))) for e in range(p.shape[2])}

    keys = tet_keys(m.points)
    for M in maps:
        assert tet_keys(M @ m.points) == keys


def test_split_into_quads_keeps_the_area_and_conforms():
    L = 0.04
    v, t, c = triangulate_pattern(cross(L), L / 12)
    qv, q, qc = split_into_quads(v, t, c)
    assert len(q) == 3 * len(t) and qc.sum() == 3 * c.sum()
    p = qv[q]
    area = 0.5 * np.sum(
        p[:, :, 0] * np.roll(p[:, :, 1], -1, axis=1) - np.roll(p[:, :, 0], -1, axis=1) * p[:, :, 1],
        axis=1,
    )
    assert (area > 0).all()  # counter-clockwise
    a = 0.55 * L
    assert area.sum() == pytest.approx(a * a / 4, rel=1e-13)
    assert_a_partition_of_convex_cells(qv, q)


def assert_a_partition_of_convex_cells(points, cells):
    """Every cell strictly convex and counter-clockwise; every edge used once each way at most.

    With the total area right, that makes the cells a partition of the domain: no overlaps.
    """
    p = points[cells]  # (C, k, 2)
    d_in, d_out = p - np.roll(p, 1, axis=1), np.roll(p, -1, axis=1) - p
    turn = d_in[:, :, 0] * d_out[:, :, 1] - d_in[:, :, 1] * d_out[:, :, 0]
    scale = np.linalg.norm(d_in, axis=2) * np.linalg.norm(d_out, axis=2)
    assert (turn > 1e-6 * scale).all()  # no straight or reflex corner
    directed = np.stack([cells, np.roll(cells, -1, axis=1)], axis=2).reshape(-1, 2)
    _, count = np.unique(directed, axis=0, return_counts=True)
    assert count.max() == 1  # neighbours traverse an edge oppositely
    _, count = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert count.max() == 2


def test_split_into_quads_cuts_a_quadrilateral_into_its_four_quarters():
    # a regression test: the corners of edge (i, i+1) were once paired as (0,1), (2,3), (1,2),
    # (3,0),
    # which cut quadrilaterals into overlapping cells of the right total area
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    qv, q, _ = split_into_quads(
        square,
        np.zeros((0, 3), dtype=int),
        np.zeros(0, bool),
        np.array([[0, 1, 2, 3]]),
        np.array([True]),
    )
    quarters = {tuple(sorted(map(tuple, qv[c].tolist()))) for c in q}
    expected = {
        tuple(
            sorted(
                map(
                    tuple,
                    (np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) + [x, y]).astype(float).tolist(),
                )
            )
        )
        for x in (0, 1)
        for y in (0, 1)
    }
    assert quarters == expected
    assert_a_partition_of_convex_cells(qv, q)


@pytest.mark.parametrize("element", ["hex", "tet"])
@pytest.mark.parametrize("symmetry", [True, False])
def test_an_outline_pattern_is_meshed_once_over_the_part_it_simulates(symmetry, element):
    # the lotus's sector (20 copies) or its whole (one): never mirrored into overlapping
    # images, so the substrate layer's volume is its own outline's area times its thickness
    from kiricalc import patterns
    from kiricalc.fe.geometry import from_outlines

    lotus = patterns.lotus()
    pat = from_outlines(lotus, 0.04, symmetry=symmetry)
    assert pat.outlined and pat.model == ("sector" if symmetry else "full")
    m = build_mesh(pat, TRI, 0.04 / 6, element=element)
    sub = lotus.substrate * (0.04 / lotus.L)
    x, y = sub[:, 0], sub[:, 1]
    area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    copies = 20 if symmetry else 1
    vol = _volumes(m)
    assert (vol > 0).all()
    assert vol[m.layer == 1].sum() * copies == pytest.approx(area * 1.1e-3, rel=1e-12)
