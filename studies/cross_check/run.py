"""Running the cross-check: one case on the solver (:func:`run_case`) → a :class:`Result`;
every case through dask (:func:`compute`) → one Dataset on dim ``case`` (:func:`to_dataset`).
"""
from __future__ import annotations

import dataclasses
import time
import typing
import warnings

import numpy as np
import xarray as xr

import dispersion
import simulate
from dispersion.io import param_attrs
from simulate.mode_analysis import leapfrog_true_omega2, mode_wavevector
from simulate.scenes import lattice_mode
from simulate.scenes.lattice_mode import parse_mode

from .._common import compute_chunks
from .cases import (
    ABS_TOL,
    CASE_FIELDS,
    CASE_META,
    DEFAULTS,
    HMODE_DEFAULTS,
    INTEGRATOR,
    ONE_BRANCH,
    PREDICTIONS,
    REL_TOL,
    SCENE_KEYS,
    check_names,
    check_run_options,
)

__all__ = ["Result", "check_scheduler", "compute", "run_case", "to_dataset"]

_NAN = float("nan")


def _f(units, long_name, default=dataclasses.MISSING):
    """A Result field with its units and long_name (they go into the Dataset)."""
    return dataclasses.field(default=default, metadata={"units": units, "long_name": long_name})


@dataclasses.dataclass(frozen=True)
class Result:
    """What one case measured: one row of the Dataset beside the case's own keys.

    A null mode (not run) has ``status="null mode"``, its planned ω² and the lattice's
    extremes, and NaN (or 0) for everything measured.  Each field carries its units and
    long name (``dataclasses.fields(Result)[i].metadata``), which the Dataset inherits.
    """

    omega_max_lattice: float = _f("c0/dp", "largest Re omega over the box's commensurate "
                                  "modes, all branches")
    growth_max_lattice: float = _f("c0/dp", "fastest growth rate over the box's modes")
    t_max: float = _f("dp/c0", "longest run allowed (scene's e-folding cap, study's t_cap)")
    status: str = _f(None, "ok, or null mode (not run: no period)")
    steps_per_period: int = _f("1", "steps per period (or e-folding time) actually run")
    periods: float = _f("1", "periods (or e-folding times) actually run")
    omega2_planned: float = _f("(c0/dp)^2", "omega^2 the scene planned the run with (full, "
                               "R local)")
    omega2_measured: float = _f("(c0/dp)^2", "omega^2 fitted to the mode amplitude "
                                "(cos/cosh)", _NAN)
    omega2_measured_fd: float = _f("(c0/dp)^2", "omega^2 from second differences, "
                                   "-<a a''>/<a^2>", _NAN)
    fit_residual: float = _f("1", "relative rms residual of the fit", _NAN)
    fit_form: str = _f(None, "fitted form: cos, cosh or none", "none")
    dt: float = _f("dp/c0", "time step", _NAN)
    duration: float = _f("dp/c0", "run length", _NAN)
    k: float = _f("1/dp", "wavenumber |k| of the seeded mode", _NAN)
    n_particles: int = _f("1", "number of particles", 0)
    wall_time: float = _f("s", "wall-clock time of the run", 0.0)
    growth_factor: float = _f("1", "max |a| / |a(0)| of the mode amplitude", _NAN)
    final_ratio: float = _f("1", "a(t_end) / a(0)", _NAN)
    energy_drift_relative: float = _f("1", "max |E - E(0)| / max E_kin", _NAN)
    dt_max: float = _f("dp/c0", "largest time step the scene allowed", _NAN)
    dt_limited: int = _f("1", "1 where dt_max shortened the step", 0)
    run_capped: int = _f("1", "1 where the run was cut at 12 e-foldings of the fastest mode",
                         0)
    omega2_paper: float = _f("(c0/dp)^2", "omega^2, paper model (3.12) as printed", _NAN)
    omega2_longitudinal: float = _f("(c0/dp)^2", "omega^2, k.D.k model, R frozen", _NAN)
    omega2_full_frozen: float = _f("(c0/dp)^2", "omega^2, full D(k) with R frozen, the "
                                   "seeded polarisation", _NAN)
    omega2_full_local: float = _f("(c0/dp)^2", "Re omega^2, full D(k) with R linearised "
                                  "from the local pressure, the seeded polarisation", _NAN)
    omega2_full_local_imag: float = _f("(c0/dp)^2", "Im omega^2 of full_local", _NAN)
    kx: float = _f("1/dp", "x component of k", _NAN)
    ky: float = _f("1/dp", "y component of k (0 on the chain)", _NAN)


#: Column types of the Result fields (annotations are strings under __future__.annotations).
_RESULT_TYPES = typing.get_type_hints(Result)
assert {f"omega2_{m}" for m in PREDICTIONS} <= set(_RESULT_TYPES), "Result lacks a model"


def _scene_params(case, *, steps_per_period, periods, amplitude):
    """The lattice_mode Params of a case (R local as the algorithm, the case's h mode and
    density — h fixed and summation density unless it says otherwise
    (:data:`~studies.cross_check.cases.HMODE_DEFAULTS`) —, the pinned integrator, one
    snapshot interval: only the per-step amplitude is used)."""
    hm = {**HMODE_DEFAULTS, **{k: case[k] for k in HMODE_DEFAULTS if k in case}}
    return simulate.make_params(
        lattice_mode, **{k: case[k] for k in SCENE_KEYS}, local_R=True, amplitude=amplitude,
        steps_per_period=steps_per_period, periods=periods, snapshots=1,
        integrator=INTEGRATOR, h_mode=hm["h_mode"], density=hm["density"],
        dp_follows_h=bool(hm["dp_follows_h"]))


def _mass(case):
    return dispersion.summation_mass(kernel=case["kernel"], lattice=case["lattice"],
                                     h_over_dp=case["h_over_dp"], rho_ratio=case["rho_ratio"])


def _null_result(case, p, err, *, t_cap):
    """A null mode (the scene's :class:`~simulate.scenes.lattice_mode.NullModeError`,
    e.g. Wendland C2, chain, h = 1.5, k = π: ω² = 1e-33): it has no period to count
    ``periods`` in, so it is recorded, not run."""
    w_max, g_max, _ = lattice_mode.lattice_extremes(p, mass=_mass(case))   # memoised
    return Result(
        omega_max_lattice=w_max, growth_max_lattice=g_max,
        t_max=min(float(t_cap), p.max_efold / g_max if g_max > 0 else np.inf),
        status="null mode", steps_per_period=0, periods=0.0, omega2_planned=err.omega2,
        k=float(np.linalg.norm(mode_wavevector(case["lattice"], case["cells"],
                                               case["mode"]))))


def run_case(case, *, steps_per_period=DEFAULTS["steps_per_period"],
             periods=DEFAULTS["periods"], t_cap=DEFAULTS["t_cap"],
             amplitude=DEFAULTS["amplitude"]):
    """Run the lattice_mode scene for one case; return the case's keys and its
    :class:`Result` as one flat dict of scalars.

    ``periods`` periods (or e-folding times) at ``steps_per_period`` steps; the case's
    own ``steps_per_period`` (dt group) overrides the default.  R is always computed
    from the local pressure (``local_R=True``), as the algorithm does.

    The scene plans the run (:func:`simulate.scenes.lattice_mode.plan`): it bounds the
    step by its ``dt_max`` (0.5 min(2/ω_max, h/c̄) over the box's modes, so a slow mode
    among fast ones gets more steps per period) and caps the run at ``max_efold`` = 12
    e-foldings of the box's fastest-growing mode (so round-off-seeded modes stay
    linear; its RunCappedWarning is silenced here and recorded as ``run_capped``).
    The study adds only its own policy: a run longer than ``t_cap`` (Δp/c₀) is given
    ``t_end = t_cap`` instead (a near-zero |ω²| then runs part of a period, which the
    cos ωt fit still resolves), and a null mode is recorded as status "null mode".
    """
    return {**HMODE_DEFAULTS, **case, **dataclasses.asdict(measure(
        case, steps_per_period=steps_per_period, periods=periods, t_cap=t_cap,
        amplitude=amplitude))}


def measure(case, *, steps_per_period, periods, t_cap, amplitude) -> Result:
    """The :class:`Result` of one case (see :func:`run_case`)."""
    p = _scene_params(case, steps_per_period=case.get("steps_per_period", steps_per_period),
                      periods=periods, amplitude=amplitude)
    try:
        plan = lattice_mode.plan(p)
    except lattice_mode.NullModeError as err:
        return _null_result(case, p, err, t_cap=t_cap)
    if plan["run"]["t_end_requested"] > t_cap:
        p = dataclasses.replace(p, t_end=float(t_cap))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lattice_mode.RunCappedWarning)   # in run_capped
        ds = simulate.run("lattice_mode", progress=False, **dataclasses.asdict(p))
    wall = time.perf_counter() - t0
    a = ds.attrs
    amp = np.asarray(ds.mode_amplitude.values)
    kv = np.asarray(a["kvec"], float).reshape(-1)
    return Result(
        omega_max_lattice=float(a["omega_max_lattice"]),
        growth_max_lattice=float(a["growth_max_lattice"]),
        t_max=min(float(t_cap), float(a["t_cap"])), status="ok",
        steps_per_period=round(float(a["mode_time"]) / float(a["dt"])),
        periods=float(a["periods_run"]), omega2_planned=plan["omega2"].real,
        omega2_measured=float(a["omega2_measured"]),
        omega2_measured_fd=float(a["omega2_measured_fd"]),
        fit_residual=float(a["fit_residual"]), fit_form=str(a["fit_form"]),
        dt=float(a["dt"]), duration=float(a["t_end"]), k=float(a["k"]),
        n_particles=int(a["n_particles"]), wall_time=wall,
        growth_factor=float(np.max(np.abs(amp)) / abs(amp[0])),
        final_ratio=float(amp[-1] / amp[0]),
        energy_drift_relative=float(a["energy_drift_relative"]),
        dt_max=float(a["dt_max"]), dt_limited=int(a["dt_limited"]),
        run_capped=int(a["run_capped"]),
        **{f"omega2_{m}": float(a[f"omega2_{m}"]) for m in PREDICTIONS},
        omega2_full_local_imag=float(a.get("omega2_full_local_imag", 0.0)),
        kx=float(kv[0]), ky=float(kv[1]) if kv.size > 1 else 0.0)


def _job(case, opts):
    return run_case(case, **opts)


def _column(key, vals):
    """One column of the Dataset: typed by :class:`Result` or :data:`CASE_META`; other
    case keys as given (strings as str)."""
    typ = _RESULT_TYPES.get(key) or CASE_META.get(key)
    if typ is float:
        return np.asarray([np.nan if v is None else v for v in vals], float)
    if typ is str or any(isinstance(v, str) for v in vals):
        return np.asarray(["" if v is None else str(v) for v in vals], dtype=str)
    return np.asarray(vals)


def to_dataset(rows, *, options):
    """Rows of :func:`run_case` → Dataset on ``case`` with differences and verdicts."""
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    cols = {k: _column(k, [r.get(k) for r in rows]) for k in keys}
    ds = xr.Dataset({k: ("case", v) for k, v in cols.items()},
                    coords={"case": np.arange(len(rows))})
    meas = ds.omega2_measured
    ds["omega2_measured_dt0"] = ("case", leapfrog_true_omega2(meas.values, ds.dt.values))
    scale = np.maximum(np.abs(meas), 1e-300)
    tol = np.maximum(REL_TOL * np.abs(meas), ABS_TOL)
    ran = ds.status == "ok"
    is_long = (ds.branch == "longitudinal") & ran
    fixed_h = ds.h_mode == "fixed"          # the one-branch models exist for fixed h only
    for m in PREDICTIONS:
        d = ds[f"omega2_{m}"] - meas
        ds[f"abs_diff_{m}"] = d
        ds[f"rel_diff_{m}"] = d / scale
        ds[f"abs_diff_dt0_{m}"] = ds[f"omega2_{m}"] - ds.omega2_measured_dt0
        ds[f"applies_{m}"] = is_long & fixed_h if m in ONE_BRANCH else ran
        ds[f"match_{m}"] = (np.abs(d) <= tol) & ds[f"applies_{m}"]
    ds["tolerance"] = ("case", tol.values)
    ds["integrator_rel_error_estimate"] = ds.omega2_measured * ds.dt**2 / 12
    for name, (units, long_name) in _descriptions().items():
        if name in ds.variables:
            ds[name].attrs.update({"long_name": long_name}
                                  | ({"units": units} if units else {}))
    ds.attrs.update({
        "title": "cross-check: dispersion models against the time-domain solver",
        "models": ",".join(PREDICTIONS), "rel_tol": REL_TOL, "abs_tol": ABS_TOL,
        "match_rule": "|omega2_model - omega2_measured| <= max(rel_tol |omega2_measured|, "
                      "abs_tol); paper/longitudinal apply to the longitudinal branch of "
                      "fixed h only",
        "local_R_in_solver": 1, "integrator": INTEGRATOR,
        "density": "summation with h fixed, unless a case's h_mode/density say otherwise",
        "unit_system": "dp = rho0 = c0 = 1",
        "comment": "details and results: docs/cross_check.md",
        **param_attrs(options),
    })
    return ds


def _descriptions():
    """(units, long_name) of every variable :func:`to_dataset` writes."""
    out = {f.name: (f.metadata["units"], f.metadata["long_name"])
           for f in dataclasses.fields(Result)}
    out.update(CASE_FIELDS)
    out.update({
        "case": ("1", "case index"),
        "omega2_measured_dt0": ("(c0/dp)^2", "measured omega^2 with the leapfrog's exact "
                                "phase error (4/dt^2) sin^2(w dt/2) removed"),
        "tolerance": ("(c0/dp)^2", "match tolerance max(rel_tol |omega2|, abs_tol)"),
        "integrator_rel_error_estimate": ("(c0/dp)^2", "leapfrog error estimate "
                                          "omega^2 dt^2/12")})
    for m in PREDICTIONS:
        out.update({
            f"abs_diff_{m}": ("(c0/dp)^2", f"omega2_{m} - omega2_measured"),
            f"rel_diff_{m}": ("1", f"(omega2_{m} - omega2_measured) / |omega2_measured|"),
            f"abs_diff_dt0_{m}": ("(c0/dp)^2", f"omega2_{m} - omega2_measured_dt0"),
            f"applies_{m}": ("1", f"1 where the {m} model describes the seeded branch"),
            f"match_{m}": ("1", f"1 where {m} matches the measurement (match_rule)")})
    return out


def check_scheduler(scheduler):
    """ValueError unless ``scheduler`` is None, a local scheduler name, a
    ``distributed.Client`` or an address ``tcp://host:port`` (also tls, inproc, ucx)."""
    if scheduler is None or scheduler in ("threads", "sync", "processes"):
        return
    if hasattr(scheduler, "submit"):                   # a distributed.Client
        return
    if not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"scheduler must be omitted, 'threads', 'sync', 'processes' or an "
                         f"address like tcp://host:port, got {scheduler!r}")


def compute(cases, *, steps_per_period=DEFAULTS["steps_per_period"],
            periods=DEFAULTS["periods"], t_cap=DEFAULTS["t_cap"],
            amplitude=DEFAULTS["amplitude"], scheduler="processes", progress=True):
    """Run every case as an independent dask task and gather the Dataset.

    Parameters
    ----------
    cases : list of dict
        From :func:`~studies.cross_check.case_table`, ``quick_table``, ``dt_cases``,
        ``spot_cases``, ``unstable_cases`` (concatenate as wanted).
    steps_per_period, periods, t_cap, amplitude
        Run options (see :func:`run_case`).
    scheduler : None, "threads", "sync", "processes", address or distributed.Client
        ``processes`` (default) uses every local core (the solver holds the GIL, so
        threads give no speed-up); an address runs on an existing dask.distributed
        cluster.  Results are identical either way.
    progress : bool
        Progress bar on stderr.

    Returns
    -------
    xarray.Dataset
        On dim ``case``: the case parameters, ``omega2_measured`` (and ``_dt0``, the
        leapfrog phase error removed), ``omega2_<model>``, ``abs_diff_<model>``,
        ``rel_diff_<model>``, ``match_<model>``, ``dt``, ``duration``, …

    Examples
    --------
    >>> from studies.cross_check import quick_table
    >>> ds = compute(quick_table()[:1], scheduler="sync", progress=False)
    >>> bool(ds.match_full_local[0]), ds.sizes["case"]
    (True, 1)
    """
    check_run_options(steps_per_period=steps_per_period, periods=periods, t_cap=t_cap,
                      amplitude=amplitude, delta=0.5)
    check_scheduler(scheduler)
    if len(cases) == 0:
        raise ValueError("cases is empty")
    for c in cases:
        missing = [k for k in SCENE_KEYS + ("group",) if k not in c]
        if missing:
            raise ValueError(f"case {c!r} lacks {missing}")
        check_names("kernel", c["kernel"], dispersion.KERNELS)
        check_names("lattice", c["lattice"], ("chain", "square", "hexagonal", "cubic"))
        check_names("branch", c["branch"], ("longitudinal", "transverse"))
        parse_mode(c["mode"], dispersion.get_lattice(c["lattice"]).dim)
    opts = {"steps_per_period": steps_per_period, "periods": periods, "t_cap": t_cap,
            "amplitude": amplitude}
    rows = compute_chunks(_job, [{"case": c, "opts": opts} for c in cases],
                          scheduler=scheduler, progress=progress)
    return to_dataset(rows, options=opts)

