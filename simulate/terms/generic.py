"""Terms for any material: density (summation, continuity), body force, XSPH, ∇v.

Thin adapters of the pure (compiled) pair sums in :mod:`simulate.terms.pairsums`, called
through ``ctx.ops``, to the evaluation context.  References: Monaghan (2000) — continuity (3.2), body force in (2.1), XSPH
(4.14), velocity gradient (4.10); Monaghan (1992) — summation density.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Term, check_num, register

__all__ = ["SummationDensity", "ContinuityDensity", "BodyForce", "XSPH", "VelocityGradient"]


@register
@dataclass(frozen=True)
class SummationDensity(Term):
    """ρ_a from the kernel sum (replaces the state's density; nothing integrated).

    Where the smoothing rule solved the summation density together with h at each
    particle's own h (grad-h: ``rho_solved``), that is the density."""

    stage = "density"
    name = "summation_density"

    def __call__(self, ctx):
        s = ctx.state
        rho = ctx.aux.get("rho_solved")
        if rho is None:
            rho = ctx.ops.summation_density(s.m, ctx.W, ctx.kernel.W0(ctx.h), ctx.i, ctx.j)
        ctx.rho = rho
        ctx.derived["rho"] = rho


@register
@dataclass(frozen=True)
class ContinuityDensity(Term):
    """dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab, the continuity equation (3.2), summed over
    the kind pairs ``on`` (None: every pair; e.g. ``(("fluid", "fluid"),)`` so that
    boundary particles do not enter a fluid density)."""

    stage = "density"
    name = "continuity_density"
    rates = ("rho",)
    on_kind = "pairs"

    def __call__(self, ctx):
        # the rate is accumulated in the model's pair pass (one loop for every
        # Σ_b m_b (…)·∇_a W_ab: the pair forces and this; simulate.ops.pair_forces)
        ctx.request_continuity(ctx.kind_pair_matrix(self.on))


@register
@dataclass(frozen=True)
class BodyForce(Term):
    """Constant body force per unit mass g (2.1) on the particles of kinds ``on``; its
    potential is E_g = −Σ_a m_a g·x_a (over those particles)."""

    g: tuple = (0.0,)           # acceleration vector, length dim
    stage = "body"
    name = "body_force"
    rates = ("v",)
    potential = "E_g"
    on_kind = "particles"

    def __call__(self, ctx):
        g = np.asarray(self.g, float)
        if g.shape != (ctx.state.dim,):
            raise ValueError(f"body force g={self.g!r} does not match dim {ctx.state.dim}")
        mask = ctx.particle_mask(self.on)
        a = np.broadcast_to(g, ctx.state.v.shape)
        if mask is not None:
            a = np.where(mask[:, None], a, 0.0)
        ctx.add_rate("v", a)
        m = ctx.state.m if mask is None else np.where(mask, ctx.state.m, 0.0)
        ctx.deferred["E_g"] = lambda: float(-np.sum(m * (ctx.state.x @ g)))

    def attrs(self):
        out = {"body_force.g": np.asarray(self.g, float)}
        if self.on is not None:
            out["body_force.on"] = ",".join(self.on)
        return out


@register
@dataclass(frozen=True)
class XSPH(Term):
    """Move particles with the XSPH velocity (4.14), dx_a/dt = v_a + ε_X Σ_b m_b/ρ̄_ab
    (v_b − v_a) W_ab, summed in the model's pair pass (no loop of its own) over the kind
    pairs ``on`` (None: every pair)."""

    eps_x: float = 0.5          # XSPH coefficient (0.5 in (4.14))
    stage = "pair"
    name = "xsph"
    rates = ("x",)
    on_kind = "pairs"

    def __post_init__(self):
        check_num("eps_x", self.eps_x, low=0)

    def __call__(self, ctx):
        ctx.request_xsph(self.eps_x, ctx.kind_pair_matrix(self.on))


@register
@dataclass(frozen=True)
class VelocityGradient(Term):
    """The SPH velocity gradient (4.10), provided as ``grad_v`` (N, d, d), [a, k, l] =
    (∂v^k/∂x^l)_a, over the kind pairs ``on``: summed in the model's pair pass (no loop
    of its own), so it is there for the ``body`` stage on (the stress rate)."""

    stage = "pair"
    name = "velocity_gradient"
    pass_provides = ("grad_v",)
    on_kind = "pairs"

    def __call__(self, ctx):
        ctx.request_grad_v(ctx.kind_pair_matrix(self.on))


@register
@dataclass(frozen=True)
class Damping(Term):
    """Velocity damping a_a = −v_a/τ: relaxes a configuration to an equilibrium of the
    other forces (the ``glass`` scene); not a term of the paper's equations."""

    tau: float = 1.0            # damping time (time)
    stage = "body"
    name = "damping"
    rates = ("v",)

    def __post_init__(self):
        check_num("tau", self.tau, low=0, strict=True)

    def __call__(self, ctx):
        ctx.add_rate("v", -ctx.state.v / self.tau)


@register
@dataclass(frozen=True)
class HeldForce(Term):
    """A fixed acceleration per particle, the state field ``a_held`` (N, d): set to minus
    the acceleration of a configuration, it makes that configuration an equilibrium
    without changing the linearised forces about it (a frozen background for the
    seeded-mode check of :func:`dispersion.particle_modes`)."""

    stage = "body"
    name = "held_force"
    reads = ("a_held",)
    rates = ("v",)

    def __call__(self, ctx):
        ctx.add_rate("v", ctx.state.a_held)
