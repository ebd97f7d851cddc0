"""Bistability of the reference cross: both states at lambda = 1.6, the snap-through curve there
and the landscape over five pre-stretches, with their wall times (the aims: the snap curve and
the landscape over 5 values each in at most 60 s; the work along the curve within 0.5 % of the
energy change).

The reference cross: substrate-fe and kg-fe sheets, L = 40 mm, thinning on, the quick level.
It prints each state (H/L, energy, stability, how it was found), the bilayer's verdict at
lambda = 1.4, the landscape's table and the seconds each took. Nothing is asserted.

Run:  python benchmarks/bistability.py
"""

import time

import kiricalc as k
from kiricalc.fe import states
from kiricalc.fe.landscape import landscape
from kiricalc.fe.snap import snap


def main():
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    for design, lam in ((d, 1.6), (d.replace(stack="bilayer"), 1.4)):
        t0 = time.perf_counter()
        found = states(design, lam=lam)
        print(f"\n{design.stack} at lambda = {lam}: {found.note} "
              f"({time.perf_counter() - t0:.1f} s)")  # fmt: skip
        for s in found.states:
            print(f"  {s.name:8s} H/L {s.hl_mid:.6f}  energy {s.energy:.6e} J  stable {s.stable}"
                  f"  ({s.how})")  # fmt: skip
    t0 = time.perf_counter()
    curve = snap(d, steps=40)
    seconds = time.perf_counter() - t0
    print(f"\nsnap-through at lambda = 1.6, apex, 40 steps: {seconds:.1f} s (aim <= 60 s)")
    print(f"  peak force {curve.peak_force:.6g} N at {curve.snap_displacement * 1e3:.4g} mm "
          f"(from {curve.displacement[0] * 1e3:.4g} mm); barrier {curve.barrier:.6g} J; "
          f"work within {100 * curve.work_error:.3f} % of the barrier (aim <= 0.5 %)")  # fmt: skip
    t0 = time.perf_counter()
    land = landscape(d, [1.2, 1.4, 1.6, 1.8, 2.0])
    seconds = time.perf_counter() - t0
    print(f"\nlandscape over 5 pre-stretches: {seconds:.1f} s (aim <= 60 s); "
          f"lambda_c = {land.lam_c:.5f}")  # fmt: skip
    print("lambda  flat energy [J]  flat negative eigenvalues  buckled energy [J]  saving [J]")
    for p in land.points:
        b = "-" if p.buckled_energy is None else f"{p.buckled_energy:.6e}"
        s = "-" if p.saving is None else f"{p.saving:.3e}"
        print(f"{p.lam:6.2f}  {p.flat_energy:.6e}  {p.flat_negative_pivots:>25d}  {b:>18s}  {s}")


if __name__ == "__main__":
    main()
