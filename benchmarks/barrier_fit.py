"""Fit the closed-form barrier and peak force (kiricalc.barrier) to the FE, and their errors at
the FE's thresholds and at the closed form's.

The FE data:
- the energy landscape (barrier = flat minus buckled energy, the symmetric path's) of the
  paper's cross, substrate-fe and kg-fe at L = 40 mm and λ = 1.4-2.0 (c_E's fit), and held out
  the same at L = 60 mm and for the kw kirigami at 40 mm;
- the snap-through curves (24 steps, apex actuation) of crosses of 40-80 mm, kg-fe and kw,
  λ = 1.4-1.8 (SNAPS): their peak forces fit the knee h₀ and slope a of the force factor
  (least squares on the relative error of the whole estimate at each design's FE threshold),
  and each is also predicted by the knee fitted without it (leave one out).

c_E is the geometric mean of FE over formula on the landscapes' fit set, with each design's FE
threshold. The force's shallow constant 8/(3√3) is the disc's (``kiricalc derive snap``). It
prints c_E, each snap's F_max·H/ΔE (H the FE's apex height above the pushed points, ΔE the FE's
barrier) beside the FE's H/L, the knee's fit, every point's FE value and both estimates with
their errors, and the rms and worst errors: over all points, and over those at least 0.1 above
their FE threshold (the height law's own margin). Two processes share the snaps. Nothing is
asserted.

The FE's figures are kept in benchmarks/.barrier_fit_cache.json (delete it after changing the
FE), so that a refit after a change to the closed form runs no FE.

Run:  python benchmarks/barrier_fit.py
"""

import json
import math
import os
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import kiricalc as k
from kiricalc import barrier
from kiricalc.barrier import barrier_estimate, peak_force_factor
from kiricalc.calibration import calibrated

LAMS = (1.4, 1.6, 1.8, 2.0)
#: (kirigami, L [m], held out?)
LANDSCAPES = (("kg-fe", 0.04, False), ("kg-fe", 0.06, True), ("kw", 0.04, True))
#: (kirigami, L [m], λ): shallow to deep, both kirigami
SNAPS = [
    ("kg-fe", 0.04, 1.4), ("kg-fe", 0.04, 1.5), ("kg-fe", 0.04, 1.6), ("kg-fe", 0.04, 1.8),
    ("kg-fe", 0.045, 1.8), ("kg-fe", 0.05, 1.6), ("kg-fe", 0.05, 1.8), ("kg-fe", 0.055, 1.6),
    ("kg-fe", 0.06, 1.4), ("kg-fe", 0.06, 1.6), ("kg-fe", 0.06, 1.8), ("kg-fe", 0.065, 1.4),
    ("kg-fe", 0.07, 1.4), ("kg-fe", 0.07, 1.5), ("kg-fe", 0.08, 1.4),
    ("kw", 0.04, 1.6), ("kw", 0.04, 1.8), ("kw", 0.05, 1.6), ("kw", 0.05, 1.8),
    ("kw", 0.06, 1.6), ("kw", 0.07, 1.5), ("kw", 0.08, 1.4),
]  # fmt: skip
MARGIN = 0.1


def design(kirigami, L, lam):
    return k.Design(k.preset("substrate-fe"), k.preset(kirigami), L=L, lam=lam,
                    n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip


def _snap(spec):
    """One snap curve's figures, or the error's text."""
    from kiricalc.fe import FESolveError
    from kiricalc.fe.snap import snap

    warnings.simplefilter("ignore")
    try:
        curve = snap(design(*spec), steps=24)
    except FESolveError as err:
        return spec, str(err)
    star = curve.displacement[0]
    return spec, dict(
        peak=curve.peak_force,
        lam_c=curve.result.lam_c,
        ratio=curve.peak_force * star / curve.barrier,
        at=curve.snap_displacement / star,
        jumps=len(curve.jumps),
        hl=curve.result.results[0].hl_mid,
        barrier=curve.barrier,
    )


def _pieces(spec, lam_c):
    """The estimate's parts at a threshold: (closed-form barrier, calibrated H/L, L)."""
    d = design(*spec)
    lc = float(k.threshold_estimate(d)) if lam_c is None else lam_c
    _, hl = calibrated(d, d.eps, "trilayer", spec[1], lam_c=lc)
    return float(barrier_estimate(d, lam_c=lc)), float(hl), spec[1]


def _force(pieces, knee, slope):
    b, hl, L = pieces
    return float(peak_force_factor(hl, knee=knee, slope=slope)) * b / (hl * L)


def _fit_knee(rows):
    from scipy.optimize import least_squares

    def residuals(p):
        return [_force(r["at_fe"], *p) / r["peak"] - 1.0 for r in rows]

    start, limits = (
        [barrier.STEEP_KNEE, barrier.STEEP_SLOPE],
        ([0.0, 0.0], [barrier.STEEP_LIMIT, np.inf]),
    )
    return least_squares(residuals, start, bounds=limits).x


def _fit_barrier(points, keys, kirigami=True):
    """(c_E, c_K) by least squares on the logarithm of estimate over FE, each at its FE
    threshold (c_K = 0 without ``kirigami``)."""
    from scipy.optimize import least_squares

    specs = [(design(*key), *points[key]) for key in keys]

    def residuals(p):
        c_k = p[1] if kirigami else 0.0
        return [math.log(float(barrier_estimate(d, constant=math.exp(p[0]),
                                                kirigami_constant=c_k, lam_c=lc)) / fe)
                for d, fe, lc in specs]  # fmt: skip

    start = [math.log(barrier.BARRIER_CONSTANT), barrier.KIRIGAMI_CONSTANT]
    bounds = ([-np.inf, 0.0], np.inf) if kirigami else (-np.inf, np.inf)
    p = least_squares(residuals, start if kirigami else start[:1], bounds=bounds).x
    return math.exp(p[0]), (float(p[1]) if kirigami else 0.0)


def _summary(label, errors, near):
    err, near = np.array(errors), np.array(near)
    for name, keep in (("all", np.ones_like(near)), (f"lambda >= lambda_c + {MARGIN}", ~near)):
        e = err[keep]
        if e.size:
            print(f"  {label}, {name} ({e.size}): rms {100 * np.sqrt(np.mean(e**2)):.1f} %, "
                  f"worst {100 * np.max(np.abs(e)):.1f} %")  # fmt: skip


CACHE = os.path.join(os.path.dirname(os.path.abspath(__file__)), ".barrier_fit_cache.json")


def _fe_figures():
    """(snaps, barriers) of the FE: from the cache when it holds every design, else solved."""
    from kiricalc.fe import FESolveError
    from kiricalc.fe.landscape import landscape

    if os.path.exists(CACHE):
        saved = json.load(open(CACHE))
        snaps = [(tuple(spec), rec) for spec, rec in saved["snaps"]]
        if [s for s, _ in snaps] == [tuple(s) for s in SNAPS]:
            return snaps, [tuple(b) for b in saved["barriers"]]
    with ProcessPoolExecutor(2) as pool:
        snaps = pool.map(_snap, SNAPS)
        barriers = []  # (held out?, kirigami, L, λ, FE barrier, FE λ_c)
        for kirigami, L, held in LANDSCAPES:
            try:
                land = landscape(design(kirigami, L, LAMS[-1]), LAMS)
            except FESolveError as err:
                print(f"landscape of {kirigami} at L = {L * 1e3:.0f} mm: {err}")
                continue
            for p in land.points:
                if p.saving is not None and p.saving > 0:
                    barriers.append((held, kirigami, L, p.lam, p.saving, land.lam_c))
        snaps = list(snaps)
    json.dump(dict(snaps=snaps, barriers=barriers), open(CACHE, "w"))
    return snaps, barriers


def main():
    warnings.simplefilter("ignore")
    snaps, barriers = _fe_figures()

    # every FE barrier once: the landscapes', and the snaps' at other sizes (the same
    # quantity, the flat state's energy minus the buckled one's, on the symmetric path)
    points = {(kir, L, lam): (fe, lc) for _, kir, L, lam, fe, lc in barriers}
    for (kir, L, lam), rec in snaps:
        if not isinstance(rec, str):
            points.setdefault((kir, L, lam), (rec["barrier"], rec["lam_c"]))
    keys = sorted(points)
    c_E, c_K = _fit_barrier(points, keys)
    disc = _fit_barrier(points, keys, kirigami=False)[0]
    print(f"c_E = {c_E:.5f}, c_K = {c_K:.4f} (all {len(keys)} FE barriers at their FE "
          f"thresholds; shipped {barrier.BARRIER_CONSTANT}, {barrier.KIRIGAMI_CONSTANT}); "
          f"the disc's alone (c_K = 0): c_E = {disc:.5f}")  # fmt: skip
    print("\nbarrier [J]: kirigami, L [mm], lambda, FE lambda_c, FE, estimate at the FE's "
          "lambda_c, error, with its design left out of the fit, at the closed form's, error, "
          "the disc's alone")  # fmt: skip
    errs = {"fe": [], "lodo": [], "cf": [], "disc": [], "near": []}
    # each design (kirigami, L) left out of the fit once, for all its λ
    left_out = {q[:2]: _fit_barrier(points, [p for p in keys if p[:2] != q[:2]]) for q in keys}
    for kir, L, lam in keys:
        fe, lc = points[(kir, L, lam)]
        d = design(kir, L, lam)
        a, b = float(barrier_estimate(d, lam_c=lc)), float(barrier_estimate(d))
        c1, c2 = left_out[(kir, L)]
        lodo = float(barrier_estimate(d, constant=c1, kirigami_constant=c2, lam_c=lc))
        plain = float(barrier_estimate(d, constant=disc, kirigami_constant=0.0, lam_c=lc))
        for key, x in (("fe", a), ("lodo", lodo), ("cf", b), ("disc", plain)):
            errs[key].append(x / fe - 1)
        errs["near"].append(lam < lc + MARGIN)
        print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  {lc:.4f}  {fe:.4e}  {a:.4e} "
              f"{100 * (a / fe - 1):+6.1f} %  {100 * (lodo / fe - 1):+6.1f} %  {b:.4e} "
              f"{100 * (b / fe - 1):+6.1f} %  {100 * (plain / fe - 1):+6.1f} %")  # fmt: skip
    _summary("at the FE's threshold", errs["fe"], errs["near"])
    _summary("at the FE's threshold, its design left out of the fit", errs["lodo"], errs["near"])
    _summary("at the closed-form threshold", errs["cf"], errs["near"])
    _summary("the disc's alone (c_K = 0), at the FE's threshold", errs["disc"], errs["near"])

    print("\nsnap curves: kirigami, L [mm], lambda, FE H/L, F_max H/dE (the disc: 8/(3 sqrt 3) "
          "= 1.540), peak at delta/delta*, jumps")  # fmt: skip
    rows = []
    for spec, rec in snaps:
        kir, L, lam = spec
        if isinstance(rec, str):
            print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  failed: {rec}")
            continue
        print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  {rec['hl']:.3f}  {rec['ratio']:.3f}  "
              f"{rec['at']:.3f}  {rec['jumps']}")  # fmt: skip
        rows.append(dict(rec, spec=spec, at_fe=_pieces(spec, rec["lam_c"]),
                         closed=_pieces(spec, None)))  # fmt: skip

    knee, slope = _fit_knee(rows)
    print(f"\nthe force factor's knee h0 = {knee:.4f}, slope a = {slope:.3f} (all snaps, at the "
          f"FE's thresholds; shipped {barrier.STEEP_KNEE}, {barrier.STEEP_SLOPE})")  # fmt: skip
    print("\npeak force [N]: kirigami, L [mm], lambda, FE lambda_c, calibrated H/L, factor, FE, "
          "estimate at the FE's lambda_c, error, left out of the knee's fit, at the closed "
          "form's, error")  # fmt: skip
    errs = {"fe": [], "loo": [], "cf": [], "disc": [], "near": []}
    for i, r in enumerate(rows):
        kir, L, lam = r["spec"]
        a = _force(r["at_fe"], barrier.STEEP_KNEE, barrier.STEEP_SLOPE)
        loo = _force(r["at_fe"], *_fit_knee(rows[:i] + rows[i + 1 :]))
        b = _force(r["closed"], barrier.STEEP_KNEE, barrier.STEEP_SLOPE)
        disc = _force(r["at_fe"], barrier.STEEP_KNEE, 0.0)
        fe = r["peak"]
        for key, x in (("fe", a), ("loo", loo), ("cf", b), ("disc", disc)):
            errs[key].append(x / fe - 1)
        errs["near"].append(lam < r["lam_c"] + MARGIN)
        factor = float(peak_force_factor(r["at_fe"][1]))
        print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  {r['lam_c']:.4f}  {r['at_fe'][1]:.3f}  "
              f"{factor:.3f}  {fe:.4e}  {a:.4e} {100 * (a / fe - 1):+6.1f} %  "
              f"{100 * (loo / fe - 1):+6.1f} %  {b:.4e} {100 * (b / fe - 1):+6.1f} %")  # fmt: skip
    _summary("at the FE's threshold", errs["fe"], errs["near"])
    _summary("at the FE's threshold, each left out of the knee's fit", errs["loo"], errs["near"])
    _summary("at the closed-form threshold", errs["cf"], errs["near"])
    _summary("the disc's constant alone, at the FE's threshold", errs["disc"], errs["near"])


if __name__ == "__main__":
    main()
