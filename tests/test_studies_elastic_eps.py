"""Smoke test of ``python -m studies.elastic_eps`` (quick mode) and of its saved file."""
import numpy as np
import pytest
import xarray as xr

from studies import elastic_eps


def test_quick_run_saves_and_prints(tmp_path, capsys):
    ds = elastic_eps.main(["--quick", "--quiet", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "paper: 0.1 fails" in out and "square principal" in out
    saved = xr.open_dataset(tmp_path / "elastic_eps.nc", engine="scipy").load()
    assert set(saved.eps_crit.dims) == {"lattice", "rule", "R", "xsph", "state"}
    np.testing.assert_array_equal(saved.eps_crit.values, ds.eps_crit.values)
    # uniaxial along a square-lattice axis: no ε stabilises; the rules coincide there
    d = saved.sel(lattice="square", state="uniaxial 0.03 @0")
    assert np.isinf(d.eps_crit.values).all()
    np.testing.assert_allclose(d.sel(rule="component").growth_max,
                               d.sel(rule="principal").growth_max, rtol=1e-12)
    elastic_eps.main(["--from", str(tmp_path / "elastic_eps.nc"), "--xsph", "0.5"])
    assert "from" in capsys.readouterr().out


def test_bad_grid_is_rejected(tmp_path):
    with pytest.raises(SystemExit):
        elastic_eps.main(["--quick", "--k-grid", "7", "--out", str(tmp_path)])
