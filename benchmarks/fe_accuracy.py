"""Accuracy against time of the FE check on the paper's reference cross.

The paper's reference: the trilayer kg cross at L = 40 mm, lambda = 1.2, 1.4, 1.6, 1.8, 2.0, its
Abaqus material constants (substrate-fe, kg-fe), substrate thinned by the stretch. Level 0 is the
closed form. For every FE level it runs the five-lambda sweep and one single-lambda check at 1.6,
and records DOFs, H/L (mid-surface), the error against a reference, wall time and peak memory.
The reference: levels 1-3 halve the element size along the kirigami's edges (where the error
sits, docs/fe.md), extrapolated by Richardson with the observed order where the three converge
monotonically; plus the through-thickness correction level 4 − level 2 (level 4 is level 2 with
twice the element layers).

Run:  python benchmarks/fe_accuracy.py [LEVELS]   (default 1,2,3; e.g. 1,2,3,4)
Finished levels are cached in benchmarks/.fe_accuracy_cache.json (delete it after changing the
model); two processes may run different levels at once.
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
    h_rel, edge_rel, sub = LEVELS[level]
    return dict(level=level, h_over_L=h_rel, edge_over_L=edge_rel, sublayers=sub, dofs=sweep.dofs,
                elements=sweep.elements,
                hl=[r.hl_mid for r in sweep.results], hl_nodes=[r.hl_nodes for r in sweep.results],
                states=[r.state for r in sweep.results], t_sweep=t_sweep, t_single=t_single,
                hl_single=single.results[0].hl_mid, iterations=sum(s.iterations for s in sweep.path),
                memory_mb=max(sweep.peak_memory_mb, single.peak_memory_mb))


def _observed_order(h, f):
    """p with (f1 − f2)/(f2 − f3) = (h1^p − h2^p)/(h2^p − h3^p), by bisection; None if none in [0.5, 6]."""
    ratio = (f[0] - f[1]) / (f[1] - f[2])
    g = lambda p: (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio  # noqa: E731
    lo, hi = 0.5, 6.0
    if g(lo) * g(hi) > 0:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def richardson(rows):
    """Per-lambda extrapolation to edge size -> 0 of levels 1-3 (same bulk size and element layers)."""
    if len(rows) < 3:
        return np.array(rows[-1]["hl"]), ["finest edge level"] * len(LAMS)
    a, b, c = rows[-3:]
    h = [a["edge_over_L"], b["edge_over_L"], c["edge_over_L"]]
    out, how = [], []
    for i in range(len(LAMS)):
        f = [a["hl"][i], b["hl"][i], c["hl"][i]]
        d1, d2 = f[1] - f[0], f[2] - f[1]
        p = _observed_order(h, f) if d1 != 0 and d2 != 0 and np.sign(d1) == np.sign(d2) else None
        if p is None:
            out.append(f[2])
            how.append("finest edge level (not in the asymptotic range)")
            continue
        # f = f0 + C h^p through the two finest levels
        out.append(f[2] + d2 / ((h[1] / h[2]) ** p - 1))
        how.append(f"Richardson, observed order p = {p:.2f}")
    return np.array(out), how


def reference(by):
    """The extrapolation along the edges plus the through-thickness correction level 4 − level 2.

    ``by`` maps level -> the row run_level made.
    """
    ref, how = richardson([by[lv] for lv in (1, 2, 3) if lv in by])
    if 4 in by and 2 in by:
        corr = np.array(by[4]["hl"]) - np.array(by[2]["hl"])
        for i, c in enumerate(corr):
            # where levels 1-3 do not converge monotonically, one of them sits on another state
            # (past λ ≈ 1.8 the path has folds), so level 4 − level 2 may compare two states
            if how[i].startswith("Richardson"):
                ref[i] += c
                how[i] += f", {c:+.4f} through the thickness (level 4 − level 2)"
            else:
                how[i] += f"; level 4 − level 2 = {c:+.4f} left out (not the same state for sure)"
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
             "levels run two at a time, so every wall time is with the other core busy.",
             "H/L is the substrate mid-surface's max z − min z over L (docs/fe.md). The reference",
             "for the errors is the extrapolation below; level 0 is the closed form (eq50).", "",
             "| level | h/L | edge h/L | element layers | DOFs | " + " | ".join(f"H/L λ={x}" for x in LAMS)
             + " | max rel. error (λ ≥ 1.4) | error at λ=1.6 | sweep time [s] | single λ=1.6 [s] | Newton iterations | peak memory [MB] |",
             "|" + "---|" * (5 + len(LAMS) + 6)]
    err0 = np.abs(closed - ref) / ref
    lines.append("| 0 (closed form) | - | - | - | - | " + " | ".join(f"{x:.4f}" for x in closed)
                 + f" | {err0[1:].max():.1%} | {err0[2]:.1%} | < 0.001 | < 0.001 | - | - |")
    for r in rows:
        e = np.abs(np.array(r["hl"]) - ref) / ref
        lines.append(f"| {r['level']} | 1/{round(1 / r['h_over_L'])} | 1/{round(1 / r['edge_over_L'])} | "
                     f"{r['sublayers']} | {r['dofs']} | "
                     + " | ".join(f"{x:.4f}" for x in r["hl"])
                     + f" | {e[1:].max():.1%} | {e[2]:.1%} | {r['t_sweep']:.1f} | {r['t_single']:.1f} | "
                     f"{r['iterations']} | {r['memory_mb']:.0f} |")
    lines.append("| reference | | | | | " + " | ".join(f"{x:.4f}" for x in ref) + " | | | | | | |")
    lines += ["", "Reference per λ: " + "; ".join(f"λ = {x}: {h}" for x, h in zip(LAMS, how)), ""]
    for i, lam in enumerate(LAMS):
        # where the reference fell back to the finest level, its errors are measured against a
        # mesh that is itself not converged: say why at that λ
        if i == 0 or not how[i].startswith("finest") or not all(lv in by for lv in (1, 2, 3)):
            continue
        f = [by[lv]["hl"][i] for lv in (1, 2, 3)]
        if f[0] <= f[1] <= f[2] or f[0] >= f[1] >= f[2]:
            why = ["the increments do not fit one order of convergence: not in the asymptotic",
                   "range yet, so its errors are measured against a mesh that is not converged."]
        else:
            why = ["one of them sits on another nearby state (past λ ≈ 1.8 the path of the cross",
                   "has folds, docs/fe.md); compare a spot check there on the same state."]
        lines += [f"At λ = {lam} the reference is level 3 (levels 1 / 2 / 3: "
                  f"{f[0]:.4f} / {f[1]:.4f} / {f[2]:.4f}):"] + why + [""]
    lines += [
              "The error at λ = 1.2 is left out of the maximum: there the laminate is still flat",
              "(H/L ≈ 0: below the buckling threshold, which the closed form does not have).", "",
              "![error against time](accuracy.png)", ""]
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
        ax.set_title("error against the reference (docs/accuracy.md)", fontsize=8)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("relative error of H/L")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(os.path.join(DOCS, "accuracy.png"), dpi=120)
    except ImportError:
        print("(matplotlib missing: no plot)")


if __name__ == "__main__":
    main([int(x) for x in (sys.argv[1] if len(sys.argv) > 1 else "1,2,3").split(",")])
