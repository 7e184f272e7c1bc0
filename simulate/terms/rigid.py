"""Rigid-body terms: the motion of rigid bodies from the summed force and torque on their
particles (2D).

A rigid body B is a set of particles (per-particle ``rigid_body`` index, −1 for none)
whose positions and velocities the :class:`~simulate.constraints.RigidBodies`
constraint sets from the per-body state (X_B, V_B, θ_B, ω_B).  Whatever acts on its
particles — gravity (:class:`~simulate.terms.generic.BodyForce`), the reactions of the
boundary forces the fluid feels (:class:`~simulate.terms.boundary.BoundaryForce`), pair
forces — arrives as their accelerations a_k; the body's equations of motion are

    M_B dV_B/dt = F_B = Σ_{k∈B} m_k a_k,    I_B dω_B/dt = τ_B = Σ_{k∈B} (x_k − X_B) × m_k a_k,

with M_B = ``body_m`` and I_B = ``body_I`` from the state.  For the kinetic energy,
momentum and gravity of the solver's diagnostics to be the body's, the body's mass is
carried by its particles (Σ m_k = M_B, Σ m_k |x_k − X_B|² = I_B:
:func:`~simulate.constraints.body_mass_properties`).  ``slide="vertical"`` holds the
body on a vertical guide: the horizontal force and the torque are taken by the guide
(dV_x/dt = dω/dt = 0), as for the box of a wave-generator experiment.

The sums are one compiled pass over the particles (``body_sums``; numpy oracle in
``tests/sph_oracle.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parallel import jit
from .base import Term, register

__all__ = ["RigidBodyMotion", "body_sums", "SLIDES"]

#: The motions a rigid body may have.
SLIDES = ("free", "vertical")


@jit
def _body_sums(body, m, a, x, body_x, n_bodies):
    F = np.zeros((n_bodies, 2))
    tau = np.zeros(n_bodies)
    for k in range(body.size):
        b = body[k]
        if b < 0:
            continue
        f0 = m[k] * a[k, 0]
        f1 = m[k] * a[k, 1]
        F[b, 0] += f0
        F[b, 1] += f1
        tau[b] += (x[k, 0] - body_x[b, 0]) * f1 - (x[k, 1] - body_x[b, 1]) * f0
    return F, tau


def body_sums(body, m, a, x, body_x, n_bodies):
    """Force F_B = Σ_{k∈B} m_k a_k (B, 2) and torque τ_B = Σ_{k∈B} (x_k − X_B) × m_k a_k
    (B,) on each rigid body from its particles' accelerations ``a`` (2D, compiled).

    Examples
    --------
    >>> F, tau = body_sums(np.array([0, 0, -1]), np.ones(3),
    ...                    np.array([[0.0, 1.0], [0.0, -1.0], [5.0, 5.0]]),
    ...                    np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]]), np.zeros((1, 2)), 1)
    >>> F.tolist(), tau.tolist()
    ([[0.0, 0.0]], [2.0])
    """
    return _body_sums(np.ascontiguousarray(body, dtype=np.int64), np.ascontiguousarray(m, float),
                      np.ascontiguousarray(a, float), np.ascontiguousarray(x, float),
                      np.ascontiguousarray(body_x, float), int(n_bodies))


@register
@dataclass(frozen=True)
class RigidBodyMotion(Term):
    """Rates of ``body_v`` and ``body_omega`` from the summed force and torque on each
    body's particles (module docstring); ``slide="vertical"``: horizontal force and
    torque taken by a guide.  Put it last in the ``body`` stage (after gravity and the
    boundary forces, whose accelerations it sums).  Provides ``body_force`` (B, 2) and
    ``body_torque`` (B,) — the totals before the guide."""

    slide: str = "free"          # "free" (translation + rotation) or "vertical"
    stage = "body"
    name = "rigid_body_motion"
    needs = ("accel",)
    provides = ("body_force", "body_torque")
    reads = ("rigid_body", "body_x", "body_m", "body_I")
    rates = ("body_v", "body_omega")

    def __post_init__(self):
        if self.slide not in SLIDES:
            raise ValueError(f"slide must be one of {SLIDES}, got {self.slide!r}")

    def __call__(self, ctx):
        s = ctx.state
        if s.dim != 2:
            raise ValueError(f"RigidBodyMotion is implemented in 2D, the state is {s.dim}D")
        F, tau = ctx.ops.body_sums(s.rigid_body, s.m, ctx.rates["v"], s.x, s.body_x,
                                   s.n_bodies)
        dv = F / s.body_m[:, None]
        dom = tau / s.body_I
        if self.slide == "vertical":
            dv[:, 0] = 0.0
            dom = np.zeros_like(dom)
        ctx.rates["body_v"] = dv
        ctx.rates["body_omega"] = dom
        ctx.aux["body_force"] = F
        ctx.aux["body_torque"] = tau
