"""Figures drawn only from saved data (netCDF files written by ``studies`` and ``simulate``).

``figures`` imports dispersion, xarray and matplotlib — never ``studies`` or ``simulate``
(``tests/test_layering.py`` checks it, doctest examples included; the doctests draw the
stand-ins of :mod:`figures._examples`).
"""
