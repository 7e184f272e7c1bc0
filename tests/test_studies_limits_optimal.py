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
    assert np.all(np.abs(at1.error_short_omega2) < 1e-12)
    assert np.all(np.abs(at1.error_1d_eps) < 1e-12)
    # ... and not at h = 1.3Δp, where more neighbours contribute: (3.19) asks for
    # 2/(3n + 2) = 0.25, 0.143 but the chain needs only 0.099, 0.052 (n = 2, 4)
    np.testing.assert_allclose(ds.sel(h_over_dp=1.3).error_1d_eps, [0.151, 0.091], atol=1e-3)
    saved = xr.open_dataset(tmp_path / "limits.nc", engine="scipy")
    assert saved.attrs["version"] and (tmp_path / "limits.png").stat().st_size > 0
    saved.close()


def test_limits_errors_never_divide_by_a_round_off_zero():
    """The default grid has a chain that is stable without artificial pressure
    (h/Δp = 1.5: ε_c = 0 up to 1e-33 round-off; 1.6: exactly 0) and a ω²(π) that crosses 0
    between n = 3 and 4: every error is finite, no denominator is a round-off zero (the
    size of ω²'s terms and the long-wave artificial-pressure part stay above 1 % of their
    largest value), the ε errors are the plain differences, and the lattice ε_c is
    exactly 0 where it is round-off."""
    ds = lim_study.compute()
    for v in ("error_short_omega2", "error_short_eps", "error_1d_eps", "rel_error_long_ap"):
        assert np.all(np.isfinite(ds[v])), v
    for v in ("omega2_short_terms", "ap_long_lattice"):
        assert float(ds[v].min()) > 0.01 * float(ds[v].max()), v
    assert float(np.abs(ds.omega2_short_lattice).min()) < 1e-2 * float(ds.omega2_short_terms.max())
    for v in ("error_short_eps", "error_1d_eps"):
        assert float(np.abs(ds[v]).max()) <= 0.57, v            # ε values lie in [0, 0.57]
    np.testing.assert_array_equal(ds.eps_1d_lattice.sel(h_over_dp=[1.5, 1.6]), 0.0)
    np.testing.assert_allclose(ds.error_1d_eps.sel(h_over_dp=1.5), 2 / (3 * ds.n + 2),
                               rtol=1e-14)
    # the (3.16) error is relative to |A| + ε|C|, so |error| <= |formula|/terms + 1
    bound = np.abs(ds.omega2_short_formula) / ds.omega2_short_terms + 1
    assert np.all(np.abs(ds.error_short_omega2) <= bound + 1e-12)


def test_limits_figure_axes_are_labelled_and_bounded(tmp_path):
    """The saved figure's y-ranges stay within the data (no 1e-16 … 1e32 axis) and every
    axis names its quantity and unit."""
    import matplotlib.pyplot as plt

    from dispersion.io import atomic_to_netcdf
    from figures import limits_figs

    p = atomic_to_netcdf(lim_study.compute(h_over_dp=np.linspace(1.0, 1.6, 7)),
                         tmp_path / "l.nc")
    fig = limits_figs.draw_limits(p)
    for ax in fig.axes:
        lo, hi = ax.get_ylim()
        assert ax.get_yscale() == "linear" and -300 < lo and hi < 300
        assert "(" in ax.get_xlabel() and "(" in ax.get_ylabel()
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert not [t for t in texts if t.startswith(("rel_error", "error_", "eps_"))], texts
    plt.close("all")


@pytest.mark.parametrize("argv, match", [
    (["--h", "1:2:0"], "h_over_dp is empty"),
    (["--rho", "1.05"], "rho_ratio (--rho) must be a finite number in (0, 1), got 1.05"),
    (["--eps", "0"], "eps must be a finite number > 0, got 0.0"),
])
def test_limits_bad_input(tmp_path, capsys, monkeypatch, argv, match):
    monkeypatch.setattr(lim_study, "compute", lambda **k: pytest.fail("work started"))
    with pytest.raises(SystemExit) as e:
        lim_study.main(argv + ["--out", str(tmp_path / "o")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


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
    band = [n for n, c in zip((2.0, 4.0, 6.0), cost) if c <= 1.01 * cost.min()]
    s = ds.sel(kernel="cubic_spline", h_over_dp=1.5)
    assert float(s.best_n) == min(band) and float(s.best_n_max) == max(band)
    assert float(s.n_argmin) == (2.0, 4.0, 6.0)[int(np.argmin(cost))]
    assert int(s.best_at_edge) == int(min(band) == 2.0 or max(band) == 6.0)
    assert (tmp_path / "optimal_n.nc").exists() and (tmp_path / "optimal_n.png").exists()


def test_optimal_n_band_and_edge_flag():
    """Synthetic cost curves through the same reduction: a curve flat to 1 % over n = 3…8
    has the band 3–8 and is flagged (it reaches the scan's end, the minimum may lie
    beyond); a curve with a clear interior minimum at n = 4 is not."""
    n = np.arange(1.0, 9.0)
    flat = 0.02 * (1 + 0.5 * (n < 3)) * (1 - 1e-3 * n)          # decreasing, flat to 0.5 %
    dip = 0.02 * (1 + 0.1 * (n - 4) ** 2)
    ds = optimal_n._band(xr.DataArray(np.stack([flat, dip])[:, None, :],
                                      dims=("kernel", "h_over_dp", "n"),
                                      coords={"kernel": ["flat", "dip"], "h_over_dp": [1.3],
                                              "n": n}), n)
    f, d = ds.sel(kernel="flat", h_over_dp=1.3), ds.sel(kernel="dip", h_over_dp=1.3)
    assert (float(f.best_n), float(f.best_n_max), int(f.best_at_edge)) == (3.0, 8.0, 1)
    assert (float(f.n_argmin), float(d.n_argmin)) == (8.0, 4.0)
    assert (float(d.best_n), float(d.best_n_max), int(d.best_at_edge)) == (4.0, 4.0, 0)
    assert optimal_n.band_text(ds, "flat", 1.3) == "3 (3-8)*"
    assert optimal_n.band_text(ds, "dip", 1.3) == "4 (4)"


def test_optimal_n_help(capsys):
    with pytest.raises(SystemExit) as e:
        optimal_n.main(["--help"])
    assert e.value.code == 0
