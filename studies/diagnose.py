"""Is this particle configuration going to clump or crack, where and how fast (seconds)?

    python -m studies.diagnose FILE [--time T] [--eps 0.2] [--n-modes 10] [--out DIR]

Reads one snapshot, builds the linearised SPH equations about it
(:func:`dispersion.particle_modes`, frozen state) and prints whether it is stable and a
table of the fastest modes: growth Im ω (printed as a negative frequency when unstable, as
lattice-dynamics codes print imaginary frequencies), e-folding time in h/c₀ and in time
steps of the file's dt, centre, polarisation, wavelength and participation.  Writes
``DIR/diagnose.nc`` and ``DIR/diagnose.png`` (particles coloured by the fastest mode's
amplitude, arrows for its displacement).

Formats (by extension): ``.nc`` (this project's scene outputs: ``x`` (time, particle,
dim), ``m``, ``h``, ``rho``, ``S``; physics defaults from the ``param_*`` attributes, then
from the solver's term attributes such as ``eos_eos`` or ``stress_rate_mu``), ``.npz``
and ``.csv`` of plain arrays (``x``, ``y``[, ``z``], ``m``, ``h``, ``rho``; npz: ``x``
(N, d), optional ``S`` (N, d, d), ``box``, ``dp``, ``time``; csv: the stress as columns
``s00``, ``s01``, ``s11`` …), ``.vtu``/``.pvd`` (meshio: points and point data ``m``,
``h``, ``rho``, ``S`` with d² components), ``.h5``/``.hdf5`` (PySPH output through h5py:
``particles/<array>/arrays/<prop>``, the deviatoric stress as PySPH's ``s00``, ``s01``,
… ``s22``, time in ``solver_data``).  Object arrays are never unpickled.  A field that is
missing is asked for by name (``no 'm' in FILE: give --mass``).

**Smoothing.** h fixed per particle, or following the density (``--h-mode variable``, or a
solver output whose smoothing rule is ``variable``; continuity density, fluids only).

**Solids.** A snapshot with a deviatoric stress field ``S`` is diagnosed as the elastic
solid (4.6)–(4.14) with that frozen stress per particle (continuity density: ``rho`` is
needed); its shear modulus and EOS are asked for by name when the file does not give them
(``--mu``, ``--eos``: the solid's default would otherwise be a fluid's Tait EOS).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from dispersion.artificial_stress import STRESS_RULES
from dispersion.critical.eps_window import STABLE_TOL
from dispersion.eos import EOSES
from dispersion.physics import DENSITIES
from studies._common import atomic_savefig, fail, output_dir, print_table, save

FORMATS = (".nc", ".npz", ".csv", ".vtu", ".pvd", ".h5", ".hdf5")
#: physics options read from a scene file's param_* attributes (and the command line)
PHYS = ("kernel", "eps", "n", "eos", "rho0", "c0", "gamma", "density", "xsph",
        "positive_term", "mu", "trace_factor", "stress_rule", "switch_slope", "h_mode")
#: where the solver's own outputs record an option when the scene's parameters do not
#: (the model's term attributes, simulate.solver)
SOLVER_ATTRS = {"eos": "eos_eos", "gamma": "eos_gamma", "rho0": "eos_rho0", "c0": "eos_c0",
                "mu": "stress_rate_mu", "trace_factor": "stress_rate_trace_factor",
                "stress_rule": "elastic_momentum_stress_rule", "xsph": "xsph_eps_x",
                "h_mode": "model_smoothing"}
#: PySPH's (and the CSV's) names of the deviatoric stress components
STRESS_COMPONENTS = ("s00", "s01", "s02", "s11", "s12", "s22")


class Snapshot(dict):
    """Fields of one snapshot: x (N, d) and whatever of m, h, rho, box, dp, dt, time and
    the physics attributes the file has."""


def _time_index(times, T, path):
    if T is None:
        return len(times) - 1
    k = int(np.argmin(np.abs(np.asarray(times) - T)))
    if abs(times[k] - T) > 1e-9 * max(1.0, abs(T)):
        raise ValueError(f"time {T!r} is not in {path} (snapshots at "
                         f"{', '.join(f'{t:.4g}' for t in times[:8])}{' …' if len(times) > 8 else ''})")
    return k


def _read_nc(path, T):
    import xarray as xr
    with xr.open_dataset(path) as ds:
        if "x" not in ds:
            raise ValueError(f"no 'x' (positions) in {path}")
        s = Snapshot()
        x = ds.x
        if "time" in x.dims:
            k = _time_index(ds.time.values, T, path)
            s["time"] = float(ds.time.values[k])
            x = x.isel(time=k)
        else:
            k = None
        arr = x.values
        s["x"] = arr[:, None] if arr.ndim == 1 else arr
        for name in ("m", "h", "rho", "S"):
            if name in ds:
                v = ds[name]
                s[name] = (v.isel(time=k) if "time" in v.dims else v).values
        if "box" in ds.attrs:
            s["box"] = np.atleast_1d(np.asarray(ds.attrs["box"], float))
        if "dp" in ds.attrs:
            s["dp"] = float(ds.attrs["dp"])
        if "dt" in ds and ds.dt.size:
            s["dt"] = float(np.median(ds.dt.values[ds.dt.values > 0])) \
                if np.any(ds.dt.values > 0) else None
        for p in PHYS + ("h_over_dp",):
            if f"param_{p}" in ds.attrs:
                s[p] = ds.attrs[f"param_{p}"]
            elif SOLVER_ATTRS.get(p) in ds.attrs:
                s[p] = ds.attrs[SOLVER_ATTRS[p]]
    return s


def _stress_columns(get, names, d):
    """S (N, d, d) from the component columns s00, s01, … (PySPH's names), or None."""
    if "s00" not in names:
        return None
    comp = {(a, b): f"s{a}{b}" for a in range(d) for b in range(a, d)}
    missing = [c for c in comp.values() if c not in names]
    if missing:
        raise ValueError(f"stress components {missing} missing (have s00; a {d}D stress "
                         f"needs {sorted(comp.values())})")
    N = len(np.asarray(get("s00")))
    S = np.empty((N, d, d))
    for (a, b), c in comp.items():
        S[:, a, b] = S[:, b, a] = np.asarray(get(c), float)
    return S


def _read_npz(path, T):
    with np.load(path, allow_pickle=False) as f:
        try:
            data = {k: f[k] for k in f.files}
        except ValueError as e:
            raise ValueError(f"{path} holds object arrays, which are never unpickled: {e}") from None
    s = Snapshot()
    if "x" in data and data["x"].ndim == 2:
        s["x"] = data["x"]
    elif "x" in data:
        s["x"] = np.stack([data[c] for c in ("x", "y", "z") if c in data], axis=1)
    else:
        raise ValueError(f"no 'x' (positions) in {path}")
    for k in ("m", "h", "rho", "box", "dp", "dt", "time", "S"):
        if k in data:
            s[k] = data[k] if k in ("m", "h", "rho", "box", "S") else float(data[k])
    if T is not None and "time" in s and abs(s["time"] - T) > 1e-9 * max(1, abs(T)):
        raise ValueError(f"time {T!r} is not in {path} (its time is {s['time']:.4g})")
    return s


def _read_csv(path, T):
    a = np.genfromtxt(path, delimiter=",", names=True)
    if a.dtype.names is None or "x" not in a.dtype.names:
        raise ValueError(f"no 'x' column in {path} (a header line x,y[,z],m,h,rho is needed)")
    s = Snapshot(x=np.stack([a[c] for c in ("x", "y", "z") if c in a.dtype.names], axis=1))
    for k in ("m", "h", "rho"):
        if k in a.dtype.names:
            s[k] = a[k]
    S = _stress_columns(lambda c: a[c], a.dtype.names, s["x"].shape[1])
    if S is not None:
        s["S"] = S
    return s


def _read_meshio(path, T):
    try:
        import meshio
    except ImportError:
        raise ValueError(f"{path}: reading VTU/PVD needs meshio (pip install meshio)") from None
    if path.suffix == ".pvd":
        import xml.etree.ElementTree as ET
        sets = [(float(e.get("timestep")), path.parent / e.get("file"))
                for e in ET.parse(path).getroot().iter("DataSet")]
        if not sets:
            raise ValueError(f"no DataSet in {path}")
        k = _time_index([t for t, _ in sets], T, path)
        t, f = sets[k]
        s = _read_meshio(f, None)
        s["time"] = t
        return s
    mesh = meshio.read(path)
    pd = mesh.point_data
    x = np.asarray(mesh.points, float)
    d = 3
    if np.all(x[:, 2] == 0):
        d = 1 if np.all(x[:, 1] == 0) else 2
    s = Snapshot(x=x[:, :d])
    for k in ("m", "h", "rho"):
        if k in pd:
            s[k] = np.asarray(pd[k], float).ravel()
    if "S" in pd:
        S = np.asarray(pd["S"], float).reshape(len(x), -1)
        if S.shape[1] == 9 and d < 3:              # VTK writes tensors as 3×3
            S = S.reshape(-1, 3, 3)[:, :d, :d].reshape(len(x), -1)
        if S.shape[1] != d * d:
            raise ValueError(f"{path}: point data 'S' has {S.shape[1]} components; a {d}D "
                             f"stress needs {d * d} (or 9)")
        s["S"] = S.reshape(-1, d, d)
    return s


def _pysph_array(path, names, array):
    """The particle array to diagnose: ``array``, the only one, or ``fluid``."""
    if array is not None:
        if array not in names:
            raise ValueError(f"{path} has no particle array {array!r}; it has "
                             f"{', '.join(names)}")
        return array
    if len(names) == 1:
        return names[0]
    if "fluid" in names:
        return "fluid"
    raise ValueError(f"{path} holds the particle arrays {', '.join(names)}: give --array NAME")


def _read_pysph(path, T, array=None):
    try:
        import h5py
    except ImportError:
        raise ValueError(f"{path}: reading PySPH HDF5 needs h5py (pip install h5py)") from None
    with h5py.File(path, "r") as f:
        if "particles" not in f:
            raise ValueError(f"{path} is not a PySPH output (no 'particles' group)")
        names = [str(n) for n in f["particles"]]
        arrays = f["particles"][_pysph_array(path, names, array)]["arrays"]
        # a property PySPH did not store is an empty dataset with attrs stored = False
        stored = {c: arrays[c] for c in arrays
                  if bool(arrays[c].attrs.get("stored", True)) and arrays[c].shape != (0,)}
        arrays = stored
        s = Snapshot()
        cols = [np.asarray(arrays[c]) for c in ("x", "y", "z") if c in arrays]
        if not cols:
            raise ValueError(f"{path}: the particle array stores no positions x, y, z")
        x = np.stack(cols, axis=1)
        while x.shape[1] > 1 and np.all(x[:, -1] == 0):
            x = x[:, :-1]
        s["x"] = x
        for k in ("m", "h", "rho"):
            if k in arrays:
                s[k] = np.asarray(arrays[k], float)
        S = _stress_columns(lambda c: arrays[c], list(arrays), x.shape[1])
        if S is not None:
            s["S"] = S
        sd = f.get("solver_data")
        if sd is not None:
            if "t" in sd.attrs:
                s["time"] = float(sd.attrs["t"])
            if "dt" in sd.attrs:
                s["dt"] = float(sd.attrs["dt"])
    if T is not None and "time" in s and abs(s["time"] - T) > 1e-9 * max(1, abs(T)):
        raise ValueError(f"time {T!r} is not in {path} (its time is {s['time']:.4g})")
    return s


READERS = {".nc": _read_nc, ".npz": _read_npz, ".csv": _read_csv, ".vtu": _read_meshio,
           ".pvd": _read_meshio, ".h5": _read_pysph, ".hdf5": _read_pysph}


def read_snapshot(path, time=None, *, array=None) -> Snapshot:
    """One snapshot of a file (:data:`FORMATS`); ValueError with one line on a problem.
    ``array``: the particle array of a PySPH file (default: the only one, or ``fluid``)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {path}")
    suffix = path.suffix.lower()
    if suffix not in READERS:
        raise ValueError(f"{path}: unknown format {path.suffix!r}; known: {', '.join(FORMATS)}")
    if array is not None and READERS[suffix] is not _read_pysph:
        raise ValueError(f"--array {array!r} names a particle array of a PySPH file; "
                         f"{path} is {suffix}")
    s = (_read_pysph(path, time, array) if READERS[suffix] is _read_pysph
         else READERS[suffix](path, time))
    x = np.asarray(s["x"])
    if x.dtype == object:
        raise ValueError(f"{path}: positions are an object array (never unpickled)")
    return s


def _example() -> Snapshot:
    """A 10×10 square lattice jittered by 0.1 Δp, m = ρ̄Δp² at ρ̄ = 0.95, periodic."""
    from dispersion.lattices import get_lattice
    x, box = get_lattice("square").supercell(10)
    x = np.mod(x + 0.1 * np.random.default_rng(0).standard_normal(x.shape), box)
    return Snapshot(x=x, m=np.full(len(x), 0.95), h=np.full(len(x), 1.3), dp=1.0, box=box)


#: The tiny run of the studies' smoke test.
SMOKE = ["--example", "--n-modes", "3", "--quiet"]


def _parser():
    p = argparse.ArgumentParser(prog="python -m studies.diagnose",
                                description=__doc__.splitlines()[0])
    p.add_argument("file", nargs="?", help="snapshot: " + ", ".join(FORMATS))
    p.add_argument("--example", action="store_true",
                   help="no file: a 10x10 square lattice jittered by 0.1 dp at rho = 0.95 "
                        "rho0 in a periodic box (to try the command)")
    p.add_argument("--time", type=float, help="snapshot time (default: the last)")
    p.add_argument("--array", default=None,
                   help="PySPH files: the particle array to diagnose (default: the only "
                        "one, or 'fluid')")
    p.add_argument("--mass", type=float, help="particle mass, if the file has no 'm'")
    p.add_argument("--h", type=float, help="smoothing length, if the file has no 'h'")
    p.add_argument("--rho", type=float, help="density, if continuity and no 'rho'")
    p.add_argument("--dp", type=float, help="Δp of f = W(r)/W(Δp) (default: file's dp, or "
                                            "h/h_over_dp of the file's parameters)")
    p.add_argument("--box", type=float, nargs="+", help="periodic box lengths (default: the "
                                                        "file's box, else no periodic images)")
    p.add_argument("--kernel", help="kernel name (default: file's, else cubic_spline)")
    p.add_argument("--eps", type=float, help="artificial-pressure ε (2.8) (default: file's, "
                                             "else 0.2)")
    p.add_argument("--n", type=float, help="exponent n of f (2.4) (default: file's, else 4)")
    p.add_argument("--eos", choices=tuple(EOSES), help="EOS (default tait)")
    p.add_argument("--rho0", type=float, help="reference density ρ₀ (default 1)")
    p.add_argument("--c0", type=float, help="sound speed c₀ (default 1)")
    p.add_argument("--gamma", type=float, help="Tait γ (default 7)")
    p.add_argument("--density", choices=DENSITIES,
                   help="density rule (default: file's, else summation)")
    p.add_argument("--xsph", type=float, help="XSPH ε_X (4.14) (default: file's, else 0)")
    p.add_argument("--no-positive-term", dest="positive_term", action="store_false",
                   default=None, help="drop the 0.01 positive-pressure term (2.9)")
    p.add_argument("--frozen-R", dest="local_R", action="store_false", default=True,
                   help="R frozen at the state's (default: from the local pressure)")
    p.add_argument("--mu", type=float, help="shear modulus μ (ρ₀c₀²) of a solid (default: "
                                            "file's; needed when the snapshot has 'S')")
    p.add_argument("--stress-rule", dest="stress_rule", choices=tuple(STRESS_RULES),
                   help="artificial-stress rule of a solid (default: file's, else component)")
    p.add_argument("--trace-factor", dest="trace_factor", type=float,
                   help="t_f of (4.8) of a solid (default: file's, else 1/3)")
    p.add_argument("--switch-slope", dest="switch_slope", type=float,
                   help="slope of the stress rule at a switch point (default 0)")
    p.add_argument("--h-mode", dest="h_mode", choices=("fixed", "variable"),
                   help="h fixed per particle or following the density (continuity "
                        "density; default: the file's smoothing rule, else fixed)")
    p.add_argument("--fluid", action="store_true",
                   help="diagnose a snapshot with a stress field 'S' as a fluid (drop S)")
    p.add_argument("--n-modes", type=int, default=10, help="modes to find (default 10)")
    p.add_argument("--later", type=float, help="a later snapshot time of the same file: say "
                   "whether the modes sit where particles clump by then (nearest neighbour "
                   "< dp/2)")
    p.add_argument("--out", default="out/diagnose", help="output folder (missing parent folders are created)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p


def _options(s, args, path):
    """particle_modes keywords from the snapshot and the command line (command line wins)."""
    x = np.asarray(s["x"], float)
    kw = {}
    for name, flag in (("m", "--mass"), ("h", "--h")):
        val = getattr(args, "mass" if name == "m" else "h")
        if val is not None:
            kw[name] = val
        elif name in s:
            kw[name] = s[name]
        else:
            raise ValueError(f"no {name!r} in {path}: give {flag}")
    solid = "S" in s and not args.fluid
    for p in PHYS:
        v = getattr(args, p, None)
        if v is None and p in s:
            v = s[p]
            if p == "positive_term":
                v = bool(v)
            elif p in ("kernel", "eos", "density", "stress_rule", "h_mode"):
                v = str(v)
            else:
                v = float(v)
        if v is not None:
            kw[p] = v
    if args.fluid:
        for p in ("mu", "trace_factor", "stress_rule", "switch_slope"):
            kw.pop(p, None)
    if solid:
        for name, flag in (("mu", "--mu"), ("eos", "--eos")):
            if name not in kw:
                raise ValueError(f"no {name!r} in {path}: give {flag} (the snapshot has a "
                                 "stress field 'S': an elastic solid)")
        S = np.asarray(s["S"], float)
        if S.shape != (len(x), x.shape[1], x.shape[1]):
            raise ValueError(f"'S' in {path} has shape {S.shape}; a {x.shape[1]}D stress "
                             f"per particle is ({len(x)}, {x.shape[1]}, {x.shape[1]})")
        kw["stress"] = S
        kw.pop("positive_term", None)              # a solid's rules have no (2.9)
    solid = solid or kw.get("mu", 0) > 0 or "stress_rule" in kw
    if kw.get("h_mode") in ("", "global"):       # a global h(t): δh = 0, as h fixed
        kw["h_mode"] = "fixed"
    if kw.get("h_mode") not in (None, "fixed", "variable"):
        raise ValueError(f"{path}: smoothing {kw['h_mode']!r} is not covered by the "
                         "particle operator; give --h-mode fixed or variable")
    default = "continuity" if solid or kw.get("h_mode") == "variable" else "summation"
    if kw.get("density", default) == "continuity":
        if args.rho is not None:
            kw["rho"] = args.rho * np.ones(len(x))
        elif "rho" in s:
            kw["rho"] = s["rho"]
        else:
            raise ValueError(f"no 'rho' in {path}: give --rho (continuity density)")
    if args.dp is not None:
        dp = args.dp
    elif "dp" in s:
        dp = s["dp"]
    elif "h_over_dp" in s:
        dp = float(np.mean(kw["h"])) / float(s["h_over_dp"])
    else:
        raise ValueError(f"no 'dp' in {path}: give --dp (the Δp of f = W(r)/W(Δp))")
    box = args.box if args.box is not None else s.get("box")
    return x, kw.pop("m"), kw.pop("h"), dp, box, kw


def _polarisation(u):
    """Angle (degrees) of the principal axis of Σ u_a u_aᵀ and its share of |u|²."""
    c = np.einsum("mpi,mpj->mij", u, u)
    w, v = np.linalg.eigh(c)
    ang = np.degrees(np.arctan2(v[:, 1, -1], v[:, 0, -1])) % 180
    return ang, w[:, -1] / np.sum(w, axis=1)


def _figure(ds, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = ds.x0.values
    u = ds.displacement[0].values
    amp = np.sqrt(np.sum(u**2, axis=1))
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    sc = ax.scatter(x[:, 0], x[:, 1], c=amp / amp.max(), s=max(1.0, 3e4 / len(x)),
                    cmap="viridis")
    big = amp > 0.1 * amp.max()
    ax.quiver(x[big, 0], x[big, 1], u[big, 0], u[big, 1], color="crimson", width=0.003)
    ax.set_aspect("equal")
    ax.locator_params(nbins=5)
    ax.set_xlabel("x (length units of the file)")
    ax.set_ylabel("y")
    fig.colorbar(sc, ax=ax, label="|displacement| of the fastest mode / max")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)


def _compare_later(ds, args, dp, box):
    """Where the fastest modes live against where the particles have clumped at
    ``--later``: the share of the fastest ten modes' summed |u_a|² carried by the particles
    that later clump (a particle clumps when its nearest neighbour is closer than dp/2,
    :func:`simulate.analysis.clumping_fraction`), against their share of the particles
    (1 = no information), and the same per ring of radius about the centre of mass."""
    from simulate.analysis import nearest_neighbour_distance
    later = read_snapshot(args.file, args.later, array=args.array)
    xl = np.asarray(later["x"], float)
    if xl.shape != ds.x0.shape:
        raise ValueError(f"{args.file}: the snapshot at {args.later} has {len(xl)} particles")
    clumped = nearest_neighbour_distance(xl, box=box) < 0.5 * dp
    u = ds.displacement.values[:10]
    amp = np.sum(u**2, axis=(0, 2))
    share = float(amp[clumped].sum() / amp.sum())
    x0 = ds.x0.values
    r = np.sqrt(np.sum((x0 - x0.mean(axis=0))**2, axis=1))
    edges = np.linspace(0, r.max() * (1 + 1e-12), 6)
    ring = np.digitize(r, edges) - 1
    rows = [[f"{edges[k] / edges[-1]:.1f}-{edges[k + 1] / edges[-1]:.1f}", int(np.sum(ring == k)),
             f"{clumped[ring == k].mean():.3f}",
             f"{amp[ring == k].mean() * len(r) / u.shape[0]:.2f}"] for k in range(5)]
    if not args.quiet:
        print(f"at t = {later.get('time', args.later):.4g}: {clumped.mean():.3f} of the particles "
              f"clumped; they carry {share:.3f} of the fastest {u.shape[0]} modes' |u|^2 "
              f"({share / max(clumped.mean(), 1e-300):.2f}x their share)")
        print_table(rows, ["r/r_max", "particles", "clumped", "mode |u|^2 x N"])
    ds["clumped_later"] = ("particle", clumped.astype(np.int8),
                           {"long_name": f"nearest neighbour < dp/2 at t = {args.later}",
                            "units": "1"})
    ds.attrs["later_time"] = float(args.later)
    ds.attrs["later_mode_share"] = share
    ds.attrs["later_clumped_share"] = float(clumped.mean())
    return ds


def main(argv=None):
    parser = _parser()
    args = parser.parse_args(argv)
    from dispersion import particle_modes
    try:
        out = output_dir(args.out)
        if args.n_modes < 1:
            raise ValueError(f"--n-modes must be >= 1, got {args.n_modes}")
        if args.example == (args.file is not None):
            raise ValueError("give one snapshot FILE or --example")
        if args.example:
            args.file = "example"
            snap = _example()
        else:
            snap = read_snapshot(args.file, args.time, array=args.array)
        x, m, h, dp, box, kw = _options(snap, args, args.file)
        if x.shape[1] != 2:
            raise ValueError(f"{args.file}: {x.shape[1]}D positions; the figure and the "
                             "table are for 2D snapshots")
        ds = particle_modes(x, mass=m, h=h, dp=dp, box=box, local_R=args.local_R,
                            n_modes=args.n_modes, **kw)
    except ValueError as exc:
        fail(parser, exc)
    g = ds.growth.values
    hm = float(np.mean(np.broadcast_to(h, (len(x),))))
    c0 = float(kw.get("c0", 1.0))
    dt = snap.get("dt")
    ang, share = _polarisation(ds.displacement.values)
    # unstable as the engine counts it (Re ω² < −τ max|ω²| or |Im ω²| > τ max|ω²|): the
    # rigid-body modes of an open patch (ω² zero to round-off) are not growth
    w2 = ds.omega2.values
    tau = STABLE_TOL * np.max(np.abs(w2))
    unstable = (w2.real < -tau) | (np.abs(w2.imag) > tau)
    if not args.quiet:
        t = snap.get("time")
        kind = (f"elastic solid (mu = {ds.attrs['param_mu']:.4g}, "
                f"{ds.attrs['param_stress_rule']} rule), " if ds.attrs["param_solid"] else "")
        print(f"{args.file}{'' if t is None else f' at t = {t:.4g}'}: {len(x)} particles, "
              + kind + ("UNSTABLE" if unstable.any() else "stable")
              + f" ({int(unstable.sum())} of the {len(g)} modes found grow)")
        rows = []
        for k in range(len(g)):
            w = np.sqrt(complex(ds.omega2.values[k]))
            freq = -g[k] if unstable[k] else abs(w.real)
            tau = 1 / g[k] if unstable[k] else np.inf
            rows.append([k, f"{freq:.4g}", f"{tau * c0 / hm:.3g}" if unstable[k] else "-",
                         f"{tau / dt:.3g}" if unstable[k] and dt else "-",
                         f"({ds.centre.values[k, 0]:.3g}, {ds.centre.values[k, 1]:.3g})",
                         f"{ang[k]:.0f}° ({share[k]:.2f})", f"{ds.wavelength.values[k]:.3g}",
                         f"{ds.participation.values[k]:.3f}"])
        print_table(rows, ["mode", "freq (-growth)", "e-fold h/c0", "e-fold steps",
                           "centre", "polarisation", "wavelength", "participation"])
    if args.later is not None:
        try:
            ds = _compare_later(ds, args, dp, box)
        except ValueError as exc:
            fail(parser, exc)
    ds = ds.assign(omega2_real=ds.omega2.real, omega2_imag=ds.omega2.imag).drop_vars("omega2")
    ds.omega2_real.attrs.update(long_name="Re omega^2", units="1/time^2")
    ds.omega2_imag.attrs.update(long_name="Im omega^2", units="1/time^2")
    ds["dim"] = ds.dim.astype(str)
    ds.attrs["snapshot_file"] = str(args.file)
    ds.attrs["snapshot_time"] = "" if snap.get("time") is None else snap["time"]
    nc = save(ds, out / "diagnose.nc", title="fastest modes of a particle configuration",
              source="python -m studies.diagnose", argv=argv)
    title = (f"{Path(args.file).name}: fastest mode, growth {g[0]:.3g} (time⁻¹),\n"
             f"wavelength {float(ds.wavelength[0]):.3g}, participation "
             f"{float(ds.participation[0]):.2g}")
    _figure(ds, out / "diagnose.png", title)
    if not args.quiet:
        print(f"wrote {nc} and {out / 'diagnose.png'}")
    return ds


if __name__ == "__main__":
    main(sys.argv[1:])
