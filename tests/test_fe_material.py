import numpy as np
import pytest

from kiricalc.fe.material import MooneyRivlin, bulk_modulus_for_poisson

LAWS = [
    MooneyRivlin(22.06e3, 1.656e3, 2e5),
    MooneyRivlin(-2.6e3, 185.8e3, 4e6),
    MooneyRivlin(17.88e3, 84.45e3, bulk_modulus_for_poisson(17.88e3, 84.45e3, 0.475)),
]
rng = np.random.default_rng(7)
F = np.eye(3)[:, :, None] + 0.25 * rng.standard_normal((3, 3, 6))


@pytest.mark.parametrize("law", LAWS)
def test_stress_is_energy_gradient(law):
    h = 1e-6
    P = law.stress(F)
    for k in range(3):
        for m in range(3):
            dF = np.zeros_like(F)
            dF[k, m] = h
            fd = (law.energy(F + dF) - law.energy(F - dF)) / (2 * h)
            np.testing.assert_allclose(P[k, m], fd, rtol=1e-6, atol=1e-6 * np.abs(P).max())


@pytest.mark.parametrize("law", LAWS)
def test_tangent_is_stress_gradient(law):
    h = 1e-6
    P, A = law.stress_and_tangent(F)
    np.testing.assert_allclose(P, law.stress(F), rtol=1e-13)
    for k in range(3):
        for m in range(3):
            dF = np.zeros_like(F)
            dF[k, m] = h
            fd = (law.stress(F + dF) - law.stress(F - dF)) / (2 * h)
            np.testing.assert_allclose(A[:, :, k, m], fd, rtol=1e-6, atol=1e-6 * np.abs(A).max())


def test_natural_state_is_stress_free_and_small_strain_constants():
    law = LAWS[0]
    eye = np.eye(3)[:, :, None]
    assert law.energy(eye)[0] == 0.0
    assert np.abs(law.stress(eye)).max() == 0.0
    # uniaxial small strain: σ_xx / ε_xx under free lateral contraction -> E = 2μ(1+ν)
    nu = law.poisson
    eps = 1e-7
    Fu = np.diag([1 + eps, 1 - nu * eps, 1 - nu * eps])[:, :, None]
    E = 2 * law.mu * (1 + nu)
    assert law.stress(Fu)[0, 0, 0] / eps == pytest.approx(E, rel=1e-5)
    assert abs(law.stress(Fu)[1, 1, 0]) < 1e-5 * E * eps
    assert bulk_modulus_for_poisson(1.0, 2.0, 0.25) == pytest.approx(2 * 6 * 1.25 / (3 * 0.5))


def test_inverted_element_has_infinite_energy():
    assert np.isinf(LAWS[0].energy(np.diag([1.0, 1.0, -1.0])[:, :, None])[0])


@pytest.mark.parametrize("name", ["substrate-fe", "kg-fe", "kw"])
@pytest.mark.parametrize("lam", [1.05, 1.4, 2.0, 3.0])
def test_isochoric_equibiaxial_state_matches_the_closed_form(name, lam):
    # at J = 1 the bulk term vanishes, so the FE's energy and its Cauchy stress difference
    # σ_xx − σ_zz are those of the incompressible closed form (σ_zz = 0 there by the pressure);
    # a C1 <-> C2 swap keeps μ = 2(C1 + C2) and every finite-difference test, but not these
    from kiricalc.materials import mr_energy, mr_stress, preset

    m = preset(name)
    law = MooneyRivlin(float(m.C1), float(m.C2), 1e7)
    F = np.diag([lam, lam, lam**-2])[:, :, None]
    W = float(law.energy(F)[0])
    P = law.stress(F)[:, :, 0]
    sigma = P @ F[:, :, 0].T  # J = 1: Cauchy = P Fᵀ
    assert W == pytest.approx(float(mr_energy(m.C1, m.C2, lam=lam)), rel=1e-13)
    assert sigma[0, 0] - sigma[2, 2] == pytest.approx(
        float(mr_stress(m.C1, m.C2, lam=lam)), rel=1e-12
    )
    assert sigma[0, 0] == pytest.approx(sigma[1, 1], rel=1e-14)
