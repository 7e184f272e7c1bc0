"""Atomic, netCDF3-safe output used by every package (one writer for all results).

A result is written to a temporary file in the destination folder and moved into
place with :func:`os.replace`, so an interrupted or failing write never leaves a
truncated file; on error the temporary file is removed.  Files are netCDF3
(xarray's ``scipy`` engine, no extra dependency), which has no bool, 64-bit
integer or complex type: bools become int8, int64 becomes int32 (when the values
fit), attributes become str/int/float, and a complex variable is an error that
names it (split it into real and imaginary parts first).
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = ["atomic_savefig", "atomic_to_netcdf", "encodable", "netcdf_safe"]


def netcdf_safe(value):
    """An attribute value in a netCDF3-safe type (bool → int, None → "", other → str).

    Examples
    --------
    >>> netcdf_safe(True), netcdf_safe(None), netcdf_safe((1, 2)).tolist()
    (1, '', [1, 2])
    """
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, np.integer)):
        return int(np.int32(value)) if abs(int(value)) < 2**31 else float(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str):
        return value
    if value is None:
        return ""
    if isinstance(value, (tuple, list, np.ndarray)):
        arr = np.asarray(value)
        if arr.dtype.kind in "iub":
            return arr.astype(np.int32)
        if arr.dtype.kind == "f":
            return arr.astype(float)
        return str(list(value))
    return str(value)


def encodable(ds: xr.Dataset) -> xr.Dataset:
    """A copy of ``ds`` that netCDF3 can store (see the module docstring).

    Examples
    --------
    >>> encodable(xr.Dataset({"a": ("x", [True, False])})).a.dtype
    dtype('int8')
    """
    ds = ds.copy()
    for name, var in list(ds.variables.items()):
        if var.dtype.kind == "c":
            raise ValueError(f"variable {name!r} is complex; netCDF3 cannot store it — save "
                             "its .real and .imag as two variables")
        if var.dtype == bool:
            ds[name] = var.astype(np.int8)
        elif var.dtype == np.int64 or var.dtype == np.uint64:
            if var.size and np.abs(var.values).max() >= 2**31:
                raise ValueError(f"variable {name!r} has integers beyond int32")
            ds[name] = var.astype(np.int32)
        elif var.dtype.kind == "U" or var.dtype == object:
            ds[name] = var.astype(str)
        ds[name].attrs = {k: netcdf_safe(v) for k, v in var.attrs.items()}
    ds.attrs = {k: netcdf_safe(v) for k, v in ds.attrs.items()}
    return ds


def _replace_atomically(write, path: Path, suffix: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)            # mkstemp makes 0600; use the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise
    return path


def atomic_to_netcdf(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to ``path`` (netCDF3) atomically; return the path.

    Examples
    --------
    >>> p = atomic_to_netcdf(xr.Dataset({"a": ("x", [True, False])}),
    ...                      Path(tempfile.mkdtemp()) / "a.nc")
    >>> xr.open_dataset(p, engine="scipy").a.values.tolist()
    [1, 0]
    """
    enc = encodable(ds)
    return _replace_atomically(lambda tmp: enc.to_netcdf(tmp, engine="scipy"), Path(path),
                               ".tmp")


def atomic_savefig(fig, path, *, dpi=120) -> Path:
    """Save a matplotlib figure atomically; return the path.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> atomic_savefig(plt.figure(), Path(tempfile.mkdtemp()) / "f.png").exists()
    True
    """
    path = Path(path)
    return _replace_atomically(lambda tmp: fig.savefig(tmp, dpi=dpi, format=path.suffix[1:]),
                               path, path.suffix)
