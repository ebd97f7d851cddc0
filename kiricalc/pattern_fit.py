"""The calibrated law fitted to a pattern of one's own: FE points chosen where the fit is least
sure, then the constants, their held-out error and the box they hold in.

For one pattern and one stack of materials the trilayer's law (:mod:`kiricalc.calibration`)
has five constants that the pattern sets: the threshold's c and h,

    s_c = c D/(Y L²) / (1 + h T),        T = (n E_k/E_s)(t_s/L)²,

(the pattern's coverage n and the materials are fixed, so the cross's n^b and 1 + kρ are part of
c), and the height's β, q and r,

    (κL)² = β s^q (L/t_k)^r (s − s_c),    H/L = κL / (2√((κL)² + 16)).

Both fits are linear least squares: q1/s_c = 1/c + (h/c) T with q1 = D/(Y L²) on the FE's
thresholds, and log((κL)²/(s − s_c)) = log β + q log s + r log(L/t_k) on the FE's heights
(κL from H/L through the pyramid law). With one size only, h and r are 0.

The FE points (:func:`calibrate_pattern`) start with a path at the box's smallest and largest
size to its largest pre-stretch, which gives the threshold at both; each further round adds a
path at the size where a jackknife of the fit (each size's points left out in turn) spreads
most, to the pre-stretches where it spreads most, until the budget is spent or the spread is
below a tolerance (one such path for each worker a round). Every FE point is a campaign row
(:mod:`kiricalc.campaign`), solved on Dask and cached by its scene's hash, so an interrupted
calibration resumes where it stopped.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fit_pattern", "held_out_errors", "calibrate_pattern", "PATTERN_STACKS"]

#: the stacks a pattern's own calibration covers
PATTERN_STACKS = ("trilayer",)
#: a jackknife spread of the predicted H/L below this (relative) ends the point selection
SURE = 0.01


def _features(design, L):
    """q1 = D/(Y L²) and T of ``design`` at sizes ``L`` (the threshold law's ingredients)."""
    from .threshold import stiffness_ratio, thickness_share

    tri = design.replace(stack="trilayer")
    L = np.asarray(L, dtype=float)
    return stiffness_ratio(tri) / L**2, np.asarray(thickness_share(tri.replace(L=L)))


def _fit_threshold(design, L, lam_c):
    """c and h from the FE's thresholds ``lam_c`` at sizes ``L`` (one per size), both >= 0 as
    the threshold law has them: where the free fit's h is negative (the thresholds fall off
    1/L² faster than the law can follow) the law takes h = 0 and the best c for it."""
    L, lam_c = np.asarray(L, dtype=float), np.asarray(lam_c, dtype=float)
    s_c = 1.0 - 1.0 / lam_c
    q1, T = _features(design, L)
    y = q1 / s_c
    if len(np.unique(np.round(L, 12))) >= 2:
        A = np.c_[np.ones_like(T), T]
        (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
        if a > 0 and b >= 0:
            return 1.0 / a, b / a
    return 1.0 / float(np.mean(y)), 0.0


def _s_c(design, L, c, h):
    """s_c at sizes ``L`` of the threshold law with the pattern's c and h
    (:func:`kiricalc.threshold.critical_mismatch`, its other factors 0)."""
    from .threshold import critical_mismatch

    tri = design.replace(stack="trilayer", L=np.asarray(L, dtype=float))
    return np.asarray(critical_mismatch(tri, constant=c, exponent=0.0, kirigami=0.0,
                                        saturation=0.0, thickness=h))  # fmt: skip


def _x2(hl):
    """(κL)² of the pyramid law's H/L (its inverse)."""
    hl = np.asarray(hl, dtype=float)
    return 64.0 * hl**2 / (1.0 - 4.0 * hl**2)


def fit_pattern(rows, design) -> dict:
    """The law's constants for one pattern from FE ``rows`` (dicts with ``L``, ``lam``,
    ``hl_mid`` and ``lam_c``) on the materials of ``design``.

    Examples
    --------
    Rows made by the law itself give its constants back:

    >>> import kiricalc as k
    >>> d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=2.0, n=0.6,
    ...              thinning=True)
    >>> law = dict(c=300.0, h=2000.0, beta=20.0, q=0.5, r=0.3)
    >>> rows = []
    >>> for L in (0.03, 0.04, 0.06):
    ...     s_c = _s_c(d, L, law["c"], law["h"])
    ...     for lam in (1.7, 1.85, 2.0):
    ...         s = 1 - 1 / lam
    ...         x = (law["beta"] * s ** law["q"] * (L / 1.6e-3) ** law["r"] * (s - s_c)) ** 0.5
    ...         hl = x / (2 * (x * x + 16) ** 0.5)
    ...         rows.append(dict(L=L, lam=lam, lam_c=1 / (1 - s_c), hl_mid=hl))
    >>> got = fit_pattern(rows, d)
    >>> [round(got[k], 6) for k in ("threshold_constant", "threshold_thickness_constant",
    ...  "beta_trilayer", "q_trilayer", "r_trilayer")]
    [300.0, 2000.0, 20.0, 0.5, 0.3]
    """
    rows = [r for r in rows if r.get("hl_mid") is not None and r.get("lam_c") is not None]
    if not rows:
        raise ValueError("rows: no FE point with a height and a threshold to fit")
    by_size: dict[float, float] = {}
    for r in rows:
        by_size.setdefault(float(r["L"]), float(r["lam_c"]))
    # a saddle or a state folded through the kirigami is no shape the law describes; its path's
    # threshold (the flat branch's) still counts
    rows = [r for r in rows if _shape(r)]
    sizes = np.array(sorted(by_size))
    c, h = _fit_threshold(design, sizes, [by_size[L] for L in sizes])
    L = np.array([float(r["L"]) for r in rows])
    lam = np.array([float(r["lam"]) for r in rows])
    hl = np.array([float(r["hl_mid"]) for r in rows])
    s = 1.0 - 1.0 / lam
    excess = s - _s_c(design, L, c, h)
    use = (excess > 0) & (hl > 0) & (hl < 0.5)
    if np.count_nonzero(use) < 2:
        raise ValueError("rows: fewer than two FE points above the threshold to fit the heights")
    slender = L / float(design.kirigami.thickness)
    y = np.log(_x2(hl[use]) / excess[use])
    cols = [np.ones(np.count_nonzero(use)), np.log(s[use])]
    several = len(np.unique(np.round(L[use], 12))) >= 2
    if several:
        cols.append(np.log(slender[use]))
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)
    return dict(
        threshold_constant=float(c),
        threshold_coverage_exponent=0.0,
        threshold_kirigami_constant=0.0,
        threshold_saturation=0.0,
        threshold_thickness_constant=float(h),
        beta_trilayer=float(np.exp(coef[0])),
        q_trilayer=float(coef[1]),
        r_trilayer=float(coef[2]) if several else 0.0,
        p_trilayer=0.0,
    )


def _shape(row) -> bool:
    """Whether an FE row is a shape the law describes: stable and not folded through."""
    return row.get("stable") is not False and row.get("trusted") is not False


def predict(constants, design, L, lam):
    """H/L of the fitted law at sizes ``L`` and pre-stretches ``lam`` (flat below the
    threshold): the calibrated law itself (:func:`kiricalc.calibration.calibrated`)."""
    from .calibration import calibrated

    e = np.asarray(lam, dtype=float) - 1.0
    return calibrated(design, e, "trilayer", np.asarray(L, dtype=float), constants)[1]


def _lam_c(constants, design, L):
    from .calibration import threshold_of

    return threshold_of(design, L, constants)


def held_out_errors(rows, design) -> dict:
    """Each size's points predicted by the fit to the other sizes' (a size is one FE path, so
    its points are not independent of each other): the relative H/L errors (rms, max) and the
    thresholds' errors (max |Δλ_c|). With one size, the points left out one at a time."""
    rows = [r for r in rows if r.get("hl_mid") is not None and r.get("lam_c") is not None]
    sizes = sorted({float(r["L"]) for r in rows})
    groups = (
        [[r for r in rows if float(r["L"]) == L] for L in sizes]
        if len(sizes) >= 3
        else [[r] for r in rows]
    )
    rel, dlam = [], []
    for out, c in _left_out(rows, design, groups):
        for r in out:
            if float(r["hl_mid"]) > 0 and _shape(r):
                got = float(predict(c, design, r["L"], r["lam"]))
                rel.append(got / float(r["hl_mid"]) - 1.0)
        dlam.append(float(_lam_c(c, design, out[0]["L"])) - float(out[0]["lam_c"]))
    errs = np.array(rel)
    return dict(
        points=int(errs.size),
        rms_rel_error=float(np.sqrt(np.mean(errs**2))) if errs.size else None,
        max_rel_error=float(np.max(np.abs(errs))) if errs.size else None,
        threshold_max_abs_error=float(np.max(np.abs(dlam))) if dlam else None,
        by="size" if len(sizes) >= 3 else "point",
    )


def _left_out(rows, design, groups):
    """Each of ``groups`` (lists of rows) with the fit to the other rows, where they fit."""
    for out in groups:
        rest = [r for r in rows if all(r is not o for o in out)]
        try:
            fitted = fit_pattern(rest, design)
        except ValueError:
            continue
        yield out, fitted


def _spread(rows, design, L, lam):
    """The jackknife spread (relative std) of the predicted H/L at (L, lam): the fit again with
    each size's points left out in turn."""
    sizes = sorted({float(r["L"]) for r in rows})
    groups = [[r for r in rows if float(r["L"]) == size] for size in sizes]
    preds = [predict(c, design, L, lam) for _, c in _left_out(rows, design, groups)]
    if len(preds) < 2:
        return np.full(np.shape(L), np.inf)
    preds = np.array(preds)
    mean = preds.mean(axis=0)
    return np.where(mean > 0, preds.std(axis=0) / np.where(mean > 0, mean, 1.0), 0.0)


def calibrate_pattern(
    pattern,
    design,
    *,
    L_range: tuple[float, float] | None = None,
    lam_max: float = 2.0,
    budget: int = 40,
    level: str = "quick",
    workers: int = 2,
    scheduler: str | None = None,
    cache_dir: str | None = None,
    progress=None,
) -> dict:
    """Fit the law to the FE on ``pattern`` (:class:`kiricalc.patterns.Pattern`) with the
    materials and stack thicknesses of ``design`` (a trilayer), over sizes ``L_range`` [m]
    (default 0.75-1.5 of the pattern's own) and pre-stretches from the threshold to
    ``lam_max``; at most ``budget`` FE points at mesh ``level``. Returns the calibration record
    (:mod:`kiricalc.calibration_store`: constants, box, held-out error, the FE points and their
    provenance). ``progress(message)`` is told each round.
    """
    from . import __version__
    from .calibration import RANGE_KEYS, calibration
    from .calibration_store import pattern_key
    from .campaign import Campaign, run_campaign, scene_key

    if design.stack != "trilayer":
        raise ValueError(f"design: a pattern's calibration is the trilayer's; got {design.stack}")
    if budget < 4:
        raise ValueError(f"budget: must be at least 4 FE points; got {budget}")
    lo, hi = L_range if L_range is not None else (0.75 * pattern.L, 1.5 * pattern.L)
    if not 0 < lo < hi:
        raise ValueError(f"L_range: must be 0 < L_min < L_max; got {lo!r}, {hi!r}")
    say = progress or (lambda message: None)
    base = dict(
        substrate=design.substrate.name,
        kirigami=design.kirigami.name,
        materials={
            design.substrate.name: _material(design.substrate),
            design.kirigami.name: _material(design.kirigami),
        },
        t_s=float(design.substrate.thickness),
        t_k=float(design.kirigami.thickness),
        stack="trilayer",
        thinning=bool(design.thinning),
        pattern=pattern.name,
        w_over_L=1.0 / 12.0,
        level=level,
        n=float(pattern.n),
    )
    fe_options = {"geometry": pattern}
    rows: list = []
    asked: set = set()

    def solve(points):
        nonlocal rows
        points = [p for p in points if (p["L"], p["lam"]) not in asked]
        if not points:
            return
        for p in points:
            asked.add((p["L"], p["lam"]))
        keys = tuple(scene_key(p, fe_options) for p in points)
        got, solved = run_campaign(Campaign(tuple(points), fe_options, keys), cache_dir=cache_dir,
                                   workers=workers, scheduler=scheduler)  # fmt: skip
        failed = [r for r in got if r.get("error")]
        rows += [r for r in got if not r.get("error")]
        say(f"{len(got)} FE points ({solved} solved, {len(got) - solved} cached, "
            f"{len(failed)} failed); {len(rows)} of at most {budget} in the fit")  # fmt: skip

    def point(L, lam):
        return dict(base, L=float(L), lam=float(round(lam, 6)))

    say(f"threshold and largest pre-stretch at L = {lo:.4g} m and {hi:.4g} m")
    solve([point(lo, lam_max), point(hi, lam_max)])
    sizes = np.geomspace(lo, hi, 5)
    fractions = np.array([0.12, 0.3, 0.55, 0.8, 1.0])
    while len(asked) < budget:
        c = fit_pattern(rows, design)
        lam_c = np.array([float(_lam_c(c, design, L)) for L in sizes])
        grid_L = np.repeat(sizes, fractions.size)
        grid_lam = np.round((lam_c[:, None] + (lam_max - lam_c[:, None]) * fractions).ravel(), 6)
        fresh = np.array([(float(a), float(b)) not in asked for a, b in zip(grid_L, grid_lam)])
        if not fresh.any():
            break
        have = len({float(r["L"]) for r in rows})
        if have < 3:
            score = np.where(fresh, 1.0, -np.inf)
            # a third size first: the jackknife needs three
            score[np.isin(np.round(grid_L, 12), np.round([lo, hi], 12))] *= 0.5
        else:
            score = np.where(fresh, _spread(rows, design, grid_L, grid_lam), -np.inf)
        best = int(np.argmax(score))
        if have >= 3 and score[best] < SURE:
            say(f"the fit is sure to {score[best]:.2%} everywhere in the box: done")
            break
        # a path a worker: the sizes where the fit is least sure, each to its least sure targets
        batch: list[tuple[float, np.ndarray]] = []
        room = budget - len(asked)
        for size in grid_L[np.argsort(-score)]:
            if len(batch) >= max(1, workers) or room <= 0:
                break
            if any(np.isclose(size, b[0]) for b in batch):
                continue
            at = np.flatnonzero(np.isclose(grid_L, size) & fresh & np.isfinite(score))
            chosen = at[np.argsort(-score[at])][: min(4, room)]
            if len(chosen):
                batch.append((size, chosen))
                room -= len(chosen)
        for size, chosen in batch:
            targets = ", ".join(f"{grid_lam[i]:.3f}" for i in chosen)
            say(f"a path at L = {size:.4g} m to lambda {targets}")
        solve([point(grid_L[i], grid_lam[i]) for _, chosen in batch for i in chosen])
    constants = fit_pattern(rows, design)
    errors = held_out_errors(rows, design)
    cross = calibration()
    lam_cs = [float(r["lam_c"]) for r in rows]
    box = {
        "lam": [float(min(lam_cs)), float(lam_max)],
        "L": [float(lo), float(hi)],
        "t_s": [float(design.substrate.thickness)] * 2,
        "t_k": [float(design.kirigami.thickness)] * 2,
        "n": [float(pattern.n)] * 2,
        "E_k_over_E_s": [float(design.kirigami.E / design.substrate.E)] * 2,
    }
    assert set(box) == set(RANGE_KEYS)
    return dict(
        law="trilayer: (kappa L)^2 = beta_t s^q_t (L/t_k)^r_t (s - s_c), H/L = kappa L/(2 sqrt("
        "(kappa L)^2 + 16)); s_c = c D/(Y L^2)/(1 + h T); fitted on one pattern and one stack "
        "of materials",
        pattern_key=pattern_key(pattern),
        stacks=list(PATTERN_STACKS),
        constants={**cross["constants"], **constants},
        fit=dict(points=len(rows), sizes=len({float(r["L"]) for r in rows})),
        cross_validation=errors,
        range=box,
        range_margin=0.02,
        provenance=dict(
            pattern=pattern.name,
            pattern_key=pattern_key(pattern),
            parameters=dict(pattern.parameters),
            fe_level=level,
            package_version=__version__,
            materials=base["materials"],
            thinning=bool(design.thinning),
            height="mid-surface (max z - min z of the substrate's mid-surface)",
            budget=int(budget),
        ),
        points=[
            {
                k: r.get(k)
                for k in (
                    "L",
                    "lam",
                    "hl_mid",
                    "lam_c",
                    "stable",
                    "trusted",
                    "dofs",
                    "factorizations",
                    "seconds",
                    "key",
                )
            }
            for r in rows
        ],  # fmt: skip
    )


def _material(m) -> dict:
    return {"C1": float(m.C1), "C2": float(m.C2), "thickness": float(m.thickness),
            "density": float(m.density)}  # fmt: skip
