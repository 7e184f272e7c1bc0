"""Results files of the benchmarks: written atomically, each with the command that made it.

Every benchmark that saves its numbers writes one JSON object under ``benchmarks/results/``
through :func:`write_atomic`, with :func:`command` as its ``"command"`` key, so that the
performance page (``python -m benchmarks.report``) can print each number beside the
command that produced it.
"""
from __future__ import annotations

import json
import os
import shlex
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS_DIR = os.path.join(HERE, "benchmarks", "results")


def command(module, argv=None):
    """The command line of this run, as a user would type it from the project root.

    Examples
    --------
    >>> command("benchmarks.bench_tank", ["--repeat", "1"])
    'python -m benchmarks.bench_tank --repeat 1'
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    return shlex.join(["python", "-m", module, *argv])


def write_atomic(path, obj):
    """Write ``obj`` as indented JSON to ``path`` (a temporary file, then renamed)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=1)
            f.write("\n")
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def load_average():
    """The 1-minute load average (NaN where the system has none)."""
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")
