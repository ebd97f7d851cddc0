"""Every environment variable kiricalc reads, read here and nowhere else.

========================  =================================================================
variable                  what it sets
========================  =================================================================
KIRICALC_CACHE            the root of the user's cache: pattern calibrations
                          (``calibrations/``) and their FE points (``fe-points/``); a
                          campaign's cache of solved points (default ``.kiricalc-cache``)
XDG_CACHE_HOME            where the user's cache lies without KIRICALC_CACHE
                          (``$XDG_CACHE_HOME/kiricalc``, else ``~/.cache/kiricalc``), and the
                          FE's record of past timings (``fe-timings.json`` there)
KIRICALC_CALIBRATION      a calibration file used in place of the shipped cross's
KIRICALC_TIMINGS          the file of the FE's past timings (the estimate ``verify`` prints)
KIRICALC_SOLVER           the FE's linear solver: auto, pardiso or superlu
KIRICALC_THREADS          threads of the FE's assembly (default: the cores this process may
                          use)
KIRICALC_MATERIALS        a materials file beside the presets (read by the CLI's
                          ``--materials`` option)
========================  =================================================================

The CLI's reference (docs/cli.md, "Environment variables") holds the same table. Only the
standard library is imported.
"""

from __future__ import annotations

import os

__all__ = [
    "cache_root",
    "campaign_cache",
    "calibration_file",
    "timings_file",
    "solver",
    "threads",
]


def _get(name: str) -> str | None:
    value = os.environ.get(name, "").strip()
    return value or None


def _platform_cache() -> str:
    return _get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")


def cache_root() -> str:
    """The user's cache: ``$KIRICALC_CACHE``, else ``$XDG_CACHE_HOME/kiricalc``, else
    ``~/.cache/kiricalc``."""
    return _get("KIRICALC_CACHE") or os.path.join(_platform_cache(), "kiricalc")


def campaign_cache() -> str:
    """A campaign's cache of solved points: ``$KIRICALC_CACHE``, else ``.kiricalc-cache`` in the
    working directory."""
    return _get("KIRICALC_CACHE") or ".kiricalc-cache"


def calibration_file() -> str | None:
    """``$KIRICALC_CALIBRATION``: a calibration file to use instead of the shipped one."""
    return _get("KIRICALC_CALIBRATION")


def timings_file() -> str:
    """The FE's record of past timings: ``$KIRICALC_TIMINGS``, else ``fe-timings.json`` in
    ``$XDG_CACHE_HOME/kiricalc`` (``~/.cache/kiricalc``)."""
    return _get("KIRICALC_TIMINGS") or os.path.join(_platform_cache(), "kiricalc",
                                                    "fe-timings.json")  # fmt: skip


def solver() -> str | None:
    """``$KIRICALC_SOLVER``, the FE's linear solver by name, or None."""
    return _get("KIRICALC_SOLVER")


def threads() -> str | None:
    """``$KIRICALC_THREADS`` as given (its caller checks it), or None."""
    return _get("KIRICALC_THREADS")
