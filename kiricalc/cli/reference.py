"""The reference commands: derive, materials, paper."""

from typing import Annotated, Optional

import typer

from ..output import dumps, table
from ._app import Fail, command
from .options import JsonOpt, MaterialsOpt, emit, material_table, write_output


@command
def derive(
    name: Annotated[Optional[str], typer.Argument(help="Formula name; omit to list them.")] = None,
    json: JsonOpt = False,
):
    """The symbolic derivation (sympy) and LaTeX of a formula of the model."""
    from .. import symbolic

    if name is None:
        items = [(n_, symbolic.derive(n_).label) for n_ in symbolic.NAMES]
        return emit(
            json,
            dict(command="derive", names=[dict(name=a, label=b) for a, b in items]),
            table(["name", "paper label"], [list(x) for x in items]),
        )
    dv = symbolic.derive(name)
    payload = dict(
        command="derive",
        name=dv.name,
        label=dv.label,
        latex=dv.latex,
        steps=[dict(text=t, latex=x) for t, x in dv.steps_latex()],
    )
    lines = [f"{dv.name} ({dv.label})"] + [f"  {t}:\n    {x}" for t, x in dv.steps_latex()]
    lines.append(f"result:\n    {dv.latex}")
    emit(json, payload, "\n".join(lines))


@command
def materials(materials: MaterialsOpt = None, json: JsonOpt = False):
    """The material presets (the paper's table) with their constants, and those of --materials."""
    from ..materials import mr_modulus

    table_ = material_table(materials)
    for m in table_.values():
        m["E"] = mr_modulus(m["C1"], m["C2"])
        m.setdefault("density", None)
        span = m.get("stretch_range")
        m["stretch_range"] = None if span is None else list(span)
    rows = [
        [
            name,
            m["role"],
            m["C1"],
            m["C2"],
            m["thickness"],
            m["E"],
            "-" if m["density"] is None else m["density"],
            "-" if m["stretch_range"] is None else "%g - %g" % tuple(m["stretch_range"]),
            m["description"],
        ]
        for name, m in table_.items()
    ]
    emit(
        json,
        dict(command="materials", presets=table_),
        table(
            [
                "name",
                "role",
                "C1 [Pa]",
                "C2 [Pa]",
                "t [m]",
                "E [Pa]",
                "density [kg/m3]",
                "stretch range",
                "description",
            ],
            rows,
        ),
    )


@command
def paper(
    plots: Annotated[
        Optional[str], typer.Option("--plots", help="Directory for the figures (needs matplotlib).")
    ] = "kiricalc-paper",
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Tables only.")] = False,
    json: JsonOpt = False,
):
    """The paper's analyses on its own materials: stiffness ratios, H/L over lambda, rescaling."""
    from .. import paper as analyses

    stiff = analyses.stiffness_table()
    heights = analyses.height_sweep()
    heights_n1 = analyses.height_sweep(n=1.0)
    res = analyses.rescale_examples()
    figures = []
    if not no_plots and plots:
        figures = _paper_plots(plots, stiff, heights, heights_n1)
    if json:
        return typer.echo(
            dumps(
                dict(
                    command="paper",
                    stiffness=stiff,
                    heights=heights,
                    heights_full_cover=heights_n1,
                    rescale=res,
                    figures=figures,
                )
            )
        )
    out = [
        table(
            [
                "kirigami",
                "n",
                "lambda",
                "t_s [m]",
                "D_bi [N m]",
                "D_tri [N m]",
                "D_tri/D_bi",
                "rho",
            ],
            [
                [
                    r["kirigami"],
                    r["n"],
                    r["lam"],
                    r["t_s"],
                    r["D_bi"],
                    r["D_tri"],
                    r["ratio"],
                    r["rho"],
                ]
                for r in stiff
            ],
            title="1. Stiffness ratio against coverage n and substrate thinning t_s/lambda^2 "
            "(lambda = 1: the paper's unthinned formulas)",
        )
    ]
    lams = sorted({r["lam"] for r in heights})
    for label, data in (
        ("cross coverage n = %.3f" % heights[0]["n"], heights),
        ("full cover n = 1", heights_n1),
    ):
        grid = [
            [lm]
            + [
                next(r["hl"] for r in data if r["L"] == s and r["lam"] == lm)
                for s in (0.04, 0.06, 0.08)
            ]
            for lm in lams
        ]
        out.append(
            table(
                ["lambda", "H/L L=40mm", "H/L L=60mm", "H/L L=80mm"],
                grid,
                title=f"2. Trilayer kg cross, pyramid law, {label} (analytic Fig. 3C-E)",
            )
        )
    out.append(
        table(
            [
                "kirigami",
                "lambda_bi",
                "H/L",
                "rho",
                "bound rho/(rho-1)",
                "same L: lambda_tri",
                "same lambda: L_tri [m]",
            ],
            [
                [
                    r["kirigami"],
                    r["lam_bi"],
                    r["hl"],
                    r["rho"],
                    r["lam_bound"],
                    r["lam_tri"] if r["same_L_feasible"] else "infeasible",
                    r["L_tri"],
                ]
                for r in res
            ],
            title="3. Bilayer -> trilayer rescaling at L_bi = 40 mm, "
            f"n = {res[0]['n']:.3f} (Fig. 4's design step)",
        )
    )
    for r in res:
        if not r["same_L_feasible"]:
            out.append(f"   {r['kirigami']} at lambda_bi = {r['lam_bi']}: {r['reason']}")
    if figures:
        out.append("figures: " + ", ".join(figures))
    elif not no_plots:
        out.append("(no figures: install matplotlib, e.g. pip install 'kiricalc[plot]')")
    typer.echo("\n\n".join(out))


def _paper_plots(directory: str, stiff, heights, heights_n1) -> list[str]:
    """Write the paper's figures into ``directory``; none (an empty list) without matplotlib."""
    import os

    try:
        from ..plots import paper_figures, pyplot

        figures = paper_figures(stiff, heights, heights_n1)
    except ImportError:
        return []
    paths = []
    try:
        if os.path.exists(directory) and not os.path.isdir(directory):
            raise Fail(f"option --plots: {directory!r} is a file, not a directory")
        try:
            os.makedirs(directory, exist_ok=True)
        except OSError as err:
            raise Fail(f"option --plots: cannot create {directory!r}: {err.strerror}") from None
        for name, fig in figures.items():
            paths.append(
                write_output(
                    os.path.join(directory, name),
                    lambda f, fig=fig: fig.savefig(f, dpi=120, format="png"),
                    "--plots",
                )
            )
    finally:
        for fig in figures.values():
            pyplot().close(fig)
    return paths
