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

__all__ = ["Pattern", "cross", "full_cover", "from_outlines", "PATTERNS", "MODELS"]

#: the simulated part of a pattern: its symmetry reductions, smallest first ("sector": between
#: two mirror lines of an outline pattern, at angles 0 and ``Pattern.angle``)
MODELS = ("eighth", "sector", "quarter", "half", "full")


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
    model : "eighth" (mirror planes y = 0 and x = y), "sector" (y = 0 and the line at
        ``angle``), "quarter" (x = 0 and y = 0) or "full"
    L : the pattern's size (tip to tip) [m]
    area_fraction : kirigami area / substrate area of the full pattern
    edge_segments : indices into ``segments`` of the kirigami's edges over bare substrate,
        where the mesh is refined (the kirigami ends there on a thin, soft membrane)
    kirigami_polygons, holes : an outline pattern's kirigami polygons and holes, as simulated
        (clipped to the sector): its triangles are kirigami where their centroids lie inside
        one, and ``seeds`` then is empty
    angle : the sector's opening [rad] (model "sector": π/k for a pattern with k mirror lines)
    outlined : the vertices already span the part simulated (an outline pattern's sector or
        whole), which the mesh then is not mirrored into; else they are the eighth 0 <= y <= x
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
    kirigami_polygons: tuple = ()
    holes: tuple = ()
    angle: float | None = None
    outlined: bool = False

    def __post_init__(self):
        if self.model not in MODELS:
            raise ArgumentError("model", f"must be one of {MODELS}; got {self.model!r}")
        if (self.model == "sector") != (self.angle is not None):
            raise ArgumentError("angle", "must be given for model 'sector' and only for it")

    @property
    def copies(self) -> int:
        """How many copies of the simulated part make the whole structure."""
        if self.model == "sector":
            return int(round(2.0 * np.pi / self.angle))
        return {"eighth": 8, "quarter": 4, "half": 2, "full": 1}[self.model]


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


def _clip(poly: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The part of a polygon where x·normal <= 0 (Sutherland-Hodgman against one half-plane)."""
    out = []
    m = len(poly)
    side = poly @ normal
    for i in range(m):
        p, q = poly[i], poly[(i + 1) % m]
        sp, sq = side[i], side[(i + 1) % m]
        if sp <= 0:
            out.append(p)
        if (sp < 0 < sq) or (sq < 0 < sp):
            out.append(p + (q - p) * (sp / (sp - sq)))
    return np.array(out).reshape(-1, 2)


def _wedge(poly: np.ndarray, angle: float) -> np.ndarray:
    """The part of a polygon in the wedge 0 <= θ <= angle (angle <= π)."""
    below = _clip(poly, np.array([0.0, -1.0]))  # y >= 0
    if len(below) < 3 or angle >= np.pi:
        return below
    return _clip(below, np.array([-np.sin(angle), np.cos(angle)]))


def _simple_graph(polygons, tol):
    """Vertices and segments of the polygons' edges, with shared points merged, every edge cut
    at the points that lie on it (collinear overlaps become shared segments), none repeated."""
    points = np.concatenate(polygons)
    key = np.round(points / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    vertices = points[first]
    inverse = inverse.ravel()
    segments, start = set(), 0
    for poly in polygons:
        m = len(poly)
        ids = inverse[start : start + m]
        start += m
        for i in range(m):
            a, b = int(ids[i]), int(ids[(i + 1) % m])
            if a == b:
                continue
            pa, pb = vertices[a], vertices[b]
            d = pb - pa
            length2 = float(d @ d)
            t = (vertices - pa) @ d / length2
            off = np.abs((vertices[:, 0] - pa[0]) * d[1] - (vertices[:, 1] - pa[1]) * d[0])
            on = np.flatnonzero((t > 1e-12) & (t < 1 - 1e-12) & (off <= tol * np.sqrt(length2)))
            chain = [a] + [int(j) for j in on[np.argsort(t[on])]] + [b]
            for p, q in zip(chain[:-1], chain[1:]):
                segments.add((min(p, q), max(p, q)))
    return vertices, np.array(sorted(segments))


def from_outlines(pattern, L=None, symmetry: bool = True) -> Pattern:
    """The planar graph of an outline pattern (:class:`kiricalc.patterns.Pattern`: the lotus, a
    polygon), scaled to size ``L`` [m] (its own by default).

    With ``symmetry`` and a pattern of k >= 2 mirror lines ("D<k>": one of them the x axis),
    the sector between the x axis and the line at π/k is simulated (model "sector", 2k copies);
    otherwise the whole (model "full"). The origin (the point held fixed) is a vertex, and in
    the whole a point on the +x axis too: the constraints hold the substrate's mid-plane there
    against rigid motion.

    Examples
    --------
    >>> from kiricalc import patterns
    >>> p = from_outlines(patterns.lotus())
    >>> p.model, p.copies, round(p.area_fraction, 6), len(p.kirigami_polygons)
    ('sector', 20, 0.595868, 1)
    >>> from_outlines(patterns.lotus(), symmetry=False).model
    'full'
    """
    from ..patterns import _inside

    k = 1.0 if L is None else float(L) / pattern.L
    if not k > 0:
        raise ArgumentError("L", f"must be > 0 m; got {L!r}")
    sub = pattern.substrate * k
    kir = tuple(q * k for q in pattern.kirigami)
    holes = tuple(q * k for q in pattern.holes)
    size = float(np.abs(sub).max())
    tol = 1e-9 * size
    origin = np.zeros((1, 2))
    if not _inside(origin, sub)[0] or any(_inside(origin, h)[0] for h in holes):
        raise ArgumentError(
            "pattern", "must hold the origin (the point held fixed) in its substrate"
        )
    folds = int(pattern.symmetry[1:]) if pattern.symmetry.startswith("D") else 1
    angle = np.pi / folds if symmetry and folds >= 2 else None
    extra = [origin]
    if angle is not None:
        sub = _wedge(sub, angle)
        kir = tuple(c for c in (_wedge(q, angle) for q in kir) if len(c) >= 3)
        holes = tuple(c for c in (_wedge(q, angle) for q in holes) if len(c) >= 3)
    else:
        # a point on the +x axis, inside the substrate and clear of every outline
        reach = float(np.max(sub[:, 0]))
        for t in (0.37, 0.29, 0.43, 0.21, 0.5, 0.13):
            cand = np.array([[t * reach, 0.0]])
            clear = all(
                np.min(np.hypot(*(q - cand).T)) > 0.02 * reach for q in (sub,) + kir + holes
            )
            if _inside(cand, sub)[0] and not any(_inside(cand, h)[0] for h in holes) and clear:
                extra.append(cand)
                break
        else:
            raise ArgumentError("pattern", "has no room on its +x axis for the point held in y")
    vertices, segments = _simple_graph((sub,) + kir + holes, tol)
    for p in extra:  # isolated vertices: the triangulation keeps them as nodes
        if np.min(np.hypot(*(vertices - p).T)) > tol:
            vertices = np.vstack([vertices, p])
    bare = [(a * k, b * k) for a, b in pattern.bare_edges()]
    edges = []
    for i, (a, b) in enumerate(segments):
        mid = 0.5 * (vertices[a] + vertices[b])
        for p, q in bare:
            d = q - p
            t = float((mid - p) @ d / (d @ d))
            if -1e-9 <= t <= 1 + 1e-9 and np.hypot(*(p + t * d - mid)) <= tol:
                edges.append(i)
                break
    return Pattern(
        pattern.name,
        vertices,
        segments,
        np.zeros((0, 2)),
        np.zeros(0, dtype=bool),
        "sector" if angle is not None else "full",
        float(pattern.L * k),
        float(pattern.n),
        tuple(edges),
        kir,
        holes,
        angle,
        outlined=True,
    )
