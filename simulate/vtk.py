"""Particle output for ParaView: one VTU file per snapshot (through meshio) and a .pvd index.

``python -m simulate SCENE --out run.nc --vtk`` writes, beside ``run.nc``, the folder
``run_vtk/`` with ``run_0000.vtu``, ``run_0001.vtu`` … (the particles as VTK vertices,
every per-particle field as point data) and ``run.pvd``, the ParaView collection that lists
every snapshot with its time (open the .pvd in ParaView to get the time series).

Points are 3-vectors (a 1D or 2D run is padded with zeros); a vector field becomes a
3-component array, a d×d tensor a 9-component one (row-major, padded with zeros), a
per-particle scalar a plain array.  Fields that do not change (mass, kind) are repeated in
every file.  meshio is an optional dependency (``pip install "tensile[vtk]"``): without it
:func:`check_available` raises a ValueError saying so, before any work.  Every file is
written to a temporary name and moved into place, like the netCDF output.
"""
from __future__ import annotations

import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["check_available", "vtk_paths", "write_vtk"]


def check_available():
    """ValueError unless meshio can be imported (the ``vtk`` extra)."""
    if importlib.util.find_spec("meshio") is None:
        raise ValueError('--vtk needs the meshio package: pip install "tensile[vtk]" '
                         "(or pip install meshio)")


def vtk_paths(out):
    """The .pvd index and the folder of the .vtu files for the netCDF file ``out``.

    Examples
    --------
    >>> [str(p) for p in vtk_paths("runs/disk.nc")]
    ['runs/disk.pvd', 'runs/disk_vtk']
    """
    out = Path(out)
    return out.with_suffix(".pvd"), out.with_name(out.stem + "_vtk")


def _pad(a, width):
    """(N, k) → (N, width) with zero columns."""
    a = a.reshape(a.shape[0], -1)
    if a.shape[1] < width:
        a = np.concatenate([a, np.zeros((a.shape[0], width - a.shape[1]))], axis=1)
    return a


def _point_data(ds, k):
    """The per-particle fields of snapshot ``k`` as meshio point data."""
    data = {}
    for name, var in ds.data_vars.items():
        if "particle" not in var.dims or name == "x" or var.dtype.kind not in "fiub":
            continue
        v = var.isel(time=k) if "time" in var.dims else var
        v = v.transpose("particle", ...)
        a = np.asarray(v.values, dtype=float)
        if a.ndim == 1:
            data[name] = a
        elif set(v.dims[1:]) == {"dim"}:
            data[name] = _pad(a, 3)
        elif set(v.dims[1:]) == {"dim", "dim2"}:
            d = a.shape[1]
            full = np.zeros((a.shape[0], 3, 3))
            full[:, :d, :d] = a
            data[name] = full.reshape(a.shape[0], 9)
        else:
            data[name] = a.reshape(a.shape[0], -1)
    return data


def _replace_atomically(write, path):
    """Atomic write with the mode the user's umask gives (one writer for every output:
    :mod:`dispersion.io`; a bare temporary file would stay 0600)."""
    from dispersion.io import _replace_atomically as replace

    path = Path(path)
    replace(write, path, path.suffix)


def write_vtk(ds, out):
    """Write the snapshots of a simulation Dataset as VTU files and a .pvd index.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`simulate.run` result (``x`` on ``time``, ``particle``[, ``dim``]).
    out : path
        The run's netCDF path; the files go beside it (:func:`vtk_paths`).

    Returns
    -------
    pathlib.Path
        The .pvd file.
    """
    import meshio

    pvd, folder = vtk_paths(out)
    folder.mkdir(parents=True, exist_ok=True)
    x = ds.x.transpose("time", "particle", ...).values
    x = x.reshape(x.shape[0], x.shape[1], -1)
    n = x.shape[1]
    cells = [("vertex", np.arange(n).reshape(-1, 1))]
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    stem = Path(out).stem
    for k, t in enumerate(np.asarray(ds.time.values, dtype=float)):
        name = f"{stem}_{k:04d}.vtu"
        mesh = meshio.Mesh(_pad(x[k], 3), cells, point_data=_point_data(ds, k))
        _replace_atomically(lambda p, m=mesh: meshio.write(p, m, file_format="vtu"),
                            folder / name)
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0",
                      file=f"{folder.name}/{name}")
    ET.indent(root)
    _replace_atomically(lambda p: ET.ElementTree(root).write(p, xml_declaration=True,
                                                             encoding="utf-8"), pvd)
    return pvd
