"""The crease beside the cross's arm, with and without contact, through the substrate's layers.

The reference cross (benchmarks/fe_accuracy.py's design) at lambda = 1.6 on level 1's planar mesh,
with 1, 2 and 4 element layers through the substrate, each without and with the contact
effect. For every run it prints H/L (mid-surface), the strain energy, the overlap check
(kiricalc.fe.overlap: the largest area covered twice in a section, as the side of a square
over t_s; the fold's depth under the arm), Newton iterations and wall time; and it draws the
deformed outline across the arm's long side at x = 13 mm to docs/crease.png.

Run:  python benchmarks/crease.py [RUNS]     RUNS: e.g. "off:2,on:2" (default: all six)
States are cached in benchmarks/.crease_cache/ (delete it after changing the model).
Nothing is asserted.
"""

import json
import os
import sys
import time

import numpy as np

import kiricalc as k
from kiricalc.fe import verify
from kiricalc.fe.scene import DEFAULT_EFFECTS

HERE = os.path.dirname(os.path.abspath(__file__))
CACHE = os.path.join(HERE, ".crease_cache")
DOCS = os.path.join(HERE, "..", "docs")
RUNS = [("off", 1), ("off", 2), ("off", 4), ("on", 1), ("on", 2), ("on", 4)]


def design():
    return k.Design(
        k.preset("substrate-fe"),
        k.preset("kg-fe"),
        L=0.04,
        lam=1.6,
        n=k.cross_area_fraction(),
        thinning=True,
    )


def options(contact, layers):
    effects = DEFAULT_EFFECTS if contact == "on" else DEFAULT_EFFECTS - {"contact"}
    return dict(level=1, substrate_sublayers=layers, effects=effects)


def run(contact, layers):
    name = os.path.join(CACHE, f"{contact}-{layers}")
    if os.path.exists(name + ".json"):
        with open(name + ".json") as f:
            row = json.load(f)
        return row, (None if "failed" in row else np.load(name + ".npy"))
    t0 = time.perf_counter()
    from kiricalc.fe import FESolveError

    try:
        # the path to 1.6 passes 1.4, as every check of the accuracy table does
        r = verify(design(), lams=[1.4, 1.6], **options(contact, layers))
    except FESolveError as err:
        row = dict(
            contact=contact, layers=layers, failed=str(err), seconds=time.perf_counter() - t0
        )
        os.makedirs(CACHE, exist_ok=True)
        with open(name + ".json", "w") as f:
            json.dump(row, f)
        return row, None
    x = r.results[-1]
    from kiricalc.fe.build import build_model
    from kiricalc.fe.overlap import check_edges
    from kiricalc.fe.scene import Scene

    built = build_model(Scene.from_design(design(), lams=(1.4, 1.6), **options(contact, layers)))
    check = check_edges(built.disc, r.states[1.6], built.pattern, built.layers)
    t_s = float(design().substrate.thickness)
    row = dict(
        contact=contact,
        layers=layers,
        dofs=r.dofs,
        hl=x.hl_mid,
        energy=x.energy_full,
        overlap=bool(check.overlap),
        overlap_side=float(np.sqrt(check.overlap_area) / t_s),
        fold_depth=check.fold_depth,
        iterations=sum(s.iterations for s in r.path),
        seconds=time.perf_counter() - t0,
        negative_pivots=x.negative_pivots,
    )
    os.makedirs(CACHE, exist_ok=True)
    with open(name + ".json", "w") as f:
        json.dump(row, f)
    np.save(name + ".npy", r.states[1.6])
    return row, r.states[1.6]


def plot(states):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kiricalc.fe.build import build_model
    from kiricalc.fe.edges import edge_bands
    from kiricalc.fe.overlap import section_outline, substrate_thickness
    from kiricalc.fe.scene import Scene

    fig, axes = plt.subplots(1, len(states), figsize=(3.2 * len(states), 4.0), sharey=True)
    for ax, ((contact, layers), u) in zip(np.atleast_1d(axes), states.items()):
        built = build_model(Scene.from_design(design(), lams=(1.6,), **options(contact, layers)))
        band = edge_bands(built.pattern, substrate_thickness(built.layers))[0]
        # the +x arm's side at x = 13 mm (arc length from the arm's inner corner)
        s = 0.013 - float(band.points[0, 0])
        plane, n_out, n_side = section_outline(built.disc.basis, u, band, built.layers, s, 1)
        p = plane * 1e3
        ax.plot(p[:n_side, 0], p[:n_side, 1], "r-", lw=1.2, label="kirigami's side face")
        ax.plot(
            p[n_side:n_out, 0],
            p[n_side:n_out, 1],
            "b.-",
            ms=2,
            lw=0.8,
            label="bare substrate's surface",
        )
        ax.set_title(
            f"contact {contact}, substrate {layers} layer{'s' if layers > 1 else ''}", fontsize=9
        )
        ax.set_xlim(-0.35, 0.55)
        ax.set_ylim(-0.3, 0.6)
        ax.set_aspect("equal")
        ax.set_xlabel("across the arm's edge [mm]")
    np.atleast_1d(axes)[0].set_ylabel("normal to it [mm]")
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(
        "the top corner of the arm's long side at x = 13 mm, lambda = 1.6 (level 1's planar mesh)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(os.path.join(DOCS, "crease.png"), dpi=110)


def main(argv):
    runs = (
        RUNS
        if len(argv) < 2
        else [(c, int(n)) for c, n in (r.split(":") for r in argv[1].split(","))]
    )
    print(
        "contact  layers  DOFs   H/L      energy [mJ]  overlap (side/t_s)  fold under the arm [mm] "
        " its  time [s]"
    )
    states = {}
    for contact, layers in runs:
        row, u = run(contact, layers)
        if u is None:
            print(f"{contact:7s}  {layers:6d}  {row['failed']} ({row['seconds']:.0f} s)")
            continue
        states[(contact, layers)] = u
        print(
            f"{contact:7s}  {layers:6d}  {row['dofs']:5d}  {row['hl']:.4f}   "
            f"{row['energy'] * 1e3:10.3f}  "
            f"{'yes' if row['overlap'] else 'no ':3s} ({row['overlap_side']:.3f})      "
            f"{row['fold_depth'] * 1e3:10.3f}               {row['iterations']:4d} "
            f"{row['seconds']:8.1f}"
        )
    plot({key: states[key] for key in states if key[1] > 1})


if __name__ == "__main__":
    main(sys.argv)
