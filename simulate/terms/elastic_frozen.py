"""Momentum with stress (4.11) and the artificial stress held at a reference state: R frozen.

The elastic counterpart of the fluid's ``Momentum(R_from="frozen")``: the pair
coefficient is σ_a/ρ_a² + σ_b/ρ_b² + (R_a + R_b) f_ab^n as in
:class:`~simulate.terms.elastic.ElasticMomentum`, but R_a (4.12)–(4.13) is evaluated
from the state fields ``P_R``, ``rho_R``, ``S_R`` (the reference pressure, density and
deviatoric stress of each particle, e.g. the prestressed lattice) instead of the local
σ_a, ρ_a.  With the reference at the uniform prestress this is exactly what the
dispersion engine linearises with ``local_R=False`` (R̄ constant, only f^n and ∇W
move).  A separate module so that the elastic terms of the ``rings`` lane stay as they
are; the rule is the same compiled one (:func:`simulate.terms.elastic.particle_stress`).
"""
from __future__ import annotations

from dataclasses import dataclass

from .base import register
from .elastic import ElasticMomentum

__all__ = ["FrozenElasticMomentum"]


@register
@dataclass(frozen=True)
class FrozenElasticMomentum(ElasticMomentum):
    """(4.11) with σ_a/ρ_a² from the local state and R_a of the rule ``stress_rule``
    (4.13) from the state fields ``P_R``, ``rho_R``, ``S_R`` (R frozen at a reference
    state; module docstring).  The work rate of the artificial-stress forces is ``P_as``
    (integrated as ``W_as``), as for local R.

    Examples
    --------
    >>> FrozenElasticMomentum(eps=0.2).reads
    ('S', 'P_R', 'rho_R', 'S_R')
    """

    name = "elastic_momentum_frozen_R"
    reads = ("S", "P_R", "rho_R", "S_R")

    def stresses(self, ctx):
        """σ_a/ρ_a² from the local state, R_a from the reference fields."""
        s = ctx.state
        A, _ = ctx.ops.particle_stress(ctx.aux["P"], ctx.rho, s.S, 0.0, self.stress_rule)
        _, B = ctx.ops.particle_stress(s.P_R, s.rho_R, s.S_R, self.eps, self.stress_rule)
        return A, B
