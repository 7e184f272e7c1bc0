"""studies.limits and studies.optimal_n: smoke runs at tiny size and the physics they report."""
import numpy as np
import pytest
import xarray as xr

from dispersion import limits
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
        assert abs(float(ds.G_argmin_n.sel(h_over_dp=hv)) - limits.G_minimiser(hv)[0]) < 1e-9
    assert np.allclose(ds.G.sel(h_over_dp=1.5, n=4.0), limits.G(4.0, 1.5))
    assert set(np.unique(ds.best_n.values)) <= {2.0, 4.0, 6.0}
    assert (tmp_path / "optimal_n.nc").exists() and (tmp_path / "optimal_n.png").exists()


def test_optimal_n_help(capsys):
    with pytest.raises(SystemExit) as e:
        optimal_n.main(["--help"])
    assert e.value.code == 0
