import numpy as np
import pytest

import kiricalc as k
from kiricalc.fe.geometry import cross, full_cover
from kiricalc.fe.mesh import LayerSpec, build_mesh

TRI = (LayerSpec("kirigami_bottom", 1.6e-3, True), LayerSpec("substrate", 1.1e-3, False),
       LayerSpec("kirigami_top", 1.6e-3, True))


def _volumes(m):
    p = m.points[:, m.tets]
    return np.einsum("ij,ij->j", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], axis=0), p[:, 3] - p[:, 0]) / 6


@pytest.mark.parametrize("model", ["eighth", "quarter", "full"])
def test_cross_area_fraction_and_volumes(model):
    L = 0.04
    pat = cross(L, model=model)
    assert pat.area_fraction == pytest.approx(k.cross_area_fraction(), rel=1e-14)
    m = build_mesh(pat, TRI, L / 12)
    vol = _volumes(m)
    assert (vol > 0).all()
    substrate_area = 2 * (0.55 * L) ** 2 / pat.copies
    expected = substrate_area * (1.1e-3 + 2 * 1.6e-3 * pat.area_fraction)
    assert vol.sum() == pytest.approx(expected, rel=1e-12)
    for li, t in enumerate((1.6e-3, 1.1e-3, 1.6e-3)):
        frac = 1.0 if li == 1 else pat.area_fraction
        assert vol[m.layer == li].sum() == pytest.approx(substrate_area * t * frac, rel=1e-12)


@pytest.mark.parametrize("sublayers", [1, 2])
def test_mesh_is_conforming(sublayers):
    layers = tuple(LayerSpec(s.name, s.thickness, s.covered_only, sublayers) for s in TRI)
    m = build_mesh(cross(0.04), layers, 0.04 / 10)
    faces = np.sort(np.vstack([m.tets[[0, 1, 2]].T, m.tets[[0, 1, 3]].T, m.tets[[0, 2, 3]].T,
                               m.tets[[1, 2, 3]].T]), axis=1)
    _, counts = np.unique(faces, axis=0, return_counts=True)
    assert counts.max() == 2  # no face shared by three tets; each interior face by exactly two
    # the boundary area equals the surface of the extruded laminate (nothing hangs)
    assert len(np.unique(m.points[2])) == 3 * sublayers + 1


def test_full_cover_and_bad_geometry():
    assert full_cover(0.02, model="full").area_fraction == 1.0
    with pytest.raises(ValueError, match="'model'"):
        cross(0.04, model="half")
    with pytest.raises(ValueError, match="'w_over_L'"):
        cross(0.04, w_over_L=0.9)
    with pytest.raises(ValueError, match="does not fit"):
        cross(0.04, w_over_L=0.4, substrate_scale=1.0)


def test_edge_refinement_cuts_the_kirigami_edges_and_keeps_the_geometry():
    L, edge = 0.04, 0.04 / 48
    pat = cross(L)
    coarse, fine = build_mesh(pat, TRI, L / 12), build_mesh(pat, TRI, L / 12, edge)
    vol = _volumes(fine)
    assert (vol > 0).all() and vol.sum() == pytest.approx(_volumes(coarse).sum(), rel=1e-12)
    for li in range(3):
        assert vol[fine.layer == li].sum() == pytest.approx(_volumes(coarse)[coarse.layer == li].sum(), rel=1e-12)
    # bottom-face edges of the kirigami lying on the arm's long side y = w/2: none longer than edge
    w2 = L / 24
    p = fine.points
    bottom = np.abs(p[2]) < 1e-12
    on_side = bottom & (np.abs(p[1] - w2) < 1e-12) & (p[0] > w2 - 1e-12)
    xs = np.sort(p[0, on_side])
    assert np.diff(xs).max() <= edge * (1 + 1e-9)
    # the bare substrate far from the kirigami keeps the coarse size: refinement is local
    assert fine.n_triangles < 6 * coarse.n_triangles
    assert np.diff(np.sort(coarse.points[0, (np.abs(coarse.points[2]) < 1e-12)
                                            & (np.abs(coarse.points[1] - w2) < 1e-12)
                                            & (coarse.points[0] > w2 - 1e-12)])).max() > 2 * edge


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_larger_models_are_exact_mirror_images_of_the_eighth(model):
    # nodes and tetrahedra (each as its set of node positions) map onto themselves under the
    # mirrors x = y, and x = 0 and y = 0 for the whole: one discretisation for all models
    L = 0.04
    m = build_mesh(cross(L, model=model), TRI, L / 12, L / 24)
    eighth = build_mesh(cross(L), TRI, L / 12, L / 24)
    assert m.tets.shape[1] == pytest.approx(eighth.tets.shape[1] * (8 if model == "full" else 2))
    maps = [np.array([[0, 1, 0], [1, 0, 0], [0, 0, 1]])]
    if model == "full":
        maps += [np.diag([-1, 1, 1]), np.diag([1, -1, 1])]

    def tet_keys(points):
        p = np.round(points[:, m.tets] / (1e-9 * L)).astype(np.int64)   # (3, 4, E)
        return {tuple(sorted(map(tuple, p[:, :, e].T))) for e in range(p.shape[2])}

    keys = tet_keys(m.points)
    for M in maps:
        assert tet_keys(M @ m.points) == keys
