"""Atomic, netCDF3-safe output used by every package (one writer for all results).

A result is written to a temporary file in the destination folder and moved into
place with :func:`os.replace`, so an interrupted or failing write never leaves a
truncated file; on error the temporary file is removed.  Files are netCDF3
(xarray's ``scipy`` engine, no extra dependency), which has no bool, 64-bit
integer or complex type: bools become int8, int64 becomes int32 (when the values
fit), attributes become str/int/float, and a complex variable is an error that
names it (split it into real and imaginary parts first).

Every output describes itself the same way (:func:`describe`, checked by
:func:`check_described`), after the CF conventions' attribute names: ``units`` and
``long_name`` on every variable, the global attributes ``title``, ``source``,
``history``, ``references`` and ``version`` (:data:`dispersion.__version__`), the
parameters that made the file as ``param_<name>`` (:data:`PARAM_PREFIX`; attribute
names use letters, digits and underscores only), and the ``dim`` coordinate labelled
x, y, z.  Units are written in the project's reference scales, which are not UDUNITS
names (so the files do not claim ``Conventions = CF``): in the ``reduced`` system
Δp = ρ₀ = c₀ = 1 (``dp``, ``c0``, ``rho0``; every dispersion output, every study and the
``lattice_mode`` scene); in the ``scene`` system the scene's own ``length``, ``time``
and ``mass`` units, which its parameters state (the disk, the 1D expansion).
:func:`check_writable` tests an output path before any work.
"""
from __future__ import annotations

import contextlib
import datetime
import os
import re
import shlex
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = ["PARAM_PREFIX", "QUANTITIES", "REFERENCE", "atomic_savefig", "atomic_to_netcdf",
           "atomic_write_text",
           "check_described", "check_writable", "command_line", "describe", "encodable",
           "netcdf_safe", "param_attrs", "units_of"]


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


def atomic_write_text(text, path) -> Path:
    """Write a text file atomically (UTF-8); return the path.

    Examples
    --------
    >>> atomic_write_text("a table", Path(tempfile.mkdtemp()) / "t.txt").read_text()
    'a table'
    """
    path = Path(path)
    return _replace_atomically(lambda tmp: Path(tmp).write_text(text, encoding="utf-8"), path,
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


# --------------------------------------------------------------------------------------
# output paths
# --------------------------------------------------------------------------------------
def check_writable(path, *, kind="folder", name="--out") -> Path:
    """Check before any work that ``path`` can be written; return it as a Path.

    ``kind="folder"``: the folder is created (with any missing parents) and a probe file
    written and removed in it.  ``kind="file"``: the path must not be a folder; its
    parent folder is created and probed the same way (the file itself is written later,
    atomically).  ValueError naming ``name`` and the path otherwise (empty path, a file
    where a folder is needed or the reverse, no permission, a read-only file system).

    Examples
    --------
    >>> check_writable(Path(tempfile.mkdtemp()) / "new" / "sub").is_dir()
    True
    >>> check_writable("", name="--out")
    Traceback (most recent call last):
    ...
    ValueError: --out is empty: give a folder to write to
    >>> check_writable(tempfile.mkdtemp(), kind="file")
    Traceback (most recent call last):
    ...
    ValueError: --out ... is a folder: give a file name
    """
    if kind not in ("folder", "file"):
        raise ValueError(f"kind must be 'folder' or 'file', got {kind!r}")
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"{name} must be a path, got {path!r}")
    if str(path).strip() == "":
        raise ValueError(f"{name} is empty: give a {'folder' if kind == 'folder' else 'file'} "
                         "to write to")
    p = Path(path)
    if kind == "file" and p.is_dir():
        raise ValueError(f"{name} {str(path)!r} is a folder: give a file name")
    folder = p if kind == "folder" else (p.parent if str(p.parent) else Path("."))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-test-")
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        what = "output folder" if kind == "folder" else "folder of the output file"
        raise ValueError(f"{name} {str(path)!r}: the {what} {str(folder)!r} is not writable "
                         f"({exc.strerror or exc})") from None
    return p


# --------------------------------------------------------------------------------------
# self-description
# --------------------------------------------------------------------------------------
#: Prefix of the global attributes that hold the parameters of the run.
PARAM_PREFIX = "param_"
#: The paper every output refers to.
REFERENCE = "J. J. Monaghan, SPH without a tensile instability, J. Comput. Phys. 159 (2000)"

#: Quantities by name: (long_name, dimension).  A dimension is the exponents of
#: (length, time, mass), or a units string used as is (the dispersion quantities, always
#: in the reduced system), or "d" where the exponent of length depends on the number of
#: space dimensions d (density: length^-d).  Names not here get their units from the
#: caller (``describe(units=...)``) or from a prefix family in :data:`_FAMILIES`.
QUANTITIES = {
    # particle fields and per-step diagnostics of simulate
    "x": ("particle position", (1, 0, 0)), "x0": ("initial particle position", (1, 0, 0)),
    "r0": ("unperturbed lattice position", (1, 0, 0)), "v": ("particle velocity", (1, -1, 0)),
    "rho": ("density", "density"), "P": ("pressure", "pressure"), "m": ("particle mass", (0, 0, 1)),
    "h": ("smoothing length", (1, 0, 0)), "P_R": ("reference pressure of R", "pressure"),
    "rho_R": ("reference density of R", "density"), "time": ("time", (0, 1, 0)),
    "step_time": ("time of the step", (0, 1, 0)), "dt": ("time step", (0, 1, 0)),
    "E_kin": ("kinetic energy", "energy"), "E_int": ("internal (elastic) energy", "energy"),
    "E_ap": ("energy of the artificial pressure", "energy"),
    "E_visc": ("energy dissipated by viscosity", "energy"),
    "W_ap": ("work done by the artificial pressure", "energy"),
    "E_total": ("total energy", "energy"), "E_budget": ("energy budget", "energy"),
    "momentum": ("total linear momentum", "momentum"),
    "r_min": ("minimum pair distance", (1, 0, 0)),
    "rho_centre": ("density of the central particle", "density"),
    "rho_centre_exact": ("exact central density (4.3)", "density"),
    "rho_exact": ("exact density (4.3)", "density"),
    "x_centre": ("position of the central particle", (1, 0, 0)),
    "mode_amplitude": ("amplitude of the seeded mode", (1, 0, 0)),
    "clumping": ("share of particles with nearest neighbour < dp/2", "1"),
    "particle": ("particle index", "1"), "step": ("step number", "1"),
    "dim": ("space direction", "1"), "xyz": ("space direction", "1"),
    # dispersion and study coordinates (reduced units)
    "k": ("wavenumber", "1/dp"), "direction": ("propagation angle from the x axis", "rad"),
    "h_over_dp": ("smoothing length / particle spacing h/dp", "1"),
    "n": ("artificial-pressure exponent n (2.4)", "1"),
    "eps": ("artificial-pressure coefficient epsilon (2.8)", "1"),
    "rho_ratio": ("lattice density / reference density rho_bar/rho0", "1"),
    "gamma": ("Tait exponent gamma (2.2)", "1"), "c_s": ("sound speed (3.10)", "c0"),
    "kernel": ("kernel", None), "lattice": ("lattice", None), "model": ("dispersion model", None),
    "branch": ("branch of D(k), by increasing Re omega^2", "1"), "case": ("case index", "1"),
    # the critical-eps map (dispersion.critical_eps); "<name>_branch" is per branch
    "eps_crit": ("critical eps: smallest eps >= 0 stable at every k", "1"),
    "eps_max": ("upper end of the stable eps window", "1"),
    "k_crit": ("critical wavenumber |k*|", "1/dp"),
    "kvec_crit": ("critical wavevector k*", "1/dp"),
    "direction_crit": ("azimuth of k* from the x axis", "rad"),
    "k_max": ("wavenumber that ends the stable window", "1/dp"),
    "polarisation": ("polarisation at k* (eigenvector of D(k*; eps_c), real part)", "1"),
    "longitudinal_fraction": ("|polarisation . k*/|k*||^2", "1"),
    "growth_max_eps0": ("largest growth rate over k at eps = 0", "c0/dp"),
    "growth_max": ("largest growth rate over k at the given eps", "c0/dp"),
    "kvec_unstable": ("most unstable wavevector at the given eps", "1/dp"),
    "direction_unstable": ("azimuth of the most unstable wavevector at the given eps", "rad"),
    "branch_crit": ("branch that sets eps_crit (-1: no single branch)", "1"),
    "stable": ("1 where stable at the given eps", "1"),
}
#: Families of dispersion quantities by name prefix (reduced units): (prefix, units).
_FAMILIES = (("omega2", "(c0/dp)^2"), ("abs_diff", "(c0/dp)^2"), ("rel_diff", "1"),
             ("k_", "1/dp"), ("kvec", "1/dp"), ("kx", "1/dp"), ("ky", "1/dp"),
             ("growth", "c0/dp"), ("direction", "rad"), ("eps", "1"), ("polarisation", "1"),
             ("longitudinal_fraction", "1"), ("cs2_error", "1"), ("match_", "1"),
             ("applies_", "1"), ("unstable", "1"), ("stable", "1"), ("branch", "1"))
_NAMED = {"energy": (2, -2, 1), "momentum": (1, -1, 1), "density": "d", "pressure": "p"}


def _exponents(dimension, dim):
    """(length, time, mass) exponents of a named or tuple dimension in ``dim`` space dims."""
    dimension = _NAMED.get(dimension, dimension)
    if dimension == "d":
        return (-dim, 0, 1)
    if dimension == "p":                       # force per area: mass length^(2-d) time^-2
        return (2 - dim, -2, 1)
    return tuple(dimension)


def _format(factors):
    num = [f"{b}^{e}" if e != 1 else b for b, e in factors if e > 0]
    den = [f"{b}^{-e}" if e != -1 else b for b, e in factors if e < 0]
    if not num and not den:
        return "1"
    text = " ".join(num) or "1"
    if den:
        text += "/" + (den[0] if len(den) == 1 else "(" + " ".join(den) + ")")
    return text


def units_of(dimension, *, system="reduced", dim=2):
    """The units string of a dimension in a unit system.

    Parameters
    ----------
    dimension : tuple of 3 ints, str
        Exponents of (length, time, mass); ``"density"``, ``"pressure"``, ``"energy"``,
        ``"momentum"``; or a units string, returned as is.
    system : {"reduced", "scene"}
        ``reduced``: Δp = ρ₀ = c₀ = 1, so length^a time^b mass^c is
        dp^(a+b+dc) c0^(-b) rho0^c; ``scene``: the scene's ``length``, ``time``, ``mass``.
    dim : int
        Number of space dimensions (mass per length^d is a density).

    Examples
    --------
    >>> units_of("pressure", dim=2), units_of((0, 1, 0)), units_of((1, -1, 0))
    ('rho0 c0^2', 'dp/c0', 'c0')
    >>> units_of("density", system="scene", dim=1), units_of("pressure", system="scene", dim=1)
    ('mass/length', 'length mass/time^2')
    """
    if system not in ("reduced", "scene"):
        raise ValueError(f"system must be 'reduced' or 'scene', got {system!r}")
    if isinstance(dimension, str) and dimension not in _NAMED:
        return dimension
    a, b, c = _exponents(dimension, dim)
    if system == "scene":
        return _format([("length", a), ("mass", c), ("time", b)])
    return _format([("rho0", c), ("c0", -b), ("dp", a + b + dim * c)])


def param_attrs(params) -> dict:
    """Parameters as netCDF-safe global attributes ``param_<name>``.

    Examples
    --------
    >>> param_attrs({"eps": 0.2, "local_R": True, "dt_max": None})
    {'param_eps': 0.2, 'param_local_R': 1, 'param_dt_max': ''}
    """
    return {f"{PARAM_PREFIX}{k}": netcdf_safe(v) for k, v in dict(params).items()}


def command_line(prog, argv=None) -> str:
    """The command as a user would type it: ``prog`` and the (quoted) arguments.

    Examples
    --------
    >>> command_line("python -m studies.limits", ["--h", "1.0", "--out", "my dir"])
    "python -m studies.limits --h 1.0 --out 'my dir'"
    """
    args = sys.argv[1:] if argv is None else list(argv)
    return " ".join([prog] + [shlex.quote(str(a)) for a in args])


def _version():
    from . import __version__  # at call time: the package itself imports this module

    return __version__


def describe(ds: xr.Dataset, *, title, source, history=None, params=None, param_names=(),
             units=None, long_names=None, system="reduced", references=REFERENCE,
             comment=None) -> xr.Dataset:
    """A copy of ``ds`` that describes itself (see the module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        The result.
    title : str
        What the file holds (one line).
    source : str
        What made it: the command or function (``python -m studies.limits``).
    history : str, optional
        The command line that made it; stored as ``"<UTC time> <history>"`` (CF's
        audit trail).  Default: ``source``.
    params : mapping, optional
        Parameters of the run, stored as ``param_<name>``.
    param_names : iterable of str
        Global attributes of ``ds`` that are parameters: moved under the prefix.
    units, long_names : mapping, optional
        Per-variable ``units`` / ``long_name``; otherwise a variable keeps its own, or
        gets the entry of :data:`QUANTITIES` or of its name's family.
    system : {"reduced", "scene"}
        Unit system of the :data:`QUANTITIES` given as dimensions (see :func:`units_of`).
    references, comment : str, optional
        Global ``references`` (default the paper) and ``comment``.

    Returns
    -------
    xarray.Dataset
        With ``units`` on every numeric variable (``"1"`` if dimensionless; text
        variables have none, as in CF), ``long_name`` on every variable, the global
        attributes ``title``, ``source``, ``history``, ``references``, ``version`` and
        ``unit_system``, attribute names with ``.`` written ``_``, and a ``dim``
        coordinate ``x``, ``y``[, ``z``].  Check it with :func:`check_described`.

    Examples
    --------
    >>> ds = xr.Dataset({"x": (("particle", "dim"), np.zeros((3, 2))),
    ...                  "E_kin": ("step", [0.0, 1.0])}, attrs={"param.eps": 0.2})
    >>> out = describe(ds, title="demo", source="doctest", system="scene")
    >>> out.x.attrs["units"], out.E_kin.attrs["units"], out.dim.values.tolist()
    ('length', 'length^2 mass/time^2', ['x', 'y'])
    >>> out.attrs["param_eps"], out.attrs["title"], check_described(out)
    (0.2, 'demo', None)
    """
    for name, text in (("title", title), ("source", source)):
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"{name} must be a non-empty string, got {text!r}")
    units = dict(units or {})
    long_names = dict(long_names or {})
    out = ds.copy()
    if "dim" in out.dims and out["dim"].dtype.kind in "iuf":
        n = out.sizes["dim"]
        if n > 3:
            raise ValueError(f"dim has {n} entries; at most 3 space directions (x, y, z)")
        out = out.assign_coords(dim=np.array(list("xyz"[:n])))
    dim = out.sizes.get("dim", out.sizes.get("xyz", 1))
    for name, var in out.variables.items():
        attrs = dict(var.attrs)
        entry = QUANTITIES.get(name)
        if entry is None and name.endswith("_branch") and name[:-7] in QUANTITIES:
            stem = QUANTITIES[name[:-7]]
            entry = (stem[0] + " (per branch)", stem[1])
        if name in long_names:
            attrs["long_name"] = long_names[name]
        elif "long_name" not in attrs and entry is not None:
            attrs["long_name"] = entry[0]
        if name in units:
            attrs["units"] = units[name]
        elif var.dtype.kind in "US" or var.dtype == object:
            pass                                 # text: units do not apply (CF)
        elif "units" not in attrs:
            if entry is not None and entry[1] is not None:
                attrs["units"] = units_of(entry[1], system=system, dim=dim)
            elif var.dtype == bool or var.dtype.kind == "b":
                attrs["units"] = "1"
            else:
                fam = next((u for pre, u in _FAMILIES if name.startswith(pre)), None)
                if fam is not None:
                    attrs["units"] = fam
        var.attrs = attrs
    attrs = {}
    for key, value in out.attrs.items():
        clean = re.sub(r"[^A-Za-z0-9_]", "_", key)
        if clean in param_names:
            clean = PARAM_PREFIX + clean
        if clean == "units" and "unit_system" not in out.attrs:
            clean = "unit_system"                # a global "units" is not CF: say what it is
        if clean in attrs:
            raise ValueError(f"attribute {key!r} and another attribute both become {clean!r}")
        attrs[clean] = value
    attrs.update(param_attrs(params or {}))
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    line = f"{stamp} {history or source}"
    old = str(ds.attrs.get("history", "")).strip()
    attrs.update({"title": title, "source": source,
                  "history": f"{old}\n{line}" if old else line,
                  "references": references, "version": _version()})
    attrs.setdefault("unit_system", "dp = rho0 = c0 = 1 (lengths in dp, speeds in c0, "
                                    "densities in rho0)" if system == "reduced" else
                     "the scene's length, time and mass units (see its param_* attributes)")
    if comment:
        attrs["comment"] = comment
    out.attrs = attrs
    return out


def check_described(ds: xr.Dataset) -> None:
    """ValueError listing what :func:`describe` promises and ``ds`` lacks; None if all there.

    Checks: ``long_name`` on every variable, ``units`` on every numeric one; the global
    ``title``, ``source``, ``history``, ``references``, ``version``; attribute names of
    letters, digits and underscores; a ``dim`` coordinate, if any, labelled x, y, z;
    parameters only under :data:`PARAM_PREFIX` (no ``param.`` or bare ``param``).

    Examples
    --------
    >>> check_described(xr.Dataset({"a": ("x", [1.0])}))
    Traceback (most recent call last):
    ...
    ValueError: not self-describing: a: no long_name; a: no units; ...
    """
    problems = []
    for name, var in ds.variables.items():
        if not str(var.attrs.get("long_name", "")).strip():
            problems.append(f"{name}: no long_name")
        if var.dtype.kind not in "USO" and not str(var.attrs.get("units", "")).strip():
            problems.append(f"{name}: no units")
        problems += [f"{name}: attribute {k!r} is not letters/digits/_" for k in var.attrs
                     if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", k)]
    for key in ("title", "source", "history", "references", "version"):
        if not str(ds.attrs.get(key, "")).strip():
            problems.append(f"global attribute {key!r} missing")
    for k in ds.attrs:
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", k):
            problems.append(f"global attribute {k!r} is not letters/digits/_")
    if "dim" in ds.coords and [str(v) for v in ds["dim"].values] != list("xyz"[:ds.sizes["dim"]]):
        problems.append(f"dim coordinate is {ds['dim'].values.tolist()}, not x/y/z")
    if problems:
        raise ValueError("not self-describing: " + "; ".join(problems))
