"""Scene: one eigenmode of a periodic lattice, measuring ω² against the dispersion engine.

A periodic chain, square, hexagonal or simple-cubic lattice at ρ̄ (Δp = ρ₀ =
c₀ = 1, Tait EOS) is displaced by ξ_a = A X cos(k·r̄_a), X the chosen
polarisation of D(k) from :func:`dispersion.dynamical_matrix`, and released
from rest: a standing wave.  No viscosity.  The mode amplitude
a(t) = Σ_a ξ_a·X cos(k·r̄_a) / Σ_a cos²(k·r̄_a) is recorded every step and
fitted (cos ωt or cosh γt) to give ``omega2_measured``; the predictions of
every dispersion model are stored beside it in attrs.

Box and wavevector: the box is rectangular and k = 2π (i/L_x, j/L_y[, l/L_z])
with ``mode`` = (i, j[, l]) (an integer i means (i, 0, …)).  For chain, square
and cubic L = ``cells`` Δp in every direction, so k = 2π·mode/(cells Δp).  The
hexagonal lattice (rows along x, alternate rows shifted by Δp/2) needs a
rectangular supercell: ``cells`` particles per row and ``cells`` rows (even),
L_x = cells Δp, L_y = cells (√3/2) Δp; its k = 2π (i/L_x, j/L_y) is
commensurate with that box (but note j indexes L_y, not a reciprocal vector).

Density: with ``density="summation"`` (default) ρ follows the positions, and
the mass from :func:`dispersion.summation_mass` makes the unperturbed
summation density exactly ρ̄; the same mass is passed to the dispersion
engine.  With ``continuity`` the initial ρ is the summation density of the
displaced lattice (consistent with the positions to all orders), then (3.2)
is integrated.

Box size: the neighbour search looks out to the kernel support plus the Verlet
skin (:func:`simulate.model.search_radius`, skin ``SKIN`` = 5 % of the support),
and the periodic box must be longer than twice that; :func:`min_cells` gives
the smallest ``cells``, and smaller boxes are rejected before any work.

Time step and run length.  The run lasts ``periods`` periods 2π/ω (ω² > 0) or
e-folding times 1/γ (ω² < 0) of the predicted mode, or ``t_end`` if given
(which overrides ``periods``).  The step is the mode's time / ``steps_per_period``
but at most ``dt_max``, whose default is the stable bound of the lattice's
fastest mode, 0.5 min(2/ω_max, h/c̄): half the leapfrog's limit ω dt < 2 for the
largest Re ω² over the box's commensurate k (all branches), and half the
solver's CFL bound h/c̄ at the lattice density (:func:`simulate.solver.cfl_bound`,
Courant number 1).  The run is then split into whole equal steps (dt = t_end /
ceil(t_end/dt_target), so dt never exceeds the target by more than 1e-9
relative; a capped run keeps dt = dt_target and stops after the whole steps
that fit in the cap).  A null mode (|ω²| ≤ ``NULL_OMEGA2_REL`` × the lattice's largest
|ω²|, e.g. chain, Wendland C2, h/Δp = 1.5, ε = 0, k = π: ω² ≈ 1e-33) has no
period: without ``t_end`` it raises :class:`NullModeError` (a ValueError).
:func:`plan` returns the mode and run that ``build`` sets up, without the particles
(the dispersion work in it is memoised per lattice and per mode).

Round-off (~1e-16 Δp) seeds every mode of the box, so the run is capped at
``max_efold`` (default 12) e-folding times of the lattice's fastest-growing
commensurate mode, 12/γ_max: the seeds stay below ~1e-10 Δp, far under the
1e-5 Δp seeded mode.  (Cubic spline, h/Δp = 1.0, ε = 0: two periods of the
longest 32-particle chain wave last ~45 e-foldings and go nonlinear.)  A cap that shortens
the run warns (:class:`RunCappedWarning`) and is recorded in attrs
(``t_end_requested``, ``t_cap``, ``run_capped``).  The leapfrog's error in ω² is
O(dt²).
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr

import dispersion

from ..analysis import fit_omega2
from ..model import Model, search_radius
from ..neighbours import minimum_image
from ..state import State
from ..terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity
from . import Built, check_choice, check_nonneg, check_optional_positive, check_positive, param

__all__ = ["NullModeError", "Params", "RunCappedWarning", "SMOKE", "branch_index", "build",
           "commensurate_kvectors", "is_null_mode", "lattice_extremes", "lattice_positions",
           "min_cells", "parse_mode", "plan", "plan_run", "predictions", "wavevector"]

LATTICES = ("chain", "square", "hexagonal", "cubic")
SKIN = 0.05          # Verlet skin, fraction of the kernel support (Model(skin=SKIN))
DT_SAFETY = 0.5      # default dt_max = DT_SAFETY x min(2/omega_max, h/c)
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


@dataclass(frozen=True)
class Params:
    """Parameters of the lattice-mode scene (units Δp = ρ₀ = c₀ = 1)."""

    lattice: str = param("square", "chain, square, hexagonal or cubic")
    kernel: str = param("cubic_spline", "kernel name (dispersion.get_kernel)")
    h_over_dp: float = param(1.3, "smoothing length h/dp")
    n: float = param(4.0, "artificial-pressure exponent n (2.4)")
    eps: float = param(0.0, "artificial-pressure coefficient epsilon (2.8)")
    rho_ratio: float = param(0.95, "lattice density rho_bar/rho0")
    gamma: float = param(7.0, "Tait exponent gamma (2.2)")
    local_R: bool = param(True, "R from the local pressure (the algorithm) or frozen")
    positive_term: bool = param(True, "0.01 positive-pressure term (2.9)")
    cells: int = param(16, "particles per side (hexagonal: per row and rows, even)")
    mode: str = param("4", "integer i or 'i,j[,l]': k = 2 pi (i/Lx, j/Ly, l/Lz)")
    branch: str = param("longitudinal", "longitudinal, transverse or a branch index")
    amplitude: float = param(1e-5, "mode amplitude A (units of dp)")
    periods: float = param(2.0, "run length in periods (or e-folding times) of the mode")
    steps_per_period: int = param(200, "time steps per period (or e-folding time)")
    t_end: float | None = param(None, "run length (dp/c0); overrides periods (a null mode "
                                "needs it)", type=float)
    dt_max: float | None = param(None, "largest time step (dp/c0); None: 0.5 min(2/omega_max, "
                                 "h/c) of the lattice's fastest mode", type=float)
    max_efold: float = param(12.0, "run at most this many e-foldings of the fastest-growing "
                             "commensurate lattice mode (inf: no cap)")
    density: str = param("summation", "summation or continuity (3.2)")
    integrator: str = param("leapfrog", "leapfrog (A4-A8), leapfrog1 (same, rates reused: 1 evaluation/step) or midpoint")
    snapshots: int = param(4, "number of snapshot intervals")


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(cells=6, mode="1", periods=0.1, steps_per_period=20),
         dict(lattice="hexagonal", cells=8, mode="1,1", periods=0.1, steps_per_period=20))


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


def lattice_positions(lattice, cells):
    """Perfect-lattice positions (N, d) and the periodic box lengths."""
    if lattice == "chain":
        return np.arange(cells, dtype=float)[:, None], (float(cells),)
    if lattice == "square":
        g = np.stack(np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"), -1)
        return g.reshape(-1, 2).astype(float), (float(cells), float(cells))
    if lattice == "cubic":
        g = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1)
        return g.reshape(-1, 3).astype(float), (float(cells),) * 3
    if lattice == "hexagonal":
        if cells % 2:
            raise ValueError(f"hexagonal cells must be even (rows pair up), got {cells!r}")
        i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
        x = i + 0.5 * (j % 2)
        y = j * np.sqrt(3) / 2
        return np.stack([x.ravel(), y.ravel()], -1).astype(float), (float(cells),
                                                                   cells * np.sqrt(3) / 2)
    raise ValueError(f"lattice must be one of {LATTICES}, got {lattice!r}")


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


def _short_side(lattice):
    """Shortest box side per ``cells`` (the hexagonal rows are √3/2 Δp apart)."""
    return np.sqrt(3) / 2 if lattice == "hexagonal" else 1.0


def min_cells(lattice, kernel, h_over_dp):
    """Smallest ``cells`` whose periodic box exceeds twice the neighbour-search radius.

    The radius is the kernel support κh plus the Verlet skin (:func:`search_radius`
    with ``SKIN``), exactly what the scene's Model searches; hexagonal boxes are even.

    Examples
    --------
    >>> min_cells("square", "quintic", 1.3), min_cells("hexagonal", "quintic", 1.5)
    (9, 12)
    """
    r = search_radius(dispersion.get_kernel(kernel).radius * h_over_dp, SKIN)
    c = math.floor(2 * r / _short_side(lattice)) + 1
    return c + c % 2 if lattice == "hexagonal" else c


def validate(p: Params):
    check_choice(p, "lattice", LATTICES)
    check_choice(p, "density", ("summation", "continuity"))
    check_choice(p, "integrator", ("leapfrog", "leapfrog1", "midpoint"))
    check_positive(p, "h_over_dp", "rho_ratio", "gamma", "amplitude", "periods")
    check_optional_positive(p, "t_end", "dt_max")
    check_nonneg(p, "eps", "n")
    v = p.max_efold
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ValueError(f"max_efold must be a positive number (inf: no cap), got {v!r}")
    for name in ("cells", "steps_per_period", "snapshots"):
        v = getattr(p, name)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    kern = dispersion.get_kernel(p.kernel)
    support = kern.radius * p.h_over_dp
    r = search_radius(support, SKIN)
    if p.cells * _short_side(p.lattice) <= 2 * r:
        raise ValueError(
            f"cells={p.cells!r} is too small for kernel {p.kernel!r} at h_over_dp="
            f"{p.h_over_dp!r} on the {p.lattice} lattice: the periodic box "
            f"({p.cells * _short_side(p.lattice):.4g} dp) must exceed twice the neighbour-"
            f"search radius {r:.4g} dp (support {support:.4g} dp + Verlet skin {SKIN:g} x "
            f"support); need cells >= {min_cells(p.lattice, p.kernel, p.h_over_dp)}")


def commensurate_kvectors(lattice, cells):
    """Every distinct non-zero wavevector of the periodic box, (M, d) in 1/Δp.

    k = 2π (i/L_x, j/L_y[, l/L_z]) with each index in a window of ``cells``
    consecutive integers centred on 0: one representative per class modulo the
    reciprocal lattice (for the hexagonal supercell too), so M = N − 1.

    Examples
    --------
    >>> commensurate_kvectors("square", 4).shape
    (15, 2)
    """
    dim = dispersion.get_lattice(lattice).dim
    box = np.asarray(lattice_positions(lattice, cells)[1], float)
    idx = np.arange(cells) - (cells - 1) // 2
    grid = np.stack(np.meshgrid(*[idx] * dim, indexing="ij"), -1).reshape(-1, dim)
    grid = grid[np.any(grid != 0, axis=1)]
    return 2 * np.pi * grid / box


#: The Params fields the dispersion predictions depend on (keys of their memos: a caller
#: that plans a run and then builds it, or runs many modes of one lattice, pays once).
_PHYSICS = ("lattice", "kernel", "h_over_dp", "n", "eps", "rho_ratio", "gamma", "local_R",
            "positive_term")


def _physics_key(p, *extra):
    return tuple((f, getattr(p, f)) for f in _PHYSICS + extra)


def lattice_extremes(p: Params, *, mass):
    """(ω_max, γ_max, largest |ω²|) over the box's commensurate k: every branch of
    the full D(k) (R local or frozen as ``p.local_R``), in one vectorised call.

    ω_max = √max(Re ω², 0) bounds the stable leapfrog step (ω dt < 2); γ_max =
    max |Im √ω²| is the fastest growth that round-off seeds.  The distinct |k| and
    directions go to :func:`dispersion.omega2` as its (k, direction) grid and each
    wavevector's entry is gathered from it.  Memoised per lattice (not per mode).
    """
    return _lattice_extremes(_physics_key(p, "cells"), float(mass))


@functools.lru_cache(maxsize=256)
def _lattice_extremes(key, mass):
    p = Params(**dict(key))
    kv = commensurate_kvectors(p.lattice, p.cells)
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
    w2 = dispersion.omega2(k_u, kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp,
                           n=p.n, eps=p.eps, rho_ratio=p.rho_ratio, direction=d_u,
                           gamma=p.gamma, positive_term=p.positive_term, mass=mass,
                           model="full", local_R=p.local_R)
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


def plan_run(p: Params, omega2, *, omega_max, growth_max, omega2_scale, sound_speed):
    """Time step and run length of the seeded mode (ω² = ``omega2``).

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
    stable = DT_SAFETY * min(2.0 / omega_max if omega_max > 0 else np.inf,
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


def _branch_index(p, pol, khat):
    return branch_index(p.branch, pol, khat)


def predictions(p: Params, kvec, mass):
    """ω² of the seeded mode from every dispersion model, and its polarisation.

    Returns (X, branch index, {``omega2_<model>``: ω²}, |k|, direction); memoised
    (the caller gets copies).
    """
    X, b, out, kk, direction = _predictions(_physics_key(p, "branch"),
                                            tuple(np.asarray(kvec, float).ravel()), float(mass))
    return X.copy(), b, dict(out), kk, np.copy(direction) if np.ndim(direction) else direction


@functools.lru_cache(maxsize=256)
def _predictions(key, kvec, mass):
    p = Params(**dict(key))
    kvec = np.asarray(kvec, float)
    kk = float(np.linalg.norm(kvec))
    direction = _direction(kvec)
    kw = dict(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp, n=p.n, eps=p.eps,
              rho_ratio=p.rho_ratio, direction=direction, gamma=p.gamma,
              positive_term=p.positive_term, mass=mass)
    khat = kvec / kk
    out = {}
    m_local = dispersion.modes(kk, local_R=True, **kw)
    m_frozen = dispersion.modes(kk, local_R=False, **kw)
    chosen = m_local if p.local_R else m_frozen
    pol = np.asarray(chosen.polarisation.values)
    b = _branch_index(p, pol, khat)
    X = np.real(pol[b])
    X = X / np.linalg.norm(X)
    for name, md in (("full_local", m_local), ("full_frozen", m_frozen)):
        pols = np.asarray(md.polarisation.values)
        bb = int(np.argmax(np.abs(np.real(pols) @ X)))           # same polarisation
        w = complex(np.asarray(md.omega2.values)[bb])
        out[f"omega2_{name}"] = w.real
        out[f"omega2_{name}_imag"] = w.imag
    for model in ("paper", "longitudinal"):
        out[f"omega2_{model}"] = float(dispersion.omega2(kk, model=model, **kw))
    return X, b, out, kk, direction


def plan(p: Params) -> dict:
    """The seeded mode and its run exactly as :func:`build` sets them up, without the
    particles: for a caller that needs the mode time or the cap before running.

    Returns a dict: ``mode`` (indices), ``kvec``, ``k``, ``direction``, ``mass``,
    ``polarisation`` X, ``branch_index``, ``predictions`` (``omega2_<model>``),
    ``omega2`` (the seeded mode's, full model with R as ``local_R``), ``omega_max``,
    ``growth_max``, ``omega2_scale`` (:func:`lattice_extremes`), ``sound_speed`` c̄
    and ``run`` (:func:`plan_run`'s dict).  Raises ValueError for bad parameters and
    :class:`NullModeError` for a null mode without ``t_end``.

    Examples
    --------
    >>> r = plan(Params(lattice="square", cells=8, mode="4,0", eps=0.2))
    >>> round(r["omega2"], 5), r["run"]["steps"], r["run"]["run_capped"]
    (0.02648, 400, False)
    """
    validate(p)
    mode = parse_mode(p.mode, dispersion.get_lattice(p.lattice).dim)
    kvec = wavevector(mode, lattice_positions(p.lattice, p.cells)[1])
    mass = dispersion.summation_mass(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp,
                                     rho_ratio=p.rho_ratio)
    X, b, pred, kk, direction = predictions(p, kvec, mass)
    w2 = pred["omega2_full_local" if p.local_R else "omega2_full_frozen"]
    omega_max, growth_max, w2_scale = lattice_extremes(p, mass=mass)
    c_bar = float(np.sqrt(dispersion.get_eos("tait").sound_speed2(p.rho_ratio, gamma=p.gamma)))
    run = plan_run(p, w2, omega_max=omega_max, growth_max=growth_max, omega2_scale=w2_scale,
                   sound_speed=c_bar)
    return {"mode": mode, "kvec": kvec, "k": kk, "direction": direction, "mass": mass,
            "polarisation": X, "branch_index": b, "predictions": pred, "omega2": w2,
            "omega_max": omega_max, "growth_max": growth_max, "omega2_scale": w2_scale,
            "sound_speed": c_bar, "run": run}


def build(p: Params) -> Built:
    """Displaced periodic lattice and the inviscid terms (density, Tait, momentum + AP)."""
    pl = plan(p)                        # validates; NullModeError for a null mode
    dim = dispersion.get_lattice(p.lattice).dim
    mode, kvec, mass, X, b = (pl[k] for k in ("mode", "kvec", "mass", "polarisation",
                                                "branch_index"))
    pred, kk, direction, w2 = (pl[k] for k in ("predictions", "k", "direction", "omega2"))
    omega_max, growth_max, rp = pl["omega_max"], pl["growth_max"], pl["run"]
    r0, box = lattice_positions(p.lattice, p.cells)
    dt, t_end, T = rp["dt"], rp["t_end"], rp["T"]
    if rp["run_capped"]:
        warnings.warn(
            f"lattice_mode: run shortened from t_end={rp['t_end_requested']:.6g} to "
            f"{t_end:.6g} dp/c0, max_efold={p.max_efold:g} e-foldings of the fastest-growing "
            f"lattice mode (growth rate {growth_max:.4g} c0/dp): round-off-seeded modes "
            f"would otherwise go nonlinear", RunCappedWarning, stacklevel=2)
    phase = r0 @ kvec
    shape_fn = np.cos(phase)
    xi = p.amplitude * shape_fn[:, None] * X[None, :]
    x = r0 + xi
    N = r0.shape[0]
    eos = EquationOfState(eos="tait", rho0=1.0, c0=1.0, gamma=p.gamma)
    P_bar = float(dispersion.get_eos("tait").pressure(p.rho_ratio, gamma=p.gamma))
    fields = {"x": x, "v": np.zeros_like(x), "rho": np.full(N, p.rho_ratio),
              "m": np.full(N, mass), "h": np.full(N, p.h_over_dp),
              "P_R": np.full(N, P_bar), "rho_R": np.full(N, p.rho_ratio)}
    state = State(fields, box=box)
    mom = Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, positive_term=p.positive_term,
                   R_from="local" if p.local_R else "frozen")
    if p.density == "continuity":
        rho_init = Model(kernel=p.kernel, dim=dim, terms=(SummationDensity(),)).rates(state)
        state = state.replace(rho=rho_init.derived["rho"])
        dens = ContinuityDensity()
    else:
        dens = SummationDensity()
    model = Model(kernel=p.kernel, dim=dim, terms=(dens, eos, mom), skin=SKIN)
    norm = float(np.sum(shape_fn**2))

    def amplitude(state, ctx):
        disp = minimum_image(state.x - r0, box)
        return {"mode_amplitude": float(np.sum((disp @ X) * shape_fn) / norm)}

    if rp["steps"] >= p.snapshots:
        # snapshots on whole steps: every step is dt (the finite-difference ω² needs it)
        snap_times = np.round(np.linspace(0, rp["steps"], p.snapshots + 1)) * dt
        snap_times[-1] = t_end
    else:                   # fewer steps than snapshots: the solver subdivides to land
        snap_times = np.linspace(0, t_end, p.snapshots + 1)
    run = {"integrator": p.integrator, "dt": dt, "t_end": t_end, "snapshot_times": snap_times}

    def finish(ds):
        t = ds.step_time.values
        a = ds.mode_amplitude.values
        fit = fit_omega2(t, a, omega2_guess=w2)
        ds.attrs.update({k: float(v) for k, v in pred.items()})
        ds.attrs.update({"omega2_measured": fit["omega2"], "omega2_measured_fd": fit["omega2_fd"],
                         "fit_residual": fit["residual"], "fit_form": fit["form"],
                         "k": kk, "kvec": kvec, "direction": np.atleast_1d(direction),
                         "polarisation": X, "branch_index": np.int32(b), "mass": mass,
                         "dt": dt, "t_end": t_end, "box": np.asarray(box)})
        E = ds.E_total.values
        scale = max(float(np.max(ds.E_kin.values)), 1e-300)
        ds.attrs["energy_drift_relative"] = float(np.max(np.abs(E - E[0])) / scale)
        Eb = ds.E_budget.values
        ds.attrs["energy_budget_relative"] = float(np.max(np.abs(Eb - Eb[0])) / scale)
        ds["r0"] = (("particle", "dim") if dim > 1 else ("particle",),
                    r0 if dim > 1 else r0[:, 0])
        return ds

    attrs = {"n_particles": N, "mode_index": np.asarray(mode, np.int32),
             "mode_time": T, "periods_run": t_end / T if np.isfinite(T) else 0.0,
             "steps_planned": np.int32(rp["steps"]), "dt_max": rp["dt_max"],
             "dt_limited": np.int32(rp["dt_limited"]), "omega_max_lattice": omega_max,
             "growth_max_lattice": growth_max, "max_efold": float(p.max_efold),
             "t_cap": rp["t_cap"], "t_end_requested": rp["t_end_requested"],
             "run_capped": np.int32(rp["run_capped"]), "search_radius":
             search_radius(dispersion.get_kernel(p.kernel).radius * p.h_over_dp, SKIN)}
    return Built(state, model, run, amplitude, finish, attrs)
