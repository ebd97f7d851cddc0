"""The snap-through on the FE design at the sizes and pre-stretches where it is hard: whether the
path converges, what it cost (seconds, factorisations), the limit points and jumps it met, and
its two end states (the aim: both stable, their energies equal to 1e-4, the trilayer being
symmetric).

The designs: substrate-fe and kg-fe, thinning on, the cross, the quick level, apex actuation,
40 steps: 40 mm at lambda 1.6 and 2.0, 60 mm at 1.6 and 1.8, 80 mm at 1.6. It prints a Markdown
table (docs/accuracy.md). Nothing is asserted. ``--no-contact`` solves without the contact.

Run:  python benchmarks/snap_designs.py [--no-contact] [L_mm:lambda ...]
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import FESolveError
from kiricalc.fe.snap import snap

DESIGNS = [(40, 1.6), (40, 2.0), (60, 1.6), (60, 1.8), (80, 1.6)]


def one(L_mm: float, lam: float, contact: bool) -> str:
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=L_mm * 1e-3, lam=lam,
                 thinning=True, n=k.patterns.area_fraction("cross"))  # fmt: skip
    options = {}
    if not contact:
        options["effects"] = frozenset({"prestretch", "thinning", "imperfection", "symmetry"})
    t0 = time.perf_counter()
    try:
        r = snap(d, lam=lam, steps=40, pattern="cross", **options)
    except FESolveError as err:
        return (f"| {L_mm:g} | {lam:g} | fails: {err.reason} | | | | | "
                f"{time.perf_counter() - t0:.0f} |")  # fmt: skip
    pos, neg = r.states
    gap = abs(neg["energy"] - pos["energy"]) / abs(pos["energy"])
    stable = "yes" if pos["stable"] and neg["stable"] else "no"
    events = ", ".join(f"{e['kind']} at {e['displacement'] * 1e3:.2f} mm" for e in r.events)
    return (f"| {L_mm:g} | {lam:g} | converges | {events or 'none'} | {stable} | {gap:.1e} | "
            f"{r.factorizations} | {time.perf_counter() - t0:.0f} |")  # fmt: skip


def main(argv):
    contact = "--no-contact" not in argv
    picked = [a for a in argv if ":" in a]
    designs = [tuple(float(x) for x in a.split(":")) for a in picked] or DESIGNS
    print(f"contact {'on' if contact else 'off'}\n")
    print(
        "| L [mm] | λ | path | events | both ends stable | end energies differ by | "
        "factorisations | seconds |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for L_mm, lam in designs:
        print(one(L_mm, lam, contact), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
