"""Fit the closed-form barrier and peak force (kiricalc.barrier) to the FE, with their errors.

The FE data: the energy landscape (barrier = flat minus buckled energy, the symmetric path's) of
the paper's cross, substrate-fe and kg-fe at L = 40 mm and λ = 1.4-2.0 (the fit), and held out:
the same at L = 60 mm and the kw kirigami at 40 mm; the peak force of the snap-through curve
(24 steps, apex actuation) at 40 mm and λ = 1.4, 1.6, 1.8, 2.0 (the fit), 60 mm and kw at 1.6
(held out). A snap curve that fails is reported and left out. Each constant is the geometric
mean of FE over the formula on the fit set; it prints the constants, every point's FE value,
estimate and error, and the rms errors. Nothing is asserted.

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


def design(kirigami, L, lam):
    return k.Design(k.preset("substrate-fe"), k.preset(kirigami), L=L, lam=lam,
                    n=k.cross_area_fraction(), thinning=True, model="calibrated")  # fmt: skip


def main():
    warnings.simplefilter("ignore")
    barriers = []  # (held out?, kirigami, L, lam, FE)
    for kirigami, L, held in (("kg-fe", 0.04, False), ("kg-fe", 0.06, True), ("kw", 0.04, True)):
        land = landscape(design(kirigami, L, LAMS[-1]), LAMS)
        for p in land.points:
            if p.saving is not None and p.saving > 0:
                barriers.append((held, kirigami, L, p.lam, p.saving))
    forces = []
    runs = [("kg-fe", 0.04, lam, False) for lam in LAMS]
    runs += [("kg-fe", 0.06, 1.6, True), ("kw", 0.04, 1.6, True)]
    for kirigami, L, lam, held in runs:
        try:
            curve = snap(design(kirigami, L, lam), steps=24)
        except FESolveError as err:
            print(f"snap of {kirigami} at L = {L * 1e3:.0f} mm, lambda = {lam}: {err}")
            continue
        forces.append((held, kirigami, L, lam, curve.peak_force))

    def fit(rows, formula):
        ratios = [fe / formula(design(kir, L, lam)) for held, kir, L, lam, fe in rows if not held]
        return math.exp(np.mean(np.log(ratios)))

    c_E = fit(barriers, lambda d: barrier_estimate(d, constant=1.0))
    c_F = fit(forces, lambda d: peak_force_estimate(d, constant=1.0, barrier_constant=c_E))
    print(f"c_E = {c_E:.4f}, c_F = {c_F:.4f}")
    for name, rows, est in (
        ("barrier [J]", barriers, lambda d: barrier_estimate(d, constant=c_E)),
        ("peak force [N]", forces, lambda d: peak_force_estimate(d, constant=c_F,
                                                                  barrier_constant=c_E)),
    ):  # fmt: skip
        print(f"\n{name}: kirigami, L [mm], lambda, FE, closed form, error")
        errors = {False: [], True: []}
        for held, kir, L, lam, fe in rows:
            e = float(est(design(kir, L, lam)))
            errors[held].append(e / fe - 1)
            tag = "  (held out)" if held else ""
            print(f"  {kir:6s} {L * 1e3:4.0f} {lam:4.1f}  {fe:.4e}  {e:.4e}  "
                  f"{100 * (e / fe - 1):+6.1f} %{tag}")  # fmt: skip
        for held in (False, True):
            err = np.array(errors[held])
            print(f"  {'held out' if held else 'fit'}: rms {100 * np.sqrt(np.mean(err**2)):.1f} %, "
                  f"worst {100 * np.max(np.abs(err)):.1f} %")  # fmt: skip


if __name__ == "__main__":
    main()
