"""The bisected pairing onset of the kernel atlas (``python -m studies.kernel_atlas
--onset``) against a brute-force fine scan in N_H.

At the atlas's default zone grid, ideal gas, fixed h: the quartic M5 chain (its 1D
transform sinc⁵ is negative on 2π < kh < 4π; it pairs once and stays unstable); the
truncated Gaussian chain, whose onset is not monotone: it pairs, is stable again when the
seventh neighbour crosses the truncation radius (H = 7Δp, N_H = 14) and pairs again; and
the quartic square lattice, which first pairs in a window (N_H ≈ 31-35) that lies wholly
between two points of the 12-point atlas grid (27.8 and 37.2), so a bisection of the grid
bracket alone would report the second onset.
The fine scan (0.5 % steps over the whole N_H range) brackets the first onset; the
bisection's bracket (≤ 1 % wide) must overlap it, and the return to stability must be
reported exactly when the fine scan sees one.
"""
import numpy as np
import pytest
import xarray as xr

from studies import _atlas_onset as onset
from studies import kernel_atlas

KW = dict(h_mode="fixed", n=4.0, k_points=kernel_atlas.DEFAULTS["k_points"],
          n_directions=1, refine_iters=kernel_atlas.DEFAULTS["refine_iters"])
DIRS = kernel_atlas.DEFAULTS["n_directions"]
RTOL = 0.01
FINE = 0.005


@pytest.mark.parametrize("kernel,lattice,restabilises", [
    ("quartic", "chain", False), ("gaussian", "chain", True), ("quartic", "square", True)])
def test_bisection_agrees_with_a_fine_scan(kernel, lattice, restabilises):
    dim = 1 if lattice == "chain" else 2
    kw = dict(KW, n_directions=DIRS[dim])
    grid = kernel_atlas.n_grid(dim, [lattice] if dim == 1 else ["square", "hexagonal"],
                               kernel_atlas.DEFAULTS["n_max"][dim],
                               kernel_atlas.DEFAULTS["points"])
    fine = np.geomspace(grid[0], grid[-1],
                        int(np.ceil(np.log(grid[-1] / grid[0]) / np.log1p(FINE))) + 1)
    g = onset._growth(kernel, lattice, fine, **kw)
    unstable = g > kernel_atlas.GROWTH_TOL
    j = int(np.argmax(unstable))
    assert unstable[j] and j > 0
    n_stable, n_unstable = fine[j - 1], fine[j]          # the fine scan's first onset
    res = onset.onset_job(kernel=kernel, lattice=lattice, N_grid=grid, rtol=RTOL, **kw)
    lo, hi = res["onset_lo"], res["onset_hi"]
    assert hi / lo <= 1 + RTOL
    assert lo <= n_unstable and n_stable <= hi, (lo, hi, n_stable, n_unstable)
    assert bool(res["restabilises"]) == bool((~unstable[j:]).any()) == restabilises


def test_a_kernel_that_never_pairs_has_no_onset():
    grid = kernel_atlas.n_grid(1, ["chain"], 24.0, 6)
    res = onset.onset_job(kernel="wendland_c2", lattice="chain", N_grid=grid, rtol=RTOL, **KW)
    assert np.all(res["growth_grid"] <= kernel_atlas.GROWTH_TOL)
    assert np.isnan(res["onset_hi"]) and res["evaluations"] == 0


def test_bisection_of_a_known_step():
    lo, hi, n = onset.bisect_onset(lambda N: N >= 37.5, 20.0, 60.0, rtol=1e-4)
    assert lo < 37.5 <= hi and hi / lo <= 1 + 1e-4
    assert n == int(np.ceil(np.log2(np.log(3.0) / np.log1p(1e-4))))


def test_onset_command_saves_and_prints_from_the_file(tmp_path, capsys):
    kernel_atlas.main(["--onset", "--kernel", "quartic", "wendland_c2", "--lattice", "chain",
                       "--points", "6", "--h-mode", "fixed", "--scheduler", "sync",
                       "--quiet", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    with xr.open_dataset(tmp_path / "kernel_atlas_onset.nc", engine="scipy") as ds:
        q = ds.sel(kernel="quartic", lattice="chain", h_mode="fixed")
        assert float(q.pairing_onset_hi / q.pairing_onset_lo) <= 1 + RTOL
        assert float(q.scan_bracket_lo) <= float(q.pairing_onset_lo)
        assert float(q.pairing_onset_hi) <= float(q.scan_bracket_hi)
        assert np.isnan(ds.pairing_onset_hi.sel(kernel="wendland_c2").values).all()
        assert ds.pairing_onset_lo.attrs["units"] == "1"
        assert float(ds.attrs["onset_rtol"]) == RTOL
        row = f"{float(q.pairing_onset_lo):.4g}-{float(q.pairing_onset_hi):.4g}"
    assert row in out and "none up to 24" in out
    assert row in (tmp_path / "kernel_atlas_onset.txt").read_text()
    kernel_atlas.main(["--claims", str(tmp_path / "kernel_atlas_onset.nc")])
    assert row in capsys.readouterr().out                # the table again from the file
    # the atlas figure marks the saved onsets
    atlas = tmp_path / "atlas"
    kernel_atlas.main(["--kernel", "quartic", "--lattice", "chain", "--points", "3",
                       "--k-points", "6", "--refine-iters", "2", "--h-mode", "fixed",
                       "--scheduler", "sync", "--quiet", "--out", str(atlas),
                       "--onset-file", str(tmp_path / "kernel_atlas_onset.nc")])
    assert (atlas / "kernel_atlas.png").stat().st_size > 0


@pytest.mark.parametrize("argv,needle", [
    (["--onset", "--onset-rtol", "0"], "--onset-rtol must be in (0, 1), got 0.0"),
    (["--onset-rtol", "0.02"], "--onset-rtol needs --onset"),
    (["--onset-file", "/nonexistent/onset.nc"], "--onset-file '/nonexistent/onset.nc': not a"),
])
def test_bad_onset_input_is_one_line_exit_2(argv, needle, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        kernel_atlas.main(argv + ["--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
