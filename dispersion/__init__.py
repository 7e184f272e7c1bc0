"""Dispersion engine: ω²(k) of a perfect SPH lattice with Monaghan's artificial pressure.

Fluids with h fixed, variable h or grad-h (``h_mode``), and elastic solids under prestress
with artificial stress (``mu``, ``stress``, ``stress_rule``): :mod:`dispersion.models`.
Lengths in Δp, k in 1/Δp, ω² in (c₀/Δp)², ρ₀ = c₀ = Δp = 1.  See :func:`omega2`.
"""
from . import limits, symbolic
from .api import (
    MODELS,
    XsphSignWarning,
    dynamical_matrix,
    growth_rate,
    modes,
    omega2,
    polarised_omega2,
    prepare,
    summation_mass,
)
from .artificial_pressure import linearised_R, pair_R, particle_R
from .critical import critical_eps
from .elastic import stress_state
from .eos import EOSES, get_eos
from .kernels import KERNELS, Kernel, gaussian, get_kernel, make_kernel, q
from .lattices import LATTICES, direction_vector, get_lattice
from .models import DENSITIES, H_MODES, STRESS_RULES

__version__ = "0.1.0"

__all__ = ["limits", "symbolic", "XsphSignWarning", "omega2", "polarised_omega2", "modes", "dynamical_matrix", "growth_rate", "summation_mass", "prepare",
           "MODELS", "KERNELS", "LATTICES", "EOSES", "Kernel", "get_kernel", "make_kernel",
           "gaussian", "q", "get_lattice", "direction_vector", "get_eos", "particle_R",
           "pair_R", "linearised_R", "critical_eps", "stress_state", "H_MODES", "DENSITIES",
           "STRESS_RULES", "__version__"]
