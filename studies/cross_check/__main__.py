"""``python -m studies.cross_check``: see :mod:`studies.cross_check`."""
from .cli import main

main()
