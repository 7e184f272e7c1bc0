"""Cross-check: the dispersion model of the integrated equations matches the solver.

Physics asserted (tolerances stated in each test):

* the full D(k) with R linearised from the local pressure (``full_local``) matches the
  measured ω² within 1 % (or 1e-4 absolute where |ω²| < 0.01) on a representative
  subset, and to 1e-6 relative once the leapfrog's exact phase error is removed; the
  other models do not (so the subset distinguishes them);
* at ε just below the exact ε_c the critical mode grows, just above it does not;
* the leapfrog's error in ω² falls as dt² (fitted order 2 ± 0.1);
* a dask.distributed LocalCluster gives the same numbers as the local scheduler.
"""
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import simulate
from studies import cross_check as cc
from studies.cross_check.cases import SCENE_KEYS


@pytest.fixture(scope="module")
def quick():
    return cc.compute(cc.quick_table(), scheduler="sync", progress=False)


def test_full_local_describes_the_integrated_equations(quick):
    """Every case of the representative subset: |ω²_full_local − ω²_measured| ≤
    max(1 % |ω²|, 1e-4), and ≤ 1e-6 |ω²| + 1e-9 after removing the leapfrog phase error
    (4/dt²) sin²(ω dt/2) (the amplitude 1e-5 keeps nonlinear shifts ~1e-10)."""
    meas = quick.omega2_measured.values
    pred = quick.omega2_full_local.values
    tol = np.maximum(0.01 * np.abs(meas), 1e-4)
    assert np.all(np.abs(pred - meas) <= tol), (pred, meas)
    dt0 = quick.omega2_measured_dt0.values
    assert np.all(np.abs(dt0 - pred) <= 1e-6 * np.abs(pred) + 1e-9), (dt0 - pred) / pred
    # the subset spans growth, oscillation and |ω²| < 0.01 (the absolute floor)
    assert (meas < 0).any() and (meas > 0.01).any() and (np.abs(meas) < 0.01).any()
    assert np.all(quick.fit_residual.values < 1e-6)


def test_other_models_miss_somewhere(quick):
    """R frozen misses the paper's point (square, k = π/2 along x, ε = 0.2, ρ̄ = 0.95) by
    more than 5 %: the κ δρ term of the local R is not small there; the printed (3.12)
    (Laplacian sums) misses it too.  The one-branch models do not describe transverse
    modes at all (they are not compared there)."""
    sel = quick.where((quick.lattice == "square") & (quick["mode"] == "2,0")
                      & (quick.kernel == "cubic_spline") & (quick.branch == "longitudinal"),
                      drop=True)
    assert sel.sizes["case"] == 1
    sel = sel.isel(case=0)
    for m in ("full_frozen", "longitudinal", "paper"):
        assert abs(float(sel[f"rel_diff_{m}"])) > 0.05, m
    assert not quick.applies_paper.values[quick.branch.values == "transverse"].any()


def test_hmode_cases_match_the_engine_of_their_h_mode():
    """The quick ``hmode`` set (variable h with continuity and summation density, grad-h,
    Δp of f following h and fixed; chain, square, hexagonal; growing and oscillating):
    ``full_local`` of the case's own h mode matches within 1 % (or 1e-4); with summation
    density (h solved with ρ in every evaluation: exactly the leapfrog of ξ̈ = −Dξ) to
    1e-5 once the leapfrog's phase error is removed.  The paper/longitudinal models are
    not compared (fixed h only).  Negative control: the fixed-h engine predicts the
    growing chain mode (variable h, ρ̄ = 0.8, ε = 0.2) stable."""
    ds = cc.compute(cc.hmode_cases(quick=True), scheduler="sync", progress=False)
    assert set(ds.h_mode.values) == {"variable", "grad_h"}
    assert set(ds.lattice.values) == {"chain", "square", "hexagonal"}
    assert ds.match_full_local.values.all(), ds.rel_diff_full_local.values
    summ = ds.density.values == "summation"
    rel0 = np.abs(ds.omega2_full_local - ds.omega2_measured_dt0) / np.abs(ds.omega2_measured)
    assert np.all(rel0.values[summ] < 1e-5), rel0.values
    assert not ds.applies_paper.values.any() and not ds.applies_longitudinal.values.any()
    grow = np.flatnonzero((ds.lattice.values == "chain") & (ds.h_mode.values == "variable"))
    c = ds.isel(case=int(grow[0]))
    assert float(c.omega2_measured) < 0
    fixed = cc.run_case({k: c[k].item() for k in SCENE_KEYS} | {"group": "x"})
    assert fixed["omega2_full_local"] > 0 and fixed["omega2_measured"] > 0


def test_eps_below_grows_above_does_not():
    """Cubic spline, square, h/Δp = 1.3, n = 4, ρ̄ = 0.95: k* = π (commensurate, 8 cells),
    runs at ε_c(1 ∓ 0.1).  Below: fitted ω² < 0 and the amplitude grows by > 1.5 over 2
    e-folding times (cosh 2 = 3.8); above: ω² > 0 and |a| never exceeds a(0) by 1e-3."""
    cases = cc.spot_cases(cc.SPOT_POINTS[:1], delta=0.1)
    assert [c["side"] for c in cases] == ["below", "above"]
    assert cases[0]["mode"] == "4,0" and cases[0]["cells"] == 8
    # k* = π is commensurate: the re-evaluated ε_c equals the map's
    assert abs(cases[0]["eps_crit_k"] - cases[0]["eps_crit_map"]) < 1e-6
    ds = cc.compute(cases, scheduler="sync", progress=False)
    below, above = ds.isel(case=0), ds.isel(case=1)
    assert float(below.omega2_measured) < 0 and float(below.growth_factor) > 1.5
    assert float(above.omega2_measured) > 0 and float(above.growth_factor) < 1 + 1e-3
    summ = cc.summarise(ds)
    assert all(s["ok"] for s in summ["spot"])


def test_leapfrog_error_is_second_order():
    """Paper's point, k = π/2 along x, 25…200 steps per period: the slope of
    log|ω²_meas − ω²_full_local| against log dt is 2 ± 0.1, and the model-free order
    from successive differences of ω²_meas is 2 ± 0.2."""
    cases = [c for c in cc.dt_cases() if c["branch"] == "longitudinal"]
    ds = cc.compute(cases, scheduler="sync", progress=False)
    (d,) = cc.dt_order(ds)
    assert abs(d["order_fit"] - 2) < 0.1, d
    assert all(abs(p - 2) < 0.2 for p in d["order_model_free"]), d
    assert d["rel_err"][-1] > d["rel_err"][0] * 30    # sorted by dt: 8× dt, ≈ 64× the error


def test_scene_plans_the_run_and_the_study_records_it():
    """The lattice_mode scene bounds dt and caps the run at 12 e-foldings of the box's
    fastest-growing mode; the study records that cap per case (run_capped, no
    RunCappedWarning escapes) and adds only its own 120 Δp/c₀ cap.  A null mode (the
    scene's NullModeError: Wendland C2, chain, h/Δp = 1.5, ε = 0, k = π, ω² ≈ 1e-33)
    is recorded without running.  Boxes are the scene's minimum, even, ≥ 8 in 2D."""
    import warnings

    from simulate.scenes import lattice_mode as lm
    slow = cc.quick_table()[-1]          # ω² = 0.0013 among modes growing at γ = 0.6
    with warnings.catch_warnings():
        warnings.simplefilter("error", lm.RunCappedWarning)
        row = cc.run_case(slow)
    assert row["status"] == "ok" and row["run_capped"] == 1
    assert row["t_max"] == pytest.approx(12 / row["growth_max_lattice"], rel=1e-12)
    assert row["t_max"] < cc.DEFAULTS["t_cap"]
    assert row["t_max"] - row["dt"] < row["duration"] <= row["t_max"]
    null = {"group": "table", "kernel": "wendland_c2", "lattice": "chain", "h_over_dp": 1.5,
            "n": 4.0, "eps": 0.0, "rho_ratio": 0.95, "cells": 32, "mode": "16",
            "mode_label": "edge", "branch": "longitudinal"}
    row = cc.run_case(null)
    assert row["status"] == "null mode" and abs(row["omega2_planned"]) < 1e-20
    assert row["n_particles"] == 0 and np.isnan(row["omega2_measured"])
    for kernel in cc.TABLE_KERNELS:
        for lattice in ("square", "hexagonal"):
            for h in (1.0, 1.3, 1.5, 2.0):
                c = cc.box_cells(kernel, lattice, h)
                assert c % 2 == 0 and c >= max(8, lm.min_cells(lattice, kernel, h))
                assert c <= max(8, lm.min_cells(lattice, kernel, h) + 1)


@pytest.mark.slow        # a real cluster (20-35 s): in the slow set CI runs
def test_local_cluster_gives_the_same_numbers():
    """The same two cases on the local process pool and on a LocalCluster(2 workers)
    give identical Datasets (wall-clock times aside).  ≈ 11 s, so not marked slow."""
    from distributed import Client, LocalCluster

    cases = cc.quick_table()[:2]
    local = cc.compute(cases, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = cc.compute(cases, scheduler=client, progress=False)
        by_address = cc.compute(cases, scheduler=cluster.scheduler_address, progress=False)
    drop = ["wall_time"]
    xr.testing.assert_identical(local.drop_vars(drop), remote.drop_vars(drop))
    xr.testing.assert_identical(local.drop_vars(drop), by_address.drop_vars(drop))


def test_sync_and_threads_give_the_same_numbers():
    cases = cc.quick_table()[:1]
    a = cc.compute(cases, scheduler="sync", progress=False).drop_vars("wall_time")
    b = cc.compute(cases, scheduler="threads", progress=False).drop_vars("wall_time")
    xr.testing.assert_identical(a, b)


@pytest.mark.parametrize("call, needle", [
    (lambda: cc.case_table(kernels=["cubic_spline", "nope"]), "'nope'"),
    (lambda: cc.case_table(h_over_dp=[1.3, -1.0]), "-1.0"),
    (lambda: cc.case_table(eps=[float("nan")]), "nan"),
    (lambda: cc.compute(cc.quick_table()[:1], steps_per_period=3), "3"),
    (lambda: cc.compute(cc.quick_table()[:1], amplitude=0.5), "0.5"),
    (lambda: cc.compute(cc.quick_table()[:1], scheduler="bogus"), "'bogus'"),
    (lambda: cc.compute([{**cc.quick_table()[0], "branch": "sideways"}]), "'sideways'"),
    (lambda: cc.compute([{**cc.quick_table()[0], "mode": "x,1"}]), "'x,1'"),
    (lambda: cc.compute([]), "empty"),
    (lambda: cc.dt_cases(steps=(25, 50)), "(25, 50)"),
])
def test_bad_input_raises_naming_the_value(call, needle, monkeypatch):
    def no_run(*a, **k):
        raise AssertionError("a solver run started before the input was checked")
    monkeypatch.setattr(simulate, "run", no_run)   # before any run: none may start
    with pytest.raises(ValueError, match=None) as err:
        call()
    assert needle in str(err.value), str(err.value)


@pytest.mark.parametrize("argv, needle", [
    (["--groups", "table,bogus"], "'bogus'"),
    (["--delta", "1.5"], "1.5"),
    (["--steps-per-period", "2"], "2"),
    (["--max-cases", "0"], "0"),
])
def test_cli_bad_input_fails_before_any_work(tmp_path, capsys, argv, needle):
    """One line on stderr naming the value, exit code 2, nothing written."""
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as err:
        cc.main(argv + ["--out", str(out), "--quiet"])
    assert err.value.code == 2
    msg = capsys.readouterr().err
    assert needle in msg and len(msg.strip().splitlines()) == 1, msg
    assert not out.exists()


def test_cli_help():
    r = subprocess.run([sys.executable, "-m", "studies.cross_check", "--help"],
                       check=False, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--scheduler" in r.stdout and "--full" in r.stdout


def test_any_kernel_of_the_engine_can_be_cross_checked():
    """The table's kernels are a default, not a second list of kernels: any of
    dispersion.KERNELS is accepted, an unknown one is refused naming it."""
    cases = cc.case_table(kernels=["wendland_c4"], lattices=["square"])
    assert cases and {c["kernel"] for c in cases} == {"wendland_c4"}
    with pytest.raises(ValueError, match="kernel"):
        cc.case_table(kernels=["sinc"])
