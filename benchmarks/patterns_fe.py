"""The FE of the outline patterns: the lotus, a star and a square, each between two mirror lines.

For each pattern (the paper's substrate and kg sheets, thinning on, a trilayer at the quick
level) it prints, per pre-stretch: the FE's H/L (substrate mid-surface), the closed form's H/L
with the pattern's own n (the paper's pyramid law and the calibrated one), the state and whether
it is a checked minimum; then the threshold, the simulated part, dofs and wall time. The lotus
at lambda = 2 is solved again at the standard level (two element layers through the substrate)
as a mesh check. It writes a VTU file of each last state to OUT (default /tmp/kiricalc-patterns)
and a picture of each buckled shape to docs/patterns-<name>.png.

Run:  python benchmarks/patterns_fe.py [OUT]
Nothing is asserted.
"""

import os
import sys
import time
import warnings

import numpy as np

import kiricalc as k
from kiricalc import patterns
from kiricalc.fe import FESolveError, verify

HERE = os.path.dirname(os.path.abspath(__file__))
DOCS = os.path.join(HERE, "..", "docs")
EXAMPLES = os.path.join(HERE, "..", "examples", "patterns")
LAMS = (1.2, 1.4, 1.6, 1.8, 2.0)


def run(name, pattern, geometry, lams, level="quick"):
    d = k.Design(k.preset("substrate"), k.preset("kg"), L=geometry.L, n=geometry.n,
                 lam=lams[-1], thinning=True)  # fmt: skip
    t0 = time.perf_counter()
    try:
        r = verify(d, level=level, lams=lams, pattern=pattern, geometry=geometry)
    except FESolveError as err:
        reached = ", ".join(f"{x.lam:g}: H/L {x.hl_mid:.4f} {x.state}" for x in err.results)
        print(f"\n{name}, level {level}: {err} (reached {reached or 'none'})")
        return None
    seconds = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        calibrated = np.atleast_1d(
            d.replace(model="calibrated").with_prestretch(lam=np.array(lams)).predict().hl
        )
    print(f"\n{name}: n = {geometry.n:.6f}, L = {geometry.L * 1e3:.2f} mm, {geometry.symmetry}, "
          f"level {r.level}: {r.model} model ({r.copies} copies), {r.dofs} dofs, "
          f"lambda_c = {r.lam_c:.4f}, {seconds:.1f} s")  # fmt: skip
    print("lambda  H/L FE    H/L paper  H/L calibrated  state     stable")
    for x, c in zip(r.results, calibrated):
        print(f"{x.lam:6.2f}  {x.hl_mid:.4f}    {x.hl_closed_form:.4f}     {c:.4f}          "
              f"{x.state:8s}  {x.stable}")  # fmt: skip
    return r


def picture(r, name, title):
    from kiricalc.plots import pyplot, shape_figure

    fig = shape_figure(r.midsurface(), title)
    fig.savefig(os.path.join(DOCS, f"patterns-{name}.png"), dpi=90)
    pyplot().close(fig)


def main(out):
    os.makedirs(out, exist_ok=True)
    lotus = patterns.lotus()
    star = patterns.read_polygon(os.path.join(EXAMPLES, "star.json"))
    square = patterns.read_polygon(os.path.join(EXAMPLES, "square.json"))
    for name, pattern, geometry in (("lotus", "lotus", lotus), ("star", "polygon", star),
                                    ("square", "polygon", square)):  # fmt: skip
        r = run(name, pattern, geometry, LAMS)
        if r is None:
            continue
        r.write_vtu(os.path.join(out, f"{name}.vtu"))
        last = r.results[-1]
        picture(r, name, f"{name} at lambda = {last.lam:g}: H/L = {last.hl_mid:.3f} (FE, quick)")
        if name == "lotus":
            run("lotus, standard level", pattern, geometry, (1.8, 2.0), level="standard")
    print(f"\nwrote {out}/{{lotus,star,square}}.vtu and docs/patterns-{{lotus,star,square}}.png")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/kiricalc-patterns")
