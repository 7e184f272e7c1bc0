"""The compiled pair loops equal the numpy oracle (tests/sph_oracle.py) to round-off.

Rates at identical states: every rate, derived field, provided quantity and energy
diagnostic of every scene's smoke configurations (and of variants that switch on every
term: continuity/summation, local/frozen R, XSPH, variable h, grad-h with its Ω_a and
solved ρ, the Gaussian kernel) agree
to RTOL = 1e-12 relative to the size of the sum's terms (for the accelerations:
max_a Σ_b m_b |coef_ab| |∇_a W_ab|, the scale at which round-off enters; the perturbed
lattice's net forces are 1e-5 of it; measured ≤ 1.3e-15).  Short runs (every smoke
configuration, a 50-step disk, a 0.5-time-unit expansion) agree to 1e-10 of each field's
largest value (measured ≤ 2e-11: the lattice modes' velocities, 1e-5 of the pair-force
scale; ≤ 1e-14 elsewhere).  One and two threads agree to RTOL.
"""
import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest
import sph_oracle

import simulate
from simulate.model import Model
from simulate.parallel import threads
from simulate.solver import integrate
from simulate.state import State
from simulate.terms import (
    XSPH,
    ContinuityDensity,
    EquationOfState,
    Momentum,
    SummationDensity,
    TensorSource,
    Term,
    VelocityGradient,
    Viscosity,
)

RTOL = 1e-12

CONFIGS = [(scene, kw) for scene in simulate.SCENES for kw in simulate.get_scene(scene).SMOKE]
CONFIGS += [
    ("disk", dict(grid=30, xsph=0.5)),
    ("disk", dict(grid=30, density="summation", eps=0.0, positive_term=False)),
    ("expansion_1d", dict(half_length=2.0, h_mode="variable")),
    ("expansion_1d", dict(half_length=2.0, h_mode="grad_h", density="summation", eps=0.3)),
    ("lattice_mode", dict(cells=8, mode="2,1", eps=0.3, h_mode="grad_h", local_R=False)),
    ("lattice_mode", dict(lattice="hexagonal", cells=8, mode="2,2", eps=0.2, h_mode="variable",
                          dp_follows_h=False)),
    ("lattice_mode", dict(cells=8, mode="2,1", eps=0.3, local_R=False, density="continuity")),
    ("lattice_mode", dict(lattice="cubic", cells=6, mode="1,1,0", eps=0.2, n=3.5)),
    ("lattice_mode", dict(lattice="chain", cells=16, mode="3", kernel="quintic")),
]


def _built(scene, kw):
    mod = simulate.get_scene(scene)
    return mod.build(simulate.make_params(mod, **kw))


def _stirred(state, seed=0):
    """The state with random velocities, so that viscosity and continuity are active."""
    rng = np.random.default_rng(seed)
    scale = 0.01 * float(np.max(state.h))
    return state.replace(v=state.v + scale * rng.normal(size=state.v.shape))


def _acc_scale(model, ctx):
    """max_a Σ_b m_b (|coef_ab| + |T_ab|) |∇_a W_ab| of the oracle's evaluation (T of the
    tensor source, Frobenius norm)."""
    m = ctx.state.m
    coef = np.abs(ctx.pair_result.get("coef", np.ones(ctx.i.size)))
    coef = coef + ctx.pair_result.get("tensor_norm", 0.0)     # the tensor source
    if "omega" in ctx.aux:          # grad-h momentum, its own pass: 2 max|P/(ρ²Ω)| per pair
        coef = coef + 2 * float(np.max(np.abs(ctx.aux["P"] / (ctx.rho**2 * ctx.aux["omega"]))))
    g = np.sqrt(np.einsum("kp,kp->p", ctx.gW, ctx.gW))
    return float(np.max(sph_oracle.scatter(ctx.i, ctx.j, m[ctx.j] * coef * g,
                                           m[ctx.i] * coef * g, m.size)))


def _compare_rates(model, state):
    oracle = dataclasses.replace(model, ops=sph_oracle)
    a, b = model.rates(state), oracle.rates(state)
    assert a.i.size == b.i.size and {*zip(a.i.tolist(), a.j.tolist())} == \
        {*zip(b.i.tolist(), b.j.tolist())}
    scale_v = max(_acc_scale(oracle, b), float(np.max(np.abs(b.rates["v"]))))
    m = state.m
    vg = np.abs(b.vij_dot_gW)
    scale_rho = float(np.max(sph_oracle.scatter(b.i, b.j, m[b.j] * vg, m[b.i] * vg, m.size)))
    assert set(a.rates) == set(b.rates) and set(a.derived) == set(b.derived)
    for k in b.rates:
        scale = {"v": scale_v, "rho": scale_rho}.get(k, float(np.max(np.abs(b.rates[k]))))
        np.testing.assert_allclose(a.rates[k], b.rates[k], rtol=0, atol=RTOL * max(scale, 1e-300),
                                   err_msg=f"rate of {k}")
    for k in b.derived:
        np.testing.assert_allclose(a.derived[k], b.derived[k], rtol=RTOL, atol=0, err_msg=k)
    for k in ("P", "c", "grad_v", "omega", "rho_solved"):
        if k in b.aux:
            scale = float(np.max(np.abs(b.aux[k])))
            np.testing.assert_allclose(a.aux[k], b.aux[k], rtol=0, atol=RTOL * scale, err_msg=k)
    for k in ("mu_max", "r_min"):
        if k in b.aux:
            assert a.aux[k] == pytest.approx(b.aux[k], rel=RTOL, abs=1e-300), k
    for k in ("E_int", "E_ap", "P_ap", "P_visc"):
        da, db = a.diagnostic(k, None), b.diagnostic(k, None)
        assert (da is None) == (db is None), k
        if db is not None:
            assert da == pytest.approx(db, rel=1e-10, abs=1e-14 * (abs(db) + 1e-300)), k
    return a, b


@pytest.mark.parametrize("scene,kw", CONFIGS)
def test_rates_equal_the_numpy_oracle(scene, kw):
    built = _built(scene, kw)
    _compare_rates(built.model, _stirred(built.state))


RUNS = CONFIGS[:6] + [("disk", dict(grid=20, steps=50, xsph=0.5)),
                      ("expansion_1d", dict(half_length=2.0, t_end=0.5))]


@pytest.mark.parametrize("scene,kw", RUNS)
def test_short_runs_equal_the_numpy_oracle(scene, kw):
    built = _built(scene, kw)
    oracle = dataclasses.replace(built.model, ops=sph_oracle)
    a = integrate(built.model, built.state, progress=False, **built.run)
    b = integrate(oracle, built.state, progress=False, **built.run)
    assert int(a.attrs["steps_done"]) == int(b.attrs["steps_done"]) > 0
    for k in ("x", "v", "rho"):
        A, B = a[k].isel(time=-1).values, b[k].isel(time=-1).values
        scale = max(float(np.max(np.abs(B))), 1e-300)
        assert np.max(np.abs(A - B)) <= 1e-10 * scale, (k, np.max(np.abs(A - B)) / scale)


def test_one_and_two_threads_agree_to_round_off():
    """The disk at the paper's size (22 500 pairs: two chunks of the pair list)."""
    built = _built("disk", {})
    s = _stirred(built.state)
    with threads(1):
        a = dataclasses.replace(built.model).rates(s)
    with threads(2):
        b = dataclasses.replace(built.model).rates(s)
    scale = float(np.max(np.abs(a.rates["v"])))
    np.testing.assert_allclose(b.rates["v"], a.rates["v"], rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(b.rates["rho"], a.rates["rho"], rtol=0,
                               atol=RTOL * float(np.max(np.abs(a.rates["rho"]))))


@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c4"])
def test_kernels_with_and_without_a_piece_table_equal_the_oracle(kernel):
    """The Gaussian has no piecewise-polynomial table (W from its lambdified expression),
    Wendland C4 has one; variable h and XSPH and ∇v on random particles."""
    rng = np.random.default_rng(5)
    n = 300
    x = rng.random((n, 2)) * 12
    s = State({"x": x, "v": 0.05 * rng.normal(size=(n, 2)), "rho": 0.97 + 0.06 * rng.random(n),
               "m": 0.9 + 0.2 * rng.random(n), "h": np.full(n, 1.3)})
    model = Model(kernel=kernel, dim=2, h_factor=1.3, terms=(
        ContinuityDensity(), EquationOfState(), VelocityGradient(), Momentum(eps=0.2),
        Viscosity(alpha=0.5, beta=1.0, always_on=True), XSPH(eps_x=0.5)))
    _compare_rates(model, s)


def test_summation_density_and_periodic_3d_equal_the_oracle():
    rng = np.random.default_rng(8)
    n = 400
    box = (7.0, 7.5, 8.0)
    x = rng.random((n, 3)) * box
    s = State({"x": x, "v": 0.05 * rng.normal(size=(n, 3)), "rho": np.ones(n),
               "m": np.full(n, 1.0), "h": np.full(n, 1.2)}, box=box)
    model = Model(kernel="cubic_spline", dim=3, terms=(
        SummationDensity(), EquationOfState(), Momentum(eps=0.2), Viscosity()))
    _compare_rates(model, s)


@pytest.mark.parametrize("dim,box", [(2, None), (2, (9.0, 8.0)), (3, (7.0, 7.0, 7.5))])
def test_generic_primitives_equal_the_oracle(dim, box):
    """The compiled pair sums outside the pair pass (∇v, continuity, XSPH, summation
    density) against numpy."""
    from simulate import ops
    rng = np.random.default_rng(dim)
    n = 250
    L = np.array(box if box else (9.0,) * dim)
    x = rng.random((n, dim)) * L
    v = rng.normal(size=(n, dim))
    m = 0.5 + rng.random(n)
    rho = 0.9 + 0.2 * rng.random(n)
    b = np.zeros(dim) if box is None else L
    i, j = sph_oracle.find_pairs(x, 2.6, box=box)
    from simulate.kernel_eval import PairKernel
    pk = PairKernel("cubic_spline", dim=dim)
    W, F, _ = sph_oracle.pair_geometry(pk, x, b, i, j, np.full(n, 1.3), True)
    cases = [
        ("velocity_gradient", (m, rho, v, x, b, F, i, j), {}),
        ("continuity_rate", (m, v, x, b, F, i, j), {}),
        ("xsph_velocity", (v, m, rho, W, i, j), dict(eps_x=0.5)),
        ("summation_density", (m, W, np.full(n, 0.3), i, j), {}),
    ]
    for name, args, kw in cases:
        got = np.asarray(getattr(ops, name)(*args, **kw))
        want = np.asarray(getattr(sph_oracle, name)(*args, **kw))
        scale = float(np.max(np.abs(want)))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * scale, err_msg=name)


@dataclass(frozen=True)
class _Stress(Term):
    """A tensor source with random symmetric per-particle A and B (or −P/ρ² I)."""

    pressure_only: bool = False
    with_B: bool = True
    stage = "pair"
    name = "stress_test"
    needs = ("P",)
    on_kind = "pairs"

    def __call__(self, ctx):
        s = ctx.state
        d = s.dim
        if self.pressure_only:
            A = -(ctx.aux["P"] / ctx.rho**2)[:, None, None] * np.eye(d)[None]
            B = None
        else:
            rng = np.random.default_rng(s.n)
            A = rng.normal(size=(s.n, d, d))
            A = A + A.transpose(0, 2, 1)
            B = rng.normal(size=(s.n, d, d)) if self.with_B else None
        ctx.add_source("tensor", TensorSource(A, B, W_dp=float(np.max(ctx.W)), n=4.0,
                                              mask=ctx.kind_pair_matrix(self.on)))


def test_tensor_source_of_minus_pressure_equals_the_pressure_force():
    """(4.11) with σ = −P I through the tensor source is (2.1) through the scalar one."""
    s = _stirred(_built("disk", dict(grid=20)).state)
    base = (ContinuityDensity(), EquationOfState())
    a = Model(kernel="cubic_spline", dim=2, terms=base + (Momentum(positive_term=False),)
              ).rates(s).rates["v"]
    b = Model(kernel="cubic_spline", dim=2, terms=base + (_Stress(pressure_only=True),)
              ).rates(s).rates["v"]
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.max(np.abs(a)))


@pytest.mark.parametrize("with_B,periodic,on", [(True, False, None), (False, True, None),
                                                (True, False, (("fluid", "fluid"),))])
def test_tensor_source_equals_the_oracle_and_its_work_is_the_kinetic_energy_rate(
        with_B, periodic, on):
    """Random stresses: compiled = oracle to RTOL; P_stress = Σ_a m_a v_a·a_a of the
    tensor force alone (to 1e-12)."""
    rng = np.random.default_rng(11)
    n = 300
    box = (9.0, 8.0) if periodic else None
    x = rng.random((n, 2)) * 8.5
    kind = (rng.random(n) < 0.3).astype(np.int64)
    s = State({"x": x, "v": 0.1 * rng.normal(size=(n, 2)), "rho": 0.95 + 0.1 * rng.random(n),
               "m": 0.9 + 0.2 * rng.random(n), "h": np.full(n, 1.3), "kind": kind}, box=box)
    model = Model(kernel="cubic_spline", dim=2, kinds=("fluid", "solid"), terms=(
        ContinuityDensity(), EquationOfState(), _Stress(with_B=with_B, on=on)))
    a, _ = _compare_rates(model, s)
    power = float(np.sum(s.m[:, None] * s.v * a.rates["v"]))
    assert a.aux["P_stress"] == pytest.approx(power, rel=1e-12)
    oracle = dataclasses.replace(model, ops=sph_oracle).rates(s)
    for k in ("P_stress", "P_as"):
        assert a.aux[k] == pytest.approx(oracle.aux[k], rel=1e-10, abs=1e-14)
