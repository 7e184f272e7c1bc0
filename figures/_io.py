"""Reading saved data and writing figures, shared by every figure module.

Figures only read saved data (netCDF through xarray's scipy engine) and write their
images atomically (:func:`dispersion.io.atomic_savefig`).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import xarray as xr

from dispersion.io import PARAM_PREFIX, atomic_savefig

__all__ = ["fmt", "load", "param", "save"]


def load(src) -> xr.Dataset:
    """A Dataset from a Dataset (returned as is) or a netCDF path (read into memory).

    Examples
    --------
    >>> ds = xr.Dataset({"a": ("x", [1.0])})
    >>> load(ds) is ds
    True
    """
    if isinstance(src, xr.Dataset):
        return src
    with xr.open_dataset(src, engine="scipy") as ds:
        return ds.load()


def param(ds, name, default=None):
    """The run parameter ``name`` of ``ds``: ``param_<name>`` as the files store it
    (:data:`dispersion.io.PARAM_PREFIX`), else the bare attribute a Dataset has before it
    is written, else ``default``.  The one place a figure reads a parameter.

    Examples
    --------
    >>> param(xr.Dataset(attrs={"param_kernel": "wendland_c2"}), "kernel")
    'wendland_c2'
    >>> param(xr.Dataset(attrs={"kernel": "cubic_spline"}), "kernel")
    'cubic_spline'
    >>> param(xr.Dataset(), "h_mode", "fixed")
    'fixed'
    """
    attrs = ds.attrs
    if PARAM_PREFIX + name in attrs:
        return attrs[PARAM_PREFIX + name]
    return attrs.get(name, default)


def fmt(value, spec="g", missing="not measured"):
    """``value`` formatted with ``spec``, or ``missing`` where it is None, NaN or empty —
    so a figure's text never reads "nan" or "None".

    Examples
    --------
    >>> fmt(0.01234, ".3f"), fmt(float("nan"), ".3f"), fmt(None, missing="none")
    ('0.012', 'not measured', 'none')
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        return missing if value is None or value == "" else str(value)
    return missing if v != v else format(v, spec)


def save(fig, path, **kwargs) -> Path:
    """Write ``fig`` to ``path`` atomically, close it, return the path."""
    out = atomic_savefig(fig, Path(path), **kwargs)
    plt.close(fig)
    return Path(out)
