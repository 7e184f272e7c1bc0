"""Shared helpers of the studies: command line, output folder, atomic netCDF writes, dask chunks.

Every study uses them the same way::

    parser = argparse.ArgumentParser(...)
    add_common_args(parser, name="critical_eps")
    args = parser.parse_args(argv)
    out = output_dir(args.out)                 # checked writable before any work
    parts = compute_chunks(func, jobs, scheduler=args.scheduler, progress=not args.quiet)
    atomic_to_netcdf(ds, out / "critical_eps.nc")
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from dispersion.io import atomic_savefig, atomic_to_netcdf

__all__ = [
    "add_common_args",
    "atomic_savefig",
    "atomic_to_netcdf",
    "compute_chunks",
    "float_range",
    "output_dir",
    "print_table",
    "split",
]


def add_common_args(parser, *, name):
    """Add ``--out``, ``--scheduler`` and ``--quiet`` to an argparse parser.

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_common_args(p, name="demo")
    >>> p.parse_args([]).out
    'out/demo'
    """
    parser.add_argument("--out", default=f"out/{name}",
                        help=f"output folder (default out/{name}/)")
    parser.add_argument("--scheduler", default=None,
                        help="dask scheduler: omitted = local threads; tcp://host:port = an "
                             "existing dask.distributed cluster")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def output_dir(path) -> Path:
    """Create the output folder and check that it is writable; ValueError otherwise.

    Examples
    --------
    >>> import tempfile
    >>> output_dir(tempfile.mkdtemp()).is_dir()
    True
    """
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-test-")
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        raise ValueError(f"output folder {str(path)!r} is not writable: {exc}") from None
    return p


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


def compute_chunks(func, jobs, *, scheduler=None, progress=True):
    """Run ``func(**job)`` for every job through dask and return the results in order.

    ``scheduler=None`` uses dask's local threaded scheduler (no set-up);
    ``"tcp://host:port"`` (or a ``distributed.Client``) runs on an existing
    dask.distributed cluster.  The same jobs give the same results either way.

    Examples
    --------
    >>> compute_chunks(lambda x: x * 2, [{"x": 1}, {"x": 2}], progress=False)
    [2, 4]
    """
    import dask

    tasks = [dask.delayed(func)(**job) for job in jobs]
    if scheduler is None or scheduler in ("threads", "sync", "processes"):
        sched = scheduler or "threads"
        if progress:
            import sys

            from dask.diagnostics import ProgressBar

            # on stderr (stdout carries the table); redraw rarely when not a terminal
            with ProgressBar(minimum=1.0, out=sys.stderr,
                             dt=0.1 if sys.stderr.isatty() else 2.0):
                return list(dask.compute(*tasks, scheduler=sched))
        return list(dask.compute(*tasks, scheduler=sched))
    from distributed import Client

    if isinstance(scheduler, Client):
        futures = scheduler.compute(tasks)
        if progress:
            from distributed import progress as dprogress
            dprogress(futures)
        return scheduler.gather(futures)
    if not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"scheduler must be omitted or an address like tcp://host:port, "
                         f"got {scheduler!r}")
    with Client(scheduler) as client:
        futures = client.compute(tasks)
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
