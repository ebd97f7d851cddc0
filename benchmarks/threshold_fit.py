"""Fit the closed-form buckling threshold's constant to FE thresholds, and check its exponent.

The law (kiricalc.threshold, derived in kiricalc.symbolic as "threshold"): the trilayer stays
flat while its mismatch strain s = 1 − 1/λ is below s_c = c · D / (Y L²), D the laminate's
bending stiffness and Y its stretching stiffness (both per unit width, with the design's
coverage n, the substrate at its own thickness), L the pattern's size. The FE thresholds come from
kiricalc.fe.threshold on the quick level for the paper's cross: L = 30-80 mm, the kg-fe kirigami
at its thickness and at half of it, and the kw kirigami.

Fitted in logarithms: c is the geometric mean of s_FE · Y L² / D; the exponent p of
s_c ∝ (√(D/Y)/L)^p is the slope of a straight line through the same points (2 in the law).
Writes kiricalc/data/threshold_fit.json (the points, c, the exponent, the worst λ_c error and
the provenance) and prints them.

Run:  python benchmarks/threshold_fit.py [--refit]   (--refit: fit the shipped points again)
"""

import datetime
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "kiricalc", "data", "threshold_fit.json")
SIZES = (0.03, 0.04, 0.05, 0.065, 0.08)
#: (kirigami preset, factor on its thickness)
STACKS = (("kg-fe", 1.0), ("kg-fe", 0.5), ("kw", 1.0))


def designs():
    import kiricalc as k

    for name, factor in STACKS:
        kg = k.preset(name)
        kir = k.Material(kg.C1, kg.C2, kg.thickness * factor, name=f"{name} x{factor:g}")
        for L in SIZES:
            yield dict(kirigami=name, thickness_factor=factor, L=L), k.Design(
                k.preset("substrate-fe"), kir, L=L, lam=1.5, n=k.cross_area_fraction(), thinning=True)


def solve():
    """The FE threshold of every design of the grid."""
    from kiricalc.fe import threshold

    rows = []
    for point, d in designs():
        t0 = time.perf_counter()
        r = threshold(d)
        point.update(lam_c=r.lam_c, seconds=time.perf_counter() - t0, t_k=float(d.kirigami.thickness))
        rows.append(point)
        print(f"{point['kirigami']} x{point['thickness_factor']:g} L = {1e3 * point['L']:.0f} mm: "
              f"lambda_c = {r.lam_c:.5f} ({point['seconds']:.1f} s)", flush=True)
    return rows


def main(rows=None):
    import kiricalc as k
    from kiricalc.threshold import stiffness_ratio, threshold_estimate

    rows = solve() if rows is None else rows
    grid = [d for _, d in designs()]
    s = np.array([1.0 - 1.0 / r["lam_c"] for r in rows])
    x = np.sqrt([stiffness_ratio(d) for d in grid]) / np.array([r["L"] for r in rows])  # √(D/Y)/L
    c = float(np.exp(np.mean(np.log(s / x ** 2))))
    p, _ = np.polyfit(np.log(x), np.log(s), 1)
    errors = [float(threshold_estimate(d, constant=c) - r["lam_c"]) for d, r in zip(grid, rows)]
    fit = dict(constant=c, exponent_fitted=float(p), max_abs_error_lam_c=float(np.max(np.abs(errors))),
               points=rows,
               provenance=dict(fe_level="quick (1)", package_version=k.__version__,
                               date=datetime.date.today().isoformat(), pattern="cross",
                               substrate="substrate-fe", thinning=True,
                               script="benchmarks/threshold_fit.py"))
    with open(OUT, "w") as f:
        json.dump(fit, f, indent=1)
    print(f"\nconstant c = {c:.4f}; fitted exponent {p:.3f} (the law: 2); worst |lambda_c - FE| = "
          f"{fit['max_abs_error_lam_c']:.4f}")
    for r, e in zip(rows, errors):
        print(f"  {r['kirigami']} x{r['thickness_factor']:g} L = {1e3 * r['L']:.0f} mm: FE {r['lam_c']:.4f}, "
              f"law {r['lam_c'] + e:.4f} ({e:+.4f})")


if __name__ == "__main__":
    # --refit: refit the shipped FE points without solving them again
    main(json.load(open(OUT))["points"] if "--refit" in sys.argv else None)
