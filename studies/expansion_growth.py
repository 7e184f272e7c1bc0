"""Study: the 1D expansion's instability explained by the dispersion engine (≈ 80 s on 2 cores).

``python -m studies.expansion_growth [--quick] [--out DIR] [--scheduler ...]`` runs the
``expansion_1d`` scene without viscosity (α = 0) in every h mode and compares it with
the public engine (:func:`dispersion.omega2`, :func:`dispersion.critical_eps` with the
same ``h_mode``, ``density``, ``dp_follows_h``):

``rate``
    Seed 1e-8 Δp (linear to t ≈ 5).  At every snapshot the *frozen instantaneous state*
    of the run — central density ρ_c, smoothing length h_c, spacing Δ = Δp₀(1 + ζ₀t) —
    goes to the engine as a perfect chain (ρ̄ = ρ_c, h̄/Δp = h_c/Δ, mass m/(ρ₀Δ), Δp of
    f = (h_c/1.5)/Δ as the Momentum term has it, or Δp₀/Δ when it is fixed; the
    continuity density drifts 1.5 % / 3.8 % above (4.3) by t = 1.5 / 4.5, so the
    run's ρ_c and h_c are not the exact path's): the predicted rate is the fastest growth over k,
    γ c₀/Δ (time units of the scene).  The measured rate is d ln A/dt of the largest
    Fourier amplitude A (k > 0.3/Δ) of the displacement from the exact motion,
    ξ_a = x_a − x₀_a(1 + ζ₀t), over the interior |x₀| < 0.6 L (Hann window), fitted over
    ±0.25 time units.  Compared where the growing mode dominates the seed (A > 10 A(0)),
    is still linear (max|ξ|/Δ < 0.02) and the prediction grows (γ > 0.5).
``seed``
    Variable h, ε = 0.2: the onset (central density 10 % off (4.3)) against the seed
    size 0, 1e-10 … 1e-2 Δp, beside the linear prediction t_on(s): ∫γ dt from the
    measured onset of the 1e-6 seed to t_on(s) equals ln(1e-6/s), γ(t) the engine's
    fastest rate along the exact path (ρ̄ = ρ₀/(1 + ζ₀t), h = 1.5 m/ρ).
``remedy``
    Seed 1e-6 Δp to t = 5: variable h (the scene's default), Δp of f fixed at Δp₀, a
    global h(t) = 1.5⟨m/ρ⟩, h fixed, grad-h, the paper's α = 1; and variable h at
    larger ε (0.25 … 0.8).  A run *holds* when max_{t ≤ 5} |ρ_c/ρ_exact − 1| ≤ 5 %; the
    smallest ε that holds is printed beside the engine's ε_c along the path (the
    largest ε_c over ρ̄/ρ₀ = 1/(1 + ζ₀t), t ≤ 5).

Every run's Dataset is saved (``runs/``; a run stopped by the solver's health checks
keeps its last good state and its message), the comparison in
``expansion_growth.nc`` (self-describing), figures from that file only
(:mod:`figures.expansion_growth_figs`) and the table in ``expansion_growth_table.txt``.
``--quick``: tiny sizes (smoke test).  Findings: ``docs/expansion_growth.md``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

import dispersion
import simulate
from dispersion.io import atomic_write_text
from simulate.scenes.expansion_1d import exact_rho
from simulate.solver import SimulationError

from ._common import add_common_args, cli, closing, compute_chunks, connect, fail, output_dir, save

__all__ = ["SMOKE", "jobs", "main", "measured_rate", "predicted_rate", "run_job",
           "onset_prediction"]

#: A tiny run for the smoke test of every study.
SMOKE = ["--quick", "--quiet", "--scheduler", "sync"]

H_OVER_DP, N_EXP = 1.5, 4.0            # the scene's defaults
T_RATE, T_HOLD = (1.5, 4.5), 5.0       # comparison window; the remedies' horizon
HOLD_TOL, ONSET_TOL = 0.05, 0.10       # "holds": ≤ 5 % off (4.3); onset: 10 % off
LINEAR_MAX, DOMINANT, GROWS = 0.02, 10.0, 0.5
EPS_SCAN = (0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8)
K_GRID = np.linspace(0.02, np.pi, 158)          # 1/Δ (current spacing)

#: rate runs: (label, scene params); seed 1e-8, α = 0
RATE = (("variable eps=0.2", dict(h_mode="variable", eps=0.2)),
        ("variable eps=0", dict(h_mode="variable", eps=0.0)),
        ("variable dp fixed eps=0.2", dict(h_mode="variable", eps=0.2, dp_follows_h=False)),
        ("grad_h eps=0.2", dict(h_mode="grad_h", eps=0.2, density="summation")),
        ("grad_h eps=0", dict(h_mode="grad_h", eps=0.0, density="summation")),
        ("global eps=0", dict(h_mode="global", eps=0.0)),
        ("global eps=0.2", dict(h_mode="global", eps=0.2)),
        ("fixed eps=0", dict(h_mode="fixed", eps=0.0)))
SEEDS = (0.0, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2)
REMEDY = (("variable (scene default)", dict(h_mode="variable", eps=0.2)),
          ("variable, dp of f fixed", dict(h_mode="variable", eps=0.2, dp_follows_h=False)),
          ("global h(t)", dict(h_mode="global", eps=0.2)),
          ("h fixed", dict(h_mode="fixed", eps=0.2)),
          ("grad_h", dict(h_mode="grad_h", eps=0.2, density="summation")),
          ("variable, alpha=1 (paper)", dict(h_mode="variable", eps=0.2, alpha=1.0)))


def jobs(*, quick=False):
    """The runs: a list of :func:`run_job` keyword dicts (without ``folder``).

    Examples
    --------
    >>> len(jobs()), len(jobs(quick=True))
    (27, 4)
    """
    base = dict(half_length=2.0, t_end=1.0) if quick else dict(t_end=T_HOLD)
    out = []
    for label, p in RATE[:2] if quick else RATE:
        out.append(dict(group="rate", label=label, params={"alpha": 0.0, "seed": 1e-8,
                                                           **base, **p}))
    for s in (1e-6,) if quick else SEEDS:
        out.append(dict(group="seed", label=f"seed={s:g}",
                        params={"alpha": 0.0, "h_mode": "variable", "eps": 0.2, "seed": s,
                                **base, **({} if quick else {"t_end": 9.0})}))
    rem = list(REMEDY) + [(f"variable eps={e:g}", dict(h_mode="variable", eps=e))
                          for e in EPS_SCAN]
    for label, p in rem[:1] if quick else rem:
        out.append(dict(group="remedy", label=label,
                        params={"alpha": 0.0, "seed": 1e-6, **base, **p}))
    for i, j in enumerate(out):
        j["file"] = f"{j['group']}_{i:02d}.nc"
    return out


# ------------------------------------------------------------------ the engine's side
def _engine_rate(*, h_mode, density, follows, rho_ratio, h_over_dp, mass, dp_f, eps, n):
    """Fastest growth rate over K_GRID (c₀/Δp) and its k; NaN where the engine cannot
    describe the state (h/Δp below the kernel's W(Δp) > 0 limit: h fixed late on)."""
    kw = dict(lattice="chain", n=n, eps=eps, eos="linear", rho_ratio=rho_ratio,
              h_over_dp=h_over_dp, model="full", local_R=True, dp_f=dp_f, density=density)
    if h_mode in ("variable", "grad_h"):
        kw.update(h_mode=h_mode, dp_follows_h=bool(follows))
    if density == "continuity":
        kw["mass"] = mass
    try:
        w2 = np.asarray(dispersion.omega2(K_GRID, **kw).values).astype(complex)
    except ValueError:
        return np.nan, np.nan
    g = np.abs(np.sqrt(w2).imag).max(axis=-1)
    i = int(np.argmax(g))
    return float(g[i]), float(K_GRID[i])


def _dp_f(p, h, spacing):
    """The Δp of f the solver uses, in current spacings: h/``h_over_dp`` (the Momentum
    term's η_f, whatever the h mode) or the initial Δp₀ when it does not follow h."""
    return (h / p["h_over_dp"] if p["dp_follows_h"] else p["dp"]) / spacing


def predicted_rate(ds, p):
    """(rate, k) at every snapshot from the frozen state of the run (module docstring).

    ``p`` is the run's scene parameters (with defaults).  Rate in 1/time of the scene,
    k in 1/Δ (current spacing).
    """
    x0 = _x0(p)
    centre = np.abs(x0) < 0.2 * p["half_length"]
    t = ds.time.values
    rates, ks = np.full(t.size, np.nan), np.full(t.size, np.nan)
    for i, tt in enumerate(t):
        spacing = p["dp"] * (1 + p["zeta0"] * tt)
        rho_c = float(np.mean(ds.rho.values[i, centre]))
        h_c = float(np.mean(ds.h.values[i, centre]))
        if not np.isfinite(rho_c + h_c):
            continue
        g, k = _engine_rate(h_mode=p["h_mode"], density=p["density"],
                            follows=p["dp_follows_h"], rho_ratio=rho_c / p["rho0"],
                            h_over_dp=h_c / spacing, mass=p["dp"] / spacing,
                            dp_f=_dp_f(p, h_c, spacing), eps=p["eps"], n=p["n"])
        rates[i], ks[i] = g * p["c0"] / spacing, k
    return rates, ks


def path_rate(t, *, eps=0.2, n=N_EXP, h_over_dp=H_OVER_DP, rho0=10.0, dp=0.1, c0=1.0):
    """The engine's fastest rate along the *exact* path, variable h (for the onsets).

    Examples
    --------
    >>> round(float(path_rate([2.0])[0]), 2)
    3.78
    """
    out = []
    for tt in np.atleast_1d(np.asarray(t, float)):
        r = 1.0 / (1.0 + tt)
        g, _ = _engine_rate(h_mode="variable", density="continuity", follows=True,
                            rho_ratio=r, h_over_dp=h_over_dp, mass=r, dp_f=1.0, eps=eps, n=n)
        out.append(g * c0 / (dp / r))
    return np.asarray(out)


def onset_prediction(seeds, *, t_ref, seed_ref, times, rates):
    """Linear-growth onsets: t_on(s) with ∫_{t_ref}^{t_on} γ dt = ln(seed_ref/s).

    Examples
    --------
    A constant rate 2: a seed 100 times smaller starts ln(100)/2 later.

    >>> t = np.linspace(0, 10, 1001)
    >>> onset_prediction([1e-8], t_ref=3.0, seed_ref=1e-6, times=t, rates=np.full(t.size, 2.0))
    array([5.30258509])
    """
    G = np.concatenate([[0.0], np.cumsum(0.5 * (rates[1:] + rates[:-1]) * np.diff(times))])
    g_ref = np.interp(t_ref, times, G)
    out = []
    for s in np.atleast_1d(seeds):
        if s <= 0:
            out.append(np.nan)
            continue
        target = g_ref + np.log(seed_ref / s)
        out.append(float(np.interp(target, G, times, right=np.nan, left=np.nan)))
    return np.asarray(out)


# ------------------------------------------------------------------ the run's side
def _x0(p):
    N = int(round(2 * p["half_length"] / p["dp"]))
    return -p["half_length"] + (np.arange(N) + 0.5) * p["dp"]


def measured_rate(ds, p, *, window=0.25, interior=0.6):
    """(rate, k, amplitude, max|ξ|/Δ) at every snapshot from the Fourier analysis of the
    displacement from the exact motion (module docstring).

    Examples
    --------
    A synthetic run whose interior displacement grows as e^{3t} at k = π/2:

    >>> p = dict(half_length=2.0, dp=0.1, zeta0=1.0)
    >>> x0 = _x0(p); t = np.arange(0, 2.01, 0.1)
    >>> x = x0 * (1 + t[:, None]) + 1e-9 * np.exp(3 * t[:, None]) * np.cos(np.pi / 2 * np.arange(x0.size))
    >>> r, k, A, lin = measured_rate(xr.Dataset({"x": (("time", "particle"), x)}, coords={"time": t}), p)
    >>> round(float(r[10]), 6), round(float(k[10]), 4)
    (3.0, 1.5708)
    """
    x0 = _x0(p)
    sel = np.abs(x0) < interior * p["half_length"]
    t = ds.time.values
    xi = ds.x.values[:, sel] - x0[sel][None, :] * (1 + p["zeta0"] * t[:, None])
    n = int(sel.sum())
    F = np.abs(np.fft.rfft(xi * np.hanning(n), axis=1))
    k = 2 * np.pi * np.fft.rfftfreq(n)
    band = k > 0.3
    A = F[:, band].max(axis=1)
    kpk = k[band][F[:, band].argmax(axis=1)]
    lnA = np.log(np.maximum(A, 1e-300))
    rate = np.full(t.size, np.nan)
    for i, tt in enumerate(t):
        w = np.abs(t - tt) <= window + 1e-9
        if w.sum() >= 3 and np.all(np.isfinite(lnA[w])):
            rate[i] = np.polyfit(t[w], lnA[w], 1)[0]
    lin = np.max(np.abs(xi), axis=1) / (p["dp"] * (1 + p["zeta0"] * t))
    return rate, kpk, A, lin


def _rho_dev(ds, p):
    t = ds.step_time.values
    return t, np.abs(ds.rho_centre.values / exact_rho(t, p["rho0"], p["zeta0"]) - 1)


def run_job(*, group, label, params, file, folder):
    """Run one case into ``folder/runs/file`` and return its row (metrics, series)."""
    path = Path(folder) / "runs" / file
    status, message = "ok", ""
    try:
        ds = simulate.run("expansion_1d", out=path, progress=False, threads=1, **params)
    except SimulationError as err:
        ds, status, message = err.dataset, "stopped", str(err)
    mod = simulate.get_scene("expansion_1d")
    from dataclasses import asdict
    p = asdict(simulate.make_params(mod, **params))
    t, dev = _rho_dev(ds, p)
    within = t <= T_HOLD + 1e-9
    row = {"group": group, "label": label, "file": f"runs/{file}", "status": status,
           "message": message, "t_stop": float(t[-1]), **{k: p[k] for k in (
               "h_mode", "density", "eps", "alpha", "seed")},
           "dp_follows_h": int(p["dp_follows_h"]),
           "rho_err": float(np.max(dev[within])),
           "holds": int(np.max(dev[within]) <= HOLD_TOL and t[-1] >= T_HOLD - 1e-9),
           "onset": float(t[np.argmax(dev > ONSET_TOL)]) if np.any(dev > ONSET_TOL)
           else float("nan"),
           "dev_time": t, "dev": dev}
    if group == "rate":
        rate, kpk, A, lin = measured_rate(ds, p)
        pred, kp = predicted_rate(ds, p)
        row.update(time=ds.time.values, rate_measured=rate, k_measured=kpk, amplitude=A,
                   disp_max=lin, rate_predicted=pred, k_predicted=kp)
    return row


# ------------------------------------------------------------------ gathering
_RATE_VARS = {
    "rate_measured": ("1/time", "d ln A/dt of the largest Fourier amplitude A of the "
                      "interior displacement from the exact motion (k > 0.3/spacing)"),
    "rate_predicted": ("1/time", "fastest growth rate of the engine at the run's frozen "
                       "state (same h_mode, density, dp_follows_h), gamma c0/spacing"),
    "k_measured": ("1/spacing", "wavenumber of the largest Fourier amplitude"),
    "k_predicted": ("1/spacing", "wavenumber of the engine's fastest mode"),
    "amplitude": ("length", "largest Fourier amplitude A (Hann window)"),
    "disp_max": ("1", "max |displacement from the exact motion| / current spacing"),
    "compared": ("1", f"1 where compared: A > {DOMINANT:g} A(0), disp_max < {LINEAR_MAX:g}, "
                 f"rate_predicted > {GROWS:g}"),
    "rate_rel_error": ("1", "rate_measured / rate_predicted - 1 where compared"),
    "rate_max_rel_error_window": ("1", f"max |rate_rel_error| for t in [{T_RATE[0]:g}, "
                                  f"{T_RATE[1]:g}]"),
    "rate_compared_in_window": ("1", f"snapshots compared in t in [{T_RATE[0]:g}, "
                                f"{T_RATE[1]:g}]"),
    "run": ("1", "run index"), "rate_run": ("1", "run index of a rate run"),
}
_RUN_VARS = {
    "group": (None, "rate, seed or remedy"), "label": (None, "the case"),
    "file": (None, "the run's own Dataset"), "status": (None, "ok, or stopped (health check)"),
    "message": (None, "why a stopped run stopped"),
    "t_stop": ("time", "last time reached"), "h_mode": (None, "smoothing-length mode"),
    "density": (None, "continuity or summation"), "eps": ("1", "artificial pressure epsilon"),
    "alpha": ("1", "viscosity alpha"), "seed": ("dp", "random displacement seed"),
    "dp_follows_h": ("1", "1: dp of f follows h; 0: fixed at the initial spacing"),
    "rho_err": ("1", f"max |rho_centre/rho_exact - 1| for t <= {T_HOLD:g}"),
    "holds": ("1", f"1 where rho_err <= {HOLD_TOL:g} and the run reached t = {T_HOLD:g}"),
    "onset": ("time", f"first t with |rho_centre/rho_exact - 1| > {ONSET_TOL:g}"),
    "onset_predicted": ("time", "linear-growth onset from the 1e-6 seed's (seed group)"),
}


def gather(rows, *, quick=False):
    """The comparison Dataset (dims ``run``, ``rate_run`` × ``time``, ``t_dev``,
    ``path``) and its headline numbers in attrs."""
    ds = xr.Dataset(coords={"run": np.arange(len(rows))},
                    attrs={"rate_window": np.asarray(T_RATE, float)})
    for k in ("group", "label", "file", "status", "message", "h_mode", "density"):
        ds[k] = ("run", np.asarray([r[k] for r in rows], dtype=str))
    for k in ("t_stop", "eps", "alpha", "seed", "rho_err", "onset"):
        ds[k] = ("run", np.asarray([r[k] for r in rows], float))
    for k in ("dp_follows_h", "holds"):
        ds[k] = ("run", np.asarray([r[k] for r in rows], np.int32))
    t_dev = np.round(np.arange(0.0, max(r["t_stop"] for r in rows) + 1e-9, 0.05), 10)
    ds = ds.assign_coords(t_dev=("t_dev", t_dev, {"units": "time",
                                                  "long_name": "time of rho_dev"}))
    ds["rho_dev"] = (("run", "t_dev"), np.stack([np.interp(t_dev, r["dev_time"], r["dev"],
                                                           right=np.nan) for r in rows]),
                     {"units": "1", "long_name": "|rho_centre/rho_exact - 1|, (4.3)"})
    rr = [i for i, r in enumerate(rows) if r["group"] == "rate"]
    if rr:
        t = max((rows[i]["time"] for i in rr), key=len)
        ds = ds.assign_coords(time=("time", t, {"units": "time", "long_name": "snapshot time"}),
                              rate_run=("rate_run", np.asarray(rr), {"long_name": "run index"}))
        for k in ("rate_measured", "rate_predicted", "k_measured", "k_predicted",
                  "amplitude", "disp_max"):
            ds[k] = (("rate_run", "time"), np.stack([_pad(rows[i][k], t.size) for i in rr]))
        A0 = ds.amplitude.isel(time=0)
        cmp = (ds.amplitude > DOMINANT * A0) & (ds.disp_max < LINEAR_MAX) & (
            ds.rate_predicted > GROWS) & np.isfinite(ds.rate_measured)
        ds["compared"] = cmp.astype(np.int32)
        ds["rate_rel_error"] = (ds.rate_measured / ds.rate_predicted - 1).where(cmp)
        win = (ds.time >= T_RATE[0] - 1e-9) & (ds.time <= T_RATE[1] + 1e-9)
        err = np.abs(ds.rate_rel_error.where(win))
        ds["rate_max_rel_error_window"] = err.max("time")
        ds["rate_compared_in_window"] = (cmp & win).sum("time").astype(np.int32)
        first = [j for j, i in enumerate(rr) if rows[i]["label"] == RATE[0][0]]
        if first:
            ds.attrs["rate_reference_case_max_rel_error"] = float(
                ds.rate_max_rel_error_window.values[first[0]])
            ds.attrs["rate_reference_case_compared_times"] = int(
                ds.rate_compared_in_window.values[first[0]])
    # seed group: onsets against the linear prediction
    sr = [i for i, r in enumerate(rows) if r["group"] == "seed"]
    onset_pred = np.full(len(rows), np.nan)
    ref = [i for i in sr if rows[i]["seed"] == 1e-6 and np.isfinite(rows[i]["onset"])]
    tp = np.linspace(0.0, 9.0, 10 if quick else 91)
    gp = path_rate(tp)
    ds = ds.assign_coords(path_time=("path_time", tp, {"units": "time",
                                                       "long_name": "time on the exact path"}))
    ds["path_rate"] = ("path_time", gp, {"units": "1/time", "long_name":
                       "engine's fastest rate on the exact path, variable h, eps = 0.2"})
    if ref:
        pred = onset_prediction([rows[i]["seed"] for i in sr], t_ref=rows[ref[0]]["onset"],
                                seed_ref=1e-6, times=tp, rates=gp)
        onset_pred[sr] = pred
    ds["onset_predicted"] = ("run", onset_pred)
    # the engine's ε_c along the path (t ≤ 5) in each h mode
    te = np.linspace(0.0, T_HOLD, 3 if quick else 11)
    ds = ds.assign_coords(eps_time=("eps_time", te, {"units": "time",
                                                     "long_name": "time on the exact path"}))
    for mode, dens in (("fixed", "continuity"), ("variable", "continuity"),
                       ("grad_h", "summation")):
        ec = dispersion.critical_eps(lattice="chain", h_over_dp=H_OVER_DP, n=N_EXP,
                                     eos="linear", rho_ratio=1.0 / (1.0 + te), eps=0.2,
                                     **({} if mode == "fixed" else {"h_mode": mode}),
                                     density=dens)
        ds[f"eps_crit_{mode}"] = ("eps_time", ec.eps_crit.values, {
            "units": "1", "long_name": f"engine's critical eps, h_mode {mode}, {dens} "
                                       "density, at rho_bar = rho0/(1 + zeta0 t), h = 1.5 m/rho"})
        ds[f"eps_max_{mode}"] = ("eps_time", ec.eps_max.values, {
            "units": "1", "long_name": f"upper end of the stable eps window, h_mode {mode}"})
        ds.attrs[f"eps_crit_path_{mode}"] = float(np.max(ec.eps_crit.values))
    scan = [i for i, r in enumerate(rows) if r["group"] == "remedy" and r["h_mode"] == "variable"
            and r["dp_follows_h"] and r["alpha"] == 0.0]
    held = sorted(rows[i]["eps"] for i in scan if rows[i]["holds"])
    ds.attrs["eps_holds_measured"] = float(held[0]) if held else float("nan")
    ds.attrs["eps_scan"] = np.asarray(sorted(rows[i]["eps"] for i in scan), float)
    for k, (units, long_name) in {**_RATE_VARS, **_RUN_VARS}.items():
        if k in ds:
            ds[k].attrs.update({"long_name": long_name} | ({"units": units} if units else {}))
    return ds


def _pad(a, n):
    out = np.full(n, np.nan)
    out[:min(n, len(a))] = np.asarray(a, float)[:n]
    return out


def _growth(ds, j):
    A = ds.amplitude.values[j]
    A = A[np.isfinite(A)]
    return float(A[-1] / A[0]) if A.size else float("nan")


def table(ds):
    """The printed summary (also saved as text)."""
    lines = []
    if "rate_run" in ds.coords:
        lines.append(f"growth rate of the fastest mode, measured / predicted - 1 (t in "
                     f"[{T_RATE[0]:g}, {T_RATE[1]:g}], where compared), seed 1e-8, alpha 0:")
        for j, i in enumerate(ds.rate_run.values):
            s = ds.rate_rel_error.isel(rate_run=j)
            tt = ds.time.values
            pick = [np.argmin(np.abs(tt - x)) for x in (1.5, 2.5, 3.5, 4.5)]
            vals = " ".join(f"{ds.rate_predicted.values[j, q]:6.3f}/{ds.rate_measured.values[j, q]:6.3f}"
                            for q in pick)
            lines.append(f"  {str(ds.label.values[i]):28s} max |err| "
                         f"{float(ds.rate_max_rel_error_window.values[j]):8.4f} over "
                         f"{int(ds.rate_compared_in_window.values[j]):2d} times; "
                         f"pred/meas at t=1.5,2.5,3.5,4.5: {vals}"
                         + f"; A(end)/A(0) = {_growth(ds, j):.3g}"
                         + ("" if np.isfinite(s.values).any() else "  (never compared)"))
    lines.append("\nonset (central density 10 % off) against the seed, variable h, eps 0.2, "
                 "alpha 0: measured / linear prediction")
    for i in np.flatnonzero(ds.group.values == "seed"):
        lines.append(f"  seed {ds.seed.values[i]:8.0e}: {ds.onset.values[i]:6.3f} / "
                     f"{ds.onset_predicted.values[i]:6.3f}  (run to t = {ds.t_stop.values[i]:g})")
    lines.append(f"\nremedies, seed 1e-6, max |rho_c/rho_exact - 1| for t <= {T_HOLD:g} "
                 f"(holds: <= {HOLD_TOL:g} and the run reached t = {T_HOLD:g}):")
    for i in np.flatnonzero(ds.group.values == "remedy"):
        lines.append(f"  {str(ds.label.values[i]):28s} {ds.rho_err.values[i]:10.3e}  "
                     f"{'holds' if ds.holds.values[i] else 'fails'}  onset "
                     f"{ds.onset.values[i]:6.3f}  {ds.status.values[i]}"
                     + (f" at t = {ds.t_stop.values[i]:.3f}" if ds.status.values[i] != "ok"
                        else "")
                     + (f"  (run only to t = {ds.t_stop.values[i]:g} < {T_HOLD:g})"
                        if ds.t_stop.values[i] < T_HOLD - 1e-9 else ""))
    lines.append(f"\nsmallest eps of the scan {[float(e) for e in np.atleast_1d(ds.attrs['eps_scan'])]} that holds to t = "
                 f"{T_HOLD:g}: {ds.attrs['eps_holds_measured']:g}; engine's eps_c along the "
                 f"path (max over t <= {T_HOLD:g}): variable {ds.attrs['eps_crit_path_variable']:.4f}"
                 f", fixed h {ds.attrs['eps_crit_path_fixed']:.4f}, grad_h "
                 f"{ds.attrs['eps_crit_path_grad_h']:.4f}")
    return "\n".join(lines)


def main(argv=None):
    """Command line (``python -m studies.expansion_growth --help``); returns the Dataset."""
    ap = argparse.ArgumentParser(prog="python -m studies.expansion_growth",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    add_common_args(ap, name="expansion_growth", local="processes")
    args = ap.parse_args(argv)
    try:
        folder = output_dir(args.out)
        output_dir(folder / "runs")
        scheduler = connect(args.scheduler or "processes")
    except ValueError as exc:
        fail(ap, exc)
    todo = jobs(quick=args.quick)
    with closing(scheduler):
        rows = compute_chunks(run_job, [dict(j, folder=str(folder)) for j in todo],
                              scheduler=scheduler, progress=not args.quiet)
    ds = gather(rows, quick=args.quick)
    path = save(ds, folder / "expansion_growth.nc", source="python -m studies.expansion_growth",
                argv=argv, title="1D expansion: growth of the fastest mode against the "
                                 "engine's frozen-state prediction, per h mode and eps",
                params={"quick": args.quick, "h_over_dp": H_OVER_DP, "n": N_EXP,
                        "hold_tol": HOLD_TOL, "onset_tol": ONSET_TOL},
                comment="time, length in the expansion scene's units; spacing = dp (1 + "
                        "zeta0 t); each run's own Dataset is the file named in 'file'; "
                        "docs/expansion_growth.md")
    from figures import expansion_growth_figs as F
    F.draw_all(path, folder)
    text = table(ds)
    print(text)
    atomic_write_text(text + "\n", folder / "expansion_growth_table.txt")
    return ds


if __name__ == "__main__":
    cli(main, "python -m studies.expansion_growth")
