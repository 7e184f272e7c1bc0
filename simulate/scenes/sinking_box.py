"""Scene: a weighted box sinking into a wave tank (Monaghan 2000 sec. 5, Fig. 14).

SI units (m, s, kg; 2D, so masses are per metre of span).  A tank ``0 < x < L`` with a
floor at y = 0 and walls at x = 0 and x = L of height ``wall_height``, lined with
boundary particles (spacing ``wall_spacing`` × Δp) carrying the repulsive boundary force
of Monaghan & Kos (1999) (:mod:`simulate.terms.boundary`); still water of depth ``depth``
at hydrostatic density (Tait EOS (2.2) inverted for ρ₀g(H − y)); a rigid box of width
``box_width``, height ``box_height`` and mass ``box_mass`` whose surface particles are
boundary particles for the fluid, flush with the left wall (a Scott Russell wave
generator, as in Monaghan & Kos 2000, Phys. Fluids 12, 622), its bottom starting at
``box_y0`` above the floor, by default sliding vertically on a guide
(``slide="vertical"``; ``"free"``: translation and rotation).  Gravity (``BodyForce``)
acts on the fluid and the box; the box is driven by gravity and by the reactions of the
boundary forces the fluid (and the floor) feel (Newton's third law).

Fluid terms: continuity density (3.2), Tait EOS γ = 7, momentum (2.1) with the artificial
pressure (2.7)–(2.9) (``eps``, ``n``), Monaghan viscosity, XSPH (4.14) optional — all
over fluid–fluid pairs only; the walls and the box act through the boundary force.

**Geometry (the paper gives only: box starts at a height of 0.2 m, is at 0.1 m at
t = 0.28 s).**  "Height" is read as the height of the box's bottom above the tank floor,
and the water depth is taken equal to it (H = 0.2 m: the box is released touching the
still surface, as the weight of a Scott Russell generator).  "Touching" for a repulsive
boundary force of range 2h means: the top particle layer (at H − Δp/2) at the edge of
the box's force range, so the default start is ``box_y0`` = H − Δp/2 + 2h (0.2211 m at
Δp = 0.01; closer starts kick the box up, the force at ψ = Δp/2 being ~10 times its
weight).  The box is 0.2 m wide (= H, so the water driven from under it forms one wave
at its outer edge), 0.25 m tall, the tank 1.0 m long (5 H: room for the solitary wave,
√(gH) ≈ 1.4 m/s, to separate from the box before the far wall).  The mass was chosen
with :func:`descent_estimate`, a one-degree-of-freedom model of the sinking (buoyancy
ρgbs; the squeeze flow from under a box against the wall, its added mass ρb³/(3(H − s))
and the Bernoulli loss ½ρbu² of the jet u = Vb/(H − s) at the outer edge): it gives
s(0.28 s) = 0.1 m for M = 15.2 kg/m and 0.117 m for the default ``box_mass`` = 20 kg/m
(mean density 400 kg/m³, floating depth M/(ρb) = 0.1 m), chosen a little heavier
because the estimate ignores the free-surface rise beside the box; the run at
Δp = 0.02 m dropped 0.094 m by 0.28 s (``docs/sinking_box.md``).  The estimate's largest
flow speed (the squeeze jet, 0.9 m/s) and the plunging tip (≈ √(2g · 0.1 m) = 1.4 m/s)
set c₀ = 20 m/s ≈ 10 × 2 m/s.

Defaults Δp = 0.01 m (20 layers of water, 2000 fluid particles), h = 1.3 Δp, cubic
spline, viscosity α = 0.05, β = 0, boundary force β_w = 0.002 c₀² = 0.8 m²/s² (Monaghan
& Kos's 0.02 c₀² holds too: the initial layers, at Δp/2 from the walls, where
β_w/ψ · 2/3 is ~50 g, are blown off the walls — a measured start-up with 4 m/s jets;
0.002 c₀² still holds the water column and the loaded box, whose bottom never comes
near the floor by ``t_end``; a box landing on the floor at 2 m/s needs the larger
scale, the tests use it), boundary spacing Δp/2, leapfrog with the CFL step (0.25),
t_end = 0.4 s, snapshots every 0.02 s and at 0.28 s.  Fluid particles that leave
``[-2Δp, L + 2Δp] × [-2Δp, wall_height]`` become kind ``lost`` (held still, counted per
snapshot as ``n_lost``, named in the attrs ``lost_particles``).  With the box flush
with the wall, use ``slide="vertical"`` (the default): free, its top row above the wall
would be pushed on one side only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..constraints import FixedParticles, LeaveDomain, RigidBodies, body_mass_properties
from ..model import Model
from ..state import State
from ..terms import (
    XSPH,
    BodyForce,
    ContinuityDensity,
    EquationOfState,
    Momentum,
    Viscosity,
)
from ..terms.boundary import BoundaryForce
from ..terms.rigid import SLIDES, RigidBodyMotion
from . import (
    Built,
    check_choice,
    check_nonneg,
    check_positive,
    check_run_size,
    check_shared,
    checked_once,
    param,
    shared,
)

__all__ = ["Params", "SMOKE", "build", "validate", "descent_estimate", "hydrostatic_rho", "box_start",
           "tank_walls", "box_surface", "KINDS", "UNIT_SYSTEM"]

#: Units of the Dataset (see simulate.api).
UNIT_SYSTEM = "scene"

#: Particle kinds of the scene.
KINDS = ("fluid", "wall", "box", "lost")

#: Times always among the snapshots (Fig. 14).
T_FIG = 0.28


@dataclass(frozen=True)
class Params:
    """Parameters of the sinking box (SI units; defaults chosen as the docstring says)."""

    eps: float = shared("eps", 0.2)
    n: float = shared("n", 4.0)
    dp: float = param(0.01, "fluid particle spacing dp (m)")
    tank_length: float = param(1.0, "tank length L (m)")
    depth: float = param(0.2, "still-water depth H (m)")
    wall_height: float = param(0.5, "height of the tank walls (m)")
    box_width: float = param(0.2, "box width (m)")
    box_height: float = param(0.25, "box height (m)")
    box_mass: float = param(20.0, "box mass per metre of span (kg/m)")
    box_y0: float = param(None, "initial height of the box bottom above the floor (m); "
                          "default: contact, depth - dp/2 + 2h", type=float)
    box_x0: float = param(0.0, "x of the box's left face (m; 0: flush with the left wall)")
    water: bool = param(True, "fill the tank with water (False: the empty tank, a test)")
    box: bool = param(True, "put the box in (False: the tank at rest, a test)")
    slide: str = param("vertical", f"box motion: one of {SLIDES}")
    g: float = param(9.81, "gravitational acceleration (m/s^2)")
    rho0: float = shared("rho0", 1000.0, "reference density of water rho0 (kg/m^3)")
    c0: float = shared("c0", 20.0, "sound speed c0 (m/s), ~10x the largest flow speed")
    gamma: float = shared("gamma", 7.0)
    h_over_dp: float = shared("h_over_dp", 1.3)
    alpha: float = shared("alpha", 0.05)
    beta: float = shared("beta", 0.0)
    positive_term: bool = shared("positive_term", True)
    xsph: float = shared("xsph", 0.0)
    wall_spacing: float = param(0.5, "boundary particle spacing (units of dp)")
    wall_beta: float = param(0.002, "boundary force scale beta_w (units of c0^2)")
    kernel: str = shared("kernel", "cubic_spline")
    integrator: str = shared("integrator", "leapfrog")
    dt: float = shared("dt", 0.0, "fixed time step (s); 0 = the CFL step")
    cfl: float = shared("cfl", 0.25)
    t_end: float = shared("t_end", 0.4, "end time (s)")
    snapshot_dt: float = param(0.02, "interval between snapshots (s); 0.28 s added")
    skin: float = shared("skin", 0.1)


#: Tiny configurations run by the scene smoke test (tests/test_simulate_core.py).
SMOKE = (dict(dp=0.04, t_end=0.004, snapshot_dt=0.002),
         dict(dp=0.04, t_end=0.004, snapshot_dt=0.002, slide="free", xsph=0.5, eps=0.0))


@checked_once
def validate(p: Params):
    check_shared(p)
    check_positive(p, "dp", "tank_length", "depth", "wall_height", "box_width",
                   "box_height", "box_mass", "g", "wall_spacing", "snapshot_dt")
    check_nonneg(p, "box_x0", "wall_beta")
    if p.box_y0 is not None:
        check_nonneg(p, "box_y0")
    check_choice(p, "slide", SLIDES)
    for name in ("water", "box"):
        if not isinstance(getattr(p, name), (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {getattr(p, name)!r}")
    if not (p.water or p.box):
        raise ValueError("water=False and box=False leave nothing to simulate")
    if p.depth >= p.wall_height:
        raise ValueError(f"depth={p.depth!r} must be below wall_height={p.wall_height!r}")
    if p.box_x0 + p.box_width > p.tank_length:
        raise ValueError(f"the box (box_x0={p.box_x0!r}, box_width={p.box_width!r}) does not "
                         f"fit in the tank (tank_length={p.tank_length!r})")
    if p.water and p.box_y0 is not None and p.box_y0 < p.depth:
        raise ValueError(f"box_y0={p.box_y0!r} is below the water surface depth={p.depth!r}: "
                         "the box would start inside the water")
    if p.tank_length < 4 * p.dp or p.depth < 2 * p.dp:
        raise ValueError(f"dp={p.dp!r} is too coarse for the tank (>= 4 particles along, "
                         ">= 2 deep)")
    # memory before any particle is placed: the water on a dp grid, three layers of wall
    # particles along the floor and both walls, the box's outline
    n = (p.tank_length * p.depth / p.dp**2 * p.water
         + 3 * (p.tank_length + 2 * p.wall_height) / (p.wall_spacing * p.dp)
         + 2 * (p.box_width + p.box_height) / (p.wall_spacing * p.dp) * p.box)
    check_run_size(p, n, 2, int(p.t_end / p.snapshot_dt) + 3)


def hydrostatic_rho(y, depth, *, rho0, c0, gamma, g):
    """Density of still water at height y: the Tait EOS (2.2) solved for P = ρ₀g(H − y),
    ρ = ρ₀ (1 + γ ρ₀ g (H − y)/(ρ₀c₀²))^{1/γ}.

    Examples
    --------
    >>> float(hydrostatic_rho(0.2, 0.2, rho0=1000.0, c0=20.0, gamma=7.0, g=9.81))
    1000.0
    """
    P = rho0 * g * (depth - np.asarray(y, float))
    return rho0 * (1.0 + gamma * P / (rho0 * c0**2)) ** (1.0 / gamma)


def _line(a, b, ds):
    """Points from a to b (inclusive) spaced at most ds."""
    n = max(int(np.ceil(np.hypot(*(np.subtract(b, a))) / ds - 1e-9)), 1)
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))


def tank_walls(length, height, ds):
    """Boundary particles of the floor (0..L at y = 0) and the side walls (x = 0, L up to
    ``height``) spaced ``ds``, with unit normals into the tank (the corners diagonal).

    Examples
    --------
    >>> x, n = tank_walls(1.0, 0.5, 0.25)
    >>> x.shape, n[0].round(3).tolist(), n[2].tolist()
    ((9, 2), [0.707, 0.707], [0.0, 1.0])
    """
    floor = _line((0.0, 0.0), (length, 0.0), ds)
    left = _line((0.0, 0.0), (0.0, height), ds)[1:]
    right = _line((length, 0.0), (length, height), ds)[1:]
    x = np.concatenate([floor, left, right])
    n = np.concatenate([np.tile([0.0, 1.0], (len(floor), 1)), np.tile([1.0, 0.0], (len(left), 1)),
                        np.tile([-1.0, 0.0], (len(right), 1))])
    s = 1.0 / np.sqrt(2.0)
    n[0], n[len(floor) - 1] = (s, s), (-s, s)
    return x, n


def box_surface(width, height, ds):
    """Surface particles of a width × height box centred at the origin, spaced at most
    ``ds``, with outward unit normals (the corners diagonal).

    Examples
    --------
    >>> x, n = box_surface(1.0, 0.5, 0.5)
    >>> x.shape, x.mean(axis=0).tolist(), n[0].round(3).tolist()
    ((6, 2), [0.0, 0.0], [-0.707, -0.707])
    """
    w, h = 0.5 * width, 0.5 * height
    corners = [(-w, -h), (w, -h), (w, h), (-w, h)]
    pts, nrm = [], []
    outward = [(0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)]
    for k in range(4):
        seg = _line(corners[k], corners[(k + 1) % 4], ds)[:-1]
        pts.append(seg)
        nn = np.tile(outward[k], (len(seg), 1))
        prev = np.asarray(outward[k - 1])
        nn[0] = (np.asarray(outward[k]) + prev) / np.sqrt(2.0)
        nrm.append(nn)
    return np.concatenate(pts), np.concatenate(nrm)


def descent_estimate(*, box_mass, box_width, depth, rho0=1000.0, g=9.81, t=(0.28,),
                     gap=0.1):
    """Submersion s(t) (m) and the largest flow speed of a one-degree-of-freedom model of
    a box sliding down a wall into water of depth H, released touching the surface.

    (M + ρb³/(3(H − s))) s'' = M g − ρ g b s − ½ρ b u² − ½ ρ b³ s'²/(3 (H − s)²),
    u = s' b/(H − s): buoyancy, the squeeze flow from under the box (horizontal velocity
    growing linearly from the wall to the outer edge, its kinetic energy giving the
    added mass and its rate of change the last term) and the Bernoulli loss of the jet
    leaving the outer edge.  Stops when the gap under the box is ``gap`` H.  An
    estimate for choosing the geometry, not a test reference.

    Returns
    -------
    s : array (len(t),)
        Submersion at the times t (NaN after the stop).
    u_max : float
        Largest squeeze-jet speed u (m/s) up to the last time.

    Examples
    --------
    >>> s, u = descent_estimate(box_mass=20.0, box_width=0.2, depth=0.2)
    >>> round(float(s[0]), 3), round(u, 1)
    (0.117, 0.9)
    """
    M, b, H, rho = float(box_mass), float(box_width), float(depth), float(rho0)

    def rhs(_, y):
        s, w = y
        d = H - s
        ma = rho * b**3 / (3.0 * d)
        u = w * b / d
        F = M * g - rho * g * b * s - 0.5 * rho * b * u * u - 0.5 * rho * b**3 * w * w / (
            3.0 * d * d)
        return [w, F / (M + ma)]

    def stop(_, y):
        return (H - y[0]) - gap * H
    stop.terminal = True
    t = np.atleast_1d(np.asarray(t, float))
    sol = solve_ivp(rhs, (0.0, float(t.max())), [0.0, 0.0], dense_output=True, events=stop,
                    rtol=1e-9, atol=1e-12, max_step=1e-3)
    s = np.where(t <= sol.t[-1], sol.sol(np.minimum(t, sol.t[-1]))[0], np.nan)
    u = sol.y[1] * b / (H - sol.y[0])
    return s, float(np.max(u))


def box_start(p):
    """Initial height of the box bottom: ``box_y0``, or (None) contact without load —
    the top particle layer (at depth − Δp/2) just at the edge of the boundary force's
    range 2h."""
    if p.box_y0 is not None:
        return float(p.box_y0)
    return p.depth - 0.5 * p.dp + 2.0 * p.h_over_dp * p.dp


def build(p: Params) -> Built:
    """Tank walls, water, box and the terms (see the module docstring)."""
    validate(p)
    dp, L, H = p.dp, p.tank_length, p.depth
    ds = p.wall_spacing * dp
    h = p.h_over_dp * dp
    # water: cell centres of a dp grid filling 0 < x < L, 0 < y < H
    nx, ny = int(round(L / dp)), int(round(H / dp))
    X, Y = np.meshgrid((np.arange(nx) + 0.5) * L / nx, (np.arange(ny) + 0.5) * H / ny,
                       indexing="ij")
    xf = np.stack([X.ravel(), Y.ravel()], axis=1)[:None if p.water else 0]
    rho_f = hydrostatic_rho(xf[:, 1], H, rho0=p.rho0, c0=p.c0, gamma=p.gamma, g=p.g)
    m_f = rho_f * (L / nx) * (H / ny)
    xw, nw = tank_walls(L, p.wall_height, ds)
    rb, nb = box_surface(p.box_width, p.box_height, ds)
    y0 = box_start(p)
    centre = np.array([p.box_x0 + 0.5 * p.box_width, y0 + 0.5 * p.box_height])
    if p.box_x0 == 0.0:
        # flush with the left wall: no left face, and the bottom-left corner faces down
        # (a diagonal normal there would push fluid into the wall)
        keep = rb[:, 0] > -0.5 * p.box_width + 1e-12
        corner = np.isclose(rb[:, 0], -0.5 * p.box_width) & np.isclose(
            rb[:, 1], -0.5 * p.box_height)
        nb = np.where(corner[:, None], [0.0, -1.0], nb)
        keep |= corner
        rb, nb = rb[keep], nb[keep]
    xb = (centre + rb)[:None if p.box else 0]
    nb = nb[:len(xb)]
    nf, nwl, nbx = len(xf), len(xw), len(xb)
    N = nf + nwl + nbx
    x = np.concatenate([xf, xw, xb])
    kind = np.concatenate([np.zeros(nf, np.int64), np.ones(nwl, np.int64),
                           np.full(nbx, 2, np.int64)])
    m = np.concatenate([m_f, np.full(nwl, p.rho0 * ds * ds), np.full(nbx, p.box_mass / max(nbx, 1))])
    body = np.concatenate([np.full(nf + nwl, -1, np.int64), np.zeros(nbx, np.int64)])
    nbody = 1 if p.box else 0
    M, Xc, I_ = body_mass_properties(body, m, x, nbody)
    r_body = np.zeros((N, 2))
    if p.box:
        r_body[body >= 0] = x[body >= 0] - Xc[0]
    normal = np.zeros((N, 2))
    normal[nf:nf + nwl] = nw
    normal[nf + nwl:] = nb
    fields = {"x": x, "v": np.zeros_like(x),
              "rho": np.concatenate([rho_f, np.full(nwl + nbx, p.rho0)]),
              "m": m, "h": np.full(N, h), "kind": kind, "normal": normal, "x_ref": x.copy(),
              "rigid_body": body, "r_body": r_body, "body_x": Xc, "body_v": np.zeros((nbody, 2)),
              "body_theta": np.zeros(nbody), "body_omega": np.zeros(nbody), "body_m": M,
              "body_I": I_, "t_lost": np.full(N, -1.0)}
    state = State(fields)
    ff = (("fluid", "fluid"),)
    terms = [ContinuityDensity(on=ff),
             EquationOfState(eos="tait", rho0=p.rho0, c0=p.c0, gamma=p.gamma),
             Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, positive_term=p.positive_term,
                      on=ff),
             Viscosity(alpha=p.alpha, beta=p.beta, on=ff),
             BodyForce(g=(0.0, -p.g), on=("fluid", "box")),
             BoundaryForce(beta=p.wall_beta * p.c0**2, spacing=ds, react=("box",),
                           on=(("fluid", "wall"), ("fluid", "box"), ("box", "wall"))),
             RigidBodyMotion(slide=p.slide)][:None if p.box else -1]
    if p.xsph > 0:
        terms.append(XSPH(eps_x=p.xsph, on=ff))
    pad = 2 * dp
    model = Model(kernel=p.kernel, dim=2, terms=tuple(terms), skin=p.skin, kinds=KINDS,
                  no_pairs=(("wall", "wall"), ("box", "box"), ("lost", "lost"),
                            ("lost", "wall"), ("lost", "box"), ("lost", "fluid")),
                  constraints=(FixedParticles("wall"),) + ((RigidBodies(),) if p.box else ())
                  + (LeaveDomain(lo=(-pad, -pad), hi=(L + pad, p.wall_height),
                                           kinds=("fluid",)),))
    dt = p.dt or None
    snaps = np.arange(0.0, p.t_end + 1e-12, p.snapshot_dt)
    if p.t_end >= T_FIG:
        snaps = np.union1d(snaps, [T_FIG])
    run = {"integrator": p.integrator, "dt": dt, "cfl": p.cfl, "t_end": p.t_end,
           "snapshot_times": snaps}
    fluid = slice(0, nf)

    def diagnostics(state, ctx):
        F = ctx.aux.get("F_wall", np.zeros(2))
        if p.box:
            bv = state.body_v[0]
            box = {"box_y": float(state.body_x[0, 1]), "box_vy": float(bv[1]),
                   "E_box": float(0.5 * M[0] * bv @ bv
                                  + 0.5 * I_[0] * state.body_omega[0] ** 2)}
        else:
            box = {"box_y": np.nan, "box_vy": np.nan, "E_box": 0.0}
        if not nf:
            return {**box, "F_wall_x": float(F[0]), "F_wall_y": float(F[1]), "P_min": np.nan,
                    "P_min_x": np.nan, "P_min_y": np.nan, "n_lost": 0}
        fl = np.asarray(state.kind[fluid]) == 0
        P = ctx.aux["P"][fluid]
        k = int(np.argmin(np.where(fl, P, np.inf)))
        return {**box,
                "F_wall_x": float(F[0]), "F_wall_y": float(F[1]),
                "P_min": float(P[k]), "P_min_x": float(state.x[k, 0]),
                "P_min_y": float(state.x[k, 1]), "n_lost": int(np.sum(~fl))}

    def finish(ds):
        return _finish(ds, p, nf, dp)

    attrs = {"box_y0": y0, "dp": dp, "n_fluid": nf, "n_wall": nwl, "n_box": nbx, "n_particles": N,
             "box_I": float(I_[0]) if p.box else 0.0, "kinds": ",".join(KINDS)}
    return Built(state, model, run, diagnostics, finish, attrs)


#: (units, long_name) of the scene's own fields and diagnostics (SI).
_DESCRIBE = {
    "normal": ("1", "unit normal of a boundary particle (box: body frame)"),
    "x_ref": ("m", "reference position of a wall particle"),
    "r_body": ("m", "body-frame offset of a box particle"),
    "rigid_body": ("1", "rigid body index (-1: none)"),
    "kind": ("1", "particle kind: 0 fluid, 1 wall, 2 box, 3 lost"),
    "t_lost": ("s", "time the particle left the tank (-1: never)"),
    "body_x": ("m", "box centre of mass"), "body_v": ("m/s", "box velocity"),
    "body_theta": ("rad", "box angle"), "body_omega": ("rad/s", "box angular velocity"),
    "body_m": ("kg/m", "box mass per metre of span"),
    "body_I": ("kg m", "box moment of inertia per metre of span"),
    "E_g": ("J/m", "potential energy of gravity"),
    "W_bnd": ("J/m", "work of the boundary forces"),
    "box_y": ("m", "box centre of mass height (every step)"),
    "box_vy": ("m/s", "box vertical velocity (every step)"),
    "E_box": ("J/m", "kinetic energy of the box"),
    "F_wall_x": ("N/m", "x force of the fluid and box on the fixed walls"),
    "F_wall_y": ("N/m", "y force of the fluid and box on the fixed walls"),
    "P_min": ("Pa", "minimum fluid pressure (every step)"),
    "P_min_x": ("m", "x of the minimum pressure (every step)"),
    "P_min_y": ("m", "y of the minimum pressure (every step)"),
    "body": ("1", "rigid body index"),
}


#: SI units of the solver's own variables (2D: per metre of span; the generic "scene"
#: units of dispersion.io would say "length", "mass/length^2"…).
_SI = {"x": "m", "v": "m/s", "rho": "kg/m^3", "P": "Pa", "m": "kg/m", "h": "m", "time": "s",
       "step_time": "s", "dt": "s", "r_min": "m", "momentum": "kg/s", "E_kin": "J/m",
       "E_int": "J/m", "E_ap": "J/m", "W_ap": "J/m", "E_visc": "J/m", "E_total": "J/m",
       "E_budget": "J/m"}


def _finish(ds, p, nf, dp):
    """Box trajectory, free surface and crest, pressure minimum, lost particles."""
    for k, (u, ln) in _DESCRIBE.items():
        if k in ds.variables:
            ds[k].attrs.setdefault("units", u)
            ds[k].attrs.setdefault("long_name", ln)
    for k, u in _SI.items():
        if k in ds.variables:
            ds[k].attrs["units"] = u
    bottom = 0.5 * p.box_height
    nt = ds.sizes["time"]
    if p.box:
        bx, bv, th = ds.body_x.values[:, 0, :], ds.body_v.values[:, 0, :], ds.body_theta.values[:, 0]
    else:
        bx, bv, th = np.full((nt, 2), np.nan), np.full((nt, 2), np.nan), np.full(nt, np.nan)
    ds["box_position"] = (("time", "dim"), bx,
                          {"units": "m", "long_name": "box centre of mass"})
    ds["box_velocity"] = (("time", "dim"), bv,
                          {"units": "m/s", "long_name": "box centre-of-mass velocity"})
    ds["box_angle"] = (("time",), th,
                       {"units": "rad", "long_name": "box rotation angle"})
    ds["box_bottom"] = (("time",), bx[:, 1] - bottom,
                        {"units": "m", "long_name": "height of the box bottom above the floor"})
    kind = ds.kind.values[:, :nf] if "time" in ds.kind.dims else np.broadcast_to(
        ds.kind.values[:nf], (ds.sizes["time"], nf))
    x = ds.x.values[:, :nf]
    P = ds.P.values[:, :nf]
    ncol = int(round(p.tank_length / dp))
    edges = np.linspace(0.0, p.tank_length, ncol + 1)
    surf = np.full((ds.sizes["time"], ncol), np.nan)
    pmin = np.full((ds.sizes["time"], 3), np.nan)
    crest = np.full((ds.sizes["time"], 2), np.nan)
    n_lost = np.zeros(ds.sizes["time"], np.int32)
    for t in range(ds.sizes["time"]):
        fl = kind[t] == 0
        n_lost[t] = int(np.sum(~fl))
        col = np.clip(np.searchsorted(edges, x[t, fl, 0]) - 1, 0, ncol - 1)
        top = np.full(ncol, -np.inf)
        np.maximum.at(top, col, x[t, fl, 1])
        surf[t] = np.where(np.isfinite(top), top, np.nan)
        if np.any(fl):
            k = np.argmin(np.where(fl, P[t], np.inf))
            pmin[t] = (P[t, k], x[t, k, 0], x[t, k, 1])
        right = p.box_x0 + p.box_width
        xc = 0.5 * (edges[1:] + edges[:-1])
        sel = (xc > right) & np.isfinite(surf[t])
        if np.any(sel):
            j = np.nanargmax(np.where(sel, surf[t], np.nan))
            crest[t] = (surf[t, j], xc[j])
    ds = ds.assign_coords(x_column=("x_column", 0.5 * (edges[1:] + edges[:-1]),
                                    {"units": "m", "long_name": "column centre"}))
    ds["surface"] = (("time", "x_column"), surf,
                     {"units": "m", "long_name": "free surface: highest fluid particle per "
                                                 "dp-wide column"})
    ds["crest_height"] = (("time",), crest[:, 0],
                          {"units": "m", "long_name": "highest surface right of the box"})
    ds["crest_x"] = (("time",), crest[:, 1], {"units": "m", "long_name": "x of the crest"})
    ds["p_min"] = (("time",), pmin[:, 0], {"units": "Pa", "long_name": "minimum fluid pressure"})
    ds["p_min_x"] = (("time",), pmin[:, 1], {"units": "m", "long_name": "x of the minimum"})
    ds["p_min_y"] = (("time",), pmin[:, 2], {"units": "m", "long_name": "y of the minimum"})
    ds["n_lost"] = (("time",), n_lost, {"units": "1", "long_name": "fluid particles that left "
                                                                   "the tank"})
    tl = ds.t_lost.values
    tl = tl[-1] if tl.ndim == 2 else tl
    lost = np.flatnonzero(tl >= 0)
    ds.attrs["lost_particles"] = ",".join(str(int(i)) for i in lost) or "none"
    ds.attrs["n_lost"] = np.int32(lost.size)
    return ds
