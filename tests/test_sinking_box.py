"""Boundary and rigid-body families and the sinking-box scene.

* the compiled boundary force and body sums equal the numpy oracle (tests/sph_oracle.py)
  to 1e-12 of the force scale (the model-level comparison of the scene's smoke states
  is in tests/test_simulate_compiled.py);
* a box in the empty tank falls at g (to 1e-9 m) until the floor's force range 2h, then
  stays above the floor, its energy conserved;
* a box placed at the height where the floor's force carries its weight (computed here
  from the force law, independently of the loop) stays there;
* the tank at rest: the layer-mean pressure follows ρ₀g(H − y) and the particles settle
  (slow);
* the closed system: fluid mass and particle count, momentum
  Σ m v(t) − Σ m v(0) = ∫ (Σ m g + F_wall) dt (the fixed walls' reaction; box free) and
  the energy budget E_kin + E_g + E_int − W_bnd − W_visc − W_ap at stated tolerances.
"""
import numpy as np
import pytest
import sph_oracle
from scipy.optimize import brentq

import simulate
from simulate.scenes import sinking_box as sb
from simulate.terms.boundary import boundary_force
from simulate.terms.rigid import body_sums


def _random_config(seed=0, n=300):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, (n, 2))
    kind = rng.integers(0, 3, n)
    nrm = rng.normal(size=(n, 2))
    nrm /= np.hypot(nrm[:, 0], nrm[:, 1])[:, None]
    m = rng.uniform(0.5, 2.0, n)
    v = rng.normal(size=(n, 2))
    h = np.full(n, 0.08)
    i, j = np.triu_indices(n, 1)
    r = np.hypot(*(x[i] - x[j]).T)
    sel = r < 0.16
    role = np.zeros((3, 3), np.int64)
    role[0, 1], role[1, 0] = 1, 2          # fluid (0) - wall (1)
    role[0, 2], role[2, 0] = 1, 2          # fluid - box (2)
    role[2, 1], role[1, 2] = 1, 2          # box - wall
    react = np.array([False, False, True])
    return m, x, v, i[sel], j[sel], h, nrm, kind, role, react


def test_boundary_force_equals_oracle():
    m, x, v, i, j, h, nrm, kind, role, react = _random_config()
    kw = dict(beta=0.7, spacing=0.03, reach=2.0)
    a1, P1, F1 = boundary_force(m, x, v, np.zeros(2), i, j, h, nrm, kind, role, react, **kw)
    a2, P2, F2 = sph_oracle.boundary_force(m, x, v, np.zeros(2), i, j, h, nrm, kind, role,
                                           react, **kw)
    scale = np.max(np.abs(a2))
    assert scale > 0 and np.count_nonzero(a2) > 50            # many live pairs
    np.testing.assert_allclose(a1, a2, rtol=0, atol=1e-12 * scale)
    assert abs(P1 - P2) <= 1e-12 * np.sum(np.abs(m[:, None] * a2 * v))
    np.testing.assert_allclose(F1, F2, rtol=0, atol=1e-12 * np.sum(m[:, None] * np.abs(a2)))


def test_body_sums_equals_oracle():
    rng = np.random.default_rng(1)
    n = 500
    body = rng.integers(-1, 3, n)
    m, a, x = rng.uniform(1, 2, n), rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    bx = rng.normal(size=(3, 2))
    F1, t1 = body_sums(body, m, a, x, bx, 3)
    F2, t2 = sph_oracle.body_sums(body, m, a, x, bx, 3)
    np.testing.assert_allclose(F1, F2, rtol=0, atol=1e-12 * np.sum(m))
    np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-12 * np.sum(m) * 4)


def test_reaction_is_newtons_third_law():
    """Fluid + box: the summed force on moving particles and reactive boundaries equals
    minus the force on the fixed walls (F_wall), so momentum changes only through it."""
    m, x, v, i, j, h, nrm, kind, role, react = _random_config(seed=3)
    acc, _, F = boundary_force(m, x, v, np.zeros(2), i, j, h, nrm, kind, role, react,
                               beta=0.7, spacing=0.03, reach=2.0)
    total = np.sum(m[:, None] * acc, axis=0)
    np.testing.assert_allclose(total + F, 0.0, atol=1e-12 * np.sum(m[:, None] * np.abs(acc)))


EMPTY = dict(water=False, dp=0.04, slide="free", wall_beta=0.02, box_x0=0.4, box_width=0.2, box_height=0.2)


def test_box_falls_at_g_in_the_empty_tank_until_the_floor():
    y0 = 0.3
    ds = simulate.run("sinking_box", **EMPTY, box_y0=y0, t_end=0.3, snapshot_dt=0.05,
                      progress=False)
    h = ds.attrs["param_h_over_dp"] * ds.attrs["dp"]
    t, yc = ds.step_time.values, ds.box_y.values
    bottom = yc - 0.1
    free = bottom > 2 * h + 1e-9                      # beyond the floor's force range
    t_contact = np.sqrt(2 * (y0 - 2 * h) / 9.81)
    assert free[t < t_contact - 1e-3].all() and not free[-1]
    np.testing.assert_allclose(bottom[free], y0 - 0.5 * 9.81 * t[free] ** 2, rtol=0, atol=1e-9)
    assert np.min(bottom) > 0.0                       # never through the floor
    assert np.max(np.abs(ds.box_angle.values)) < 1e-9   # symmetric landing: no rotation
    E = ds.E_budget.values                            # elastic contact: energy kept
    assert np.max(np.abs(E - E[0])) < 1e-3 * 20.0 * 9.81 * y0


def _rest_height(p):
    """Height ψ of the box bottom where the floor force carries the weight:
    Σ_k m_k Γ(ψ + y_k) = M g over the box particles (offsets y_k above the bottom; the hats
    χ along the floor sum to one), Γ = (β/ψ) G(ψ/h) (Monaghan & Kos) written out here."""
    built = sb.build(p)
    s = built.state
    box = np.asarray(s.kind) == 2
    yb = s.x[box, 1] - s.x[box, 1].min()
    m_k = s.m[box]
    h = p.h_over_dp * p.dp
    beta = p.wall_beta * p.c0**2

    def Gam(y):
        q = y / h
        G = np.where(q < 2 / 3, 2 / 3, np.where(q < 1, 2 * q - 1.5 * q * q,
                                                np.where(q < 2, 0.5 * (2 - q) ** 2, 0.0)))
        return beta / y * G

    return brentq(lambda psi: np.sum(m_k * Gam(psi + yb)) - p.box_mass * p.g,
                  1e-4 * h, 2 * h * (1 - 1e-9))


def test_box_at_rest_on_the_floor_stays():
    p = simulate.make_params("sinking_box", **EMPTY)
    psi = _rest_height(p)
    ds = simulate.run("sinking_box", **EMPTY, box_y0=psi, t_end=0.2, snapshot_dt=0.1,
                      progress=False)
    bottom = ds.box_y.values - 0.1
    assert np.max(np.abs(bottom - psi)) < 1e-9
    assert np.max(np.abs(ds.box_vy.values)) < 1e-7


def test_closed_system_mass_momentum_energy():
    """Box free (no guide) at x = 0.3 m, fluid, fixed walls, t = 0.1 s at dp = 0.04.
    Measured: momentum 2e-15 of the weight's impulse, energy 6e-5 of the drop in E_g."""
    ds = simulate.run("sinking_box", dp=0.04, slide="free", box_x0=0.3, t_end=0.1,
                      snapshot_dt=0.05, progress=False)
    nf = ds.attrs["n_fluid"]
    kind = ds.kind.values
    assert np.all(np.isin(kind[:, :nf], (0, 3)))      # fluid or lost, nothing vanishes
    assert ds.attrs["n_lost"] == int(np.sum(kind[-1, :nf] == 3))
    m = ds.m.values
    M_tot = np.sum(m[np.concatenate([kind[0, :nf] >= 0, np.zeros(len(m) - nf, bool)])]) \
        + float(ds.body_m.values[0])
    t = ds.step_time.values
    p = ds.momentum.values
    Fw = np.stack([ds.F_wall_x.values, ds.F_wall_y.values], axis=1)
    ext = -Fw + np.array([0.0, -9.81 * M_tot])      # F_wall is the force on the walls
    dt = np.diff(t)[:, None]
    impulse = np.concatenate([np.zeros((1, 2)), np.cumsum(0.5 * dt * (ext[1:] + ext[:-1]),
                                                          axis=0)])
    scale = 9.81 * M_tot * t[-1]                      # the weight's impulse
    err = np.max(np.abs(p - p[0] - impulse)) / scale
    assert err < 1e-12, err
    E = ds.E_budget.values
    assert np.max(np.abs(E - E[0])) < 3e-4 * abs(ds.E_g.values[0] - ds.E_g.values[-1])
    assert abs(ds.box_angle.values[-1]) > 0                # it does rotate (free)


@pytest.mark.slow
def test_tank_at_rest_is_hydrostatic():
    """dp = 0.02 m, H = 0.2 m, L = 0.4 m, α = 0.1 (damps the start-up transient), 1 s.
    Stated tolerances (measured in brackets): layer-mean pressure (10 layers, t ≥ 0.6 s)
    within 0.07 ρ₀gH of ρ₀g(H − y) for the layers 2h away from the floor and the surface
    (0.06), within 0.15 ρ₀gH in the floor and surface layers, where the boundary force
    and the one-sided kernel sums meet (0.10); after 0.6 s the largest speed below
    0.25 m/s = 0.18 √(gH) (0.19, at the floor corner) and the mean speed below 0.06 m/s
    (0.05), down from 0.075 m/s at 0.2 s — the start-up transient decays (a 2 s run:
    mean 0.022, largest 0.075 m/s), it is not a steady drift."""
    ds = simulate.run("sinking_box", box=False, dp=0.02, tank_length=0.4, alpha=0.1,
                      t_end=1.0, snapshot_dt=0.1, progress=False)
    nf = ds.attrs["n_fluid"]
    late = ds.time.values >= 0.6
    x = ds.x.values[late][:, :nf]
    P = ds.P.values[late][:, :nf]
    v = ds.v.values[late][:, :nf]
    rho0g = 1000.0 * 9.81
    H = 0.2
    bins = np.linspace(0, H, 11)
    k = np.clip(np.digitize(x[..., 1].ravel(), bins) - 1, 0, 9)
    Pm = np.bincount(k, P.ravel(), 10) / np.bincount(k, minlength=10)
    ym = np.bincount(k, x[..., 1].ravel(), 10) / np.bincount(k, minlength=10)
    err = np.abs(Pm - rho0g * (H - ym)) / (rho0g * H)
    h = 1.3 * 0.02
    inner = (ym > 2 * h) & (ym < H - 2 * h)
    assert np.max(err[inner]) < 0.07, err
    assert np.max(err) < 0.15, err
    # the walls carry the water's weight: time mean of F_wall over t >= 0.6 s (the
    # acoustic start-up oscillates about it)
    late_steps = ds.step_time.values >= 0.6
    weight = 9.81 * np.sum(ds.m.values[:nf])
    np.testing.assert_allclose(np.mean(ds.F_wall_y.values[late_steps]), -weight, rtol=0.02)
    assert abs(np.mean(ds.F_wall_x.values[late_steps])) < 0.02 * weight
    speed = np.hypot(v[..., 0], v[..., 1])
    assert np.max(speed) < 0.25, np.max(speed)
    assert np.mean(speed, axis=1).max() < 0.06, np.mean(speed, axis=1)


def test_a_particle_leaving_the_tank_is_counted_and_named():
    """A surface particle shot upwards at 40 m/s leaves over the walls' top in ~10 ms:
    it becomes kind 'lost', is counted and named, and the run goes on."""
    from simulate.solver import integrate

    p = simulate.make_params("sinking_box", dp=0.04, t_end=0.03, snapshot_dt=0.01)
    built = sb.build(p)
    s = built.state
    nf = built.attrs["n_fluid"]
    top = int(np.argmax(s.x[:nf, 1] + 1e-3 * s.x[:nf, 0]))     # a top-layer particle
    v = s.v.copy()
    v[top] = (0.0, 40.0)
    ds = integrate(built.model, s.replace(v=v), diagnostics=built.diagnostics,
                   progress=False, **built.run)
    ds = built.finish(ds)
    assert ds.attrs["status"] == "ok"
    assert ds.attrs["lost_particles"] == str(top) and ds.attrs["n_lost"] == 1
    assert ds.n_lost.values[0] == 0 and ds.n_lost.values[-1] == 1
    t_lost = float(ds.t_lost.values[-1, top])
    assert 0.0 < t_lost < 0.03
    assert ds.x.values[-1, top, 1] > p.wall_height              # held where it was caught
    np.testing.assert_array_equal(ds.v.values[-1, top], 0.0)
