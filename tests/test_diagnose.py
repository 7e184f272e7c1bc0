"""``python -m studies.diagnose``: reads each format, asks for missing fields by name, exits
2 with one line on bad input, and finds the same fastest mode as the API."""
import subprocess
import sys

import numpy as np
import pytest

import dispersion
from dispersion import particle_modes
from dispersion.lattices import get_lattice
from studies import diagnose


def _state(seed=1, cells=10):
    rng = np.random.default_rng(seed)
    x, box = get_lattice("square").supercell(cells)
    return np.mod(x + 0.1 * rng.standard_normal(x.shape), box), box


def test_npz_and_csv_give_the_api_answer(tmp_path):
    x, box = _state()
    N = len(x)
    np.savez(tmp_path / "s.npz", x=x, m=np.full(N, 0.95), h=np.full(N, 1.3), box=box, dp=1.0)
    ds = diagnose.main([str(tmp_path / "s.npz"), "--out", str(tmp_path / "o"), "--quiet",
                        "--n-modes", "5"])
    ref = particle_modes(x, mass=0.95, h=1.3, dp=1.0, box=box, n_modes=5)
    np.testing.assert_allclose(ds.growth, ref.growth, rtol=1e-9)
    assert (tmp_path / "o" / "diagnose.nc").is_file() and (tmp_path / "o" / "diagnose.png").is_file()
    np.savetxt(tmp_path / "s.csv", np.c_[x, np.full(N, 0.95)], delimiter=",", header="x,y,m",
               comments="")
    ds2 = diagnose.main([str(tmp_path / "s.csv"), "--h", "1.3", "--dp", "1", "--box",
                         *map(str, box), "--out", str(tmp_path / "o2"), "--quiet",
                         "--n-modes", "5"])
    np.testing.assert_allclose(ds2.growth, ref.growth, rtol=1e-9)


def _run(args):
    return subprocess.run([sys.executable, "-m", "studies.diagnose", *args],
                          capture_output=True, text=True)


@pytest.mark.parametrize("case,match", [
    ("unknown", "unknown format"), ("no_m", "no 'm' in"), ("object", "never unpickled"),
    ("time", "is not in"), ("nan", "not finite"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, case, match):
    x, box = _state(cells=8)
    N = len(x)
    f = tmp_path / "s.npz"
    extra = []
    if case == "unknown":
        f = tmp_path / "s.xyz"
        f.write_text("1 2\n")
    elif case == "no_m":
        np.savez(f, x=x, h=np.full(N, 1.3), dp=1.0)
    elif case == "object":
        np.savez(f, x=np.array([x, None], dtype=object), m=np.ones(N))
    elif case == "time":
        np.savez(f, x=x, m=np.ones(N), h=np.full(N, 1.3), dp=1.0, time=2.0)
        extra = ["--time", "3"]
    else:
        x[2, 0] = np.nan
        np.savez(f, x=x, m=np.ones(N), h=np.full(N, 1.3), dp=1.0)
    r = _run([str(f), "--out", str(tmp_path / "o"), *extra])
    assert r.returncode == 2, r.stderr
    assert match in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_vtu_gives_the_api_answer(tmp_path):
    meshio = pytest.importorskip("meshio")
    x, box = _state(cells=8)
    N = len(x)
    pts = np.c_[x, np.zeros(N)]
    meshio.write(tmp_path / "s.vtu", meshio.Mesh(pts, [("vertex", np.arange(N)[:, None])],
                                                  point_data={"m": np.full(N, 0.95),
                                                              "h": np.full(N, 1.3)}))
    ds = diagnose.main([str(tmp_path / "s.vtu"), "--dp", "1", "--box", *map(str, box),
                        "--out", str(tmp_path / "o"), "--quiet", "--n-modes", "3"])
    ref = particle_modes(x, mass=0.95, h=1.3, dp=1.0, box=box, n_modes=3)
    np.testing.assert_allclose(ds.growth, ref.growth, rtol=1e-9)


def test_a_snapshot_with_stress_is_diagnosed_as_a_solid(tmp_path):
    """A snapshot with a stress field 'S' is the elastic solid with that frozen S per
    particle (the API's answer); without its shear modulus or EOS the command asks for
    them by name (exit 2, one line); ``--fluid`` drops S."""
    x, box = _state(seed=2, cells=8)
    N = len(x)
    rng = np.random.default_rng(3)
    a = 0.04 * (2 * rng.random((N, 2, 2)) - 1)
    S = 0.5 * (a + np.swapaxes(a, 1, 2))
    rho = 0.98 + 0.02 * rng.random(N)
    base = dict(x=x, m=np.full(N, 0.98), h=np.full(N, 1.3), rho=rho, box=box, dp=1.0, S=S)
    np.savez(tmp_path / "s.npz", **base)
    ds = diagnose.main([str(tmp_path / "s.npz"), "--mu", "0.22", "--eos", "linear",
                        "--stress-rule", "principal", "--out", str(tmp_path / "o"),
                        "--quiet", "--n-modes", "5"])
    ref = particle_modes(x, mass=0.98, h=1.3, dp=1.0, box=box, rho=rho, stress=S, mu=0.22,
                         eos="linear", stress_rule="principal", n_modes=5)
    np.testing.assert_allclose(ds.growth, ref.growth, rtol=1e-9)
    assert ds.attrs["param_solid"] == 1
    fluid = particle_modes(x, mass=0.98, h=1.3, dp=1.0, box=box, eos="linear", n_modes=5)
    assert np.max(np.abs(fluid.growth.values - ref.growth.values)) > 1e-3   # S matters
    # the same stress as PySPH-named CSV columns
    np.savetxt(tmp_path / "s.csv", np.c_[x, np.full(N, 0.98), np.full(N, 1.3), rho,
                                         S[:, 0, 0], S[:, 0, 1], S[:, 1, 1]],
               delimiter=",", header="x,y,m,h,rho,s00,s01,s11", comments="")
    ds2 = diagnose.main([str(tmp_path / "s.csv"), "--mu", "0.22", "--eos", "linear",
                         "--stress-rule", "principal", "--dp", "1", "--box", *map(str, box),
                         "--out", str(tmp_path / "o2"), "--quiet", "--n-modes", "5"])
    np.testing.assert_allclose(ds2.growth, ref.growth, rtol=1e-9)
    ds3 = diagnose.main([str(tmp_path / "s.npz"), "--fluid", "--eos", "linear",
                         "--out", str(tmp_path / "o3"), "--quiet", "--n-modes", "5"])
    np.testing.assert_allclose(ds3.growth, fluid.growth, rtol=1e-9)
    for missing, flag in (("--mu", "--eos"), ("--eos", "--mu")):
        r = _run([str(tmp_path / "s.npz"), flag, "linear" if flag == "--eos" else "0.22",
                  "--out", str(tmp_path / "o4")])
        name = missing.lstrip("-")
        assert r.returncode == 2 and f"no '{name}' in" in r.stderr \
            and f"give {missing}" in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_variable_h_snapshot(tmp_path):
    """``--h-mode variable`` (or a file whose smoothing rule is ``variable``) diagnoses h
    following the density with continuity density: the API's answer, not the fixed-h one."""
    x, box = _state(seed=5, cells=8)
    N = len(x)
    rho = 0.95 + 0.02 * np.random.default_rng(6).random(N)
    h = 1.3 * (0.95 / rho) ** 0.5
    np.savez(tmp_path / "s.npz", x=x, m=np.full(N, 0.95), h=h, rho=rho, box=box, dp=1.0)
    ds = diagnose.main([str(tmp_path / "s.npz"), "--h-mode", "variable", "--out",
                        str(tmp_path / "o"), "--quiet", "--n-modes", "5"])
    kw = dict(mass=0.95, h=h, dp=1.0, box=box, rho=rho, density="continuity", n_modes=5)
    ref = particle_modes(x, h_mode="variable", **kw)
    fixed = particle_modes(x, **kw)
    np.testing.assert_allclose(ds.growth, ref.growth, rtol=1e-9)
    assert np.max(np.abs(fixed.growth.values - ref.growth.values)) > 1e-4


def _pysph_file(path, arrays, t=2.5, dt=1e-3):
    """A file in the layout PySPH's HDFOutput writes (pysph/solver/output.py): attrs of
    ``solver_data``; ``particles/<name>/{constants, arrays/<prop>}`` with the attrs
    ``stored``, ``name``, ``type``, ``default``; a property not stored is an empty dataset
    with ``stored`` False."""
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "w") as f:
        sd = f.create_group("solver_data")
        sd.attrs.update(t=t, dt=dt, count=2500)
        parts = f.create_group("particles")
        for name, props in arrays.items():
            g = parts.create_group(name)
            g.create_group("constants")
            ag = g.create_group("arrays")
            for prop, data in props.items():
                d = ag.create_dataset(prop, data=data) if data is not None else \
                    ag.create_dataset(prop, (0,), dtype="f4")   # as h5py defaults
                d.attrs.update(stored=data is not None, name=prop, type="double", default=0.0)


def test_pysph_hdf5_gives_the_api_answer(tmp_path):
    """Two particle arrays (boundary listed first), z not stored: the fluid is read, its
    time and dt from solver_data; another array by --array; a missing one names the
    arrays."""
    x, box = _state(cells=8)
    N = len(x)
    fluid = {"x": x[:, 0], "y": x[:, 1], "z": None, "m": np.full(N, 0.95),
             "h": np.full(N, 1.3), "rho": np.full(N, 1.0), "u": np.zeros(N)}
    wall = {"x": np.arange(5.0), "y": np.full(5, -1.0), "z": None, "m": np.ones(5),
            "h": np.full(5, 1.3)}
    _pysph_file(tmp_path / "run_2500.hdf5", {"boundary": wall, "fluid": fluid})
    snap = diagnose.read_snapshot(tmp_path / "run_2500.hdf5")
    assert snap["x"].shape == (N, 2) and snap["time"] == 2.5 and snap["dt"] == 1e-3
    ds = diagnose.main([str(tmp_path / "run_2500.hdf5"), "--dp", "1", "--box",
                        *map(str, box), "--out", str(tmp_path / "o"), "--quiet",
                        "--n-modes", "3"])
    ref = particle_modes(x, mass=0.95, h=1.3, dp=1.0, box=box, n_modes=3)
    np.testing.assert_allclose(ds.growth, ref.growth, rtol=1e-9)
    assert diagnose.read_snapshot(tmp_path / "run_2500.hdf5", array="boundary")["x"].shape \
        == (5, 2)
    with pytest.raises(ValueError, match="no particle array 'solid'; it has boundary, fluid"):
        diagnose.read_snapshot(tmp_path / "run_2500.hdf5", array="solid")
    _pysph_file(tmp_path / "two.hdf5", {"boundary": wall, "tank": fluid})
    with pytest.raises(ValueError, match="give --array NAME"):
        diagnose.read_snapshot(tmp_path / "two.hdf5")


def test_pvd_series_reads_the_snapshot_of_the_time_asked(tmp_path):
    """This project's --vtk output (NAME.pvd + NAME_vtk/*.vtu) read at a time gives the
    same particles as the netCDF of the same run at that time; a time not in the series
    is refused."""
    pytest.importorskip("meshio")
    import simulate
    ds = simulate.run("disk", grid=10, steps=20, snapshots=2, out=tmp_path / "d.nc", vtk=True,
                      progress=False)
    t1 = float(ds.time.values[1])
    a = diagnose.read_snapshot(tmp_path / "d.pvd", t1)
    b = diagnose.read_snapshot(tmp_path / "d.nc", t1)
    assert a["time"] == pytest.approx(t1) and a["x"].shape == b["x"].shape
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-12)
    for k in ("m", "h", "rho"):
        np.testing.assert_allclose(a[k], b[k], rtol=1e-12)
    with pytest.raises(ValueError, match="is not in"):
        diagnose.read_snapshot(tmp_path / "d.pvd", t1 + 0.123)


def test_a_stable_periodic_lattice_is_stable_not_its_translations(tmp_path, capsys):
    """A perfect periodic hexagonal lattice at an ε the engine finds stable over the whole
    zone: only the two translations (ω² = 0 to round-off) are near zero, and they are not
    growth (they were reported as 2 unstable modes with growth ~1e-8)."""
    kw = dict(kernel="wendland_c2", lattice="hexagonal", h_over_dp=1.3, rho_ratio=0.95,
              n=4.0, model="full", k_points=24)
    r = dispersion.critical_eps(eps=0.2, **kw)
    assert int(r.stable) == 1                                   # the engine's verdict
    x, box = get_lattice("hexagonal").supercell(8)
    f = tmp_path / "hex.npz"
    np.savez(f, x=x, m=np.full(len(x), 0.95 * np.sqrt(3) / 2), h=np.full(len(x), 1.3),
             box=box, dp=1.0)
    diagnose.main([str(f), "--kernel", "wendland_c2", "--eps", "0.2", "--n-modes", "6",
                   "--out", str(tmp_path / "out")])
    first = capsys.readouterr().out.splitlines()[0]
    assert "stable (0 of the 6 modes found grow)" in first, first
