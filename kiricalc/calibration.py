"""The calibrated height law: a threshold, a pitchfork and a saturating shape, fitted to the FE.

The paper's closed form balances the substrate's stretching energy against the laminate's
bending energy, so its curvature scales as √(C_s/D)·s (s = 1 − 1/λ the mismatch strain) and
its H/L grows with the size L and falls with the kirigami's thickness. The FE of the same
designs (the cross, the substrate thinned to t_s/λ²) does neither, far from it:

* a trilayer is mirror-symmetric and stays flat below the buckling threshold s_c
  (:mod:`kiricalc.threshold`); past it its amplitude grows as a supercritical pitchfork,
  (κL)² ∝ s − s_c;
* above the threshold the shape is set mostly by the mismatch, not by the stiffnesses: the
  sheet takes up the Gaussian curvature its natural metric asks for, as a non-Euclidean plate
  does once bending is cheap. Across the campaign (L 30-80 mm, two kirigami thicknesses, kg and
  kw, three arm widths) a free fit of (κL)²/(s − s_c) to powers of L, t_k, n and E_k gives the
  exponents 0.39, −0.08, −0.14 and 0.10, where the paper's (κL)² ∝ L² C_s/D has 2 in L and
  about −3 in t_k (docs/calibration.md);
* a bilayer bends at once, its arms curl, and its H/L rises to a maximum (near λ = 1.4 at
  L = 30 mm, 1.2 at 60-80 mm) and falls beyond it as the arms curl over: it never approaches
  the pyramid's ½, and its κL grows with the size far more slowly than a strip's L/t_k.

So the calibrated law is, with κL the dimensionless curvature,

    trilayer:  (κL)² = β_t n^p_t s^q_t (L/t_k)^r_t (s − s_c)  (flat for s <= s_c),
               H/L = κL / (2 √((κL)² + 16)),
    bilayer:   κ₀ = β_b s^q_b (L/t_k)^(r_b + r_s s),   κL = κ₀ / (1 + κ₀/K),
               H/L = m_b (1 − cos(κL/2)) / κL − δ (t_k/L) (1 − cos(κL/2))
                     (2 m_b/κL − 2δ t_k/L past κL = 2π),

the trilayer's height the pyramid of eq50 (saturating below ½), the bilayer's that of two arms
curling as circular arcs of length L/2 (a maximum 0.362 m_b at κL = 4.66), their curl κ₀
saturating at K, and s_c the threshold law of :mod:`kiricalc.threshold` (c, b, k, h). n^p_t
is the disc's share of the mismatch (docs/calibration.md), smaller for wider arms. H is
measured on the substrate's mid-surface, which in a bilayer lies on the inside of the curl, δ t_k
from the arc: at the tip of an arm turned by κL/2 it is lower by δ t_k (1 − cos(κL/2)). The
sixteen constants (β, q, r of each stack, the trilayer's p_t, the bilayer's r_s, K, m_b and δ,
the threshold's c, b, k and h; its g, an earlier form's saturation, is 0)
are fitted by :func:`fit` to an FE campaign over cross designs (``kiricalc calibrate``); the
fit, its data, the range it covers and its cross-validated error ship in
``kiricalc/data/calibration.json`` and ``kiricalc/data/calibration.csv``. A calibration file
written before p_t, r_t, r_s, K, δ, k, g or h existed reads without them (K = ∞, the others 0:
the law as it was).

Only numpy is imported (scipy inside :func:`fit`).
"""

from __future__ import annotations

import csv
import json
import os
import warnings
from contextlib import contextmanager
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from ._validate import ArgumentError

__all__ = [
    "calibration",
    "calibrated",
    "calibrated_patterns",
    "calibration_record",
    "put_in_force",
    "scope",
    "stacks",
    "using",
    "threshold_of",
    "in_range",
    "warn_outside",
    "fit",
    "cross_validate",
    "calibrate",
    "read_rows",
    "range_of",
    "RANGE_KEYS",
    "CalibrationWarning",
]

_DATA = os.path.join(os.path.dirname(__file__), "data")
_DEFAULT = os.path.join(_DATA, "calibration.json")
#: the design quantities whose fitted range decides "inside the calibration"
RANGE_KEYS = ("lam", "L", "t_s", "t_k", "n", "E_k_over_E_s")
#: relative margin on each bound of the fitted range: a law does not stop at its last data point
_MARGIN = 0.02


class CalibrationWarning(UserWarning):
    """A calibrated answer outside the range the law was fitted on, or the paper's instead."""


#: the calibration files :func:`using` put in force, innermost last
_IN_FORCE: list = []


def _path() -> str:
    if _IN_FORCE:
        return _IN_FORCE[-1]
    from .config import calibration_file

    return calibration_file() or _DEFAULT


@contextmanager
def using(path: str):
    """Put the calibration in ``path`` in force for the block: every calibrated answer inside it
    (:func:`calibration`, :func:`calibrated`, the range checks) is that file's. The CLI uses it
    for a pattern's own calibration (:mod:`kiricalc.calibration_store`).

    >>> with using(_DEFAULT):
    ...     calibrated_patterns()
    ('cross',)
    """
    with scope():
        put_in_force(path)  # a file that cannot be read fails here, not inside the block
        yield


def put_in_force(path: str) -> None:
    """Put the calibration in ``path`` in force until the enclosing :func:`scope` ends (the CLI:
    until the command ends)."""
    _load(path)
    _IN_FORCE.append(path)


@contextmanager
def scope():
    """The calibrations :func:`put_in_force` inside the block are out of force after it."""
    depth = len(_IN_FORCE)
    try:
        yield
    finally:
        del _IN_FORCE[depth:]


def stacks() -> tuple[str, ...]:
    """The stacks the calibration in force was fitted on (a pattern's own: the trilayer).

    >>> stacks()
    ('trilayer', 'bilayer')
    """
    return tuple(calibration().get("stacks", ("trilayer", "bilayer")))


@lru_cache(maxsize=4)
def _load(path: str) -> dict:
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as err:
        raise ValueError(
            f"calibration file {path!r} (KIRICALC_CALIBRATION): {err.strerror}"
        ) from None
    except ValueError as err:
        raise ValueError(f"calibration file {path!r} is not valid JSON: {err}") from None


def calibration() -> dict:
    """The fitted law: constants, range, provenance and held-out error (a dict).

    From ``kiricalc/data/calibration.json``, or the file named by the environment variable
    ``KIRICALC_CALIBRATION`` (e.g. one written by ``kiricalc calibrate --out``).

    Examples
    --------
    >>> c = calibration()
    >>> sorted(c["constants"])[:3]
    ['beta_bilayer', 'beta_trilayer', 'curl_limit_bilayer']
    """
    return _load(_path())


def calibrated_patterns() -> tuple[str, ...]:
    """The patterns the loaded calibration was fitted on (its provenance's ``pattern``): the
    calibrated law answers for those only.

    >>> calibrated_patterns()
    ('cross',)
    """
    named = calibration().get("provenance", {}).get("pattern", "cross")
    return tuple(named) if isinstance(named, list) else (str(named),)


def calibration_record(pattern: str) -> dict | None:
    """What answers for ``pattern`` (a registered pattern's name): the calibration's source
    file, the pattern it was fitted on and its provenance, or None when it was not fitted on
    that pattern (the paper's law answers there).

    >>> calibration_record("cross")["pattern"], calibration_record("lotus")
    ('cross', None)
    """
    if pattern not in calibrated_patterns():
        return None
    c = calibration()
    return {"source": _path(), "pattern": pattern, "pattern_key": c.get("pattern_key"),
            "provenance": c.get("provenance", {}), "box": c.get("range")}  # fmt: skip


def _constants(constants=None) -> dict:
    return calibration()["constants"] if constants is None else constants


def _threshold_s(design, L, constants):
    """s_c of the trilayer of ``design`` at size ``L`` under ``constants`` (the threshold law,
    :func:`kiricalc.threshold.critical_mismatch`) [-]."""
    from .threshold import critical_mismatch

    return np.asarray(
        critical_mismatch(
            design.replace(stack="trilayer", L=L),
            constant=constants["threshold_constant"],
            exponent=constants["threshold_coverage_exponent"],
            kirigami=constants.get("threshold_kirigami_constant", 0.0),
            saturation=constants.get("threshold_saturation", 0.0),
            thickness=constants.get("threshold_thickness_constant", 0.0),
        ),
        dtype=float,
    )


def threshold_of(design, L, constants=None):
    """λ_c = 1/(1 − s_c) of the trilayer of ``design`` at size ``L`` under ``constants`` [-]
    (inf where s_c >= 1)."""
    s_c = _threshold_s(design, np.asarray(L, dtype=float), _constants(constants))
    safe = np.where(s_c < 1.0, s_c, 0.0)
    return np.where(s_c < 1.0, 1.0 + safe / (1.0 - safe), np.inf)


def _pyramid(x):
    return x / (2.0 * np.hypot(x, 4.0))


def _arcs(x):
    """H/L of two arms of length L/2 curling as circular arcs of curvature κ, x = κL: the arm's
    tip height (1 − cos(x/2))/κ while it curls less than a half turn, the circle's diameter
    2/κ beyond. (1 − cos(x/2))/x = 2 sin²(x/4)/x keeps its precision as x → 0."""
    x = np.asarray(x, dtype=float)
    safe = np.where(x > 0, x, 1.0)
    curl = np.where(x <= 2.0 * np.pi, 2.0 * np.sin(0.25 * safe) ** 2 / safe, 2.0 / safe)
    return np.where(x > 0, curl, 0.0)


def _law(stack, s, s_c, c, slender, n=1.0):
    """κL and H/L of the law for mismatch s, a trilayer's threshold s_c, L/t_k ``slender`` and
    coverage n."""
    slender = np.asarray(slender, dtype=float)
    if stack == "trilayer":
        excess = np.clip(s - s_c, 0.0, None)
        share = np.asarray(n, dtype=float) ** c.get("p_trilayer", 0.0)
        x2 = c["beta_trilayer"] * share * s ** c["q_trilayer"] * excess
        x = np.sqrt(x2 * slender ** c.get("r_trilayer", 0.0))
        return x, _pyramid(x)
    r = c["r_bilayer"] + c.get("r_strain_bilayer", 0.0) * s
    free = c["beta_bilayer"] * s ** c["q_bilayer"] * slender**r
    # a curl that saturates: κL tends to the limit K once the free curl passes it
    limit = c.get("curl_limit_bilayer", np.inf)
    x = free / (1.0 + free / limit)
    # the substrate's mid-surface (where H is measured) lies δ t_k inside the arms' curl: at
    # the tip of an arm turned by κL/2 it sits δ t_k (1 − cos(κL/2)) below the arc
    turned = 1.0 - np.cos(np.minimum(0.5 * x, np.pi))
    inside = c.get("offset_bilayer", 0.0) * turned / slender
    return x, np.maximum(c["m_bilayer"] * _arcs(x) - inside, 0.0)


def calibrated(design, e, stack, L, constants=None, *, lam_c=None):
    """κL and H/L of the calibrated law at pre-strain ``e`` and size ``L`` (module text).

    Parameters
    ----------
    design : kiricalc.Design
        Materials, coverage n and Poisson's ratio (for the threshold); its own λ and L are
        not used.
    e : float or ndarray
        Pre-strain λ − 1 [-].
    stack : {"trilayer", "bilayer"}
    L : float or ndarray
        Size [m].
    constants : dict, optional
        beta_trilayer, q_trilayer, r_trilayer, beta_bilayer, q_bilayer, r_bilayer,
        r_strain_bilayer, curl_limit_bilayer, m_bilayer, offset_bilayer, threshold_constant,
        threshold_coverage_exponent, threshold_kirigami_constant, threshold_saturation,
        threshold_thickness_constant (the
        optional ones: module text); by default the shipped fit (:func:`calibration`).
    lam_c : float or ndarray, optional
        A trilayer's threshold λ_c [-] to use instead of the law's (e.g. the FE's, from
        ``kiricalc threshold``).

    Returns
    -------
    kL, hl : ndarray
        Dimensionless curvature κL [-] and H/L [-].

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=2.0, n=0.25)
    >>> c = dict(beta_trilayer=100.0, q_trilayer=0.0, beta_bilayer=1.0, q_bilayer=0.0,
    ...          r_bilayer=0.0, m_bilayer=1.0, threshold_constant=0.0,
    ...          threshold_coverage_exponent=1.0)
    >>> kL, hl = calibrated(d, 1.0, "trilayer", 0.04, c)      # (κL)² = 100 · 0.5
    >>> bool(abs(kL ** 2 - 50.0) < 1e-12)
    True
    """
    c = _constants(constants)
    e = np.asarray(e, dtype=float)
    s = e / (1.0 + e)
    L = np.asarray(L, dtype=float)
    slender = L / np.asarray(design.kirigami.thickness, dtype=float)
    if stack == "trilayer":
        n = design.n
        if lam_c is None:
            return _law(stack, s, _threshold_s(design, L, c), c, slender, n)
        return _law(stack, s, 1.0 - 1.0 / np.asarray(lam_c, dtype=float), c, slender, n)
    return _law(stack, s, 0.0, c, slender)


def _range_values(design, e, L):
    lam = 1.0 + np.asarray(e, dtype=float)
    return dict(
        lam=lam,
        L=np.asarray(L, dtype=float),
        t_s=np.asarray(design.substrate.thickness),
        t_k=np.asarray(design.kirigami.thickness),
        n=np.asarray(design.n),
        E_k_over_E_s=np.asarray(design.kirigami.E / design.substrate.E),
    )


def in_range(design, *, keys=RANGE_KEYS, where=True):
    """Where ``design`` lies inside the fitted range, and what lies outside (a message).

    The range is the box of the campaign the law was fitted on (``calibration()["range"]``),
    each bound widened by 2 %. The pyramid law is the calibrated one, so a
    cap design is outside.

    Only the quantities ``keys`` are checked, and only for the designs ``where`` is true (the
    others count as inside).

    Returns
    -------
    inside : bool or ndarray of bool
    reason : str
        "" when every design is inside; otherwise the first quantity outside, its range and
        the value.

    Examples
    --------
    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
    ...              n=k.cross_area_fraction())
    >>> in_range(d)[0], in_range(d.replace(L=0.2))[1][:34]
    (True, 'L = 0.2 is outside the fitted 0.03')
    """
    box = calibration()["range"]
    values = _range_values(design, design.eps, design.L)
    inside = np.ones(np.broadcast_shapes(*(np.shape(values[k]) for k in keys)), dtype=bool)
    reason = ""
    if design.shape != "pyramid":
        return np.zeros(
            inside.shape, dtype=bool
        ), "the calibrated law is the pyramid's; shape is 'cap'"
    for key in keys:
        lo, hi = box[key]
        x = values[key]
        ok = (x >= lo * (1 - _MARGIN)) & (x <= hi * (1 + _MARGIN)) | ~np.asarray(where, dtype=bool)
        if not np.all(ok) and not reason:
            xb, okb = np.broadcast_arrays(np.asarray(x, dtype=float), ok)
            bad = xb[~okb]
            reason = (
                f"{key} = {float(np.ravel(bad)[0]):.6g} is outside the fitted "
                f"{lo:.6g}-{hi:.6g} (+-{100 * _MARGIN:g} %)"
            )
        inside = inside & ok
    return (bool(inside) if inside.ndim == 0 else inside), reason


def warn_outside(design, *, keys=RANGE_KEYS, where=True):
    """Warn (:class:`CalibrationWarning`) where ``design`` uses the calibrated law outside its
    range (model "calibrated") or "auto" falls back to the paper's (model "auto"); only the
    designs ``where`` is true are looked at. Returns the message ("" if none)."""
    if design.model == "paper":
        return ""
    inside, reason = in_range(design, keys=keys, where=where)
    if np.all(inside):
        return ""
    msg = (
        f"{reason}: the calibrated law extrapolates there"
        if design.model == "calibrated"
        else f"{reason}: the paper's model is used there (outside the calibrated range)"
    )
    warnings.warn(msg, CalibrationWarning, stacklevel=4)
    return msg


# -- the fit ----------------------------------------------------------------------------------

#: columns of a campaign's CSV the fit reads
_NUMERIC = ("lam", "L", "t_s", "t_k", "w_over_L", "n", "hl_mid", "lam_c")


def read_rows(path: str) -> list[dict]:
    """The converged, trusted rows of a campaign's CSV (``kiricalc campaign --out``), as dicts
    of floats and names; failed points are left out (they have no FE answer)."""
    try:
        with open(path, newline="") as f:
            raw = list(csv.DictReader(f))
    except OSError as err:
        raise ValueError(f"campaign results {path!r}: {err.strerror}") from None
    need = {"lam", "L", "substrate", "kirigami", "stack", "hl_mid", "lam_c", "trusted", "error"}
    if not raw or not need <= set(raw[0]):
        raise ValueError(
            f"campaign results {path!r} must be a campaign's CSV with columns {sorted(need)}"
        )
    rows = []
    for r in raw:
        if r["error"] or r["trusted"] != "True" or r["hl_mid"] == "":
            continue
        row = dict(r)
        for k in _NUMERIC:
            row[k] = float(r[k]) if r.get(k) not in (None, "") else None
        rows.append(row)
    return rows


def _design_of(row):
    from .campaign import _design

    point = dict(row, thinning=True, pattern=row.get("pattern") or "cross")
    for k in ("t_s", "t_k", "w_over_L"):
        point.setdefault(k, None)
    return _design(point)


class _Feature(NamedTuple):
    """What the fit reads of one campaign row."""

    tri: bool  # a trilayer
    lam: float
    ratio: float  # D/(Y L²) of the row's trilayer
    hl: float  # the FE's H/L
    lam_c: float | None  # the FE's threshold (trilayers)
    geometry: str  # the design without its λ
    n: float
    slender: float  # L/t_k
    rho: float  # the kirigami's share of the trilayer's stretching stiffness
    thick: float  # the threshold's thickness share T


def _features(rows) -> list[_Feature]:
    """The fit's view of each row (:class:`_Feature`)."""
    from .threshold import kirigami_share, stiffness_ratio, thickness_share

    out = []
    for r in rows:
        d = _design_of(r).replace(stack="trilayer")
        out.append(
            _Feature(
                tri=r["stack"] == "trilayer",
                lam=r["lam"],
                ratio=float(stiffness_ratio(d)) / r["L"] ** 2,
                hl=r["hl_mid"],
                lam_c=r["lam_c"],
                geometry=_geometry(r),
                n=float(d.n),
                slender=r["L"] / float(d.kirigami.thickness),
                rho=float(kirigami_share(d)),
                thick=float(thickness_share(d)),
            )
        )
    return out


def _geometry(r) -> str:
    return "|".join(
        str(r.get(k)) for k in ("substrate", "kirigami", "stack", "t_s", "t_k", "w_over_L", "L")
    )


#: the height law's fitted parameters (log β and log K, so that they stay positive), a start
_HEIGHT_START = (4.4, 0.35, 0.0, -0.8, 0.2, 0.5, 1.8, 2.3, 0.88, 0.5, 0.0)


def _height_constants(params) -> dict:
    """The fit's parameters as the law's constants."""
    log_bt, q_t, r_t, log_bb, q_b, r_b, r_s, log_k, m_b, delta, p_t = params
    return dict(
        beta_trilayer=float(np.exp(log_bt)),
        p_trilayer=float(p_t),
        q_trilayer=float(q_t),
        r_trilayer=float(r_t),
        beta_bilayer=float(np.exp(log_bb)),
        q_bilayer=float(q_b),
        r_bilayer=float(r_b),
        r_strain_bilayer=float(r_s),
        curl_limit_bilayer=float(np.exp(log_k)),
        m_bilayer=float(m_b),
        offset_bilayer=float(delta),
    )


def _threshold_constants(threshold) -> dict:
    c, b, k, g, h = threshold
    return dict(
        threshold_constant=c,
        threshold_coverage_exponent=b,
        threshold_kirigami_constant=k,
        threshold_saturation=g,
        threshold_thickness_constant=h,
    )


def _critical(threshold, ratio, n, rho, thick):
    """s_c of the threshold law (c, b, k, g, h) from the features."""
    from .threshold import mismatch_law

    return mismatch_law(ratio, n, rho, *threshold, thick)


def _predict(params, threshold, cols):
    tri, lam, ratio, n, slender, rho, thick = cols
    c = _height_constants(params)
    s = 1.0 - 1.0 / lam
    s_c = _critical(threshold, ratio, n, rho, thick)
    return np.where(
        tri, _law("trilayer", s, s_c, c, slender, n)[1], _law("bilayer", s, 0.0, c, slender)[1]
    )


def _threshold_points(feats):
    """One (D/(Y L²), s_c of the FE, n, ρ, T) per trilayer geometry with an FE threshold."""
    by_geometry = {}
    for f in feats:
        if f.tri and f.lam_c:
            by_geometry[f.geometry] = (f.ratio, 1.0 - 1.0 / f.lam_c, f.n, f.rho, f.thick)
    return [np.array(v) for v in zip(*by_geometry.values())]


def _threshold_fit(feats):
    """c, b, k and h of the threshold law from the FE thresholds of the trilayer geometries
    (least squares in logarithms; g = 0); also the exponent of √(D/Y)/L of the bare plate's
    law c n^b D/(Y L²) fitted with the exponent left free (the plate model's 2)."""
    from scipy.optimize import least_squares

    x, s, n, rho, thick = _threshold_points(feats)
    several_n = len(set(np.round(n, 12))) > 1
    # the bare plate's c and b first (linear in logarithms): the start of the full fit
    if several_n:
        M = np.column_stack([np.ones_like(x), np.log(n)])
        (log_c, b), *_ = np.linalg.lstsq(M, np.log(s / x), rcond=None)
    else:
        log_c, b = float(np.mean(np.log(s / x))), 0.0
    M = np.column_stack([np.ones_like(x), np.log(n), np.log(x)])
    free = np.linalg.lstsq(M, np.log(s), rcond=None)[0][2] if len(x) > 3 else 1.0

    def unpack(p):
        # k and h as exponentials stay positive; one coverage alone fixes no exponent b
        return (np.exp(p[0]), p[1] if several_n else 0.0, np.exp(p[2]), 0.0, np.exp(p[3]))

    def residual(p):
        return np.log(_critical(unpack(p), x, n, rho, thick) / s)

    start = [log_c + 0.5, b, -2.3, 4.0]
    if len(x) >= 4:
        res = least_squares(residual, start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        threshold = tuple(float(t) for t in unpack(res.x))
    else:  # too few thresholds for four constants: the bare plate's law
        threshold = (float(np.exp(log_c)), float(b), 0.0, 0.0, 0.0)
    return threshold, 2.0 * float(free), len(x)


def _used(feats, margin):
    """Rows the heights are fitted and judged on: bilayers, and trilayers at λ >= λ_c + margin
    (their FE λ_c); near the threshold H/L is a square root of a small difference and its
    relative error means little."""
    return np.array(
        [(not f.tri) or (f.lam_c is not None and f.lam >= f.lam_c + margin) for f in feats]
    )


def _columns(feats):
    def column(name):
        return np.array([getattr(f, name) for f in feats])

    names = ("lam", "ratio", "n", "slender", "rho", "thick")
    return (column("tri").astype(bool), *(column(k) for k in names)), column("hl")


def _fit_heights(feats, threshold, use):
    from scipy.optimize import least_squares

    cols, hl = _columns(feats)
    args = tuple(x[use] for x in cols)

    def residual(params):
        return _predict(params, threshold, args) / hl[use] - 1.0

    res = least_squares(residual, _HEIGHT_START, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return [float(x) for x in res.x]


def _relative_errors(params, threshold, feats, use):
    cols, hl = _columns(feats)
    predicted = _predict(params, threshold, cols)
    # rows not judged (flat ones: H/L = 0) get 0, not a division by zero
    return np.where(use, predicted / np.where(use, hl, 1.0) - 1.0, 0.0)


def fit(rows, *, margin=0.1) -> dict:
    """Fit the law's constants to a campaign's rows (:func:`read_rows`).

    The threshold's c and b from the trilayers' FE λ_c; then A and p of each stack by least
    squares on the relative error of H/L over the bilayer rows and the trilayer rows at
    λ >= λ_c + ``margin`` (the FE's λ_c).

    Returns
    -------
    dict
        ``constants`` and ``fit`` (points used, the worst and rms relative error of H/L on
        them, the threshold's worst |Δλ_c| and the exponent of √(D/Y)/L of its free fit).
    """
    feats = _features(rows)
    threshold, exponent, geometries = _threshold_fit(feats)
    use = _used(feats, margin)
    params = _fit_heights(feats, threshold, use)
    err = _relative_errors(params, threshold, feats, use)[use]
    lam_err = _threshold_errors(feats, threshold)
    lam_max = max(r["lam"] for r in rows)
    constants = dict(_height_constants(params), **_threshold_constants(threshold))
    return dict(
        constants=constants,
        fit=dict(
            points=int(use.sum()),
            max_rel_error=float(np.max(np.abs(err))),
            rms_rel_error=float(np.sqrt(np.mean(err**2))),
            margin=margin,
            threshold_geometries=geometries,
            threshold_exponent=exponent,
            **_threshold_summary(lam_err, lam_max),
        ),
    )


def _threshold_errors(feats, threshold):
    """The law's λ_c minus the FE's, one per trilayer geometry, and with it the smaller of the
    two (where both lie past the campaign's λ, no design of it is decided by the threshold)."""
    seen = {}
    for f in feats:
        if f.tri and f.lam_c:
            s_c = float(_critical(threshold, f.ratio, f.n, f.rho, f.thick))
            law = 1.0 / (1.0 - min(s_c, 1.0 - 1e-12))
            seen[f.geometry] = (law - f.lam_c, min(law, f.lam_c))
    return np.array(list(seen.values())).reshape(-1, 2)


def _threshold_summary(errors, lam_max) -> dict:
    """The threshold's worst and rms |Δλ_c|, over all geometries and over those whose FE or law
    λ_c lies within the campaign's λ (<= ``lam_max``)."""
    d, low = errors[:, 0], errors[:, 1]
    inside = d[low <= lam_max + 1e-12]

    def worst(x):
        return float(np.max(np.abs(x))) if len(x) else None

    def rms(x):
        return float(np.sqrt(np.mean(x**2))) if len(x) else None

    return dict(
        threshold_max_abs_error=worst(d),
        threshold_rms_error=rms(d),
        threshold_in_range=dict(
            lam_max=float(lam_max),
            geometries=int(len(inside)),
            max_abs_error=worst(inside),
            rms_error=rms(inside),
            within_003=int(np.sum(np.abs(inside) <= 0.03)),
        ),
    )


def cross_validate(rows, *, folds=8, margin=0.1, seed=0) -> dict:
    """Held-out error: the geometries (a design with all its λ) split into ``folds`` groups;
    each group is predicted by the law fitted on the others.

    Returns
    -------
    dict
        ``max_rel_error``, ``rms_rel_error`` and ``points`` of H/L over the held-out rows with
        λ >= λ_c + ``margin`` (bilayers: all), per stack too; ``threshold_max_abs_error`` of
        the held-out λ_c; and the per-row held-out predictions (``rows``: lam, L, stack,
        kirigami, t_k, w_over_L, hl_fe, hl_calibrated, hl_paper).
    """
    feats = _features(rows)
    geometries = sorted({f.geometry for f in feats})
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(geometries))
    fold_of = {geometries[i]: k % folds for k, i in enumerate(order)}
    use = _used(feats, margin)
    predicted = np.full(len(feats), np.nan)
    lam_c_err = []
    for k in range(folds):
        held = np.array([fold_of[f.geometry] == k for f in feats])
        train = [f for f, h in zip(feats, held) if not h]
        threshold, _, _ = _threshold_fit(train)
        params = _fit_heights(train, threshold, _used(train, margin))
        test = [f for f, h in zip(feats, held) if h]
        if not test:
            continue
        predicted[held] = _predict(params, threshold, _columns(test)[0])
        lam_c_err.extend(_threshold_errors(test, threshold).tolist())
    hl = np.array([f.hl for f in feats])
    tri = np.array([f.tri for f in feats])
    err = np.where(use, predicted / np.where(use, hl, 1.0) - 1.0, 0.0)
    out = dict(
        folds=folds,
        margin=margin,
        seed=seed,
        points=int(use.sum()),
        max_rel_error=float(np.max(np.abs(err[use]))),
        rms_rel_error=float(np.sqrt(np.mean(err[use] ** 2))),
        **_threshold_summary(np.array(lam_c_err).reshape(-1, 2), max(r["lam"] for r in rows)),
    )
    for stack, mask in (("trilayer", tri), ("bilayer", ~tri)):
        m = use & mask
        if m.any():
            out[stack] = dict(
                points=int(m.sum()),
                max_rel_error=float(np.max(np.abs(err[m]))),
                rms_rel_error=float(np.sqrt(np.mean(err[m] ** 2))),
            )
    out["rows"] = [
        dict(
            lam=r["lam"],
            L=r["L"],
            stack=r["stack"],
            kirigami=r["kirigami"],
            t_k=r["t_k"],
            w_over_L=r["w_over_L"],
            lam_c=r["lam_c"],
            hl_fe=r["hl_mid"],
            hl_calibrated=float(p),
            hl_paper=float(r["hl_closed_form"])
            if r.get("hl_closed_form") not in (None, "")
            else None,
            judged=bool(u),
        )
        for r, p, u in zip(rows, predicted, use)
    ]
    return out


def range_of(rows) -> dict:
    """The box of :data:`RANGE_KEYS` the rows cover (the calibrated range)."""
    values: dict[str, list] = {k: [] for k in RANGE_KEYS}
    for r in rows:
        d = _design_of(r)
        for k, x in _range_values(d, r["lam"] - 1.0, r["L"]).items():
            values[k].append(float(x))
    return {k: [min(v), max(v)] for k, v in values.items()}


def calibrate(rows, *, source: str = "", folds: int = 8, margin: float = 0.1) -> dict:
    """The whole calibration document of a campaign's rows: the fit, its held-out error, the
    range it covers and its provenance (what ``kiricalc calibrate`` writes)."""
    import datetime

    from . import __version__

    if not rows:
        raise ArgumentError("rows", "must hold converged campaign rows; got none")
    fitted = fit(rows, margin=margin)
    cv = cross_validate(rows, folds=folds, margin=margin)
    cv.pop("rows")
    levels = sorted({str(r.get("level")) for r in rows})
    return dict(
        law="trilayer: (kappa L)^2 = beta_t n^p_t s^q_t (L/t_k)^r_t (s - s_c), "
        "H/L = kappa L/(2 sqrt((kappa L)^2 + 16)); "
        "bilayer: k0 = beta_b s^q_b (L/t_k)^(r_b + r_s s), kappa L = k0/(1 + k0/K), "
        "H/L = m_b (1 - cos(kappa L/2))/(kappa L) - delta (t_k/L) (1 - cos(min(kappa L/2, pi))) "
        "(2 m_b/(kappa L) past kappa L = 2 pi); "
        "s = 1 - 1/lam, s_c = q/(1 + h T + g q), q = c n^b (1 + k rho) D/(Y L^2), "
        "rho = 2 n E_k t_k/(E_s t_s), T = (n E_k/E_s) (t_s/L)^2",
        constants=fitted["constants"],
        fit=fitted["fit"],
        cross_validation=cv,
        range=range_of(rows),
        range_margin=_MARGIN,
        provenance=dict(
            source=os.path.basename(source),
            rows=len(rows),
            fe_level=levels,
            package_version=__version__,
            date=datetime.date.today().isoformat(),
            pattern="cross",
            thinning=True,
            height="mid-surface (max z - min z of the substrate's mid-surface)",
        ),
    )
