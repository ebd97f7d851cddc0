"""The paper's analyses on its own materials, as data (rendered by ``kiricalc paper``).

- the stiffness ratio D_tri/D_bi and ρ against coverage n and substrate thinning;
- H/L against λ for the cross at L = 40, 60, 80 mm (the analytic curves of Fig. 3C-E);
- the bilayer → trilayer rescaling (Fig. 4's design step) with its feasibility bound.

The cross covers n = 0.263 of its diamond substrate (:func:`kiricalc.cross_area_fraction`);
the paper does not state the n it used, so the tables show both that and n = 1.
"""

from __future__ import annotations

import numpy as np

from .design import Design, rescale_to_trilayer
from .materials import preset
from .patterns import cross_area_fraction

__all__ = ["stiffness_table", "height_sweep", "rescale_examples", "PAPER_LAMBDAS", "PAPER_SIZES"]

PAPER_LAMBDAS = (1.2, 1.4, 1.6, 1.8, 2.0)
PAPER_SIZES = (0.04, 0.06, 0.08)


def stiffness_table(
    kirigami=("kg", "kw"), n=None, lam=(1.0, 1.2, 1.4, 1.6, 1.8, 2.0)
) -> list[dict]:
    """Rows of D_bi, D_tri, D_tri/D_bi and ρ with the substrate thinned to t_s/λ².

    λ = 1 is the unthinned paper formula.

    Examples
    --------
    >>> row = stiffness_table(kirigami=("kg",), n=(1.0,), lam=(1.0,))[0]
    >>> round(row["ratio"], 6), round(row["rho"], 6)
    (8.506629, 2.916613)
    """
    n_values = (cross_area_fraction(), 0.5, 1.0) if n is None else n
    rows = []
    sub = preset("substrate")
    for name in kirigami:
        kir = preset(name)
        for nn in n_values:
            d = Design(sub, kir, L=0.04, lam=np.asarray(lam, dtype=float), n=nn, thinning=True)
            p = d.predict()
            for i, lm in enumerate(lam):
                rows.append(
                    dict(
                        kirigami=name,
                        n=float(nn),
                        lam=float(lm),
                        t_s=float(p.t_s[i]),
                        D_bi=float(p.D_bi[i]),
                        D_tri=float(p.D_tri[i]),
                        ratio=float(p.D_tri[i] / p.D_bi[i]),
                        rho=float(p.rho[i]),
                    )
                )
    return rows


def height_sweep(sizes=PAPER_SIZES, lam=None, kirigami="kg", n=None, thinning=False) -> list[dict]:
    """H/L of the trilayer cross (pyramid law) against λ for each size L.

    Examples
    --------
    >>> rows = height_sweep(sizes=(0.04,), lam=(1.4,), n=1.0)
    >>> round(rows[0]["hl"], 6)
    0.24592
    """
    lam = np.round(np.arange(1.0, 2.0001, 0.1), 10) if lam is None else np.asarray(lam, float)
    nn = cross_area_fraction() if n is None else n
    rows = []
    for L in sizes:
        p = Design(
            preset("substrate"), preset(kirigami), L=L, lam=lam, n=nn, thinning=thinning
        ).predict()
        for i, lm in enumerate(lam):
            rows.append(
                dict(
                    L=float(L),
                    lam=float(lm),
                    n=float(nn),
                    kL=float(p.kL[i]),
                    hl=float(p.hl[i]),
                    H=float(p.H[i]),
                )
            )
    return rows


def rescale_examples(L=0.04, lam_bi=(1.2, 1.4, 1.6), kirigami=("kg", "kw"), n=None) -> list[dict]:
    """Bilayer designs moved to trilayers, both routes, with the same-L bound.

    Examples
    --------
    >>> r = rescale_examples(kirigami=("kg",), lam_bi=(1.6,), n=0.5)[0]
    >>> r["same_L_feasible"], round(r["lam_bound"], 6)
    (False, 1.533458)
    """
    nn = cross_area_fraction() if n is None else n
    rows = []
    for name in kirigami:
        for lb in lam_bi:
            bi = Design(preset("substrate"), preset(name), L=L, lam=lb, n=nn, stack="bilayer")
            r = rescale_to_trilayer(bi)
            rows.append(
                dict(
                    kirigami=name,
                    n=float(nn),
                    L_bi=L,
                    lam_bi=lb,
                    hl=r.hl,
                    rho=r.rho,
                    lam_bound=r.lam_bound,
                    same_L_feasible=r.same_L.feasible,
                    lam_tri=r.same_L.lam,
                    L_tri=r.same_lam.L,
                    L_min=r.L_min,
                    reason=r.same_L.reason,
                    condition=r.condition,
                )
            )
    return rows
