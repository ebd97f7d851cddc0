"""Maps of the closed forms' error against the FE over lambda x L: the paper's and the calibrated
law's (held out), for the trilayer and the bilayer, from the shipped campaign.

Each cell of a map is one (lambda, L) of the campaign; its value is the worst relative error of
H/L over the designs there (kirigami kg-fe and kw, two thicknesses, two arm widths). The
calibrated law's error is the held-out one (each design predicted by the law fitted without it,
kiricalc.calibration.cross_validate). Trilayer cells below lambda_c + 0.1 of the FE (where
H/L is a small square root) are blank; the threshold has its own line.

Run:  python benchmarks/calibration_maps.py [OUT.png]   (default docs/calibration.png; needs
matplotlib)
"""

import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def free_exponents(rows):
    """Exponents of L, t_k, n and E_k in a free power-law fit of (κL)²/(s − s_c) over the
    trilayer rows at λ >= λ_c + 0.1 (κL from the FE's H/L through the pyramid law)."""
    import kiricalc as k

    X, y = [], []
    for r in rows:
        if r["stack"] != "trilayer" or r["lam_c"] is None or r["lam"] < r["lam_c"] + 0.1:
            continue
        h = r["hl_mid"]
        x = 8 * h / np.sqrt((1 - 2 * h) * (1 + 2 * h))
        s, s_c = 1 - 1 / r["lam"], 1 - 1 / r["lam_c"]
        E_k = k.preset(r["kirigami"]).E
        X.append([1.0, np.log(r["L"]), np.log(r["t_k"]), np.log(r["n"]), np.log(E_k)])
        y.append(np.log(x * x / (s - s_c)))
    co = np.linalg.lstsq(np.array(X), np.array(y), rcond=None)[0]
    return dict(zip(("L", "t_k", "n", "E_k"), co[1:]))


def main(out):
    from kiricalc import calibration as cal

    doc = cal.calibration()
    data = os.path.join(os.path.dirname(cal.__file__), "data", doc["provenance"]["source"])
    rows = cal.read_rows(data)
    cv = cal.cross_validate(rows, folds=doc["cross_validation"]["folds"])
    lams = sorted({r["lam"] for r in cv["rows"]})
    sizes = sorted({r["L"] for r in cv["rows"]})
    maps = {}
    for stack in ("trilayer", "bilayer"):
        for model in ("paper", "calibrated"):
            grid = np.full((len(sizes), len(lams)), np.nan)
            for r in cv["rows"]:
                if r["stack"] != stack or not r["judged"]:
                    continue
                pred = r["hl_paper"] if model == "paper" else r["hl_calibrated"]
                e = abs(pred / r["hl_fe"] - 1.0)
                i, j = sizes.index(r["L"]), lams.index(r["lam"])
                grid[i, j] = e if np.isnan(grid[i, j]) else max(grid[i, j], e)
            maps[stack, model] = grid
    print(
        f"campaign: {len(rows)} converged rows ({doc['provenance']['source']}); held out in "
        f"{cv['folds']} groups of designs"
    )
    for (stack, model), grid in maps.items():
        print(
            f"  {stack:9s} {model:10s}: worst {np.nanmax(grid):6.1%}, median cell "
            f"{np.nanmedian(grid):6.1%}"
        )
    inside = cv["threshold_in_range"]
    print(
        f"  threshold law, held out: worst |lambda_c - FE| = {cv['threshold_max_abs_error']:.4f}; "
        f"where the FE's or the law's lambda_c <= {inside['lam_max']:g}: worst "
        f"{inside['max_abs_error']:.4f}, rms {inside['rms_error']:.4f}, "
        f"{inside['within_003']} of {inside['geometries']} within 0.03"
    )
    exps = free_exponents(rows)
    print(
        "  free fit of (kappa L)^2/(s - s_c) over the trilayers (FE kappa L from H/L by the "
        "pyramid, "
        "FE s_c): exponents " + ", ".join(f"{k} {v:+.3f}" for k, v in exps.items())
    )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), constrained_layout=True)
    for ax, ((stack, model), grid) in zip(axes.flat, maps.items()):
        im = ax.imshow(
            100 * grid,
            origin="lower",
            aspect="auto",
            cmap="magma_r",
            vmin=0,
            vmax=50,
            extent=(-0.5, len(lams) - 0.5, -0.5, len(sizes) - 0.5),
        )
        for i in range(len(sizes)):
            for j in range(len(lams)):
                if not np.isnan(grid[i, j]):
                    ax.text(
                        j,
                        i,
                        f"{100 * grid[i, j]:.0f}",
                        ha="center",
                        va="center",
                        fontsize=8,
                        color="white" if grid[i, j] > 0.3 else "black",
                    )
        ax.set_xticks(range(len(lams)), [f"{x:g}" for x in lams])
        ax.set_yticks(range(len(sizes)), [f"{1e3 * x:g}" for x in sizes])
        ax.set_xlabel("pre-stretch lambda")
        ax.set_ylabel("L [mm]")
        ax.set_title(f"{stack}: {'paper' if model == 'paper' else 'calibrated (held out)'}")
    fig.colorbar(im, ax=axes, label="worst |H/L error| over the designs [%]")
    fig.savefig(out, dpi=110)
    print(f"figure: {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "docs", "calibration.png"))
