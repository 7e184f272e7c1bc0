"""Shared helpers of the studies: command line, output folder, dask, self-describing output.

Every study uses them the same way::

    parser = argparse.ArgumentParser(...)
    add_common_args(parser, name="critical_eps")
    args = parser.parse_args(argv)
    try:                                       # every input checked before any work
        out = output_dir(args.out)             # created and probed
        scheduler = connect(args.scheduler)    # a cluster address answers, or a clear error
    except ValueError as exc:
        fail(parser, exc)                      # one line on stderr, exit code 2
    parts = compute_chunks(func, jobs, scheduler=scheduler, progress=not args.quiet)
    save(ds, out / "critical_eps.nc", title=..., source=..., argv=argv, params=...)

:func:`save` writes atomically (:mod:`dispersion.io`) after :func:`dispersion.io.describe`:
units and long names on every variable, parameters as ``param_<name>``, title, source,
history and version.
"""
from __future__ import annotations

import contextlib
import functools
import inspect
import sys
from pathlib import Path

import numpy as np

from dispersion.io import (
    atomic_savefig,
    atomic_to_netcdf,
    check_writable,
    command_line,
    describe,
)

__all__ = [
    "LOCAL_SCHEDULERS",
    "add_common_args",
    "atomic_savefig",
    "check_scheduler",
    "closing",
    "atomic_to_netcdf",
    "compute_chunks",
    "connect",
    "fail",
    "float_range",
    "output_dir",
    "parameter_names",
    "print_table",
    "save",
    "split",
]

#: Local dask schedulers a study accepts by name (no cluster).
LOCAL_SCHEDULERS = ("threads", "sync", "processes")
#: Seconds to wait for a dask.distributed scheduler to answer before giving up.
CONNECT_TIMEOUT = 3


def add_common_args(parser, *, name, scheduler=True, local="threads"):
    """Add ``--out``, ``--scheduler`` (unless ``scheduler=False``) and ``--quiet``.

    ``local`` is the scheduler used when ``--scheduler`` is omitted (named in the help).

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_common_args(p, name="demo")
    >>> p.parse_args([]).out
    'out/demo'
    """
    parser.add_argument("--out", default=f"out/{name}",
                        help=f"output folder (default out/{name}/); it and any missing "
                             "parent folders are created")
    if scheduler:
        parser.add_argument("--scheduler", default=None,
                            help=f"dask scheduler: omitted = local {local}; "
                                 f"{', '.join(LOCAL_SCHEDULERS)}; or tcp://host:port, an "
                                 f"existing dask.distributed cluster (must answer within "
                                 f"{CONNECT_TIMEOUT} s)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def output_dir(path) -> Path:
    """Create the output folder (and missing parents) and check that it is writable.

    ValueError naming the path otherwise (see :func:`dispersion.io.check_writable`).

    Examples
    --------
    >>> import tempfile
    >>> output_dir(tempfile.mkdtemp()).is_dir()
    True
    >>> output_dir("")
    Traceback (most recent call last):
    ...
    ValueError: --out is empty: give a folder to write to
    """
    return check_writable(path, kind="folder", name="--out")


def fail(parser, error):
    """End a study's command line on bad input: one line on stderr, exit code 2.

    Examples
    --------
    >>> import argparse
    >>> fail(argparse.ArgumentParser(prog="demo"), ValueError("eps must be > 0, got -1"))
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    parser.exit(2, f"{parser.prog}: error: {error}\n")


def connect(scheduler, *, timeout=None):
    """The scheduler to compute on: a local name as is, an address as a connected
    ``distributed.Client`` (ValueError naming the address if it does not answer within
    ``timeout`` s, default :data:`CONNECT_TIMEOUT`).

    Examples
    --------
    >>> connect(None), connect("sync")
    (None, 'sync')
    >>> connect("tcp://127.0.0.1:1", timeout=0.5)
    Traceback (most recent call last):
    ...
    ValueError: --scheduler tcp://127.0.0.1:1: no dask scheduler answered there within 0.5 s ...
    """
    if scheduler is None or scheduler in LOCAL_SCHEDULERS or hasattr(scheduler, "submit"):
        return scheduler
    if not isinstance(scheduler, str) or not scheduler.startswith(
            ("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"--scheduler must be omitted, one of {', '.join(LOCAL_SCHEDULERS)} "
                         f"or an address like tcp://host:port, got {scheduler!r}")
    from distributed import Client

    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    try:
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"--scheduler {scheduler}: no dask scheduler answered there within "
                         f"{timeout:g} s ({exc})") from None


def check_scheduler(scheduler, *, timeout=None):
    """ValueError unless ``scheduler`` is a local name, a client or an address that
    answers within ``timeout`` s (the probe connection is closed again).

    Examples
    --------
    >>> check_scheduler("threads")
    >>> check_scheduler("localhost:8786")
    Traceback (most recent call last):
    ...
    ValueError: --scheduler must be omitted, one of threads, sync, processes or an address like tcp://host:port, got 'localhost:8786'
    """
    with closing(connect(scheduler, timeout=timeout)):
        pass


def closing(scheduler):
    """A context that closes ``scheduler`` on exit if it is a client :func:`connect` opened.

    Examples
    --------
    >>> with closing("sync") as s:
    ...     s
    'sync'
    """
    if hasattr(scheduler, "close") and hasattr(scheduler, "submit"):
        return scheduler
    return contextlib.nullcontext(scheduler)


def parameter_names(func):
    """The keyword names of ``func``: the attributes of its output that are parameters.

    Examples
    --------
    >>> parameter_names(lambda k, *, eps=0.2, n=4: None)
    ('k', 'eps', 'n')
    """
    return tuple(inspect.signature(func).parameters)


def save(ds, path, *, title, source, argv=None, params=None, param_names=(), units=None,
         long_names=None, comment=None) -> Path:
    """Describe ``ds`` (:func:`dispersion.io.describe`) and write it atomically.

    ``source`` is the study's command (``python -m studies.limits``), ``argv`` its
    arguments (the history records both; None: ``sys.argv[1:]``).  Returns the path.

    Examples
    --------
    >>> import tempfile, xarray as xr
    >>> p = save(xr.Dataset({"eps_crit": ("n", [0.2])}, coords={"n": [4.0]}),
    ...          Path(tempfile.mkdtemp()) / "d.nc", title="demo", source="doctest", argv=[],
    ...          params={"rho_ratio": 0.95})
    >>> with xr.open_dataset(p, engine="scipy") as ds:
    ...     ds.eps_crit.attrs["units"], float(ds.attrs["param_rho_ratio"])
    ('1', 0.95)
    """
    ds = describe(ds, title=title, source=source, history=command_line(source, argv),
                  params=params, param_names=param_names, units=units,
                  long_names=long_names, comment=comment)
    return atomic_to_netcdf(ds, path)


def split(values, size):
    """Split a 1-D sequence into consecutive chunks of at most ``size``.

    Examples
    --------
    >>> [c.tolist() for c in split([1, 2, 3, 4, 5], 2)]
    [[1, 2], [3, 4], [5]]
    """
    values = np.asarray(values)
    if size < 1:
        raise ValueError(f"chunk size must be >= 1, got {size!r}")
    return [values[i:i + size] for i in range(0, values.size, size)]


def add_grid_args(parser, *, h, n):
    """Add ``--h`` (h/Δp) and ``--n`` (exponent) grid options, each a list of values or
    ``start:stop:num``; read them back with :func:`grid_values`.

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_grid_args(p, h="1.0:1.6:4", n=[2.0, 4.0])
    >>> [v.round(6).tolist() for v in grid_values(p.parse_args([]))]
    [[1.0, 1.2, 1.4, 1.6], [2.0, 4.0]]
    """
    for flag, default, what in (("--h", h, "h/Δp"), ("--n", n, "artificial-pressure exponent n")):
        default = [default] if isinstance(default, str) else [str(v) for v in default]
        parser.add_argument(flag, nargs="+", default=default,
                            help=f"{what}: values or start:stop:num (default {' '.join(default)})")


def grid_values(args):
    """``(h_over_dp, n)`` arrays from the options of :func:`add_grid_args` (ValueError if bad)."""
    return float_range(args.h, "h_over_dp"), float_range(args.n, "n")


def float_range(spec, name):
    """Values from the command line: ``["start:stop:num"]`` → linspace, else the list itself.

    Examples
    --------
    >>> float_range(["1.0:1.6:4"], "h").round(3).tolist()
    [1.0, 1.2, 1.4, 1.6]
    >>> float_range(["0.9", "0.95"], "rho").tolist()
    [0.9, 0.95]
    """
    if spec is None or len(spec) == 0:
        raise ValueError(f"{name} is empty")
    if len(spec) == 1 and ":" in str(spec[0]):
        parts = str(spec[0]).split(":")
        try:
            start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
        except (ValueError, IndexError):
            raise ValueError(f"{name}: bad range {spec[0]!r}; use start:stop:num") from None
        if num < 1:
            raise ValueError(f"{name} is empty: {spec[0]!r} has num < 1")
        return np.linspace(start, stop, num)
    try:
        return np.asarray([float(s) for s in spec])
    except ValueError:
        raise ValueError(f"{name}: not numbers: {spec!r}") from None


def local_workers():
    """Tasks dask's local threads/processes schedulers run at once."""
    import dask
    from dask.system import CPU_COUNT

    return int(dask.config.get("num_workers", None) or CPU_COUNT)


class SharedCores:
    """``func`` run with the solver's threads and the BLAS threads capped at this
    machine's cores over the jobs that run on it at once (``slots``: a number, or a dict
    host -> slots of a dask.distributed cluster), so that worker processes × threads never
    exceed the cores; picklable for process and cluster workers.

    Examples
    --------
    >>> from simulate.parallel import cores, n_threads, threads
    >>> def every_core():
    ...     with threads(cores()):
    ...         return n_threads()
    >>> SharedCores(every_core, 1)() == cores()
    True
    >>> SharedCores(every_core, 10**6)()
    1
    """

    def __init__(self, func, slots):
        self.func, self.slots = func, slots
        functools.update_wrapper(self, func)

    def __call__(self, **job):
        from threadpoolctl import threadpool_limits

        from simulate.parallel import at_most, cores

        slots = self.slots
        if isinstance(slots, dict):
            from distributed import get_worker

            host = get_worker().address.split("://")[-1].rsplit(":", 1)[0]
            slots = slots.get(host, 1)
        share = max(1, cores() // max(1, int(slots)))
        # the BLAS pool too (numpy's einsum of the lattice sums): two workers each with an
        # OpenBLAS thread per core took the main job 16.7-17.9 s against 15.2-15.4 s
        with at_most(share), threadpool_limits(limits=share, user_api="blas"):
            return self.func(**job)


def _start_method():
    """How the local process pool starts its workers: ``fork`` (no re-import: about 2 s
    less per map on this machine kind) when this process runs no other thread and has not
    started numba's thread pool — the two things a fork without exec can leave locked —,
    else ``spawn`` (dask's default)."""
    import threading

    if sys.platform == "win32" or threading.active_count() > 1:
        return "spawn"
    try:
        from numba.np.ufunc import parallel
        started = bool(getattr(parallel, "_is_initialized", True))
    except ImportError:
        started = False
    return "spawn" if started else "fork"


def side_by_side(calls):
    """Run independent calls ``(func, args)`` (figures drawn from saved files) at once:
    every call but the first in a forked process of its own when forking is safe
    (:func:`_start_method`), else one after another; their results in order.  An error
    in any call is raised here, after every call has ended."""
    if len(calls) < 2 or _start_method() != "fork":
        return [func(*args) for func, args in calls]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(len(calls) - 1, mp_context=ctx) as pool:
        futures = [pool.submit(func, *args) for func, args in calls[1:]]
        first = calls[0][0](*calls[0][1])
        return [first] + [f.result() for f in futures]


def _compute(tasks, sched, kw, progress):
    import contextlib

    import dask
    from dask.diagnostics import ProgressBar

    # a bar on stderr (stdout carries the table), and none in a log file (noise)
    bar = ProgressBar(minimum=1.0, out=sys.stderr, dt=0.1) \
        if progress and sys.stderr.isatty() else contextlib.nullcontext()
    with bar:
        return list(dask.compute(*tasks, scheduler=sched, **kw))


def compute_chunks(func, jobs, *, scheduler=None, progress=True):
    """Run ``func(**job)`` for every job through dask and return the results in order.

    ``scheduler=None`` uses dask's local threaded scheduler (no set-up);
    ``"tcp://host:port"`` (or a ``distributed.Client``) runs on an existing
    dask.distributed cluster.  The same jobs give the same results either way.  Each job
    runs under :class:`SharedCores`: the jobs running at once on a machine share its
    cores (workers × solver threads ≤ cores).

    Examples
    --------
    >>> compute_chunks(lambda x: x * 2, [{"x": 1}, {"x": 2}], progress=False)
    [2, 4]
    """
    import dask

    if scheduler is None or scheduler in LOCAL_SCHEDULERS:
        sched = scheduler or "threads"
        slots = 1 if sched == "sync" else local_workers()
        tasks = [dask.delayed(SharedCores(func, slots))(**job) for job in jobs]
        if sched != "processes":
            return _compute(tasks, sched, {}, progress)
        # one task per hand-out: dask's process pool otherwise batches 6 ready tasks into
        # one submission, and a map of two to six tasks ran on one worker (one core)
        with dask.config.set({"multiprocessing.context": _start_method()}):
            return _compute(tasks, sched, {"chunksize": 1}, progress)
    from distributed import Client

    def _tasks(client):
        slots = {}
        for w in client.scheduler_info()["workers"].values():
            slots[w["host"]] = slots.get(w["host"], 0) + int(w["nthreads"])
        return [dask.delayed(SharedCores(func, slots))(**job) for job in jobs]

    if isinstance(scheduler, Client):
        tasks = _tasks(scheduler)
        futures = scheduler.compute(tasks)
        if progress:
            from distributed import progress as dprogress
            dprogress(futures)
        return scheduler.gather(futures)
    with connect(scheduler) as client:
        futures = client.compute(_tasks(client))
        if progress:
            from distributed import progress as dprogress
            dprogress(futures)
        return client.gather(futures)


def print_table(rows, headers):
    """Print a small fixed-width table.

    Examples
    --------
    >>> print_table([[1.3, 0.19]], ["h/dp", "eps_c"])
    h/dp  eps_c
     1.3   0.19
    """
    cells = [[f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v) for v in r]
             for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]
    print("  ".join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in
                    enumerate(zip(headers, widths))).rstrip())
    for r in cells:
        print("  ".join(c.rjust(w) for c, w in zip(r, widths)))


def cli(main, prog):
    """Run a study's ``main`` as a command: bad input that only shows once the work is set
    up (a ``ValueError`` naming the value, a missing input file) ends in one line on
    stderr and exit code 2, as the argument checks do, never a traceback."""
    try:
        return main(sys.argv[1:])
    except (ValueError, FileNotFoundError) as exc:
        text = " ".join(str(exc).split())
        print(f"{prog}: error: {text}", file=sys.stderr)
        raise SystemExit(2) from None
