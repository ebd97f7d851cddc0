"""Designs per second: vectorised Design.predict() against a per-design Python loop.

Run:  python benchmarks/closed_form.py [N]
Prints figures and the ratio; nothing here is asserted (speed is measured, not promised).
"""

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import kiricalc as k  # noqa: E402


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(n_designs=1_000_000, n_loop=20_000):
    rng = np.random.default_rng(0)
    sub, kg = k.preset("substrate"), k.preset("kg")
    half = n_designs // 2
    eps = rng.uniform(0.0, 1.0, n_designs)
    L = rng.uniform(0.02, 0.1, n_designs)
    n = rng.uniform(0.1, 1.0, n_designs)

    def vectorised():
        k.Design(sub, kg, L=L[:half], eps=eps[:half], n=n[:half], stack="trilayer").predict()
        k.Design(sub, kg, L=L[half:], eps=eps[half:], n=n[half:], stack="bilayer").predict()

    def loop():
        for i in range(n_loop):
            k.Design(
                sub,
                kg,
                L=float(L[i]),
                eps=float(eps[i]),
                n=float(n[i]),
                stack="trilayer" if i % 2 else "bilayer",
            ).predict()

    t_vec = best_of(vectorised, 5)
    t_loop = best_of(loop, 1)
    rate_vec = n_designs / t_vec
    rate_loop = n_loop / t_loop
    print(
        f"designs (vectorised)        : {n_designs:,} ({half:,} trilayer + {n_designs - half:,} "
        "bilayer)"
    )
    print(f"vectorised Design.predict   : {t_vec * 1e3:8.1f} ms  -> {rate_vec:12.4g} designs/s")
    print(f"per-design loop ({n_loop:,})  : {t_loop * 1e3:8.1f} ms  -> {rate_loop:12.4g} designs/s")
    print(f"speed-up vectorised / loop  : {rate_vec / rate_loop:8.0f}x")
    print(
        "aim: >= 1e7 designs/s and >= 300x  ->  "
        f"{'met' if rate_vec >= 1e7 and rate_vec / rate_loop >= 300 else 'NOT met'}"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
