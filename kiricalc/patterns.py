"""Kirigami patterns that own their geometry: outline, kirigami region, coverage n, symmetry.

A pattern is a substrate outline with one or more kirigami polygons bonded on it, and
optionally holes cut through every layer. Each knows its area fraction n (the ``n`` of eqs.
be1 and be3: kirigami area over substrate area), its tip-to-tip size L, its mirror symmetry
and the edges where the kirigami ends on bare substrate. Registered patterns:

- ``cross``: the paper's cross on a diamond substrate (its FE model's geometry);
- ``lotus``: the flytrap's flower, a disc with petals, on a circular substrate;
- ``polygon``: any outlines, from a JSON file (:func:`read_polygon`);
- ``full``: kirigami over the whole (square) substrate.

Coordinates are metres in the bonded reference, with the origin at the point held fixed.
numpy only.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _validate as v

__all__ = [
    "PATTERNS",
    "Pattern",
    "area_fraction",
    "cross",
    "cross_area_fraction",
    "full",
    "lotus",
    "lotus_area_fraction",
    "mirror_symmetry",
    "pattern",
    "polygon",
    "read_polygon",
    "register_pattern",
]


def _check_cross(w, scale):
    """The cross's one validity rule: arms of width in (0, L/√2] whose tip corners fit inside
    the diamond substrate (√(1 − w²) + w <= scale, with w = w/L)."""
    w = v.check("w_over_L", w, lo=0.0, hi=2**-0.5, lo_open=True)
    scale = v.check("substrate_scale", scale, lo=1.0)
    reach = np.sqrt((1.0 - w) * (1.0 + w)) + w
    bad = reach > scale * (1.0 + 1e-12)
    if np.any(bad):
        worst = float(np.max(np.where(bad, w, 0.0)))
        raise v.ArgumentError(
            "w_over_L",
            f"must leave the arm's tip corners inside the substrate (sqrt(1 - w^2) + w <= "
            f"substrate_scale); got w_over_L = {worst:g} with substrate_scale = "
            f"{float(np.max(scale)):g}",
        )
    return w, scale


def cross_area_fraction(w_over_L=1.0 / 12.0, substrate_scale=1.1):
    r"""Area fraction of the diamond substrate covered by the paper's cross.

    The cross has two arms of width w along x and y whose tip corners lie on
    the circle of radius L/2 (so each arm is :math:`\sqrt{L^2 - w^2}` long);
    the substrate is a square rotated 45° with its vertices on the axes at
    ``substrate_scale``·L/2 (the geometry of the paper's FE model).

    .. math:: n = \frac{2w\sqrt{L^2 - w^2} - w^2}{2\,(\tfrac12 \mathrm{scale}\,L)^2}

    Parameters
    ----------
    w_over_L : float or array_like, optional
        Arm width over tip-to-tip length, in (0, 1/√2], with the arm's tip corners inside the
        substrate (√(1 − w²) + w <= scale: w/L <= 0.1056 at scale 1.1); 1/12 by default.
    substrate_scale : float or array_like, optional
        Substrate vertex distance over L/2, >= 1; the paper's 1.1 by default.

    Returns
    -------
    n : float or ndarray
        Covered area fraction [-].

    Examples
    --------
    >>> round(cross_area_fraction(), 12)
    0.263045471605
    """
    w, scale = _check_cross(w_over_L, substrate_scale)
    covered = 2.0 * w * np.sqrt((1.0 - w) * (1.0 + w)) - w * w
    return v.scalar_or_array(covered / (0.5 * scale * scale))


def lotus_area_fraction(inner=0.55, petals=10, cut=0.4, substrate_scale=1.1):
    r"""Area fraction of the circular substrate covered by the lotus.

    A disc of radius ``inner``·R with ``petals`` annular sectors out to R; ``cut`` of the
    annulus is cut away between the petals; the substrate is a disc of radius
    ``substrate_scale``·R.

    .. math:: n = \frac{r_i^2 + (1 - c)(1 - r_i^2)}{s^2}

    Examples
    --------
    >>> round(lotus_area_fraction(), 12)
    0.595867768595
    """
    inner = v.check("inner", inner, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    cut = v.check("cut", cut, lo=0.0, hi=1.0, hi_open=True)
    scale = v.check("substrate_scale", substrate_scale, lo=1.0)
    if int(petals) != petals or petals < 1:
        raise v.ArgumentError("petals", f"must be a whole number >= 1; got {petals!r}")
    return v.scalar_or_array(
        (inner * inner + (1.0 - cut) * (1.0 - inner * inner)) / (scale * scale)
    )


def _area(poly: np.ndarray) -> float:
    """Signed area of a closed polygon (counter-clockwise positive), by the shoelace formula."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _segments(poly: np.ndarray):
    return poly, np.roll(poly, -1, axis=0)


def _crosses(a0, a1, b0, b1) -> bool:
    """Whether segments a and b cross at a point interior to both (touching ends excluded)."""

    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    d1, d2 = orient(b0, b1, a0), orient(b0, b1, a1)
    d3, d4 = orient(a0, a1, b0), orient(a0, a1, b1)
    return (d1 * d2 < 0) and (d3 * d4 < 0)


def _self_intersecting(poly: np.ndarray) -> bool:
    start, end = _segments(poly)
    m = len(poly)
    for i in range(m):
        for j in range(i + 2, m):
            if i == 0 and j == m - 1:
                continue  # neighbours through the closing edge
            if _crosses(start[i], end[i], start[j], end[j]):
                return True
    return False


def _inside(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Whether each point lies inside the polygon (even-odd ray casting; boundary counts in)."""
    x, y = points[:, 0][:, None], points[:, 1][:, None]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    # on an edge: collinear and within its box
    cross = (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0)
    scale = np.hypot(x1 - x0, y1 - y0)
    on = (np.abs(cross) <= 1e-12 * np.maximum(scale, 1e-300) * np.maximum(scale, 1.0)) & (
        (x >= np.minimum(x0, x1) - 1e-15)
        & (x <= np.maximum(x0, x1) + 1e-15)
        & (y >= np.minimum(y0, y1) - 1e-15)
        & (y <= np.maximum(y0, y1) + 1e-15)
    )
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    hits = straddles & (x < xc)
    return (np.count_nonzero(hits, axis=1) % 2 == 1) | on.any(axis=1)


def _polygon_inside(inner: np.ndarray, outer: np.ndarray) -> bool:
    """Whether ``inner`` lies inside ``outer`` (its vertices inside, no edges crossing)."""
    if not _inside(inner, outer).all():
        return False
    a0, a1 = _segments(inner)
    b0, b1 = _segments(outer)
    return not any(
        _crosses(a0[i], a1[i], b0[j], b1[j]) for i in range(len(inner)) for j in range(len(outer))
    )


def _disjoint(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether two polygons' interiors do not overlap (no vertex of one strictly inside the
    other, no edges crossing)."""
    a0, a1 = _segments(p)
    b0, b1 = _segments(q)
    if any(_crosses(a0[i], a1[i], b0[j], b1[j]) for i in range(len(p)) for j in range(len(q))):
        return False
    centre_p, centre_q = p.mean(axis=0, keepdims=True), q.mean(axis=0, keepdims=True)
    return not (_inside(centre_p, q)[0] or _inside(centre_q, p)[0])


@dataclass(frozen=True)
class Pattern:
    """A kirigami pattern: the substrate outline, the kirigami polygons and holes, in metres.

    Attributes
    ----------
    name : str
        The registered name ("cross", "lotus", "polygon", "full").
    substrate : (K, 2) ndarray
        The substrate's outline, counter-clockwise [m].
    kirigami : tuple of (M, 2) ndarray
        The kirigami polygons, counter-clockwise [m].
    holes : tuple of (H, 2) ndarray
        Holes cut through every layer [m]; each lies inside one kirigami polygon or in bare
        substrate.
    L : float
        Tip-to-tip size [m]: the largest distance between two kirigami vertices unless given.
    symmetry : str
        The mirror symmetry the FE may use: "D<k>", k mirror lines through the origin, one of
        them the x axis, at multiples of π/k (the cross: "D4", an eighth is simulated; the
        lotus "D10", a twentieth), or "none". A polygon's is found from its outlines
        (:func:`mirror_symmetry`).
    n : float
        Area fraction covered by kirigami: the pattern's own formula where it has one (the
        cross, the lotus), else the polygons' areas.
    parameters : dict
        The parameters the pattern was made from.
    """

    name: str
    substrate: np.ndarray
    kirigami: tuple
    holes: tuple
    L: float
    symmetry: str
    n: float
    parameters: dict = field(default_factory=dict)

    def narrowest_gap(self) -> float:
        """The narrowest strip of bare substrate or of kirigami [m]: the smallest distance
        between two segments of the pattern's outlines (substrate, kirigami, holes), where two
        segments of one outline count only when that outline runs between them for more than
        twice their distance (a corner's segments are close without a strip between them).

        Examples
        --------
        >>> round(lotus().narrowest_gap() * 1e3, 4)   # the rim beyond the petals' tips
        1.9837
        """
        starts, ends, ring, along, perimeter = [], [], [], [], []
        for k, poly in enumerate((self.substrate, *self.kirigami, *self.holes)):
            a, b = _segments(poly)
            length = np.hypot(*(b - a).T)
            starts.append(a)
            ends.append(b)
            ring.append(np.full(len(a), k))
            along.append(np.concatenate([[0.0], np.cumsum(length)[:-1]]))
            perimeter.append(np.full(len(a), length.sum()))
        A, B = np.vstack(starts), np.vstack(ends)
        rings, start = np.concatenate(ring), np.concatenate(along)
        perimeters = np.concatenate(perimeter)
        end = start + np.hypot(*(B - A).T)

        def to_segments(P):
            # the distance from each point P[i] to every segment j: (len(P), segments)
            d = B - A
            t = np.einsum("ijk,jk->ij", P[:, None, :] - A[None], d) / np.einsum("jk,jk->j", d, d)
            foot = A[None] + np.clip(t, 0.0, 1.0)[..., None] * d[None]
            return np.hypot(*(P[:, None, :] - foot).transpose(2, 0, 1))

        # two segments that do not cross lie closest at an end of one of them
        dist = np.minimum(to_segments(A), to_segments(B))
        dist = np.minimum(dist, dist.T)
        # how far one outline runs between two of its segments, the shorter way round
        forward = np.maximum(start[None, :] - end[:, None], start[:, None] - end[None, :])
        between = np.minimum(
            np.maximum(forward, 0.0),
            perimeters[:, None]
            - (np.maximum(end[:, None], end[None, :]) - np.minimum(start[:, None], start[None, :])),
        )
        apart = (dist < 0.5 * between) & (between > 1e-9 * self.L)  # neighbours: between 0
        counted = (rings[:, None] != rings[None, :]) | apart
        return float(dist[counted].min())

    def bare_edges(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The kirigami's edges that lie over bare substrate (not on the substrate's outline):
        where the kirigami ends on the thin, soft membrane, the FE refines its mesh and the
        contact and overlap checks look. A list of (start, end) points [m]."""
        out = []
        outline0, outline1 = _segments(self.substrate)
        for poly in self.kirigami:
            a0, a1 = _segments(poly)
            for p, q in zip(a0, a1):
                mid = 0.5 * (p + q)
                on_outline = False
                for s, e in zip(outline0, outline1):
                    d = e - s
                    t = np.dot(mid - s, d) / max(np.dot(d, d), 1e-300)
                    if 0 <= t <= 1 and np.hypot(*(s + t * d - mid)) <= 1e-9 * self.L:
                        on_outline = True
                        break
                if not on_outline:
                    out.append((p, q))
        return out


def _ccw(poly) -> np.ndarray:
    poly = np.asarray(poly, dtype=float)
    return poly[::-1].copy() if _area(poly) < 0 else poly


def cross(L=0.04, w_over_L=1.0 / 12.0, substrate_scale=1.1) -> Pattern:
    """The paper's cross: two arms of width w whose tip corners lie on the circle of radius L/2,
    on a square substrate rotated 45° with its vertices at ``substrate_scale``·L/2.

    Examples
    --------
    >>> p = cross(0.04)
    >>> round(p.n, 12), p.symmetry, len(p.kirigami[0]), len(p.bare_edges())
    (0.263045471605, 'D4', 12, 12)
    """
    L = float(v.positive("L", L, "m"))
    w_rel, scale = _check_cross(w_over_L, substrate_scale)
    w, a = float(w_rel) * L, 0.5 * float(scale) * L
    tip = np.sqrt((0.5 * L) ** 2 - (0.5 * w) ** 2)
    h = 0.5 * w
    outline = [(tip, -h), (tip, h), (h, h), (h, tip), (-h, tip), (-h, h), (-tip, h), (-tip, -h),
               (-h, -h), (-h, -tip), (h, -tip), (h, -h)]  # fmt: skip
    diamond = [(a, 0.0), (0.0, a), (-a, 0.0), (0.0, -a)]
    n = float(cross_area_fraction(w_rel, scale))
    return Pattern("cross", _ccw(diamond), (_ccw(outline),), (), L, "D4", n,
                   dict(w_over_L=float(w_rel), substrate_scale=float(scale)))  # fmt: skip


def full(L=0.04) -> Pattern:
    """Kirigami over the whole substrate: a square of side L.

    Examples
    --------
    >>> full(0.02).n
    1.0
    """
    L = float(v.positive("L", L, "m"))
    h = 0.5 * L
    square = _ccw([(-h, -h), (h, -h), (h, h), (-h, h)])
    return Pattern("full", square, (square.copy(),), (), L, "D4", 1.0, {})


def lotus(R=0.02, inner=0.55, petals=10, cut=0.4, substrate_scale=1.1, arc_points=8) -> Pattern:
    """The flytrap's lotus: a disc of radius ``inner``·R and ``petals`` petals (annular sectors
    out to R, ``cut`` of the annulus cut away between them), on a circular substrate of radius
    ``substrate_scale``·R. The paper's proportions by default (R = 20 mm).

    The outlines are polygons with ``arc_points`` vertices on each petal's arc; n is the exact
    formula of the circles (:func:`lotus_area_fraction`).

    Examples
    --------
    >>> p = lotus()
    >>> round(p.n, 6), p.L, p.symmetry
    (0.595868, 0.04, 'D10')
    """
    R = float(v.positive("R", R, "m"))
    n = float(lotus_area_fraction(inner, petals, cut, substrate_scale))
    petals = int(petals)
    if int(arc_points) < 2:
        raise v.ArgumentError("arc_points", f"must be a whole number >= 2; got {arc_points!r}")
    pitch = 2.0 * np.pi / petals
    half = 0.5 * (1.0 - float(cut)) * pitch  # half a petal's angle
    ri = float(inner) * R
    pts = []
    for k in range(petals):
        c = k * pitch
        # up the petal's right side, along its arc, down its left side, along the disc to the next
        arc = np.linspace(c - half, c + half, int(arc_points))
        pts.append((ri * np.cos(c - half), ri * np.sin(c - half)))
        pts.extend((R * np.cos(t), R * np.sin(t)) for t in arc)
        pts.append((ri * np.cos(c + half), ri * np.sin(c + half)))
        gap = np.linspace(c + half, c + pitch - half, max(2, int(arc_points) // 2))[1:-1]
        pts.extend((ri * np.cos(t), ri * np.sin(t)) for t in gap)
    rs = float(substrate_scale) * R
    circle = [
        (rs * np.cos(t), rs * np.sin(t))
        for t in np.linspace(0, 2 * np.pi, 8 * petals, endpoint=False)
    ]
    return Pattern("lotus", _ccw(circle), (_ccw(pts),), (), 2.0 * R, f"D{petals}", n,
                   dict(R=R, inner=float(inner), petals=petals, cut=float(cut),
                        substrate_scale=float(substrate_scale)))  # fmt: skip


_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6}


def _outline(value, where: str) -> np.ndarray:
    try:
        poly = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where} must be a list of [x, y] points; got {value!r}") from None
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise ValueError(f"{where} must be a list of [x, y] points; got shape {poly.shape}")
    if not np.isfinite(poly).all():
        raise ValueError(f"{where} has a coordinate that is not a finite number")
    if len(poly) > 1 and np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]  # closed by repeating the first point: the same polygon
    if len(poly) < 3:
        raise ValueError(f"{where} must have at least 3 distinct points; got {len(poly)}")
    if _self_intersecting(poly):
        raise ValueError(f"{where} crosses itself; a polygon's edges may meet only at its corners")
    if abs(_area(poly)) <= 1e-12 * np.ptp(poly, axis=0).max() ** 2:
        raise ValueError(f"{where} encloses no area (its points are collinear)")
    return _ccw(poly)


def _reflect(poly: np.ndarray, angle: float) -> np.ndarray:
    """The polygon's points mirrored in the line through the origin at ``angle`` to x."""
    c, s = np.cos(2.0 * angle), np.sin(2.0 * angle)
    return poly @ np.array([[c, s], [s, -c]]).T


def _same_points(p: np.ndarray, q: np.ndarray, tol: float) -> bool:
    if len(p) != len(q):
        return False
    d = np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])
    return bool(np.all(d.min(axis=1) <= tol) and np.all(d.min(axis=0) <= tol))


def _family_mirrored(family, angle: float, tol: float) -> bool:
    """Whether mirroring in the line at ``angle`` maps each polygon of ``family`` onto one."""
    return all(any(_same_points(_reflect(p, angle), q, tol) for q in family) for p in family)


def mirror_symmetry(substrate, kirigami, holes=(), max_lines: int = 24) -> str:
    """The outlines' mirror symmetry as the FE uses it: "D<k>" for the largest k <= ``max_lines``
    such that the x axis and the line at π/k through the origin are both mirror lines of the
    substrate, the kirigami and the holes (vertex for vertex, to 1e-9 of the size), else "none".

    Examples
    --------
    >>> sq = lambda h: np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    >>> mirror_symmetry(sq(2.0), [sq(1.0)])
    'D4'
    >>> mirror_symmetry(sq(2.0), [sq(1.0) + [0.1, 0.0]])
    'D1'
    >>> mirror_symmetry(sq(2.0), [sq(1.0) + [0.1, 0.2]])
    'none'
    """
    families = [[np.asarray(substrate, float)], [np.asarray(k, float) for k in kirigami]]
    families.append([np.asarray(h, float) for h in holes])
    tol = 1e-9 * float(np.abs(families[0][0]).max())
    if not all(_family_mirrored(f, 0.0, tol) for f in families):
        return "none"
    for k in range(int(max_lines), 1, -1):
        if all(_family_mirrored(f, np.pi / k, tol) for f in families):
            return f"D{k}"
    return "D1"


def polygon(substrate, kirigami, holes=(), L=None, name="polygon", where="polygon") -> Pattern:
    """A pattern of any outlines, in metres: one substrate outline, kirigami polygons inside it,
    optional holes (each inside one kirigami polygon or in bare substrate).

    Checked: the origin (the point held fixed) inside the substrate; each outline closed (first
    point repeated or not), non-self-intersecting and of non-zero area; every kirigami polygon
    and hole inside the substrate; the kirigami polygons disjoint. n is the kirigami's area
    over the substrate's, holes removed from both. L is the largest distance between two
    kirigami vertices unless given.

    Examples
    --------
    A 20 mm square centred on a 40 mm one covers a quarter of it:

    >>> sq = lambda h: [[-h, -h], [h, -h], [h, h], [-h, h]]
    >>> p = polygon(sq(0.02), [sq(0.01)])
    >>> p.n, round(p.L, 12), p.symmetry
    (0.25, 0.028284271247, 'D4')
    """
    outline = _outline(substrate, f"{where}: substrate")
    if not _inside(np.zeros((1, 2)), outline)[0]:
        lo, hi = outline.min(axis=0), outline.max(axis=0)
        raise ValueError(
            f"{where}: the substrate must contain the origin (the point held fixed); got an "
            f"outline spanning x {lo[0]:.6g} to {hi[0]:.6g} m, y {lo[1]:.6g} to {hi[1]:.6g} m"
        )
    if isinstance(kirigami, np.ndarray) and kirigami.ndim == 2:
        kirigami = [kirigami]
    if not len(kirigami):
        raise ValueError(f"{where}: kirigami must hold one polygon or more; got none")
    kir = tuple(_outline(k, f"{where}: kirigami polygon {i + 1}") for i, k in enumerate(kirigami))
    cut = tuple(_outline(h, f"{where}: hole {i + 1}") for i, h in enumerate(holes))
    for i, k in enumerate(kir):
        if not _polygon_inside(k, outline):
            raise ValueError(f"{where}: kirigami polygon {i + 1} is not inside the substrate")
        for j in range(i):
            if not _disjoint(k, kir[j]):
                raise ValueError(f"{where}: kirigami polygons {j + 1} and {i + 1} overlap")
    kir_area = sum(_area(k) for k in kir)
    sub_area = _area(outline)
    for i, h in enumerate(cut):
        if not _polygon_inside(h, outline):
            raise ValueError(f"{where}: hole {i + 1} is not inside the substrate")
        within = [j for j, k in enumerate(kir) if _polygon_inside(h, k)]
        if not within and not all(_disjoint(h, k) for k in kir):
            raise ValueError(
                f"{where}: hole {i + 1} straddles a kirigami edge; a hole must lie inside one "
                "kirigami polygon or in bare substrate"
            )
        sub_area -= _area(h)
        if within:
            kir_area -= _area(h)
    verts = np.concatenate(kir)
    span = float(np.max(np.hypot(*(verts[:, None, :] - verts[None, :, :]).transpose(2, 0, 1))))
    size = span if L is None else float(v.positive("L", L, "m"))
    symmetry = mirror_symmetry(outline, kir, cut)
    return Pattern(name, outline, kir, cut, size, symmetry, float(kir_area / sub_area), {})


def read_polygon(path) -> Pattern:
    """A :func:`polygon` pattern from a JSON file::

        {"units": "mm",
         "substrate": [[x, y], ...],
         "kirigami": [[[x, y], ...], ...],
         "holes": [[[x, y], ...], ...],
         "L": 40}

    ``units`` (m, cm, mm or um; m by default), ``holes`` and ``L`` (in ``units``) are optional.
    The origin is the point held fixed.

    Raises
    ------
    ValueError
        naming the file and what is wrong: not JSON, an unknown key, an outline that is not a
        closed simple polygon, kirigami outside the substrate.
    OSError
        when the file cannot be read.
    """
    where = f"pattern file {str(path)!r}"
    with open(path) as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as err:
            raise ValueError(f"{where} is not valid JSON: {err}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{where} must hold a JSON object with substrate and kirigami")
    keys = {"units", "substrate", "kirigami", "holes", "L", "name", "description"}
    unknown = sorted(set(doc) - keys)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; keys are {sorted(keys)}")
    missing = [k for k in ("substrate", "kirigami") if k not in doc]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    units = doc.get("units", "m")
    if units not in _UNITS:
        raise ValueError(f"{where}: units must be one of {list(_UNITS)}; got {units!r}")
    k = _UNITS[units]
    sub = np.asarray(_outline(doc["substrate"], f"{where}: substrate")) * k
    kir = [
        _outline(p, f"{where}: kirigami polygon {i + 1}") * k for i, p in enumerate(doc["kirigami"])
    ]
    holes = [_outline(p, f"{where}: hole {i + 1}") * k for i, p in enumerate(doc.get("holes", []))]
    L = doc.get("L")
    if L is not None and not (isinstance(L, (int, float)) and L > 0):
        raise ValueError(f"{where}: L must be a positive number (in {units}); got {L!r}")
    return polygon(sub, kir, holes, L=None if L is None else L * k, where=where)


def _polygon_factory(**parameters) -> Pattern:
    """The polygon pattern from ``file=PATH`` or from its outlines."""
    if "file" in parameters:
        if len(parameters) > 1:
            raise v.ArgumentError("file", "takes no other polygon parameters beside it")
        return read_polygon(parameters["file"])
    if "substrate" not in parameters:
        raise v.ArgumentError("pattern", "'polygon' needs file=PATH or its outlines")
    return polygon(**parameters)


#: the registry: a pattern's name -> the function that makes it from its parameters (the CLI's
#: --pattern and batch's pattern column offer these names)
PATTERNS: dict[str, Callable[..., Pattern]] = {
    "cross": cross,
    "full": full,
    "lotus": lotus,
    "polygon": _polygon_factory,
}


def register_pattern(name: str, factory) -> None:
    """Add a pattern to the registry: ``factory(**parameters)`` returns its :class:`Pattern`
    (with its defaults, it is the pattern a bare ``--pattern name`` means).

    Examples
    --------
    >>> def ring(R=0.02, inner=0.5):
    ...     t = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ...     circle = lambda r: np.column_stack([r * np.cos(t), r * np.sin(t)])
    ...     return polygon(circle(1.1 * R), [circle(R)], holes=[circle(inner * R)], name="ring")
    >>> register_pattern("ring", ring)
    >>> round(area_fraction("ring"), 6)
    0.78125
    >>> del PATTERNS["ring"]
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise v.ArgumentError("name", f"must be a name (letters, digits, _); got {name!r}")
    if name in PATTERNS:
        raise v.ArgumentError("name", f"must be new; {name!r} is registered already")
    PATTERNS[name] = factory


def pattern(name: str = "cross", **parameters) -> Pattern:
    """The registered pattern ``name`` made with ``parameters`` (``polygon``: ``file=PATH``, or
    the outlines themselves).

    Examples
    --------
    >>> pattern("lotus", petals=8).parameters["petals"]
    8
    """
    if name not in PATTERNS:
        raise v.ArgumentError("pattern", f"must be one of {list(PATTERNS)}; got {name!r}")
    return PATTERNS[name](**parameters)


def area_fraction(name: str = "cross", **parameters) -> float:
    """The coverage n of a registered pattern (:func:`pattern`'s parameters).

    Examples
    --------
    >>> round(area_fraction("cross"), 12), area_fraction("full"), round(area_fraction("lotus"), 6)
    (0.263045471605, 1.0, 0.595868)
    """
    if name == "cross" and not parameters:
        return float(cross_area_fraction())
    return pattern(name, **parameters).n
