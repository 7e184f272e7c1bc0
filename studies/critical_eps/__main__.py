"""``python -m studies.critical_eps``: see :mod:`studies.critical_eps`."""
from .._common import cli
from . import main

cli(main, "python -m studies.critical_eps")
