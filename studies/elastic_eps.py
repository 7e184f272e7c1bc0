"""Study alias: the critical-ε study for a solid, ``python -m studies.critical_eps --solid`` (≈ 3 min on 2 cores).

``python -m studies.elastic_eps [options]`` runs :func:`studies.critical_eps.solid.main`
with its default output folder ``out/elastic_eps/``; the names of
:mod:`studies.critical_eps.solid` are re-exported here.
"""
from __future__ import annotations

from .critical_eps import solid
from .critical_eps.solid import *  # noqa: F403 (the alias re-exports the solid's names)
from .critical_eps.solid import __all__ as _names

__all__ = ["SMOKE", *_names]

SMOKE = solid.SMOKE


def main(argv=None):
    """Command line: :func:`studies.critical_eps.solid.main` as ``studies.elastic_eps``."""
    return solid.main(argv, prog="python -m studies.elastic_eps", name="elastic_eps")


if __name__ == "__main__":
    from ._common import cli as _run

    _run(main, "python -m studies.elastic_eps")
