"""studies.limits and studies.optimal_n: smoke runs at tiny size and the physics they report."""
import numpy as np
import pytest
import xarray as xr

from studies import limits as lim_study
from studies import optimal_n


def test_limits_exact_at_h_equal_dp(tmp_path, capsys):
    ds = lim_study.main(["--h", "1.0", "1.3", "--n", "2", "4", "--out", str(tmp_path)])
    assert "eps2d_sum" in capsys.readouterr().out
    at1 = ds.sel(h_over_dp=1.0)
    # (3.16) and (3.19) are derived at h = Δp: exact there (to rounding)
    assert np.all(np.abs(at1.rel_error_short_omega2) < 1e-12)
    assert np.all(np.abs(at1.rel_error_1d_eps) < 1e-12)
    # ... and not at h = 1.3Δp, where more neighbours contribute
    assert np.all(np.abs(ds.sel(h_over_dp=1.3).rel_error_1d_eps) > 0.5)
    saved = xr.open_dataset(tmp_path / "limits.nc", engine="scipy")
    assert saved.attrs["version"] and (tmp_path / "limits.png").stat().st_size > 0
    saved.close()


def test_limits_bad_input(tmp_path, capsys):
    with pytest.raises(SystemExit):
        lim_study.main(["--h", "1:2:0", "--out", str(tmp_path)])
    assert "h_over_dp is empty" in capsys.readouterr().err


def test_optimal_n_smoke_and_G(tmp_path, capsys):
    ds = optimal_n.main(["--kernel", "cubic_spline", "--h", "1.0", "1.5", "--n", "2", "4",
                         "6", "--k-points", "8", "--n-directions", "2", "--refine-iters", "4",
                         "--quiet", "--out", str(tmp_path)])
    assert "best n" in capsys.readouterr().out
    for hv in (1.0, 1.5):
        n0 = float(ds.G_argmin_n.sel(h_over_dp=hv))
        # stationarity of ln G: Δp²/h² = 3/(1+3n) + 2/(n+1)
        assert 3 / (1 + 3 * n0) + 2 / (n0 + 1) == pytest.approx(1 / hv**2, rel=1e-6)
    # G(4) at h = 1.5Δp typed in from (3.26)
    assert float(ds.G.sel(h_over_dp=1.5, n=4.0)) == pytest.approx(
        np.exp(4 / 2.25) / (13 * 25), rel=1e-12)
    # the cost recomputed from an independent critical_eps call: ε_c × |c_s² error per ε|
    from dispersion import critical_eps
    ref = critical_eps(kernel="cubic_spline", h_over_dp=1.5, n=[2.0, 4.0, 6.0], rho_ratio=0.95,
                       model="longitudinal", eps=1.0, k_points=8, n_directions=2,
                       refine_iters=4)
    cost = (ref.eps_crit * np.abs(ref.cs2_error_ap)).values.ravel()
    np.testing.assert_allclose(
        ds.cs2_error_ap_at_crit.sel(kernel="cubic_spline", h_over_dp=1.5).values.ravel(),
        cost, rtol=1e-12)
    best = min(n for n, c in zip((2.0, 4.0, 6.0), cost) if c <= 1.01 * cost.min())
    assert float(ds.best_n.sel(kernel="cubic_spline", h_over_dp=1.5)) == best
    assert (tmp_path / "optimal_n.nc").exists() and (tmp_path / "optimal_n.png").exists()


def test_optimal_n_help(capsys):
    with pytest.raises(SystemExit) as e:
        optimal_n.main(["--help"])
    assert e.value.code == 0
