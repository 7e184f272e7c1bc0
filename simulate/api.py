"""Running a scene: :func:`run` (Python) and atomic netCDF output."""
from __future__ import annotations

import dataclasses

import xarray as xr

from dispersion.checks import check_flag
from dispersion.io import atomic_to_netcdf, check_writable, describe, param_attrs

from .scenes import get_scene, make_params
from .solver import SimulationError, integrate
from .vtk import check_available as check_vtk
from .vtk import write_vtk

__all__ = ["params_attrs", "run", "write_netcdf"]


def params_attrs(params) -> dict:
    """Scene parameters as netCDF-safe attrs ``param_<name>`` (:func:`dispersion.io.param_attrs`)."""
    return param_attrs(dataclasses.asdict(params))


def _describe(ds, scene, mod):
    """Units, long names, title, source, version (:func:`dispersion.io.describe`); units
    in the scene's ``UNIT_SYSTEM`` ("reduced": dp = rho0 = c0 = 1, else its own)."""
    doc = (mod.__doc__ or scene).strip().splitlines()[0]
    return describe(ds, title=f"{scene}: {doc.removeprefix('Scene: ')}",
                    source=f"tensile simulate.run({scene!r})",
                    system=getattr(mod, "UNIT_SYSTEM", "scene"))


def write_netcdf(ds: xr.Dataset, path) -> None:
    """Write ``ds`` to ``path`` atomically (netCDF3; see :mod:`dispersion.io`)."""
    atomic_to_netcdf(ds, path)


def run(scene, *, out=None, progress=True, threads=None, vtk=False, **params) -> xr.Dataset:
    """Run a scene with parameter overrides; return (and optionally save) its Dataset.

    Parameters
    ----------
    scene : str
        A scene name (:data:`simulate.scenes.SCENES`: ``disk``, ``expansion_1d``,
        ``lattice_mode`` …).
    out : path, optional
        netCDF file to write (atomically; missing parent folders are created, and a
        path that cannot be written is a ValueError before any work); on a stopped run
        the partial Dataset is written before :class:`SimulationError` is raised.
    progress : bool
        Progress bar on stderr (only when stderr is a terminal).
    threads : int, optional
        Threads of the compiled pair loops (default: the cores other processes leave free,
        looked at every half-second; ``$SIMULATE_THREADS`` overrides).
    vtk : bool
        Also write the snapshots for ParaView beside ``out`` (``NAME.pvd`` and
        ``NAME_vtk/*.vtu``, :mod:`simulate.vtk`; needs ``out`` and meshio, both checked
        before any work).
    **params
        Fields of the scene's ``Params``; unknown names raise ValueError.  ``physics=`` (a
        :class:`dispersion.Physics`) sets every field it names, as the engine takes it
        (:func:`simulate.scenes.make_params`): ``run("lattice_mode", physics=solid)`` runs
        the physics that ``dispersion.omega2(k, physics=solid)`` predicts.

    Examples
    --------
    >>> ds = run("expansion_1d", half_length=1.0, t_end=0.05, progress=False)
    >>> ds.attrs["scene"], ds.x.dims
    ('expansion_1d', ('time', 'particle'))
    """
    mod = get_scene(scene)
    p = make_params(mod, **params)
    if hasattr(mod, "validate"):
        mod.validate(p)                                     # the scene's own checks, first
    vtk = check_flag("vtk", vtk)
    if out is not None:
        check_writable(out, kind="file", name="out")       # before any work
    if vtk:
        if out is None:
            raise ValueError("vtk=True needs out (the .pvd and .vtu files go beside it)")
        check_vtk()
    built = mod.build(p)
    attrs = {"scene": scene, **params_attrs(p), **built.attrs}
    try:
        ds = integrate(built.model, built.state, diagnostics=built.diagnostics,
                       progress=progress, label=scene, threads=threads, **built.run)
    except SimulationError as err:
        ds = err.dataset
        ds.attrs.update(attrs)
        err.dataset = ds = _describe(ds, scene, mod)
        if out is not None:
            write_netcdf(ds, out)
            if vtk:
                write_vtk(ds, out)
        raise
    if built.finish is not None:
        ds = built.finish(ds)
    ds.attrs.update(attrs)
    ds = _describe(ds, scene, mod)
    if out is not None:
        write_netcdf(ds, out)
        if vtk:
            write_vtk(ds, out)
    return ds
