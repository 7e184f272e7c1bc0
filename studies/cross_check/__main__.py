"""``python -m studies.cross_check``: see :mod:`studies.cross_check`."""
from .._common import cli
from .cli import main

cli(main, "python -m studies.cross_check")
