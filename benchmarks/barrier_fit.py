"""Fit the closed-form barrier (kiricalc.barrier) to the FE, and the errors of it and of the
peak force, at the FE's thresholds and at the closed form's.

The FE data: the energy landscape (barrier = flat minus buckled energy, the symmetric path's) of
the paper's cross, substrate-fe and kg-fe at L = 40 mm and λ = 1.4-2.0 (the fit), and held out:
the same at L = 60 mm and the kw kirigami at 40 mm; the peak force of the snap-through curve
(24 steps, apex actuation) at 40 mm and λ = 1.4-2.0, and held out at 60 mm (λ = 1.4, 1.6) and
for kw at 40 mm (λ = 1.6, 1.8). A run that fails is reported and left out.

c_E is the geometric mean of FE over formula on the fit set, with each design's FE threshold;
the peak force's c_F = 8/(3√3) is the disc's (``kiricalc derive snap``) and is not fitted. It
prints c_E, the disc's check on each FE curve (F_max·δ*/ΔE against 8/(3√3) = 1.540, the peak's
δ/δ* against 1/√3 = 0.577, δ* the buckled state's apex height above the pushed points), every
point's FE value and both estimates with their errors, and the rms and worst errors. Nothing is
asserted.

Run:  python benchmarks/barrier_fit.py
"""

import math
import warnings

import numpy as np

import kiricalc as k
from kiricalc.barrier import barrier_estimate, peak_force_estimate
from kiricalc.fe import FESolveError
from kiricalc.fe.landscape import landscape
from kiricalc.fe.snap import snap

LAMS = (1.4, 1.6, 1.8, 2.0)
#: (kirigami, L [m], held out?)
LANDSCAPES = (("kg-fe", 0.04, False), ("kg-fe", 0.06, True), ("kw", 0.04, True))
#: (kirigami, L [m], λ, held out?)
SNAPS = [("kg-fe", 0.04, lam, False) for lam in LAMS] + [
    ("kg-fe", 0.06, 1.4, True),
    ("kg-fe", 0.06, 1.6, True),
    ("kw", 0.04, 1.6, True),
    ("kw", 0.04, 1.8, True),
]


def design(kirigami, L, lam):
    return k.Design(k.preset("substrate-fe"), k.preset(kirigami), L=L, lam=lam,
                    n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip


def _summary(label, errors):
    for held in (False, True):
        err = np.array(errors[held])
        if err.size:
            rms, worst = 100 * np.sqrt(np.mean(err**2)), 100 * np.max(np.abs(err))
            print(f"  {label}, {'held out' if held else 'fit'}: rms {rms:.1f} %, "
                  f"worst {worst:.1f} %")  # fmt: skip


def main():
    warnings.simplefilter("ignore")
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
    forces = []  # (held out?, kirigami, L, λ, FE peak force, FE λ_c)
    print("the disc's check on each snap curve: F_max delta*/barrier (8/(3 sqrt 3) = 1.540), "
          "delta at the peak / delta* (1/sqrt 3 = 0.577)")  # fmt: skip
    for kirigami, L, lam, held in SNAPS:
        try:
            curve = snap(design(kirigami, L, lam), steps=24)
        except FESolveError as err:
            print(f"  snap of {kirigami} at L = {L * 1e3:.0f} mm, lambda = {lam}: {err}")
            continue
        star = curve.displacement[0]
        print(f"  {kirigami:6s} {L * 1e3:4.0f} {lam:4.1f}  "
              f"{curve.peak_force * star / curve.barrier:.3f}  "
              f"{curve.snap_displacement / star:.3f}  ({len(curve.jumps)} jumps)")  # fmt: skip
        forces.append((held, kirigami, L, lam, curve.peak_force, curve.result.lam_c))

    ratios = [fe / barrier_estimate(design(kir, L, lam), constant=1.0, lam_c=lc)
              for held, kir, L, lam, fe, lc in barriers if not held]  # fmt: skip
    c_E = math.exp(np.mean(np.log(ratios)))
    print(f"\nc_E = {c_E:.5f} (at the FE's thresholds, on the fit set)")

    estimates = (
        ("barrier [J]", barriers, lambda d, lc: barrier_estimate(d, constant=c_E, lam_c=lc)),
        ("peak force [N]", forces,
         lambda d, lc: peak_force_estimate(d, barrier_constant=c_E, lam_c=lc)),
    )  # fmt: skip
    for name, rows, est in estimates:
        print(f"\n{name}: kirigami, L [mm], lambda, FE lambda_c, closed-form lambda_c, FE, "
              "estimate at the FE's lambda_c, error, at the closed form's, error")  # fmt: skip
        at_fe, closed = {False: [], True: []}, {False: [], True: []}
        for held, kir, L, lam, fe, lc in rows:
            d = design(kir, L, lam)
            a, b = float(est(d, lc)), float(est(d, None))
            at_fe[held].append(a / fe - 1)
            closed[held].append(b / fe - 1)
            tag = "  (held out)" if held else ""
            print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  {lc:.4f}  "
                  f"{float(k.threshold_estimate(d)):.4f}  {fe:.4e}  {a:.4e} "
                  f"{100 * (a / fe - 1):+6.1f} %  {b:.4e} "
                  f"{100 * (b / fe - 1):+6.1f} %{tag}")  # fmt: skip
        _summary("at the FE's threshold", at_fe)
        _summary("at the closed-form threshold", closed)


if __name__ == "__main__":
    main()
