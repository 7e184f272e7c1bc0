"""Parameter studies: ``python -m studies.NAME [--out DIR] [--help]`` computes and saves
self-describing netCDF files and their figures (``figures`` draws them from the files).

Each study is a module (or package) with ``main(argv)`` and a tiny ``SMOKE`` argument list;
``tests/test_studies_smoke.py`` finds and runs every one.  Shared command-line, dask and
output helpers: :mod:`studies._common`.
"""
