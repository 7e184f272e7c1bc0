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
:func:`default_threads` (``$SIMULATE_THREADS``, else every core); a loop over few pairs
uses fewer (:func:`chunks`), and one chunk runs the serial form of the loop
(:class:`Variants`).

Waiting OpenMP threads spin for about 30 µs, then sleep (``GOMP_SPINCOUNT=30000`` unless
``GOMP_SPINCOUNT`` or ``OMP_WAIT_POLICY`` is set): long enough to bridge the gaps between
the loops of one evaluation, short enough not to burn a core between runs.  Measured on the
disk with the second core free (1000 steps, ``benchmarks/bench_simulate.py``): one thread
1.8 s; two threads 1.2–1.3 s spinning 30 000 times, 1.2 s always spinning (but then a
one-thread run burns two cores), 2.7–3.0 s sleeping at once (``OMP_WAIT_POLICY=PASSIVE``:
each loop waits for a thread to wake).  When another process holds the second core, any
two-thread run is slower than one thread: use ``threads=1`` on a shared machine.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import threading
import types

if "OMP_WAIT_POLICY" not in os.environ:                 # before numba loads its OpenMP layer
    os.environ.setdefault("GOMP_SPINCOUNT", "30000")

import numba  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["jit", "pjit", "variant", "Variants", "threads", "n_threads", "default_threads",
           "chunks", "MIN_PAIRS_PER_THREAD"]

#: Serial compiled function: cached, no GIL, numpy's error model (x/0 = inf, no raise).
jit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy")

#: Parallel compiled function (``numba.prange`` loops), otherwise as :data:`jit`.
pjit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy",
                         parallel=True)


#: Fewest pairs per thread worth a parallel region (below, fewer threads are used: a
#: region on an idle 2-core machine costs ~10 µs to start, on a loaded one much more).
MIN_PAIRS_PER_THREAD = 4096

_local = threading.local()


def default_threads() -> int:
    """Threads of a run that does not say: ``$SIMULATE_THREADS`` if set (the test suite
    sets 1), else every core numba was started with."""
    env = os.environ.get("SIMULATE_THREADS")
    if env:
        try:
            n = int(env)
        except ValueError:
            raise ValueError(f"SIMULATE_THREADS must be a positive integer, got {env!r}") \
                from None
        if n < 1:
            raise ValueError(f"SIMULATE_THREADS must be a positive integer, got {env!r}")
        return min(n, numba.config.NUMBA_NUM_THREADS)
    return numba.config.NUMBA_NUM_THREADS


def _requested():
    n = getattr(_local, "requested", None)
    return default_threads() if n is None else n


class Variants:
    """A loop compiled two ways from one Python function: serial (:data:`jit`) for one
    chunk, parallel (:data:`pjit`) for several, chosen by the last argument ``nchunk``;
    each compiled on first use.  The serial form needs no thread launch and compiles in
    less than half the time."""

    def __init__(self, fn, tag):
        self.fn, self.tag = fn, tag
        self._compiled = {}

    def _get(self, parallel):
        f = self._compiled.get(parallel)
        if f is None:
            fn = self.fn
            suffix = f"{self.tag}_{'p' if parallel else 's'}"
            g = types.FunctionType(fn.__code__, fn.__globals__, f"{fn.__name__}_{suffix}",
                                   fn.__defaults__, fn.__closure__)
            g.__qualname__ = f"{fn.__qualname__}_{suffix}"
            g.__module__ = fn.__module__
            f = self._compiled[parallel] = (pjit if parallel else jit)(g)
        return f

    def __call__(self, *args):
        return self._get(args[-1] > 1)(*args)


def variant(key):
    """Decorator for a loop built by a factory over compile-time constants ``key``: a
    :class:`Variants` whose functions carry a digest of ``key`` in their names.  Variants
    of one closure otherwise share a name, and numba's cached code of two of them,
    compiled in different processes, can carry the same internal environment name —
    loading both into one process then broke the return of arrays
    ("NRT_adapt_ndarray_to_python: descr is NULL")."""
    tag = hashlib.sha1(repr(key).encode()).hexdigest()[:12]

    def wrap(fn):
        return Variants(fn, tag)

    return wrap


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
