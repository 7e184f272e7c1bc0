"""Scene: two colliding rubber rings (Monaghan 2000 sec. 4.3, Figs 12–13).

Paper units: density ρ₀, length 1 cm, velocity c₀ = 852 m/s, so time 1 cm/c₀ =
11.74 μs and stress ρ₀c₀²; μ = 0.22.  Two rings of inner radius 3 cm and outer
radius 4 cm; particles on a Cartesian grid of spacing Δp = 0.1 cm (cell centres
(i + ½)Δp about each ring's centre, so none sits on a circle) inside each annulus —
2196 particles a ring, 4392 in all; ring 0 starts at negative x and moves at +0.059 c₀,
ring 1 at −0.059 c₀ (relative speed 0.118 c₀ ≈ 100 m/s).  h = 1.5Δp, cubic spline,
m = ρ₀Δp², ρ = ρ₀, S = 0 at the start; continuity density (3.2), P = c₀²(ρ − ρ₀)
(4.7), Hooke's law with the Jaumann rate (4.8)–(4.10) (``trace_factor`` 1/3 as
printed: plane strain, the cylinders being long in z; 1/2 strictly 2D), momentum (4.11)
with artificial stress (4.12)–(4.13) by the ``component`` rule as printed or the
``principal``-axis rule, n = 4, Monaghan viscosity α = 1, XSPH (4.14) with 0.5, the
appendix leapfrog (A4)–(A8) advancing S too.  Both rings interact through the same
SPH sums (one body of one material, as the paper and its peers do).

Not stated by the paper — parameters with these defaults:

* **gap** 2Δp between the outer circles (PySPH's example uses a gap of a few Δp): the
  nearest particles of the two rings start 3Δp = 2h apart, at the edge of the kernel;
  **impact** is when they are Δp apart (the two SPH surfaces, Δp/2 outside the outer
  particles, touch): ``t_impact`` = (d_min(0) − Δp)/(2 × 0.059) = 1.69 cm/c₀, the rings
  moving rigidly until then;
* **β = 1** (PySPH's default for this scheme; the quadratic term matters only near
  Mach 1, and the impact is at Mach 0.12);
* **time step**: dt = ``cfl`` × h/c_L with the elastic (longitudinal) wave speed
  c_L = √(c₀² + (4/3)μ/ρ₀) = 1.137 c₀ (t_f = 1/3); ``cfl`` = 0.3 by default
  (0.0396 cm/c₀, 3 537 steps to t = 140) — the smaller of Monaghan's h/(c + 0.6αc)
  bound for α = 1 (0.6 h/c_L) and the leapfrog limit 2/ω_max of the lattice's fastest
  mode, halved; ``studies.rings`` checks the results against cfl = 0.15;
* **run length** t_end = 140 cm/c₀ = 1 643 μs, well past the rebound (≥ 1000 μs after
  impact);
* **n = 4** (the exponent of f in (4.11); the paper uses 4 elsewhere).

``rotate`` (degrees) rotates the whole initial scene (positions, velocities, the grid)
about the origin: with the principal-axis rule the rotated run is the rotated image of
the unrotated one to round-off; with the component rule it is not.

Diagnostics (``finish``): per snapshot and ring (dims ``time``, ``ring``) the number of
fragments, debris particles, largest crack opening, diameters along and across the
collision axis and the centre-of-mass velocity; per step the centre-of-mass velocity
along the axis of each ring (``step``, ``ring``), the angular momentum and the total
energy with its budget; in attrs the impact time, the time of maximum compression
(the largest elastic energy E_el), the fragments there and at the end, the rebound
speed, the diameters at 500 and 1000 μs after impact, the energy drift.  See
:mod:`simulate.scenes._rings_analysis` for the definitions (fragment links 1.5Δp).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from dispersion.artificial_stress import STRESS_RULES

from ..model import Model
from ..state import State
from ..terms import XSPH, ContinuityDensity, EquationOfState, VelocityGradient, Viscosity
from ..terms.elastic import ElasticMomentum, StressRate
from . import (
    Built,
    check_choice,
    check_h_over_dp,
    check_nonneg,
    check_positive,
    check_positive_int,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)
from ._rings_analysis import (
    broken_links,
    crack_opening,
    diameters,
    initial_bonds,
    nn_strain,
    ring_fragments,
)

__all__ = ["Params", "SMOKE", "build", "validate", "TIME_UNIT_US", "longitudinal_speed",
           "ring_positions", "UNITS"]

#: One time unit, 1 cm/c₀ with c₀ = 852 m/s, in μs.
TIME_UNIT_US = 1e-2 / 852.0 * 1e6
UNIT_SYSTEM = "scene"
#: Units of the scene's variables (length cm, velocity c₀, density ρ₀, stress ρ₀c₀², time
#: cm/c₀ = 11.74 μs, mass ρ₀ cm² per unit depth, energy ρ₀c₀² cm² per unit depth).
UNITS = {"x": "cm", "v": "c0", "rho": "rho0", "P": "rho0 c0^2", "S": "rho0 c0^2",
         "m": "rho0 cm^2", "h": "cm", "time": "cm/c0", "step_time": "cm/c0", "dt": "cm/c0",
         "E_kin": "rho0 c0^2 cm^2", "E_int": "rho0 c0^2 cm^2", "E_el": "rho0 c0^2 cm^2",
         "E_visc": "rho0 c0^2 cm^2", "W_as": "rho0 c0^2 cm^2", "W_dev": "rho0 c0^2 cm^2",
         "E_total": "rho0 c0^2 cm^2", "E_budget": "rho0 c0^2 cm^2",
         "momentum": "rho0 c0 cm^2", "angular_momentum": "rho0 c0 cm^3", "r_min": "cm",
         "ring": "1", "fragments": "1", "debris": "1", "crack_opening": "cm",
         "diameter_axial": "cm", "diameter_transverse": "cm", "com_velocity": "c0",
         "com_v_axial": "c0", "broken_links": "1", "com_axial": "cm", "strain_max": "1", "x0": "cm"}
LONG_NAMES = {
    "ring": "ring label (0: starts at negative x)", "fragments": "number of fragments",
    "debris": "particles in components smaller than min_fragment",
    "crack_opening": "largest stretch of an initial link (crack opening)",
    "diameter_axial": "ring extent along the collision axis (horizontal diameter)",
    "diameter_transverse": "ring extent across the collision axis (vertical diameter)",
    "com_velocity": "centre-of-mass velocity of the ring",
    "com_v_axial": "centre-of-mass velocity of the ring along the collision axis",
    "angular_momentum": "total angular momentum about the origin (z)",
    "E_el": "elastic (shear) energy sum m (S:S + c trS^2)/(4 mu rho)",
    "W_as": "work done by the artificial stress", "W_dev": "work done by the deviatoric stress",
    "strain_max": "largest relative change of an initial link length (fragments only)",
    "x0": "initial particle position", "S": "deviatoric stress",
    "broken_links": "initial links now longer than link x dp",
    "com_axial": "centre-of-mass position of the ring along the collision axis",
    "dim2": "space direction (second tensor index)",
}


@dataclass(frozen=True)
class Params:
    """Parameters of the rings (paper units: cm, c₀, ρ₀; defaults: the paper's values
    and the stated choices)."""

    eps: float = shared("eps", 0.2, "artificial-stress coefficient epsilon (4.13); 0 = off")
    stress_rule: str = param("component", "artificial-stress rule: component (4.13) or "
                             "principal (principal axes)")
    n: float = shared("n", 4.0, "exponent n of f in (4.11)")
    xsph: float = shared("xsph", 0.5)
    mu: float = param(0.22, "shear modulus mu (rho0 c0^2)")
    trace_factor: float = param(1 / 3, "t_f of (4.8): 1/3 plane strain (printed), 1/2 2D")
    rho0: float = shared("rho0", 1.0, "reference density rho0 (the unit of density)")
    c0: float = shared("c0", 1.0, "sound speed c0 of (4.7) (c0)")
    r_inner: float = param(3.0, "inner ring radius (cm)")
    r_outer: float = param(4.0, "outer ring radius (cm)")
    dp: float = param(0.1, "grid spacing dp (cm)")
    speed: float = param(0.059, "speed of each ring towards the other (c0)")
    gap: float = param(2.0, "gap between the outer circles (units of dp)")
    h_over_dp: float = shared("h_over_dp", 1.5)
    alpha: float = shared("alpha", 1.0)
    beta: float = shared("beta", 1.0)
    kernel: str = shared("kernel", "cubic_spline")
    integrator: str = shared("integrator", "leapfrog")
    cfl: float = shared("cfl", 0.3, "dt = cfl h/c_L, c_L = sqrt(c0^2 + 4/3 mu/rho0)")
    dt: float = shared("dt", 0.0, "fixed time step (cm/c0); 0 = cfl h/c_L")
    t_end: float = shared("t_end", 140.0, "end time (cm/c0; 1 cm/c0 = 11.74 us)")
    snapshot_every: float = param(2.0, "interval between snapshots (cm/c0); impact and "
                                  "500, 1000 us after it are added")
    rotate: float = param(0.0, "rotate the whole initial scene by this angle (degrees)")
    link: float = param(1.5, "fragment links: particles closer than link x dp")
    min_fragment: int = param(10, "smallest component counted as a fragment (particles)")
    skin: float = shared("skin", 0.1)


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(dp=0.4, t_end=1.0, snapshot_every=0.5),
         dict(dp=0.4, t_end=0.6, stress_rule="principal", xsph=0.0, rotate=30.0))


@checked_once
def validate(p: Params):
    check_shared(p)
    check_choice(p, "stress_rule", STRESS_RULES)
    check_positive(p, "r_outer", "dp", "snapshot_every", "link")
    check_nonneg(p, "r_inner", "speed", "gap", "mu", "trace_factor", "rotate")
    check_positive_int(p, "min_fragment")
    if p.trace_factor > 1:
        raise ValueError(f"trace_factor must be in [0, 1], got {p.trace_factor!r}")
    if p.r_inner >= p.r_outer:
        raise ValueError(f"r_inner={p.r_inner!r} must be below r_outer={p.r_outer!r}")
    if p.r_outer - p.r_inner < 2 * p.dp:
        raise ValueError(f"the ring (width {p.r_outer - p.r_inner:g} cm) needs at least two "
                         f"grid spacings dp={p.dp!r} across")
    if p.rotate >= 360:
        raise ValueError(f"rotate must be in [0, 360) degrees, got {p.rotate!r}")
    check_h_over_dp(p)
    # memory before any particle is placed: two rings of area π(r_o² − r_i²) on a dp grid
    n = 2 * np.pi * (p.r_outer**2 - p.r_inner**2) / p.dp**2
    check_run_size(p, n, 2, int(p.t_end / p.snapshot_every) + 4)


def longitudinal_speed(p: Params) -> float:
    """c_L = √(c₀² + 2μ(1 − t_f)/ρ₀) (= √(c₀² + (4/3)μ/ρ₀) for t_f = 1/3)."""
    return float(np.sqrt(p.c0**2 + 2 * p.mu * (1 - p.trace_factor) / p.rho0))


def ring_positions(p: Params):
    """Grid points (i + ½)Δp about the origin inside r_inner ≤ r < r_outer, (M, 2)."""
    k = int(np.ceil(p.r_outer / p.dp)) + 1
    c = (np.arange(-k, k) + 0.5) * p.dp
    X, Y = np.meshgrid(c, c, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel()], axis=1)
    r2 = np.einsum("ij,ij->i", x, x)
    return x[(r2 >= p.r_inner**2) & (r2 < p.r_outer**2)]


def build(p: Params) -> Built:
    """Two rings approaching along x and the elastic terms."""
    validate(p)
    one = ring_positions(p)
    xc = p.r_outer + 0.5 * p.gap * p.dp
    x = np.vstack([one - [xc, 0.0], one + [xc, 0.0]])
    M = one.shape[0]
    N = 2 * M
    ring = np.repeat(np.arange(2, dtype=np.int32), M)
    v = np.zeros_like(x)
    v[:M, 0], v[M:, 0] = p.speed, -p.speed
    th = np.radians(p.rotate)
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    axis = rot[:, 0]
    x, v = x @ rot.T, v @ rot.T
    d_min = float(cKDTree(x[:M]).query(x[M:], k=1)[0].min())
    t_impact = max(0.0, (d_min - p.dp) / (2 * p.speed)) if p.speed > 0 else np.inf
    cL = longitudinal_speed(p)
    h = p.h_over_dp * p.dp
    dt = p.dt if p.dt > 0 else p.cfl * h / cL
    state = State({"x": x, "v": v, "rho": np.full(N, p.rho0), "m": np.full(N, p.rho0 * p.dp**2),
                   "h": np.full(N, h), "S": np.zeros((N, 2, 2)), "ring": ring})
    terms = [ContinuityDensity(),
             EquationOfState(eos="linear", rho0=p.rho0, c0=p.c0),
             VelocityGradient(),
             StressRate(mu=p.mu, trace_factor=p.trace_factor),
             ElasticMomentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, stress_rule=p.stress_rule),
             Viscosity(alpha=p.alpha, beta=p.beta)]
    if p.xsph > 0:
        terms.append(XSPH(eps_x=p.xsph))
    model = Model(kernel=p.kernel, dim=2, terms=tuple(terms), skin=p.skin)
    us = TIME_UNIT_US
    special = [t_impact, t_impact + 500 / us, t_impact + 1000 / us]
    snaps = np.arange(0.0, p.t_end + 1e-9, p.snapshot_every)
    snaps = np.unique(np.concatenate([snaps, [t for t in special if t <= p.t_end], [p.t_end]]))
    run = {"integrator": p.integrator, "dt": dt, "t_end": p.t_end, "snapshot_times": snaps}
    mass = state.m
    Mr = np.bincount(ring, weights=mass, minlength=2)

    def diagnostics(s, ctx):
        ax, vx = s.x @ axis, s.v @ axis
        com = np.bincount(ring, weights=mass * ax, minlength=2) / Mr
        vel = np.bincount(ring, weights=mass * vx, minlength=2) / Mr
        Lz = float(np.sum(mass * (s.x[:, 0] * s.v[:, 1] - s.x[:, 1] * s.v[:, 0])))
        return {"com_axial_0": com[0], "com_axial_1": com[1], "com_v_axial_0": vel[0],
                "com_v_axial_1": vel[1], "angular_momentum": Lz}

    def finish(ds):
        return _finish(ds, p, axis, t_impact, x, v)

    attrs = {"n_particles": N, "particles_per_ring": M, "dt": dt, "c_L": cL,
             "t_impact": t_impact, "time_unit_us": us, "collision_axis": axis,
             "unit_system": ("length cm, velocity c0 = 852 m/s, time cm/c0 = 11.74 us, "
                             "density rho0, stress rho0 c0^2, mass rho0 cm^2 per unit depth")}
    return Built(state, model, run, diagnostics, finish, attrs)


def _at(times, t):
    return int(np.argmin(np.abs(np.asarray(times) - t)))


def _finish(ds, p, axis, t_impact, x0, v0):
    """Ring diagnostics per snapshot, summary attrs, units."""
    ds = ds.set_coords("ring")          # the per-particle label; dim "ring" indexes rings
    ring = ds.ring.values
    times = ds.time.values
    bonds = initial_bonds(x0, ring, p.link, p.dp)
    nt = times.size
    frag = np.zeros((nt, 2), np.int32)
    deb = np.zeros((nt, 2), np.int32)
    crack = np.zeros((nt, 2))
    dax = np.zeros((nt, 2))
    dtr = np.zeros((nt, 2))
    comv = np.zeros((nt, 2, 2))
    strain = np.zeros(nt)
    broken = np.zeros((nt, 2), np.int32)
    m = ds.m.values
    Mr = np.bincount(ring, weights=m, minlength=2)
    for k in range(nt):
        xk = ds.x.values[k]
        vk = ds.v.values[k]
        frag[k], deb[k], keep = ring_fragments(xk, ring, 2, p.link, p.dp, p.min_fragment)
        crack[k] = crack_opening(xk, bonds, ring, 2, keep)
        dax[k], dtr[k] = diameters(xk, ring, 2, axis, keep)
        for c in range(2):
            comv[k, :, c] = np.bincount(ring, weights=m * vk[:, c], minlength=2) / Mr
        strain[k] = nn_strain(xk, bonds, keep)
        broken[k] = broken_links(xk, bonds, ring, 2, p.link * p.dp)
    ds["fragments"] = (("time", "ring"), frag)
    ds["debris"] = (("time", "ring"), deb)
    ds["crack_opening"] = (("time", "ring"), crack)
    ds["diameter_axial"] = (("time", "ring"), dax)
    ds["diameter_transverse"] = (("time", "ring"), dtr)
    ds["com_velocity"] = (("time", "ring", "dim"), comv)
    ds["strain_max"] = (("time",), strain)
    ds["broken_links"] = (("time", "ring"), broken)
    for name in ("com_axial", "com_v_axial"):
        ds[name] = (("step", "ring"), np.stack([ds[f"{name}_{r}"].values for r in (0, 1)], 1))
        ds = ds.drop_vars([f"{name}_0", f"{name}_1"])
    ds["x0"] = (("particle", "dim"), x0)
    # summary
    ts = ds.step_time.values
    sep = ds.com_axial.values[:, 1] - ds.com_axial.values[:, 0]
    k_mc = int(np.argmax(ds.E_el.values))          # maximum compression: most stored energy
    vax = ds.com_v_axial.values
    # Reached only if the stored energy peaked before the end; a rebound only if the
    # rings then move apart (relative axial velocity > 0).  Otherwise NaN, not t_end.
    compressed = bool(k_mc < ts.size - 1)
    rebound = compressed and bool(vax[-1, 1] - vax[-1, 0] > 0)
    t_mc = float(ts[k_mc]) if compressed else float("nan")
    nan2 = np.full(2, np.nan)
    E, Eb, Ek = ds.E_total.values, ds.E_budget.values, ds.E_kin.values
    scale = max(float(Ek[0]), 1e-300)
    us = TIME_UNIT_US
    att = {"t_max_compression": t_mc,
           "separation_max_compression": float(sep[k_mc]) if compressed else float("nan"),
           "separation_min": float(sep.min()),
           "max_compression_reached": int(compressed), "rebound_reached": int(rebound),
           "rebound_status": "reached" if rebound else (
               "not reached: the rings have not separated by t_end (still approaching or "
               "in contact); t_max_compression, rebound_speed and restitution are NaN"
               if not compressed else "not reached: the rings have not separated by t_end; "
               "rebound_speed and restitution are NaN"),
           "fragments_max_compression": frag[_at(times, t_mc)] if compressed
           else np.full(2, -1, np.int32),
           "fragments_end": frag[-1], "fragments_max": frag.max(axis=0),
           "crack_opening_max": crack.max(axis=0),
           "rebound_speed": np.array([-vax[-1, 0], vax[-1, 1]]) if rebound else nan2,
           "restitution": float((vax[-1, 1] - vax[-1, 0]) / max(vax[0, 0] - vax[0, 1], 1e-300))
           if rebound else float("nan"),
           "energy_drift": float(np.max(np.abs(E - E[0])) / scale),
           "energy_drift_end": float((E[-1] - E[0]) / scale),
           "energy_budget_drift": float(np.max(np.abs(Eb - Eb[0])) / scale),
           "thermal_fraction_end": float(-ds.E_visc.values[-1] / scale),
           "momentum_drift": float(np.max(np.abs(ds.momentum.values - ds.momentum.values[0]))),
           "angular_momentum_drift": float(np.max(np.abs(ds.angular_momentum.values
                                                         - ds.angular_momentum.values[0]))),
           "strain_max_intact": float(strain[(frag == 1).all(axis=1)].max(initial=0.0))}
    for us_after in (500, 1000):
        t = t_impact + us_after / us
        if t <= times[-1] + 1e-9:
            k = _at(times, t)
            att[f"diameter_axial_{us_after}us"] = dax[k]
            att[f"diameter_transverse_{us_after}us"] = dtr[k]
    ds.attrs.update(att)
    for name, var in ds.variables.items():
        if name in UNITS:
            var.attrs["units"] = UNITS[name]
        if name in LONG_NAMES:
            var.attrs["long_name"] = LONG_NAMES[name]
    return ds
