"""Where the kirigami ends on bare substrate: the bands beside those edges that the contact
and the fold check watch.

Beside a kirigami edge over bare substrate the substrate's surface folds into a crease under
the edge (docs/fe.md). The crease lies in a band: along the edge, from the kirigami's side
face out over the bare surface. An :class:`EdgeBand` is one such band in the simulated part's
reference plane: a chain of the pattern's edge segments that runs on without a sharp turn,
the side of it where the substrate is bare, how far out the band may reach at each point
before it meets another outline or a mirror line, and the stretches along it that the contact
surface (:mod:`kiricalc.fe.contact.surface`) and the fold check (:mod:`kiricalc.fe.overlap`)
cover.

The cross's bands are its arms' long sides, laid out from its own geometry. Any other pattern's
come from its edge segments (:attr:`kiricalc.fe.geometry.Pattern.edge_segments`): chained where
they turn by less than :data:`CHAIN_TURN`, their room measured by casting rays across them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["CHAIN_TURN", "EdgeBand", "chain_count", "cross_arm_sides", "edge_bands"]

#: edge segments that meet at a turn below this [rad] make one band (a polygon's arc)
CHAIN_TURN = np.radians(30.0)


@dataclass(frozen=True)
class EdgeBand:
    """A band beside a kirigami edge over bare substrate, in the reference plane [m].

    Attributes
    ----------
    points : (k, 2) the edge's chain of vertices, k >= 2
    normals : (k − 1, 2) each segment's unit normal toward the bare substrate
    contact : (start, stop) the arc length along the chain that the contact surface covers
    check : (start, stop) the arc length that the fold check's sections span
    width : how far out over the bare substrate the contact surface reaches
    room : arc length → the distance out over the bare substrate to the nearest other outline
        or mirror line (array in, array out)
    depth : arc length → the distance into the kirigami to the nearest other outline or mirror
        line (the fold check closes its outlines through the material within half of it)
    rows : rows of the contact surface along ``contact``
    """

    points: np.ndarray
    normals: np.ndarray
    contact: tuple[float, float]
    check: tuple[float, float]
    width: float
    room: Callable[[np.ndarray], np.ndarray]
    depth: Callable[[np.ndarray], np.ndarray]
    rows: int

    @property
    def length(self) -> float:
        """The chain's arc length [m]."""
        return float(np.hypot(*np.diff(self.points, axis=0).T).sum())

    def at(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The points at arc lengths ``s`` along the chain, the unit tangents there and the
        normals toward the bare substrate, each (m, 2); at a vertex the next segment's."""
        return _along(self.points, self.normals, s)


def _along(points, normals, s):
    """:meth:`EdgeBand.at` of the chain ``points`` with segment ``normals``."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    d = np.diff(points, axis=0)
    seg = np.hypot(*d.T)
    start = np.r_[0.0, np.cumsum(seg)[:-1]]
    k = np.clip(np.searchsorted(start, s, side="right") - 1, 0, len(seg) - 1)
    t = d[k] / seg[k, None]
    return points[k] + (s - start[k])[:, None] * t, t, normals[k]


def cross_arm_sides(model: str) -> list[tuple[int, float]]:
    """The cross's arm sides that the simulated part holds, as (quarter turns about z of the +x
    arm, side: +1 for y > 0 before the turn, −1 for y < 0).

    >>> cross_arm_sides("eighth"), cross_arm_sides("quarter")
    ([(0, 1.0)], [(0, 1.0), (1, -1.0)])
    """
    if model == "eighth":
        return [(0, 1.0)]
    if model == "quarter":
        # the +x arm's side y > 0 and the +y arm's side x > 0 (the +x arm's y < 0 turned by 90°)
        return [(0, 1.0), (1, -1.0)]
    if model == "half":
        # y >= 0: the +x arm's side y > 0, both sides of the +y arm, the −x arm's side y > 0
        return [(0, 1.0), (1, 1.0), (1, -1.0), (2, -1.0)]
    return [(turns, side) for turns in range(4) for side in (1.0, -1.0)]


def edge_bands(pattern, t_s: float) -> list[EdgeBand]:
    """The bands beside every kirigami edge over bare substrate in the part ``pattern``
    (:class:`kiricalc.fe.geometry.Pattern`) simulates, for a substrate ``t_s`` [m] thick as
    the mesh holds it: the crease is about a substrate thickness wide, so a band reaches two
    thicknesses out where it has the room.

    Examples
    --------
    >>> from kiricalc.fe.geometry import cross
    >>> [b.points.tolist() for b in edge_bands(cross(0.04), 1.1e-3)]  # doctest: +ELLIPSIS
    [[[0.00166..., 0.00166...], [0.0199..., 0.00166...]]]
    """
    if pattern.name == "cross" and not pattern.outlined:
        return _cross_bands(pattern, t_s)
    if not len(pattern.edge_segments):
        return []
    return [b for b in (_band(pattern, c, t_s) for c in _chains(pattern)) if b is not None]


def chain_count(pattern) -> int:
    """How many runs of kirigami edge over bare substrate ``pattern`` simulates: the bands
    :func:`edge_bands` lays out when each has room.

    >>> from kiricalc.fe.geometry import cross
    >>> chain_count(cross(0.04)), chain_count(cross(0.04, model="full"))
    (1, 8)
    """
    if pattern.name == "cross" and not pattern.outlined:
        return len(cross_arm_sides(pattern.model))
    return len(_chains(pattern)) if len(pattern.edge_segments) else 0


def _cross_bands(pattern, t_s):
    """The long sides of the cross's arms (:func:`kiricalc.fe.geometry.cross` lists the
    eighth's vertices: the arm's tip corner, its inner corner and the substrate's vertex)."""
    v = pattern.vertices
    half_w, tip, a = float(v[4, 0]), float(v[1, 0]), float(v[2, 0])
    length = tip - half_w
    eighth = pattern.model == "eighth"

    def room(s):
        x = half_w + np.asarray(s, dtype=float)
        out = a - x - half_w  # the substrate's edge x + y = a
        # the eighth ends at its mirror plane y = x: beyond it lies the fold's own image
        return np.minimum(out, x - half_w) if eighth else out

    width = min(2.0 * t_s, 0.4 * length)
    # the contact: from where the band clears the mirror plane x = y to where it still clears
    # the substrate's edge x + y = a; the check: clear of the centre's corner and of the tip
    contact = (width, min(length, a - 2.0 * half_w - 1.25 * width))
    check = (0.25 * length, 0.85 * length)

    def depth(s):
        return np.full(np.shape(s), half_w)  # the arm's mid-line, a mirror plane

    bands = []
    for turns, side in cross_arm_sides(pattern.model):
        c, s = np.cos(0.5 * np.pi * turns), np.sin(0.5 * np.pi * turns)
        R = np.array([[c, -s], [s, c]])
        pts = np.array([[half_w, side * half_w], [tip, side * half_w]]) @ R.T
        normal = (R @ np.array([0.0, side]))[None, :]
        bands.append(EdgeBand(pts, normal, contact, check, width, room, depth, 25))
    return bands


def _outline_segments(pattern):
    """Every segment of the simulated part's graph, as start and end points (S, 2) each."""
    seg = np.asarray(pattern.segments)
    return pattern.vertices[seg[:, 0]], pattern.vertices[seg[:, 1]]


def _in_kirigami(pattern, pts):
    from ..patterns import _inside

    inside = np.zeros(len(pts), dtype=bool)
    for poly in pattern.kirigami_polygons:
        inside |= _inside(pts, poly)
    for poly in pattern.holes:
        inside &= ~_inside(pts, poly)
    return inside


def _chains(pattern):
    """The edge segments joined into chains that turn by less than CHAIN_TURN at each vertex,
    each a list of vertex indices walked with the bare substrate on the right."""
    V = pattern.vertices
    seg = np.asarray(pattern.segments)[list(pattern.edge_segments)]
    tol = 1e-6 * pattern.L
    oriented = []
    for i, j in seg:
        d = V[j] - V[i]
        right = np.array([d[1], -d[0]]) / np.hypot(*d)
        probe = 0.5 * (V[i] + V[j]) + tol * right
        # the kirigami lies on the left of the walk, the bare substrate on the right
        oriented.append((j, i) if _in_kirigami(pattern, probe[None])[0] else (i, j))
    starts = {}
    for k, (i, _) in enumerate(oriented):
        starts.setdefault(i, []).append(k)
    ends = {}
    for k, (_, j) in enumerate(oriented):
        ends.setdefault(j, []).append(k)

    def direction(k):
        i, j = oriented[k]
        d = V[j] - V[i]
        return d / np.hypot(*d)

    def follows(k):
        # the one segment that goes on from k's end without a sharp turn
        j = oriented[k][1]
        nxt = starts.get(j, [])
        if len(nxt) != 1 or len(ends.get(j, [])) != 1:
            return None
        t0, t1 = direction(k), direction(nxt[0])
        turn = abs(np.arctan2(t0[0] * t1[1] - t0[1] * t1[0], t0 @ t1))
        return nxt[0] if turn < CHAIN_TURN else None

    after = {k: follows(k) for k in range(len(oriented))}
    before = {n: k for k, n in after.items() if n is not None}
    chains, used = [], set()
    for k in range(len(oriented)):
        if k in used:
            continue
        first = k
        while first in before and before[first] not in used and before[first] != k:
            first = before[first]
        chain, cur = [oriented[first][0]], first
        while cur is not None and cur not in used:
            used.add(cur)
            chain.append(oriented[cur][1])
            cur = after[cur]
        chains.append(chain)
    return chains


def _ray_distances(P, D, A, B, skip):
    """Distance from each point P (m, 2) along its unit direction D (m, 2) to the first of the
    segments A→B (S, 2 each) it meets beyond ``skip`` [m] (inf where it meets none)."""
    E = B - A
    # P + t D = A + w E: solve for t and w per point and segment
    det = D[:, None, 0] * (-E[None, :, 1]) - D[:, None, 1] * (-E[None, :, 0])
    R = A[None, :, :] - P[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (R[..., 0] * (-E[None, :, 1]) - R[..., 1] * (-E[None, :, 0])) / det
        w = (D[:, None, 0] * R[..., 1] - D[:, None, 1] * R[..., 0]) / det
    hit = (np.abs(det) > 1e-14) & (t > skip) & (w >= -1e-12) & (w <= 1 + 1e-12)
    return np.where(hit, t, np.inf).min(axis=1)


def _band(pattern, chain, t_s):
    """The band beside one chain of edge segments, or None when it has no room for one."""
    V = pattern.vertices
    pts = V[chain]
    d = np.diff(pts, axis=0)
    seg = np.hypot(*d.T)
    normals = np.c_[d[:, 1], -d[:, 0]] / seg[:, None]
    length = float(seg.sum())
    A, B = _outline_segments(pattern)
    skip = 1e-7 * pattern.L
    s = np.linspace(0.0, length, max(200, int(np.ceil(length / (0.05 * t_s))) + 1))
    p, _, n = _along(pts, normals, s)
    out = _ray_distances(p, n, A, B, skip)
    into = _ray_distances(p, -n, A, B, skip)
    out = np.minimum(out, 10.0 * t_s)  # no outline near: the band's own width bounds it

    def room(q, s=s, out=out):
        return np.interp(q, s, out)

    def depth(q, s=s, into=into):
        return np.interp(q, s, into)

    width = min(2.0 * t_s, 0.4 * length)
    # an end that is not on a mirror line meets another edge (or the outline) at a corner,
    # whose bands would overlap the chain's: the band stops a width short of it
    start = 0.0 if _on_mirror(pattern, pts[0]) else width
    stop = length if _on_mirror(pattern, pts[-1]) else length - width
    ok = (s >= start) & (s <= stop) & (out >= 0.5 * width) & np.isfinite(into)
    if not ok.any():
        return None
    # the longest run of samples with room
    edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(int), 0]))
    runs = edges.reshape(-1, 2)
    lo, hi = runs[np.argmax(runs[:, 1] - runs[:, 0])]
    s0, s1 = float(s[lo]), float(s[hi - 1])
    if s1 - s0 < 0.5 * t_s:
        return None
    margin = 0.1 * (s1 - s0)
    rows = int(np.clip(np.ceil((s1 - s0) / (0.55 * t_s)) + 1, 3, 40))
    return EdgeBand(pts, normals, (s0, s1), (s0 + margin, s1 - margin), width, room, depth, rows)


def _on_mirror(pattern, point) -> bool:
    """Whether ``point`` lies on one of the simulated sector's mirror lines."""
    if pattern.model != "sector":
        return False
    tol = 1e-6 * pattern.L
    line = np.array([np.cos(pattern.angle), np.sin(pattern.angle)])
    return bool(abs(point[1]) < tol or abs(line[0] * point[1] - line[1] * point[0]) < tol)
