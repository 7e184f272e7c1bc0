"""Solver core: neighbour search, conservation, health checks, input checks, smoke runs."""
from dataclasses import dataclass

import numpy as np
import pytest
import xarray as xr

import dispersion
import simulate
from simulate.__main__ import main
from simulate.model import Model
from simulate.neighbours import find_pairs
from simulate.solver import SimulationError, integrate
from simulate.state import State
from simulate.terms import (
    ContinuityDensity,
    EquationOfState,
    Momentum,
    SummationDensity,
    Term,
    Viscosity,
    get_term,
)


@pytest.mark.parametrize("box", [None, [7.0, 5.5]])
def test_neighbour_backends_agree_with_brute_force(box):
    rng = np.random.default_rng(1)
    x = rng.random((300, 2)) * [7.0, 5.5]
    dx = x[:, None] - x[None]
    if box is not None:
        dx -= np.asarray(box) * np.round(dx / np.asarray(box))
    r = np.sqrt((dx**2).sum(-1))
    ii, jj = np.nonzero(np.triu(r < 1.3, 1))
    expect = set(zip(ii.tolist(), jj.tolist()))
    for backend in ("kdtree", "cells"):
        i, j = find_pairs(x, 1.3, box=box, backend=backend)
        assert np.all(i < j)
        assert set(zip(i.tolist(), j.tolist())) == expect


def test_summation_density_of_perfect_lattice_is_rho_bar():
    from simulate.scenes.lattice_mode import lattice_positions
    for lattice in ("square", "hexagonal"):
        r0, box = lattice_positions(lattice, 8)
        m = dispersion.summation_mass(lattice=lattice, h_over_dp=1.3, rho_ratio=0.95)
        s = State({"x": r0, "v": 0 * r0, "rho": np.ones(len(r0)), "m": np.full(len(r0), m),
                   "h": np.full(len(r0), 1.3)}, box=box)
        ctx = Model(kernel="cubic_spline", dim=2, terms=(SummationDensity(),)).rates(s)
        np.testing.assert_allclose(ctx.derived["rho"], 0.95, rtol=1e-13)


def test_momentum_conserved_to_round_off_with_every_pair_term():
    """Random particles, Tait EOS, artificial pressure (local R), viscosity always on,
    variable h: total momentum stays at round-off over 50 steps."""
    rng = np.random.default_rng(3)
    x = rng.random((200, 2)) * 10
    v = rng.normal(size=(200, 2)) * 0.1
    v -= v.mean(axis=0)
    s = State({"x": x, "v": v, "rho": 0.95 + 0.05 * rng.random(200), "m": np.ones(200),
               "h": np.full(200, 1.3)})
    model = Model(kernel="cubic_spline", dim=2, h_factor=1.3, terms=(
        ContinuityDensity(), EquationOfState(), Momentum(eps=0.2),
        Viscosity(alpha=0.5, beta=1.0, always_on=True)))
    ds = integrate(model, s, dt=0.01, steps=50, progress=False)
    p_scale = float(np.sum(np.abs(v)))
    assert np.max(np.abs(ds.momentum.values)) < 1e-13 * p_scale


SMOKE_CASES = [(scene, kw) for scene in simulate.SCENES
               for kw in simulate.get_scene(scene).SMOKE]


def test_scenes_are_discovered_with_smoke_configurations():
    """Every scene module is found (no list to keep) and has at least one smoke set."""
    import pkgutil

    import simulate.scenes as sc
    files = {m.name for m in pkgutil.iter_modules(sc.__path__) if not m.name.startswith("_")}
    assert set(simulate.SCENES) == files >= {"disk", "expansion_1d", "lattice_mode"}
    for scene in simulate.SCENES:
        assert len(simulate.get_scene(scene).SMOKE) >= 1


@pytest.mark.parametrize("scene,kw", SMOKE_CASES)
def test_every_scene_smoke(scene, kw, tmp_path):
    out = tmp_path / "run.nc"
    ds = simulate.run(scene, out=out, progress=False, **kw)
    assert ds.attrs["status"] == "ok"
    back = xr.open_dataset(out, engine="scipy")
    assert set(("x", "v", "rho")) <= set(back.data_vars)
    assert back.attrs["scene"] == scene
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]       # no temp file left
    back.close()


def test_command_line_round_trip(tmp_path, capsys):
    out = tmp_path / "e.nc"
    assert main(["expansion_1d", "--half-length", "1", "--t-end", "0.05", "--eps", "0",
                 "--h-mode", "fixed", "--out", str(out), "--quiet"]) == 0
    ds = xr.open_dataset(out, engine="scipy")
    assert ds.attrs["param_eps"] == 0.0 and ds.attrs["param_h_mode"] == "fixed"
    ds.close()


@pytest.mark.parametrize("scene,kw,needle", [
    ("expansion_1d", dict(dp=-0.1), "-0.1"),
    ("disk", dict(radius=-1.0), "-1.0"),
    ("disk", dict(grid=0), "0"),
    ("lattice_mode", dict(lattice="bcc"), "bcc"),
    ("lattice_mode", dict(mode="0"), "0"),
    ("lattice_mode", dict(cells=3), "cells=3"),
    ("expansion_1d", dict(spacing=0.1), "spacing"),
    ("disk", dict(dt=1.0), "dt=1.0"),                  # above the CFL bound
    # shared fields are checked by one rule in every scene
    ("lattice_mode", dict(positive_term="no"), "positive_term.*'no'"),
    ("disk", dict(integrator="euler"), "euler"),
    ("expansion_1d", dict(kernel="box"), "box"),
    ("expansion_1d", dict(rng_seed=-1), "rng_seed"),
    ("expansion_1d", dict(h_mode="adaptive"), "adaptive"),
    ("expansion_1d", dict(h_mode="grad_h"), "density='continuity'"),
    ("expansion_1d", dict(dp_follows_h="yes"), "dp_follows_h.*'yes'"),
    ("lattice_mode", dict(h_mode="global"), "global"),
    ("lattice_mode", dict(h_mode="grad_h", density="continuity"), "density='continuity'"),
])
def test_bad_parameters_rejected(scene, kw, needle):
    with pytest.raises(ValueError, match=needle.replace("(", r"\(")):
        simulate.run(scene, progress=False, **kw)


def test_unknown_scene_and_term_rejected():
    with pytest.raises(ValueError, match="'box'"):
        simulate.run("box")
    with pytest.raises(ValueError, match="'gravity'"):
        get_term("gravity")
    with pytest.raises(ValueError, match="alpa"):
        get_term("viscosity", alpa=1.0)


@dataclass(frozen=True)
class _PoisonAfter(Term):
    """A test term that puts a NaN into the acceleration of particle 3 after t_bad."""

    t_bad: float = 0.05
    stage = "body"
    name = "poison"

    def __call__(self, ctx):
        a = np.zeros_like(ctx.state.v)
        if ctx.state.t > self.t_bad:
            a[3, 0] = np.nan
        ctx.add_rate("v", a)


def test_nan_stops_run_with_message_and_saves_last_good_state():
    s = State({"x": np.arange(10.0)[:, None], "v": np.zeros((10, 1)), "rho": np.ones(10),
               "m": np.ones(10), "h": np.full(10, 1.3)})
    model = Model(kernel="cubic_spline", dim=1,
                  terms=(ContinuityDensity(), EquationOfState(), _PoisonAfter()))
    with pytest.raises(SimulationError, match="particle 3") as err:
        integrate(model, s, dt=0.01, steps=100, progress=False)
    ds = err.value.dataset
    assert ds.attrs["status"].startswith("stopped")
    assert np.all(np.isfinite(ds.x.isel(time=-1).values))
    assert 0.04 < float(ds.time[-1]) <= 0.06


def test_body_force_free_fall_is_exact_and_xsph_keeps_uniform_motion():
    """Particles far apart under g only: leapfrog (A4–A8) is exact for constant
    force, x = x0 + v0 t + g t²/2.  XSPH (4.14) leaves a uniform velocity unchanged."""
    from simulate.terms import XSPH, BodyForce
    x0 = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])       # close: XSPH sees neighbours
    v0 = np.tile([0.3, -0.1], (3, 1))
    s = State({"x": x0, "v": v0, "rho": np.ones(3), "m": np.ones(3), "h": np.full(3, 1.0)})
    model = Model(kernel="cubic_spline", dim=2, terms=(
        ContinuityDensity(), BodyForce(g=(0.0, -9.81)), XSPH(eps_x=0.5)))
    ds = integrate(model, s, dt=0.01, steps=100, progress=False)
    t = float(ds.time[-1])
    expect = x0 + v0 * t + 0.5 * np.array([0.0, -9.81]) * t**2
    np.testing.assert_allclose(ds.x.isel(time=-1).values, expect, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", list(dispersion.KERNELS))
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_fast_pair_kernel_equals_dispersion_kernel(name, dim):
    """The solver's piecewise-polynomial evaluation equals dispersion's kernel (the one
    definition) to 1e-12 of max|W| and max|dW|, and is zero beyond the support."""
    from simulate.kernel_eval import PairKernel
    k = dispersion.get_kernel(name)
    if dim not in k.dims:
        pytest.skip("no such form")
    pk = PairKernel(name, dim=dim)
    r = np.linspace(0, 1.2 * k.radius * 1.3, 3001)
    W, dW = pk(r, 1.3)
    We, dWe = k.W(r, 1.3, dim=dim), k.dW(r, 1.3, dim=dim)
    assert np.max(np.abs(W - We)) <= 1e-12 * np.max(np.abs(We))
    assert np.max(np.abs(dW - dWe)) <= 1e-12 * np.max(np.abs(dWe))
    assert np.all(W[r >= k.radius * 1.3] == 0)
