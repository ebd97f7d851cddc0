"""Kirigami patterns as planar straight-line graphs: the substrate outline and the kirigami region.

Coordinates are those of the bonded (stretched) reference, in metres. Both
patterns have the mirror planes x = 0 and y = 0, so a pattern is always given
by its quarter x, y >= 0; ``quarter=False`` asks for the full model, whose mesh
is the quarter's mirrored (so quarter and full models share their discretisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Pattern", "cross", "full_cover", "PATTERNS"]


@dataclass(frozen=True)
class Pattern:
    """A PSLG for the triangulator with one seed point per region.

    Attributes
    ----------
    name : "cross" or "full"
    vertices : (N, 2) float, of the quarter x, y >= 0
    segments : (M, 2) int, constrained edges (outline and kirigami boundary)
    seeds : (R, 2) float, one point inside each region
    covered : (R,) bool, whether that region carries kirigami
    quarter : whether the model is the quarter (mirror planes x = 0 and y = 0) or the full one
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
    quarter: bool
    L: float
    area_fraction: float
    edge_segments: tuple = ()


def cross(L=0.04, w_over_L=1.0 / 12.0, substrate_scale=1.1, quarter=True) -> Pattern:
    """The paper's cross on its diamond substrate (NOTES.md).

    Arms of width w along x and y whose tip corners lie on the circle of radius
    L/2; the substrate is a square rotated 45° with its vertices on the axes at
    ``substrate_scale``·L/2.

    Examples
    --------
    >>> p = cross(0.04)
    >>> p.quarter, round(p.area_fraction, 6)
    (True, 0.263045)
    """
    if not 0 < w_over_L <= 2 ** -0.5:
        raise ValueError(f"argument 'w_over_L' must be in (0, 0.707107]; got {w_over_L!r}")
    if not L > 0:
        raise ValueError(f"argument 'L' must be > 0 m; got {L!r}")
    if substrate_scale < 1:
        raise ValueError(f"argument 'substrate_scale' must be >= 1; got {substrate_scale!r}")
    w = w_over_L * L
    a = 0.5 * substrate_scale * L
    tip = np.sqrt(max((0.5 * L) ** 2 - (0.5 * w) ** 2, 0.0))
    if tip + 0.5 * w > a * (1 - 1e-9):
        raise ValueError("the cross does not fit inside its substrate: 'substrate_scale' is too "
                         f"small for w/L = {w_over_L:g}; got {substrate_scale!r}")
    # quarter: origin, arm along x, corner, arm along y, substrate vertices
    v = np.array([[0, 0], [tip, 0], [a, 0], [0, a], [0, tip],
                  [tip, w / 2], [w / 2, w / 2], [w / 2, tip]], dtype=float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 0],      # outline of the quarter
                  [1, 5], [5, 6], [6, 7], [7, 4]])             # kirigami boundary
    seeds = np.array([[tip / 2, w / 4], [0.6 * a, 0.3 * a]])
    covered = np.array([True, False])
    fraction = (4 * w * tip - w * w) / (2 * a * a)  # two arms of length 2·tip, one overlap
    return Pattern("cross", v, s, seeds, covered, quarter, float(L), float(fraction), (5, 6, 7, 8))


def full_cover(L=0.04, quarter=True) -> Pattern:
    """Kirigami over the whole substrate: a square of side L (for tests).

    Examples
    --------
    >>> full_cover(0.02).area_fraction
    1.0
    """
    if not L > 0:
        raise ValueError(f"argument 'L' must be > 0 m; got {L!r}")
    h = 0.5 * L
    v = np.array([[0, 0], [h, 0], [h, h], [0, h]], dtype=float)
    s = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    seeds = np.array([[h / 2, h / 2]])
    covered = np.array([True])
    return Pattern("full", v, s, seeds, covered, quarter, float(L), 1.0)


PATTERNS = {"cross": cross, "full": full_cover}
