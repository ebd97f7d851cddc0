"""The buckling modes of the reference materials' cross over its size and the pre-stretch.

For each L (trilayer, substrate-fe + kg-fe, thinning on, the quick level, the eighth of the
cross) it runs kiricalc.fe.modes at the given pre-stretches and prints every stable state found
(mode, sign, H/L of the substrate mid-surface, energy, how far mode 2 lies from mode 1 and at
which reference point), where each mode beyond the first appears, where each seed landed,
whether the seeds agree, where mode 1 could not be solved, and the seconds it took. Nothing is
asserted.

Run:  python benchmarks/modes.py [L_mm [lam ...]]     (default 80 mm at 1.3 1.75)
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import modes


def main(L_mm, lams):
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=L_mm * 1e-3, lam=max(lams),
                 thinning=True)  # fmt: skip
    t0 = time.perf_counter()
    m = modes(d, lams=lams, progress=lambda s: print(f"  [{time.perf_counter() - t0:6.1f} s] {s}"))
    print(f"L = {L_mm:g} mm, {m.dofs} unknowns, {m.seconds:.1f} s: {m.count} mode(s)")
    print(f"{'lambda':>7} {'mode':>4} {'state':>9} {'H/L':>9} {'energy [J]':>11} {'stable':>6}")
    for p in m.points:
        for s in p.states:
            print(f"{p.lam:7.3f} {s.mode:4d} {s.name:>9} {s.hl_mid:9.5f} {s.energy:11.7f} "
                  f"{str(s.stable):>6}")  # fmt: skip
        for mode, d_m in p.apart.items():
            at = ", ".join(f"{c * 1e3:.1f}" for c in p.differs_at[mode])
            print(f"        mode {mode} lies {d_m * 1e3:.2f} mm from mode 1, most at ({at}) mm")
    for mode, onset in sorted(m.onsets.items()):
        print(f"mode {mode} appears at lambda = {onset.lam:.6f} (a {onset.kind})"
              if onset else f"mode {mode} stands down to lambda_c")  # fmt: skip
    for s in m.seeds:
        print(f"seed {s.index} (eigenvalue {s.eigenvalue:.4g}, amplitude {s.amplitude:.3g} m): "
              f"mode {s.mode} {s.name}, energy {s.energy}; {s.note}")  # fmt: skip
    print(f"seeds agree: {m.agree}")
    for lam, why in m.failed:
        print(f"mode 1 not solved at lambda = {lam:g}: {why}")


if __name__ == "__main__":
    args = [float(a) for a in sys.argv[1:]]
    main(args[0] if args else 80.0, args[1:] or [1.3, 1.75])
