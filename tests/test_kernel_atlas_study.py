"""Smoke test of ``python -m studies.kernel_atlas`` at a tiny size, its command-line
checks, and the claims printout.

Physics asserted on the tiny atlas (chain and square, 2 N_H): a lattice under tension
without artificial pressure is unstable (Monaghan 2000 sec. 3) and the cubic spline's
ε_c is finite there; the Wendland C2 chain does not pair under positive pressure; every
variable carries units.
"""
import numpy as np
import pytest
import xarray as xr

from studies import kernel_atlas


@pytest.fixture(scope="module")
def atlas(tmp_path_factory):
    out = tmp_path_factory.mktemp("kernel_atlas")
    kernel_atlas.main(list(kernel_atlas.SMOKE) + ["--out", str(out)])
    return out


def test_smoke_writes_file_figure_and_table(atlas, capsys):
    for f in ("kernel_atlas.nc", "kernel_atlas.png", "kernel_atlas_table.txt"):
        assert (atlas / f).stat().st_size > 0
    with xr.open_dataset(atlas / "kernel_atlas.nc", engine="scipy") as ds:
        assert ds.growth.dims == ("kernel", "lattice", "h_mode", "state", "point")
        for v in ("growth", "eps_crit", "fastest_k", "N_H", "h_over_dp"):
            assert "units" in ds[v].attrs, v
        tension = ds.sel(state="tension", h_mode="fixed")
        assert np.all(tension.growth.values > 0)                    # tensile instability
        assert np.isfinite(float(tension.sel(kernel="cubic_spline", lattice="chain")
                                 .eps_crit.isel(point=0)))
        pos = ds.sel(kernel="wendland_c2", lattice="chain",
                     state=["ideal_gas", "tait_compressed"])
        assert float(pos.growth_longitudinal.max()) <= ds.attrs["growth_tol"]
        # N_H: the lattice count and the continuum formula agree to ~1/H at these sizes
        assert np.all(np.abs(ds.N_H_count / ds.N_H - 1) < 0.6)
    text = (atlas / "kernel_atlas_table.txt").read_text()
    assert "cubic_spline" in text and "wendland_c2" in text and "N_H free" in text


def test_claims_print_from_the_saved_file(atlas, capsys):
    kernel_atlas.main(["--claims", str(atlas / "kernel_atlas.nc")])
    out = capsys.readouterr().out
    assert "Swegle" in out and "smallest eps_c" in out


@pytest.mark.parametrize("argv,needle", [
    (["--points", "0"], "--points must be a positive integer, got 0"),
    (["--kernel", "nosuch"], "unknown kernel 'nosuch'"),
    (["--lattice", "chain", "--n-max", "1", "100", "400"], "n_max=1.0 in 1D"),
    (["--n", "-1"], "--n must be a finite number >= 0"),
])
def test_bad_input_is_one_line_exit_2(argv, needle, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        kernel_atlas.main(argv + ["--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_help_gives_units_and_defaults(capsys):
    with pytest.raises(SystemExit):
        kernel_atlas.main(["--help"])
    out = capsys.readouterr().out
    assert "default 24 120 400" in out and "dimensionless" in out and "--quick" in out
