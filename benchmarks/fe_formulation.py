"""How the bulk term's integration and the element layers move H/L on uniform tetrahedral meshes.

One single-lambda check (lambda = 1.6) of the paper's reference cross (as in fe_accuracy.py) per
row: the bulk term at every quadrature point ("point") or at each element's mean dilatation
("mean"), at in-plane edge lengths L/12, L/20, L/30 and 1, 2 or 4 element layers per layer.
The uniform series creeps up, as every tetrahedral series does (docs/fe.md, "Where the
discretisation error sits, and why hexahedra"); mean dilatation exists on tetrahedra only.
The model is now the eighth on a mesh symmetric about x = y, while docs/fe.md's table was
measured on a quarter mesh that was not: DOFs halve, and H/L moves by up to 3 % (point, L/12,
one layer: 0.2517 against 0.2525; mean, L/12, two layers: 0.2874 against 0.2796).

Run:  python benchmarks/fe_formulation.py [quick]    ("quick": the L/12 and L/20 rows only)
Prints a markdown table (docs/fe.md quotes it). Nothing is asserted.
"""

import sys
import time

import kiricalc as k
from kiricalc.fe import verify

ROWS = [
    ("point", 1 / 12, 1),
    ("point", 1 / 20, 1),
    ("point", 1 / 30, 1),
    ("point", 1 / 12, 2),
    ("mean", 1 / 12, 2),
    ("mean", 1 / 20, 2),
    ("mean", 1 / 12, 4),
]


def main(quick):
    d = k.Design(
        k.preset("substrate-fe"),
        k.preset("kg-fe"),
        L=0.04,
        lam=1.6,
        n=k.cross_area_fraction(),
        thinning=True,
    )
    print("| bulk term | h/L | element layers | DOFs | H/L at λ = 1.6 | time [s] |")
    print("|---|---|---|---|---|---|")
    for volumetric, h, sub in ROWS:
        if quick and h < 1 / 20:
            continue
        t0 = time.perf_counter()
        # a graded mesh with edge_size = mesh_size: uniform, no refinement along the kirigami's
        # edges
        r = verify(
            d,
            lams=[1.6],
            volumetric=volumetric,
            element="tet",
            mesh_kind="graded",
            mesh_size=h,
            edge_size=h,
            sublayers=sub,
        )
        print(
            f"| {volumetric} | 1/{round(1 / h)} | {sub} | {r.dofs} | {r.results[0].hl_mid:.4f} | "
            f"{time.perf_counter() - t0:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main(len(sys.argv) > 1 and sys.argv[1] == "quick")
