"""What a new user met, each pinned by a test: the solver warns where the engine warns,
scenes estimate their memory and name the parameter given, files follow the umask,
``stress_state`` names its arrays, the compile note, progress only on a terminal."""
import os
import warnings

import numpy as np
import pytest

import dispersion
import simulate

K = np.linspace(0.05, np.pi * np.sqrt(2), 60)


def _engine_warns(xsph):
    """Does dispersion.omega2 warn for the rings' lattice (square, h = 1.5Δp, ρ̄ = ρ₀)
    at some k up to the zone corner, over directions 0 … 45°?"""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        for d in np.linspace(0, np.pi / 4, 7):
            dispersion.omega2(K, lattice="square", h_over_dp=1.5, n=4, eps=0.2,
                              rho_ratio=1.0, direction=d, model="full", xsph=xsph,
                              eos="linear")
    return any(issubclass(a.category, dispersion.XsphSignWarning) for a in w)


def _solver_warns(xsph):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        simulate.run("rings", xsph=xsph, dp=0.4, t_end=0.3, progress=False)
    return any(issubclass(a.category, dispersion.XsphSignWarning) for a in w)


def test_solver_warns_about_xsph_where_the_engine_does():
    """The engine's threshold ε_X* (bisected on omega2's warning) separates the solver's
    runs too: 0.9 ε_X* silent in both, 1.1 ε_X* and 5 warned by both."""
    lo, hi = 0.3, 3.0
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _engine_warns(mid) else (mid, hi)
    assert 0.5 < lo < 1.5
    for x, expect in ((0.9 * lo, False), (1.1 * hi, True), (5.0, True)):
        assert _engine_warns(x) is expect and _solver_warns(x) is expect, x


# ------------------------------------------------------------------ memory before work
@pytest.mark.parametrize("scene, params", [
    ("rings", dict(dp=0.005)),                          # 1.8e6 particles, 75 snapshots
    ("sinking_box", dict(dp=1e-4, t_end=0.001)),        # 2e7 particles
    ("elastic_lattice_mode", dict(cells=2000)),         # 4e6 particles
])
def test_scenes_estimate_their_memory_first(scene, params):
    """Refused with the estimate by the parameter check, before any particle is placed
    (these sizes ran for tens of seconds into gigabytes, or ended in numpy's "Unable to
    allocate")."""
    import importlib

    mod = importlib.import_module(f"simulate.scenes.{scene}")
    with pytest.raises(ValueError, match=r"GiB .*TENSILE_MAX_BYTES") as e:
        mod.validate(mod.Params(**params))
    name, value = next(iter(params.items()))
    if scene != "sinking_box":
        assert "particles" in str(e.value)
    if scene == "elastic_lattice_mode":
        assert str(e.value).startswith(f"{name}={value!r}")


def test_errors_name_the_parameter_given():
    with pytest.raises(ValueError, match=r"^h_over_dp=0\.5 is too small"):
        simulate.run("rings", h_over_dp=0.5, progress=False)
    with pytest.raises(ValueError, match=r"^cells=2000"):
        simulate.run("elastic_lattice_mode", cells=2000, progress=False)


# ----------------------------------------------------------------------- stress_state
def test_stress_state_names_the_state_and_the_arrays():
    with pytest.raises(ValueError, match=r"principal=\[10\.0, 0\.0\] \(state 0\)"):
        dispersion.stress_state([10, 0], 0, mu=0.22)
    with pytest.raises(ValueError, match=r"principal \(3 states\) and angle \(2 angles\)"):
        dispersion.stress_state([[0.03, 0], [0.01, 0], [0, 0]], [0.0, 1.0], mu=0.22)
    # one principal state at two angles: two states, the same density (a rotation does
    # not change the trace) and S rotated by the angle between them
    rho, S = dispersion.stress_state([0.03, 0.0], [0.0, 1.0], mu=0.22)
    assert rho.shape == (2,) and rho[0] == pytest.approx(rho[1], abs=1e-14)
    c, s = np.cos(1.0), np.sin(1.0)
    Q = np.array([[c, -s], [s, c]])
    assert np.allclose(S[1], Q @ S[0] @ Q.T, atol=1e-14)


# ------------------------------------------------------------------- files and output
def test_vtk_files_follow_the_umask(tmp_path):
    pytest.importorskip("meshio")
    from simulate.vtk import vtk_paths, write_vtk

    ds = simulate.run("disk", grid=10, steps=2, progress=False)
    old = os.umask(0o022)
    try:
        pvd = write_vtk(ds, tmp_path / "disk.nc")
    finally:
        os.umask(old)
    _, folder = vtk_paths(tmp_path / "disk.nc")
    files = [pvd] + sorted(folder.glob("*.vtu"))
    assert len(files) > 1
    for f in files:
        assert (os.stat(f).st_mode & 0o777) == 0o644, f


def test_progress_bar_only_on_a_terminal(capfd):
    """Not a terminal (pytest captures stderr): no dask bar in the log."""
    from studies._common import compute_chunks

    assert compute_chunks(lambda x: x * 2, [{"x": i} for i in range(3)],
                          scheduler="sync", progress=True) == [0, 2, 4]
    err = capfd.readouterr().err
    assert "Completed" not in err and "[" not in err


def test_first_compile_is_announced_once(tmp_path):
    """A fresh numba cache: the first compile prints the note once; importing alone
    (nothing compiled) says nothing."""
    import subprocess
    import sys

    from simulate.parallel import COMPILE_NOTE

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    code = ("import numba, simulate.parallel\n"
            "f = numba.njit(lambda x: x + 1); g = numba.njit(lambda x: x * 2)\n"
            "f(1); g(1)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, timeout=300, check=True)
    assert r.stderr.count(COMPILE_NOTE) == 1, r.stderr
    r = subprocess.run([sys.executable, "-c", "import simulate.parallel"],
                       capture_output=True, text=True, env=env, timeout=300, check=True)
    assert COMPILE_NOTE not in r.stderr


# -------------------------------------------------------------------- study commands
@pytest.mark.parametrize("argv", [
    ["sinking_box", "--dp", "0.5"],
    ["elastic_eps", "--quick", "--lattice", "cubic"],
    ["elastic_eps", "--from", "missing.nc"],
    ["elastic_eps", "--quick", "--k-points", "0"],
    ["speed_vs_error", "--quick", "--h", "0.3", "--problems", "dispersion"],
])
def test_study_commands_refuse_bad_input_in_one_line(argv, tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", f"studies.{argv[0]}", *argv[1:], "--out",
                        str(tmp_path / "o"), "--quiet"], capture_output=True, text=True,
                       timeout=600, check=False, cwd=str(tmp_path),
                       env=dict(os.environ, PYTHONPATH=os.getcwd()))
    lines = [x for x in r.stderr.strip().splitlines() if "Warning" not in x
             and not x.startswith("  warnings.warn")]
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert len(lines) == 1 and argv[-1].split(".")[0] in lines[0] or "k_points" in lines[0] \
        or "cubic" in lines[0] or "3x3" in lines[0], lines


# ------------------------------------------------------------------------ one quantity
def test_sound_speed_change_is_c_eps_over_c0_minus_one():
    """The table's "sound-speed change" is the Dataset's ``sound_speed_change`` and equals
    √(ω²(ε)/ω²(0)) − 1 of the longitudinal branch at k = K_LONG along x, from omega2."""
    from dispersion.critical.modes import K_LONG
    from figures.maps import answer_rows

    ds = dispersion.critical_eps(kernel="wendland_c2", lattice="hexagonal", h_over_dp=[1.3],
                                 n=4, rho_ratio=0.95, model="full", eps=0.2, k_points=12,
                                 n_directions=4, refine_iters=4)
    r = ds.squeeze()
    w = [dispersion.omega2([K_LONG], kernel="wendland_c2", lattice="hexagonal",
                           h_over_dp=1.3, n=4, eps=e, rho_ratio=0.95, direction=0.0,
                           model="full").real.max() for e in (0.0, 0.2)]
    want = float(np.sqrt(w[1] / w[0]) - 1)
    assert float(r.sound_speed_change) == pytest.approx(want, rel=1e-6, abs=1e-9)
    rec = float(r.eps_recommended)
    w_rec = dispersion.omega2([K_LONG], kernel="wendland_c2", lattice="hexagonal",
                              h_over_dp=1.3, n=4, eps=rec, rho_ratio=0.95, direction=0.0,
                              model="full").real.max()
    assert float(r.sound_speed_change_recommended) == pytest.approx(
        float(np.sqrt(w_rec / w[0]) - 1), abs=2e-3)            # ε just above ε_rec
    _, heads, blocks = answer_rows(ds)
    cell = blocks[0][1][0][heads.index("sound-speed change c(ε)/c(0) − 1")]
    assert cell == f"{100 * float(r.sound_speed_change_recommended):+.2g} %"


def test_an_end_without_a_witness_is_marked_and_explained():
    """Every table and answer marks an end the search could not witness (``end_witnessed``
    0) and says what the mark means; witnessed ends carry no mark."""
    from figures.maps import UNWITNESSED_NOTE, answer_markdown, answer_rows

    ds = dispersion.critical_eps(kernel="wendland_c2", lattice="hexagonal", h_over_dp=[1.3],
                                 n=4, rho_ratio=0.95, model="full", k_points=12,
                                 n_directions=4, refine_iters=4)
    title, heads, blocks = answer_rows(ds)
    col = heads.index("every branch stable for ε")
    assert "?" not in blocks[0][1][0][col] and UNWITNESSED_NOTE not in title
    w = ds.end_witnessed.copy()
    first_end = {d: 0 for d in w.dims if d not in ("interval", "side")}
    w[{**first_end, "interval": 0, "side": 1}] = 0
    marked = ds.assign(end_witnessed=w)
    end = float(ds.stable_end.values.ravel()[0])
    title, heads, blocks = answer_rows(marked)
    assert f"{end:.4g}?]" in blocks[0][1][0][col] and UNWITNESSED_NOTE in title
    assert UNWITNESSED_NOTE in answer_markdown(marked)
