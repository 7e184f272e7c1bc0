"""Post-step constraints: fixed (wall) particles and rigid-body kinematics.

The appendix integrators (:mod:`simulate.integrators`) apply every constraint of the
model to each new state they make — after the predictor and after the corrector — so
the rates are always evaluated on constrained states.  A constraint is a frozen
dataclass with ``apply(state, model) -> {field: new array}``, declaring the state
fields it ``reads`` and ``sets``, and the position/velocity pairs it adds to the
integrators' second-order update (``positions``, e.g. ``(("body_x", "body_v"),)``: the
leapfrog advances body_x like x, r̂ = r + Δt ṙ + ½Δt² F, uncorrected).

* :class:`FixedParticles` — particles of one kind held at reference positions with
  zero velocity (fixed walls);
* :class:`RigidBodies` — particles that belong to a rigid body (per-particle ``rigid_body``
  index, −1 for none, and body-frame offsets ``r_body``) placed from the per-body state
  (``body_x``, ``body_v``, ``body_theta``, ``body_omega``; 2D):
  x_a = X_B + R(θ_B) r_a, v_a = V_B + ω_B ẑ × R(θ_B) r_a.  What drives the body (its
  rates: summed fluid force and torque, gravity, a slide-only constraint) is a term of
  the rigid-body family (:class:`simulate.terms.rigid.RigidBodyMotion`, with the compiled
  :func:`simulate.terms.rigid.body_sums`); :func:`body_mass_properties` gives M, X and I;
* :class:`LeaveDomain` — particles that leave a box (a tank) become kind ``lost``: held
  where they were caught with v = 0, their exit time recorded, so that they are counted
  and named, never silently dropped, and cannot stretch the neighbour search's cell grid.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Constraint", "FixedParticles", "RigidBodies", "LeaveDomain",
           "body_mass_properties", "rotate"]


@dataclass(frozen=True)
class Constraint:
    """Base class of the post-step constraints."""

    name = "constraint"
    reads = ()
    sets = ()
    positions = ()               # ((position field, velocity field), ...)

    def apply(self, state, model) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    def check(self, model) -> None:
        """Called when the Model is built (e.g. unknown kind names, dimension)."""

    def attrs(self) -> dict:
        return {f"constraint.{self.name}": 1}


@dataclass(frozen=True)
class FixedParticles(Constraint):
    """Hold the particles of kind ``kind`` at the state field ``ref`` with v = 0.

    Examples
    --------
    >>> from simulate.state import State
    >>> class M:
    ...     kinds = ("fluid", "wall")
    >>> s = State({"x": np.array([[0.5], [2.0]]), "v": np.ones((2, 1)), "rho": np.ones(2),
    ...            "m": np.ones(2), "h": np.ones(2), "kind": np.array([0, 1]),
    ...            "x_ref": np.array([[0.0], [1.0]])})
    >>> out = FixedParticles("wall").apply(s, M())
    >>> out["x"].ravel().tolist(), out["v"].ravel().tolist()
    ([0.5, 1.0], [1.0, 0.0])
    """

    kind: str = "wall"
    ref: str = "x_ref"           # state field of the reference positions (N, d)
    name = "fixed_particles"
    sets = ("x", "v")

    @property
    def reads(self):
        return ("kind", self.ref)

    def check(self, model):
        if self.kind not in model.kinds:
            raise ValueError(f"FixedParticles kind {self.kind!r} is not one of the model's "
                             f"kinds {model.kinds}")

    def apply(self, state, model):
        sel = np.asarray(state.kind) == model.kinds.index(self.kind)
        x = np.where(sel[:, None], state.fields[self.ref], state.x)
        v = np.where(sel[:, None], 0.0, state.v)
        return {"x": x, "v": v}

    def attrs(self):
        return {"constraint.fixed_particles": self.kind}


def rotate(theta, r):
    """R(θ) r for 2D offsets r (N, 2) and angles θ (N,).

    Examples
    --------
    >>> rotate(np.array([np.pi / 2]), np.array([[1.0, 0.0]])).round(12).tolist()
    [[0.0, 1.0]]
    """
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * r[:, 0] - s * r[:, 1], s * r[:, 0] + c * r[:, 1]], axis=1)


@dataclass(frozen=True)
class RigidBodies(Constraint):
    """Place the particles of each rigid body from the per-body state (2D: translation
    and rotation; 1D and 3D are not implemented)."""

    name = "rigid_bodies"
    sets = ("x", "v")
    reads = ("rigid_body", "r_body", "body_x", "body_v", "body_theta", "body_omega")
    positions = (("body_x", "body_v"), ("body_theta", "body_omega"))

    def check(self, model):
        if model.dim != 2:
            raise ValueError(f"RigidBodies is implemented in 2D only, the model is "
                             f"{model.dim}D")

    def apply(self, state, model):
        b = np.asarray(state.rigid_body)
        sel = b >= 0
        bs = b[sel]
        X, V = state.body_x[bs], state.body_v[bs]
        r = state.r_body[sel]
        x, v = state.x.copy(), state.v.copy()
        Rr = rotate(state.body_theta[bs], r)
        om = state.body_omega[bs]
        x[sel] = X + Rr
        v[sel] = V + om[:, None] * np.stack([-Rr[:, 1], Rr[:, 0]], axis=1)
        return {"x": x, "v": v}


def body_mass_properties(body, m, x, n_bodies):
    """Mass M_B, centre of mass X_B (B, d) and, in 2D, moment of inertia I_B about X_B
    of the particles of each body (``body`` index per particle, −1 for none).

    Examples
    --------
    >>> M, X, I = body_mass_properties(np.array([0, 0, -1]), np.ones(3),
    ...                                np.array([[-1.0, 0.0], [1.0, 0.0], [5.0, 5.0]]), 1)
    >>> M.tolist(), X.tolist(), I.tolist()
    ([2.0], [[0.0, 0.0]], [2.0])
    """
    body = np.asarray(body)
    sel = body >= 0
    bs = body[sel]
    M = np.bincount(bs, weights=m[sel], minlength=n_bodies)
    d = x.shape[1]
    X = np.stack([np.bincount(bs, weights=m[sel] * x[sel, k], minlength=n_bodies)
                  for k in range(d)], axis=1) / M[:, None]
    r = x[sel] - X[bs]
    I_ = np.bincount(bs, weights=m[sel] * np.einsum("ij,ij->i", r, r), minlength=n_bodies)
    return M, X, I_


@dataclass(frozen=True)
class LeaveDomain(Constraint):
    """Particles of the kinds ``kinds`` outside ``lo <= x <= hi`` become kind ``lost``.

    A lost particle is held where it was caught (v = 0; no term acts on the kind
    ``lost``, so its rates are zero) and the time is written to its ``t_lost`` entry
    (−1 while it is in the domain: the solver's health check wants finite fields): the run goes on, the particle is counted and named
    in the output, and the neighbour search's cell grid (which spans the particles'
    bounding box) cannot grow with a particle flying away.

    Examples
    --------
    >>> from simulate.state import State
    >>> class M:
    ...     kinds = ("fluid", "wall", "lost")
    >>> s = State({"x": np.array([[0.5, 0.5], [1.5, 0.5]]), "v": np.ones((2, 2)),
    ...            "rho": np.ones(2), "m": np.ones(2), "h": np.ones(2),
    ...            "kind": np.array([0, 0]), "t_lost": np.full(2, -1.0)}, t=0.25)
    >>> out = LeaveDomain(lo=(0.0, 0.0), hi=(1.0, 1.0)).apply(s, M())
    >>> out["kind"].tolist(), out["t_lost"].tolist(), out["v"].tolist()
    ([0, 2], [-1.0, 0.25], [[1.0, 1.0], [0.0, 0.0]])
    """

    lo: tuple = (0.0,)
    hi: tuple = (1.0,)
    kinds: tuple = ("fluid",)
    lost: str = "lost"
    name = "leave_domain"
    sets = ("v", "kind", "t_lost")
    reads = ("kind", "t_lost")

    def check(self, model):
        for k in tuple(self.kinds) + (self.lost,):
            if k not in model.kinds:
                raise ValueError(f"LeaveDomain kind {k!r} is not one of the model's kinds "
                                 f"{model.kinds}")
        if len(self.lo) != model.dim or len(self.hi) != model.dim or not all(
                a < b for a, b in zip(self.lo, self.hi)):
            raise ValueError(f"LeaveDomain needs lo < hi with {model.dim} entries each, got "
                             f"lo={self.lo!r}, hi={self.hi!r}")

    def apply(self, state, model):
        kind = np.asarray(state.kind)
        lost = model.kinds.index(self.lost)
        x = state.x
        out = np.any((x < np.asarray(self.lo)) | (x > np.asarray(self.hi)), axis=1)
        out &= np.isin(kind, [model.kinds.index(k) for k in self.kinds])
        held = kind == lost
        if not np.any(out) and not np.any(held):
            return {}
        v = state.v.copy()
        v[out | held] = 0.0
        if not np.any(out):
            return {"v": v}
        kind = kind.copy()
        kind[out] = lost
        t_lost = np.array(state.t_lost, dtype=float, copy=True)
        t_lost[out] = state.t
        return {"v": v, "kind": kind, "t_lost": t_lost}

    def attrs(self):
        return {"constraint.leave_domain.lo": np.asarray(self.lo, float),
                "constraint.leave_domain.hi": np.asarray(self.hi, float)}
