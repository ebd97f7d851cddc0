"""Does the default FE check converge, trusted, across the design space? How long does it take?

The grid the calibration of the closed form needs: λ 1.1-2.0 × L 30-80 mm × kirigami kg-fe / kw
× trilayer / bilayer (substrate-fe, thinned by the stretch, the quick level with its defaults,
contact included): 64 designs, one single-λ check each. For every design it records whether the
check converged, whether its state is trusted (no overlap), the state, H/L, λ_c, the Newton
iterations, the factorisations and the wall time; a failure is recorded with its message and
the last converged λ.

Run:  python benchmarks/fe_robustness.py [WORKERS]    (default 2 processes, one thread each)
Prints a table and a summary; writes benchmarks/fe_robustness.json. Nothing is asserted.
"""

import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from itertools import product

HERE = os.path.dirname(os.path.abspath(__file__))
LAMS = (1.1, 1.4, 1.7, 2.0)
SIZES = (0.03, 0.05, 0.065, 0.08)
KIRIGAMI = ("kg-fe", "kw")
STACKS = ("trilayer", "bilayer")


def grid():
    return [
        dict(lam=lam, L=L, kirigami=kg, stack=stack)
        for stack, kg, L, lam in product(STACKS, KIRIGAMI, SIZES, LAMS)
    ]


def check(point):
    # two designs at a time on two cores: each on one thread
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    os.environ.setdefault("KIRICALC_THREADS", "1")
    import kiricalc as k
    from kiricalc.fe import FESolveError, verify

    d = k.Design(
        k.preset("substrate-fe"),
        k.preset(point["kirigami"]),
        L=point["L"],
        lam=point["lam"],
        n=k.cross_area_fraction(),
        stack=point["stack"],
        thinning=True,
    )
    t0 = time.perf_counter()
    row = dict(point)
    try:
        res = verify(d, lams=[point["lam"]])
        r = res.results[0]
        row.update(
            ok=True,
            trusted=res.trusted,
            state=r.state,
            stable=r.stable,
            hl=r.hl_mid,
            lam_c=res.lam_c,
            branch=res.branch,
            iterations=sum(s.iterations for s in res.path),
            factorizations=res.factorizations,
            # the quick level solves again with two substrate layers where one fails
            substrate_layers=res.mesh.substrate_sublayers,
            # a trilayer whose buckled branch failed: solved again along the imperfection path
            fallback=res.fallback,
        )
    except FESolveError as err:
        row.update(ok=False, error=str(err), lam_converged=err.lam_converged)
    row["seconds"] = time.perf_counter() - t0
    return row


def main(workers):
    points = grid()
    t0 = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(workers) as pool:
        for r in pool.map(check, points):
            rows.append(r)
            print(
                f"{len(rows)}/{len(points)} {r['stack']} {r['kirigami']} L = {1e3 * r['L']:.0f} mm "
                f"λ = {r['lam']}: {'ok' if r['ok'] else 'FAILED'} in {r['seconds']:.1f} s",
                flush=True,
            )
    wall = time.perf_counter() - t0
    json.dump(rows, open(os.path.join(HERE, "fe_robustness.json"), "w"), indent=1)
    print(
        "| stack | kirigami | L [mm] | λ | converged | trusted | state | H/L | λ_c | iterations "
        "| factorisations | substrate layers | time [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["ok"]:
            lam_c = "-" if r["lam_c"] is None else f"{r['lam_c']:.4f}"
            print(
                f"| {r['stack']} | {r['kirigami']} | {1e3 * r['L']:.0f} | {r['lam']} | yes | "
                f"{'yes' if r['trusted'] else 'NO'} | {r['state']} | {r['hl']:.4f} | {lam_c} | "
                f"{r['iterations']} | {r['factorizations']} | {r['substrate_layers']} | "
                f"{r['seconds']:.1f} |"
            )
        else:
            print(
                f"| {r['stack']} | {r['kirigami']} | {1e3 * r['L']:.0f} | {r['lam']} | NO | - | - "
                "| - | - "
                f"| - | - | - | {r['seconds']:.1f} |"
            )
    ok = [r for r in rows if r["ok"]]
    trusted = [r for r in ok if r["trusted"]]
    times = sorted(r["seconds"] for r in ok)
    print(
        f"\n{len(ok)} of {len(rows)} converged, {len(trusted)} trusted; "
        f"time per design: median {times[len(times) // 2]:.1f} s, max {times[-1]:.1f} s; "
        f"{wall:.0f} s wall on {workers} processes; "
        f"{sum(r.get('fallback') == 'imperfection path' for r in ok)} solved again along the "
        "imperfection path, "
        f"{sum(r.get('fallback') == 'two substrate layers' for r in ok)} with two substrate layers"
    )
    for r in rows:
        if not r["ok"]:
            print(
                f"- {r['stack']} {r['kirigami']} L = {1e3 * r['L']:.0f} mm λ = {r['lam']}: "
                f"{r['error']}"
            )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
