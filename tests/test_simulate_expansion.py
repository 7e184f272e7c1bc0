"""1D extreme expansion against the exact solution (4.2)–(4.4) of Monaghan (2000)."""
import numpy as np
import pytest

import simulate
from simulate.scenes.expansion_1d import exact_rho, exact_zeta


@pytest.fixture(scope="module")
def runs():
    out = {}
    for eps in (0.0, 0.2):
        for integ in ("leapfrog", "midpoint"):
            out[eps, integ] = simulate.run("expansion_1d", eps=eps, integrator=integ, t_end=5.0,
                                           progress=False)
    return out


def _central_density_error(ds, t_max):
    t = ds.step_time.values
    sel = t <= t_max + 1e-9
    return np.abs(ds.rho_centre.values[sel] / exact_rho(t[sel]) - 1)


def test_velocity_within_2_percent_away_from_boundaries(runs):
    """ε = 0.2, t = 2.26: |v − ζ(t)x| / |ζ(t)x| < 2e-4 for 0.5 < |x₀| < 6 (the paper
    asks for 2 %; measured 5e-5; the ends at ±10 carry the free-boundary disturbance,
    physical for a finite slab)."""
    ds = runs[0.2, "leapfrog"]
    s = ds.sel(time=2.26)
    x0 = ds.x0.values
    sel = (np.abs(x0) > 0.5) & (np.abs(x0) < 6)
    v_ex = exact_zeta(2.26) * s.x.values[sel]
    assert np.max(np.abs(s.v.values[sel] - v_ex) / np.abs(v_ex)) < 2e-4


def test_central_density_close_to_exact_with_artificial_pressure(runs):
    """ε = 0.2: the central density stays within 6 % of (4.3) up to t = 5 (measured worst
    5.2 %, the continuity lattice-sum error of the cubic spline at h = 1.5Δp, 1.2 %
    per unit of ln(1 + t), plus viscosity)."""
    err = _central_density_error(runs[0.2, "leapfrog"], 5.0)
    assert err.max() < 0.06


def test_without_artificial_pressure_the_density_leaves_the_exact_value(runs):
    """ε = 0: close to (4.3) up to t = 3 (< 4 %), then clumping: > 50 % off by t = 5."""
    ds = runs[0.0, "leapfrog"]
    assert _central_density_error(ds, 3.0).max() < 0.04
    assert _central_density_error(ds, 5.0).max() > 0.5


def test_clumping_only_without_artificial_pressure(runs):
    """At t = 5 most interior gaps are below half the mean spacing for ε = 0, none for 0.2."""
    def frac(ds):
        s = ds.sel(time=5.0)
        xs = np.sort(s.x.values[np.abs(ds.x0.values) < 6])
        gaps = np.diff(xs)
        return np.mean(gaps < 0.5 * gaps.mean())
    assert frac(runs[0.0, "leapfrog"]) > 0.3
    assert frac(runs[0.2, "leapfrog"]) == 0.0


def test_integrators_agree_within_one_percent(runs):
    """ε = 0.2: leapfrog and midpoint agree within 1 % (velocity at t = 2.26, central
    density up to t = 5), as the paper reports."""
    a, b = runs[0.2, "leapfrog"], runs[0.2, "midpoint"]
    va, vb = a.v.sel(time=2.26).values, b.v.sel(time=2.26).values
    sel = np.abs(a.x0.values) < 9
    assert np.max(np.abs(va - vb)[sel]) / np.max(np.abs(va[sel])) < 0.01
    for T in (2.26, 2.94, 4.0, 5.0):
        ra = float(a.rho.sel(time=T).values[a.attrs["centre_particle"]])
        rb = float(b.rho.sel(time=T).values[b.attrs["centre_particle"]])
        assert abs(ra / rb - 1) < 0.01


def test_linear_momentum_conserved_to_round_off(runs):
    ds = runs[0.0, "leapfrog"]
    p_scale = float(np.sum(ds.attrs["param_rho0"] * ds.attrs["param_dp"]
                           * np.abs(ds.v.isel(time=0).values)))
    assert np.max(np.abs(ds.momentum.values)) < 1e-13 * p_scale


def test_expansion_error_falls_at_second_order_in_dt():
    """Central-density error at t = 2 vs dt: fitted order 2 ± 0.2.

    At h/Δp = 2 the cubic-spline lattice sums are exact (partition of unity), so
    with no seed the interior error is the time discretisation alone.  (At fixed
    h/Δp the interior of this self-similar flow has a resolution-independent
    error; refining Δp at fixed h makes it vanish at integer h/Δp — no power law.)
    """
    dts = np.array([0.04, 0.02, 0.01])
    errs = []
    for dt in dts:
        ds = simulate.run("expansion_1d", dp=0.075, h_over_dp=2.0, half_length=5.0, t_end=2.0,
                          dt=dt, seed=0.0, snapshot_dt=1.0, progress=False)
        sel = np.abs(ds.x0.values) < 1
        errs.append(np.max(np.abs(ds.rho.isel(time=-1).values[sel] / exact_rho(2.0) - 1)))
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 1.8 < order < 2.2, (errs, order)


def test_expansion_error_falls_at_fourth_order_in_dp_at_fixed_h():
    """Central-density error at t = 1 for Δp → 0 at fixed h = 0.15 (h/Δp = 1.5, 2.5,
    3.5, 4.5; half-integer ratios, because at integer ratios the cubic-spline lattice
    sums are exact): fitted order 4 ± 0.5 (measured 3.9), dt = 0.005 so the O(dt²)
    part (~3e-6) stays below the smallest spatial error (1.4e-4)."""
    ratios = np.array([1.5, 2.5, 3.5, 4.5])
    errs = []
    for hr in ratios:
        ds = simulate.run("expansion_1d", dp=0.15 / hr, h_over_dp=hr, half_length=3.0,
                          t_end=1.0, dt=0.005, seed=0.0, snapshot_dt=1.0, progress=False)
        sel = np.abs(ds.x0.values) < 0.5
        errs.append(np.max(np.abs(ds.rho.isel(time=-1).values[sel] / exact_rho(1.0) - 1)))
    order = np.polyfit(np.log(0.15 / ratios), np.log(errs), 1)[0]
    assert 3.5 < order < 4.5, (errs, order)


def test_one_evaluation_leapfrog_agrees_with_the_strict_leapfrog(runs):
    """leapfrog1 (rates reused, one evaluation per step) within 0.1 % of leapfrog for
    the central density of the ε = 0.2 expansion up to t = 5."""
    b = simulate.run("expansion_1d", eps=0.2, integrator="leapfrog1", t_end=5.0, progress=False)
    a = runs[0.2, "leapfrog"]
    c = a.attrs["centre_particle"]
    for T in (2.26, 4.0, 5.0):
        assert abs(float(b.rho.sel(time=T)[c]) / float(a.rho.sel(time=T)[c]) - 1) < 1e-3
