"""Scene: extreme 1D expansion with an exact solution (Monaghan 2000 sec. 4, Figs 9–11).

Linear EOS P = c₀²(ρ − ρ₀) (4.1); particles uniformly on −L < x < L with
v = ζ₀x and ρ = ρ₀.  The exact solution (4.2)–(4.4): ζ(t) = ζ₀/(1 + ζ₀t),
v(x, t) = ζ(t)x (each particle keeps its initial velocity), ρ(t) = ρ₀/(1 + ζ₀t),
P = −c₀²ρ₀ζ₀t/(1 + ζ₀t) < 0: the fluid is in tension.  Viscosity α = 1
always on (receding pairs too), as the paper says.

The paper does not say whether h follows the expansion.  By t = 2.26 the
spacing has tripled: with h fixed (1.5Δp₀) every neighbour is beyond 2h once
the spacing exceeds 3Δp₀ (t > 2) and SPH stops interacting.  The default is
therefore ``h_mode="variable"``: h_a = (h/Δp)(m/ρ_a), the symmetric pair kernel
W(r, (h_a + h_b)/2), and Δp of f = W/W(Δp) following as h/(h/Δp)
(``dp_follows_h=True``; ``False`` keeps Δp of f at the initial spacing ``dp``).
The other h modes (:mod:`simulate.smoothing`): ``fixed`` (h = (h/Δp)Δp₀ for ever),
``grad_h`` (h_a and ρ_a = Σ_b m W(r_ab, h_a) solved together, the Ω_a terms; needs
``density="summation"``) and ``global`` (one h = (h/Δp)⟨m/ρ⟩ for every particle: h
follows the mean expansion, not each particle's density).  ``studies.paper_scenes``
runs fixed and variable; ``studies.expansion_growth`` every mode.
(The boolean ``h_follows`` of earlier versions is ``h_mode`` variable / fixed.)

Seeding: a perfect chain in uniform expansion only has the free ends to seed
the instability; in addition every particle is displaced by a uniform random
amount of ``seed`` × Δp (default 1e-6) from ``rng_seed``.

Units: any consistent set; the paper's values are the defaults (ρ₀ = 10,
Δp = 0.1, c₀ = 1, ζ₀ = 1, so velocities are in units of c₀).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Model
from ..smoothing import SMOOTHING, get_smoothing
from ..state import State
from ..terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity, Viscosity
from . import (
    Built,
    check_h_over_dp,
    check_nonneg,
    check_physics,
    check_positive,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)

__all__ = ["Params", "SMOKE", "build", "validate", "exact_zeta", "exact_rho", "exact_pressure"]


@dataclass(frozen=True)
class Params:
    """Parameters of the 1D expansion (defaults: the paper's values)."""

    eps: float = shared("eps", 0.2)
    n: float = shared("n", 4.0)
    rho0: float = shared("rho0", 10.0, "reference and initial density rho0 (mass/length)")
    c0: float = shared("c0", 1.0, "sound speed c0 of the linear EOS (4.1) (length/time)")
    zeta0: float = param(1.0, "initial velocity gradient zeta0 (1/time)")
    dp: float = param(0.1, "initial particle spacing (length)")
    h_over_dp: float = shared("h_over_dp", 1.5)
    half_length: float = param(10.0, "particles fill -L < x < L, L in length units")
    alpha: float = shared("alpha", 1.0)
    beta: float = shared("beta", 0.0)
    visc_always_on: bool = param(True, "viscosity on for receding pairs too (paper: yes)")
    positive_term: bool = shared("positive_term", True)
    h_mode: str = param("variable", "fixed, variable (h = (h/dp) m/rho_a), grad_h (h and "
                        "summation rho solved together, Omega terms) or global (one h from "
                        "the mean m/rho)", choices=SMOOTHING)   # the solver's h rules
    dp_follows_h: bool = param(True, "dp of f = W/W(dp) follows h (else the initial dp)")
    density: str = shared("density", "continuity")
    kernel: str = shared("kernel", "cubic_spline")
    integrator: str = shared("integrator", "leapfrog")
    dt: float = shared("dt", 0.0)
    cfl: float = shared("cfl", 0.2)
    t_end: float = shared("t_end", 6.0)
    snapshot_dt: float = param(0.1, "interval between snapshots (time); 2.26, 2.94 added")
    seed: float = shared("seed", 1e-6)
    rng_seed: int = shared("rng_seed", 0)


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(half_length=1.0, t_end=0.1),
         dict(half_length=1.0, t_end=0.1, h_mode="fixed", density="summation"),
         dict(half_length=1.0, t_end=0.1, h_mode="grad_h", density="summation",
              dp_follows_h=False),
         dict(half_length=1.0, t_end=0.1, h_mode="global"))


def exact_zeta(t, zeta0=1.0):
    """ζ(t) = ζ₀/(1 + ζ₀t), (4.2)."""
    return zeta0 / (1.0 + zeta0 * np.asarray(t, float))


def exact_rho(t, rho0=10.0, zeta0=1.0):
    """ρ(t) = ρ₀/(1 + ζ₀t), (4.3)."""
    return rho0 / (1.0 + zeta0 * np.asarray(t, float))


def exact_pressure(t, rho0=10.0, zeta0=1.0, c0=1.0):
    """P(t) = −c₀²ρ₀ζ₀t/(1 + ζ₀t), (4.4)."""
    t = np.asarray(t, float)
    return -c0**2 * rho0 * zeta0 * t / (1.0 + zeta0 * t)


@checked_once
def validate(p: Params):
    check_shared(p)
    check_positive(p, "dp", "half_length", "snapshot_dt")
    check_nonneg(p, "zeta0")
    for name in ("visc_always_on", "dp_follows_h"):
        if not isinstance(getattr(p, name), (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {getattr(p, name)!r}")
    check_physics(p)
    check_h_over_dp(p)
    if 2 * p.half_length / p.dp < 4:
        raise ValueError(f"dp={p.dp!r} gives fewer than 4 particles on -L < x < L")
    check_run_size(p, 2 * p.half_length / p.dp, 1, int(p.t_end / p.snapshot_dt) + 3)


def build(p: Params) -> Built:
    """Initial chain, the terms (density, linear EOS, momentum + AP, viscosity)."""
    validate(p)
    N = int(round(2 * p.half_length / p.dp))
    x0 = -p.half_length + (np.arange(N) + 0.5) * p.dp
    rng = np.random.default_rng(p.rng_seed)
    x = x0 + p.seed * p.dp * rng.uniform(-1, 1, N)
    m = np.full(N, p.rho0 * p.dp)
    h = np.full(N, p.h_over_dp * p.dp)
    state = State({"x": x[:, None], "v": (p.zeta0 * x0)[:, None], "rho": np.full(N, p.rho0),
                   "m": m, "h": h, "x0": x0[:, None]})
    dens = ContinuityDensity() if p.density == "continuity" else SummationDensity()
    terms = (dens,
             EquationOfState(eos="linear", rho0=p.rho0, c0=p.c0),
             Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, positive_term=p.positive_term,
                      dp_follows_h=p.dp_follows_h, dp=None if p.dp_follows_h else p.dp),
             Viscosity(alpha=p.alpha, beta=p.beta, always_on=p.visc_always_on))
    smoothing = get_smoothing(p.h_mode, h_factor=None if p.h_mode == "fixed" else p.h_over_dp)
    model = Model(kernel=p.kernel, dim=1, terms=terms, smoothing=smoothing, skin=0.1)
    centre = int(np.argmin(np.abs(x0 - 0.5 * p.dp)))     # the particle just right of x = 0

    def diagnostics(state, ctx):
        return {"rho_centre": float(ctx.rho[centre]), "x_centre": float(state.x[centre, 0])}

    times = np.arange(0.0, p.t_end + 1e-9, p.snapshot_dt)
    times = np.union1d(times, [t for t in (2.26, 2.94) if t <= p.t_end])
    run = {"integrator": p.integrator, "dt": p.dt or None, "cfl": p.cfl, "t_end": p.t_end,
           "snapshot_times": times}

    def finish(ds):
        ds["x0"] = (("particle",), x0, {"long_name": "initial position"})
        ds["rho_exact"] = (("time",), exact_rho(ds.time.values, p.rho0, p.zeta0))
        ds["rho_centre_exact"] = (("step",), exact_rho(ds.step_time.values, p.rho0, p.zeta0))
        ds.attrs["centre_particle"] = np.int32(centre)
        return ds

    return Built(state, model, run, diagnostics, finish)
