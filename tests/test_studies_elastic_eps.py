"""``python -m studies.elastic_eps``: the quick run, its saved file, figure and tables; bad
input refused before any work; independent tasks give the same numbers on any scheduler."""
import numpy as np
import pytest
import xarray as xr
from test_studies_smoke import _axis_labels_have_units

import dispersion
from studies.critical_eps import solid as elastic_eps


def test_quick_run_saves_prints_and_matches_the_engine(tmp_path, capsys):
    ds = elastic_eps.main(["--quick", "--quiet", "--scheduler", "sync", "--lattice", "square",
                           "--R", "frozen", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "paper: 0.1 fails" in out and "square principal" in out
    with xr.open_dataset(tmp_path / "elastic_eps.nc", engine="scipy") as f:
        saved = f.load()
    assert saved.eps_crit.dims == ("lattice", "rule", "R", "xsph", "mu", "state", "kernel",
                                   "h_over_dp", "n")
    np.testing.assert_array_equal(saved.eps_crit.values, ds.eps_crit.values)
    # uniaxial along a square-lattice axis: no ε stabilises; the rules coincide there
    d = saved.sel(lattice="square", state="uniaxial 0.03 @0").squeeze()
    assert np.isinf(d.eps_crit.values).all()
    np.testing.assert_allclose(d.sel(rule="component").growth_max,
                               d.sel(rule="principal").growth_max, rtol=1e-12)
    # one cell is dispersion.critical_eps on that state, with the same options
    rho, S = dispersion.stress_state([0.03, 0.0], np.pi / 4, mu=0.22)
    ref = dispersion.critical_eps(lattice="square", rho_ratio=rho[0], stress=S[0], mu=0.22,
                                  h_over_dp=1.5, n=4, eos="linear", stress_rule="principal",
                                  local_R=False, xsph=0.5, growth_tol=1e-3, k_points=8,
                                  refine_iters=4, eps=elastic_eps.EPS_SCAN)
    cell = saved.sel(lattice="square", rule="principal", R="frozen", state="uniaxial 0.03 @45")
    assert float(cell.eps_crit.squeeze()) == float(ref.eps_crit)
    np.testing.assert_array_equal(cell.growth_max.squeeze().values, ref.growth_max.values)
    g = ref.growth_max.values
    assert float(cell.growth_opt.squeeze()) == g.min()
    first_min = np.nonzero(g <= g.min() * (1 + 1e-6) + 1e-12)[0][0]
    assert float(cell.eps_opt.squeeze()) == elastic_eps.EPS_SCAN[first_min]
    from figures.elastic_figs import draw_elastic_eps
    _axis_labels_have_units(draw_elastic_eps(saved))
    elastic_eps.main(["--from", str(tmp_path / "elastic_eps.nc")])
    assert "from" in capsys.readouterr().out


def test_tasks_are_independent_of_the_scheduler():
    kw = dict(states_list=elastic_eps.states(quick=True)[2:], lattice=["hexagonal"],
              rule=["component"], R=["local"], xsph=[0.5], k_points=6, refine_iters=2,
              progress=False)
    a = elastic_eps.compute(scheduler="sync", **kw)
    b = elastic_eps.compute(scheduler="threads", **kw)
    for v in ("eps_crit", "growth_max", "eps_opt"):
        np.testing.assert_array_equal(a[v].values, b[v].values)


@pytest.mark.parametrize("argv", [["--k-points", "1"], ["--R", "sometimes"], ["--mu", "-1"],
                                  ["--rule", "principle"], ["--growth-tol", "-1"],
                                  ["--xsph", "yes"], ["--lattice", "triangle"]])
def test_bad_input_is_rejected_before_work(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.setattr(elastic_eps, "compute", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(SystemExit) as e:
        elastic_eps.main(["--quick", "--out", str(tmp_path)] + argv)
    assert e.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_critical_eps_takes_a_solid(capsys):
    """``python -m studies.critical_eps --solid`` is the solid's map (its own options), and
    ``studies.elastic_eps`` the same command under its old name."""
    from studies import critical_eps
    from studies import elastic_eps as alias
    with pytest.raises(SystemExit) as exc:
        critical_eps.main(["--solid", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "python -m studies.critical_eps --solid" in out and "--mu" in out and "--rule" in out
    with pytest.raises(SystemExit):
        alias.main(["--help"])
    assert "python -m studies.elastic_eps" in capsys.readouterr().out
    assert alias.compute is elastic_eps.compute
