"""Accuracy against time of the FE check on the paper's reference cross.

The paper's reference: the trilayer kg cross at L = 40 mm, lambda = 1.2, 1.4, 1.6, 1.8, 2.0, its
Abaqus material constants (substrate-fe, kg-fe), substrate thinned by the stretch. Level 0 is the
closed form. For every FE level it runs the five-lambda sweep and one single-lambda check at 1.6,
and records DOFs, H/L (mid-surface), the error against a reference, wall time and peak memory.
The reference: level 3 halves level 2's element length along the arm (where the error sits,
docs/fe.md), extrapolated with the order 2 of quadratic elements; plus the through-thickness
correction level 4 − level 2 (level 4 is level 2 with twice the element layers).

Run:  python benchmarks/fe_accuracy.py [LEVELS]   (default 1,2,3,4)
Finished levels are cached in benchmarks/.fe_accuracy_cache.json (delete it after changing the
model); two processes may run different levels at once (each then slows the other).
Writes docs/accuracy.md and docs/accuracy.png; prints the table. Nothing is asserted.
"""

import json
import os
import sys
import time

import numpy as np

import kiricalc as k
from kiricalc.fe import LEVELS, verify

LAMS = [1.2, 1.4, 1.6, 1.8, 2.0]
HERE = os.path.dirname(os.path.abspath(__file__))
DOCS = os.path.join(HERE, "..", "docs")


def reference_design():
    return k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
                    n=k.cross_area_fraction(), thinning=True)


def run_level(level):
    d = reference_design()
    t0 = time.perf_counter()
    sweep = verify(d, level=level, lams=LAMS)
    t_sweep = time.perf_counter() - t0
    t0 = time.perf_counter()
    single = verify(d, level=level, lams=[1.6])
    t_single = time.perf_counter() - t0
    m = LEVELS[level]
    return dict(level=level, h_over_L=m.h, edge_over_L=m.edge, sublayers=m.sublayers, rows=len(m.rows),
                element=sweep.scene.element, dofs=sweep.dofs,
                elements=sweep.elements,
                hl=[r.hl_mid for r in sweep.results], hl_nodes=[r.hl_nodes for r in sweep.results],
                states=[r.state for r in sweep.results], t_sweep=t_sweep, t_single=t_single,
                hl_single=single.results[0].hl_mid, iterations=sum(s.iterations for s in sweep.path),
                memory_mb=max(sweep.peak_memory_mb, single.peak_memory_mb))


#: the order of convergence assumed for the extrapolation along the arm (quadratic elements)
ORDER = 2


def reference(by):
    """Level 3 extrapolated along the arm from level 2, plus the thickness correction level 4 − 2.

    ``by`` maps level -> the row run_level made. Returns the reference per λ and how it was made.
    """
    if not all(lv in by for lv in (2, 3)):
        finest = by[max(by)]
        return np.array(finest["hl"]), [f"level {finest['level']} (levels 2 and 3 not both run)"] * len(LAMS)
    f2, f3 = np.array(by[2]["hl"]), np.array(by[3]["hl"])
    ratio = by[2]["edge_over_L"] / by[3]["edge_over_L"]
    along = (f3 - f2) / (ratio ** ORDER - 1)
    ref, how = f3 + along, [f"level 3 {a:+.4f} (along the arm, order {ORDER})" for a in along]
    if 4 in by:
        corr = np.array(by[4]["hl"]) - f2
        ref = ref + corr
        how = [h + f" {c:+.4f} (through the thickness, level 4 − level 2)" for h, c in zip(how, corr)]
    states = {by[lv]["states"][i] for lv in by for i in range(len(LAMS))} - {"flat"}
    if len(states) > 1:
        how = [h + " (levels on different states: see the table)" for h in how]
    return ref, how


def main(levels):
    d = reference_design()
    closed = d.with_prestretch(lam=np.array(LAMS)).predict().hl
    rows = []
    cache = os.path.join(HERE, ".fe_accuracy_cache.json")
    done = {}
    if os.path.exists(cache):
        done = {r["level"]: r for r in json.load(open(cache))}
    for level in levels:
        if level not in done:
            print(f"running level {level} ...", flush=True)
            done[level] = run_level(level)
            if os.path.exists(cache):  # levels may run in parallel processes: merge
                done = {r["level"]: r for r in json.load(open(cache))} | done
            json.dump(list(done.values()), open(cache, "w"))
        rows.append(done[level])
    by = {r["level"]: r for r in rows}
    ref, how = reference(by)
    lines = ["# FE accuracy against time", "",
             "The paper's reference cross (trilayer, kg kirigami, L = 40 mm, its Abaqus constants",
             "`substrate-fe`/`kg-fe`, substrate thinned by the stretch, n = 0.263), measured by",
             f"`benchmarks/fe_accuracy.py` on this machine (2 cores) on {time.strftime('%Y-%m-%d')},",
             "with other work (tests, a second benchmark) on the other core, so every wall time is",
             "that of a loaded machine. Lengths",
             "are those of the planar mesh before it is cut into quadrilaterals (halved); rows: thin",
             "rows of bare substrate beside the arm (docs/fe.md).",
             "H/L is the substrate mid-surface's max z − min z over L (docs/fe.md). The reference",
             "for the errors is the extrapolation below; level 0 is the closed form (eq50).", "",
             "| level | element | h/L | along the arm | rows | element layers | DOFs | "
             + " | ".join(f"H/L λ={x}" for x in LAMS)
             + " | max rel. error (λ ≥ 1.4) | error at λ=1.6 | sweep time [s] | single λ=1.6 [s] | Newton iterations | peak memory [MB] |",
             "|" + "---|" * (7 + len(LAMS) + 6)]
    err0 = np.abs(closed - ref) / ref
    lines.append("| 0 (closed form) | - | - | - | - | - | - | " + " | ".join(f"{x:.4f}" for x in closed)
                 + f" | {err0[1:].max():.1%} | {err0[2]:.1%} | < 0.001 | < 0.001 | - | - |")
    for r in rows:
        e = np.abs(np.array(r["hl"]) - ref) / ref
        lines.append(f"| {r['level']} | {r['element']} | 1/{round(1 / r['h_over_L'])} | "
                     f"1/{round(1 / r['edge_over_L'])} | {r['rows']} | {r['sublayers']} | {r['dofs']} | "
                     + " | ".join(f"{x:.4f}" for x in r["hl"])
                     + f" | {e[1:].max():.1%} | {e[2]:.1%} | {r['t_sweep']:.1f} | {r['t_single']:.1f} | "
                     f"{r['iterations']} | {r['memory_mb']:.0f} |")
    lines.append("| reference | | | | | | | " + " | ".join(f"{x:.4f}" for x in ref) + " | | | | | | |")
    lines += ["", "Reference per λ: " + "; ".join(f"λ = {x}: {h}" for x, h in zip(LAMS, how)), ""]
    lines += [
              "The error at λ = 1.2 is left out of the maximum: that is the buckling onset, where the",
              "coarse levels are still flat (H/L ≈ 0) and the finer ones have just buckled, so a",
              "relative error there measures the discretised threshold, not the shape (the closed",
              "form has no threshold at all).", ""]
    if all(lv in by for lv in (2, 3, 4)):
        share = (ref - np.array(by[3]["hl"])) / ref
        lines += ["The reference's corrections to level 3 are "
                  + ", ".join(f"{c:+.1%} at λ = {x}" for x, c in zip(LAMS[1:], share[1:]))
                  + " of it. The through-thickness correction is one step (level 4 − level 2),",
                  "not an extrapolation, and docs/fe.md shows that refining the substrate's element",
                  "layers does not yet converge: its increments grow. So the reference itself is",
                  "uncertain by at least that correction, and the errors against it say how far the",
                  "levels are from the finest one, not from a converged answer.", "",
                  "These levels run without the contact effect (the default). docs/fe.md shows why",
                  "their H/L grows with the substrate's element layers: the crease beside the arm",
                  "folds through the kirigami's edge once the substrate has two or more layers (at",
                  "λ = 1.6 `surface_overlap` is True on every level, 1 to 4), so those states are not",
                  "possible deformations and none of these figures is a converged answer. With the",
                  "contact effect H/L does converge through the substrate (docs/fe.md); these levels",
                  "are to be re-measured with it.", ""]
    lines += ["![error against time](accuracy.png)", ""]
    text = "\n".join(lines)
    open(os.path.join(DOCS, "accuracy.md"), "w").write(text)
    print(text)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for key, label, marker in (("t_sweep", "five-λ sweep", "o"), ("t_single", "single λ = 1.6", "s")):
            errs = [np.abs(np.array(r["hl"]) - ref)[2] / ref[2] if key == "t_single"
                    else (np.abs(np.array(r["hl"]) - ref) / ref)[1:].max() for r in rows]
            keep = [(r, e) for r, e in zip(rows, errs) if e > 0]  # the reference level has none
            ax.loglog([r[key] for r, _ in keep], [e for _, e in keep], marker=marker, label=label)
            for r, e in keep:
                ax.annotate(f"L{r['level']}", (r[key], e), fontsize=8)
        ax.axhline(0.03, color="gray", ls=":", label="3 %")
        from matplotlib.ticker import NullFormatter
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title("difference from the reference, which is not converged (docs/accuracy.md)", fontsize=8)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("relative error of H/L")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(os.path.join(DOCS, "accuracy.png"), dpi=120)
    except ImportError:
        print("(matplotlib missing: no plot)")


if __name__ == "__main__":
    main([int(x) for x in (sys.argv[1] if len(sys.argv) > 1 else "1,2,3,4").split(",")])
