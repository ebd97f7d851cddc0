"""TOML files (campaigns, materials): the standard library's reader, or tomli before 3.11."""

from __future__ import annotations

import sys


def toml_reader():
    """The ``tomllib`` module (``tomli`` on Python < 3.11)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib
