"""Smoke test of the Figs. 1–6 study and figures, plus the paper's statements about them."""
from __future__ import annotations

import matplotlib
import matplotlib.pyplot  # noqa: F401  (used as matplotlib.pyplot.close)
import numpy as np
import pytest
import xarray as xr

from figures import dispersion_figs
from studies import dispersion_figures as study


def test_study_writes_six_files_and_figures_draw(tmp_path, capsys):
    paths = study.main(["--out", str(tmp_path), "--nk", "4"])
    assert [p.name for p in paths] == [f"fig{i}.nc" for i in range(1, 7)]
    assert "fig6:" in capsys.readouterr().out
    assert not list(tmp_path.glob(".*tmp"))                  # atomic: no temporary left
    for i in range(1, 7):
        fig = getattr(dispersion_figs, f"fig{i}")(tmp_path / f"fig{i}.nc")
        assert isinstance(fig, matplotlib.figure.Figure)
        assert len(fig.axes) == 2
        matplotlib.pyplot.close(fig)
    assert sorted(dispersion_figs.draw_all(tmp_path, save=False)) == [1, 2, 3, 4, 5, 6]
    one = tmp_path / "one"
    one.mkdir()
    (tmp_path / "fig5.nc").rename(one / "fig5.nc")
    assert sorted(dispersion_figs.draw_all(one)) == [5]          # saves fig5.png beside it
    assert (one / "fig5.png").stat().st_size > 0
    matplotlib.pyplot.close("all")


def test_saved_file_round_trips(tmp_path):
    """Complex ω² is stored split, flags as ints, parameters in attrs; reading back gives
    the computed values exactly."""
    study.main(["--out", str(tmp_path), "--nk", "5", "--figures", "4", "--quiet"])
    with xr.open_dataset(tmp_path / "fig4.nc", engine="scipy") as ds:
        ds = ds.load()
    ref = study.compute_figure(4, nk=5)
    for name in ("omega2_paper", "omega2_full_real", "omega2_full_imag", "c_s"):
        np.testing.assert_array_equal(ds[name].values, ref[name].values)
    assert ds.unstable_full.dtype.kind == "i"
    assert ds.attrs["param_h_over_dp"] == 1.5 and ds.attrs["varied"] == "eps"


def test_paper_statements():
    """Section 3: Fig. 1 (ρ̄ = 1.05, ε = 0) is stable; Fig. 6: h = Δp is "just unstable" and
    h/Δp ≥ 1.25 stable (paper model, the model of the paper's own figures)."""
    f1 = study.compute_figure(1, nk=16)
    assert not f1.unstable_paper.any() and not f1.unstable_full.any()
    f6 = study.compute_figure(6, nk=16)
    unst = f6.unstable_paper.any("k").values.astype(bool)
    assert unst.tolist() == [True, False, False]
    # "just unstable": only at the shortest wavelengths
    assert f6.unstable_paper.isel(case=0).values[: 16 // 2].sum() == 0
    # Fig. 5 "all directions are stable" holds for the paper model
    f5 = study.compute_figure(5, nk=16)
    assert not f5.unstable_paper.any()


def test_long_wavelength_slope_is_one():
    """ω/c_s ≈ k at the smallest k (the linear part of Fig. 1), within the ~1 % lattice error."""
    ds = study.compute_figure(1, nk=400)
    k0 = float(ds.k[0])
    ratio = np.sqrt(float(ds.omega2_paper.isel(case=0, k=0))) / float(ds.c_s[0]) / k0
    assert abs(ratio - 1) < 0.02


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="figure number must be one of .* got 7"):
        study.compute_figure(7)
    with pytest.raises(ValueError, match="nk must be an integer >= 2, got 1"):
        study.compute_figure(2, nk=1)
    with pytest.raises(ValueError, match="no dispersion-figure file"):
        dispersion_figs.fig1(tmp_path / "missing.nc")
    with pytest.raises(SystemExit):
        study.main(["--help"])
