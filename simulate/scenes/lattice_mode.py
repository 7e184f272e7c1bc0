"""Scene: one eigenmode of a periodic lattice of any material, measuring ω² against the engine.

A periodic chain, square, hexagonal or simple-cubic lattice at ρ̄ (Δp = ρ₀ = c₀ = 1) is
seeded with the standing wave ξ_a = A X cos(k·r̄_a) of one branch of D(k) (X its
polarisation, from :func:`dispersion.modes`) and released from rest.  No viscosity.  The
mode amplitude a(t) = Σ_a (x_a − r̄_a)·X cos(k·r̄_a) / Σ_a cos²(k·r̄_a) is recorded every
step and fitted (cos ωt or cosh γt: :func:`simulate.analysis.fit_omega2`) to give
``omega2_measured``; the predictions of every dispersion model are stored beside it in
attrs.  The physics is one :class:`dispersion.Physics` read from the Params
(:func:`scene_physics`), the same the engine predicts with:

* a **fluid** (default): EOS ``eos`` (Tait (2.2) with ``gamma``, or linear (4.7)),
  summation or continuity density, any h mode, momentum (2.10) with the artificial
  pressure (2.8)–(2.9);
* a **solid** (μ > 0, a prestress ``stress`` or a ``stress_rule``; the ``elastic_lattice_mode``
  scene is this scene with the rings' solid as its defaults): continuity density (3.2),
  Hooke–Jaumann (4.8)–(4.10) with μ and ``trace_factor``, momentum (4.11) with the
  artificial stress (4.12)–(4.13) by either rule, in the uniform state ρ̄, S̄ (an exact
  equilibrium of the perfect lattice).

Either may add XSPH (4.14).  **Seeding** (:func:`seed_mode`): for ξ̃ = ∫δv dt = A X
cos(k·r̄) the linear system started from rest has (docs/elastic_dispersion.md, sec. 2)

    x = r̄ + ξ̃ + ε_X Σ_b (m_b/ρ̄)(ξ̃_b − ξ̃_a) W_ab          (X = χ ξ̃, XSPH)
    ρ = ρ̄ + Σ_b m_b (ξ̃_a − ξ̃_b)·∇_a W_ab                   (solid: continuity integrated)
    S = S̄ + 2μ dev_t(sym Γ) + S̄ ωᵀ + ω S̄,  Γ = Σ_b (m_b/ρ̄)(ξ̃_b − ξ̃_a) ⊗ ∇_a W_ab

— the solver's own sums on the unperturbed lattice with ξ̃ in place of v, so the constants
of motion of the linear system are zero and only the seeded branch oscillates.  A fluid's ρ
is the summation density of the displaced lattice (with ``density="continuity"`` too, then
(3.2) is integrated), consistent with the positions to all orders.  Mass: a fluid's is
:func:`dispersion.summation_mass` (the unperturbed summation density is exactly ρ̄); a
solid's is ρ̄V (its ρ is a state); the same mass goes to the engine.

Box and wavevector: the box is rectangular and k = 2π (i/L_x, j/L_y[, l/L_z])
with ``mode`` = (i, j[, l]) (an integer i means (i, 0, …)).  For chain, square
and cubic L = ``cells`` Δp in every direction, so k = 2π·mode/(cells Δp).  The
hexagonal lattice (rows along x, alternate rows shifted by Δp/2) needs a
rectangular supercell: ``cells`` particles per row and ``cells`` rows (even),
L_x = cells Δp, L_y = cells (√3/2) Δp; its k = 2π (i/L_x, j/L_y) is
commensurate with that box (but note j indexes L_y, not a reciprocal vector).

h mode (``h_mode``, :mod:`simulate.smoothing`): ``fixed`` (h = h̄), ``variable``
(h_a = η(m/ρ_a)^{1/d}, η = h̄(ρ̄/m)^{1/d} so that h = h̄ at the lattice, pair kernel at
(h_a + h_b)/2; with summation density h and ρ are solved together in each evaluation)
or ``grad_h`` (summation density only); ``dp_follows_h=False`` fixes the Δp of f at the
lattice spacing.  ``density`` unset takes the physics' default (summation for a fluid at
fixed h or grad-h, continuity for variable h and for a solid).  The one-branch ``paper``
and ``longitudinal`` models exist for a fixed-h fluid only (NaN otherwise).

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
Courant number 1; a solid's c̄ is the continuum longitudinal speed
√(c² + 2μ(1 − t_f)/ρ̄)).  A solid's bound is 0.5 min(1/ω_max, h/c̄), a quarter of the
leapfrog's limit: the predictor–corrector (A4)–(A8) integrates ρ and S by Heun's rule,
whose |g|² = 1 + (ω dt)⁴/4 grows every mode by ≈ (ω dt)⁴/8 a step (measured: 0.11 a step
at ω_max dt = 1); at ω dt ≤ 0.5 that is ≤ 0.008 a step.  The run is then split into whole equal steps (dt = t_end /
ceil(t_end/dt_target), so dt never exceeds the target by more than 1e-9
relative; a capped run keeps dt = dt_target and stops after the whole steps
that fit in the cap).  A null mode (|ω²| ≤ ``NULL_OMEGA2_REL`` × the lattice's largest
|ω²|, e.g. chain, Wendland C2, h/Δp = 1.5, ε = 0, k = π: ω² ≈ 1e-33) has no
period: without ``t_end`` it raises :class:`NullModeError` (a ValueError).
:func:`plan` returns the mode and run that ``build`` sets up, without the particles
(the dispersion work in it is memoised per lattice and per mode).  The run planning
(:func:`plan`, :func:`plan_run`, :func:`predictions`, :func:`lattice_extremes`, …) lives
in :mod:`simulate.scenes._lattice_plan` and is re-exported here; the periodic box and its
commensurate k are the lattice's own (:meth:`dispersion.lattices.Lattice.supercell`).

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

import math
import warnings
from dataclasses import dataclass

import numpy as np

import dispersion

from ..analysis import fit_omega2
from ..model import Model, search_radius
from ..neighbours import minimum_image
from ..smoothing import GradH, VariableH
from ..state import State
from ..terms import (
    XSPH,
    ContinuityDensity,
    EquationOfState,
    Momentum,
    SummationDensity,
    VelocityGradient,
)
from ..terms.elastic import ElasticMomentum, StressRate
from . import (
    Built,
    check_choice,
    check_h_over_dp,
    check_optional_positive,
    check_positive,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)
from ._lattice_plan import (  # noqa: F401  (the scene's run planning, re-exported)
    DT_SAFETY,
    NULL_OMEGA2_REL,
    NullModeError,
    RunCappedWarning,
    branch_index,
    is_null_mode,
    lattice_extremes,
    parse_mode,
    plan_run,
    predictions,
    prestress,
    scene_mass,
    scene_modes,
    scene_physics,
    wavevector,
)

__all__ = ["NullModeError", "Params", "RunCappedWarning", "SMOKE", "branch_index",
           "build", "check_mode", "commensurate_kvectors", "is_null_mode", "lattice_extremes",
           "lattice_positions", "min_cells", "parse_mode", "plan", "plan_run", "predictions",
           "prestress", "scene_mass", "scene_modes", "scene_physics", "seed_mode", "validate", "wavevector"]

LATTICES = ("chain", "square", "hexagonal", "cubic")
UNIT_SYSTEM = "reduced"   # outputs in dp = rho0 = c0 = 1 (dispersion.io.units_of)
SKIN = 0.05          # Verlet skin, fraction of the kernel support (Model(skin=SKIN))


@dataclass(frozen=True)
class Params:
    """Parameters of the lattice-mode scene (units Δp = ρ₀ = c₀ = 1)."""

    lattice: str = param("square", "chain, square, hexagonal or cubic")
    kernel: str = shared("kernel", "cubic_spline")
    h_over_dp: float = shared("h_over_dp", 1.3)
    n: float = shared("n", 4.0, "exponent n of f in (2.4) and (4.11)")
    eps: float = shared("eps", 0.0, "artificial-pressure (2.8) or -stress (4.13) coefficient "
                        "epsilon")
    rho_ratio: float = shared("rho_ratio", 0.95)
    eos: str = param("tait", "equation of state of dispersion.EOSES: tait (2.2), linear P = "
                     "c0^2 (rho - rho0) (4.7), polytropic, isothermal")
    gamma: float = shared("gamma", 7.0)
    local_R: bool = shared("local_R", True)
    positive_term: bool | None = shared("positive_term", None, "0.01 positive-pressure term "
                                        "(2.9); unset: on for a fluid, off for a solid (4.13 "
                                        "has none)", type=bool)
    mu: float = shared("mu", 0.0, "shear modulus mu (rho0 c0^2); > 0 makes a solid (4.8)")
    trace_factor: float = shared("trace_factor", 1 / 3)
    stress: str = param("0", "deviatoric prestress S_bar of a solid: '0' or its upper "
                        "triangle row by row, e.g. 'sxx,sxy,syy' (rho0 c0^2)")
    stress_rule: str | None = shared("stress_rule", None, "artificial-stress rule of a "
                                     "solid: component (4.13) or principal (unset: component)",
                                     type=str)
    switch_slope: float = shared("switch_slope", 0.0, "engine's slope of the stress rule "
                                 "where a stress component (principal stress) is exactly 0 "
                                 "(the solver's first-harmonic response there is 0.5)")
    xsph: float = shared("xsph", 0.0)
    cells: int = param(16, "particles per side (hexagonal: per row and rows, even)")
    mode: str = param("4", "integer i or 'i,j[,l]': k = 2 pi (i/Lx, j/Ly, l/Lz)")
    branch: str = param("longitudinal", "longitudinal, transverse or a branch index")
    amplitude: float = param(1e-5, "mode amplitude A (units of dp)")
    periods: float = param(2.0, "run length in periods (or e-folding times) of the mode")
    steps_per_period: int = param(200, "time steps per period (or e-folding time)")
    t_end: float | None = param(None, "run length (dp/c0); overrides periods (a null mode "
                                "needs it)", type=float)
    dt_max: float | None = param(None, "largest time step (dp/c0); unset: 0.5 min(2/omega_max, "
                                 "h/c) of the lattice's fastest mode (a solid: 1/omega_max)",
                                 type=float)
    max_efold: float = param(12.0, "run at most this many e-foldings of the fastest-growing "
                             "commensurate lattice mode (inf: no cap)")
    density: str | None = shared("density", None, "continuity (3.2) or summation density "
                                 "(unset: summation for a fluid at fixed h or grad_h, "
                                 "continuity for variable h and a solid)", type=str)
    h_mode: str = shared("h_mode", "fixed")
    dp_follows_h: bool = shared("dp_follows_h", True)
    integrator: str = shared("integrator", "leapfrog")
    snapshots: int = shared("snapshots", 4)


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(cells=6, mode="1", periods=0.1, steps_per_period=20),
         dict(lattice="hexagonal", cells=8, mode="1,1", periods=0.1, steps_per_period=20),
         dict(lattice="chain", cells=16, mode="4", periods=0.1, steps_per_period=20,
              h_mode="grad_h", eps=0.2, rho_ratio=0.9, dp_follows_h=False),
         dict(cells=10, mode="1,1", branch="transverse", eps=0.2, eos="linear", mu=0.22,
              stress="0.01,0.005,-0.01", stress_rule="principal", xsph=0.5, rho_ratio=1.0,
              h_over_dp=1.5, periods=0.1, steps_per_period=60))


def lattice_positions(lattice, cells):
    """Perfect-lattice positions (N, d) and the periodic box lengths: the lattice's
    rectangular supercell (:meth:`dispersion.lattices.Lattice.supercell`)."""
    if lattice not in LATTICES:
        raise ValueError(f"lattice must be one of {LATTICES}, got {lattice!r}")
    return dispersion.get_lattice(lattice).supercell(cells)


def _short_side(lattice):
    """Shortest box side per ``cells`` (the hexagonal rows are √3/2 Δp apart)."""
    return min(dispersion.get_lattice(lattice).cell_sides)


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


def check_mode(p: Params):
    """The mode's wavevector must lie in the first Brillouin zone of the lattice (its
    boundary included): a k outside it displaces the particles exactly as k − G inside
    (G a reciprocal-lattice vector), so the box cannot tell them apart, while the
    predictions (of the one-branch models, which are not periodic in k) would be made for
    the longer k.  ValueError naming mode, cells and the alias."""
    lat = dispersion.get_lattice(p.lattice)
    mode = parse_mode(p.mode, lat.dim)
    box = p.cells * np.asarray(lat.cell_sides, float)     # the supercell's, without its points
    k = wavevector(mode, box)
    alias = _reduce_to_zone(lat, k)
    if np.linalg.norm(alias) >= np.linalg.norm(k) * (1 - 1e-9):
        return mode
    idx = np.rint(alias * box / (2 * np.pi)).astype(int)
    raise ValueError(
        f"mode={p.mode!r} aliases on cells={p.cells!r}: k = {np.round(k, 4).tolist()} "
        f"(|k| = {np.linalg.norm(k):.4g}/dp) lies outside the first Brillouin zone and moves "
        f"the particles exactly as mode {','.join(map(str, idx))} (k = "
        f"{np.round(alias, 4).tolist()}, |k| = {np.linalg.norm(alias):.4g}/dp); use that "
        "mode, or a larger cells for a longer wave")


def _reduce_to_zone(lat, k):
    """k − G with G the reciprocal-lattice vector that makes it shortest (k itself on the
    zone boundary)."""
    rec = np.asarray(lat.reciprocal, float)
    k = k - np.rint(np.linalg.solve(rec.T, k)) @ rec
    G, G2 = lat._zone_planes
    for _ in range(64):
        excess = k @ G.T - 0.5 * G2
        b = int(np.argmax(excess))
        if excess[b] <= 1e-9 * max(1.0, float(G2[b])):
            return k
        k = k - G[b]
    return k


@checked_once
def validate(p: Params):
    check_shared(p)                 # types, and the shared fields by their declaration
    check_choice(p, "lattice", LATTICES)
    check_choice(p, "eos", dispersion.EOSES)
    dim = dispersion.get_lattice(p.lattice).dim
    physics = scene_physics(p, dim)     # the rules between the physics fields, once
    if physics.solid and p.integrator == "leapfrog1":
        raise ValueError("integrator='leapfrog1' reuses the rates of the last step, which "
                         "the stress rate of a solid (mu, stress or stress_rule given) does "
                         "not allow: use leapfrog or midpoint")
    check_positive(p, "amplitude", "periods")
    check_optional_positive(p, "t_end", "dt_max")
    v = p.max_efold
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise ValueError(f"max_efold must be a positive number (inf: no cap), got {v!r}")
    for name in ("cells", "steps_per_period"):
        v = getattr(p, name)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    check_h_over_dp(p)
    try:                                   # memory of the run, before the engine's k grid
        check_run_size(p, float(p.cells) ** dim, dim, p.snapshots)
    except ValueError as exc:
        raise ValueError(f"cells={p.cells!r}: {exc}") from None
    check_mode(p)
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


def _sound_speed(p, physics):
    """c̄ of the CFL bound: the EOS's at ρ̄, with a solid's shear the continuum
    longitudinal speed √(c² + 2μ(1 − t_f)/ρ̄)."""
    c2 = dispersion.get_eos(p.eos).sound_speed2(p.rho_ratio, gamma=p.gamma)
    if physics.solid:
        c2 = c2 + 2 * p.mu * (1 - p.trace_factor) / p.rho_ratio
    return float(np.sqrt(c2))


def plan(p) -> dict:
    """The seeded mode and its run exactly as :func:`build` sets them up, without the
    particles: for a caller that needs the mode time or the cap before running.

    Returns a dict: ``mode`` (indices), ``kvec``, ``k``, ``direction``, ``mass``,
    ``polarisation`` X, ``branch_index``, ``predictions`` (``omega2_<model>``),
    ``omega2`` (the seeded mode's, complex: full model with R as ``local_R``),
    ``omega_max``, ``growth_max``, ``omega2_scale`` (:func:`lattice_extremes`),
    ``sound_speed`` c̄, ``physics`` (:func:`scene_physics`) and ``run`` (:func:`plan_run`'s
    dict).  Raises ValueError for bad parameters and :class:`NullModeError` for a null mode
    without ``t_end``.

    Examples
    --------
    >>> r = plan(Params(lattice="square", cells=8, mode="4,0", eps=0.2))
    >>> round(r["omega2"].real, 5), r["run"]["steps"], r["run"]["run_capped"]
    (0.02648, 400, False)
    >>> r = plan(Params(cells=8, mode="2,0", periods=1.0, steps_per_period=50, mu=0.22,
    ...                 eos="linear", rho_ratio=1.0, h_over_dp=1.5))      # a solid
    >>> r["run"]["steps"], r["run"]["run_capped"], round(r["omega2"].real, 4)
    (50, False, 0.5167)
    """
    validate(p)
    lat = dispersion.get_lattice(p.lattice)
    physics = scene_physics(p, lat.dim)
    mode = parse_mode(p.mode, lat.dim)
    kvec = wavevector(mode, lat.supercell(p.cells)[1])
    mass = scene_mass(p, physics)
    X, b, pred, kk, direction = predictions(p, kvec, mass)
    sel = "local" if p.local_R else "frozen"
    w2 = complex(pred[f"omega2_full_{sel}"], pred[f"omega2_full_{sel}_imag"])
    omega_max, growth_max, w2_scale = lattice_extremes(p, mass=mass)
    c_bar = _sound_speed(p, physics)
    run = plan_run(p, w2.real, omega_max=omega_max, growth_max=growth_max,
                   omega2_scale=w2_scale, sound_speed=c_bar,
                   omega_dt=1.0 if physics.solid else 2.0)
    return {"mode": mode, "kvec": kvec, "k": kk, "direction": direction, "mass": mass,
            "polarisation": X, "branch_index": b, "predictions": pred, "omega2": w2,
            "omega_max": omega_max, "growth_max": growth_max, "omega2_scale": w2_scale,
            "sound_speed": c_bar, "physics": physics, "run": run}


def commensurate_kvectors(lattice, cells):
    """Every distinct non-zero wavevector of the periodic box, (M, d) in 1/Δp
    (:meth:`dispersion.lattices.Lattice.commensurate_kvectors`).

    k = 2π (i/L_x, j/L_y[, l/L_z]) with each index in a window of ``cells``
    consecutive integers centred on 0: one representative per class modulo the
    reciprocal lattice (for the hexagonal supercell too), so M = N − 1.

    Examples
    --------
    >>> commensurate_kvectors("square", 4).shape
    (15, 2)
    """
    return dispersion.get_lattice(lattice).commensurate_kvectors(cells)


def seed_mode(model, state, xi, *, xsph=0.0, mu=0.0, trace_factor=1 / 3, S_bar=None):
    """Positions, density and stress of the linear system started from rest at the
    displacement ξ̃ (N, d) (module docstring), from the solver's own sums on ``state``
    (the unperturbed lattice: v = 0, ρ = ρ̄, S = S̄).  Returns (x, rho, S); ``rho`` and
    ``S`` are None without a stress field (a fluid: its ρ follows the positions)."""
    s = state
    if xsph == 0 and "S" not in s.fields:
        return s.x + xi, None, None
    ctx = model.rates(state.replace(v=xi))
    ops, s = ctx.ops, ctx.state
    X = ops.xsph_velocity(xi, s.m, s.rho, ctx.W, ctx.i, ctx.j, eps_x=xsph) if xsph > 0 else xi
    if "S" not in s.fields:
        return s.x + X, None, None
    drho = ops.continuity_rate(s.m, xi, s.x, ctx.box, ctx.F, ctx.i, ctx.j)
    G = ops.velocity_gradient(s.m, s.rho, xi, s.x, ctx.box, ctx.F, ctx.i, ctx.j)
    dS = ops.stress_rate(np.broadcast_to(S_bar, s.S.shape).copy(), G, mu, trace_factor)
    return s.x + X, s.rho + drho, s.S + dS


def _terms(p, physics, dim, mass):
    """The run's terms and smoothing for the scene's physics."""
    r = physics.resolve(dim)
    eos = EquationOfState(eos=p.eos, rho0=1.0, c0=1.0, gamma=p.gamma)
    dens = ContinuityDensity() if r.density == "continuity" else SummationDensity()
    R_from = "local" if p.local_R else "frozen"
    if physics.solid:
        terms = [dens, eos, VelocityGradient(),
                 StressRate(mu=p.mu, trace_factor=p.trace_factor),
                 ElasticMomentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp,
                                 stress_rule=r.stress_rule, R_from=R_from)]
        smoothing = None
    else:
        terms = [dens, eos, Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp,
                                     positive_term=r.positive_term, R_from=R_from,
                                     dp_follows_h=p.dp_follows_h,
                                     dp=None if p.dp_follows_h else 1.0)]
        # h modes: h_a = η(m/ρ_a)^{1/d} with η = h̄(ρ̄/m)^{1/d}, so h = h̄ at the lattice
        eta = p.h_over_dp * (p.rho_ratio / mass) ** (1.0 / dim)
        smoothing = {"fixed": None, "variable": VariableH(eta), "grad_h": GradH(eta)}[p.h_mode]
    if p.xsph > 0:
        terms.append(XSPH(eps_x=p.xsph))
    return tuple(terms), smoothing


def _snapshot_times(steps, dt, t_end, snapshots):
    """Snapshots on whole steps (every step is dt: the finite-difference ω² needs it), or
    evenly in time when there are fewer steps than snapshots (the solver subdivides)."""
    if steps < snapshots:
        return np.linspace(0, t_end, snapshots + 1)
    times = np.round(np.linspace(0, steps, snapshots + 1)) * dt
    times[-1] = t_end
    return times


def build(p: Params) -> Built:
    """The seeded periodic lattice and the inviscid terms of its physics."""
    pl = plan(p)                        # validates; NullModeError for a null mode
    physics = pl["physics"]
    dim = dispersion.get_lattice(p.lattice).dim
    resolved = physics.resolve(dim)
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
    shape_fn = np.cos(r0 @ kvec)
    xi = p.amplitude * shape_fn[:, None] * X[None, :]
    N = r0.shape[0]
    P_bar = float(dispersion.get_eos(p.eos).pressure(p.rho_ratio, gamma=p.gamma))
    fields = {"x": r0.copy(), "v": np.zeros_like(r0), "rho": np.full(N, p.rho_ratio),
              "m": np.full(N, mass), "h": np.full(N, p.h_over_dp)}
    S_bar = prestress(p.stress, dim)
    if physics.solid:
        fields["S"] = np.broadcast_to(S_bar, (N, dim, dim)).copy()
    if not (physics.solid and p.local_R):   # the reference state of a frozen R
        fields.update(P_R=np.full(N, P_bar), rho_R=np.full(N, p.rho_ratio))
        if physics.solid:
            fields["S_R"] = fields["S"].copy()
    state = State(fields, box=box)
    terms, smoothing = _terms(p, physics, dim, mass)
    model = Model(kernel=p.kernel, dim=dim, terms=terms, skin=SKIN, smoothing=smoothing)
    x, rho, S = seed_mode(model, state, xi, xsph=p.xsph, mu=p.mu,
                          trace_factor=p.trace_factor, S_bar=S_bar)
    if physics.solid:
        state = state.replace(x=x, rho=rho, S=S)
    else:
        state = state.replace(x=x)
        if resolved.density == "continuity":      # ρ of the displaced positions
            rho_init = Model(kernel=p.kernel, dim=dim,
                             terms=(SummationDensity(),)).rates(state)
            state = state.replace(rho=rho_init.derived["rho"])
    model.reset()
    norm = float(np.sum(shape_fn**2))

    def amplitude(state, ctx):
        disp = minimum_image(state.x - r0, box)
        return {"mode_amplitude": float(np.sum((disp @ X) * shape_fn) / norm)}

    run = {"integrator": p.integrator, "dt": dt, "t_end": t_end,
           "snapshot_times": _snapshot_times(rp["steps"], dt, t_end, p.snapshots)}

    def finish(ds):
        if ds.sizes["step"] >= 5:
            fit = fit_omega2(ds.step_time.values, ds.mode_amplitude.values,
                             omega2_guess=w2.real)
        else:                               # too short a run to fit four parameters
            fit = {"omega2": np.nan, "omega2_fd": np.nan, "residual": np.nan, "form": "none"}
        ds.attrs.update({k: float(v) for k, v in pred.items()})
        ds.attrs.update({"omega2_measured": fit["omega2"], "omega2_measured_fd": fit["omega2_fd"],
                         "fit_residual": fit["residual"], "fit_form": fit["form"],
                         "omega2_predicted": w2.real, "omega2_predicted_imag": w2.imag,
                         "k": kk, "kvec": kvec, "direction": np.atleast_1d(direction),
                         "polarisation": X, "branch_index": np.int32(b), "mass": mass,
                         "dt": dt, "t_end": t_end, "box": np.asarray(box),
                         "sound_speed": pl["sound_speed"], "solid": np.int32(physics.solid),
                         "density_rule": resolved.density,     # the rule used (param_* as given)
                         "positive_term_used": np.int32(resolved.positive_term),
                         "local_R": np.int32(bool(p.local_R))})
        if physics.solid:
            ds.attrs.update(c_L_continuum=pl["sound_speed"],
                            c_T_continuum=float(np.sqrt(p.mu / p.rho_ratio)))
        if "E_total" in ds:
            scale = max(float(np.max(ds.E_kin.values)), 1e-300)
            E = ds.E_total.values
            ds.attrs["energy_drift_relative"] = float(np.max(np.abs(E - E[0])) / scale)
            if "E_budget" in ds:
                Eb = ds.E_budget.values
                ds.attrs["energy_budget_relative"] = float(np.max(np.abs(Eb - Eb[0])) / scale)
        ds["r0"] = (("particle", "dim") if dim > 1 else ("particle",),
                    r0 if dim > 1 else r0[:, 0])
        _describe_stress(ds)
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


#: Units and names of a solid's output variables.
_SOLID_VARIABLES = {
    "S": ("rho0 c0^2", "deviatoric stress"),
    "E_el": ("rho0 c0^2 dp^2", "elastic (shear) energy"),
    "W_as": ("rho0 c0^2 dp^2", "work of the artificial stress"),
    "W_dev": ("rho0 c0^2 dp^2", "work of the deviatoric stress"),
}


def _describe_stress(ds):
    if "dim2" in ds.variables:
        ds["dim2"].attrs.setdefault("long_name", "space direction (second tensor index)")
    for name, (units, long_name) in _SOLID_VARIABLES.items():
        if name in ds:
            ds[name].attrs.setdefault("long_name", long_name)
            ds[name].attrs["units"] = units
