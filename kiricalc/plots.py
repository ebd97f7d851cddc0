"""Figures of the closed form's tables (matplotlib, optional: ``pip install 'kiricalc[plot]'``).

Each function returns its matplotlib figure; the caller saves and closes it.
"""

from __future__ import annotations

__all__ = [
    "pyplot",
    "sweep_figure",
    "paper_figures",
    "shape_figure",
    "landscape_figure",
    "snap_figure",
]


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend.

    Raises
    ------
    ImportError
        when matplotlib is not installed.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def sweep_figure(rows: list[dict], title: str):
    """H/L against λ, a line per (L, n) of ``rows`` (``kiricalc sweep``'s: L [m], n, lam, hl).

    Examples
    --------
    >>> rows = [dict(L=0.04, n=1.0, lam=1.2, hl=0.1), dict(L=0.04, n=1.0, lam=1.4, hl=0.2)]
    >>> fig = sweep_figure(rows, "a sweep")
    >>> len(fig.axes[0].lines)
    1
    >>> pyplot().close(fig)
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["L"], r["n"]), []).append(r)
    for (size, cover), rs in groups.items():
        ax.plot(
            [r["lam"] for r in rs],
            [r["hl"] for r in rs],
            marker="o",
            ms=3,
            label=f"L = {size * 1e3:g} mm, n = {cover:.3g}",
        )
    ax.set_xlabel("pre-stretch λ")
    ax.set_ylabel("H/L")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def paper_figures(
    stiffness_rows: list[dict], heights: list[dict], heights_full: list[dict]
) -> dict:
    """The figures of ``kiricalc paper``: file name -> figure.

    ``height_vs_lambda.png``: H/L of the trilayer kg cross against λ at the cross's coverage
    and at full cover (rows of :func:`kiricalc.paper.height_sweep`);
    ``stiffness_ratio.png``: D_tri/D_bi against λ (rows of
    :func:`kiricalc.paper.stiffness_table`).
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, data, label in (
        (axes[0], heights, f"n = {heights[0]['n']:.3f} (cross)"),
        (axes[1], heights_full, "n = 1"),
    ):
        for size in sorted({r["L"] for r in data}):
            rs = [r for r in data if r["L"] == size]
            ax.plot(
                [r["lam"] for r in rs],
                [r["hl"] for r in rs],
                marker="o",
                ms=3,
                label=f"L = {size * 1e3:g} mm",
            )
        ax.set_xlabel("pre-stretch λ")
        ax.set_title(f"trilayer kg cross, {label}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("H/L (pyramid law)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    ratio, ax = plt.subplots(figsize=(5, 3.6))
    for name in sorted({r["kirigami"] for r in stiffness_rows}):
        for nn in sorted({r["n"] for r in stiffness_rows}):
            rs = [r for r in stiffness_rows if r["kirigami"] == name and r["n"] == nn]
            ax.plot(
                [r["lam"] for r in rs],
                [r["ratio"] for r in rs],
                marker="o",
                ms=3,
                label=f"{name}, n = {nn:.3g}",
            )
    ax.set_xlabel("λ (substrate thinned to t_s/λ²)")
    ax.set_ylabel("D_tri / D_bi")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ratio.tight_layout()
    return {"height_vs_lambda.png": fig, "stiffness_ratio.png": ratio}


def shape_figure(points, title: str):
    """A buckled shape: the mid-surface's height over the plane, and its profile z(r).

    ``points`` are (3, N) deformed mid-surface nodes [m] of the whole structure
    (:meth:`kiricalc.fe.FEResult.midsurface`); heights are shown from the lowest node.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 2 * np.pi, 50)
    >>> fig = shape_figure(np.vstack([np.cos(t), np.sin(t), t]) * 0.01, "a helix")
    >>> len(fig.axes)
    3
    >>> pyplot().close(fig)
    """
    import numpy as np

    plt = pyplot()
    x, y, z = (np.asarray(c) * 1e3 for c in points)
    z = z - z.min()
    fig, (top, side) = plt.subplots(1, 2, figsize=(9, 4), gridspec_kw=dict(width_ratios=(1.2, 1)))
    order = np.argsort(z)
    dots = top.scatter(x[order], y[order], c=z[order], s=4, cmap="viridis", linewidths=0)
    top.set_aspect("equal")
    top.set_xlabel("x [mm]")
    top.set_ylabel("y [mm]")
    fig.colorbar(dots, ax=top, label="height [mm]")
    side.scatter(np.hypot(x, y), z, s=2, c="k", linewidths=0)
    side.set_xlabel("distance from the centre [mm]")
    side.set_ylabel("height [mm]")
    side.set_aspect("equal")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def landscape_figure(land: dict, title: str):
    """The energy landscape (:meth:`kiricalc.fe.landscape.LandscapeResult.as_dict`): the flat and
    the buckled states' energies [mJ] against λ, the threshold marked.

    Examples
    --------
    >>> land = dict(lam=[1.2, 1.4], flat_energy=[1e-3, 2e-3], buckled_energy=[None, 1.9e-3],
    ...             lam_c=1.3)
    >>> fig = landscape_figure(land, "a landscape")
    >>> len(fig.axes[0].lines)
    3
    >>> pyplot().close(fig)
    """
    import numpy as np

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    lam = np.asarray(land["lam"], dtype=float)

    def mj(values):
        return np.array([np.nan if v is None else 1e3 * v for v in values])

    ax.plot(lam, mj(land["flat_energy"]), "o--", label="flat (a saddle past the threshold)")
    ax.plot(lam, mj(land["buckled_energy"]), "s-", label="buckled (either state)")
    if land.get("lam_c") is not None:
        ax.axvline(land["lam_c"], color="0.5", lw=0.8, label=f"threshold {land['lam_c']:.4f}")
    ax.set_xlabel("pre-stretch lambda")
    ax.set_ylabel("strain energy [mJ]")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    return fig


def snap_figure(snap: dict, title: str):
    """The snap-through curve (:meth:`kiricalc.fe.snap.SnapResult.as_dict`): force [mN] and
    strain energy [mJ] against the actuated point's displacement [mm].

    Examples
    --------
    >>> curve = dict(displacement=[1e-3, 0.0, -1e-3], force=[0.0, -1e-3, 0.0],
    ...              energy=[1e-3, 2e-3, 1e-3])
    >>> fig = snap_figure(dict(curve=curve), "a snap")
    >>> len(fig.axes)
    2
    >>> pyplot().close(fig)
    """
    import numpy as np

    plt = pyplot()
    c = snap["curve"]
    d = 1e3 * np.asarray(c["displacement"])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(5.5, 6), sharex=True)
    top.plot(d, 1e3 * np.asarray(c["force"]), "o-", ms=3)
    top.axhline(0.0, color="0.5", lw=0.8)
    top.set_ylabel("actuator force [mN] (up +)")
    bottom.plot(d, 1e3 * np.asarray(c["energy"]), "s-", ms=3)
    bottom.set_ylabel("strain energy [mJ]")
    bottom.set_xlabel("displacement of the actuated point [mm]")
    top.invert_xaxis()
    top.set_title(title)
    fig.tight_layout()
    return fig
