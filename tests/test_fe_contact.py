"""The penalty contact at the kirigami's edges: its energy, residual and tangent."""

import numpy as np
import pytest
from test_fe_overlap import T_S, TRI, _disc, _fold

from kiricalc.fe.contact import EdgeContact
from kiricalc.fe.geometry import full_cover
from kiricalc.fe.mesh import build_mesh
from kiricalc.fe.model import Discretisation

MU = 47.4e3


@pytest.fixture(scope="module")
def term():
    pattern, disc = _disc()
    return EdgeContact(disc, pattern, TRI, modulus=MU), disc


def test_the_flat_reference_state_touches_nothing(term):
    c, disc = term
    u = np.zeros(disc.ndof)
    assert c.energy(u) == 0.0 and not np.any(c.residual(u))
    r, K = c.sparse_tangent(u)
    assert K is None and c.active == 0


def test_a_full_cover_has_no_contact_surface():
    pattern = full_cover(0.04)
    disc = Discretisation(build_mesh(pattern, TRI, 0.04 / 5, element="hex"))
    c = EdgeContact(disc, pattern, TRI, modulus=MU)
    assert c.energy(np.zeros(disc.ndof)) == 0.0


def test_a_surface_carried_into_the_kirigami_is_pushed_back(term):
    c, disc = term
    u = _fold(disc, 3e-4, 2e-4)
    E = c.energy(u)
    assert E > 0 and c.pairs(u).gap.min() < -1e-4
    # the contact force points the fold back out: undoing a little of it lowers the energy,
    # at the rate the residual says
    r = c.residual(u)
    assert c.energy(0.99 * u) < E and r @ u > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_residual_is_the_energy_s_gradient(term, seed):
    c, disc = term
    rng = np.random.default_rng(seed)
    # off the flat grid, so that no slave sits exactly on a triangle's edge
    u = _fold(disc, 3e-4, 2e-4) + 1e-6 * rng.standard_normal(disc.ndof)
    # picometre steps: the pairing (which slave touches which surface point) stays the same
    # (the energy has jumps where a slave's foot leaves the part of the surface it may touch)
    du = 1e-9 * rng.standard_normal(disc.ndof)
    h = 1e-3
    pairs = [c.find_pairs(v) for v in (u - h * du, u, u + h * du)]
    for p in pairs[::2]:
        assert np.array_equal(p.slave, pairs[1].slave)
        assert np.array_equal(p.masters, pairs[1].masters)
    slope = (c.energy(u + h * du) - c.energy(u - h * du)) / (2 * h)
    assert c.residual(u) @ du == pytest.approx(slope, rel=1e-4)


def test_the_tangent_is_symmetric_and_positive_semidefinite(term):
    # a Gauss-Newton tangent (k A ∇g ∇gᵀ): the term k A g ∇²g is left out
    c, disc = term
    r, K = c.sparse_tangent(_fold(disc, 3e-4, 2e-4))
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
    x = np.random.default_rng(2).standard_normal((disc.ndof, 5))
    assert np.all(np.einsum("ij,ij->j", x, K @ x) >= -1e-12 * abs(K).max())
    assert c.active > 0


def test_a_rigid_motion_does_not_change_the_contact_energy(term):
    c, disc = term
    u = _fold(disc, 3e-4, 2e-4)
    a, b = 0.6, 0.3
    Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    Rz = np.array([[np.cos(b), -np.sin(b), 0], [np.sin(b), np.cos(b), 0], [0, 0, 1]])
    X = disc.nodes.T
    x = (X + u.reshape(-1, 3)) @ (Rz @ Ry).T + 0.01
    assert c.energy((x - X).ravel()) == pytest.approx(c.energy(u), rel=1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_frozen_pairing_is_smooth_and_its_residual_is_its_gradient(term, seed):
    # Newton works on the pairing frozen at its start (kiricalc.fe.solve.newton): each slave
    # keeps its triangle's plane, so micrometre steps, which change the free pairing, leave
    # the frozen energy smooth
    c, disc = term
    rng = np.random.default_rng(seed)
    u = _fold(disc, 3e-4, 2e-4) + 1e-6 * rng.standard_normal(disc.ndof)
    c.freeze(u)
    try:
        assert c.energy(u) > 0 and len(c._frozen[0]) >= len(c.pairs(u)) > 0
        du = 1e-6 * rng.standard_normal(disc.ndof)
        h = 1e-2
        slope = (c.energy(u + h * du) - c.energy(u - h * du)) / (2 * h)
        assert c.residual(u) @ du == pytest.approx(slope, rel=1e-5)
        # the energy along the step is a smooth curve: its second differences are tiny against
        # its change, where a pairing switch would leave a step
        e = np.array([c.energy(u + t * du) for t in np.linspace(-1, 1, 41)])
        assert np.abs(np.diff(e, 2)).max() < 1e-2 * np.abs(np.diff(e)).max()
    finally:
        c.thaw()


def test_a_frozen_pairing_s_tangent_is_its_residual_s_derivative(term):
    # with the pairing frozen the tangent is exact: the Gauss-Newton part and k A g ∂²g of the
    # gaps to the triangles' planes
    c, disc = term
    rng = np.random.default_rng(5)
    u = _fold(disc, 3e-4, 2e-4) + 1e-6 * rng.standard_normal(disc.ndof)
    c.freeze(u)
    try:
        r, K = c.sparse_tangent(u)
        assert c.active > 0
        du = 1e-7 * rng.standard_normal(disc.ndof)
        h = 1e-2
        fd = (c.residual(u + h * du) - c.residual(u - h * du)) / (2 * h)
        assert np.linalg.norm(K @ du - fd) <= 1e-5 * np.linalg.norm(fd)
        assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
        # Gauss-Newton alone misses a part as large as itself on these thin triangles
        c_gn = c.gap_gradient(c.pairs(u))
        gn = c_gn.T @ (c.k * c.surface.area[c.pairs(u).slave] * (c_gn @ du))
        assert np.linalg.norm(gn - fd) > 0.1 * np.linalg.norm(fd)
    finally:
        c.thaw()


def test_a_pairing_is_stale_once_the_surfaces_have_moved_a_quarter_of_its_reach(term):
    # newton searches the pairing afresh only then: below it no slave out of reach at the
    # freeze can have come into contact
    c, disc = term
    u = _fold(disc, 3e-4, 2e-4)
    assert c.stale(u)  # nothing frozen yet
    c.freeze(u)
    try:
        limit = 0.25 * c.reach * c.spacing * c.surface.t_s
        shift = np.zeros((disc.n_nodes, 3))
        shift[:, 2] = 0.9 * limit  # a rigid lift: every grid point moves by as much
        assert not c.stale(u) and not c.stale(u + shift.ravel())
        shift[:, 2] = 1.1 * limit
        assert c.stale(u + shift.ravel())
    finally:
        c.thaw()
    assert c.stale(u)


def test_slaves_found_deep_behind_the_surface_unpaired_are_held_for_a_fresh_start(term):
    # frozen flat, nothing is paired; frozen again with the fold (slaves 0.1 mm and more behind
    # the kirigami's side) they are new and deep: they crossed unpaired. Held, they are paired
    # at the flat state too (in front of their faces: no energy) until released
    c, disc = term
    flat, u = np.zeros(disc.ndof), _fold(disc, 3e-4, 2e-4)
    try:
        c.freeze(flat)
        assert len(c._frozen[0]) == 0 and not c.hold_crossed()
        c.freeze(u)
        deep = c.pairs(u)
        assert deep.gap.min() < -c.reach * c.surface.spacing
        assert c.hold_crossed()
        c.freeze(flat)
        held = set(c._frozen[0])
        assert held and held <= set(deep.slave) and c.energy(flat) == 0.0
        # paired from the start, a slave is pushed as soon as it is behind its face
        assert c.energy(0.5 * u) > 0.0
        c.release()
        c.thaw()
        c.freeze(flat)
        assert len(c._frozen[0]) == 0
    finally:
        c.release()
        c.thaw()


@pytest.mark.parametrize("seed", [0, 1])
def test_the_pruned_search_finds_what_the_exhaustive_one_finds(term, seed, monkeypatch):
    # the search prunes its (slave, triangle) and (slave, edge) candidates by matrix products
    # over each strip before its exact tests; handing the exact tests every candidate of every
    # strip instead must give the same pairing, to the bit
    from kiricalc.fe.contact import search

    c, disc = term
    rng = np.random.default_rng(seed)
    u = _fold(disc, 3e-4, 2e-4) + 2e-6 * rng.standard_normal(disc.ndof)
    surface = c.surface
    m = 2 * surface.samples

    def every_face(strips, P, origin, A, B, C, n, *rest):
        tr = np.repeat(np.arange(len(surface.triangles)), m)
        return surface.row_start[tr] + np.tile(np.arange(m), len(surface.triangles)), tr

    def every_edge(strips, P, origin, x, A, n, t1, *rest):
        ed = np.repeat(np.arange(len(t1)), m)
        return surface.row_start[t1[ed]] + np.tile(np.arange(m), len(t1)), ed

    for reach in (0.0, 2e-5):
        pruned = c.find_pairs(u, reach=reach)
        with monkeypatch.context() as patch:
            patch.setattr(search, "_face_candidates", every_face)
            patch.setattr(search, "_edge_candidates", every_edge)
            exhaustive = c.find_pairs(u, reach=reach)
        assert len(exhaustive) > 0
        for name in ("slave", "masters", "weights", "normal", "gap", "triangle"):
            assert np.array_equal(getattr(pruned, name), getattr(exhaustive, name)), name


def test_the_penalty_is_the_documented_one(term):
    # docs/fe.md: k = 10 mu_s over the finest sample spacing, 0.01 t_s; the energy 1/2 k A g^2
    # over the slaves behind the surface (a stiffness scaled by 0.1 fails here)
    c, disc = term
    assert c.k == pytest.approx(10 * MU / (0.01 * T_S), rel=1e-12)
    u = _fold(disc, 3e-4, 2e-4)
    p = c.find_pairs(u)
    assert len(p) > 0
    expected = 0.5 * 10 * MU / (0.01 * T_S) * np.sum(c.surface.area[p.slave] * p.gap**2)
    assert c.energy(u) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("frozen", [False, True])
def test_the_residual_newton_assembles_is_the_energy_s_gradient(term, frozen):
    # sparse_tangent's residual is what Newton solves with: it must be the energy's gradient,
    # the same as residual() (a sign flipped in one of them alone fails here)
    c, disc = term
    rng = np.random.default_rng(3)
    u = _fold(disc, 3e-4, 2e-4) + 1e-6 * rng.standard_normal(disc.ndof)
    if frozen:
        c.freeze(u)
    try:
        r, K = c.sparse_tangent(u)
        assert np.linalg.norm(r) > 0
        np.testing.assert_allclose(r, c.residual(u), rtol=1e-12, atol=1e-12 * np.abs(r).max())
        du = 1e-9 * rng.standard_normal(disc.ndof)
        h = 1e-3
        slope = (c.energy(u + h * du) - c.energy(u - h * du)) / (2 * h)
        assert r @ du == pytest.approx(slope, rel=1e-4)
        # and the push is outward: a step along -r lowers the penalty
        assert c.energy(u - 1e-3 * r / np.abs(r).max() * 1e-6) < c.energy(u)
    finally:
        c.thaw()
