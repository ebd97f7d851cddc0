"""The reference cross's snap-through in the eighth, the quarter and the whole sheet.

The quarter admits modes that break the eighth's diagonal mirror, the whole sheet every mode.
For each model it prints the unknowns, the peak push and where it acts, the barrier, the work
check, the jumps, whether every state of the curve is stable with the pins holding it, and the
seconds. If the smaller models' path were not the one the sheet takes, a larger model would
find a state of the curve unstable (a negative eigenvalue) or a lower curve. Nothing is
asserted.

Substrate-fe and kg-fe, L = 40 mm, lambda = 1.6, thinning on, the quick level, apex actuation,
40 steps.

Run:  python benchmarks/snap_models.py [eighth] [quarter] [full]     (default all three)
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import Scene
from kiricalc.fe.snap import snap


def main(models):
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6, thinning=True)
    for model in models:
        if model == "full":
            options = dict(effects=Scene.from_design(d).effects - {"symmetry"})
        else:
            options = dict(symmetry_model=model)
        t0 = time.perf_counter()
        r = snap(d, steps=40, **options)
        seconds = time.perf_counter() - t0
        print(f"{model:8s} {r.result.dofs:6d} unknowns: peak {r.peak_force:.9f} N at "
              f"{r.snap_displacement * 1e3:.6f} mm, barrier {r.barrier:.9e} J, work within "
              f"{100 * r.work_error:.3f} %, {len(r.jumps)} jumps, every state stable under the "
              f"pins: {r.controlled_stable} ({seconds:.1f} s)")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:] or ["eighth", "quarter", "full"])
