"""Median wall time of `kiricalc predict ...` against `python -c "import numpy, typer"`.

Run:  python benchmarks/cli_latency.py [repeats]
Both are started as fresh processes with the same interpreter; the ratio is printed, not asserted.
"""

import shutil
import statistics
import subprocess
import sys
import time

BASELINE = [sys.executable, "-c", "import numpy, typer"]
PREDICT = [
    "predict",
    "--lam",
    "1.4",
    "--L",
    "40mm",
    "--t-s",
    "1.1mm",
    "--c1-s",
    "22.1kPa",
    "--c2-s",
    "1.7kPa",
    "--n",
    "0.5",
]


def median_time(cmd, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def compile_package():
    """Byte-compile kiricalc as `pip install` does: an editable install under
    PYTHONDONTWRITEBYTECODE=1 would otherwise recompile every module on every call."""
    import compileall
    import os

    import kiricalc

    compileall.compile_dir(os.path.dirname(kiricalc.__file__), quiet=1)


def main(repeats=21):
    compile_package()
    exe = shutil.which("kiricalc")
    cli = [exe] + PREDICT if exe else [sys.executable, "-m", "kiricalc"] + PREDICT
    median_time(BASELINE, 3)  # warm the file cache
    median_time(cli, 3)
    base = median_time(BASELINE, repeats)
    pred = median_time(cli, repeats)
    print(f"baseline python -c 'import numpy, typer' : {base * 1e3:7.1f} ms (median of {repeats})")
    print(f"kiricalc predict (unit-suffixed options)  : {pred * 1e3:7.1f} ms")
    print(f"ratio                                     : {pred / base:7.2f}x  (aim <= 1.3x)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 21)
