"""Kirigami patterns as planar straight-line graphs: the substrate outline and the kirigami region.

Coordinates are those of the bonded (stretched) reference, in metres. A pattern
is given in full or as the quarter x >= 0, y >= 0 when the scene uses the two
mirror planes x = 0 and y = 0.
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
    vertices : (N, 2) float
    segments : (M, 2) int, constrained edges (outline and kirigami boundary)
    seeds : (R, 2) float, one point inside each region
    covered : (R,) bool, whether that region carries kirigami
    quarter : whether this is the quarter x, y >= 0 (mirror planes x = 0 and y = 0)
    L : the pattern's size (tip to tip) [m]
    area_fraction : kirigami area / substrate area of the full pattern
    """

    name: str
    vertices: np.ndarray
    segments: np.ndarray
    seeds: np.ndarray
    covered: np.ndarray
    quarter: bool
    L: float
    area_fraction: float


def _reflect(vertices, segments, seeds, covered):
    """The full pattern from its quarter by the mirrors x = 0 and y = 0."""
    all_v, all_s, all_seeds, all_cov = [], [], [], []
    offset = 0
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        all_v.append(vertices * np.array([sx, sy]))
        all_s.append(segments + offset)
        all_seeds.append(seeds * np.array([sx, sy]))
        all_cov.append(covered)
        offset += len(vertices)
    v = np.vstack(all_v)
    s = np.vstack(all_s)
    # merge the copies of points on the mirror lines
    key = np.round(v / (np.abs(v).max() * 1e-9 + 1e-300)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    v = v[first]
    s = inverse.ravel()[s]
    s = s[s[:, 0] != s[:, 1]]
    s = np.unique(np.sort(s, axis=1), axis=0)
    # segments that lay on a mirror line appear twice and are now interior: drop those
    mid = 0.5 * (v[s[:, 0]] + v[s[:, 1]])
    on_mirror = (np.abs(mid[:, 0]) < 1e-12 * np.abs(v).max()) | (np.abs(mid[:, 1]) < 1e-12 * np.abs(v).max())
    outline = np.abs(np.abs(mid[:, 0]) + np.abs(mid[:, 1]) - np.abs(v).max()) < 1e-9 * np.abs(v).max()
    s = s[~on_mirror | outline]
    return v, s, np.vstack(all_seeds), np.concatenate(all_cov)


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
    if not quarter:
        v, s, seeds, covered = _reflect(v, s, seeds, covered)
    return Pattern("cross", v, s, seeds, covered, quarter, float(L), float(fraction))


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
    if not quarter:
        v = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [0, 0]], dtype=float)
        s = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
        seeds = np.array([[0.5 * h, 0.3 * h]])
    return Pattern("full", v, s, seeds, covered, quarter, float(L), 1.0)


PATTERNS = {"cross": cross, "full": full_cover}
