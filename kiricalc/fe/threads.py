"""The assembly's element batches on the machine's cores.

numpy's batched products release the GIL, so a few threads over element batches use every
core without copying the state. OpenBLAS's own threads would split each of those small
products again, and on two cores that makes one batch about twice as slow as on one thread,
so while the batches run OpenBLAS is held to one thread (threadpoolctl; PARDISO's MKL threads
are left alone). A whole FE run holds it so too (:func:`one_blas_thread`): between the batches
its few BLAS calls on long vectors would wake OpenBLAS's threads, which then spin idle for a
while and, on a machine with few cores, take one from PARDISO's factorisation.

``KIRICALC_THREADS`` sets the number of threads (default: the cores this process may use);
``KIRICALC_THREADS=1`` runs the batches one after another, as a campaign's single-threaded
Dask workers do.
"""

from __future__ import annotations

import contextlib
import functools
import os
from concurrent.futures import ThreadPoolExecutor

__all__ = ["workers", "map_batches", "one_blas_thread"]

_ENV = "KIRICALC_THREADS"
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_openblas = None


def workers() -> int:
    """Threads for the assembly: ``$KIRICALC_THREADS``, else the cores this process may use.

    >>> workers() >= 1
    True
    """
    from ..config import threads

    value = threads() or ""
    if value:
        try:
            n = int(value)
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(
                f"environment variable {_ENV} must be a whole number >= 1; got {value!r}"
            )
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _one_blas_thread():
    """A context that holds every loaded OpenBLAS to one thread (a no-op without threadpoolctl
    or OpenBLAS). The libraries are found once, at the first call, and kept."""
    global _openblas
    if _openblas is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # pragma: no cover - a declared dependency
            _openblas = False
        else:
            # an FE run loads scipy's own OpenBLAS (its sparse and dense linear algebra)
            # beside numpy's: load it first, so that the scan finds both
            import scipy.linalg  # noqa: F401

            _openblas = ThreadpoolController().select(internal_api="openblas")
    if not _openblas:
        return contextlib.nullcontext()
    return _openblas.limit(limits=1)


def one_blas_thread(run):
    """Decorate an FE run (a scene, a threshold, a snap...) to hold OpenBLAS to one thread
    while it runs (module text); the setting the caller had is restored after. Nested runs
    hold it once more, harmlessly.

    >>> @one_blas_thread
    ... def run(x):
    ...     return 2 * x
    >>> run(3), run.__wrapped__(3)
    (6, 6)
    """

    @functools.wraps(run)
    def held(*args, **kwargs):
        with _one_blas_thread():
            return run(*args, **kwargs)

    return held


def map_batches(fn, batches) -> list:
    """``[fn(b) for b in batches]``, in order, the batches spread over :func:`workers` threads
    with OpenBLAS on one thread meanwhile. The results do not depend on the thread count."""
    global _pool, _pool_size
    n = workers()
    with _one_blas_thread():
        if n == 1 or len(batches) < 2:
            return [fn(b) for b in batches]
        if _pool_size != n:
            if _pool is not None:
                _pool.shutdown(wait=False)
            _pool, _pool_size = ThreadPoolExecutor(n, thread_name_prefix="kiricalc-assembly"), n
        return list(_pool.map(fn, batches))
