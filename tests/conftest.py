"""Test session hooks: report the worst relative error seen against 50-digit references."""

from refs import WORST


def pytest_terminal_summary(terminalreporter):
    if WORST["rel"] > 0:
        terminalreporter.write_line(
            f"kiricalc: worst relative error against 50-digit references: "
            f"{WORST['rel']:.3e} ({WORST['where']})"
        )


import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _fe_timings_in_a_temporary_file(tmp_path_factory, monkeypatch):
    """FE checks run by the tests keep their times away from the user's cache, one record a test."""
    monkeypatch.setenv(
        "KIRICALC_TIMINGS", str(tmp_path_factory.mktemp("timings") / "fe-timings.json")
    )
