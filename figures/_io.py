"""Reading saved data and writing figures, shared by every figure module.

Figures only read saved data (netCDF through xarray's scipy engine) and write their
images atomically (:func:`dispersion.io.atomic_savefig`).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import xarray as xr

from dispersion.io import atomic_savefig

__all__ = ["load", "save"]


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


def save(fig, path, **kwargs) -> Path:
    """Write ``fig`` to ``path`` atomically, close it, return the path."""
    out = atomic_savefig(fig, Path(path), **kwargs)
    plt.close(fig)
    return Path(out)
