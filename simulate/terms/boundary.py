"""Boundary terms: repulsive boundary forces of wall and rigid-body particles (2D).

The walls of a tank and the surface of a rigid body are lines of boundary particles
k spaced Δb, each with a unit normal n_k pointing into the fluid.  After Monaghan &
Kos (1999, J. Waterw. Port Coast. Ocean Eng. 125, 145) a particle a in front of the
boundary (ψ = (x_a − x_k)·n_k > 0) feels a force per unit mass **normal to the wall**,
with its tangential offset ξ = (x_a − x_k)·t_k (t_k = ẑ × n_k) smoothed **along it**:

    f_ak = n_k Γ(ψ) χ(ξ),   Γ(ψ) = (β/ψ) G(ψ/h),   χ(ξ) = 1 − |ξ|/Δb  (|ξ| < Δb),

    G(q) = 2/3 (q < 2/3),  2q − 3q²/2 (2/3 ≤ q < 1),  (2 − q)²/2 (1 ≤ q < 2),  0 (q ≥ 2),

h = (h_a + h_k)/2, and β (a velocity², Monaghan & Kos: a few hundredths of c₀²) the
scale.  Over a straight line of boundary particles spaced Δb the hats χ sum to one for
every ξ, so the summed force n Γ(ψ) does not depend on where along the wall a particle
is: no corrugation, unlike a central force between particles (the Lennard-Jones force
of Monaghan 1994, J. Comput. Phys. 110, 399), whose wall is a row of bumps a particle
sliding along it keeps hitting.  That is why it is used here: the box's sinking drives a
fast flow along the tank floor and along the box's bottom.

A particle on a rigid body is a boundary particle for the fluid and a moving particle for
a fixed wall (the box landing on the floor).  When the boundary particle belongs to a
kind in ``react`` (a rigid body) it receives the reaction −m_a f_ak (Newton's third law,
so the momentum of fluid + body is conserved); fixed walls take it silently, and their
total load is returned as ``F_wall`` (the force on the walls: for a tank at rest
(0, −Mg), the weight of what it holds; tested).  The rate of work of the forces, Σ m_a f_ak·v_a − Σ_react m_a f_ak·v_k, is
``P_bnd`` (integrated by the solver as ``W_bnd``): the force has no potential at the
ends of a wall and at corners, so the energy budget uses the work.

Near a wall the fluid's kernel sums are one-sided: a particle there is pushed into the
wall by the pressure of the particles above it, and the boundary force carries that load,
so the first particle layer settles at the distance ψ where Γ carries that load (measured
in the still tank of ``simulate.scenes.sinking_box``, Δp = 0.02 m, β = 0.002 c₀²: the
bottom layer at ψ ≈ Δp/4, created at Δp/2).
The pressure of the layers within 2h of a wall is the EOS of their own density (the walls
do not enter the continuity sum), so it follows ρ₀g(H − y) only in the mean; the tests
state how far (``tests/test_sinking_box.py``).

The pair loop follows ``docs/solver_core.md``: a compiled, chunk-parallel pass over the
model's pairs (the kind pairs selected by ``on``), its numpy oracle in
``tests/sph_oracle.py``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np

from ..constraints import rotate
from ..parallel import chunk_bounds, chunks, pair_loop, sum_chunks
from .base import Term, check_num, register
from .pairsums import min_image_dx

__all__ = ["BoundaryForce", "boundary_force", "wall_profile"]


def wall_profile(psi, h, beta):
    """Γ(ψ) = (β/ψ) G(ψ/h) of the boundary force (per unit mass), numpy, for ψ > 0
    (0 elsewhere).

    Examples
    --------
    >>> [round(float(g), 6) for g in wall_profile(np.array([0.5, 1.0, 1.5, 2.5]), 1.0, 1.0)]
    [1.333333, 0.5, 0.083333, 0.0]
    """
    psi = np.asarray(psi, float)
    q = psi / h
    G = np.where(q < 2.0 / 3.0, 2.0 / 3.0,
                 np.where(q < 1.0, 2.0 * q - 1.5 * q * q,
                          np.where(q < 2.0, 0.5 * (2.0 - q) ** 2, 0.0)))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where((psi > 0) & (q < 2.0), beta / psi * G, 0.0)


@functools.cache
def _kernel(per):
    """The boundary pair loop for periodic axes ``per`` (2D)."""
    @pair_loop("boundary", per, module=__name__)
    def run(m, x, v, box, i, j, h, nrm, kind, role, react, beta, spacing, reach, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, 2))
        sums = np.zeros((nchunk, 3))                  # P_bnd, F_wall (x, y)
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            pw = 0.0
            fx = 0.0
            fy = 0.0
            for p in range(lo, hi):
                a, k = i[p], j[p]
                r = role[kind[a], kind[k]]
                if r == 0:
                    continue
                if r == 2:                            # j moves, i is the boundary
                    a, k = k, a
                d0 = min_image_dx(x, box, a, k, 0, per[0])
                d1 = min_image_dx(x, box, a, k, 1, per[1])
                hp = 0.5 * (h[a] + h[k])
                if d0 * d0 + d1 * d1 >= (reach * hp) ** 2:
                    continue                          # beyond the kernel support
                n0 = nrm[k, 0]
                n1 = nrm[k, 1]
                psi = d0 * n0 + d1 * n1
                if psi <= 0.0:
                    continue                          # behind the boundary
                q = psi / hp
                if q >= 2.0:
                    continue
                xi = abs(d1 * n0 - d0 * n1)
                if xi >= spacing:
                    continue
                if q < 2.0 / 3.0:
                    G = 2.0 / 3.0
                elif q < 1.0:
                    G = 2.0 * q - 1.5 * q * q
                else:
                    G = 0.5 * (2.0 - q) * (2.0 - q)
                s = beta / psi * G * (1.0 - xi / spacing)
                f0 = s * n0
                f1 = s * n1
                buf[c, a, 0] += f0
                buf[c, a, 1] += f1
                ma = m[a]
                pw += ma * (f0 * v[a, 0] + f1 * v[a, 1])
                if react[kind[k]]:
                    w = ma / m[k]
                    buf[c, k, 0] -= w * f0
                    buf[c, k, 1] -= w * f1
                    pw -= ma * (f0 * v[k, 0] + f1 * v[k, 1])
                else:
                    fx -= ma * f0
                    fy -= ma * f1
            sums[c, 0] = pw
            sums[c, 1] = fx
            sums[c, 2] = fy
        tot = np.zeros(3)
        for q in range(3):
            for c in range(nchunk):
                tot[q] += sums[c, q]
        return sum_chunks(buf, nchunk), tot

    return run


def boundary_force(m, x, v, box, i, j, h, normal, kind, role, react, *, beta, spacing, reach):
    """The boundary forces of the pairs (i, j) (see the module docstring), compiled.

    Parameters
    ----------
    m, x, v, box, i, j, h
        Masses, positions (N, 2), velocities, periodic box (0: open axis), pairs, h (N,).
    normal : (N, 2) array
        Unit normals of the boundary particles (into the fluid; ignored for others).
    kind : (N,) int array
    role : (K, K) int array
        role[k_i, k_j] = 1: i moves, j is the boundary; 2: j moves, i is the boundary;
        0: no force.
    react : (K,) bool array
        Boundary kinds that receive the reaction −m_a f_ak (rigid bodies).
    beta, spacing, reach : float
        Force scale β (velocity²), boundary spacing Δb, and the support radius in units
        of h (pairs beyond reach·h are skipped: the model's pair list is complete only
        inside the kernel support).

    Returns
    -------
    acc : (N, 2) array
        Accelerations (forces per unit mass) of moving particles and reactions.
    P_bnd : float
        Rate of work of the forces.
    F_wall : (2,) array
        Force on the boundary particles that take no reaction (fixed walls).

    Examples
    --------
    One fluid particle (kind 0) at height 0.5 h above a floor particle (kind 1, normal
    up): Γ = β/ψ · 2/3 = 4/3 upwards for β = h = 1, and the floor carries −4/3 m.

    >>> x = np.array([[0.0, 0.5], [0.0, 0.0]])
    >>> acc, P, F = boundary_force(np.ones(2), x, np.zeros((2, 2)), np.zeros(2),
    ...     np.array([0]), np.array([1]), np.ones(2), np.array([[0, 0], [0.0, 1.0]]),
    ...     np.array([0, 1]), np.array([[0, 1], [0, 0]]), np.zeros(2, bool),
    ...     beta=1.0, spacing=0.5, reach=2.0)
    >>> acc.round(6).tolist(), F.round(6).tolist()
    ([[0.0, 1.333333], [0.0, 0.0]], [0.0, -1.333333])
    """
    per = tuple(b > 0 for b in np.asarray(box).tolist())
    acc, tot = _kernel(per)(m, np.ascontiguousarray(x, dtype=float),
                        np.ascontiguousarray(v, dtype=float), np.asarray(box, float), i, j,
                        np.ascontiguousarray(h, dtype=float),
                        np.ascontiguousarray(normal, dtype=float),
                        np.ascontiguousarray(kind, dtype=np.intp),
                        np.ascontiguousarray(role, dtype=np.int64),
                        np.ascontiguousarray(react, dtype=np.bool_), float(beta),
                        float(spacing), float(reach), chunks(i.size))
    return acc, float(tot[0]), tot[1:].copy()


def current_normals(state):
    """The boundary normals now: the state's ``normal``, rotated by θ_B for particles of
    rigid body B (their ``normal`` is in the body frame)."""
    nrm = state.normal
    if "rigid_body" not in state.fields or state.n_bodies == 0:
        return nrm
    b = np.asarray(state.rigid_body)
    sel = b >= 0
    if not np.any(sel) or not np.any(state.body_theta):
        return nrm
    out = np.array(nrm, dtype=float, copy=True)
    out[sel] = rotate(state.body_theta[b[sel]], nrm[sel])
    return out


@register
@dataclass(frozen=True)
class BoundaryForce(Term):
    """Repulsive boundary force of Monaghan & Kos (1999), normal to the wall with the
    smoothing along it (module docstring): f_ak = n_k Γ(ψ) χ(ξ) on particle a from
    boundary particle k, for the ordered kind pairs ``on`` = ((moving, boundary), …),
    e.g. ``(("fluid", "wall"), ("fluid", "box"), ("box", "wall"))``; boundary kinds in
    ``react`` take the reaction −m_a f_ak.  Reads the state's ``normal`` (N, 2): unit
    normals into the fluid, in the body frame for rigid-body particles.  Its rate of
    work is ``P_bnd`` (integrated as ``W_bnd``); ``F_wall`` is the force on the boundary
    particles that take no reaction.  A rigid-body term after it in the ``body`` stage
    sums the reactions (:class:`~simulate.terms.rigid.RigidBodyMotion`).
    """

    beta: float = 1.0            # force scale β (velocity², e.g. 0.02 c0^2)
    spacing: float = 1.0         # boundary particle spacing Δb (length)
    react: tuple = ()            # boundary kinds that take the reaction (rigid bodies)
    stage = "body"
    name = "boundary_force"
    rates = ("v",)
    reads = ("normal",)
    provides = ("F_wall",)
    work = ("W_bnd", "P_bnd")
    on_kind = "pairs"

    def __post_init__(self):
        check_num("beta", self.beta, low=0)
        check_num("spacing", self.spacing, low=0, strict=True)
        if not self.on:
            raise ValueError("BoundaryForce needs on=((moving kind, boundary kind), ...), "
                             f"got on={self.on!r}")
        if isinstance(self.react, str):
            raise ValueError(f"react must be a tuple of kind names, got {self.react!r}")

    def _tables(self, ctx):
        def build():
            K = len(ctx.kinds)
            role = np.zeros((K, K), np.int64)
            for moving, bnd in self.on:
                a, b = ctx.kind_code(moving), ctx.kind_code(bnd)
                if role[a, b] or role[b, a]:
                    raise ValueError(f"BoundaryForce: the kind pair ({moving!r}, {bnd!r}) is "
                                     "given twice (or both ways)")
                role[a, b], role[b, a] = 1, 2
            react = np.zeros(K, np.bool_)
            for k in self.react:
                react[ctx.kind_code(k)] = True
            return role, react
        return ctx.cached(("boundary_tables", self.on, tuple(self.react)), build)

    def __call__(self, ctx):
        s = ctx.state
        if s.dim != 2:
            raise ValueError(f"BoundaryForce is implemented in 2D, the state is {s.dim}D")
        role, react = self._tables(ctx)
        kind = np.zeros(s.n, np.intp) if ctx.kind is None else ctx.kind
        acc, P, F = ctx.ops.boundary_force(
            s.m, s.x, s.v, ctx.box, ctx.i, ctx.j, ctx.h, current_normals(s), kind, role,
            react, beta=self.beta, spacing=self.spacing, reach=ctx.kernel.radius)
        ctx.add_rate("v", acc)
        ctx.aux["P_bnd"] = float(P)
        ctx.aux["F_wall"] = F

    def attrs(self):
        return {"boundary_force.beta": float(self.beta),
                "boundary_force.spacing": float(self.spacing),
                "boundary_force.on": ",".join("-".join(p) for p in self.on),
                "boundary_force.react": ",".join(self.react)}
