"""The sheet's weight on the reference cross's two states, over the cross's size.

For each L (trilayer, substrate-fe + kg-fe, thinning on, the quick level, lambda = 1.6) it
prints the weightless H/L, both states with their weight (g downward, carried by the mount of
radius L/24 under the centre: H/L, strain energy, the weight's potential, their sum and the
stability), the sheet's mass, how far each state's H/L moves from the weightless one, and the
seconds it took. The weight's effect grows as rho g L^3 over the stack's bending stiffness:
the figures show by how much. Nothing is asserted.

Run:  python benchmarks/gravity.py [L_mm ...]     (default 40 60 80)
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import Scene, states_of, verify


def main(sizes_mm):
    for L_mm in sizes_mm:
        d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=L_mm * 1e-3, lam=1.6,
                     thinning=True)  # fmt: skip
        t0 = time.perf_counter()
        free = verify(d).results[-1].hl_mid
        t_free = time.perf_counter() - t0
        t0 = time.perf_counter()
        weighed = verify(d, effects=Scene.from_design(d).effects | {"gravity"})
        found = states_of(weighed)
        seconds = time.perf_counter() - t0
        mass = weighed.results[-1].mass
        print(f"\nL = {L_mm} mm, lambda = 1.6: weightless H/L {free:.6f} ({t_free:.1f} s); "
              f"mass {mass * 1e3:.4f} g; with the weight ({seconds:.1f} s, both states): "
              f"{found.note}")  # fmt: skip
        for s in found.states:
            print(f"  {s.name:8s} H/L {s.hl_mid:.6f} ({100 * (s.hl_mid / free - 1):+.2f} %)  "
                  f"strain {s.energy:.6e} J  weight {s.weight_energy:+.4e} J  "
                  f"sum {s.potential:.6e} J  stable {s.stable}")  # fmt: skip
        if len(found.states) == 2:
            a, b = found.states
            print(f"  the {b.name} state lies {a.potential - b.potential:+.4e} J below the "
                  f"{a.name} one")  # fmt: skip


if __name__ == "__main__":
    main([float(x) for x in sys.argv[1:]] or [40, 60, 80])
