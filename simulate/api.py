"""Running a scene: :func:`run` (Python) and atomic netCDF output."""
from __future__ import annotations

import dataclasses
import os
import tempfile

import numpy as np
import xarray as xr

from .scenes import get_scene, make_params
from .solver import SimulationError, integrate, netcdf_safe

__all__ = ["run", "write_netcdf", "params_attrs"]


def params_attrs(params) -> dict:
    """Scene parameters as netCDF-safe attrs (``param.<name>``)."""
    return {f"param.{k}": netcdf_safe(v) for k, v in dataclasses.asdict(params).items()}


def write_netcdf(ds: xr.Dataset, path) -> None:
    """Write ``ds`` to ``path`` atomically (temp file in the same directory, then os.replace).

    netCDF3 via scipy: bools are stored as int, 64-bit ints as int32.
    """
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    ds = ds.copy()
    for k, v in list(ds.variables.items()):
        if v.dtype.kind == "b" or v.dtype == np.int64:
            ds[k] = v.astype(np.int32)
        if v.dtype.kind == "c":
            raise ValueError(f"variable {k!r} is complex; netCDF3 cannot store it")
    ds.attrs = {k: netcdf_safe(v) for k, v in ds.attrs.items()}
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".nc")
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="scipy")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def run(scene, *, out=None, progress=True, **params) -> xr.Dataset:
    """Run a scene with parameter overrides; return (and optionally save) its Dataset.

    Parameters
    ----------
    scene : str
        ``lattice_mode``, ``disk`` or ``expansion_1d``.
    out : path, optional
        netCDF file to write (atomically); on a stopped run the partial Dataset is
        written before :class:`SimulationError` is raised.
    progress : bool
        Progress bar on stderr.
    **params
        Fields of the scene's ``Params``; unknown names raise ValueError.

    Examples
    --------
    >>> ds = run("expansion_1d", half_length=1.0, t_end=0.05, progress=False)
    >>> ds.attrs["scene"], ds.x.dims
    ('expansion_1d', ('time', 'particle'))
    """
    mod = get_scene(scene)
    p = make_params(mod, **params)
    built = mod.build(p)
    attrs = {"scene": scene, **params_attrs(p), **built.attrs}
    try:
        ds = integrate(built.model, built.state, diagnostics=built.diagnostics,
                       progress=progress, label=scene, **built.run)
    except SimulationError as err:
        ds = err.dataset
        ds.attrs.update(attrs)
        if out is not None:
            write_netcdf(ds, out)
        raise
    if built.finish is not None:
        ds = built.finish(ds)
    ds.attrs.update(attrs)
    if out is not None:
        write_netcdf(ds, out)
    return ds
