"""Solver-core mechanisms: kinds and pair selection, the needs/provides chain, the tensor
pair-force channel, constraints (fixed walls, rigid bodies), snapshots of every field,
generic energy budgets, the SPH velocity gradient."""
from dataclasses import dataclass

import numpy as np
import pytest
import xarray as xr

from simulate.api import write_netcdf
from simulate.constraints import (
    FixedParticles,
    RigidBodies,
    body_mass_properties,
    rotate,
)
from simulate.model import Model
from simulate.solver import integrate
from simulate.state import State
from simulate.terms import (
    BodyForce,
    ContinuityDensity,
    EquationOfState,
    Momentum,
    SummationDensity,
    Term,
    VelocityGradient,
    Viscosity,
)
from simulate.terms.rigid import body_sums


def _random_state(n=120, L=8.0, seed=0, dim=2, **extra):
    rng = np.random.default_rng(seed)
    x = rng.random((n, dim)) * L
    v = rng.normal(size=(n, dim)) * 0.05
    return State({"x": x, "v": v, "rho": 0.97 + 0.06 * rng.random(n),
                  "m": 0.8 + 0.4 * rng.random(n), "h": np.full(n, 1.3), **extra})


# --------------------------------------------------------------------------- the chain
@dataclass(frozen=True)
class _NeedsGradV(Term):
    stage = "body"
    name = "needs_grad_v"
    needs = ("grad_v",)

    def __call__(self, ctx):
        assert ctx.aux["grad_v"].shape == (ctx.state.n, 2, 2)


@dataclass(frozen=True)
class _NeedsGradVInPairStage(_NeedsGradV):
    stage = "pair"


def test_missing_producer_is_named_when_the_model_is_built():
    with pytest.raises(ValueError, match=r"'momentum' needs 'P'.*provided by: 'eos'"):
        Model(kernel="cubic_spline", dim=2, terms=(ContinuityDensity(), Momentum()))
    with pytest.raises(ValueError, match=r"needs 'grad_v'.*'velocity_gradient'"):
        Model(kernel="cubic_spline", dim=2, terms=(ContinuityDensity(), _NeedsGradV()))
    # grad_v comes out of the pair pass: not there for another pair-stage term
    with pytest.raises(ValueError, match=r"needs 'grad_v'.*'velocity_gradient'"):
        Model(kernel="cubic_spline", dim=2,
              terms=(VelocityGradient(), _NeedsGradVInPairStage(), ContinuityDensity()))
    # provided by an earlier stage: fine, whatever the list order
    m = Model(kernel="cubic_spline", dim=2,
              terms=(_NeedsGradV(), VelocityGradient(), ContinuityDensity()))
    m.rates(_random_state(30, L=4.0))


def test_missing_state_field_is_named_before_any_work():
    s = _random_state()
    model = Model(kernel="cubic_spline", dim=2, terms=(
        SummationDensity(), EquationOfState(), Momentum(eps=0.2, R_from="frozen")))
    with pytest.raises(ValueError, match=r"'momentum' needs the state field 'P_R'"):
        integrate(model, s, dt=0.01, steps=1, progress=False)


@pytest.mark.parametrize("kw,needle", [
    (dict(no_pairs=(("wall", "solid"),)), "'solid'"),
    (dict(terms_on=Viscosity(on=(("fluid", "glass"),))), "'glass'"),
    (dict(terms_on=Viscosity(on=("fluid",))), "kind pairs"),
    (dict(terms_on=EquationOfState(on=("fluid",))), "does not take 'on'"),
    (dict(kinds=("fluid", "fluid")), "distinct"),
    (dict(constraints=(FixedParticles("lid"),)), "'lid'"),
])
def test_bad_kinds_rejected(kw, needle):
    terms = [ContinuityDensity(), EquationOfState()]
    if "terms_on" in kw:
        terms.append(kw.pop("terms_on"))
    kw.setdefault("kinds", ("fluid", "wall"))
    with pytest.raises(ValueError, match=needle):
        Model(kernel="cubic_spline", dim=2, terms=tuple(terms), **kw)


# --------------------------------------------------------------------------- kinds
def test_no_pairs_drops_exactly_the_excluded_kind_pairs():
    """The pair list equals brute force over all pairs closer than the support, minus
    wall–wall pairs (every other kind pair kept)."""
    rng = np.random.default_rng(4)
    n = 200
    kind = rng.integers(0, 3, n).astype(np.int8)           # fluid, wall, body
    s = _random_state(n, kind=kind)
    model = Model(kernel="cubic_spline", dim=2, terms=(SummationDensity(),),
                  kinds=("fluid", "wall", "body"), no_pairs=(("wall", "wall"),))
    ctx = model.rates(s)
    d = np.linalg.norm(s.x[:, None] - s.x[None], axis=-1)
    ii, jj = np.nonzero(np.triu(d < 2.6, 1))
    keep = ~((kind[ii] == 1) & (kind[jj] == 1))
    expect = set(zip(ii[keep].tolist(), jj[keep].tolist()))
    got = {(a, b) for a, b in zip(ctx.i.tolist(), ctx.j.tolist()) if d[a, b] < 2.6}
    assert got == expect
    assert any(kind[a] == 1 and kind[b] == 2 for a, b in expect)     # wall–body stays


def test_a_term_on_some_kind_pairs_sees_only_those_pairs():
    """Momentum and viscosity on fluid–fluid pairs only: the fluid accelerations equal
    those of the fluid particles alone (walls removed) to 1e-13, and the walls feel
    no force."""
    n = 150
    rng = np.random.default_rng(7)
    kind = (rng.random(n) < 0.3).astype(np.int8)
    s = _random_state(n, kind=kind)
    on = (("fluid", "fluid"),)
    terms = (ContinuityDensity(), EquationOfState(), Momentum(eps=0.2, on=on),
             Viscosity(alpha=0.5, beta=1.0, on=on))
    both = Model(kernel="cubic_spline", dim=2, terms=terms, kinds=("fluid", "wall"))
    a = both.rates(s).rates["v"]
    f = kind == 0
    alone = State({k: s.fields[k][f] for k in ("x", "v", "rho", "m", "h")})
    b = Model(kernel="cubic_spline", dim=2, terms=(ContinuityDensity(), EquationOfState(),
                                                  Momentum(eps=0.2),
                                                  Viscosity(alpha=0.5, beta=1.0))
              ).rates(alone).rates["v"]
    np.testing.assert_allclose(a[f], b, rtol=0, atol=1e-13 * np.max(np.abs(b)))
    assert np.all(a[~f] == 0)


# --------------------------------------------------------------------------- tensor channel
@dataclass(frozen=True)
class _TensorAsScalar(Term):
    """Adds −coef I through the tensor channel for the pressure coefficient."""

    stage = "pair"
    name = "tensor_as_scalar"
    needs = ("P",)

    def __call__(self, ctx):
        A = ctx.aux["P"] / ctx.rho**2
        coef = A[ctx.i] + A[ctx.j]
        d = ctx.dx.shape[0]
        ctx.add_pair_tensor(-coef[None, None, :] * np.eye(d)[:, :, None])


@dataclass(frozen=True)
class _RandomTensor(Term):
    stage = "pair"
    name = "random_tensor"

    def __call__(self, ctx):
        rng = np.random.default_rng(ctx.i.size)
        d = ctx.dx.shape[0]
        T = rng.normal(size=(d, d, ctx.i.size))
        ctx.add_pair_tensor(T + T.transpose(1, 0, 2))


def test_tensor_channel_with_minus_coef_identity_equals_the_scalar_channel():
    s = _random_state()
    base = (ContinuityDensity(), EquationOfState())
    a = Model(kernel="cubic_spline", dim=2, terms=base + (Momentum(positive_term=False),)
              ).rates(s).rates["v"]
    b = Model(kernel="cubic_spline", dim=2, terms=base + (_TensorAsScalar(),)).rates(s).rates["v"]
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-13 * np.max(np.abs(a)))


@pytest.mark.parametrize("dim", [2, 3])
def test_tensor_pair_forces_conserve_momentum_to_round_off(dim):
    """Any pair tensor with T_ab = T_ba (a random one here, not isotropic): Σ m_a a_a = 0
    to 1e-14 of Σ |m_a a_a|."""
    s = _random_state(dim=dim, L=5.0)
    ctx = Model(kernel="cubic_spline", dim=dim, terms=(ContinuityDensity(), _RandomTensor())
                ).rates(s)
    f = s.m[:, None] * ctx.rates["v"]
    assert np.max(np.abs(f.sum(axis=0))) < 1e-14 * np.sum(np.abs(f))
    assert np.sum(np.abs(f)) > 0


# --------------------------------------------------------------------------- constraints
def _tank(n_side=12):
    """Fluid particles above a two-row wall, wall–wall pairs excluded."""
    g = np.stack(np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="ij"), -1)
    xf = g.reshape(-1, 2).astype(float) + [0.0, 2.0]
    xw = np.stack(np.meshgrid(np.arange(-2, n_side + 2), np.arange(2), indexing="ij"), -1)
    xw = xw.reshape(-1, 2).astype(float)
    x = np.vstack([xf, xw])
    kind = np.r_[np.zeros(len(xf), np.int8), np.ones(len(xw), np.int8)]
    n = len(x)
    rng = np.random.default_rng(0)
    v = np.where(kind[:, None] == 0, rng.normal(size=(n, 2)) * 0.01, 0.0)
    return State({"x": x, "v": v, "rho": np.ones(n), "m": np.ones(n), "h": np.full(n, 1.3),
                  "kind": kind, "x_ref": x.copy()})


@pytest.mark.parametrize("integrator", ["leapfrog", "leapfrog1", "midpoint"])
def test_fixed_wall_particles_stay_put_exactly(integrator):
    s = _tank()
    model = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "wall"),
                  no_pairs=(("wall", "wall"),), constraints=(FixedParticles("wall"),),
                  terms=(ContinuityDensity(), EquationOfState(eos="tait", c0=10.0),
                         Momentum(eps=0.2), Viscosity(alpha=0.1),
                         BodyForce(g=(0.0, -1.0), on=("fluid",))))
    ds = integrate(model, s, integrator=integrator, dt=0.01, steps=30, progress=False)
    w = s.kind == 1
    xs = ds.x.isel(time=-1).values
    assert np.array_equal(xs[w], s.x[w])                      # bit for bit
    assert np.all(ds.v.isel(time=-1).values[w] == 0)
    assert np.max(np.abs(xs[~w] - s.x[~w])) > 1e-4            # the fluid did move


@dataclass(frozen=True)
class _PrescribedBodyMotion(Term):
    """Constant force F and torque tau on every body: body rates F/M, tau/I."""

    F: tuple = (0.3, -0.2)
    tau: float = 0.05
    stage = "body"
    name = "prescribed_body_motion"
    rates = ("body_v", "body_omega")

    def __call__(self, ctx):
        s = ctx.state
        ctx.rates["body_v"] = np.asarray(self.F)[None, :] / s.body_m[:, None]
        ctx.rates["body_omega"] = np.full(s.n_bodies, self.tau) / s.body_I


def _cluster_state():
    """A 5x4 rigid cluster (kind body) and two free particles far away."""
    g = np.stack(np.meshgrid(np.arange(5.0), np.arange(4.0), indexing="ij"), -1).reshape(-1, 2)
    xb = g * 0.8 + [1.0, 2.0]
    xf = np.array([[40.0, 0.0], [45.0, 0.0]])
    x = np.vstack([xb, xf])
    n = len(x)
    m = np.ones(n)
    body = np.r_[np.zeros(len(xb), int), [-1, -1]]
    M, X, I_ = body_mass_properties(body, m, x, 1)
    r_body = np.where(body[:, None] >= 0, x - X[np.maximum(body, 0)], 0.0)
    return State({"x": x, "v": np.zeros((n, 2)), "rho": np.ones(n), "m": m,
                  "h": np.full(n, 1.0), "kind": np.r_[np.ones(len(xb), np.int8), [0, 0]],
                  "rigid_body": body, "r_body": r_body,
                  "body_x": X, "body_v": np.array([[0.1, 0.0]]), "body_theta": np.array([0.2]),
                  "body_omega": np.array([-0.3]), "body_m": M, "body_I": I_})


@pytest.mark.parametrize("integrator", ["leapfrog", "leapfrog1", "midpoint"])
def test_rigid_cluster_moves_as_one_body_with_the_exact_answer(integrator):
    """Constant force and torque: X = X0 + V0 t + F t²/(2M), θ = θ0 + ω0 t + τ t²/(2I)
    (exact for all three integrators), and every particle of the body sits at
    X + R(θ) r_a with v = V + ω ẑ × R r_a, to 1e-12."""
    s = _cluster_state()
    term = _PrescribedBodyMotion()
    model = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "body"),
                  no_pairs=(("body", "body"),), constraints=(RigidBodies(),),
                  terms=(ContinuityDensity(), term))
    dt, steps = 0.01, 200
    ds = integrate(model, s, integrator=integrator, dt=dt, steps=steps, progress=False)
    t = dt * steps
    M, I_ = s.body_m[0], s.body_I[0]
    X = s.body_x[0] + s.body_v[0] * t + 0.5 * np.asarray(term.F) / M * t**2
    V = s.body_v[0] + np.asarray(term.F) / M * t
    th = s.body_theta[0] + s.body_omega[0] * t + 0.5 * term.tau / I_ * t**2
    om = s.body_omega[0] + term.tau / I_ * t
    np.testing.assert_allclose(ds.body_x.isel(time=-1).values[0], X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.body_theta.isel(time=-1).values[0], th, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.body_omega.isel(time=-1).values[0], om, rtol=0, atol=1e-12)
    b = s.rigid_body >= 0
    Rr = rotate(np.full(b.sum(), th), s.r_body[b])
    np.testing.assert_allclose(ds.x.isel(time=-1).values[b], X + Rr, rtol=0, atol=1e-12)
    vb = V + om * np.stack([-Rr[:, 1], Rr[:, 0]], axis=1)
    np.testing.assert_allclose(ds.v.isel(time=-1).values[b], vb, rtol=0, atol=1e-12)
    # rigid: every pair distance inside the body unchanged
    xs = ds.x.isel(time=-1).values[b]
    d0 = np.linalg.norm(s.x[b][:, None] - s.x[b][None], axis=-1)
    d1 = np.linalg.norm(xs[:, None] - xs[None], axis=-1)
    assert np.max(np.abs(d1 - d0)) < 1e-12


@dataclass(frozen=True)
class _BodyFromParticleForces(Term):
    """Rigid-body rates from the summed force and torque on its particles."""

    stage = "body"
    name = "body_from_particles"
    needs = ("accel",)
    rates = ("body_v", "body_omega")

    def __call__(self, ctx):
        s = ctx.state
        F, tau = body_sums(s.rigid_body, s.m, ctx.rates["v"], s.x, s.body_x, s.n_bodies)
        ctx.rates["body_v"] = F / s.body_m[:, None]
        ctx.rates["body_omega"] = tau / s.body_I


def test_rigid_body_driven_by_summed_particle_forces_falls_freely():
    """Gravity on the body's particles, summed into F = M g and τ = 0 about the centre of
    mass: the body falls as x = x0 + v0 t + g t²/2 without turning (to 1e-12), and the
    summed-force budget closes: E_kin + E_g constant to round-off."""
    s = _cluster_state()
    g = (0.0, -9.81)
    model = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "body"),
                  no_pairs=(("body", "body"),), constraints=(RigidBodies(),),
                  terms=(ContinuityDensity(), BodyForce(g=g, on=("body",)),
                         _BodyFromParticleForces()))
    ds = integrate(model, s, dt=0.01, steps=100, progress=False)
    t = 1.0
    X = s.body_x[0] + s.body_v[0] * t + 0.5 * np.asarray(g) * t**2
    np.testing.assert_allclose(ds.body_x.isel(time=-1).values[0], X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.body_omega.isel(time=-1).values[0], s.body_omega[0],
                               rtol=0, atol=1e-12)
    E = ds.E_total.values
    assert np.max(np.abs(E - E[0])) < 1e-12 * np.max(np.abs(ds.E_g.values))


# --------------------------------------------------------------------------- snapshots
def test_snapshots_save_every_field_with_named_dims(tmp_path):
    """Tensors (N, d, d) get dims (particle, dim, dim2) labelled x, y; body fields the
    dim body; fields without a rate are saved once; all survive a netCDF round trip."""
    s = _cluster_state()
    S = np.random.default_rng(1).normal(size=(s.n, 2, 2))
    s = s.replace(S=S)
    model = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "body"),
                  no_pairs=(("body", "body"),), constraints=(RigidBodies(),),
                  terms=(ContinuityDensity(), _PrescribedBodyMotion()))
    ds = integrate(model, s, dt=0.01, steps=3, progress=False)
    for k in s.fields:
        assert k in ds, k
    assert ds.S.dims == ("particle", "dim", "dim2")              # no rate: saved once
    assert ds.x.dims == ("time", "particle", "dim")
    assert ds.body_x.dims == ("time", "body", "dim")
    assert ds.body_theta.dims == ("time", "body")
    assert ds.body_m.dims == ("body",)
    assert ds.dim.values.tolist() == ["x", "y"] == ds.dim2.values.tolist()
    assert float(ds.S.sel(dim="x", dim2="y")[3]) == S[3, 0, 1]
    assert ds.kind.attrs["flag_meanings"] == "fluid body"
    path = tmp_path / "snap.nc"
    write_netcdf(ds, path)
    with xr.open_dataset(path, engine="scipy") as back:
        assert back.dim.values.tolist() == ["x", "y"]
        np.testing.assert_array_equal(back.S.values, ds.S.values)
        np.testing.assert_array_equal(back.body_x.values, ds.body_x.values)


# --------------------------------------------------------------------------- energy
@dataclass(frozen=True)
class _ConstantPush(Term):
    """Acceleration a on every particle, declaring the rate of work Σ m a·v."""

    a: tuple = (0.5, 0.0)
    stage = "body"
    name = "push"
    rates = ("v",)
    work = ("W_push", "P_push")

    def __call__(self, ctx):
        a = np.asarray(self.a)
        ctx.add_rate("v", np.broadcast_to(a, ctx.state.v.shape))
        ctx.deferred["P_push"] = lambda: float(np.sum(ctx.state.m * (ctx.state.v @ a)))


def test_energy_budget_takes_any_terms_work_rate():
    """A term that only declares its work rate enters E_total and E_budget as −∫P dt:
    for a constant push the power is linear in t, the trapezoidal rule exact, and both
    budgets stay constant to round-off while E_kin grows."""
    s = State({"x": np.array([[0.0, 0.0], [50.0, 0.0]]), "v": np.array([[0.1, 0.2], [-0.3, 0.0]]),
               "rho": np.ones(2), "m": np.array([1.0, 2.0]), "h": np.ones(2)})
    model = Model(kernel="cubic_spline", dim=2, terms=(ContinuityDensity(), _ConstantPush()))
    ds = integrate(model, s, dt=0.05, steps=40, progress=False)
    assert ds.E_kin.values[-1] > 2 * ds.E_kin.values[0]
    for budget in ("E_total", "E_budget"):
        E = ds[budget].values
        assert np.max(np.abs(E - E[0])) < 1e-13 * ds.E_kin.values[-1]
    np.testing.assert_allclose(ds.W_push.values, ds.E_kin.values - ds.E_kin.values[0],
                               rtol=0, atol=1e-13)


# --------------------------------------------------------------------------- ∇v
def test_velocity_gradient_equals_the_brute_force_double_sum():
    s = _random_state(80, L=6.0)
    ctx = Model(kernel="cubic_spline", dim=2, terms=(SummationDensity(), VelocityGradient())
                ).rates(s)
    from dispersion import get_kernel
    k = get_kernel("cubic_spline")
    x, v, m, rho = s.x, s.v, s.m, ctx.rho
    G = np.zeros((s.n, 2, 2))
    for a in range(s.n):                                  # the definition, pair by pair
        d = x[a] - x
        r = np.linalg.norm(d, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            gW = np.where(r[:, None] > 0, k.dW(r, 1.3, dim=2)[:, None] * d / r[:, None], 0.0)
        G[a] = np.einsum("b,bk,bl->kl", m / rho, v - v[a], gW)
    np.testing.assert_allclose(ctx.aux["grad_v"], G, rtol=0, atol=1e-12 * np.max(np.abs(G)))


def test_velocity_gradient_over_kind_pairs_equals_the_double_sum_over_those_pairs():
    """VelocityGradient(on=(("fluid", "fluid"),)) sums (4.10) over fluid–fluid pairs only
    (in the pair pass, by its kind-pair mask): the brute-force double sum restricted to
    fluid neighbours at fluid particles, and zero at the walls, to 1e-12."""
    n = 120
    rng = np.random.default_rng(5)
    kind = (rng.random(n) < 0.35).astype(np.int8)
    s = _random_state(n, L=6.0, kind=kind)
    ctx = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "wall"),
                terms=(ContinuityDensity(), VelocityGradient(on=(("fluid", "fluid"),)))
                ).rates(s)
    from dispersion import get_kernel
    k = get_kernel("cubic_spline")
    x, v, m, rho = s.x, s.v, s.m, ctx.rho
    G = np.zeros((n, 2, 2))
    fl = kind == 0
    for a in np.flatnonzero(fl):                          # the definition, pair by pair
        d = x[a] - x[fl]
        r = np.linalg.norm(d, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            gW = np.where(r[:, None] > 0, k.dW(r, 1.3, dim=2)[:, None] * d / r[:, None], 0.0)
        G[a] = np.einsum("b,bk,bl->kl", (m / rho)[fl], v[fl] - v[a], gW)
    np.testing.assert_allclose(ctx.aux["grad_v"], G, rtol=0, atol=1e-12 * np.max(np.abs(G)))
    assert np.all(ctx.aux["grad_v"][~fl] == 0)


def test_velocity_gradient_of_rotation_and_expansion_on_a_square_lattice():
    """On a square lattice the lattice sum L is λI by symmetry: the gradient of a rigid
    rotation is λ times the rotation and of a uniform expansion λ times it, to 1e-12, at
    interior particles, with λ = −(m/ρ) Σ_b W'(r_b) x_b²/r_b summed independently over
    the lattice offsets (1.0106 for the cubic spline at h = 1.3Δp)."""
    g = np.stack(np.meshgrid(np.arange(16.0), np.arange(16.0), indexing="ij"), -1).reshape(-1, 2)
    n = len(g)
    import dispersion
    mass = dispersion.summation_mass(lattice="square", h_over_dp=1.3, rho_ratio=1.0)
    inner = np.all((g >= 4) & (g <= 11), axis=1)
    for G0 in (np.array([[0.0, -0.3], [0.3, 0.0]]), 0.2 * np.eye(2)):
        s = State({"x": g, "v": g @ G0.T, "rho": np.ones(n), "m": np.full(n, mass),
                   "h": np.full(n, 1.3)})
        G = Model(kernel="cubic_spline", dim=2, terms=(SummationDensity(), VelocityGradient())
                  ).rates(s).aux["grad_v"][inner]
        off = g[np.any(g != 0, axis=1)] - 0.0
        off = np.vstack([off, -off, off * [1, -1], off * [-1, 1]])
        off = np.unique(off, axis=0)
        off = off[np.any(off != 0, axis=1)]
        r = np.linalg.norm(off, axis=1)
        lam = -mass * np.sum(dispersion.get_kernel("cubic_spline").dW(r, 1.3, dim=2)
                             * off[:, 0] ** 2 / r)
        np.testing.assert_allclose(G, np.broadcast_to(lam * G0, G.shape), rtol=0, atol=1e-12)
        assert 1.0 < lam < 1.02
