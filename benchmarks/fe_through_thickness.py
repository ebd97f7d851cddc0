"""The reference cross at λ = 1.4 against the element layers through the substrate.

Level 1's planar mesh (docs/accuracy.md), with each of its two row depths beside the arm, and
1 to 8 element layers through the substrate: the threshold λ_c of the flat branch, H/L (the
substrate's mid-surface) at λ = 1.4, how deep the bare substrate folds at the arm's edge, the
unknowns and the wall time. It prints a table and the changes from one layer count to the next;
nothing is asserted.

Run:  python benchmarks/fe_through_thickness.py [LAYERS]   (default 1,2,3,4,6,8)
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import FESolveError, verify

ROWS = ((0.18,), (0.29,))


def reference_design():
    return k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.4,
                    n=k.cross_area_fraction(), thinning=True)  # fmt: skip


def main(layers):
    d = reference_design()
    print("| row depth / t_s | substrate layers | unknowns | lambda_c | H/L at 1.4 | fold depth "
          "[mm] | wall time [s] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for rows in ROWS:
        before = None
        for n in layers:
            t0 = time.perf_counter()
            try:
                r = verify(d, level=1, lams=[1.4], rows=rows, substrate_sublayers=n)
            except FESolveError as err:
                print(f"| {rows[0]} | {n} | - | - | failed: {err} | - | - |")
                continue
            x = r.results[0]
            change = ""
            if before is not None:
                change = f" ({x.hl_mid - before[1]:+.4f}; lambda_c {r.lam_c - before[0]:+.5f})"
            seconds = time.perf_counter() - t0
            print(f"| {rows[0]} | {n} | {r.dofs} | {r.lam_c:.5f} | {x.hl_mid:.4f}{change} | "
                  f"{1e3 * x.fold_depth:.4f} | {seconds:.1f} |", flush=True)  # fmt: skip
            before = (r.lam_c, x.hl_mid)


if __name__ == "__main__":
    wanted = sys.argv[1] if len(sys.argv) > 1 else "1,2,3,4,6,8"
    main([int(n) for n in wanted.split(",")])
