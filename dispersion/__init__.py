"""Dispersion engine: ω²(k) of a perfect SPH lattice with Monaghan's artificial pressure.

Fluids with h fixed, variable h or grad-h (``h_mode``), and elastic solids under prestress
with artificial stress (``mu``, ``stress``, ``stress_rule``), described by one
:class:`Physics` (or the same keywords).  Lengths in Δp, k in 1/Δp, ω² in (c₀/Δp)²,
ρ₀ = c₀ = Δp = 1.  See :func:`omega2`.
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
from .fourier import kernel_fourier
from .kernels import KERNELS, Kernel, gaussian, get_kernel, make_kernel, q
from .lattices import LATTICES, direction_vector, get_lattice
from .particle_modes import particle_modes
from .physics import DENSITIES, H_MODES, STRESS_RULES, Physics


def _version() -> str:
    """The one version, pyproject.toml's: from the installed metadata, else (a source
    tree run in place) read from the pyproject.toml beside the package."""
    import re
    from importlib import metadata
    from pathlib import Path

    try:
        return metadata.version("tensile")
    except metadata.PackageNotFoundError:
        toml = Path(__file__).resolve().parents[1] / "pyproject.toml"
        m = re.search(r'^version\s*=\s*"([^"]+)"', toml.read_text(encoding="utf-8"), re.M) \
            if toml.exists() else None
        return m.group(1) if m else "unknown"


__version__ = _version()

__all__ = ["limits", "symbolic", "XsphSignWarning", "omega2", "polarised_omega2", "modes", "dynamical_matrix", "growth_rate", "summation_mass", "prepare",
           "MODELS", "KERNELS", "LATTICES", "EOSES", "Kernel", "get_kernel", "make_kernel",
           "gaussian", "q", "get_lattice", "direction_vector", "get_eos", "particle_R",
           "pair_R", "linearised_R", "critical_eps", "stress_state", "H_MODES", "DENSITIES",
           "STRESS_RULES", "Physics", "kernel_fourier", "particle_modes", "__version__"]
