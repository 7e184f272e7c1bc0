"""The work–precision study's physics: observed orders of the solver against exact
answers (the 1D expansion (4.2)–(4.4), the engine's ω² of a lattice mode), error falling
with the work done, and the critical-ε search converging on its resolution settings.

Cost here is deterministic work (time steps, particle-steps, grid levels), never the
clock: speed is measured by the study and the benchmarks, not by tests."""
import numpy as np
import pytest

from studies.speed_vs_error import DEFAULTS, fit_order, jobs, main, run_job, to_dataset
from studies.speed_vs_error.run import fit_orders


def _series(problem, integrator, values, key):
    js = [j for j in jobs((problem,), (integrator,), **{key: values}) if not j.get("default")]
    return [run_job(**j) for j in js]


@pytest.mark.parametrize("integ", ["leapfrog", "leapfrog1", "midpoint"])
def test_expansion_dt_order_is_two_for_every_integrator(integ):
    """Central density at t = 2, h/Δp = 2 (no space error), dt 0.04, 0.02, 0.01: fitted
    order 2 ± 0.1 (measured 2.00 for each), the error falling at every halving by
    3.6–4.4 (the factor 4 of order 2)."""
    rows = _series("expansion_dt", integ, (0.04, 0.02, 0.01), "exp_dt")
    dt = np.array([r["dt"] for r in rows])
    err = np.array([r["error"] for r in rows])
    assert abs(fit_order(dt, err) - 2) < 0.1, err
    assert np.all((3.6 < err[:-1] / err[1:]) & (err[:-1] / err[1:] < 4.4)), err
    # more work, less error: particle-steps double at each halving
    work = np.array([r["particle_steps"] for r in rows])
    assert np.all(np.diff(work) > 0) and np.all(np.diff(err) < 0)
    # the velocity field is exact v = ζ(t)x to well below the density error
    assert max(r["error_velocity"] for r in rows) < 1e-3


def test_expansion_dp_order_at_fixed_h():
    """Δp → 0 at h = 0.15 (h/Δp = 1.5, 2.5, 3.5), dt = 0.005, t = 1: the spatial error
    of the central density falls at order 4 ± 0.5 (measured 3.9 over 1.5–4.5 in the
    study), the error monotone in the particle count."""
    rows = _series("expansion_dp", "leapfrog", (1.5, 2.5, 3.5), "exp_ratios")
    dp = np.array([r["dp"] for r in rows])
    err = np.array([r["error"] for r in rows])
    assert 3.5 < fit_order(dp, err) < 4.5, err
    assert np.all(np.diff(err) < 0) and np.all(np.diff([r["n_particles"] for r in rows]) > 0)


@pytest.mark.parametrize("integ", ["leapfrog", "midpoint"])
def test_lattice_omega2_dt_order_is_two(integ):
    """Square-lattice mode, 25, 50, 100 steps per period: |ω²_meas/ω²_engine − 1| falls at
    order 2 ± 0.1 (measured 2.01 leapfrog, 1.97 midpoint over 16–200), and at 100 steps
    per period it is below 2e-3 (leapfrog 1.3e-3, midpoint 5.2e-3 at 100 → within 6e-3)."""
    rows = _series("lattice", integ, (25, 50, 100), "lat_steps")
    dt = np.array([r["dt"] for r in rows])
    err = np.array([r["error"] for r in rows])
    assert abs(fit_order(dt, err) - 2) < 0.1, err
    assert np.all(np.diff(err) < 0)
    assert err[-1] < (2e-3 if integ == "leapfrog" else 6e-3), err


def test_critical_eps_grid_error_falls_and_refinement_converges():
    """One map point off the zone's symmetry points (cubic spline, h/Δp = 1.6, square,
    where ε_c ≈ 0.196 sits at |k| ≈ 2.43 inside the zone): the grid alone is a lower
    bound that rises monotonically to the reference as k_points doubles (4 → 32), and
    with 10 golden-section refinements 16 levels agree with the converged reference
    (128 levels, 30 refinements) to 2e-5."""
    setup = dict(kernel=("cubic_spline",), h_over_dp=(1.6,))
    js = jobs(("dispersion",), disp_k_points=(4, 8, 16, 32), disp_refine=(0,),
              disp_ref=dict(k_points=128, refine_iters=30), disp_setup=setup)
    js.append({**js[1], "refine_iters": 10, "k_points": 16})
    ds = to_dataset([run_job(**j) for j in js])
    eps = ds.eps_crit.values[:, 0, 0]
    ref, grid, refined = eps[0], eps[1:5], eps[5]
    assert np.all(np.diff(grid) >= 0) and np.all(grid <= ref + 1e-12), (grid, ref)
    assert abs(refined - ref) < 2e-5, (refined, ref)
    err = ds.error.values[1:5]
    assert np.all(np.diff(err) <= 0) and err[0] > 10 * err[-1]
    assert fit_orders(ds)["dispersion_k_points"] > 1.0


def test_bad_input_fails_before_any_work(capsys, monkeypatch, tmp_path):
    import studies.speed_vs_error.cli as cli

    monkeypatch.setattr(cli, "compute", lambda *a, **k: pytest.fail("work started"))
    for argv, word in ((["--integrators", "euler"], "euler"), (["--dt", "0.1", "0.05"], "--dt"),
                       (["--repeat", "0"], "--repeat"), (["--ratios", "0.4", "1", "2"], "0.5"),
                       (["--kernels", "nope"], "nope"), (["--problems", "disk"], "disk")):
        with pytest.raises(SystemExit) as e:
            main(argv + ["--out", str(tmp_path)])
        assert e.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, (argv, err)


def test_defaults_contain_the_engine_default_setting():
    """The default run marks the engine's default (64 levels, 20 refinements)."""
    assert 64 in DEFAULTS["disp_k_points"] and 20 in DEFAULTS["disp_refine"]
    assert sum(j.get("default", 0) for j in jobs(("dispersion",))) == 1
