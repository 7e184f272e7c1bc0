"""Scene: a glass — particles relaxed to a disordered equilibrium in a periodic box (≈ 20 s).

``cells`` × ``cells`` particles of mass m = ρ̄Δp² (mean density ρ̄ = ``rho_ratio``·ρ₀)
start on the square lattice, each displaced by a uniform random vector with components
in ±``perturb``·Δp (default 0.5: the lattice is forgotten), and relax under summation
density, a repulsive linear EOS P = c₀²(ρ − ``relax_ratio``·ρ̄) (positive everywhere, so
the particles push apart instead of clumping) and the damping a = −v/τ, until the
kinetic energy has decayed (``t_end`` ≈ 20 τ).  The last snapshot is a disordered
equilibrium of those forces at mean density ρ̄: the state to diagnose with
:func:`dispersion.particle_modes` (under the Tait EOS at ρ̄ < ρ₀ it is in tension).

Lengths in Δp, time in Δp/c₀ (``UNIT_SYSTEM = "reduced"``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Model
from ..state import State
from ..terms import Damping, EquationOfState, Momentum, SummationDensity
from . import (
    Built,
    check_h_over_dp,
    check_positive,
    check_positive_int,
    check_run_size,
    check_shared,
    param,
    shared,
)

__all__ = ["Params", "SMOKE", "build", "validate", "UNIT_SYSTEM"]

UNIT_SYSTEM = "reduced"   # dp = rho0 = c0 = 1


@dataclass(frozen=True)
class Params:
    """Parameters of the glass relaxation."""

    cells: int = param(32, "particles per side of the periodic box (N = cells^2)")
    rho_ratio: float = param(0.95, "mean density rho_bar/rho0 of the glass")
    relax_ratio: float = param(0.9, "the relaxation EOS is P = c0^2 (rho - relax_ratio rho_bar)")
    perturb: float = param(0.5, "initial random displacement amplitude (units of dp)")
    tau: float = param(2.0, "damping time tau (dp/c0)")
    eps: float = shared("eps", 0.0, "artificial-pressure coefficient epsilon (2.8) of the "
                                    "relaxation (0: none; the pressure is positive)")
    h_over_dp: float = shared("h_over_dp", 1.3)
    kernel: str = shared("kernel", "cubic_spline")
    c0: float = shared("c0", 1.0)
    integrator: str = shared("integrator", "leapfrog")
    cfl: float = shared("cfl", 0.25)
    t_end: float = shared("t_end", 40.0)
    snapshots: int = shared("snapshots", 4)
    rng_seed: int = shared("rng_seed", 0)
    skin: float = shared("skin", 0.1)


#: Tiny configurations run by the scene smoke test.
SMOKE = (dict(cells=8, t_end=0.5),)


def validate(p: Params):
    check_shared(p)
    check_positive(p, "rho_ratio", "relax_ratio", "tau")
    check_positive_int(p, "cells")
    check_h_over_dp(p)
    if not 0 <= p.perturb:
        raise ValueError(f"perturb={p.perturb!r} must be >= 0")
    if p.relax_ratio >= 1:
        raise ValueError(f"relax_ratio={p.relax_ratio!r} must be < 1 (a positive pressure)")
    import dispersion
    if p.cells <= 2 * dispersion.get_kernel(p.kernel).radius * p.h_over_dp * 1.2:
        raise ValueError(f"cells={p.cells!r} is too small: the periodic box must exceed twice "
                         "the kernel support with the search skin")
    check_run_size(p, p.cells**2, 2, p.snapshots)


def build(p: Params) -> Built:
    """Jittered lattice, summation density, the repulsive linear EOS, damping."""
    validate(p)
    idx = np.arange(p.cells, dtype=float) + 0.5
    X, Y = np.meshgrid(idx, idx, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel()], axis=1)
    box = np.array([float(p.cells)] * 2)
    rng = np.random.default_rng(p.rng_seed)
    x = np.mod(x + p.perturb * rng.uniform(-1, 1, x.shape), box)
    N = x.shape[0]
    rho_bar = p.rho_ratio
    state = State({"x": x, "v": np.zeros_like(x), "rho": np.full(N, rho_bar),
                   "m": np.full(N, rho_bar), "h": np.full(N, p.h_over_dp)}, box=box)
    terms = (SummationDensity(),
             EquationOfState(eos="linear", rho0=p.relax_ratio * rho_bar, c0=p.c0),
             Momentum(eps=p.eps, positive_term=False, h_over_dp=p.h_over_dp),
             Damping(tau=p.tau))
    model = Model(kernel=p.kernel, dim=2, terms=terms, skin=p.skin)
    run = {"integrator": p.integrator, "dt": None, "cfl": p.cfl, "t_end": p.t_end,
           "snapshot_times": np.linspace(0, p.t_end, p.snapshots + 1)[:-1]}

    def finish(ds):
        ds.attrs["dp"] = 1.0
        ds.attrs["box"] = box
        return ds

    return Built(state, model, run, None, finish, {"n_particles": N, "dp": 1.0})
