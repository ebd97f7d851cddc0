"""Test session hooks: report the worst relative error seen against 50-digit references."""

from refs import WORST


def pytest_terminal_summary(terminalreporter):
    if WORST["rel"] > 0:
        terminalreporter.write_line(
            f"kiricalc: worst relative error against 50-digit references: "
            f"{WORST['rel']:.3e} ({WORST['where']})")
