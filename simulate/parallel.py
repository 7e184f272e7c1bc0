"""Compilation and threading for the pair loops (numba).

Every compiled pair loop of the solver is a plain Python function decorated with
:data:`jit` (serial) or :data:`pjit` (``parallel=True``), cached on disk
(``cache=True``: the first call in a fresh checkout compiles, later processes load the
machine code; ``benchmarks/bench_simulate.py --compile`` reports both times).

Parallel pattern (measured fastest on this 2-core machine, see the README's Speed
section): the half pair list (i < j, sorted by i) is cut into one contiguous chunk per
thread; each chunk accumulates into its own (N, ...) buffer, and the buffers are summed
per particle afterwards.  A full per-particle neighbour list (every
pair twice, gather only) needs no buffers but does twice the pair work, and was about
twice as slow at one and at two threads.

The thread count of a run is :func:`threads` (a context manager); the default is
numba's, i.e. every core (``NUMBA_NUM_THREADS``); a loop over few pairs uses fewer
(:func:`chunks`).

Waiting threads sleep (``OMP_WAIT_POLICY=PASSIVE`` unless set otherwise): with the
OpenMP threading layer's default busy waiting, a 2-thread run on a machine whose other
core is busy spent most of its time spinning (disk, 300 steps: 4–6 s against 0.6–0.8 s
on one thread; passive: 0.8–1.0 s).
"""
from __future__ import annotations

import contextlib
import functools
import os
import threading

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")   # before numba loads its OpenMP layer

import numba  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["jit", "pjit", "threads", "n_threads", "chunks", "MIN_PAIRS_PER_THREAD"]

#: Serial compiled function: cached, no GIL, numpy's error model (x/0 = inf, no raise).
jit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy")

#: Parallel compiled function (``numba.prange`` loops), otherwise as :data:`jit`.
pjit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy",
                         parallel=True)


#: Fewest pairs per thread worth a parallel region (below, fewer threads are used: a
#: region on an idle 2-core machine costs ~10 µs to start, on a loaded one much more).
MIN_PAIRS_PER_THREAD = 4096

_local = threading.local()


def _requested():
    n = getattr(_local, "requested", None)
    return numba.config.NUMBA_NUM_THREADS if n is None else n


def n_threads() -> int:
    """Threads the compiled loops may use now (:func:`threads`; default every core)."""
    return _requested()


def chunks(npair) -> int:
    """Threads (= pair chunks) for a loop over ``npair`` pairs: the requested number, but
    at least :data:`MIN_PAIRS_PER_THREAD` pairs each; numba is set to that many threads."""
    k = max(1, min(_requested(), int(npair) // MIN_PAIRS_PER_THREAD))
    if getattr(_local, "current", None) != k:
        numba.set_num_threads(k)
        _local.current = k
    return k


@contextlib.contextmanager
def threads(n=None):
    """Let the compiled loops use up to ``n`` threads inside the block (None: unchanged).

    Examples
    --------
    >>> with threads(1):
    ...     n_threads(), chunks(10**6)
    (1, 1)
    """
    if n is None:
        yield n_threads()
        return
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"threads must be a positive integer, got {n!r}")
    top = numba.config.NUMBA_NUM_THREADS
    if n > top:
        raise ValueError(f"threads={n} exceeds the {top} threads numba was started with "
                         "(NUMBA_NUM_THREADS)")
    old = getattr(_local, "requested", None)
    _local.requested = int(n)
    try:
        yield int(n)
    finally:
        _local.requested = old
