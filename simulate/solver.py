"""The time loop: step a Model from a State, check health, record snapshots and diagnostics.

:func:`integrate` returns an :class:`xarray.Dataset` with snapshots (``x``, ``v``,
``rho``, ``P`` over ``time``, ``particle`` [, ``dim``]) and per-step diagnostics on
``step`` (time, dt, energies, momentum, minimum pair distance).  A NaN, an
exploding or non-positive density or a CFL violation raises
:class:`SimulationError`, whose ``dataset`` holds everything up to the last
good state (saved as the final snapshot).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from dispersion.io import netcdf_safe

from .integrators import INTEGRATORS
from .progress import Progress

__all__ = ["SimulationError", "cfl_bound", "integrate", "netcdf_safe"]


class SimulationError(RuntimeError):
    """The run stopped on a health check; ``.dataset`` holds the output so far."""

    def __init__(self, message, dataset=None):
        super().__init__(message)
        self.dataset = dataset


def cfl_bound(ctx):
    """Largest stable step: min over particles of h/(c + 0.6(αc + β μ_max)) and
    0.25 √(h/|a|) (Monaghan 1992 sec. 10, Courant number 1)."""
    h = ctx.h
    c = ctx.aux.get("c", np.zeros_like(h))
    alpha, beta = ctx.aux.get("visc", (0.0, 0.0))
    mu = ctx.aux.get("mu_max", 0.0)
    with np.errstate(divide="ignore"):
        t1 = np.min(h / (c + 0.6 * (alpha * c + beta * mu)))
        a = np.sqrt(np.einsum("ij,ij->i", ctx.rates["v"], ctx.rates["v"]))
        t2 = 0.25 * np.min(np.sqrt(h / np.where(a > 0, a, np.nan)), initial=np.inf) \
            if np.any(a > 0) else np.inf
    return float(min(t1, t2))


def _health(state, ctx, rho_limit):
    for name, arr in list(state.fields.items()) + list(ctx.rates.items()):
        a = np.asarray(arr)
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            return f"non-finite {name!r} at particle {int(bad[0])} (t = {state.t:.6g})"
    rho = ctx.rho
    if np.any(rho <= 0):
        a = int(np.argmin(rho))
        return f"non-positive density rho = {rho[a]:.6g} at particle {a} (t = {state.t:.6g})"
    if np.max(rho) > rho_limit:
        a = int(np.argmax(rho))
        return (f"exploding density rho = {rho[a]:.6g} > {rho_limit:.6g} at particle {a} "
                f"(t = {state.t:.6g})")
    return None


def integrate(model, state, *, integrator="leapfrog", dt=None, cfl=0.25, cfl_limit=1.0,
              steps=None, t_end=None, snapshot_times=None, rho_limit_factor=10.0,
              diagnostics=None, progress=True, label="") -> xr.Dataset:
    """Integrate ``model`` from ``state``.

    Parameters
    ----------
    model : Model
    state : State
    integrator : {"leapfrog", "leapfrog1", "midpoint"}
    dt : float, optional
        Fixed step; None uses ``cfl`` × :func:`cfl_bound` each step.
    cfl : float
        Courant number of the adaptive step.
    cfl_limit : float
        A fixed ``dt`` above ``cfl_limit`` × :func:`cfl_bound` stops the run.
    steps, t_end : int, float
        Stop after this many steps or at this time (one of them required; both:
        whichever first).
    snapshot_times : sequence of float, optional
        Times to save; the step is shortened to land on each.  Default: start and end.
    rho_limit_factor : float
        Density above this factor × the initial maximum stops the run.
    diagnostics : callable, optional
        ``f(state, ctx) -> dict`` of extra per-step scalars.
    progress : bool

    Returns
    -------
    xarray.Dataset
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}; choose one of {sorted(INTEGRATORS)}")
    if steps is None and t_end is None:
        raise ValueError("give steps or t_end")
    if steps is not None and (int(steps) != steps or steps < 0):
        raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
    if t_end is not None and (not np.isfinite(t_end) or t_end < state.t):
        raise ValueError(f"t_end must be finite and >= the start time {state.t}, got {t_end!r}")
    if dt is not None and (not np.isfinite(dt) or dt <= 0):
        raise ValueError(f"dt must be positive, got {dt!r}")
    if not np.isfinite(cfl) or cfl <= 0:
        raise ValueError(f"cfl must be positive, got {cfl!r}")
    step_fn = INTEGRATORS[integrator]
    model.reset()
    ctx = model.rates(state)
    state = state.replace(**ctx.derived)
    bound = cfl_bound(ctx)
    if dt is not None and dt > cfl_limit * bound:
        raise ValueError(f"dt={dt!r} is above the CFL bound {cfl_limit * bound:.6g} "
                         f"(cfl_limit={cfl_limit} x min h/(c + ...)) of the initial state")
    rho_limit = rho_limit_factor * float(np.max(ctx.rho))
    t_stop = np.inf if t_end is None else float(t_end)
    n_stop = np.inf if steps is None else int(steps)
    snaps_req = sorted(set([state.t] + ([] if snapshot_times is None
                                       else [float(s) for s in snapshot_times])))
    snaps_req = [s for s in snaps_req if s <= t_stop + 1e-12]
    snaps, diag = [], []
    next_snap = 0
    e_visc = 0.0
    w_ap = 0.0
    bar = Progress(n_stop if t_end is None else t_stop - state.t, label=label,
                   enabled=progress)
    t0 = state.t
    k = 0
    message = None

    def snapshot(s, c):
        snaps.append({"time": s.t, "x": s.x.copy(), "v": s.v.copy(), "rho": s.rho.copy(),
                      "P": np.asarray(c.aux.get("P", np.full(s.n, np.nan))).copy(),
                      "h": np.asarray(c.h).copy()})

    while True:
        # ---- state and ctx agree here: record, check, choose dt
        m = state.m
        e_kin = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", state.v, state.v)))
        e_int = float(np.sum(m * ctx.aux["u_fn"](state.rho))) if "u_fn" in ctx.aux else np.nan
        e_ap = ctx.diagnostic("E_ap")
        # E_visc, W_ap: time integrals of the work rates of viscosity and artificial
        # pressure; E_total uses the frozen-R potential of the AP, E_budget its work
        row = {"t": state.t, "E_kin": e_kin, "E_int": e_int, "E_ap": e_ap,
               "E_visc": e_visc, "W_ap": w_ap, "E_total": e_kin + e_int + e_ap - e_visc,
               "E_budget": e_kin + e_int - w_ap - e_visc,
               "momentum": (m[:, None] * state.v).sum(axis=0), "r_min": ctx.aux["r_min"]}
        if diagnostics is not None:
            row.update(diagnostics(state, ctx))
        message = _health(state, ctx, rho_limit)
        if message is None:
            bound = cfl_bound(ctx)
            if dt is not None and dt > cfl_limit * bound:
                message = (f"CFL violation: dt={dt:.6g} > {cfl_limit} x bound {bound:.6g} "
                           f"at t = {state.t:.6g} (step {k}, min pair distance "
                           f"{ctx.aux['r_min']:.4g})")
        if message is not None:
            break
        diag.append(row)
        while next_snap < len(snaps_req) and snaps_req[next_snap] <= state.t + 1e-9 * max(
                1.0, abs(state.t)):
            snapshot(state, ctx)
            next_snap += 1
        if k >= n_stop or state.t >= t_stop - 1e-12 * max(1.0, abs(t_stop)):
            if not snaps or snaps[-1]["time"] != state.t:
                snapshot(state, ctx)
            break
        h_step = dt if dt is not None else cfl * bound
        if next_snap < len(snaps_req):
            h_step = min(h_step, snaps_req[next_snap] - state.t)
        h_step = min(h_step, t_stop - state.t)
        p_visc = ctx.diagnostic("P_visc")
        p_ap = ctx.diagnostic("P_ap")
        good_state, good_ctx = state, ctx
        state, ctx_next = step_fn(model, state, h_step, ctx)
        if ctx_next is None:
            ctx = model.rates(state)
            state = state.replace(**ctx.derived)
        else:
            ctx = ctx_next
        e_visc += 0.5 * h_step * (p_visc + ctx.diagnostic("P_visc"))
        w_ap += 0.5 * h_step * (p_ap + ctx.diagnostic("P_ap"))
        diag[-1]["dt"] = h_step
        k += 1
        bar.update(k if t_end is None else state.t - t0, f"step {k} t={state.t:.4g}")
    bar.close(f"step {k} t={state.t:.4g}" + (" STOPPED" if message else ""))
    if message is not None:
        if diag:
            diag[-1].setdefault("dt", 0.0)
            if k > 0 and (not snaps or snaps[-1]["time"] != good_state.t):
                snapshot(good_state, good_ctx)
    else:
        diag[-1].setdefault("dt", 0.0)
    ds = _dataset(snaps, diag, state.dim)
    ds.attrs.update({"integrator": integrator, "dt_mode": "fixed" if dt is not None else "cfl",
                     "cfl": float(cfl), "steps_done": np.int32(k),
                     "status": "ok" if message is None else "stopped: " + message,
                     "neighbour_searches": np.int32(model._cache["verlet"].searches)})
    for t in model.terms:
        ds.attrs.update({a: netcdf_safe(v) for a, v in t.attrs().items()})
    ds.attrs.update({"model.kernel": model.kernel, "model.h_factor":
                     netcdf_safe(model.h_factor), "model.skin": float(model.skin)})
    if message is not None:
        raise SimulationError(message, ds)
    return ds


def _dataset(snaps, diag, dim):
    for r in diag:
        r.setdefault("dt", 0.0)
    time = np.array([s["time"] for s in snaps])
    vec = ("time", "particle", "dim") if dim > 1 else ("time", "particle")

    def stack(key):
        a = np.stack([s[key] for s in snaps])
        return a[..., 0] if (dim == 1 and a.ndim == 3) else a

    data = {
        "x": (vec, stack("x"), {"long_name": "position"}),
        "v": (vec, stack("v"), {"long_name": "velocity"}),
        "rho": (("time", "particle"), stack("rho"), {"long_name": "density"}),
        "P": (("time", "particle"), stack("P"), {"long_name": "pressure"}),
        "h": (("time", "particle"), stack("h"), {"long_name": "smoothing length"}),
    }
    keys = [k for k in diag[0] if k not in ("t",)]
    data["step_time"] = (("step",), np.array([r["t"] for r in diag]), {"long_name": "time"})
    for key in keys:
        arr = np.array([np.asarray(r.get(key, np.nan)) for r in diag])
        dims = ("step",) if arr.ndim == 1 else ("step", "dim")
        if key == "momentum" and dim == 1:
            arr, dims = arr[:, 0], ("step",)
        data[key] = (dims, arr)
    data["momentum"] = data["momentum"] + ({"long_name": "total linear momentum"},)
    data["r_min"] = data["r_min"] + ({"long_name": "minimum pair distance"},)
    coords = {"time": time, "particle": np.arange(snaps[0]["x"].shape[0]),
              "step": np.arange(len(diag))}
    if dim > 1:
        coords["dim"] = np.arange(dim)
    return xr.Dataset(data, coords=coords)
