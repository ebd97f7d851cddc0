"""The environment variables kiricalc reads: read in one module, each as documented."""

import pathlib
import re

import kiricalc
from kiricalc import config

ROOT = pathlib.Path(kiricalc.__file__).resolve().parent


def test_no_other_module_reads_the_environment():
    # writes for other libraries (MKL's thread count and its runtime's path) are allowed
    reads = re.compile(r"os\.environ\.get|os\.getenv|environ\[[^\]]+\](?!\s*=)")
    offenders = [
        str(p.relative_to(ROOT))
        for p in ROOT.rglob("*.py")
        if p.name != "config.py" and reads.search(p.read_text())
    ]
    assert offenders == []


def test_the_cache_falls_back_from_kiricalc_cache_to_the_platforms(monkeypatch, tmp_path):
    monkeypatch.setenv("KIRICALC_CACHE", str(tmp_path / "mine"))
    assert config.cache_root() == str(tmp_path / "mine")
    assert config.campaign_cache() == str(tmp_path / "mine")
    monkeypatch.setenv("KIRICALC_CACHE", "  ")  # blank: not set
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv("KIRICALC_TIMINGS", raising=False)
    assert config.cache_root() == str(tmp_path / "xdg" / "kiricalc")
    assert config.campaign_cache() == ".kiricalc-cache"
    assert config.timings_file() == str(tmp_path / "xdg" / "kiricalc" / "fe-timings.json")
    monkeypatch.setenv("KIRICALC_TIMINGS", str(tmp_path / "t.json"))
    assert config.timings_file() == str(tmp_path / "t.json")


def test_every_variable_is_in_the_cli_reference():
    doc = (ROOT.parent / "docs" / "cli.md").read_text()
    table = doc[doc.index("## Environment variables") :]
    for name in re.findall(r"^(K\w+|XDG_\w+)\s", config.__doc__, flags=re.M):
        assert f"`{name}`" in table, name
