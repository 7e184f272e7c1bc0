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
:func:`default_threads`: ``$SIMULATE_THREADS``, else the cores other processes leave free
(:func:`free_threads`, from the machine's busy time in /proc/stat less this process's,
looked at again every :data:`SAMPLE_INTERVAL` s, one thread until the first look), so that
the default is never slower than one thread on a shared machine; :func:`at_most` caps the
count (a study running several jobs at once).  A loop over few pairs uses fewer
(:func:`chunks`), and one chunk runs the serial form of the loop (:class:`Variants`).

Waiting OpenMP threads spin for about 30 µs, then sleep (``GOMP_SPINCOUNT=30000`` unless
``GOMP_SPINCOUNT`` or ``OMP_WAIT_POLICY`` is set): long enough to bridge the gaps between
the loops of one evaluation, short enough not to burn a core between runs.  Measured on the
disk with the second core free (1000 steps, ``benchmarks/bench_simulate.py``): one thread
1.8 s; two threads 1.2–1.3 s spinning 30 000 times, 1.2 s always spinning (but then a
one-thread run burns two cores), 2.7–3.0 s sleeping at once (``OMP_WAIT_POLICY=PASSIVE``:
each loop waits for a thread to wake).  When another process holds the second core, any
two-thread run is slower than one thread (the default then runs one).
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import os
import sys
import threading
import time
import types

if "OMP_WAIT_POLICY" not in os.environ:                 # before numba loads its OpenMP layer
    os.environ.setdefault("GOMP_SPINCOUNT", "30000")

import numba  # noqa: E402
import numba.core.event  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["jit", "pjit", "variant", "Variants", "threads", "n_threads", "default_threads",
           "chunks", "threads_used", "free_threads", "cores", "at_most",
           "MIN_PAIRS_PER_THREAD", "pair_loop", "source_digest", "inlined_modules",
           "chunk_bounds", "sum_chunks"]

#: Serial compiled function: cached, no GIL, numpy's error model (x/0 = inf, no raise).
jit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy")

#: Parallel compiled function (``numba.prange`` loops), otherwise as :data:`jit`.
pjit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy",
                         parallel=True)


#: Said once, on stderr, when a compiled loop is compiled rather than loaded from the
#: on-disk cache (the first run after installing: a scene's first call then takes up to
#: a minute).
COMPILE_NOTE = ("simulate: compiling the solver's loops with numba (first use after "
                "installing; up to a minute, then cached on disk)")
_noted = []


def _note_compile(event):
    if event.is_start and not _noted:
        import sys

        _noted.append(True)
        print(COMPILE_NOTE, file=sys.stderr, flush=True)


class _CompileNote(numba.core.event.Listener):
    def on_start(self, event):
        _note_compile(event)

    def on_end(self, event):
        pass


numba.core.event.register("numba:compile", _CompileNote())


#: Fewest pairs per thread worth a parallel region (below, fewer threads are used: a
#: region on an idle 2-core machine costs ~10 µs to start, on a loaded one much more).
MIN_PAIRS_PER_THREAD = 4096

_local = threading.local()


#: Seconds between two looks at how busy the cores are (the default thread count only).
SAMPLE_INTERVAL = 0.5

#: Share of one core that other processes may use and the core still count as free: a
#: thread on a core shared with a busy process is preempted, and the others wait for it at
#: the end of every loop (two threads with one spinning process on the cores: 3× slower
#: than one thread).
FREE_MARGIN = 0.25


def _env_threads():
    """``$SIMULATE_THREADS`` as a positive integer, None if unset or empty."""
    env = os.environ.get("SIMULATE_THREADS")
    if not env:
        return None
    try:
        n = int(env)
    except ValueError:
        raise ValueError(f"SIMULATE_THREADS must be a positive integer, got {env!r}") from None
    if n < 1:
        raise ValueError(f"SIMULATE_THREADS must be a positive integer, got {env!r}")
    return n


def cores() -> int:
    """Cores this process may run on (its affinity) and numba was started with."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(n, numba.config.NUMBA_NUM_THREADS))


def free_threads(others, ncores) -> int:
    """Threads worth running when other processes keep ``others`` cores busy (a mean over
    the last look) out of ``ncores``: the cores they leave free, a core counting as free
    while they use less than :data:`FREE_MARGIN` of it; at least 1.

    Examples
    --------
    >>> free_threads(0.1, 2), free_threads(0.4, 2), free_threads(3.0, 2), free_threads(1.1, 4)
    (2, 1, 1, 3)
    """
    if not (np.isfinite(others) and others >= 0):
        raise ValueError(f"others must be a non-negative number of cores, got {others!r}")
    return int(max(1, min(ncores, np.floor(ncores - others + FREE_MARGIN))))


def _cpu_sample():
    """(wall, this process's CPU seconds, busy and total CPU seconds of the machine from
    /proc/stat, or None where there is none)."""
    wall, t = time.monotonic(), os.times()
    own = t.user + t.system
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
    except OSError:
        return wall, own, None
    ticks = [int(v) for v in fields[1:9]]           # user nice system idle iowait irq softirq steal
    total, idle = sum(ticks), ticks[3] + ticks[4]
    hz = os.sysconf("SC_CLK_TCK")
    return wall, own, ((total - idle) / hz, total / hz)


def others_busy(before, after) -> float:
    """Cores kept busy by other processes between two :func:`_cpu_sample` s: the machine's
    busy CPU time less this process's, over the wall time; from the load average where
    /proc/stat is missing."""
    dwall = after[0] - before[0]
    own = (after[1] - before[1]) / dwall if dwall > 0 else 0.0
    if before[2] is None or after[2] is None:
        try:
            return max(0.0, os.getloadavg()[0] - own)
        except OSError:
            return 0.0
    busy = after[2][0] - before[2][0]
    total = after[2][1] - before[2][1]
    online = os.cpu_count() or 1
    if total <= 0:
        return 0.0
    return max(0.0, busy / total * online - own)


class _FreeCores:
    """The default thread count, looked at again every :data:`SAMPLE_INTERVAL` seconds from
    what the other processes left free since the last look; one thread until the first
    look (so a run is never slower than one thread, only its first half-second may be slower
    than two)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.sample = None
        self.n = 1

    def __call__(self):
        s = self.sample
        if s is not None and time.monotonic() - s[0] < SAMPLE_INTERVAL:
            return self.n
        with self.lock:
            s = self.sample
            if s is None or time.monotonic() - s[0] >= SAMPLE_INTERVAL:
                new = _cpu_sample()
                if s is not None:
                    self.n = free_threads(others_busy(s, new), cores())
                self.sample = new
            return self.n


_free_cores = _FreeCores()


def default_threads() -> int:
    """Threads of a run that does not say: ``$SIMULATE_THREADS`` if set (the test suite
    sets 1), else the cores other processes leave free (:func:`free_threads`, looked at
    every :data:`SAMPLE_INTERVAL` s; 1 until the first look).

    Why not every core: on a shared machine a thread on a core that another process also
    wants is preempted, and the other threads wait for it at the end of every loop —
    measured on the disk (1976 particles, 1000 steps, 2 cores, ``benchmarks/bench_threads.py``)
    two threads were 3–5× slower than one with another job on the cores."""
    n = _env_threads()
    if n is not None:
        return min(n, numba.config.NUMBA_NUM_THREADS)
    return _free_cores()


def _requested():
    n = getattr(_local, "requested", None)
    n = default_threads() if n is None else n
    cap = getattr(_local, "cap", None)
    return n if cap is None else min(n, cap)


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


# --------------------------------------------------------------------------- pair loops
# Every chunk-parallel pair loop of the solver has the same skeleton:
#
#     buf = np.zeros((nchunk, n, width))                # one buffer per chunk
#     for c in numba.prange(nchunk):
#         lo, hi = chunk_bounds(c, npair, nchunk)
#         for p in range(lo, hi): ... buf[c, i[p]] += ...; buf[c, j[p]] += ...
#     return sum_chunks(buf, nchunk)
#
# decorated by :func:`pair_loop` inside a factory over its compile-time constants.

@jit(inline="always")
def chunk_bounds(c, npair, nchunk):
    """Pairs ``lo:hi`` of chunk ``c`` of ``nchunk`` (contiguous, sizes differing by <= 1)."""
    return c * npair // nchunk, (c + 1) * npair // nchunk


@jit(inline="always")
def sum_chunks(buf, nchunk):
    """Σ over the chunk axis of buf (nchunk, n, k), in chunk order; chunk 0 itself if
    alone (serial: a second parallel region costs more to compile than it saves)."""
    if nchunk == 1:
        return buf[0]
    _, n, k = buf.shape
    out = np.empty((n, k))
    for a in range(n):
        for q in range(k):
            s = buf[0, a, q]
            for c in range(1, nchunk):
                s += buf[c, a, q]
            out[a, q] = s
    return out


def _is_compiled(value):
    return isinstance(value, numba.core.dispatcher.Dispatcher)


@functools.cache
def inlined_modules(module) -> tuple:
    """Names of the other modules whose compiled functions the compiled code of
    ``module`` (a module name) can call or inline: the modules that define the numba
    functions among its globals, and theirs in turn (sorted).

    Examples
    --------
    >>> inlined_modules("simulate.terms.pairpass")      # doctest: +NORMALIZE_WHITESPACE
    ('dispersion.artificial_pressure', 'simulate.kernel_eval', 'simulate.parallel',
     'simulate.terms.pairsums')
    """
    own = sys.modules[module]
    found = {}
    todo = [own]
    while todo:
        for value in list(vars(todo.pop()).values()):
            if _is_compiled(value):
                dep = sys.modules[value.py_func.__module__]
                if dep is not own and dep.__name__ not in found:
                    found[dep.__name__] = dep
                    todo.append(dep)
    return tuple(sorted(found))


@functools.cache
def source_digest(module) -> int:
    """Digest of the sources of :func:`inlined_modules` of ``module``.  numba's disk cache
    checks only the source file of the decorated function, not the files of the functions
    it inlines: with this digest in a loop's name (:func:`pair_loop`) an edit there
    compiles the loop afresh instead of loading stale machine code."""
    src = "".join(inspect.getsource(sys.modules[m]) for m in inlined_modules(module))
    return int(hashlib.sha1(src.encode()).hexdigest()[:12], 16)


def pair_loop(*key, module):
    """Decorator of a compiled pair loop built by a factory over the compile-time
    constants ``key``, in ``module`` (its ``__name__``): a :class:`Variants` named by a
    digest of ``key`` and of :func:`source_digest` (the dependencies are found from the
    module's globals, not listed)."""
    return variant(key + (source_digest(module),))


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
    if k > getattr(_local, "peak", 0):
        _local.peak = k
    return k


def threads_used() -> int:
    """Most threads one loop used since the innermost :func:`threads` block began (what a
    run records: the default count may change during a run); the allowed count before any
    loop ran."""
    return getattr(_local, "peak", 0) or n_threads()


@contextlib.contextmanager
def threads(n=None):
    """Let the compiled loops use up to ``n`` threads inside the block (None: unchanged).

    Examples
    --------
    >>> with threads(1):
    ...     n_threads(), chunks(10**6)
    (1, 1)
    """
    old_peak = getattr(_local, "peak", 0)
    _local.peak = 0
    try:
        if n is None:
            yield n_threads()
            return
        with _fixed(n) as k:
            yield k
    finally:
        _local.peak = max(old_peak, _local.peak)


@contextlib.contextmanager
def at_most(n):
    """Cap every thread count inside the block at ``n``, even one a run asks for (a study
    running several solver jobs at once gives each its share of the cores).

    Examples
    --------
    >>> with at_most(1), threads(2):
    ...     n_threads()
    1
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"at_most needs a positive integer, got {n!r}")
    old = getattr(_local, "cap", None)
    _local.cap = int(n) if old is None else min(old, int(n))
    try:
        yield _local.cap
    finally:
        _local.cap = old


@contextlib.contextmanager
def _fixed(n):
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
