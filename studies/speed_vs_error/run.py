"""Running the work–precision study: one job → one row (:func:`run_job`); every job
through dask (:func:`compute`) → one Dataset on dim ``run`` with the fitted orders
(:func:`to_dataset`, :func:`fit_orders`).

Cost is the wall time of the whole call (``simulate.run``: set-up, neighbour search,
every step; ``dispersion.critical_eps``: the whole map), the minimum over ``repeat``
calls, each after an untimed warm-up call in the same process (compiled loops loaded,
memoised lattice sums filled), on one thread.
"""
from __future__ import annotations

import time
import warnings

import numpy as np
import xarray as xr

import dispersion
import simulate
from dispersion.io import param_attrs
from simulate.scenes.expansion_1d import exact_rho, exact_zeta

from .._common import compute_chunks
from .cases import INTEGRATORS

__all__ = ["compute", "fit_order", "fit_orders", "run_job", "to_dataset"]

_NAN = float("nan")
_WARM = set()


def _expansion(job):
    kw = dict(dp=job["dp"], h_over_dp=job["h_over_dp"], half_length=job["half_length"],
              t_end=job["t_end"], integrator=job["integrator"], seed=0.0,
              snapshot_dt=job["t_end"], progress=False, threads=1)
    if job["dt"] is None:
        kw["cfl"] = job["cfl"]
    else:
        kw["dt"] = job["dt"]
    return kw


def _measure_expansion(job, ds):
    t = job["t_end"]
    sel = np.abs(ds.x0.values) < job["window"]
    last = ds.isel(time=-1)
    rho = last.rho.values[sel]
    n = ds.sizes["particle"]
    v_ex = exact_zeta(t) * last.x.values.reshape(n, -1)[sel, 0]
    return {"error": float(np.max(np.abs(rho / exact_rho(t) - 1))),
            "error_velocity": float(np.max(np.abs(last.v.values.reshape(n, -1)[sel, 0] - v_ex))
                                    / np.max(np.abs(v_ex))),
            "n_particles": int(ds.sizes["particle"]), "steps": int(ds.attrs["steps_done"]),
            "particle_steps": int(ds.sizes["particle"]) * int(ds.attrs["steps_done"]),
            "dt": float(t / int(ds.attrs["steps_done"])),
            "dt_courant": float(t / int(ds.attrs["steps_done"])
                                / (job["dp"] * job["h_over_dp"]))}


def _lattice(job):
    keys = ("lattice", "kernel", "h_over_dp", "eps", "rho_ratio", "cells", "mode", "branch",
            "periods", "steps_per_period", "integrator")
    return dict({k: job[k] for k in keys}, snapshots=1, progress=False, threads=1)


def _measure_lattice(job, ds):
    w, ref = ds.attrs["omega2_measured"], ds.attrs["omega2_full_local"]
    return {"error": float(abs(w / ref - 1)), "omega2_measured": float(w),
            "omega2_engine": float(ref), "n_particles": int(ds.sizes["particle"]),
            "steps": int(ds.attrs["steps_done"]), "dt": float(ds.attrs["dt"]),
            "particle_steps": int(ds.sizes["particle"]) * int(ds.attrs["steps_done"]),
            "dt_courant": float(ds.attrs["dt"] / job["h_over_dp"])}


def _critical(job, *, k_points=None, refine_iters=None):
    ds = dispersion.critical_eps(
        kernel=list(job["kernel"]), lattice=job["lattice"], h_over_dp=list(job["h_over_dp"]),
        n=job["n"], rho_ratio=job["rho_ratio"], model="full",
        k_points=k_points or job["k_points"],
        refine_iters=job["refine_iters"] if refine_iters is None else refine_iters)
    e = ds.eps_crit_branch.sel(branch="longitudinal").transpose("kernel", "h_over_dp")
    return np.asarray(e.values, float)


def _timed(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run_job(*, problem, repeat=1, default=0, reference=0, **job):
    """Run one job (a dict of :func:`cases.jobs`) and measure its error and cost.

    Returns a dict: the job's settings, ``wall_time`` (s), ``error`` and what else the
    problem measures (``eps_crit`` for a dispersion map: (kernel, h/Δp)).

    Examples
    --------
    >>> r = run_job(problem="lattice", integrator="leapfrog", steps_per_period=25,
    ...             lattice="square", kernel="cubic_spline", h_over_dp=1.3, eps=0.2,
    ...             rho_ratio=0.95, cells=8, mode="2,0", branch="longitudinal", periods=2.0)
    >>> round(r["error"], 4), r["steps"]
    (0.0053, 50)
    """
    row = {"problem": problem, "default": int(default), "reference": int(reference), **job}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # RunCappedWarning etc. are recorded in ds
        if problem.startswith("expansion"):
            kw = _expansion(job)
            if "expansion" not in _WARM:
                simulate.run("expansion_1d", **{**kw, "half_length": 1.0, "t_end": 0.05,
                                                "snapshot_dt": 0.05})
                _WARM.add("expansion")
            wall, ds = _timed(lambda: simulate.run("expansion_1d", **kw), repeat)
            row.update(_measure_expansion(job, ds))
        elif problem == "lattice":
            kw = _lattice(job)
            if ("lattice", job["integrator"]) not in _WARM:
                simulate.run("lattice_mode", **{**kw, "periods": 0.5, "steps_per_period": 50})
                _WARM.add(("lattice", job["integrator"]))
            wall, ds = _timed(lambda: simulate.run("lattice_mode", **kw), repeat)
            row.update(_measure_lattice(job, ds))
        elif problem == "dispersion":
            if "dispersion" not in _WARM:
                _critical(job, k_points=4, refine_iters=1)
                _WARM.add("dispersion")
            wall, eps = _timed(lambda: _critical(job), repeat)
            row["eps_crit"] = eps
        else:
            raise ValueError(f"unknown problem {problem!r}")
    row["wall_time"] = float(wall)
    return row


def compute(jobs, *, repeat=1, scheduler=None, progress=True):
    """Every job through dask (:func:`studies._common.compute_chunks`) → :func:`to_dataset`."""
    rows = compute_chunks(run_job, [{**j, "repeat": repeat} for j in jobs],
                          scheduler=scheduler or "sync", progress=progress)
    return to_dataset(rows)


def fit_order(x, err):
    """Slope of log(err) against log(x) (least squares); NaN with fewer than 3 finite
    positive points.

    Examples
    --------
    >>> round(fit_order([0.1, 0.05, 0.025], [4e-2, 1e-2, 2.5e-3]), 6)
    2.0
    """
    x, err = np.asarray(x, float), np.asarray(err, float)
    ok = np.isfinite(x) & np.isfinite(err) & (x > 0) & (err > 0)
    if ok.sum() < 3:
        return _NAN
    return float(np.polyfit(np.log(x[ok]), np.log(err[ok]), 1)[0])


def fit_orders(ds):
    """The observed orders of every series in ``ds`` (dict name → order).

    ``expansion_dt_<integrator>``: error ∝ dt^p; ``lattice_<integrator>``: the same for
    ω²; ``expansion_dp``: error ∝ Δp^p at fixed h; ``dispersion_k_points``: the ε_c error
    of the grid alone (``refine_iters = 0``) ∝ (1/k_points)^p.
    """
    out = {}
    main = (ds.default == 0) & (ds.reference == 0)
    prob, integ = ds.problem.values, ds.integrator.values
    for p in ("expansion_dt", "lattice"):
        for i in INTEGRATORS:
            s = np.flatnonzero(main.values & (prob == p) & (integ == i))
            if s.size:
                out[f"{p}_{i}"] = fit_order(ds.dt.values[s], ds.error.values[s])
    s = np.flatnonzero(main.values & (prob == "expansion_dp"))
    if s.size:
        out["expansion_dp"] = fit_order(ds.dp.values[s], ds.error.values[s])
    d = main.values & (prob == "dispersion")
    s = np.flatnonzero(d & (ds.refine_iters.values == 0))
    if s.size:
        out["dispersion_k_points"] = fit_order(1.0 / ds.k_points.values[s], ds.error.values[s])
    return out


_VARS = {  # name: (units, long_name, default)
    "problem": (None, "expansion_dt, expansion_dp, lattice or dispersion", ""),
    "integrator": (None, "time integrator (solver problems)", ""),
    "default": ("1", "1 for the scene's or the engine's default settings", 0),
    "reference": ("1", "1 for the converged reference map (dispersion)", 0),
    "wall_time": ("s", "wall-clock time of the call, min over repeats, one thread", _NAN),
    "error": ("1", "expansion: max |rho/rho_exact - 1| near x = 0 at t_end; lattice: "
                   "|omega2_measured/omega2_engine - 1|; dispersion: max |eps_c - "
                   "eps_c,ref| over the map", _NAN),
    "error_velocity": ("1", "expansion: max |v - zeta(t) x| / max |zeta(t) x| near x = 0",
                       _NAN),
    "dt": ("scene time unit", "mean time step (expansion: length/c0 of the scene; lattice: "
                              "dp/c0)", _NAN),
    "dt_courant": ("1", "c0 dt / h (h: the initial smoothing length)", _NAN),
    "dp": ("length", "initial particle spacing (expansion, scene length unit)", _NAN),
    "h_over_dp": ("1", "h/dp of the solver run", _NAN),
    "window": ("length", "expansion: error over the particles with |x0| < window", _NAN),
    "t_end": ("scene time unit", "time at which the error is measured", _NAN),
    "steps_per_period": ("1", "time steps per period of the mode (lattice)", -1),
    "steps": ("1", "time steps run", -1),
    "n_particles": ("1", "number of particles", -1),
    "particle_steps": ("1", "particles x time steps (the cost without the clock)", -1),
    "error_median": ("1", "dispersion: median |eps_c - eps_c,ref| over the map", _NAN),
    "omega2_measured": ("(c0/dp)^2", "omega^2 fitted to the mode amplitude (lattice)", _NAN),
    "omega2_engine": ("(c0/dp)^2", "omega^2 of dispersion.omega2, full model, R local", _NAN),
    "k_points": ("1", "radial levels of the zone grid (dispersion)", -1),
    "refine_iters": ("1", "golden-section iterations of each refinement (dispersion)", -1),
}


def to_dataset(rows):
    """One Dataset on dim ``run`` (plus ``eps_crit`` on (run, kernel, h_over_dp) when a
    dispersion map is among the rows), the dispersion errors taken against the row with
    ``reference=1``, the fitted orders as attrs ``order_<series>``."""
    n = len(rows)
    data = {}
    for name, (units, long, default) in _VARS.items():
        vals = [r.get(name, default) for r in rows]
        vals = [default if v is None or not np.isscalar(v) else v for v in vals]
        arr = np.asarray(vals, dtype=object if isinstance(default, str) else
                         (np.int64 if isinstance(default, int) else float))
        if isinstance(default, str):
            arr = arr.astype(str)
        attrs = {"long_name": long} | ({"units": units} if units else {})
        data[name] = ("run", arr, attrs)
    coords = {"run": ("run", np.arange(n), {"units": "1", "long_name": "job number"})}
    disp = [r for r in rows if r["problem"] == "dispersion"]
    if disp:
        ker, hs = list(disp[0]["kernel"]), np.asarray(disp[0]["h_over_dp"], float)
        eps = np.full((n, len(ker), hs.size), _NAN)
        for k, r in enumerate(rows):
            if r["problem"] == "dispersion":
                eps[k] = r["eps_crit"]
        ref = [k for k, r in enumerate(rows) if r["problem"] == "dispersion" and r["reference"]]
        if ref:
            diff = np.abs(eps - eps[ref[0]])
            fin = np.isfinite(eps[ref[0]])
            err = np.where(np.all(np.isfinite(eps[:, fin]), axis=1),
                           np.max(diff[:, fin], axis=1), np.inf)
            isd = np.array([r["problem"] == "dispersion" for r in rows])
            data["error"][1][isd] = err[isd]
            med = np.where(np.all(np.isfinite(eps[:, fin]), axis=1),
                           np.median(diff[:, fin], axis=1), np.inf)
            data["error_median"][1][isd] = med[isd]
        data["eps_crit"] = (("run", "kernel", "h_over_dp_map"), eps,
                            {"units": "1", "long_name": "critical eps of the longitudinal "
                             "branch, whole zone (dispersion maps)"})
        coords["kernel"] = ("kernel", np.asarray(ker, str), {"long_name": "kernel of the map"})
        coords["h_over_dp_map"] = ("h_over_dp_map", hs, {"units": "1",
                                                         "long_name": "h/dp of the map"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({f"order_{k}": v for k, v in fit_orders(ds).items()})
    if disp:
        ds.attrs.update(param_attrs({"map_lattice": disp[0]["lattice"], "map_n": disp[0]["n"],
                                     "map_rho_ratio": disp[0]["rho_ratio"]}))
    return ds
