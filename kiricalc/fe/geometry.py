"""Kirigami patterns as planar straight-line graphs: the substrate outline and the kirigami region.

Coordinates are those of the bonded (stretched) reference, in metres. Both
patterns have the mirror planes x = 0, y = 0 and x = y, so a pattern is always
given by its eighth 0 <= y <= x. ``model`` says which part is simulated: the
eighth, the quarter x, y >= 0 (the eighth and its mirror image in x = y) or the
whole; the larger meshes are the eighth's mirrored, so all three share one
discretisation (mesh.build_mesh).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import ArgumentError

__all__ = ["Pattern", "cross", "full_cover", "PATTERNS", "MODELS"]

#: the simulated part of a pattern: its symmetry reductions, smallest first
MODELS = ("eighth", "quarter", "full")


@dataclass(frozen=True)
class Pattern:
    """A PSLG for the triangulator with one seed point per region.

    Attributes
    ----------
    name : "cross" or "full"
    vertices : (N, 2) float, of the eighth 0 <= y <= x
    segments : (M, 2) int, constrained edges (outline and kirigami boundary)
    seeds : (R, 2) float, one point inside each region
    covered : (R,) bool, whether that region carries kirigami
    model : "eighth" (mirror planes y = 0 and x = y), "quarter" (x = 0 and y = 0) or "full"
    L : the pattern's size (tip to tip) [m]
    area_fraction : kirigami area / substrate area of the full pattern
    edge_segments : indices into ``segments`` of the kirigami's edges over bare substrate,
        where the mesh is refined (the kirigami ends there on a thin, soft membrane)
    """

    name: str
    vertices: np.ndarray
    segments: np.ndarray
    seeds: np.ndarray
    covered: np.ndarray
    model: str
    L: float
    area_fraction: float
    edge_segments: tuple = ()

    def __post_init__(self):
        if self.model not in MODELS:
            raise ArgumentError("model", f"must be one of {MODELS}; got {self.model!r}")

    @property
    def copies(self) -> int:
        """How many copies of the simulated part make the whole structure."""
        return {"eighth": 8, "quarter": 4, "full": 1}[self.model]


def cross(L=0.04, w_over_L=1.0 / 12.0, substrate_scale=1.1, model="eighth") -> Pattern:
    """The paper's cross on its diamond substrate (its Abaqus model's geometry).

    Arms of width w along x and y whose tip corners lie on the circle of radius
    L/2; the substrate is a square rotated 45° with its vertices on the axes at
    ``substrate_scale``·L/2.

    Examples
    --------
    >>> p = cross(0.04)
    >>> p.model, p.copies, round(p.area_fraction, 6)
    ('eighth', 8, 0.263045)
    """
    from ..patterns import cross_area_fraction

    if not L > 0:
        raise ArgumentError("L", f"must be > 0 m; got {L!r}")
    # the one formula and validity rule of the cross's coverage (kiricalc.patterns)
    fraction = float(cross_area_fraction(w_over_L, substrate_scale))
    w = w_over_L * L
    a = 0.5 * substrate_scale * L
    tip = np.sqrt(max((0.5 * L) ** 2 - (0.5 * w) ** 2, 0.0))
    # the eighth: origin, arm's tip on the axis, substrate vertex, mid-edge of the substrate on
    # the diagonal, the cross's inner corner (on the diagonal), arm's tip corner
    v = np.array(
        [[0, 0], [tip, 0], [a, 0], [a / 2, a / 2], [w / 2, w / 2], [tip, w / 2]], dtype=float
    )
    s = np.array(
        [
            [0, 1],
            [1, 2],
            [2, 3],
            [3, 4],
            [4, 0],  # outline of the eighth
            [1, 5],
            [5, 4],
        ]
    )  # kirigami boundary: tip, long side
    seeds = np.array([[tip / 2, w / 8], [0.6 * a, 0.2 * a]])
    covered = np.array([True, False])
    return Pattern("cross", v, s, seeds, covered, model, float(L), float(fraction), (5, 6))


def full_cover(L=0.04, model="eighth") -> Pattern:
    """Kirigami over the whole substrate: a square of side L (for tests).

    Examples
    --------
    >>> full_cover(0.02).area_fraction
    1.0
    """
    if not L > 0:
        raise ArgumentError("L", f"must be > 0 m; got {L!r}")
    h = 0.5 * L
    v = np.array([[0, 0], [h, 0], [h, h]], dtype=float)
    s = np.array([[0, 1], [1, 2], [2, 0]])
    seeds = np.array([[0.6 * h, 0.3 * h]])
    covered = np.array([True])
    return Pattern("full", v, s, seeds, covered, model, float(L), 1.0)


PATTERNS = {"cross": cross, "full": full_cover}
