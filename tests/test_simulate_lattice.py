"""The lattice-mode scene measures ω² of the integrated equations against dispersion."""
import numpy as np
import pytest

import simulate
from simulate.scenes import lattice_mode as lm


def _run(**kw):
    kw.setdefault("periods", 1.0)
    kw.setdefault("cells", 12)
    kw.setdefault("mode", "3")
    return simulate.run("lattice_mode", progress=False, **kw)


@pytest.mark.parametrize("kw", [
    dict(),                                              # square, longitudinal, stable
    dict(branch="transverse"),                           # square, transverse, unstable
    dict(lattice="hexagonal", mode="2,2"),
    dict(lattice="chain", cells=24, mode="5"),
    dict(lattice="cubic", cells=6, mode="1,1,0", steps_per_period=100),
])
def test_measured_omega2_matches_full_D(kw):
    """Measured ω² agrees with the full D(k) (local R) to 2e-3 relative at 200 steps
    per period (the leapfrog's O(dt²) error is ~1e-4 there)."""
    ds = _run(**kw)
    a = ds.attrs
    assert a["fit_residual"] < 1e-3
    pred = a["omega2_full_local"]
    assert abs(a["omega2_measured"] - pred) <= 2e-3 * abs(pred), (a["omega2_measured"], pred)
    # the fit starts from the prediction; the finite-difference estimate does not
    assert abs(a["omega2_measured_fd"] - pred) <= 2e-3 * abs(pred), (a["omega2_measured_fd"], pred)


def test_paper_formula_differs_from_the_integrated_equations():
    """Square lattice, k = 2π·3/12 along x, ρ̄ = 0.95: the printed (3.12) (Laplacian
    sums) misses the measured longitudinal ω² by more than 1 %; the k̂·D·k̂ form
    does not."""
    a = _run().attrs
    assert abs(a["omega2_paper"] / a["omega2_measured"] - 1) > 0.01
    assert abs(a["omega2_longitudinal"] / a["omega2_measured"] - 1) < 2e-3


def test_omega2_error_is_second_order_in_dt():
    """Order of |ω²_measured − ω²_full| in dt fitted over four step sizes: 2 ± 0.1."""
    spps = (25, 50, 100, 200)
    errs = []
    for spp in spps:
        a = _run(steps_per_period=spp, periods=2.0).attrs
        errs.append(abs(a["omega2_measured"] - a["omega2_full_local"]))
    order = np.polyfit(np.log(1.0 / np.array(spps)), np.log(errs), 1)[0]
    assert order == pytest.approx(2.0, abs=0.1), (order, errs)


def test_energy_budget_of_inviscid_mode_with_frozen_R():
    """With R frozen the pair forces derive from a potential: kinetic + internal
    (∫P/ρ² dρ) + artificial-pressure potential is conserved to 1e-3 of the mode's
    kinetic energy; linear momentum to round-off."""
    ds = _run(eps=0.3, local_R=False, branch="longitudinal", periods=2.0)
    assert ds.attrs["energy_drift_relative"] < 1e-3
    # round-off scale: N m |P̄/ρ̄²| max|∇W| t_end (the size of the cancelling pair forces)
    from dispersion import get_eos, get_kernel
    P = float(get_eos("tait").pressure(0.95))
    gmax = float(np.max(np.abs(get_kernel("cubic_spline").dW(np.linspace(0, 2.6, 200), 1.3,
                                                              dim=2))))
    p_scale = ds.sizes["particle"] * ds.attrs["mass"] * abs(P) / 0.95**2 * gmax * ds.attrs["t_end"]
    assert np.max(np.abs(ds.momentum.values)) < 1e-13 * p_scale


def test_local_R_feedback_is_what_the_algorithm_integrates():
    """ε = 0.3, longitudinal, ρ̄ = 0.95: R from the local pressure (the algorithm, 2.8)
    lowers ω² by ~17 % against R frozen; the solver follows the matching full D(k) in
    each case to 2e-3, and the two predictions differ by far more than that."""
    loc = _run(eps=0.3, local_R=True, periods=2.0).attrs
    fro = _run(eps=0.3, local_R=False, periods=2.0).attrs
    assert abs(loc["omega2_full_local"] / loc["omega2_full_frozen"] - 1) > 0.1
    assert abs(loc["omega2_measured"] / loc["omega2_full_local"] - 1) < 2e-3
    assert abs(fro["omega2_measured"] / fro["omega2_full_frozen"] - 1) < 2e-3


def test_energy_budget_with_local_R_closes_with_the_work_of_the_AP_forces():
    """With R from the local pressure the AP force has no potential (the frozen-R
    potential drifts by tens of % of the mode energy), but kinetic + internal − ∫(work
    rate of the AP forces) dt closes to 1e-3 of the mode's kinetic energy (O(dt²))."""
    a = _run(eps=0.3, local_R=True, periods=2.0).attrs
    assert a["energy_budget_relative"] < 1e-3
    assert a["energy_drift_relative"] > 0.05


def test_one_evaluation_leapfrog_is_the_leapfrog_when_rates_depend_on_positions_only():
    """Summation density, no viscosity: reusing the corrector-stage rates (leapfrog1)
    gives the same trajectory as re-evaluating them (leapfrog) to round-off."""
    a = _run(integrator="leapfrog")
    b = _run(integrator="leapfrog1")
    np.testing.assert_allclose(b.mode_amplitude.values, a.mode_amplitude.values, rtol=1e-9,
                               atol=1e-9 * float(np.max(np.abs(a.mode_amplitude.values))))


# --------------------------------------------------------------------------------------
# box size, time step, run length (the needs studies/cross_check.py reported)
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("lattice,kernel,h,smaller", [
    ("square", "quintic", 1.3, 1),
    ("hexagonal", "quintic", 1.5, 2),                    # hexagonal boxes are even
    ("chain", "wendland_c2", 1.5, 1),
    ("cubic", "cubic_spline", 1.3, 1),
])
def test_box_check_is_the_solvers_search_radius_with_the_skin(lattice, kernel, h, smaller):
    """At min_cells the scene's Model searches exactly attrs['search_radius'] (support
    + Verlet skin) and the box exceeds twice it; one box smaller is rejected by build
    (before any dispersion or neighbour work) with cells, h_over_dp and the minimum
    named, and the neighbour search itself would have failed on that box."""
    from simulate.neighbours import find_pairs
    from simulate.scenes import lattice_mode as lm
    c = lm.min_cells(lattice, kernel, h)
    p = simulate.make_params(lm, lattice=lattice, kernel=kernel, h_over_dp=h, cells=c, mode="1")
    built = lm.build(p)
    built.model.rates(built.state)
    r = built.model.neighbour_list.radius
    assert r == built.attrs["search_radius"] == built.model.search_radius(h)
    assert r > dispersion_radius(kernel) * h * 1.049          # the skin is in it
    assert 2 * r < min(built.state.box)
    small = c - smaller
    with pytest.raises(ValueError, match=rf"cells={small}\b.*h_over_dp={h}.*cells >= {c}\b"):
        lm.build(simulate.make_params(lm, lattice=lattice, kernel=kernel, h_over_dp=h,
                                      cells=small, mode="1"))
    x, box = lm.lattice_positions(lattice, small)
    with pytest.raises(ValueError, match="minimum image would be ambiguous"):
        find_pairs(x, r, box=box)


def dispersion_radius(kernel):
    from dispersion import get_kernel
    return get_kernel(kernel).radius


def test_quintic_box_of_8_fails_up_front():
    """The reported case: quintic, h/Δp = 1.3, cells = 8 (support 3.9, search 4.095)."""
    with pytest.raises(ValueError, match=r"cells=8 .*h_over_dp=1.3.*cells >= 9"):
        simulate.run("lattice_mode", kernel="quintic", h_over_dp=1.3, cells=8, progress=False)


@pytest.mark.parametrize("lattice,cells", [("chain", 12), ("square", 6), ("hexagonal", 6),
                                           ("cubic", 4)])
def test_commensurate_kvectors_are_every_plane_wave_of_the_box_once(lattice, cells):
    """With k = 0 added they are N distinct plane waves on the lattice sites:
    Σ_a exp(i (k − k')·r_a) = N δ_kk' (orthogonal, so none repeats modulo G)."""
    from simulate.scenes.lattice_mode import commensurate_kvectors, lattice_positions
    r0, _ = lattice_positions(lattice, cells)
    kv = np.vstack([np.zeros((1, r0.shape[1])), commensurate_kvectors(lattice, cells)])
    assert kv.shape[0] == r0.shape[0]
    F = np.exp(1j * r0 @ kv.T)
    np.testing.assert_allclose(F.conj().T @ F, r0.shape[0] * np.eye(kv.shape[0]), atol=1e-9)


@pytest.mark.parametrize("kw", [
    dict(lattice="chain", cells=16, eps=0.0),
    dict(lattice="square", cells=8, eps=0.2),
    dict(lattice="hexagonal", cells=8, eps=0.0, local_R=False),
])
def test_lattice_extremes_equal_a_loop_over_k(kw):
    """The vectorised (|k|, direction)-grid gather gives the same ω_max, γ_max and
    max|ω²| as dispersion.modes called wavevector by wavevector, to 1e-12."""
    import dispersion
    from simulate.scenes import lattice_mode as lm
    p = simulate.make_params(lm, **kw)
    mass = dispersion.summation_mass(kernel=p.kernel, lattice=p.lattice,
                                     h_over_dp=p.h_over_dp, rho_ratio=p.rho_ratio)
    w_max, g_max, scale = lm.lattice_extremes(p, mass=mass)
    w2 = []
    for kv in lm.commensurate_kvectors(p.lattice, p.cells):
        kk = float(np.linalg.norm(kv))
        d = (0.0 if kv[0] > 0 else np.pi) if kv.size == 1 else float(np.arctan2(kv[1], kv[0]))
        m = dispersion.modes(kk, kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp,
                             n=p.n, eps=p.eps, rho_ratio=p.rho_ratio, direction=d,
                             gamma=p.gamma, mass=mass, local_R=p.local_R)
        w2.extend(np.asarray(m.omega2.values, complex).ravel())
    w2 = np.array(w2)
    assert g_max > 0                                   # these lattices have growing modes
    np.testing.assert_allclose(w_max, np.sqrt(w2.real.max()), rtol=1e-12)
    np.testing.assert_allclose(g_max, np.max(np.abs(np.sqrt(w2).imag)), rtol=1e-12)
    np.testing.assert_allclose(scale, np.max(np.abs(w2)), rtol=1e-12)


_SLOW = dict(lattice="chain", cells=32, mode="1", eps=0.0, periods=1.0, steps_per_period=10)


def test_slow_mode_step_is_bounded_by_the_fastest_mode():
    """Chain, k = 2π/32 (T ≈ 37): T/10 = 3.7 is above the CFL bound h/c̄ = 1.52 of the
    lattice (the solver refuses it); the default dt_max = 0.5 min(2/ω_max, h/c̄) bounds
    the step, the steps are equal, and ω² matches the full D(k)'s leapfrog orbit to 1e-4."""
    with pytest.raises(ValueError, match="CFL bound"):
        _run(**_SLOW, dt_max=10.0)                     # T/steps_per_period alone
    ds = _run(**_SLOW)
    a = ds.attrs
    c_bar = 0.95 ** 3                                  # Tait γ = 7: c = ρ̄^((γ−1)/2)
    bound = 0.5 * min(2 / a["omega_max_lattice"], 1.3 / c_bar)
    assert a["dt_max"] == pytest.approx(bound, rel=1e-12)
    assert a["dt_limited"] == 1 and a["dt"] <= a["dt_max"] * (1 + 1e-9)
    assert a["mode_time"] / 10 > a["dt_max"]
    steps = np.diff(ds.step_time.values)
    np.testing.assert_allclose(steps, a["dt"], rtol=1e-9)
    assert int(a["steps_done"]) * a["dt"] == pytest.approx(a["t_end"], rel=1e-12)
    # ω dt = 0.13: the leapfrog orbit has ω_fit = (2/dt) arcsin(ω dt/2), 1.4e-3 above ω²
    w, dt = np.sqrt(a["omega2_full_local"]), a["dt"]
    leap = (2 / dt * np.arcsin(w * dt / 2)) ** 2
    assert abs(a["omega2_measured"] / leap - 1) < 1e-4
    b = _run(**_SLOW, dt_max=0.2).attrs                # an explicit bound is obeyed
    assert b["dt"] <= 0.2 * (1 + 1e-9) and b["dt_max"] == 0.2


def test_t_end_overrides_periods_in_whole_equal_steps():
    a = _run(periods=5.0, t_end=3.0)
    assert a.attrs["t_end"] == pytest.approx(3.0, rel=1e-12)
    assert a.attrs["t_end_requested"] == 3.0 and a.attrs["run_capped"] == 0
    assert a.attrs["dt"] <= a.attrs["mode_time"] / 200 * (1 + 1e-9)
    np.testing.assert_allclose(np.diff(a.step_time.values), a.attrs["dt"], rtol=1e-9)
    assert np.isfinite(a.attrs["omega2_measured_fd"])


_NULL = dict(lattice="chain", kernel="wendland_c2", h_over_dp=1.5, eps=0.0, cells=16, mode="8")


def test_null_mode_needs_t_end_and_then_runs():
    """Chain, Wendland C2, h/Δp = 1.5, ε = 0, k = π: ω² ≈ 1e-33.  Without t_end build
    raises (no period to count); with t_end it runs at dt_max and the mode stays put
    (finite-difference ω² ~ 0 to 1e-5)."""
    with pytest.raises(ValueError, match=r"null mode.*give t_end"):
        _run(**_NULL)
    ds = _run(**_NULL, t_end=5.0)
    a = ds.attrs
    assert abs(a["omega2_full_local"]) < 1e-20
    assert a["t_end"] == pytest.approx(5.0, rel=1e-12) and a["dt"] <= a["dt_max"]
    assert np.isinf(a["mode_time"]) and a["periods_run"] == 0.0
    assert abs(a["omega2_measured_fd"]) < 1e-5
    assert a["status"] == "ok"


_CAP = dict(lattice="chain", cells=32, mode="1", kernel="cubic_spline", h_over_dp=1.0,
            eps=0.0, periods=2.0)


def test_run_is_capped_at_max_efold_of_the_fastest_growing_mode():
    """Chain, cubic spline, h/Δp = 1.0, ε = 0: two periods of k = 2π/32 (75 Δp/c₀)
    are 45 e-foldings of the fastest-growing lattice mode (γ_max = 0.60).  Uncapped,
    round-off-seeded modes swamp the 1e-5 mode (the fit misses ω² by > 50 %); capped
    at 12 e-foldings (with a warning, recorded in attrs) the fit matches the full
    D(k) to 1e-3."""
    from simulate.scenes.lattice_mode import RunCappedWarning
    with pytest.warns(RunCappedWarning, match="max_efold=12"):
        ds = _run(**_CAP)
    a = ds.attrs
    g = a["growth_max_lattice"]
    assert a["run_capped"] == 1 and a["max_efold"] == 12.0
    assert a["t_cap"] == pytest.approx(12.0 / g, rel=1e-12)
    assert a["t_cap"] - a["dt"] < a["t_end"] <= a["t_cap"]
    assert a["t_end_requested"] == pytest.approx(2 * a["mode_time"], rel=1e-12)
    assert a["dt"] == pytest.approx(a["mode_time"] / 200, rel=1e-12)   # step unchanged
    assert abs(a["omega2_measured"] / a["omega2_full_local"] - 1) < 1e-3
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", RunCappedWarning)
        b = _run(**_CAP, max_efold=float("inf")).attrs
    assert b["run_capped"] == 0 and b["t_end"] == pytest.approx(b["t_end_requested"])
    assert abs(b["omega2_measured"] / b["omega2_full_local"] - 1) > 0.5


def test_command_line_takes_the_optional_run_options(tmp_path):
    import xarray as xr

    from simulate.__main__ import main
    out = tmp_path / "m.nc"
    assert main(["lattice_mode", "--cells", "8", "--mode", "1", "--t-end", "0.5",
                 "--dt-max", "0.1", "--max-efold", "inf", "--out", str(out), "--quiet"]) == 0
    with xr.open_dataset(out, engine="scipy") as ds:
        assert ds.attrs["param_t_end"] == 0.5 and ds.attrs["param_dt_max"] == 0.1
        assert ds.attrs["t_end"] == pytest.approx(0.5) and ds.attrs["dt"] <= 0.1
        assert ds.attrs["param_max_efold"] == np.inf


# ------------------------------------------------------- one scene for any material
@pytest.mark.parametrize("density", ["summation", "continuity"])
def test_fluid_lattice_mode_with_xsph_follows_the_engine(density):
    """XSPH (4.14) on a fluid lattice: the seeded mode (x = r̄ + X(ξ̃), the solver's own
    XSPH sum) oscillates at the engine's XSPH ω² within 0.5 % (leapfrog O(dt²) at 100 steps
    a period), while the ω² without XSPH is 21 % (summation) and 4 % (continuity) away — so
    the measurement tells them apart."""
    import simulate
    kw = dict(cells=10, mode="2,1", eps=0.2, periods=1.0, steps_per_period=100,
              density=density)
    a = simulate.run("lattice_mode", progress=False, xsph=0.5, **kw).attrs
    plain = lm.plan(lm.Params(**kw))["omega2"].real
    assert abs(a["omega2_measured"] / a["omega2_predicted"] - 1) < 5e-3
    assert abs(plain / a["omega2_predicted"] - 1) > 0.03
    assert a["solid"] == 0 and a["density_rule"] == density


def test_elastic_lattice_mode_is_lattice_mode_with_the_solid_defaults():
    """The elastic scene is a preset of the one scene: the same run bit for bit."""
    import dataclasses

    import simulate
    from simulate.scenes import elastic_lattice_mode as elm
    p = elm.Params(cells=10, mode="1,1", eps=0.2, stress="0.01,0.005,-0.01", periods=0.2,
                   steps_per_period=40)
    a = simulate.run("elastic_lattice_mode", progress=False, **dataclasses.asdict(p))
    b = simulate.run("lattice_mode", progress=False, **dataclasses.asdict(p))
    np.testing.assert_array_equal(a.x.values, b.x.values)
    np.testing.assert_array_equal(a.S.values, b.S.values)
    assert a.attrs["solid"] == 1 and a.attrs["density_rule"] == "continuity"
    assert a.attrs["positive_term_used"] == 0


def test_preset_rejects_an_unknown_field_and_the_cli_reads_an_unset_flag():
    from simulate.__main__ import build_parser
    from simulate.scenes import preset
    with pytest.raises(ValueError, match="no field"):
        preset(lm.Params, viscosity=1.0)
    args = build_parser("lattice_mode").parse_args(["--positive-term", "false"])
    assert args.positive_term is False
    assert build_parser("lattice_mode").parse_args([]).positive_term is None


def test_a_solid_refuses_what_it_does_not_integrate():
    """One line naming the option: leapfrog1 with a stress rate, h modes for a solid."""
    with pytest.raises(ValueError, match="leapfrog1"):
        lm.validate(lm.Params(mu=0.22, eos="linear", integrator="leapfrog1"))
    with pytest.raises(ValueError, match="h_mode='variable'"):
        lm.validate(lm.Params(mu=0.22, eos="linear", h_mode="variable"))
    with pytest.raises(ValueError, match="positive_term=True"):
        lm.validate(lm.Params(mu=0.22, eos="linear", positive_term=True))
