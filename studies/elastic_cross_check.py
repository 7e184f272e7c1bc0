"""Study alias: the elastic group of the cross-check (full set ≈ 141 s in one process).

``python -m studies.elastic_cross_check [--set full|quick] [options]`` is
``python -m studies.cross_check --groups elastic [--table full|quick] [options]``, writing
``elastic_cross_check.nc`` and ``elastic_cross_check.png`` to ``--out`` (default
``out/elastic_cross_check/``).  The cases, runs and analysis are
:mod:`studies.cross_check.elastic`, re-exported here.
"""
from __future__ import annotations

import sys

from .cross_check import cli
from .cross_check.elastic import *  # noqa: F403 (the alias re-exports the group's names)
from .cross_check.elastic import __all__ as _names

__all__ = ["SMOKE", "main", *_names]

#: A tiny run for the smoke test of every study.
SMOKE = ["--set", "quick", "--max-cases", "1", "--scheduler", "sync", "--quiet"]


def main(argv=None):
    """Command line: ``--set`` is the cross-check's ``--table`` (default ``full``), the
    group is ``elastic`` and ``--out`` defaults to ``out/elastic_cross_check``; every other
    option is the cross-check's (``python -m studies.cross_check --help``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    args = ["--table" if a == "--set" else
            "--table=" + a[len("--set="):] if a.startswith("--set=") else a for a in args]
    if not any(a == "--table" or a.startswith("--table=") for a in args):
        args = ["--table", "full"] + args
    if not any(a == "--out" or a.startswith("--out=") for a in args):
        args = ["--out", "out/elastic_cross_check"] + args
    return cli.main(["--groups", "elastic"] + args)


if __name__ == "__main__":
    from ._common import cli as _run

    _run(main, "python -m studies.elastic_cross_check")
