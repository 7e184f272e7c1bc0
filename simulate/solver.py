"""The time loop: step a Model from a State, check health, record snapshots and diagnostics.

:func:`integrate` returns an :class:`xarray.Dataset` with snapshots of every state field
— those that evolve (a rate, a derived value, a constraint) over ``time``, the others
once — per particle (dim ``particle``) or per body (dim ``body``), vectors with dim
``dim`` and tensors with ``dim``, ``dim2`` (coordinate labels "x", "y", "z"; 1D
vectors and tensors drop them), plus the per-particle outputs terms declare (``P``), and
per-step diagnostics on ``step`` (time, dt, energies, momentum, minimum pair distance).

Energy: ``E_kin`` and every term's contribution — a potential (``E_int`` of the EOS,
``E_ap`` of the artificial pressure with R frozen, ``E_g`` of gravity) and/or the time
integral of the rate of work its forces do (``E_visc`` of the viscosity, ``W_ap`` of
the artificial pressure), integrated by the trapezoidal rule over each step.
``E_total`` = E_kin + Σ over terms of the potential where a term has one, else minus
its work integral; ``E_budget`` = E_kin + Σ of minus the work integral where a term has
one, else its potential (exact when R is local, where the AP force has no potential).

A NaN, an exploding or non-positive density or a CFL violation raises
:class:`SimulationError` (its message naming the quantity, the particle's index and
position, and the time), whose ``dataset`` holds everything up to the last
good state (saved as the final snapshot).  SIGINT (Ctrl-C) or SIGTERM during the run does
the same with :class:`RunInterrupted` ("interrupted by SIGINT at step N, t = …").
"""
from __future__ import annotations

import contextlib
import signal
import threading

import numpy as np
import xarray as xr

from dispersion.io import netcdf_safe

from .integrators import INTEGRATORS
from .parallel import jit, threads_used
from .parallel import threads as _threads
from .progress import Progress
from .state import is_body_field
from .xsph_check import warn_xsph_sign

__all__ = ["RunInterrupted", "SimulationError", "cfl_bound", "integrate", "netcdf_safe"]


class SimulationError(RuntimeError):
    """The run stopped on a health check; ``.dataset`` holds the output so far."""

    def __init__(self, message, dataset=None):
        super().__init__(message)
        self.dataset = dataset


class RunInterrupted(SimulationError):
    """The run was interrupted by a signal (SIGINT, SIGTERM); ``.dataset`` holds the output
    up to the last good state and ``.signal`` the signal's name."""

    def __init__(self, message, dataset=None, signal="SIGINT"):
        super().__init__(message, dataset)
        self.signal = signal


@contextlib.contextmanager
def _catch_signals():
    """While the loop runs (main thread only), SIGINT and SIGTERM set a flag that the loop
    reads once per step, so it stops with the last good state (an exception raised from the
    handler could land inside a compiled call); the old handlers are put back at once, so a
    second signal acts as usual (Ctrl-C twice: abort without saving).  A signal the process
    ignores (a background job's SIGINT) stays ignored."""
    stop = {"signal": None}
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old = {}

    def handler(signum, frame):
        stop["signal"] = signal.Signals(signum).name
        for s, h in old.items():
            signal.signal(s, h)

    for s in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(s) is not signal.SIG_IGN:
            old[s] = signal.signal(s, handler)
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@jit
def _cfl(h, c, visc, acc):
    """min_a h_a/(c_a + 0.6(α c_a + β μ)) (visc = (α, βμ)) and min_a √(h_a/|a_a|) (inf
    where none), in one pass (the same operations as the numpy form)."""
    n, d = acc.shape
    t1 = np.inf
    q = np.inf
    for a in range(n):
        den = c[a] + 0.6 * (visc[0] * c[a] + visc[1])
        t1 = min(t1, h[a] / den if den > 0 else np.inf)
        a2 = 0.0
        for k in range(d):
            a2 += acc[a, k] * acc[a, k]
        if a2 > 0:
            q = min(q, h[a] / np.sqrt(a2))
    return t1, np.sqrt(q)


def _cfl_culprit(ctx, state):
    """Index and position of the particle with the smallest CFL bound (numpy; only after a
    violation)."""
    h = np.asarray(ctx.h, dtype=float)
    c = ctx.aux.get("c")
    c = np.zeros_like(h) if c is None else np.asarray(c, dtype=float)
    alpha, beta = ctx.aux.get("visc", (0.0, 0.0))
    mu = ctx.aux.get("mu_max", 0.0)
    den = c + 0.6 * (alpha * c + beta * mu)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(den > 0, h / den, np.inf)
        acc = np.linalg.norm(np.asarray(ctx.rates["v"], dtype=float), axis=1)
        t2 = np.where(acc > 0, 0.25 * np.sqrt(h / acc), np.inf)
    a = int(np.argmin(np.minimum(t1, t2)))
    return a, _where(state, a)


def _where(state, a):
    """``particle a (x = [...])``."""
    x = np.asarray(state.x)[a]
    return f"particle {a} (x = {np.array2string(np.atleast_1d(x), precision=6)})"


def cfl_bound(ctx):
    """Largest stable step: min over particles of h/(c + 0.6(αc + β μ_max)) and
    0.25 √(h/|a|) (Monaghan 1992 sec. 10, Courant number 1)."""
    h = ctx.h
    c = ctx.aux.get("c")
    c = np.zeros_like(h) if c is None else np.ascontiguousarray(c, dtype=float)
    alpha, beta = ctx.aux.get("visc", (0.0, 0.0))
    mu = ctx.aux.get("mu_max", 0.0)
    t1, t2 = _cfl(np.ascontiguousarray(h, dtype=float), c, np.array([alpha, beta * mu]),
                  np.ascontiguousarray(ctx.rates["v"], dtype=float))
    return float(min(t1, 0.25 * t2))


@jit
def _kinetic(m, v):
    """Kinetic energy ½ Σ m |v|² and total momentum Σ m v (sums in particle order)."""
    n, d = v.shape
    e = 0.0
    for a in range(n):
        s = 0.0
        for k in range(d):
            s += v[a, k] * v[a, k]
        e += m[a] * s
    p = np.zeros(d)
    for k in range(d):                  # each component summed in particle order
        pk = 0.0
        for a in range(n):
            pk += m[a] * v[a, k]
        p[k] = pk
    return 0.5 * e, p


def _nonfinite(state, ctx, evolving=None):
    """A message if a field or rate is not finite, else None.  With ``evolving`` (every
    step after the first) only the rates and derived fields are checked: the state was
    finite, and it changes only by them (constraints place particles from finite body
    fields)."""
    fields = state.fields.items() if evolving is None else ctx.derived.items()
    for name, arr in list(fields) + list(ctx.rates.items()):
        a = np.asarray(arr)
        # one pass per array: a sum is finite unless some entry is not (or it overflows,
        # then the entries are checked one by one)
        if a.dtype.kind == "f" and not np.isfinite(np.add.reduce(a, axis=None)) \
                and not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            i = int(bad[0])
            where = f"body {i}" if is_body_field(name) or i >= len(state.x) else \
                _where(state, i)
            return f"non-finite {name!r} at {where} (t = {state.t:.6g})"
    return None


def _density_bounds(state, ctx, rho_limit):
    """A message if the density is non-positive or above ``rho_limit``, else None."""
    rho = ctx.rho
    lo, hi = rho.min(), rho.max()
    if lo <= 0:
        a = int(np.argmin(rho))
        return f"non-positive density rho = {rho[a]:.6g} at {_where(state, a)} (t = {state.t:.6g})"
    if hi > rho_limit:
        a = int(np.argmax(rho))
        return (f"exploding density rho = {rho[a]:.6g} > {rho_limit:.6g} at "
                f"{_where(state, a)} (t = {state.t:.6g})")
    return None


def _health(state, ctx, rho_limit, evolving=None):
    """:func:`_nonfinite`, then :func:`_density_bounds`: the first message, else None."""
    message = _nonfinite(state, ctx, evolving)
    return message if message is not None else _density_bounds(state, ctx, rho_limit)


def integrate(model, state, *, integrator="leapfrog", dt=None, cfl=0.25, cfl_limit=1.0,
              steps=None, t_end=None, snapshot_times=None, rho_limit_factor=10.0,
              diagnostics=None, progress=True, label="", threads=None) -> xr.Dataset:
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
        Progress bar on stderr (only when stderr is a terminal).
    threads : int, optional
        Threads of the compiled pair loops (default: the cores other processes leave free,
        :func:`simulate.parallel.default_threads`; the attrs record the most used).
        Results with different thread counts agree to round-off (the pair sums are split
        per thread).

    Returns
    -------
    xarray.Dataset
    """
    with _threads(threads) as n, _catch_signals() as stop:
        ds = _integrate(model, state, integrator=integrator, dt=dt, cfl=cfl,
                        cfl_limit=cfl_limit, steps=steps, t_end=t_end,
                        snapshot_times=snapshot_times, rho_limit_factor=rho_limit_factor,
                        diagnostics=diagnostics, progress=progress, label=label, threads=n,
                        stop=stop)
    return ds


def _check_run(state, *, integrator, dt, cfl, steps, t_end):
    """ValueError naming the first bad run option (before any work)."""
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


def _start(model, state, *, dt, cfl_limit):
    """The first evaluation: ``(state, ctx, bound)`` with the state's fields checked once
    (all of them: later steps check only what changes) and a fixed ``dt`` checked against
    the CFL bound; ValueError if the initial state is unusable."""
    model.check_state(state)
    model.reset()
    state = model.constrain(state)
    ctx = model.rates(state)
    state = state.replace(**ctx.derived)
    warn_xsph_sign(model, ctx)                               # as dispersion.omega2 warns
    bound = cfl_bound(ctx)
    if dt is not None and dt > cfl_limit * bound:
        raise ValueError(f"dt={dt!r} is above the CFL bound {cfl_limit * bound:.6g} "
                         f"(cfl_limit={cfl_limit} x min h/(c + ...)) of the initial state")
    message = _health(state, ctx, np.inf)
    if message is not None:
        raise ValueError(f"the initial state is unusable: {message}")
    return state, ctx, bound


class _Energy:
    """The energy bookkeeping of a run (module docstring): the terms' potentials, the
    trapezoidal time integrals of their rates of work, ``E_total`` and ``E_budget``."""

    def __init__(self, model):
        self.terms = [t for t in model.ordered_terms if t.potential or t.work]
        self.potentials = model.potentials
        self.rate_of = model.works
        self.works = {w: 0.0 for w in self.rate_of}         # time integrals of work rates

    def row(self, ctx, e_kin):
        """The energy columns of one diagnostic row (``ctx.recorded`` set)."""
        pot = {name: ctx.diagnostic(name) for name in self.potentials}
        row = dict(pot)
        row.update(self.works)
        e_total = e_budget = e_kin
        for t in self.terms:
            if t.potential:
                e_total = e_total + pot[t.potential]
            elif t.work:
                e_total = e_total - self.works[t.work[0]]
            if t.work:
                e_budget = e_budget - self.works[t.work[0]]
            elif t.potential:
                e_budget = e_budget + pot[t.potential]
        row.update({"E_total": e_total, "E_budget": e_budget})
        return row

    def rates(self, ctx):
        """The rates of work at ``ctx`` (the start of a step)."""
        return {w: ctx.diagnostic(self.rate_of[w]) for w in self.works}

    def advance(self, dt, before, ctx):
        """Add one step's trapezoid: ``before`` from :meth:`rates`, ``ctx`` its end."""
        for w in self.works:
            self.works[w] += 0.5 * dt * (before[w] + ctx.diagnostic(self.rate_of[w]))


class _Snapshots:
    """The saved states: the requested times (the step lands on each), the fields that do
    not evolve (saved once) and the terms' per-particle outputs."""

    def __init__(self, model, state, ctx, snapshot_times, t_stop):
        self.evolving = (set(("x", "v", "rho", "h")) | set(ctx.rates) | set(ctx.derived)
                         | {f for c in model.constraints for f in c.sets})
        self.constant = {k: np.array(a, copy=True) for k, a in state.fields.items()
                         if k not in self.evolving}
        req = sorted(set([state.t] + ([] if snapshot_times is None
                                      else [float(s) for s in snapshot_times])))
        self.times = [s for s in req if s <= t_stop + 1e-12]
        self.outputs = model.outputs
        self.next = 0
        self.saved = []

    def take(self, s, c):
        snap = {"time": s.t}
        for k, a in s.fields.items():
            if k not in self.constant:
                snap[k] = np.array(c.h if k == "h" else a, copy=True)
        for q in self.outputs:
            snap[q] = np.array(c.aux[q], copy=True)
        self.saved.append(snap)

    def take_due(self, s, c):
        """Save ``s`` for every requested time it has reached."""
        while self.next < len(self.times) and self.times[self.next] <= s.t + 1e-9 * max(
                1.0, abs(s.t)):
            self.take(s, c)
            self.next += 1

    def take_last(self, s, c):
        """Save ``s`` unless it is the last saved state."""
        if not self.saved or self.saved[-1]["time"] != s.t:
            self.take(s, c)

    def next_time(self):
        """The next requested time, None if all are saved."""
        return self.times[self.next] if self.next < len(self.times) else None


def _step_check(state, ctx, k, *, bound, rho_limit, evolving, dt, cfl_limit):
    """``(message or None, bound)``: the health (:func:`_health`) and CFL checks of the
    state a step starts from.  Step 0 reuses :func:`_start`'s checks of the same state
    and context; only the density limit is new there."""
    if k == 0:
        return _density_bounds(state, ctx, rho_limit), bound
    message = _health(state, ctx, rho_limit, evolving)
    if message is not None:
        return message, bound
    bound = cfl_bound(ctx)
    if dt is not None and dt > cfl_limit * bound:
        message = (f"CFL violation: dt={dt:.6g} > {cfl_limit} x bound {bound:.6g} "
                   f"at {_cfl_culprit(ctx, state)[1]}, t = {state.t:.6g} (step "
                   f"{k}, min pair distance {ctx.aux['r_min']:.4g})")
    return message, bound


def _step_size(state, *, dt, cfl, bound, next_snapshot, t_stop):
    """The fixed ``dt`` or ``cfl`` × bound, shortened to land on the next snapshot time
    and on ``t_stop``."""
    h_step = dt if dt is not None else cfl * bound
    if next_snapshot is not None:
        h_step = min(h_step, next_snapshot - state.t)
    return min(h_step, t_stop - state.t)


def _run_attrs(model, *, integrator, dt, cfl, cfl_limit, steps_done, threads, status):
    """The Dataset attrs of a run: step control, status, the model's terms, smoothing,
    kinds and constraints."""
    step = ({"dt_mode": "fixed", "dt_fixed": float(dt), "cfl_limit": float(cfl_limit)}
            if dt is not None else {"dt_mode": "cfl", "cfl": float(cfl)})   # only what was used
    attrs = {"integrator": integrator, **step,
             "steps_done": np.int32(steps_done), "threads": np.int32(threads_used()),
             "status": status,
             "neighbour_searches": np.int32(model.neighbour_list.searches)}
    for t in model.terms:
        attrs.update({a: netcdf_safe(v) for a, v in t.attrs().items()})
    rule = model.smoothing_rule
    attrs.update({"model.kernel": model.kernel, "model.h_factor":
                  netcdf_safe(getattr(rule, "eta", model.h_factor)),
                  "model.skin": float(model.skin), "model.smoothing": rule.name,
                  "model.kinds": ",".join(model.kinds)})
    if model.no_pairs:
        attrs["model.no_pairs"] = ",".join("-".join(p) for p in model.no_pairs)
    for c in model.constraints:
        attrs.update({a: netcdf_safe(v) for a, v in c.attrs().items()})
    return attrs


def _integrate(model, state, *, integrator, dt, cfl, cfl_limit, steps, t_end, snapshot_times,
               rho_limit_factor, diagnostics, progress, label, threads, stop=None):
    """The time loop: at each state (with its ctx) record a diagnostic row, check health
    and CFL, save due snapshots, honour a signal, stop or step."""
    _check_run(state, integrator=integrator, dt=dt, cfl=cfl, steps=steps, t_end=t_end)
    step_fn = INTEGRATORS[integrator]
    stop = {"signal": None} if stop is None else stop
    state, ctx, bound = _start(model, state, dt=dt, cfl_limit=cfl_limit)
    rho_limit = rho_limit_factor * float(np.max(ctx.rho))
    t_stop = np.inf if t_end is None else float(t_end)
    n_stop = np.inf if steps is None else int(steps)
    snaps = _Snapshots(model, state, ctx, snapshot_times, t_stop)
    energy = _Energy(model)
    diag = []
    bar = Progress(n_stop if t_end is None else t_stop - state.t, label=label,
                   enabled=progress)
    t0 = state.t
    k = 0
    message = None
    interrupted = None
    while True:
        # ---- state and ctx agree here: record, check, choose dt
        e_kin, mom = _kinetic(state.m, state.v)
        ctx.recorded = state
        row = {"t": state.t, "E_kin": e_kin, **energy.row(ctx, e_kin),
               "momentum": mom, "r_min": ctx.aux["r_min"]}
        if diagnostics is not None:
            row.update(diagnostics(state, ctx))
        message, bound = _step_check(state, ctx, k, bound=bound, rho_limit=rho_limit,
                                     evolving=snaps.evolving, dt=dt, cfl_limit=cfl_limit)
        if message is not None:
            break
        diag.append(row)
        good_state, good_ctx = state, ctx                  # recorded and checked
        snaps.take_due(state, ctx)
        if stop["signal"]:                                  # SIGINT / SIGTERM: stop here
            interrupted = stop["signal"]
            message = f"interrupted by {interrupted} at step {k}, t = {state.t:.6g}"
            break
        if k >= n_stop or state.t >= t_stop - 1e-12 * max(1.0, abs(t_stop)):
            snaps.take_last(state, ctx)
            break
        h_step = _step_size(state, dt=dt, cfl=cfl, bound=bound,
                            next_snapshot=snaps.next_time(), t_stop=t_stop)
        p_work = energy.rates(ctx)
        state, ctx_next = step_fn(model, state, h_step, ctx)
        if ctx_next is None:
            ctx = model.rates(state)
            state = state.replace(**ctx.derived)
        else:
            ctx = ctx_next
        energy.advance(h_step, p_work, ctx)
        diag[-1]["dt"] = h_step
        k += 1
        bar.update(k if t_end is None else state.t - t0, f"step {k} t={state.t:.4g}")
    bar.close(f"step {k} t={state.t:.4g}" + (" STOPPED" if message else ""))
    if message is not None:
        if diag:
            diag[-1].setdefault("dt", 0.0)
            if k > 0 or not snaps.saved:
                snaps.take_last(good_state, good_ctx)
    else:
        diag[-1].setdefault("dt", 0.0)
    ds = _dataset(snaps.saved, diag, state.dim, snaps.constant, model)
    status = "ok" if message is None else \
        ("interrupted: " if interrupted else "stopped: ") + message
    ds.attrs.update(_run_attrs(model, integrator=integrator, dt=dt, cfl=cfl,
                               cfl_limit=cfl_limit, steps_done=k, threads=threads,
                               status=status))
    if interrupted:
        raise RunInterrupted(message, ds, interrupted)
    if message is not None:
        raise SimulationError(message, ds)
    return ds


AXES = ("x", "y", "z")
_LONG_NAMES = {"x": "position", "v": "velocity", "rho": "density", "P": "pressure",
               "h": "smoothing length", "m": "mass", "kind": "particle kind",
               "S": "deviatoric stress"}


def _field_dims(name, shape, dim, lead):
    """Named dims of one field (without time): ``lead`` (particle/body), then ``dim`` for
    a vector, ``dim``, ``dim2`` for a tensor (1D: dropped), else ``<name>_<axis>``."""
    rest = shape[1:]
    if rest == (dim,):
        return (lead, "dim") if dim > 1 else (lead,)
    if rest == (dim, dim):
        return (lead, "dim", "dim2") if dim > 1 else (lead,)
    return (lead,) + tuple(f"{name}_{k + 1}" for k in range(len(rest)))


def _squeeze(a, dims):
    """Drop the singleton component axes of a 1D vector/tensor so ``a`` matches ``dims``."""
    while a.ndim > len(dims):
        a = a[..., 0]
    return a


def _dataset(snaps, diag, dim, constant, model):
    for r in diag:
        r.setdefault("dt", 0.0)
    time = np.array([s["time"] for s in snaps])
    data = {}

    def add(name, arr, timed):
        lead = "body" if is_body_field(name) else "particle"
        shape = arr.shape[1:] if timed else arr.shape
        dims = _field_dims(name, shape, dim, lead)
        dims = ("time",) + dims if timed else dims
        arr = _squeeze(arr, dims)
        attrs = {"long_name": _LONG_NAMES[name]} if name in _LONG_NAMES else {}
        if name == "kind":
            attrs["flag_meanings"] = " ".join(model.kinds)
        data[name] = (dims, arr, attrs)

    for key in snaps[0]:
        if key != "time":
            add(key, np.stack([s[key] for s in snaps]), True)
    for key, arr in constant.items():
        add(key, arr, False)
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
        coords["dim"] = list(AXES[:dim])
        if any("dim2" in v[0] for v in data.values()):
            coords["dim2"] = list(AXES[:dim])
    nb = next((np.shape(a)[0] for k, a in list(snaps[0].items()) + list(constant.items())
               if is_body_field(k)), 0)
    if nb:
        coords["body"] = np.arange(nb)
    return xr.Dataset(data, coords=coords)
