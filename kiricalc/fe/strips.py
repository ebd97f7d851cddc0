"""A boundary-layer mesh of the cross's eighth: structured arm, thin rows of bare substrate
beside it.

Where an arm's long side leaves the bare substrate, the thin, soft substrate bends
over a width of the order of its thickness (docs/fe.md, "Patterns and meshes").
Isotropic triangles fine enough for that width are wasted along the
arm, where the solution varies slowly. Here the arm is a structured grid of
elements that are long along the arm, and the substrate beside it gets a few rows
of equally long but thin elements; the rest of the bare substrate is triangulated
with the quality rule, graded from the rows' outer edge and the arm's tip.

The eighth is 0 <= y <= x: the arm along x of half width w/2 from the centre to its
tip, the cross's inner corner (w/2, w/2) on the diagonal.
"""

from __future__ import annotations

import numpy as np

from .._validate import ArgumentError
from .geometry import Pattern

__all__ = ["strip_cells", "strip_triangulation", "room_beside_the_tip"]


def room_beside_the_tip(pattern: Pattern) -> float:
    """How far beside the arm's long side, at its tip, the substrate reaches [m].

    The rows run to the tip, so they must be shallower than this (the substrate's
    edge x + y = a passes close to the arm's tip corner: 0.4 mm for the paper's cross).
    """
    v = pattern.vertices
    return float(v[2, 0] - v[1, 0] - v[4, 0])


class _Nodes:
    """Planar nodes numbered on first sight, found again by position."""

    def __init__(self, scale):
        self.tol = 1e-9 * scale
        self.ids = {}
        self.xy = []

    def __call__(self, x, y):
        key = (round(x / self.tol), round(y / self.tol))
        if key not in self.ids:
            self.ids[key] = len(self.xy)
            self.xy.append((x, y))
        return self.ids[key]


def _split(p, q, length):
    """Points from p to q (both included) about ``length`` apart."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    pieces = max(1, int(np.ceil(np.linalg.norm(q - p) / length - 1e-9)))
    return [p + t * (q - p) for t in np.arange(pieces + 1) / pieces]


def strip_triangulation(pattern: Pattern, h: float, along: float, across: int, offsets):
    """:func:`strip_cells` with every quadrilateral cut into two triangles (for tetrahedra).

    Each quadrilateral is cut along its diagonal from its lowest-numbered vertex.

    Returns
    -------
    vertices : (N, 2); triangles : (T, 3); covered : (T,) bool

    Examples
    --------
    >>> from kiricalc.fe.geometry import cross
    >>> v, t, c = strip_triangulation(cross(0.04), 0.04 / 12, 0.04 / 24, 1, [1e-4, 3e-4])
    >>> bool(c.any() and not c.all()), t.shape[1]
    (True, 3)
    """
    v, tri, tri_cov, quad, quad_cov = strip_cells(pattern, h, along, across, offsets)
    start = np.argmin(quad, axis=1)
    q = np.take_along_axis(quad, (start[:, None] + np.arange(4)) % 4, axis=1)
    halves = np.vstack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    return (v, np.vstack([tri, halves]), np.concatenate([tri_cov, quad_cov, quad_cov]))


def strip_cells(pattern: Pattern, h: float, along: float, across: int, offsets):
    """Mesh the cross's eighth with a structured arm and thin rows beside it.

    Parameters
    ----------
    pattern : Pattern
        ``geometry.cross`` (its eighth's vertices give the arm's tip and the substrate).
    h : float
        Target edge length of the bare substrate away from the arm [m].
    along : float
        Element length along the arm, in the arm and in the rows beside it [m].
    across : int
        Elements across the arm's half width.
    offsets : sequence of float
        Distances of the rows' outer edges from the arm's long side, increasing [m].

    Returns
    -------
    vertices : (N, 2)
    triangles : (T, 3), triangle_covered : (T,) bool
        The centre, the rows' ends at the diagonal, and the rest of the bare substrate.
    quads : (Q, 4), quad_covered : (Q,) bool
        The arm and the rows, counter-clockwise.

    Examples
    --------
    >>> from kiricalc.fe.geometry import cross
    >>> v, t, tc, q, qc = strip_cells(cross(0.04), 0.04 / 12, 0.04 / 24, 1, [1e-4, 3e-4])
    >>> bool(tc.any() and qc.any() and not qc.all()), q.shape[1]
    (True, 4)
    """
    import triangle

    if pattern.name != "cross":
        raise ArgumentError("pattern", f"must be the cross for a strip mesh; got {pattern.name!r}")
    for name, value in (("h", h), ("along", along)):
        if not value > 0:
            raise ArgumentError(name, f"must be > 0 m; got {value!r}")
    if not (int(across) == across >= 1):
        raise ArgumentError("across", f"must be a whole number >= 1; got {across!r}")
    v = pattern.vertices
    tip, a, w2 = float(v[1, 0]), float(v[2, 0]), float(v[4, 0])
    offsets = np.asarray(offsets, float)
    if len(offsets) and (offsets[0] <= 0 or np.any(np.diff(offsets) <= 0)):
        raise ArgumentError("offsets", f"must be positive and increasing; got {offsets.tolist()!r}")
    depth = float(offsets[-1]) if len(offsets) else 0.0
    room = room_beside_the_tip(pattern)
    if depth >= room:
        raise ArgumentError(
            "offsets",
            f"must end inside the substrate beside the arm's tip (< {room:.6g} m); got {depth!r}",
        )

    # along the arm: even pieces, and the rows' offsets (where the rows meet the diagonal);
    # a piece ending within half a piece beyond the rows would be a sliver there
    xs = np.linspace(w2, tip, max(1, int(np.ceil((tip - w2) / along - 1e-9))) + 1)
    xs = xs[(xs > w2 + depth + 0.5 * along) | (xs == w2) | (xs == tip)]
    X = np.unique(np.concatenate([xs, w2 + offsets]))
    ys = np.linspace(0.0, w2, int(across) + 1)
    rows = np.concatenate([[w2], w2 + offsets])

    node = _Nodes(pattern.L)
    tris, covered = [], []
    quads, quad_covered = [], []

    def cell(p00, p10, p11, p01, cov):
        quads.append((p00, p10, p11, p01))
        quad_covered.append(cov)

    # the centre: the triangle (0, 0), (w/2, 0), (w/2, w/2) on the across grid
    for i in range(1, len(ys)):
        for j in range(i):
            tris.append((node(ys[i - 1], ys[j]), node(ys[i], ys[j]), node(ys[i], ys[j + 1])))
            covered.append(True)
            if j + 1 <= i - 1:
                tris.append(
                    (node(ys[i - 1], ys[j]), node(ys[i], ys[j + 1]), node(ys[i - 1], ys[j + 1]))
                )
                covered.append(True)
    # the arm, w/2 <= x <= tip
    for i in range(len(X) - 1):
        for j in range(len(ys) - 1):
            cell(
                node(X[i], ys[j]),
                node(X[i + 1], ys[j]),
                node(X[i + 1], ys[j + 1]),
                node(X[i], ys[j + 1]),
                True,
            )
    # the rows beside the long side, each from the diagonal to the tip
    for k in range(1, len(rows)):
        lo, hi = rows[k - 1], rows[k]
        tris.append((node(lo, lo), node(hi, lo), node(hi, hi)))
        covered.append(False)
        xk = X[X >= hi - 1e-12 * pattern.L]
        for i in range(len(xk) - 1):
            cell(node(xk[i], lo), node(xk[i + 1], lo), node(xk[i + 1], hi), node(xk[i], hi), False)

    # the rest of the bare substrate: its outline with every boundary point given, so that the
    # triangulator adds none on it and the structured parts stay conforming. One Y protects
    # only segments on the convex hull; the rows' outer edge lies in a concavity: YY
    outline = [(tip, y) for y in ys[:-1]] + [(tip, y) for y in rows[:-1]]
    outline += [(x, rows[-1]) for x in X[::-1] if x > rows[-1] * (1 + 1e-12)]
    for p, q in (
        ((rows[-1], rows[-1]), (a / 2, a / 2)),
        ((a / 2, a / 2), (a, 0.0)),
        ((a, 0.0), (tip, 0.0)),
    ):
        outline += [tuple(x) for x in _split(p, q, h)[:-1]]
    outline = np.array(outline)
    n = len(outline)
    area = np.sqrt(3.0) / 4.0 * h * h
    out = triangle.triangulate(
        {"vertices": outline, "segments": np.column_stack([np.arange(n), (np.arange(n) + 1) % n])},
        f"pq30YYa{area:.20f}",
    )  # no exponent: "e" is a switch
    ids = np.array([node(x, y) for x, y in out["vertices"]])
    tris.extend(map(tuple, ids[out["triangles"]]))
    covered.extend([False] * len(out["triangles"]))
    return (
        np.array(node.xy),
        np.array(tris, dtype=np.int64),
        np.array(covered, dtype=bool),
        np.array(quads, dtype=np.int64).reshape(-1, 4),
        np.array(quad_covered, dtype=bool),
    )
