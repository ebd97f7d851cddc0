"""Compressible Mooney-Rivlin: energy, first Piola-Kirchhoff stress and its tangent, vectorised.

    W(F) = C1 (J^(-2/3) I1 − 3) + C2 (J^(-4/3) I2 − 3) + K/2 (J − 1)²

with C = FᵀF, I1 = tr C, I2 = ½(I1² − tr C²), I3 = det C = J². This is
Abaqus' MOONEY-RIVLIN with D1 = 2/K. F arrays have shape (3, 3, ...).

The tangent A_iJkL = ∂P_iJ/∂F_kL is written out in closed form (derived from
W(I1, I2, I3) by the chain rule; checked against finite differences in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MooneyRivlin", "bulk_modulus_for_poisson"]


def bulk_modulus_for_poisson(C1, C2, nu):
    """K that gives small-strain Poisson's ratio ``nu``: K = 2μ(1+ν)/(3(1−2ν)), μ = 2(C1+C2).

    Examples
    --------
    >>> round(bulk_modulus_for_poisson(22.1e3, 1.7e3, 0.45))
    460133
    """
    mu = 2.0 * (C1 + C2)
    return 2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


def _inv_t(F):
    """F^{-T} and det F for (3, 3, ...) arrays, by cofactors."""
    a, b, c = F[0, 0], F[0, 1], F[0, 2]
    d, e, f = F[1, 0], F[1, 1], F[1, 2]
    g, h, i = F[2, 0], F[2, 1], F[2, 2]
    cof = np.array(
        [
            [e * i - f * h, f * g - d * i, d * h - e * g],
            [c * h - b * i, a * i - c * g, b * g - a * h],
            [b * f - c * e, c * d - a * f, a * e - b * d],
        ]
    )
    J = a * cof[0, 0] + b * cof[0, 1] + c * cof[0, 2]
    return cof / J, J


@dataclass(frozen=True)
class MooneyRivlin:
    """Compressible Mooney-Rivlin constants [Pa]: C1, C2 and the bulk modulus K."""

    C1: float
    C2: float
    K: float

    @property
    def mu(self) -> float:
        """Small-strain shear modulus 2(C1 + C2) [Pa]."""
        return 2.0 * (self.C1 + self.C2)

    @property
    def poisson(self) -> float:
        """Small-strain Poisson's ratio (3K − 2μ)/(2(3K + μ))."""
        return (3.0 * self.K - 2.0 * self.mu) / (2.0 * (3.0 * self.K + self.mu))

    def _invariants(self, F):
        C = np.einsum("ki...,kj...->ij...", F, F)
        I1 = C[0, 0] + C[1, 1] + C[2, 2]
        trC2 = np.einsum("ij...,ji...->...", C, C)
        I2 = 0.5 * (I1 * I1 - trC2)
        G, J = _inv_t(F)
        return C, I1, I2, G, J

    def energy(self, F):
        """W [J/m³] at each point; +inf where J <= 0 (an inverted element)."""
        _, I1, I2, _, J = self._invariants(F)
        Jp = np.where(J > 0, J, 1.0)
        W = (
            self.C1 * (Jp ** (-2.0 / 3.0) * I1 - 3.0)
            + self.C2 * (Jp ** (-4.0 / 3.0) * I2 - 3.0)
            + 0.5 * self.K * (Jp - 1.0) ** 2
        )
        return np.where(J > 0, W, np.inf)

    def _derivatives(self, I1, I2, J):
        I3 = J * J
        W1 = self.C1 * I3 ** (-1.0 / 3.0)
        W2 = self.C2 * I3 ** (-2.0 / 3.0)
        W3 = (
            -self.C1 / 3.0 * I1 * I3 ** (-4.0 / 3.0)
            - 2.0 * self.C2 / 3.0 * I2 * I3 ** (-5.0 / 3.0)
            + 0.5 * self.K * (1.0 - 1.0 / J)
        )
        return I3, W1, W2, W3

    def stress(self, F):
        """First Piola-Kirchhoff stress P = ∂W/∂F [Pa], shape of F."""
        C, I1, I2, G, J = self._invariants(F)
        I3, W1, W2, W3 = self._derivatives(I1, I2, J)
        FC = np.einsum("ik...,kj...->ij...", F, C)
        B = I1 * F - FC
        return 2.0 * W1 * F + 2.0 * W2 * B + 2.0 * W3 * I3 * G

    def stress_and_tangent(self, F):
        """P [Pa] and A_iJkL = ∂P_iJ/∂F_kL [Pa], shapes (3, 3, ...) and (3, 3, 3, 3, ...)."""
        C, I1, I2, G, J = self._invariants(F)
        I3, W1, W2, W3 = self._derivatives(I1, I2, J)
        W13 = -self.C1 / 3.0 * I3 ** (-4.0 / 3.0)
        W23 = -2.0 * self.C2 / 3.0 * I3 ** (-5.0 / 3.0)
        W33 = (
            4.0 / 9.0 * self.C1 * I1 * I3 ** (-7.0 / 3.0)
            + 10.0 / 9.0 * self.C2 * I2 * I3 ** (-8.0 / 3.0)
            + 0.25 * self.K * I3 ** (-1.5)
        )
        FC = np.einsum("ik...,kj...->ij...", F, C)
        b = np.einsum("iK...,kK...->ik...", F, F)
        Bm = I1 * F - FC
        P = 2.0 * W1 * F + 2.0 * W2 * Bm + 2.0 * W3 * I3 * G
        eye = np.eye(3)
        outer = lambda X, Y: np.einsum("ij...,kl...->ijkl...", X, Y)  # noqa: E731
        shape = F.shape[2:]
        dd = np.einsum("ik,jl->ijkl", eye, eye).reshape((3, 3, 3, 3) + (1,) * len(shape))
        A = (2.0 * W1 + 2.0 * W2 * I1) * dd
        A = A + 4.0 * I3 * W13 * (outer(F, G) + outer(G, F))
        A = A + 4.0 * I3 * W23 * (outer(Bm, G) + outer(G, Bm))
        A = A + 4.0 * I3 * (W33 * I3 + W3) * outer(G, G)
        A = A + 4.0 * W2 * outer(F, F)
        # −2W2 (δ_ik C_LJ + F_iL F_kJ + b_ik δ_JL) − 2W3 I3 G_iL G_kJ
        A = A - 2.0 * W2 * (
            np.einsum("ik,lj...->ijkl...", eye, C)
            + np.einsum("il...,kj...->ijkl...", F, F)
            + np.einsum("ik...,jl->ijkl...", b, eye)
        )
        A = A - 2.0 * W3 * I3 * np.einsum("il...,kj...->ijkl...", G, G)
        return P, A
