"""Run every example of docs/cli.md and compare with the output shown there."""

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kiricalc.cli import app

DOC = Path(__file__).resolve().parent.parent / "docs" / "cli.md"
TEXT = DOC.read_text()
FILES = dict(re.findall(r"```(?:csv|toml|json) (\S+)\n(.*?)```", TEXT, flags=re.S))
EXAMPLES = re.findall(r"```console\n(.*?)```", TEXT, flags=re.S)
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _same(got: str, expected: str) -> bool:
    """Equal text, numbers allowed to differ in the last bits (another BLAS, another libm)."""
    if got == expected:
        return True
    g_num, e_num = NUMBER.findall(got), NUMBER.findall(expected)
    if NUMBER.sub("#", got).split() != NUMBER.sub("#", expected).split() or len(g_num) != len(
        e_num
    ):
        return False
    return all(
        float(a) == pytest.approx(float(b), rel=1e-12, abs=1e-300) for a, b in zip(g_num, e_num)
    )


def test_the_page_has_an_example_of_every_command():
    shown = {blk.split()[2] for blk in EXAMPLES}
    assert {
        "predict",
        "stiffness",
        "rescale",
        "design",
        "sweep",
        "batch",
        "derive",
        "materials",
        "paper",
    } <= shown


@pytest.mark.parametrize("block", EXAMPLES, ids=[b.splitlines()[0][2:60] for b in EXAMPLES])
def test_example(block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name, content in FILES.items():
        (tmp_path / name).write_text(content)
    lines = block.rstrip("\n").splitlines()
    command = lines[0]
    assert command.startswith("$ kiricalc ")
    expected_status = 0
    if lines[-1].startswith("[exit status "):
        expected_status = int(lines[-1][len("[exit status ") : -1])
        lines = lines[:-1]
    expected = "\n".join(lines[1:])
    result = CliRunner().invoke(app, shlex.split(command)[2:])
    assert result.exit_code == expected_status, result.output
    assert _same(result.output.rstrip(), expected), f"{command}\n--- got ---\n{result.output}"
