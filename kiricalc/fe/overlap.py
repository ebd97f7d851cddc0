"""Does the free surface beside the kirigami's edge pass through itself?

Where the kirigami ends on the bare substrate (a cross's arm, a petal's side, a polygon's edge),
the substrate's surface folds into a crease under the kirigami's edge. Without contact (the
``contact`` effect, on by default) the crease's lip goes through the kirigami's side face once
the substrate has two element layers, and through the surface beside it with four. Such a state
is not a possible deformation, and its energy and H/L cannot be trusted. This module looks for
that overlap in cross-sections across every such edge (the bands of :mod:`kiricalc.fe.edges`):
in each one the deformed outline, from the kirigami's far face down its side to the corner and
out along the bare substrate's surface, must be a simple curve.

A full cover has no free surface beside any kirigami, and nothing to check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "EdgeCheck",
    "check_edges",
    "crossings",
    "section_outline",
    "stack_corners",
    "substrate_thickness",
    "winding_numbers",
]


@dataclass
class EdgeCheck:
    """The outline check of one state.

    Attributes
    ----------
    sections : how many outlines were checked (sections along the arm x corners of the stack)
    overlapping : how many of them cover some of the section twice, by more than the tolerance
    fold_depth : how far the bare surface folds back under the arm, past the line of the
        kirigami's deformed side face through the corner [m]; the largest over the sections
        (0 where the surface stays outside: no crease)
    """

    sections: int
    overlapping: int
    fold_depth: float
    overlap_area: float = 0.0  # the largest area covered twice in one section [m²]

    @property
    def overlap(self) -> bool:
        return self.overlapping > 0


def crossings(curve: np.ndarray) -> int:
    """Number of pairs of non-adjacent segments of a polyline ``curve`` (n, 2) that cross.

    Only proper crossings count (each segment's end points strictly on either side of the
    other's line), so a curve that touches itself at a point, or runs along itself, does not.

    >>> crossings(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]))         # a U: simple
    0
    >>> crossings(np.array([[0, 0], [1, 1], [1, 0], [0, 1]]))         # a bow tie
    1
    """
    return len(_crossing_pairs(np.asarray(curve, dtype=float)))


def _crossing_pairs(p):
    """(i, j) of the crossing segments of the polyline p, i < j - 1."""
    a, b = p[:-1], p[1:]
    d = b - a

    def side(origin, direction, q):
        # sign of the cross product: which side of each segment's line q lies on
        return direction[:, None, 0] * (q[None, :, 1] - origin[:, None, 1]) - direction[
            :, None, 1
        ] * (q[None, :, 0] - origin[:, None, 0])

    s1, s2 = side(a, d, a), side(a, d, b)  # [i, j]: a_j, b_j against segment i
    cross = (s1 * s2 < 0) & (s1.T * s2.T < 0)  # and a_i, b_i against segment j
    n = len(a)
    far = np.triu(np.ones((n, n), dtype=bool), k=2)
    return np.argwhere(cross & far)


def stack_corners(layers):
    """(interface z, the kirigami's far face z) of each kirigami layer, in the mesh [m]."""
    tops = np.cumsum([s.thickness for s in layers])
    sub = [s.name for s in layers].index("substrate")
    out = []
    for i, s in enumerate(layers):
        if i < sub:
            out.append((tops[i], tops[i] - s.thickness))  # below: meets the substrate at its top
        elif i > sub:
            out.append((tops[i] - s.thickness, tops[i]))
    return out


def winding_numbers(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """How many times the closed ``polygon`` (n, 2) winds around each of ``points`` (m, 2).

    >>> square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> winding_numbers(square, np.array([[0.5, 0.5], [2, 0.5]])).tolist()
    [1, 0]
    """
    a = polygon[None, :, :] - points[:, None, :]
    b = np.roll(polygon, -1, axis=0)[None, :, :] - points[:, None, :]
    angle = np.arctan2(
        a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], np.einsum("mni,mni->mn", a, b)
    )
    return np.rint(angle.sum(axis=1) / (2 * np.pi)).astype(int)


def _overlap_area(polygon, near, pixel):
    """Area covered twice (or inside out) by the closed ``polygon`` around the points ``near``.

    ``near`` holds the outline between its first and last crossing segments, the part that
    loops over the rest; the area is counted on a raster of their bounding box.
    """
    lo, hi = near.min(axis=0), near.max(axis=0)
    pad = 0.05 * (hi - lo).max()
    lo, hi = lo - pad, hi + pad
    n = np.minimum(np.ceil((hi - lo) / pixel).astype(int), 200)
    step = (hi - lo) / n
    gx, gy = np.meshgrid(
        lo[0] + step[0] * (np.arange(n[0]) + 0.5), lo[1] + step[1] * (np.arange(n[1]) + 0.5)
    )
    w = winding_numbers(polygon, np.c_[gx.ravel(), gy.ravel()])
    # the material's own orientation is that of the polygon's signed area
    o = (
        1
        if 0.5
        * np.sum(
            polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]
        )
        > 0
        else -1
    )
    return float(np.count_nonzero((w != 0) & (w != o)) * step[0] * step[1])


def substrate_thickness(layers) -> float:
    """The substrate's thickness as the mesh holds it [m]."""
    return next(s.thickness for s in layers if s.name == "substrate")


def section_outline(basis, u, band, layers, s, corner, samples=120):
    """The deformed outline across the edge ``band`` (:class:`kiricalc.fe.edges.EdgeBand`) at
    arc length ``s`` along it, in the plane normal to the edge's deformed direction there,
    relative to the corner [m].

    ``corner`` indexes the kirigami layers on the substrate (``stack_corners``: bottom first).
    Returns (plane, n_out, n_side): the points (k, 2), the first ``n_out`` of them the outline
    (``n_side`` down the side face, then out along the bare surface), the rest its closure
    through the material.
    """
    P, n_out, n_side = _section_points(band, layers, s, corner, samples)
    return _deformed_section(P, basis.probes(P), u, n_out, n_side)


def _section_points(band, layers, s, corner, samples):
    """The reference points of :func:`section_outline` (3, k + 2): the outline, its closure and
    two points along the edge beside the corner; with n_out and n_side."""
    t_s = substrate_thickness(layers)
    eps = 1e-7 * float(np.abs(band.points).max())
    # two substrate thicknesses out, or less where another outline or a mirror plane is near
    out = float(min(2.0 * t_s, 0.8 * band.room(np.array([s]))[0]))
    near, far = stack_corners(layers)[corner]
    inward = np.sign(far - near)  # from the corner into the kirigami
    zk = np.linspace(far - inward * eps, near, samples // 3)
    os_ = np.linspace(eps, out, samples)
    # (offset from the edge toward the bare substrate, z)
    pts = np.vstack(
        [np.r_[np.full(zk.size, -eps), os_], np.r_[zk, np.full(os_.size, near - inward * eps)]]
    )
    # the closure through the material, from the bare surface's end back to the kirigami's
    # far face: down into the substrate, under the kirigami, up through it
    o_in = -float(min(t_s, 0.5 * band.depth(np.array([s]))[0]))
    z_in = near - inward * 0.5 * t_s
    legs = [
        np.linspace(c0, c1, 12)[1:]
        for c0, c1 in (
            ((out, near - inward * eps), (out, z_in)),
            ((out, z_in), (o_in, z_in)),
            ((o_in, z_in), (o_in, far - inward * eps)),
            ((o_in, far - inward * eps), (-eps, far - inward * eps)),
        )
    ]
    n_out = pts.shape[1]
    pts = np.hstack([pts, np.vstack(legs)[:-1].T])
    xy, _, normal = band.at(np.array([s]))
    # the corner's neighbours along the edge give the edge's direction there
    dx = 0.25 * t_s
    ends, _, en = band.at(np.clip([s - dx, s + dx], 0.0, band.length))
    ends = ends - eps * en
    plane = xy[0][:, None] + pts[0][None, :] * normal[0][:, None]
    P = np.hstack(
        [np.vstack([plane, pts[1]]), np.vstack([ends.T, np.full(2, near - inward * eps)])]
    )
    return P, n_out, zk.size


def _deformed_section(P, M, u, n_out, n_side):
    """section_outline's plane coordinates from its reference points P and their probes M."""
    U = u.reshape(-1, 3)
    q = P + np.stack([M @ U[:, i] for i in range(3)])
    t = q[:, -1] - q[:, -2]
    t /= np.linalg.norm(t)
    q = q[:, :-2]
    corner_x = q[:, n_side]
    e1 = q[:, n_out - 1] - corner_x  # outward along the bare surface ...
    e1 -= (e1 @ t) * t
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(t, e1)  # ... and across it
    rel = q - corner_x[:, None]
    return np.vstack([rel.T @ e1, rel.T @ e2]).T, n_out, n_side


def _probes(disc, P):
    """disc's basis probed at the points P, once per discretisation and point set (the
    sections are the same at every state: finding the points' elements is most of a check)."""
    cache = disc.__dict__.setdefault("_section_probes", {})
    key = (P.shape, P.tobytes())
    if key not in cache:
        from .._validate import InternalError

        try:
            cache[key] = disc.probes(P)
        except ValueError as err:
            # the sections are laid out from the pattern's own geometry: a point outside the
            # mesh is this module's fault, not the design's
            raise InternalError(f"the fold check's sections leave the mesh ({err})") from None
    return cache[key]


def check_edges(
    disc, u, pattern, layers, sections: int = 8, samples: int = 120, tolerance: float = 0.03
) -> EdgeCheck | None:
    """Check the outline across every kirigami edge over bare substrate in cross-sections.

    ``layers`` are the stack's layers bottom up with their mesh thicknesses (the substrate at
    its natural thickness, as the mesh holds it). Each edge band
    (:func:`kiricalc.fe.edges.edge_bands`) gets up to ``sections`` sections about 1.25
    substrate thicknesses apart along its checked stretch. The outline follows the kirigami's
    side face from its far face to the substrate and the bare substrate's surface out to two
    substrate thicknesses (less where another outline is near), sampled ``samples`` times along
    the surface with the elements' own shape functions, and is compared in the plane normal to
    the edge's deformed direction there (:func:`section_outline`). Where it crosses itself, the
    outline is closed through the material and the area it covers twice is measured; an outline
    overlaps when that area exceeds (tolerance·t_s)². That leaves out what the contact penalty
    lets through: at λ = 2.0 on level 1 its gaps reach 10.6 µm and √area 0.021 t_s, where the
    folds of a model without contact measure 0.086 t_s and more (docs/fe.md). Returns None for
    a pattern without kirigami edges over bare substrate.
    """
    from .edges import edge_bands

    t_s = substrate_thickness(layers)
    bands = edge_bands(pattern, t_s)
    if not bands:
        return None
    overlapping, checked, depth, worst = 0, 0, 0.0, 0.0
    laid = []
    for band in bands:
        s0, s1 = band.check
        count = int(np.clip(np.ceil((s1 - s0) / (1.25 * t_s)), 2, max(sections, 2)))
        for s in np.linspace(s0, s1, count):
            for corner in range(len(stack_corners(layers))):
                laid.append(_section_points(band, layers, float(s), corner, samples))
    M = _probes(disc, np.hstack([p[0] for p in laid]))
    start = 0
    for P, n_out, n_side in laid:
        rows = slice(start, start + P.shape[1])
        start += P.shape[1]
        plane, n_out, n_side = _deformed_section(P, M[rows], u, n_out, n_side)
        outline = plane[:n_out]
        checked += 1
        hits = _crossing_pairs(outline)
        if len(hits):
            area = _overlap_area(plane, outline[hits.min() : hits.max() + 2], 0.002 * t_s)
            worst = max(worst, area)
            overlapping += area > (tolerance * t_s) ** 2
        # the side face's deformed direction away from the corner, in that plane
        side_dir = outline[0] / np.linalg.norm(outline[0])
        normal = np.array([-side_dir[1], side_dir[0]])
        normal *= np.sign(normal @ outline[-1])  # points out over the bare substrate
        depth = max(depth, float(-(outline[n_side:] @ normal).min()))
    return EdgeCheck(checked, overlapping, max(depth, 0.0), worst)
