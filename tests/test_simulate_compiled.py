"""The compiled pair loops equal the numpy oracle (tests/sph_oracle.py) to round-off.

Rates at identical states: every rate, derived field, provided quantity and energy
diagnostic of every scene's smoke configurations (and of variants that switch on every
term: continuity/summation, local/frozen R, XSPH, variable h, the Gaussian kernel) agree
to RTOL = 1e-12 relative to the size of the sum's terms (for the accelerations:
max_a Σ_b m_b |coef_ab| |∇_a W_ab|, the scale at which round-off enters; the perturbed
lattice's net forces are 1e-5 of it; measured ≤ 1.3e-15).  Short runs (every smoke
configuration, a 50-step disk, a 0.5-time-unit expansion) agree to 1e-10 of each field's
largest value (measured ≤ 2e-11: the lattice modes' velocities, 1e-5 of the pair-force
scale; ≤ 1e-14 elsewhere).  One and two threads agree to RTOL.
"""
import dataclasses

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
    VelocityGradient,
    Viscosity,
)

RTOL = 1e-12

CONFIGS = [(scene, kw) for scene in simulate.SCENES for kw in simulate.get_scene(scene).SMOKE]
CONFIGS += [
    ("disk", dict(grid=30, xsph=0.5)),
    ("disk", dict(grid=30, density="summation", eps=0.0, positive_term=False)),
    ("expansion_1d", dict(half_length=2.0, h_follows=True)),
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
    """max_a Σ_b m_b |coef_ab| |∇_a W_ab| of the oracle's evaluation."""
    m = ctx.state.m
    coef = np.abs(ctx._masks["pair_pass"].get("coef", np.ones(ctx.i.size)))
    g = np.sqrt(np.einsum("kp,kp->p", ctx.gW, ctx.gW))
    return float(np.max(sph_oracle.scatter(ctx.i, ctx.j, m[ctx.j] * coef * g,
                                           m[ctx.i] * coef * g, m.size)))


def _compare_rates(model, state):
    oracle = dataclasses.replace(model, ops=sph_oracle)
    a, b = model.rates(state), oracle.rates(state)
    assert a.i.size == b.i.size and {*zip(a.i.tolist(), a.j.tolist())} == \
        {*zip(b.i.tolist(), b.j.tolist())}
    scale_v = _acc_scale(oracle, b)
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
    for k in ("P", "c", "grad_v"):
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
