"""Rows per second of `kiricalc batch` on a generated CSV (parsing and writing included).

Run:  python benchmarks/batch_throughput.py [rows]
Two files: plain SI numbers (the fast parsing path) and unit-suffixed cells.
"""

import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def make_csv(path, rows, units):
    rng = np.random.default_rng(1)
    lam = rng.uniform(1.0, 2.0, rows)
    L = rng.uniform(0.02, 0.1, rows)
    n = rng.uniform(0.1, 1.0, rows)
    stack = np.where(rng.random(rows) < 0.5, "trilayer", "bilayer")
    kir = np.where(rng.random(rows) < 0.5, "kg", "kw")
    Lcol = np.char.add(np.char.mod("%.3f", L * 1e3), "mm") if units else np.char.mod("%.6g", L)
    table = np.column_stack([kir, stack, np.char.mod("%.6f", lam), Lcol, np.char.mod("%.4f", n)])
    with open(path, "w") as fh:
        fh.write("kirigami,stack,lam,L,n\n")
        fh.write("\n".join(",".join(r) for r in table))
        fh.write("\n")


def main(rows=1_000_000):
    with tempfile.TemporaryDirectory() as tmp:
        for units in (False, True):
            src = os.path.join(tmp, "in.csv")
            dst = os.path.join(tmp, "out.csv")
            make_csv(src, rows, units)
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "kiricalc", "batch", src, "-o", dst],
                check=True,
                stderr=subprocess.DEVNULL,
            )
            dt = time.perf_counter() - t0
            label = "unit-suffixed L cells" if units else "plain SI cells"
            print(
                f"kiricalc batch, {rows:,} rows, {label:22s}: {dt:6.2f} s -> {rows / dt:10.4g} "
                "rows/s"
            )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
