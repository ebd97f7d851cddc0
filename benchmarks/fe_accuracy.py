"""Accuracy against time of the FE check on the paper's reference cross.

The paper's reference: the trilayer kg cross at L = 40 mm, lambda = 1.2, 1.4, 1.6, 1.8, 2.0, its
Abaqus material constants (substrate-fe, kg-fe), substrate thinned by the stretch. Level 0 is the
closed form. Every FE level runs with the default effects (contact included). For every level
it runs the five-lambda sweep, and on the levels meant for checks (1-3) one single-lambda check at
1.6; it records DOFs, H/L (mid-surface), whether a state overlaps, the error against a reference,
wall time and peak memory (each level runs in a process of its own, whose peak resident size
that is). The reference: level 3 halves level 2's element length along the arm
(where the error sits, docs/fe.md), extrapolated with the order 2 of quadratic elements; plus the
through-thickness correction level 4 − 1d (1d: level 1 with level 4's row beside the arm and two
element layers through the substrate; level 4 has four).

Beside the levels it runs "1d", level 1 with two element layers through the substrate.

Run:  python benchmarks/fe_accuracy.py [LEVELS]   (default 1,1d,2,3,4)
      python benchmarks/fe_accuracy.py patterns [LEVELS] [--cached]   (default quick,standard)

The second form runs the cross, the lotus, the star, the square on a square and the L with no
mirror line (the FE design, each at its own L) at the given levels, at λ = 1.6 and 2.0, and
writes their table (level, unknowns, λ_c, H/L, seconds, factorisations, peak memory) between
its markers in docs/accuracy.md, keeping the rest of the file (cached in
benchmarks/.fe_accuracy_patterns.json).
Finished levels are cached in benchmarks/.fe_accuracy_cache.json (delete it after changing the
model); two processes may run different levels at once (each then slows the other).
Writes the cross's part of docs/accuracy.md (up to its picture; the sections after it are
kept) and docs/accuracy.png; prints the table. Nothing is asserted.
"""

import json
import os
import subprocess
import sys
import time

import numpy as np

import kiricalc as k
from kiricalc.fe import LEVELS, verify

LAMS = [1.2, 1.4, 1.6, 1.8, 2.0]
HERE = os.path.dirname(os.path.abspath(__file__))
DOCS = os.path.join(HERE, "..", "docs")


def reference_design():
    return k.Design(
        k.preset("substrate-fe"),
        k.preset("kg-fe"),
        L=0.04,
        lam=1.6,
        n=k.cross_area_fraction(),
        thinning=True,
    )


#: the levels meant for a check get a single-λ run too; 3 and 4 only make the reference
CHECK_LEVELS = (1, 2)
#: configurations beside the levels: label -> (level, scene options). "1d": level 1 with two
#: element layers through the substrate, which resolve the crease at the arm's edge, and level 4's
#: row beside the arm: level 4 − 1d is the through-thickness correction of the reference
VARIANTS = {"1d": (1, {"substrate_sublayers": 2, "rows": (0.29,)})}


def run_level(label):
    """One level's (or variant's) sweep and single check: a row of the table. A sweep that
    fails is recorded with its error; the single check then still runs."""
    from kiricalc.fe import FESolveError, Scene

    level, options = VARIANTS.get(label, (label, {}))
    d = reference_design()
    m = LEVELS[level]
    plan = Scene.from_design(d, level=level, **options).mesh_plan()
    row = dict(
        level=label,
        h_over_L=m.h,
        edge_over_L=m.edge,
        sublayers=plan.sublayers,
        substrate_layers=plan.substrate_sublayers,
        rows=len(m.rows),
        element="hex",
    )
    t0 = time.perf_counter()
    try:
        sweep = verify(d, level=level, lams=LAMS, **options)
        row.update(
            dofs=sweep.dofs,
            elements=sweep.elements,
            effects=sorted(sweep.scene.effects),
            element=sweep.scene.element,
            hl=[r.hl_mid for r in sweep.results],
            hl_nodes=[r.hl_nodes for r in sweep.results],
            overlap=[r.surface_overlap for r in sweep.results],
            states=[r.state for r in sweep.results],
            iterations=sum(s.iterations for s in sweep.path),
            memory_mb=sweep.peak_memory_mb,
            lam_c=sweep.lam_c,
            factorizations=sweep.factorizations,
            # the run's factorisations up to each target: a further step's cost is the difference
            factorizations_at=[r.factorizations for r in sweep.results],
            solver=sweep.solver,
        )
    except FESolveError as err:
        row.update(failed=str(err), lam_converged=err.lam_converged, memory_mb=0.0)
    row["t_sweep"] = time.perf_counter() - t0
    row.update(t_single=None, hl_single=None, overlap_single=None)
    if level in CHECK_LEVELS:
        t0 = time.perf_counter()
        single = verify(d, level=level, lams=[1.6], **options)
        row.update(
            t_single=time.perf_counter() - t0,
            hl_single=single.results[0].hl_mid,
            overlap_single=single.results[0].surface_overlap,
            dofs=single.dofs,
            factorizations_single=single.factorizations,
            memory_mb=max(row["memory_mb"], single.peak_memory_mb),
        )
    return row


#: the order of convergence assumed for the extrapolation along the arm (quadratic elements)
ORDER = 2


def reference(by):
    """Level 3 extrapolated along the arm from level 2, plus the thickness correction level 4 − 1d.

    ``by`` maps level -> a solved row of run_level. Returns the reference per λ and how it was
    made; with level 3 missing (or failed), level 2 stands in for the planar limit.
    """
    if 2 not in by:
        finest = by[max(lv for lv in by if lv in LEVELS)]
        return np.array(finest["hl"]), [f"level {finest['level']} (level 2 not solved)"] * len(LAMS)
    f2 = np.array(by[2]["hl"])
    if 3 in by:
        f3 = np.array(by[3]["hl"])
        ratio = by[2]["edge_over_L"] / by[3]["edge_over_L"]
        along = (f3 - f2) / (ratio**ORDER - 1)
        ref, how = f3 + along, [f"level 3 {a:+.4f} (along the arm, order {ORDER})" for a in along]
    else:
        ref, how = f2.copy(), ["level 2 (level 3's sweep not solved)"] * len(LAMS)
    if all(lv in by for lv in ("1d", 4)):
        corr = np.array(by[4]["hl"]) - np.array(by["1d"]["hl"])
        ref = ref + corr
        how = [h + f" {c:+.4f} (through the substrate, level 4 − 1d)" for h, c in zip(how, corr)]
    states = {by[lv]["states"][i] for lv in by for i in range(len(LAMS))} - {"flat"}
    if len(states) > 1:
        how = [h + " (levels on different states: see the table)" for h in how]
    return ref, how


def _name(label):
    return (
        f"level {label}"
        if label in LEVELS
        else f"{label} (level {VARIANTS[label][0]}, {VARIANTS[label][1]})"
    )


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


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
            # a process of its own: the peak memory reported is the process's peak resident size
            out = subprocess.run(
                [sys.executable, __file__, "--one", str(level)],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            done[level] = json.loads(out.strip().splitlines()[-1])
            if os.path.exists(cache):  # levels may run in parallel processes: merge
                done = {r["level"]: r for r in json.load(open(cache))} | done
            json.dump(list(done.values()), open(cache, "w"))
        rows.append(done[level])
    solved = [r for r in rows if "failed" not in r]
    by = {r["level"]: r for r in solved if r["level"] in LEVELS or r["level"] in VARIANTS}
    ref, how = reference(by)
    ncol = 8 + len(LAMS) + 9
    lines = [
        "# FE accuracy against time",
        "",
        "The paper's reference cross (trilayer, kg kirigami, L = 40 mm, its Abaqus constants",
        "`substrate-fe`/`kg-fe`, substrate thinned by the stretch, n = 0.263), measured by",
        f"`benchmarks/fe_accuracy.py` on this machine (2 cores) on {time.strftime('%Y-%m-%d')}",
        "with the default effects, contact included. Other work (tests, a second benchmark) ran",
        "on the other core, so every wall time is that of a loaded machine. Lengths are those of",
        "the planar mesh before it is cut into quadrilaterals (halved); rows: thin rows of bare",
        'substrate beside the arm; element layers: kirigami / substrate (docs/fe.md, "Mesh',
        "levels\"). H/L is the substrate mid-surface's max z − min z over L (docs/fe.md). The",
        "reference for the errors is the extrapolation below; level 0 is the closed form (eq50).",
        "Levels 3 and 4 make the reference and get no single check; 1d is level 1 with two",
        "element layers through the substrate instead of one.",
        "",
        "| level | element | h/L | along the arm | rows | element layers | DOFs | "
        + " | ".join(f"H/L λ={x}" for x in LAMS)
        + " | overlapping | max rel. error (λ ≥ 1.4) | error at λ=1.6 | sweep time [s] "
        "| single λ=1.6: H/L | single λ=1.6 [s] | Newton iterations | factorisations (sweep / "
        "single) "
        "| λ_c | peak memory [MB] |",
        "|" + "---|" * ncol,
    ]
    err0 = np.abs(closed - ref) / ref
    lines.append(
        "| 0 (closed form) | - | - | - | - | - | - | "
        + " | ".join(f"{x:.4f}" for x in closed)
        + f" | - | {err0[1:].max():.1%} | {err0[2]:.1%} | < 0.001 | {closed[2]:.4f} | < 0.001 | - "
        "| - | none | - |"
    )
    failures = []
    for r in rows:
        e_single = None if r["hl_single"] is None else abs(r["hl_single"] - ref[2]) / ref[2]
        head = (
            f"| {r['level']} | {r['element']} | 1/{round(1 / r['h_over_L'])} | "
            f"1/{round(1 / r['edge_over_L'])} | {r['rows']} | {r['sublayers']} / "
            f"{r['substrate_layers']} | "
            f"{r.get('dofs', '-')} | "
        )
        single = (
            f"{_fmt(r['hl_single'], '.4f')}"
            + ("" if e_single is None else f" ({e_single:.1%})")
            + f" | {_fmt(r['t_single'], '.1f')}"
        )
        if "failed" in r:
            failures.append(
                f"- {r['level']}: the sweep failed after {r['t_sweep']:.0f} s: {r['failed']}"
            )
            lines.append(
                head
                + " | ".join(["failed"] * len(LAMS))
                + f" | - | - | - | {r['t_sweep']:.1f} | "
                + single
                + f" | - | - / {r.get('factorizations_single', '-')} | - | {r['memory_mb']:.0f} |"
            )
            continue
        e = np.abs(np.array(r["hl"]) - ref) / ref
        over = [x for x, o in zip(LAMS, r["overlap"]) if o]
        lines.append(
            head
            + " | ".join(f"{x:.4f}" for x in r["hl"])
            + f" | {', '.join(map(str, over)) if over else 'none'} | {e[1:].max():.1%} | "
            f"{e[2]:.1%} | "
            f"{r['t_sweep']:.1f} | " + single + f" | {r['iterations']} | "
            f"{r.get('factorizations', '-')} / {r.get('factorizations_single', '-')} | "
            f"{_fmt(r.get('lam_c'), '.4f')} | {r['memory_mb']:.0f} |"
        )
    lines.append(
        "| reference | | | | | | | "
        + " | ".join(f"{x:.4f}" for x in ref)
        + " |" * (ncol - 7 - len(LAMS) + 1)
    )
    lines += [
        "",
        "λ_c: the buckling threshold of each level's sweep (its flat branch, docs/fe.md \"The",
        'path"); below it the sheet is flat. Factorisations count every sparse factorisation of',
        "the run, failed Newton attempts included.",
    ]
    lines += [""] + failures + ([""] if failures else [])
    lines += ["Reference per λ: " + "; ".join(f"λ = {x}: {h}" for x, h in zip(LAMS, how)), ""]
    lines += [
        "The error at λ = 1.2 is left out of the maximum: that is the buckling onset, where the",
        "coarse levels are still flat (H/L ≈ 0) and the finer ones have just buckled, so a",
        "relative error there measures the discretised threshold, not the shape (the closed",
        "form has no threshold at all). The single check at λ = 1.6 runs its own path (the flat",
        "branch to λ_c, then its own steps to 1.6), so its H/L differs from the sweep's in the",
        "last digits.",
        "",
    ]
    if all(lv in by for lv in ("1d", 4)):
        corr = (np.array(by[4]["hl"]) - np.array(by["1d"]["hl"])) / ref
        lines += [
            "The through-thickness correction (level 4 − 1d) is "
            + ", ".join(f"{c:+.1%} at λ = {x}" for x, c in zip(LAMS[1:], corr[1:]))
            + " of the reference. It is one step, not an extrapolation: where it is large the",
            "reference is uncertain by about as much, and near the onset it is largest, because",
            "thinner element layers let the sheet buckle a little earlier. docs/fe.md says how to",
            "read the table.",
            "",
        ]
    aims = []
    for r in rows:
        if r["hl_single"] is not None:
            e_single = abs(r["hl_single"] - ref[2]) / ref[2]
            ok = e_single <= 0.03 and r["t_single"] <= 5
            aims.append(
                f"- single λ, {_name(r['level'])}: {e_single:.1%} from the reference in "
                f"{r['t_single']:.1f} s: {'meets' if ok else 'misses'} the aim (3 % in ≤ 5 s)"
            )
        if "failed" in r:
            aims.append(f"- five-λ sweep, {_name(r['level'])}: failed (above)")
        elif r["hl_single"] is not None:
            e = np.abs(np.array(r["hl"]) - ref) / ref
            ok = e[2:].max() <= 0.03 and e[1] <= 0.06 and r["t_sweep"] <= 20
            aims.append(
                f"- five-λ sweep, {_name(r['level'])}: {e[1]:.1%} at λ = 1.4, worst "
                f"{e[2:].max():.1%} at λ ≥ 1.6, in {r['t_sweep']:.1f} s: "
                f"{'meets' if ok else 'misses'} the aim (6 % at 1.4, 3 % above, in ≤ 20 s)"
            )
            at = r.get("factorizations_at")
            if at and all(f is not None for f in at):
                # from the first buckled target on (the one before is the flat branch's)
                per = [b - a for a, b in zip(at[1:], at[2:])]
                aims.append(
                    f"- factorisations per further sweep step, {_name(r['level'])} (λ 1.4 → 1.6"
                    f" → 1.8 → 2.0, stability checks included): {' / '.join(map(str, per))}: "
                    f"{'meets' if max(per) <= 6 else 'misses'} the aim (at most 6)"
                )
    if aims:
        lines += ["Against the aims (wall times of the loaded machine):", ""] + aims + [""]
    picture = "![error against time](accuracy.png)"
    lines += [picture, ""]
    text = "\n".join(lines)
    path = os.path.join(DOCS, "accuracy.md")
    if os.path.exists(path):
        # the sections after the cross's table (timings, the lotus, the per-pattern table, the
        # snaps) are kept as they are
        old = open(path).read()
        if picture in old:
            text = text.rstrip("\n") + old.split(picture, 1)[1]
    open(path, "w").write(text)
    print(text)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 4))
        for key, label, marker in (
            ("t_sweep", "five-λ sweep (worst λ ≥ 1.4)", "o"),
            ("t_single", "single λ = 1.6", "s"),
        ):
            pts = []
            for r in rows:
                if r[key] is None or (key == "t_sweep" and "failed" in r):
                    continue
                if key == "t_single":
                    err = abs(r["hl_single"] - ref[2]) / ref[2]
                else:
                    err = (np.abs(np.array(r["hl"]) - ref) / ref)[1:].max()
                if err > 0:
                    pts.append((r[key], err, r["level"]))
            if pts:
                ax.loglog(
                    [p[0] for p in pts], [p[1] for p in pts], marker=marker, ls="", label=label
                )
                for t, err, lv in pts:
                    ax.annotate(f"L{lv}", (t, err), fontsize=8)
        ax.axhline(0.03, color="gray", ls=":", label="3 %")
        ax.axvline(5, color="tab:orange", ls=":", lw=0.8, label="5 s, 20 s")
        ax.axvline(20, color="tab:blue", ls=":", lw=0.8)
        from matplotlib.ticker import NullFormatter

        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title("difference from the reference (docs/accuracy.md)", fontsize=8)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("relative error of H/L")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(os.path.join(DOCS, "accuracy.png"), dpi=120)
    except ImportError:
        print("(matplotlib missing: no plot)")


#: the per-pattern table: name -> (pattern, polygon file or None); each at its own L
PATTERN_RUNS = {
    "cross": ("cross", None),
    "lotus": ("lotus", None),
    "star": ("polygon", "star.json"),
    "square": ("polygon", "square.json"),
    "L (no mirror line)": ("polygon", "ell.json"),
}
#: the two pre-stretches of the per-pattern table
PATTERN_LAMS = (1.6, 2.0)
PATTERN_CACHE = os.path.join(HERE, ".fe_accuracy_patterns.json")
PATTERN_BEGIN = "<!-- per-pattern table: python benchmarks/fe_accuracy.py patterns -->"
PATTERN_END = "<!-- end of the per-pattern table -->"


def run_pattern(name, level):
    """One pattern at one level (the FE design, thinning on, its own L): a row of the
    per-pattern table, or the error where the solve fails."""
    from kiricalc import patterns
    from kiricalc.fe import FESolveError

    pattern, file = PATTERN_RUNS[name]
    geometry = (
        patterns.read_polygon(os.path.join(HERE, "..", "examples", "patterns", file))
        if file
        else (patterns.pattern(pattern) if pattern != "cross" else None)
    )
    L = 0.04 if geometry is None else geometry.L
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=L, lam=PATTERN_LAMS[-1],
                 thinning=True, **({} if geometry is None else {"n": geometry.n}))  # fmt: skip
    options = {} if geometry is None else {"pattern": pattern, "geometry": geometry}
    t0 = time.perf_counter()
    row = dict(pattern=name, level=level)
    try:
        r = verify(d, level=level, lams=list(PATTERN_LAMS), **options)
        row.update(dofs=r.dofs, lam_c=r.lam_c, hl=[x.hl_mid for x in r.results],
                   factorizations=r.factorizations, memory_mb=r.peak_memory_mb,
                   model=r.model, substrate_layers=r.mesh.substrate_sublayers)  # fmt: skip
    except FESolveError as err:
        row.update(failed=str(err))
    row["seconds"] = time.perf_counter() - t0
    return row


def patterns_table(levels, run=True):
    """The per-pattern table (each run in a process of its own, for its peak memory), written
    between its markers in docs/accuracy.md (the rest of the file is kept); ``run`` False
    writes the cached runs only."""
    cache = json.load(open(PATTERN_CACHE)) if os.path.exists(PATTERN_CACHE) else {}
    for name in PATTERN_RUNS:
        for level in levels:
            key = f"{name}|{level}"
            if key in cache or not run:
                continue
            print(f"running {name} at {level} ...", flush=True)
            out = subprocess.run([sys.executable, __file__, "--pattern", name, level],
                                 capture_output=True, text=True, check=True)  # fmt: skip
            cache[key] = json.loads(out.stdout.strip().splitlines()[-1])
            json.dump(cache, open(PATTERN_CACHE, "w"), indent=1)
    lam_a, lam_b = PATTERN_LAMS
    lines = [
        PATTERN_BEGIN,
        "",
        f"| pattern | level | model | unknowns | substrate layers | λ_c | H/L at {lam_a} | "
        f"H/L at {lam_b} | seconds | factorisations | peak memory [MB] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in PATTERN_RUNS:
        for level in levels:
            r = cache.get(f"{name}|{level}")
            if r is None:
                continue
            if "failed" in r:
                lines.append(f"| {name} | {level} | failed: {r['failed'][:120]} |||||||||")
                continue
            hl = ["-" if h is None else f"{h:.5f}" for h in r["hl"]]
            lam_c = "-" if r["lam_c"] is None else f"{r['lam_c']:.5f}"
            lines.append(
                f"| {name} | {level} | {r['model']} | {r['dofs']} | {r['substrate_layers']} | "
                f"{lam_c} | {hl[0]} | {hl[1]} | {r['seconds']:.0f} | {r['factorizations']} | "
                f"{r['memory_mb']:.0f} |"
            )
    lines += ["", PATTERN_END]
    table = "\n".join(lines)
    path = os.path.join(DOCS, "accuracy.md")
    text = open(path).read()
    if PATTERN_BEGIN in text and PATTERN_END in text:
        head, rest = text.split(PATTERN_BEGIN, 1)
        text = head + table + rest.split(PATTERN_END, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + table + "\n"
    open(path, "w").write(text)
    print(table)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--pattern"]:
        print(json.dumps(run_pattern(sys.argv[2], sys.argv[3])))
        sys.exit()
    if sys.argv[1:2] == ["patterns"]:
        args = [a for a in sys.argv[2:] if a != "--cached"]
        patterns_table((args[0] if args else "quick,standard").split(","),
                       run="--cached" not in sys.argv)  # fmt: skip
        sys.exit()
    if sys.argv[1:2] == ["--one"]:
        label = sys.argv[2]
        print(json.dumps(run_level(label if label in VARIANTS else int(label))))
        sys.exit()
    wanted = (sys.argv[1] if len(sys.argv) > 1 else "1,1d,2,3,4").split(",")
    main([x if x in VARIANTS else int(x) for x in wanted])
