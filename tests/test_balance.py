import numpy as np
import pytest
import refs
from refs import assert_rel

import kiricalc as k


@pytest.mark.parametrize("eps", [0.0, 1e-12, 1e-6, 0.2, 1.0, 10.0, 999.0])
def test_curvature_part1(eps):
    got = k.curvature(209.44, 5.3579e-3, eps=eps)
    if eps == 0:
        assert got == 0.0
    else:
        assert_rel(got, refs.kappa(209.44, 5.3579e-3, eps), where=f"kappa eps={eps}")


def test_curvature_from_linear_energy_is_part1():
    eps = np.array([1e-9, 0.3, 2.0])
    U = 0.5 * 209.44 * eps**2
    np.testing.assert_allclose(
        k.curvature_from_energy(U, 1e-3, eps=eps), k.curvature(209.44, 1e-3, eps=eps), rtol=1e-15
    )


def test_mismatch_strain_precise_near_one():
    assert k.mismatch_strain(eps=1e-12) == pytest.approx(1e-12, rel=1e-15)
    assert k.mismatch_strain(lam=2.0) == 0.5
