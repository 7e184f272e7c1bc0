"""Scene: one eigenmode of a periodic elastic lattice, measuring ω² against the elastic D(k).

The elastic counterpart of ``lattice_mode``: a periodic lattice (chain, square,
hexagonal, simple cubic; Δp = ρ₀ = c₀ = 1) of the rings' solid — P = c₀²(ρ − ρ₀)
(4.7), continuity density (3.2), Hooke–Jaumann (4.8)–(4.10) with μ and
``trace_factor``, momentum (4.11) with the artificial stress (4.12)–(4.13) by either
rule, optional XSPH (4.14), no viscosity — in a uniform state ρ̄, S̄ (an exact
equilibrium of the perfect lattice), seeded with the standing wave of one branch of
D(k) and released from rest.  The predicted ω² and polarisation come from
:mod:`dispersion.elastic` through one adapter, :func:`elastic_prediction` (the place to
switch to the engine's ``omega2`` once it takes ``mu``, ``stress``, ``stress_rule``,
``trace_factor``).

**Seeding** (reusable: :func:`seed_mode`).  For ξ̃ = ∫δv dt = A X̂ cos(k·r̄) the linear
system started from rest has positions, density and stress (docs/elastic_dispersion.md,
sec. 2)

    x = r̄ + ξ̃ + ε_X Σ_b (m_b/ρ̄)(ξ̃_b − ξ̃_a) W_ab          (X = χ ξ̃, XSPH)
    ρ = ρ̄ + Σ_b m_b (ξ̃_a − ξ̃_b)·∇_a W_ab                   (continuity integrated)
    S = S̄ + 2μ dev_t(sym Γ) + S̄ ωᵀ + ω S̄,  Γ = Σ_b (m_b/ρ̄)(ξ̃_b − ξ̃_a) ⊗ ∇_a W_ab

— the solver's own XSPH, continuity and stress-rate sums evaluated on the unperturbed
lattice with ξ̃ in place of v, so the constants of motion of the linear system
(δρ − i m t·X/χ, δS − i𝕊X/χ) are zero and only the seeded branch oscillates.  The mode
amplitude a(t) = Σ_a (x_a − r̄_a)·X̂ cos(k·r̄_a)/Σ_a cos²(k·r̄_a) is recorded every step
and fitted (cos ωt or cosh γt: :func:`simulate.analysis.fit_omega2`).

Box and wavevector as in ``lattice_mode`` (k = 2π (i/L_x, j/L_y[, l/L_z])); dt =
period/``steps_per_period``, at most ``DT_SAFETY`` × min(1/ω_max, h/c_L), ω_max the
fastest commensurate mode (every branch, :func:`lattice_extremes`), c_L the continuum
longitudinal speed.  The bound is a quarter of the leapfrog's 2/ω_max, not half as in
``lattice_mode``: the predictor–corrector (A4)–(A8) integrates the first-order fields ρ
and S by Heun's rule, whose amplification |g|² = 1 + (ωdt)⁴/4 makes every mode grow by
≈ (ωdt)⁴/8 a step (measured: 0.11 a step at ω_max dt = 1, a round-off seed reaching 0.1 Δp
in 333 steps); at ω dt ≤ 0.5 that is ≤ 0.008 a step.  The same rule's phase error makes
the measured ω² high by ≈ (ωdt)²/3 (0.13 % at 100 steps a period).  Runs ``periods`` periods
(e-folding times for ω² < 0), cut at ``max_efold`` e-foldings of the box's fastest-growing
commensurate mode (round-off seeds every mode; the cut is recorded as ``run_capped``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

import dispersion

from ..analysis import fit_omega2
from ..model import Model, search_radius
from ..neighbours import minimum_image
from ..state import State
from ..terms import XSPH, ContinuityDensity, EquationOfState, VelocityGradient
from ..terms.elastic import ElasticMomentum, StressRate
from . import (
    Built,
    check_choice,
    check_physics,
    check_positive,
    check_positive_int,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)
from ._lattice_plan import NULL_OMEGA2_REL, NullModeError, _direction, parse_mode, wavevector
from .lattice_mode import SKIN, commensurate_kvectors, lattice_positions, min_cells

__all__ = ["NullModeError", "Params", "SMOKE", "build", "validate", "elastic_prediction", "engine_options",
           "lattice_extremes", "plan", "seed_mode", "prestress"]

LATTICES = ("chain", "square", "hexagonal", "cubic")
#: dt <= DT_SAFETY x min(1/omega_max, h/c_L): (omega dt)^4/8 <= 0.008 growth a step
DT_SAFETY = 0.5
UNIT_SYSTEM = "reduced"


@dataclass(frozen=True)
class Params:
    """Parameters of the elastic lattice mode (units Δp = ρ₀ = c₀ = 1)."""

    lattice: str = param("square", "chain, square, hexagonal or cubic")
    kernel: str = shared("kernel", "cubic_spline")
    h_over_dp: float = shared("h_over_dp", 1.5)
    n: float = shared("n", 4.0, "exponent n of f in (4.11)")
    eps: float = shared("eps", 0.0, "artificial-stress coefficient epsilon (4.13)")
    stress_rule: str = shared("stress_rule", "component")
    local_R: bool = shared("local_R", True, "R from the local stress (the algorithm) or "
                           "frozen at the prestress")
    mu: float = shared("mu", 0.22)
    trace_factor: float = shared("trace_factor", 1 / 3)
    rho_ratio: float = shared("rho_ratio", 1.0, "lattice density rho_bar/rho0 (P_bar = "
                              "rho_bar - 1)")
    stress: str = param("0", "deviatoric prestress S_bar: '0' or its upper triangle row by "
                        "row, e.g. 'sxx,sxy,syy' (rho0 c0^2)")
    xsph: float = shared("xsph", 0.0)
    cells: int = param(16, "particles per side (hexagonal: per row and rows, even)")
    mode: str = param("1", "integer i or 'i,j[,l]': k = 2 pi (i/Lx, j/Ly, l/Lz)")
    branch: str = param("longitudinal", "longitudinal, transverse or a branch index")
    amplitude: float = param(1e-5, "mode amplitude A of xi (units of dp)")
    periods: float = param(2.0, "run length in periods (or e-folding times) of the mode")
    switch_slope: float = shared("switch_slope", 0.0, "engine's slope of the rule where a "
                                 "stress component (principal stress) is exactly 0 (the "
                                 "solver's first-harmonic response there is 0.5)")
    max_efold: float = param(12.0, "run at most this many e-foldings of the fastest-growing "
                             "commensurate lattice mode (inf: no cap)")
    steps_per_period: int = param(200, "time steps per period (or e-folding time)")
    integrator: str = shared("integrator", "leapfrog", "leapfrog (A4-A8) or midpoint")
    snapshots: int = shared("snapshots", 4)


#: Tiny configurations run by the scene smoke test.
SMOKE = (dict(cells=10, periods=0.1, steps_per_period=60),
         dict(cells=10, mode="1,1", branch="transverse", eps=0.2, stress="0.01,0.005,-0.01",
              stress_rule="principal", xsph=0.5, periods=0.1, steps_per_period=60),
         dict(lattice="hexagonal", cells=8, mode="2,1", eps=0.2, stress="0.01,0.005,-0.01",
              local_R=False, periods=0.1, steps_per_period=60))


def prestress(p: Params, dim):
    """S̄ (d, d) from the ``stress`` string."""
    s = str(p.stress).replace(" ", "")
    if s in ("0", "", "0.0"):
        return np.zeros((dim, dim))
    try:
        vals = [float(v) for v in s.split(",")]
    except ValueError:
        raise ValueError(f"stress must be '0' or numbers 'sxx,sxy,...', got {p.stress!r}") \
            from None
    nsym = dim * (dim + 1) // 2
    if len(vals) != nsym or not np.all(np.isfinite(vals)):
        raise ValueError(f"stress needs {nsym} finite numbers (upper triangle, row by row) "
                         f"for a {dim}D lattice, got {p.stress!r}")
    S = np.zeros((dim, dim))
    iu = np.triu_indices(dim)
    S[iu] = vals
    return S + np.triu(S, 1).T


@checked_once
def validate(p: Params):
    check_shared(p)                 # types, and the shared fields by their declaration
    check_physics(p)                # the rules between the physics fields
    check_choice(p, "lattice", LATTICES)
    check_choice(p, "integrator", ("leapfrog", "midpoint"))
    check_positive(p, "amplitude", "periods")
    check_positive_int(p, "cells", "steps_per_period")
    v = p.max_efold
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ValueError(f"max_efold must be a positive number (inf: no cap), got {v!r}")
    dim = dispersion.get_lattice(p.lattice).dim
    prestress(p, dim)
    parse_mode(p.mode, dim)
    need = min_cells(p.lattice, p.kernel, p.h_over_dp)
    if p.cells < need:
        raise ValueError(f"cells={p.cells!r} is too small for h_over_dp={p.h_over_dp!r}: the "
                         f"periodic box must exceed twice the search radius; need cells >= "
                         f"{need}")
    try:                                   # memory of the run, before the engine's k grid
        check_run_size(p, float(p.cells) ** dim, dim, p.snapshots)
    except ValueError as exc:
        raise ValueError(f"cells={p.cells!r}: {exc}") from None


def engine_options(p: Params, dim):
    """The keyword options of the public dispersion engine (:func:`dispersion.omega2`,
    ``modes``) that describe this scene's solid: the linear EOS (4.7), continuity density
    (the solid's default), mass ρ̄V, R local or frozen as ``p.local_R``."""
    return dict(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp, n=p.n,
                eps=p.eps, rho_ratio=p.rho_ratio, eos="linear", mu=p.mu,
                stress=prestress(p, dim), stress_rule=p.stress_rule,
                trace_factor=p.trace_factor, xsph=p.xsph, local_R=bool(p.local_R),
                switch_slope=p.switch_slope)


def elastic_prediction(p: Params, kvec):
    """ω² (complex, per branch) and polarisations (branch, d) of the elastic D(k) at the
    wavevector ``kvec`` for this scene's parameters, from :func:`dispersion.modes`
    (:func:`engine_options`).

    Examples
    --------
    >>> w2, pol = elastic_prediction(Params(stress="0.01,0.004,-0.01"), np.array([0.3, 0.2]))
    >>> w2.shape, pol.shape
    ((2,), (2, 2))
    """
    k = float(np.linalg.norm(kvec))
    m = dispersion.modes(k, direction=_direction(kvec), **engine_options(p, kvec.size))
    return np.asarray(m.omega2.values).astype(complex), np.asarray(m.polarisation.values)


def lattice_extremes(p: Params):
    """(ω_max, γ_max) over every commensurate k of the box and every branch of D(k): the
    leapfrog bound and the fastest growth that round-off seeds (one vectorised engine call
    on the grid of distinct |k| × directions, each wavevector's entry gathered from it)."""
    kv = commensurate_kvectors(p.lattice, p.cells)
    dim = kv.shape[1]
    kk = np.linalg.norm(kv, axis=1)
    k_u, k_i = np.unique(kk, return_inverse=True)
    dirs = np.array([_direction(v) for v in kv]) if dim < 3 else kv / kk[:, None]
    d_u, d_i = np.unique(dirs, axis=0, return_inverse=True)
    opts = engine_options(p, dim)
    local = opts.pop("local_R")
    w2 = dispersion.omega2(k_u, direction=d_u, model="full", local_R=local, **opts)
    w2 = np.asarray(w2.isel(k=xr.DataArray(k_i.reshape(-1), dims="q"),
                            direction=xr.DataArray(d_i.reshape(-1), dims="q")).values)
    w2 = w2.astype(complex)
    return (float(np.sqrt(max(float(np.max(w2.real)), 0.0))),
            float(np.max(np.abs(np.sqrt(w2).imag))))


def _branch(p, w2, pol, khat):
    b = str(p.branch)
    if b.isdigit():
        i = int(b)
        if i >= w2.size:
            raise ValueError(f"branch {i} does not exist ({w2.size} branches)")
        return i
    if b not in ("longitudinal", "transverse"):
        raise ValueError(f"branch must be longitudinal, transverse or an index, got {b!r}")
    frac = np.abs(np.real(pol) @ khat) ** 2 / np.sum(np.abs(pol) ** 2, axis=1)
    return int(np.argmax(frac) if b == "longitudinal" else np.argmin(frac))


def seed_mode(model, state, xi, *, xsph=0.0, mu, trace_factor, S_bar):
    """Positions, density and stress of the linear system started from rest at the
    displacement ξ̃ (N, d) (module docstring), from the solver's own sums on ``state``
    (the unperturbed lattice: v = 0, ρ = ρ̄, S = S̄).  Returns (x, rho, S)."""
    ctx = model.rates(state.replace(v=xi))
    ops, s = ctx.ops, ctx.state
    drho = ops.continuity_rate(s.m, xi, s.x, ctx.box, ctx.F, ctx.i, ctx.j)
    G = ops.velocity_gradient(s.m, s.rho, xi, s.x, ctx.box, ctx.F, ctx.i, ctx.j)
    dS = ops.stress_rate(np.broadcast_to(S_bar, s.S.shape).copy(), G, mu, trace_factor)
    X = ops.xsph_velocity(xi, s.m, s.rho, ctx.W, ctx.i, ctx.j, eps_x=xsph) if xsph > 0 else xi
    return s.x + X, s.rho + drho, s.S + dS


def plan(p: Params) -> dict:
    """The seeded mode and its run as :func:`build` sets them up, without the particles.

    Returns a dict: ``mode``, ``kvec``, ``branch_index``, ``omega2`` (complex, the engine's
    ω² of the seeded branch), ``polarisation`` X (unit, real), ``omega_max``, ``growth_max``
    (:func:`lattice_extremes`), ``T`` (period or e-folding time), ``dt``, ``steps``,
    ``t_end``, ``t_end_requested``, ``t_cap`` (``max_efold``/γ_max) and ``run_capped``.
    A null mode (|ω²| ≤ ``NULL_OMEGA2_REL`` × the lattice's largest) raises
    :class:`~simulate.scenes.lattice_mode.NullModeError` (a ValueError).

    Examples
    --------
    >>> r = plan(Params(cells=8, mode="2,0", periods=1.0, steps_per_period=50))
    >>> r["steps"], r["run_capped"], round(r["omega2"].real, 4)
    (50, False, 0.5167)
    """
    validate(p)
    lat = dispersion.get_lattice(p.lattice)
    _, box = lattice_positions(p.lattice, p.cells)
    mode = parse_mode(p.mode, lat.dim)
    kvec = wavevector(mode, box)
    w2s, pols = elastic_prediction(p, kvec)
    b = _branch(p, w2s, pols, kvec / np.linalg.norm(kvec))
    w2 = complex(w2s[b])
    X = np.real(pols[b])
    X = X / np.linalg.norm(X)
    omega_max, growth_max = lattice_extremes(p)
    if abs(w2) <= NULL_OMEGA2_REL * max(omega_max**2, growth_max**2):
        raise NullModeError(f"mode={p.mode!r} (branch {p.branch}) of the {p.lattice} lattice is "
                            f"a null mode: omega^2 = {w2:.3g}, no period to run", omega2=w2.real,
                            omega2_scale=max(omega_max**2, growth_max**2))
    T = 2 * np.pi / np.sqrt(w2.real) if w2.real > 0 else 1 / np.sqrt(abs(w2.real))
    c_L = np.sqrt(1.0 + 2 * p.mu * (1 - p.trace_factor) / p.rho_ratio)
    dt_max = DT_SAFETY * min(1.0 / omega_max if omega_max > 0 else np.inf, p.h_over_dp / c_L)
    dt = min(T / p.steps_per_period, dt_max)
    t_req = p.periods * T
    t_cap = p.max_efold / growth_max if growth_max > 0 else np.inf
    capped = bool(t_req > t_cap)
    if capped:                  # the cap shortens the run (whole steps), never the step
        steps = max(1, int(np.floor(t_cap / dt * (1 + 1e-9))))
    else:                       # whole equal steps no longer than the target
        steps = max(1, int(np.ceil(t_req / dt - 1e-9)))
        dt = t_req / steps
    return {"mode": mode, "kvec": kvec, "branch_index": b, "omega2": w2, "polarisation": X,
            "omega_max": omega_max, "growth_max": growth_max, "T": float(T), "dt": float(dt),
            "steps": steps, "t_end": float(steps * dt), "t_end_requested": float(t_req),
            "dt_max": float(dt_max),
            "t_cap": float(t_cap), "run_capped": capped}


def build(p: Params) -> Built:
    """Seeded periodic elastic lattice and the inviscid elastic terms."""
    pl = plan(p)
    lat = dispersion.get_lattice(p.lattice)
    dim = lat.dim
    r0, box = lattice_positions(p.lattice, p.cells)
    mode, kvec, b, w2, X = (pl[k] for k in ("mode", "kvec", "branch_index", "omega2",
                                             "polarisation"))
    omega_max, T, dt, steps, t_end = (pl[k] for k in ("omega_max", "T", "dt", "steps",
                                                       "t_end"))
    N = r0.shape[0]
    S_bar = prestress(p, dim)
    mass = p.rho_ratio * lat.volume
    fields = {"x": r0.copy(), "v": np.zeros_like(r0), "rho": np.full(N, p.rho_ratio),
              "m": np.full(N, mass), "h": np.full(N, p.h_over_dp),
              "S": np.broadcast_to(S_bar, (N, dim, dim)).copy()}
    if not p.local_R:           # the reference state of the frozen R: the prestress
        P_bar = float(dispersion.get_eos("linear").pressure(p.rho_ratio))
        fields.update(P_R=np.full(N, P_bar), rho_R=np.full(N, p.rho_ratio),
                      S_R=fields["S"].copy())
    state = State(fields, box=box)
    terms = [ContinuityDensity(), EquationOfState(eos="linear", rho0=1.0, c0=1.0),
             VelocityGradient(), StressRate(mu=p.mu, trace_factor=p.trace_factor),
             ElasticMomentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, stress_rule=p.stress_rule,
                             R_from="local" if p.local_R else "frozen")]
    if p.xsph > 0:
        terms.append(XSPH(eps_x=p.xsph))
    model = Model(kernel=p.kernel, dim=dim, terms=tuple(terms), skin=SKIN)
    shape_fn = np.cos(r0 @ kvec)
    xi = p.amplitude * shape_fn[:, None] * X[None, :]
    x, rho, S = seed_mode(model, state, xi, xsph=p.xsph, mu=p.mu,
                          trace_factor=p.trace_factor, S_bar=S_bar)
    state = state.replace(x=x, rho=rho, S=S)
    model.reset()
    norm = float(np.sum(shape_fn**2))

    def amplitude(s, ctx):
        disp = minimum_image(s.x - r0, box)
        return {"mode_amplitude": float(np.sum((disp @ X) * shape_fn) / norm)}

    snap = np.round(np.linspace(0, steps, p.snapshots + 1)) * dt
    snap[-1] = t_end
    run = {"integrator": p.integrator, "dt": dt, "t_end": t_end, "snapshot_times": snap}
    c_L = np.sqrt(1.0 + 2 * p.mu * (1 - p.trace_factor) / p.rho_ratio)
    c_T = np.sqrt(p.mu / p.rho_ratio)
    dt_max = pl["dt_max"]

    def finish(ds):
        if ds.sizes["step"] >= 5:
            fit = fit_omega2(ds.step_time.values, ds.mode_amplitude.values,
                             omega2_guess=w2.real)
        else:                               # too short a run to fit four parameters
            fit = {"omega2": np.nan, "omega2_fd": np.nan, "residual": np.nan, "form": "none"}
        ds.attrs.update({"omega2_measured": fit["omega2"],
                         "omega2_measured_fd": fit["omega2_fd"],
                         "fit_residual": fit["residual"], "fit_form": fit["form"],
                         "omega2_predicted": w2.real, "omega2_predicted_imag": w2.imag,
                         "k": float(np.linalg.norm(kvec)), "kvec": kvec, "polarisation": X,
                         "branch_index": np.int32(b), "mass": mass, "dt": dt,
                         "t_end": t_end, "box": np.asarray(box), "c_L_continuum": c_L,
                         "c_T_continuum": c_T, "omega_max_lattice": omega_max, "dt_max": dt_max,
                         "growth_max_lattice": pl["growth_max"], "t_cap": pl["t_cap"],
                         "t_end_requested": pl["t_end_requested"],
                         "run_capped": np.int32(pl["run_capped"]),
                         "local_R": np.int32(bool(p.local_R))})
        ds["r0"] = (("particle", "dim") if dim > 1 else ("particle",),
                    r0 if dim > 1 else r0[:, 0])
        for name in ("S", "dim2"):
            if name in ds.variables:
                ds[name].attrs.setdefault("long_name", "deviatoric stress" if name == "S"
                                          else "space direction (second tensor index)")
        if "S" in ds:
            ds["S"].attrs["units"] = "rho0 c0^2"
        for name, u in (("E_el", "rho0 c0^2 dp^2"), ("W_as", "rho0 c0^2 dp^2"),
                        ("W_dev", "rho0 c0^2 dp^2")):
            if name in ds:
                ds[name].attrs.update(units=u, long_name={"E_el": "elastic (shear) energy",
                                                          "W_as": "work of the artificial "
                                                          "stress", "W_dev": "work of the "
                                                          "deviatoric stress"}[name])
        return ds

    attrs = {"n_particles": N, "mode_index": np.asarray(mode, np.int32), "mode_time": T,
             "search_radius": search_radius(dispersion.get_kernel(p.kernel).radius
                                            * p.h_over_dp, SKIN)}
    return Built(state, model, run, amplitude, finish, attrs)
