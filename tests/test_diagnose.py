"""``python -m studies.diagnose``: reads each format, asks for missing fields by name, exits
2 with one line on bad input, and finds the same fastest mode as the API."""
import subprocess
import sys

import numpy as np
import pytest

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
