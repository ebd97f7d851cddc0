"""A campaign of 100 designs: its wall time on 1 and on 2 workers, and a repeat from the cache.

The designs: trilayer crosses, substrate-fe with kg-fe or kw, L = 30, 40, 50, 65, 80 mm, λ = 1.10,
1.15, ..., 1.55 (2 × 5 × 10), on the quick level with the default effects: ten λ sweeps, each
solved along one continuation path (kiricalc.campaign.solve_path). (Up to λ = 2.0 the
grid would hold the few designs whose check fails after minutes near λ = 1.7-1.8,
benchmarks/fe_robustness.py: they would time the failures, not the campaign.) Each run starts from
an
empty cache (a temporary directory); the third run repeats the second's campaign, so every
point is a lookup.

Run:  python benchmarks/campaign_speedup.py
Prints the figures; nothing is asserted.
"""

import os
import sys
import tempfile
import time

from kiricalc.campaign import load_campaign, run_campaign

GRID = """
[grid]
lam = [1.1, 1.15, 1.2, 1.25, 1.3, 1.35, 1.4, 1.45, 1.5, 1.55]
L = ["30mm", "40mm", "50mm", "65mm", "80mm"]
kirigami = ["kg-fe", "kw"]
"""


def timed(campaign, cache, workers):
    t0 = time.perf_counter()
    rows, solved = run_campaign(campaign, cache_dir=cache, workers=workers)
    return time.perf_counter() - t0, rows, solved


def main():
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "grid.toml")
        with open(path, "w") as f:
            f.write(GRID)
        c = load_campaign(path)
        print(f"{len(c.points)} designs", flush=True)
        t1, rows1, _ = timed(c, os.path.join(tmp, "one"), 1)
        failed = sum(1 for r in rows1 if r["error"])
        # the points of one λ sweep share a path, and each row carries the path's time
        paths = {(r["kirigami"], r["L"]): r["seconds"] for r in rows1}
        solve = sum(paths.values())
        print(
            f"1 worker:  {t1:7.1f} s wall ({len(paths)} continuation paths, {solve:.1f} s in them, "
            f"{failed} failed)",
            flush=True,
        )
        t2, rows2, _ = timed(c, os.path.join(tmp, "two"), 2)
        print(f"2 workers: {t2:7.1f} s wall, speed-up {t1 / t2:.2f}x over 1 worker", flush=True)
        t3, _, solved = timed(c, os.path.join(tmp, "two"), 2)
        print(f"repeat from the cache: {t3:.2f} s wall, {solved} solved")
        worst = max(rows1, key=lambda r: r["seconds"])
        print(
            f"slowest path: {worst['kirigami']} L = {worst['L']} (lambda 1.10-1.55): "
            f"{worst['seconds']:.1f} s"
        )
        same = all(a["hl_mid"] == b["hl_mid"] for a, b in zip(rows1, rows2))
        print(f"H/L identical between the two runs: {same}")
        for r in rows1:
            if r["error"]:
                print(f"failed: {r['kirigami']} L = {r['L']} lambda = {r['lam']}: {r['error']}")


if __name__ == "__main__":
    sys.exit(main())
