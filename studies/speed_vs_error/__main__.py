"""``python -m studies.speed_vs_error``: see :mod:`studies.speed_vs_error`."""
from .._common import cli
from .cli import main

cli(main, "python -m studies.speed_vs_error")
