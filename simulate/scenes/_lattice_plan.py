"""Run planning of the ``lattice_mode`` scene: the seeded mode, its predictions, the time step.

:func:`simulate.scenes.lattice_mode.plan` returns the mode and run that :func:`simulate.scenes.lattice_mode.build`
sets up, without the particles: the wavevector of ``mode`` in the periodic box
(:func:`parse_mode`, :func:`wavevector`), the polarisation of the chosen branch and the ω²
of every dispersion model (:func:`predictions`), the lattice's fastest and fastest-growing
commensurate modes (:func:`lattice_extremes`) and from them the step and the run length
(:func:`plan_run`).  The dispersion work is memoised per lattice and per mode.

The scene module imports this one and re-exports its public names (its ``plan`` puts
these together after the scene's ``validate``; this module imports nothing of the
scene).  Parameters are read by attribute from the scene's ``Params``.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import xarray as xr

import dispersion

from . import prestress, scene_physics  # noqa: F401  (re-exported)

__all__ = ["DT_SAFETY", "NULL_OMEGA2_REL", "NullModeError", "RunCappedWarning",
           "branch_index", "is_null_mode", "lattice_extremes", "parse_mode", "plan_run",
           "predictions", "prestress", "scene_mass", "scene_modes", "scene_physics",
           "wavevector"]

DT_SAFETY = 0.5      # default dt_max = DT_SAFETY x min(omega_dt/omega_max, h/c)
NULL_OMEGA2_REL = 1e-10   # |omega^2| <= this x max|omega^2| of the lattice: a null mode


class RunCappedWarning(RuntimeWarning):
    """The run was shortened to ``max_efold`` e-foldings of the fastest-growing mode."""


class NullModeError(ValueError):
    """A null mode (:func:`is_null_mode`) was asked to run for ``periods`` without ``t_end``.

    ``omega2`` is the mode's ω² and ``omega2_scale`` the lattice's largest |ω²|.
    """

    def __init__(self, message, *, omega2, omega2_scale):
        super().__init__(message)
        self.omega2 = float(omega2)
        self.omega2_scale = float(omega2_scale)


def parse_mode(mode, dim):
    """``mode`` as a tuple of ``dim`` integers (from int, tuple or 'i,j')."""
    if isinstance(mode, str):
        try:
            parts = tuple(int(s) for s in mode.replace(" ", "").strip("()").split(",") if s)
        except ValueError:
            raise ValueError(f"mode must be integers like '3' or '2,1', got {mode!r}") from None
    elif isinstance(mode, (int, np.integer)) and not isinstance(mode, bool):
        parts = (int(mode),)
    elif isinstance(mode, (tuple, list)) and all(isinstance(m, (int, np.integer)) for m in mode):
        parts = tuple(int(m) for m in mode)
    else:
        raise ValueError(f"mode must be an integer or a tuple of integers, got {mode!r}")
    if len(parts) == 0 or len(parts) > dim:
        raise ValueError(f"mode {mode!r} needs 1 to {dim} integers for a {dim}D lattice")
    parts = parts + (0,) * (dim - len(parts))
    if all(p == 0 for p in parts):
        raise ValueError(f"mode {mode!r} is k = 0 (no wave)")
    return parts


def wavevector(mode, box):
    """k = 2π (i/L_x, j/L_y, …)."""
    return 2 * np.pi * np.asarray(mode, float) / np.asarray(box, float)


def _direction(kvec):
    d = kvec.size
    if d == 1:
        return 0.0 if kvec[0] > 0 else np.pi
    if d == 2:
        return float(np.arctan2(kvec[1], kvec[0]))
    return kvec / np.linalg.norm(kvec)


def scene_mass(p, physics):
    """The particle mass: a fluid's makes the unperturbed summation density exactly ρ̄
    (:func:`dispersion.summation_mass`); a solid's is ρ̄V (its ρ is a state)."""
    if physics.solid:
        return p.rho_ratio * dispersion.get_lattice(p.lattice).volume
    return dispersion.summation_mass(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp,
                                     rho_ratio=p.rho_ratio)


def scene_modes(p, kvec):
    """ω² (complex, per branch) and polarisations (branch, d) of the scene's D(k) at the
    wavevector ``kvec`` (:func:`dispersion.modes` with :func:`scene_physics` and
    :func:`scene_mass`).

    Examples
    --------
    >>> from simulate.scenes.elastic_lattice_mode import Params
    >>> w2, pol = scene_modes(Params(stress="0.01,0.004,-0.01"), np.array([0.3, 0.2]))
    >>> w2.shape, pol.shape
    ((2,), (2, 2))
    """
    kvec = np.asarray(kvec, float)
    physics = scene_physics(p, kvec.size)
    m = dispersion.modes(float(np.linalg.norm(kvec)), physics=physics,
                         direction=_direction(kvec), mass=scene_mass(p, physics),
                         lattice=p.lattice, h_over_dp=p.h_over_dp, rho_ratio=p.rho_ratio)
    return np.asarray(m.omega2.values).astype(complex), np.asarray(m.polarisation.values)


def _lattice(p):
    """The lattice part of a memo key: (lattice, h/Δp, ρ̄)."""
    return (p.lattice, float(p.h_over_dp), float(p.rho_ratio))


def lattice_extremes(p, *, mass):
    """(ω_max, γ_max, largest |ω²|) over the box's commensurate k: every branch of
    the full D(k) (R local or frozen as ``p.local_R``), in one vectorised call.

    ω_max = √max(Re ω², 0) bounds the stable leapfrog step (ω dt < 2); γ_max =
    max |Im √ω²| is the fastest growth that round-off seeds.  The distinct |k| and
    directions go to :func:`dispersion.omega2` as its (k, direction) grid and each
    wavevector's entry is gathered from it.  Memoised per lattice (not per mode).
    """
    physics = scene_physics(p, dispersion.get_lattice(p.lattice).dim)
    return _lattice_extremes(physics, _lattice(p), int(p.cells), float(mass))


@functools.lru_cache(maxsize=256)
def _lattice_extremes(physics, where, cells, mass):
    lattice, h_over_dp, rho_ratio = where
    kv = dispersion.get_lattice(lattice).commensurate_kvectors(cells)
    dim = kv.shape[1]
    kk = np.linalg.norm(kv, axis=1)
    k_u, k_i = np.unique(kk, return_inverse=True)
    if dim == 1:
        dirs = np.where(kv[:, 0] > 0, 0.0, np.pi)
    elif dim == 2:
        dirs = np.arctan2(kv[:, 1], kv[:, 0])
    else:
        dirs = kv / kk[:, None]
    d_u, d_i = np.unique(dirs, axis=0, return_inverse=True)
    w2 = dispersion.omega2(k_u, physics=physics, direction=d_u, mass=mass, model="full",
                           lattice=lattice, h_over_dp=h_over_dp, rho_ratio=rho_ratio)
    w2 = np.asarray(w2.isel(k=xr.DataArray(k_i.reshape(-1), dims="q"),
                            direction=xr.DataArray(d_i.reshape(-1), dims="q")).values)
    w2 = w2.astype(complex)
    omega_max = float(np.sqrt(max(float(np.max(w2.real)), 0.0)))
    growth_max = float(np.max(np.abs(np.sqrt(w2).imag)))
    return omega_max, growth_max, float(np.max(np.abs(w2)))


def is_null_mode(omega2, omega2_scale):
    """True when |ω²| ≤ ``NULL_OMEGA2_REL`` × ``omega2_scale`` (the lattice's largest
    |ω²|): the mode has no period or e-folding time to count runs in.

    Examples
    --------
    >>> is_null_mode(1e-33, 1.2), is_null_mode(1e-4, 1.2)
    (True, False)
    """
    return bool(abs(omega2) <= NULL_OMEGA2_REL * omega2_scale)


def plan_run(p, omega2, *, omega_max, growth_max, omega2_scale, sound_speed, omega_dt=2.0):
    """Time step and run length of the seeded mode (ω² = ``omega2``).

    The default step bound is ``DT_SAFETY`` × min(``omega_dt``/ω_max, h/``sound_speed``):
    ``omega_dt`` = 2 is the leapfrog's limit ω dt < 2; a solid integrates the first-order
    fields ρ and S by Heun's rule, whose |g|² = 1 + (ω dt)⁴/4 grows every mode, and takes
    ``omega_dt`` = 1 (≤ 0.008 growth a step at ω dt ≤ 0.5).

    Returns a dict: ``T`` (period or e-folding time, inf for a null mode), ``dt``,
    ``steps``, ``t_end``, ``t_end_requested``, ``dt_max`` (the bound used),
    ``dt_limited`` (dt_max shortened T/steps_per_period), ``t_cap``
    (max_efold/γ_max, inf without growing modes) and ``run_capped``.  Raises
    :class:`NullModeError` (a ValueError) for a null mode without ``t_end``.

    Examples
    --------
    A slow mode (ω² = 0.01, T = 62.8) among fast ones (ω_max = 2, c̄ = 1, h = 1.3):
    dt_max = 0.5 min(2/2, 1.3/1) = 0.5 bounds T/100; with growing modes (γ_max = 0.2)
    the two periods are cut to 12/0.2 = 60.

    >>> from simulate.scenes.lattice_mode import Params
    >>> kw = dict(omega_max=2.0, omega2_scale=4.0, sound_speed=1.0)
    >>> r = plan_run(Params(periods=2.0, steps_per_period=100), 0.01, growth_max=0.0, **kw)
    >>> r["dt_max"], r["dt_limited"], r["steps"], r["dt"] <= 0.5, r["run_capped"]
    (0.5, True, 252, True, False)
    >>> r = plan_run(Params(periods=2.0, steps_per_period=100), 0.01, growth_max=0.2, **kw)
    >>> r["run_capped"], round(r["t_end"], 12), r["steps"]
    (True, 60.0, 120)
    """
    null = is_null_mode(omega2, omega2_scale)
    if null:
        T = np.inf
    else:
        T = 2 * np.pi / np.sqrt(omega2) if omega2 > 0 else 1.0 / np.sqrt(-omega2)
    stable = DT_SAFETY * min(omega_dt / omega_max if omega_max > 0 else np.inf,
                             p.h_over_dp / sound_speed)
    dt_max = stable if p.dt_max is None else float(p.dt_max)
    if p.t_end is not None:
        t_req = float(p.t_end)
    elif null:
        raise NullModeError(
            f"mode={p.mode!r} ({p.branch}) of the {p.lattice} lattice is a null mode: "
            f"omega^2 = {omega2:.3g} (|omega^2| <= {NULL_OMEGA2_REL:g} x {omega2_scale:.3g}, "
            f"the lattice's largest), so periods={p.periods!r} of it never end; give t_end "
            f"(units dp/c0) to run it for a fixed time", omega2=omega2,
            omega2_scale=omega2_scale)
    else:
        t_req = p.periods * T
    dt_target = min(T / p.steps_per_period, dt_max)
    t_cap = p.max_efold / growth_max if growth_max > 0 else np.inf
    capped = bool(t_req > t_cap)
    if capped:              # the cap shortens the run (whole steps), never the step
        steps = max(1, math.floor(t_cap / dt_target * (1 + 1e-9)))
        dt = min(dt_target, t_cap)
    else:                   # whole equal steps no longer than the target
        steps = max(1, math.ceil(t_req / dt_target * (1 - 1e-9)))
        dt = t_req / steps
    return {"T": float(T), "dt": float(dt), "steps": int(steps), "t_end": float(steps * dt),
            "t_end_requested": float(t_req), "dt_max": float(dt_max),
            "dt_limited": bool(dt_max < T / p.steps_per_period), "t_cap": float(t_cap),
            "run_capped": capped}


def branch_index(branch, pol, khat):
    """Index of ``branch`` among the polarisations ``pol`` (rows, one per eigenvalue of
    D(k)): ``longitudinal`` is the largest |Re X·k̂|, ``transverse`` the smallest, an
    integer (or its string) is taken as is.

    Examples
    --------
    >>> pol = np.array([[0.0, 1.0], [1.0, 0.0]])
    >>> branch_index("longitudinal", pol, np.array([1.0, 0.0])), branch_index("1", pol, None)
    (1, 1)
    """
    nb = pol.shape[0]
    if branch in ("longitudinal", "transverse"):
        if nb == 1:
            return 0
        proj = np.abs(np.real(pol) @ khat)
        return int(np.argmax(proj) if branch == "longitudinal" else np.argmin(proj))
    try:
        b = int(branch)
    except (TypeError, ValueError):
        raise ValueError(f"branch must be 'longitudinal', 'transverse' or an index, "
                         f"got {branch!r}") from None
    if not 0 <= b < nb:
        raise ValueError(f"branch index {b} out of range 0..{nb - 1}")
    return b


def predictions(p, kvec, mass):
    """ω² of the seeded mode from every dispersion model, and its polarisation.

    Returns (X, branch index, {``omega2_<model>``: ω²}, |k|, direction); memoised
    (the caller gets copies).
    """
    physics = scene_physics(p, dispersion.get_lattice(p.lattice).dim)
    X, b, out, kk, direction = _predictions(physics, _lattice(p), str(p.branch),
                                            tuple(np.asarray(kvec, float).ravel()), float(mass))
    return X.copy(), b, dict(out), kk, np.copy(direction) if np.ndim(direction) else direction


@functools.lru_cache(maxsize=256)
def _predictions(physics, where, branch, kvec, mass):
    lattice, h_over_dp, rho_ratio = where
    kvec = np.asarray(kvec, float)
    kk = float(np.linalg.norm(kvec))
    direction = _direction(kvec)
    kw = dict(direction=direction, mass=mass, lattice=lattice, h_over_dp=h_over_dp,
              rho_ratio=rho_ratio)
    khat = kvec / kk
    out = {}
    local, frozen = ((physics, dataclasses.replace(physics, local_R=False)) if physics.local_R
                     else (dataclasses.replace(physics, local_R=True), physics))
    m_local = dispersion.modes(kk, physics=local, **kw)
    m_frozen = dispersion.modes(kk, physics=frozen, **kw)
    chosen = m_local if physics.local_R else m_frozen
    pol = np.asarray(chosen.polarisation.values)
    b = branch_index(branch, pol, khat)
    X = np.real(pol[b])
    X = X / np.linalg.norm(X)
    for name, md in (("full_local", m_local), ("full_frozen", m_frozen)):
        pols = np.asarray(md.polarisation.values)
        bb = int(np.argmax(np.abs(np.real(pols) @ X)))           # same polarisation
        w = complex(np.asarray(md.omega2.values)[bb])
        out[f"omega2_{name}"] = w.real
        out[f"omega2_{name}_imag"] = w.imag
    one_branch = physics.h_mode == "fixed" and not physics.solid
    for model in ("paper", "longitudinal"):             # fixed-h fluid models only
        out[f"omega2_{model}"] = (float(dispersion.omega2(kk, physics=physics, model=model,
                                                          **kw))
                                  if one_branch else float("nan"))
    return X, b, out, kk, direction
