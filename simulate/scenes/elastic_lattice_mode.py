"""Scene: the lattice mode of the rings' prestressed solid (``lattice_mode`` with its defaults).

The ``lattice_mode`` scene, one scene for any material, with the defaults of the rings'
solid: P = c₀²(ρ − ρ₀) (4.7), μ = 0.22, the component rule of the artificial stress (4.13),
h/Δp = 1.5, ρ̄ = ρ₀, continuity density (the solid's), the longest wave ``mode="1"``.  Every
option, check, the seeding of the linear system started from rest, the time step and the
predictions are ``lattice_mode``'s (:mod:`simulate.scenes.lattice_mode`); set ``stress``
for a prestress, ``stress_rule="principal"`` for the other rule, ``xsph`` for XSPH (4.14).
"""
from __future__ import annotations

from . import preset
from .lattice_mode import (  # noqa: F401  (the one scene's API)
    SKIN,
    UNIT_SYSTEM,
    NullModeError,
    build,
    lattice_extremes,
    lattice_positions,
    min_cells,
    plan,
    prestress,
    scene_modes,
    scene_physics,
    seed_mode,
    validate,
)
from .lattice_mode import Params as _LatticeParams

__all__ = ["NullModeError", "Params", "SMOKE", "build", "plan", "validate"]

#: The rings' solid (docs/rings.md): the defaults that make ``lattice_mode`` this scene.
Params = preset(_LatticeParams, eos="linear", mu=0.22, stress_rule="component",
                h_over_dp=1.5, rho_ratio=1.0, mode="1")

#: Tiny configurations run by the scene smoke test.
SMOKE = (dict(cells=10, periods=0.1, steps_per_period=60),
         dict(cells=10, mode="1,1", branch="transverse", eps=0.2, stress="0.01,0.005,-0.01",
              stress_rule="principal", xsph=0.5, periods=0.1, steps_per_period=60),
         dict(lattice="hexagonal", cells=8, mode="2,1", eps=0.2, stress="0.01,0.005,-0.01",
              local_R=False, periods=0.1, steps_per_period=60))
