"""studies.critical_eps and the shared study helpers: dask cluster = local, atomic
output, validation before work, CLI smoke tests."""
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from studies import _common
from studies import critical_eps as study

TINY = dict(n=[2.0, 4.0], h_over_dp=[1.2, 1.3, 1.5], rho_ratio=[0.95],
            model=["paper", "full"], k_points=8, n_directions=2, refine_iters=8,
            progress=False)
TINY_ARGV = ["--n", "4", "--h", "1.2:1.5:3", "--rho", "0.95", "--k-points", "8",
             "--n-directions", "2", "--refine-iters", "5", "--quiet"]


@pytest.mark.slow        # a real cluster (20-35 s): in the slow set CI runs
def test_distributed_cluster_gives_identical_dataset(tmp_path):
    """The CLI with --scheduler <address> of a real 2-worker LocalCluster writes the same
    Dataset as the default local run."""
    distributed = pytest.importorskip("distributed")
    study.main(TINY_ARGV + ["--chunk", "1", "--out", str(tmp_path / "local")])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        study.main(TINY_ARGV + ["--chunk", "1", "--scheduler", cluster.scheduler_address,
                                "--out", str(tmp_path / "cluster")])
        with distributed.Client(cluster) as client:      # and through the Python API
            remote = study.compute(chunk=2, scheduler=client, **TINY)
    local = study.compute(chunk=2, **TINY)
    xr.testing.assert_identical(local, remote)
    a = xr.open_dataset(tmp_path / "local" / "critical_eps.nc", engine="scipy")
    b = xr.open_dataset(tmp_path / "cluster" / "critical_eps.nc", engine="scipy")
    for d in (a, b):           # the history records the time and the (different) command
        assert "python -m studies.critical_eps" in d.attrs.pop("history")
    xr.testing.assert_identical(a.load(), b.load())
    a.close()
    b.close()


def test_chunking_does_not_change_results():
    # different chunks sum over different (zero-padded) offset sets, so only rounding
    # may differ; the critical values themselves are unaffected
    a = study.compute(chunk=1, **TINY)
    b = study.compute(chunk=3, **TINY)
    xr.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    xr.testing.assert_identical(a.eps_crit, b.eps_crit)


def test_cli_smoke_writes_nc_and_figure(tmp_path, capsys):
    study.main(TINY_ARGV + ["--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "critical eps" in out and "h/dp" in out
    ds = xr.open_dataset(tmp_path / "critical_eps.nc", engine="scipy")
    assert {"eps_crit", "k_crit", "direction_crit", "branch_crit", "growth_max",
            "growth_max_eps0", "cs2_error"} <= set(ds.data_vars)
    assert ds.attrs["version"]
    ds.close()
    assert (tmp_path / "critical_eps.png").stat().st_size > 0
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as e:
        study.main(["--help"])
    assert e.value.code == 0
    assert "--scheduler" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--h", "1.0:1.6:0"], "h_over_dp is empty"),
    (["--eps", "-0.5"], "eps must be >= 0"),
    (["--kernel", "nope"], "unknown kernel 'nope'"),
    (["--model", "paper", "wrong"], "unknown model 'wrong'"),
])
def test_cli_bad_input_fails_before_work(monkeypatch, tmp_path, capsys, argv, match):
    monkeypatch.setattr(study, "compute", lambda **k: pytest.fail("work started"))
    with pytest.raises(SystemExit) as e:
        study.main(argv + ["--out", str(tmp_path / "o")])
    assert e.value.code == 2
    assert match in capsys.readouterr().err


def test_unwritable_output_fails_before_work(monkeypatch, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setattr(study, "compute", lambda **k: pytest.fail("work started"))
    with pytest.raises(SystemExit):
        study.main(TINY_ARGV + ["--out", str(blocker / "sub")])
    assert "not writable" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not writable"):
        _common.output_dir(blocker / "sub")


def test_interrupted_study_leaves_no_file(monkeypatch, tmp_path):
    calls = {"n": 0}
    real = study._job

    def flaky(**kw):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("interrupted")
        return real(**kw)
    monkeypatch.setattr(study, "_job", flaky)
    with pytest.raises(RuntimeError, match="interrupted"):     # in-process: the patch applies
        study.main(TINY_ARGV + ["--chunk", "1", "--scheduler", "threads", "--out",
                                str(tmp_path)])
    assert os.listdir(tmp_path) == []


def test_atomic_write_interrupted_midway_leaves_nothing(monkeypatch, tmp_path):
    ds = xr.Dataset({"a": ("x", np.arange(3.0))})

    def half_then_fail(self, path, *a, **k):
        Path(path).write_bytes(b"CDF\x01 half")
        raise KeyboardInterrupt
    monkeypatch.setattr(xr.Dataset, "to_netcdf", half_then_fail)
    with pytest.raises(KeyboardInterrupt):
        _common.atomic_to_netcdf(ds, tmp_path / "a.nc")
    assert os.listdir(tmp_path) == []


def test_atomic_write_roundtrip_bools_as_int(tmp_path):
    ds = xr.Dataset({"flag": ("x", np.array([True, False]))}, attrs={"ok": True})
    p = _common.atomic_to_netcdf(ds, tmp_path / "b.nc")
    back = xr.open_dataset(p, engine="scipy")
    assert back.flag.values.tolist() == [1, 0] and back.attrs["ok"] == 1
    back.close()


def test_bad_scheduler_address():
    with pytest.raises(ValueError, match="scheduler"):
        _common.compute_chunks(lambda: 1, [{}], scheduler="localhost:1234", progress=False)
