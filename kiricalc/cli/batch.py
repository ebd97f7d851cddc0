"""``kiricalc batch``: every design of a CSV file, results appended as columns."""

import sys
from enum import Enum
from typing import Annotated, Optional

import typer

from ._app import EXIT_BAD_ROWS, Fail, command
from .options import JsonOpt, MaterialsOpt, ModelOpt, material_table, output_format, write_output


class BatchFormat(str, Enum):
    csv = "csv"
    json = "json"


def _json_pieces(header, rows, result):
    """The JSON document, a row at a time: 10^5 rows as one dict of lists would hold them all
    twice."""
    import json as json_mod

    from ..batch import RESULT_COLUMNS
    from ..output import to_jsonable

    good, res = result.good, result.results
    yield '{\n  "command": "batch",\n  "rows": [\n'
    values = {c: res[c].tolist() for c in RESULT_COLUMNS}
    flags = ("shape_valid", "valid")
    for i, row in enumerate(rows):
        rec = dict(zip(header, row))
        rec.update(
            {
                c: ((bool(values[c][i]) if c in flags else values[c][i]) if good[i] else None)
                for c in RESULT_COLUMNS
            }
        )
        yield ("    " if i == 0 else ",\n    ") + json_mod.dumps(to_jsonable(rec), allow_nan=False)
    bad = [dict(row=b.row, column=b.column, error=b.message) for b in result.bad]
    yield f'\n  ],\n  "good": {int(good.sum())},\n  "bad": {json_mod.dumps(bad)}\n}}\n'


def _csv_pieces(header, rows, result):
    import csv as csv_mod
    import io
    import itertools

    from ..batch import FLAG_COLUMNS, RESULT_COLUMNS

    res = result.results
    buf = io.StringIO()
    writer = csv_mod.writer(buf, lineterminator="\n")
    writer.writerow(list(header) + list(RESULT_COLUMNS) + ["error"])
    # repr is the shortest round-trip text; map over tolist() is the fastest way to it
    cols = [
        (["True" if v else "False" for v in (res[c] == 1).tolist()])
        if c in FLAG_COLUMNS
        else list(map(repr, res[c].tolist()))
        for c in RESULT_COLUMNS
    ]
    errors = [""] * len(rows)
    for b in result.bad:
        errors[b.row - 1] = f"{b.column}: {b.message}"
        for c in cols:
            c[b.row - 1] = ""
    width = len(header)
    pad = (
        [[""] * (width - len(r)) if len(r) < width else [] for r in rows]
        if any(len(r) < width for r in rows)
        else itertools.repeat([])
    )
    writer.writerows(row + p_ + list(vals) for row, p_, vals in zip(rows, pad, zip(*cols, errors)))
    return [buf.getvalue().rstrip("\n") + "\n"]


@command
def batch(
    file: Annotated[
        str, typer.Argument(help="CSV file: one design per row (- reads standard input).")
    ],
    output: Annotated[
        Optional[str], typer.Option("--output", "-o", help="Write results here (default stdout).")
    ] = None,
    format: Annotated[
        Optional[BatchFormat], typer.Option("--format", help="csv (default) or json.")
    ] = None,
    materials: MaterialsOpt = None,
    model: ModelOpt = None,
    json: JsonOpt = False,
):
    """Evaluate every design of a CSV file; results appended as columns.

    Columns are named like the options (substrate, kirigami, c1_s, ..., t_k, lam or eps, L,
    pattern, n, nu, shape, stack, thinning, energy, model); cells may carry units; a missing
    column or an empty cell takes the option's default (n: the pattern's coverage). --model is
    the model of rows with no model cell; materials of --materials may be named in the
    substrate and kirigami columns. Bad rows are reported on stderr by row and column (exit
    status 4); the good rows are still written. The valid column is false for rows beyond the
    substrate's fitted stretch range (said on stderr; not an error).
    """
    from ..batch import evaluate, read_csv

    table_ = material_table(materials) if materials else None
    try:
        header, rows = read_csv(file)
    except OSError as err:
        raise Fail(f"argument FILE: cannot read {file!r}: {err.strerror}") from None
    result = evaluate(
        header, rows, model="auto" if model is None else model.value, materials=table_
    )
    fmt_ = output_format(json, format, BatchFormat.csv, BatchFormat.json)
    pieces = (_json_pieces if fmt_ is BatchFormat.json else _csv_pieces)(header, rows, result)
    if output:
        write_output(output, lambda f: [f.write(c.encode()) for c in pieces], "--output")
    else:
        for c in pieces:
            sys.stdout.write(c)
        sys.stdout.flush()
    for b in result.bad:
        typer.echo(f"kiricalc: row {b.row}, column {b.column}: {b.message}", err=True)
    beyond = int((result.good & (result.results["valid"] == 0)).sum())
    if beyond:
        typer.echo(
            f"kiricalc: warning: {beyond} rows are outside the model's validity: a pre-stretch "
            "beyond the substrate's fitted stretch range (valid False)",
            err=True,
        )
    if output:
        typer.echo(
            f"{int(result.good.sum())} rows computed, {len(result.bad)} bad -> {output}", err=True
        )
    if result.bad:
        raise typer.Exit(EXIT_BAD_ROWS)
