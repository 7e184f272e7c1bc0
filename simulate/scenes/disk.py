"""Scene: a disk of fluid under tension (Monaghan 2000 sec. 4, Figs 7–8).

Particles of a 50×50 square grid (cell centres on [−R, R]², Δp = 2R/50) inside
the circle of radius R = 0.1 are kept; ρ = ρ̄ = 0.98ρ₀ (the text; the caption
of Fig. 7 says 0.95 — a parameter), v = 0, Tait EOS γ = 7, h = 1.3Δp, cubic
spline, continuity density (3.2), viscosity α = 0.01, β = 0.02 (approaching
pairs), leapfrog (A4–A8), 1000 steps; ε = 0 against n = 4, ε = 0.2.

Not given by the paper, so parameters with stated defaults: ρ₀ = 1, c₀ = 1
(so the time unit is R/(0.1 c₀)) and a fixed dt = 1e-3 (≈ 0.18 h/c_s, 1000 steps
= 1 time unit = 250 Δp/c₀, about 45 e-folding times of the fastest ε = 0 mode,
growth rate 0.18 c₀/Δp from the full D(k)).

Seeding: the ragged grid edge perturbs the disk; in addition every particle
is displaced by a uniform random vector with components in ±``seed``·Δp
(default 1e-6) from ``rng_seed``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis import clumping_fraction
from ..model import Model
from ..state import State
from ..terms import XSPH, ContinuityDensity, EquationOfState, Momentum, SummationDensity, Viscosity
from . import (
    Built,
    check_h_over_dp,
    check_positive,
    check_positive_int,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)

__all__ = ["Params", "SMOKE", "build", "validate"]


@dataclass(frozen=True)
class Params:
    """Parameters of the disk (defaults: the paper's, plus stated choices)."""

    eps: float = shared("eps", 0.2)
    n: float = shared("n", 4.0)
    rho_ratio: float = param(0.98, "initial density rho_bar/rho0 (text 0.98, caption 0.95)")
    rho0: float = shared("rho0", 1.0, "reference density rho0 (mass/area)")
    c0: float = shared("c0", 1.0)
    gamma: float = shared("gamma", 7.0)
    radius: float = param(0.1, "disk radius R (length)")
    grid: int = param(50, "grid points per side of the square [-R, R]^2")
    h_over_dp: float = shared("h_over_dp", 1.3)
    alpha: float = shared("alpha", 0.01)
    beta: float = shared("beta", 0.02)
    positive_term: bool = shared("positive_term", True)
    density: str = shared("density", "continuity")
    xsph: float = shared("xsph", 0.0)
    kernel: str = shared("kernel", "cubic_spline")
    integrator: str = shared("integrator", "leapfrog")
    dt: float = shared("dt", 1e-3)
    cfl: float = shared("cfl", 0.2)
    steps: int = shared("steps", 1000)
    snapshots: int = shared("snapshots", 10)
    seed: float = shared("seed", 1e-6)
    rng_seed: int = shared("rng_seed", 0)
    skin: float = shared("skin", 0.1)


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(grid=10, steps=3),
         dict(grid=10, steps=3, integrator="midpoint", density="summation", xsph=0.5))


@checked_once
def validate(p: Params):
    check_shared(p)
    check_positive(p, "rho_ratio", "radius")
    check_positive_int(p, "grid")
    check_h_over_dp(p)
    if p.grid < 4:
        raise ValueError(f"grid={p.grid!r} is too small (>= 4)")
    check_run_size(p, np.pi / 4 * p.grid**2, 2, p.snapshots)


def build(p: Params) -> Built:
    """Disk particles and terms (density, Tait, momentum + AP, viscosity[, XSPH])."""
    validate(p)
    dp = 2 * p.radius / p.grid
    c = -p.radius + (np.arange(p.grid) + 0.5) * dp
    X, Y = np.meshgrid(c, c, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel()], axis=1)
    x = x[np.einsum("ij,ij->i", x, x) < p.radius**2]
    N = x.shape[0]
    rng = np.random.default_rng(p.rng_seed)
    x = x + p.seed * dp * rng.uniform(-1, 1, x.shape)
    rho_bar = p.rho_ratio * p.rho0
    state = State({"x": x, "v": np.zeros_like(x), "rho": np.full(N, rho_bar),
                   "m": np.full(N, rho_bar * dp**2), "h": np.full(N, p.h_over_dp * dp)})
    terms = [ContinuityDensity() if p.density == "continuity" else SummationDensity(),
             EquationOfState(eos="tait", rho0=p.rho0, c0=p.c0, gamma=p.gamma),
             Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, positive_term=p.positive_term),
             Viscosity(alpha=p.alpha, beta=p.beta)]
    if p.xsph > 0:
        terms.append(XSPH(eps_x=p.xsph))
    model = Model(kernel=p.kernel, dim=2, terms=tuple(terms), skin=p.skin)
    dt = p.dt or None
    run = {"integrator": p.integrator, "dt": dt, "cfl": p.cfl, "steps": p.steps}
    if dt is not None:
        run["snapshot_times"] = np.linspace(0, p.steps * dt, p.snapshots + 1)[:-1]

    def finish(ds):
        xs = ds.x.isel(time=-1).values
        ds.attrs["dp"] = dp
        ds.attrs["clumping_fraction"] = clumping_fraction(xs, dp)
        ds["clumping"] = (("time",), np.array([clumping_fraction(ds.x.isel(time=k).values, dp)
                                               for k in range(ds.sizes["time"])]),
                          {"long_name": "share of particles with nearest neighbour < dp/2"})
        return ds

    return Built(state, model, run, None, finish, {"dp": dp, "n_particles": N})
