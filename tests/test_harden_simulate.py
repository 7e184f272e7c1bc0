"""Bad input, solver side: every scene parameter is type-checked before any work (a string
is never a bool, a bool never a number), h/Δp too small for the kernel and an aliased
lattice mode are refused naming them, a NaN/CFL stop names the particle and its position,
SIGINT/SIGTERM save the last good state, and ``--vtk`` writes ParaView files that read
back."""
from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

import dispersion
import simulate
from simulate import __main__ as cli
from simulate.model import Model
from simulate.scenes import get_scene, make_params
from simulate.scenes import lattice_mode as lm
from simulate.solver import SimulationError, _cfl_culprit, cfl_bound, integrate
from simulate.state import State
from simulate.terms import ContinuityDensity, EquationOfState
from simulate.terms.base import Term

ROOT = Path(__file__).resolve().parents[1]


def _fields(kind):
    """(scene, field) for every bool field, or every number field, of every scene."""
    out = []
    for scene in simulate.SCENES:
        for f in dataclasses.fields(get_scene(scene).Params):
            is_bool = isinstance(f.default, bool)
            is_num = (not is_bool and isinstance(f.default, (int, float))) or (
                f.default is None and f.metadata.get("type") in (int, float))
            if (kind == "bool" and is_bool) or (kind == "number" and is_num):
                out.append((scene, f.name))
    return out


@pytest.mark.parametrize("scene, name", _fields("bool"))
@pytest.mark.parametrize("value", ["False", "no", "", 2])
def test_every_bool_parameter_refuses_a_non_bool(monkeypatch, scene, name, value):
    mod = get_scene(scene)
    monkeypatch.setattr(mod, "build", lambda p: pytest.fail("work started"))
    with pytest.raises(ValueError, match=rf"{name} must be True or False"):
        simulate.run(scene, progress=False, **{name: value})


@pytest.mark.parametrize("scene, name", _fields("number"))
@pytest.mark.parametrize("value", [True, "1.3"])
def test_every_number_parameter_refuses_a_bool_or_string(monkeypatch, scene, name, value):
    mod = get_scene(scene)
    monkeypatch.setattr(mod, "build", lambda p: pytest.fail("work started"))
    with pytest.raises(ValueError, match=rf"^{name} must be a number"):
        simulate.run(scene, progress=False, **{name: value})


def test_the_bool_fields_found_are_the_issues():
    assert {("expansion_1d", "dp_follows_h"), ("disk", "positive_term"),
            ("lattice_mode", "local_R")} <= set(_fields("bool"))


def test_h_follows_is_gone_and_h_mode_is_a_choice():
    """The reported ``h_follows="False"`` (a string taken as True) is now the choice
    ``h_mode``: the old name and a string outside the choices are refused by name."""
    with pytest.raises(ValueError, match="h_follows"):
        simulate.run("expansion_1d", h_follows="False", progress=False)
    with pytest.raises(ValueError, match="h_mode"):
        simulate.run("expansion_1d", h_mode="False", progress=False)


def test_h_mode_fixed_keeps_h_and_variable_follows_the_expansion():
    """The option does what it says: with uniform expansion ρ = ρ₀/(1 + ζ₀t) (4.3),
    h = (h/Δp) m/ρ grows by 1 + ζ₀t = 1.2 at t = 0.2 in the interior; fixed h stays 0.15."""
    kw = dict(half_length=1.0, t_end=0.2, snapshot_dt=0.2, progress=False)
    fixed = simulate.run("expansion_1d", h_mode="fixed", **kw)
    follow = simulate.run("expansion_1d", h_mode="variable", **kw)
    mid = slice(5, 15)
    np.testing.assert_allclose(fixed.h.isel(time=-1).values, 0.15, rtol=0, atol=1e-15)
    np.testing.assert_allclose(follow.h.isel(time=-1, particle=mid).values, 0.15 * 1.2,
                               rtol=2e-2)


@pytest.mark.parametrize("scene, kw", [
    ("disk", dict(h_over_dp=0.5)), ("expansion_1d", dict(h_over_dp=0.5)),
    ("disk", dict(h_over_dp=0.3, kernel="quintic")),
    ("lattice_mode", dict(h_over_dp=0.5)),
])
def test_h_over_dp_too_small_for_the_kernel_is_refused_first(monkeypatch, scene, kw):
    mod = get_scene(scene)
    monkeypatch.setattr(mod, "build", lambda p: pytest.fail("work started"))
    with pytest.raises(ValueError, match=r"h_over_dp=0\.[35] is too small for kernel"):
        simulate.run(scene, progress=False, **kw)


def test_h_over_dp_just_above_a_longer_support_is_accepted():
    """1/3 < 0.4 < 1/2: fine for the quintic (support 3h), refused for the cubic spline."""
    p = make_params("disk", h_over_dp=0.4, kernel="quintic")
    get_scene("disk").validate(p)


def test_disk_cli_h_over_dp_half_is_one_line_before_work(capsys, monkeypatch):
    monkeypatch.setattr(get_scene("disk"), "build", lambda p: pytest.fail("work started"))
    assert cli.main(["disk", "--h-over-dp", "0.5", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "h_over_dp=0.5" in err and "W(dp) = 0" in err


def test_aliased_lattice_mode_is_refused_naming_mode_and_cells(monkeypatch):
    monkeypatch.setattr(dispersion, "omega2", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(ValueError, match=r"mode='100' aliases on cells=16.*as mode 4,0 "):
        lm.plan(make_params("lattice_mode", mode="100"))


@pytest.mark.parametrize("lattice, mode, cells, aliased", [
    ("square", (100, 0), 16, True), ("square", (3, -9), 16, True), ("square", (8, -8), 16, False),
    ("hexagonal", (8, 8), 16, True), ("hexagonal", (9, 2), 16, False),
    ("chain", (13,), 10, True), ("chain", (5,), 10, False)])
def test_a_mode_is_refused_exactly_when_a_shorter_k_moves_the_particles_alike(
        lattice, mode, cells, aliased):
    """Why the first Brillouin zone is the rule: by brute force over every integer mode
    of a window of twice the box's indices (−cells … cells), a refused mode has a shorter twin whose e^{ik·r} on the
    box's particles is identical (the box cannot tell them apart); an accepted one
    (hexagonal (9, 2) lies outside the index window −7..8 but inside the zone) has none."""
    lat = dispersion.get_lattice(lattice)
    x, box = lat.supercell(cells)
    box = np.asarray(box, float)
    k = 2 * np.pi * np.asarray(mode, float) / box
    grid = np.stack(np.meshgrid(*[np.arange(-cells, cells + 1)] * lat.dim,
                                indexing="ij"), -1).reshape(-1, lat.dim)
    ks = 2 * np.pi * grid / box
    same = np.all(np.abs(np.exp(1j * x @ ks.T) - np.exp(1j * x @ k)[:, None]) < 1e-9, axis=0)
    shortest = np.min(np.linalg.norm(ks[same], axis=1))
    assert (shortest < np.linalg.norm(k) * (1 - 1e-9)) == aliased
    p = make_params("lattice_mode", lattice=lattice, cells=cells, mode=",".join(map(str, mode)))
    if aliased:
        with pytest.raises(ValueError, match=rf"aliases on cells={cells}.*\|k\| = "
                                             rf"{shortest:.4g}/dp"):
            lm.check_mode(p)
    else:
        lm.check_mode(p)


@dataclass(frozen=True)
class _PoisonAfter(Term):
    """NaN in the acceleration of particle 3 after t = 0.05."""

    stage = "body"
    name = "poison"

    def __call__(self, ctx):
        a = np.zeros_like(ctx.state.v)
        if ctx.state.t > 0.05:
            a[3, 0] = np.nan
        ctx.add_rate("v", a)


def test_nan_stop_names_particle_index_and_position():
    s = State({"x": np.arange(10.0)[:, None], "v": np.zeros((10, 1)), "rho": np.ones(10),
               "m": np.ones(10), "h": np.full(10, 1.3)})
    model = Model(kernel="cubic_spline", dim=1,
                  terms=(ContinuityDensity(), EquationOfState(), _PoisonAfter()))
    with pytest.raises(SimulationError, match=r"'v' at particle 3 \(x = \[3\.\d*\]\)"):
        integrate(model, s, dt=0.01, steps=100, progress=False)


def test_cfl_culprit_is_the_particle_with_the_smallest_bound():
    """The particle named by a CFL stop has the smallest h/(c + 0.6(αc + βμ)) or
    0.25√(h/|a|), written out here per particle; its bound is cfl_bound's."""
    rng = np.random.default_rng(3)
    n = 50
    h, c = rng.uniform(0.5, 1.5, n), rng.uniform(0.5, 2, n)
    acc = rng.normal(size=(n, 2)) * rng.uniform(0, 50, (n, 1))
    ctx = SimpleNamespace(h=h, aux={"c": c, "visc": (0.1, 0.2), "mu_max": 0.3},
                          rates={"v": acc})
    state = SimpleNamespace(x=rng.normal(size=(n, 2)))
    per = [min(h[a] / (c[a] + 0.6 * (0.1 * c[a] + 0.2 * 0.3)),
               0.25 * np.sqrt(h[a] / np.hypot(*acc[a]))) for a in range(n)]
    a, where = _cfl_culprit(ctx, state)
    assert a == int(np.argmin(per)) and where.startswith(f"particle {a} (x = [")
    assert per[a] == pytest.approx(cfl_bound(ctx), rel=1e-12)


_CHILD = textwrap.dedent("""
    import signal
    import sys
    # as from a terminal: a CI runner or a `cmd &` shell may start us with SIGINT ignored,
    # which the solver then respects (it never overrides an ignored signal)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import simulate.solver as s
    orig = s._health
    def health(*a, **k):
        r = orig(*a, **k)
        if len(a) > 3:                               # inside the time loop
            health.calls += 1
            if health.calls == 20:                   # step 19 checked: signal from here on
                print("IN LOOP", flush=True)
        return r
    health.calls = 0
    s._health = health
    from simulate.__main__ import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), pytest.param(
    signal.SIGTERM, 143, marks=pytest.mark.slow)])   # the same path: one in the default run
def test_signal_saves_the_last_good_state(tmp_path, sig, code):
    """Ctrl-C (SIGINT) or SIGTERM in the middle of `python -m simulate disk --out x.nc`:
    one line "interrupted by SIG… at step N, t = …", the file is a readable netCDF whose
    last snapshot is the state after N steps — equal to an uninterrupted N-step run."""
    out = tmp_path / "sub" / "x.nc"
    args = ["disk", "--grid", "16", "--steps", "1000000",
            "--threads", "1", "--quiet", "--out", str(out)]
    env = dict(os.environ, SIMULATE_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    try:
        assert proc.stdout.readline().strip() == "IN LOOP"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == code, err
    # (a cold numba cache adds its one-line compile notice: not part of the stop message)
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("simulate: compiling")]
    assert len(lines) == 1 and f"interrupted by {sig.name} at step" in lines[0], err
    assert f"last good state saved to {out}" in lines[0] and "Traceback" not in err
    with xr.open_dataset(out, engine="scipy") as ds:
        n = int(ds.attrs["steps_done"])
        assert n >= 19
        assert ds.attrs["status"].startswith(f"interrupted: interrupted by {sig.name}")
        assert f"step {n}, t = " in lines[0]
        assert ds.x.attrs["units"] == "length"
        last = ds.x.isel(time=-1).values
        t_last = float(ds.time[-1])
    ref = simulate.run("disk", grid=16, steps=n, snapshots=1, progress=False, threads=1)
    assert float(ref.time[-1]) == pytest.approx(t_last, rel=1e-12)
    np.testing.assert_allclose(last, ref.x.isel(time=-1).values, rtol=0, atol=1e-14)


def test_vtk_files_read_back_and_the_pvd_lists_every_snapshot(tmp_path):
    meshio = pytest.importorskip("meshio")
    out = tmp_path / "runs" / "d.nc"
    assert cli.main(["disk", "--grid", "10", "--steps", "6", "--snapshots", "3", "--quiet",
                     "--out", str(out), "--vtk"]) == 0
    with xr.open_dataset(out, engine="scipy") as ds:
        ds = ds.load()
    root = ET.parse(tmp_path / "runs" / "d.pvd").getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    assert [float(s.get("timestep")) for s in sets] == ds.time.values.tolist()
    for k, s in enumerate(sets):
        mesh = meshio.read(tmp_path / "runs" / s.get("file"))
        np.testing.assert_array_equal(mesh.points[:, :2], ds.x.isel(time=k).values)
        assert np.all(mesh.points[:, 2] == 0)
        np.testing.assert_array_equal(mesh.point_data["rho"], ds.rho.isel(time=k).values)
        np.testing.assert_array_equal(mesh.point_data["v"][:, :2], ds.v.isel(time=k).values)
        assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == ds.sizes["particle"]


def test_vtk_needs_meshio_and_out_checked_before_work(tmp_path, monkeypatch, capsys):
    import simulate.vtk as vtk
    monkeypatch.setattr(get_scene("disk"), "build", lambda p: pytest.fail("work started"))
    assert cli.main(["disk", "--quiet", "--vtk"]) == 2
    assert "needs out" in capsys.readouterr().err
    monkeypatch.setattr(vtk.importlib.util, "find_spec", lambda name: None)
    assert cli.main(["disk", "--quiet", "--vtk", "--out", str(tmp_path / "a.nc")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "meshio" in err and "tensile[vtk]" in err
    assert list(tmp_path.iterdir()) == []


def test_help_says_parent_folders_are_created_and_names_vtk(capsys):
    with pytest.raises(SystemExit):
        cli.main(["disk", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "missing parent folders are created" in text and "--vtk" in text


@pytest.mark.parametrize("scene, kw", [("disk", dict(grid=100000)),
                                       ("expansion_1d", dict(dp=1e-9)),
                                       ("lattice_mode", dict(lattice="cubic", cells=2000))])
def test_a_run_too_large_for_memory_is_refused_before_any_particle(monkeypatch, scene, kw):
    mod = get_scene(scene)
    monkeypatch.setattr(mod, "build", lambda p: pytest.fail("work started"))
    monkeypatch.setattr(np, "meshgrid", lambda *a, **k: pytest.fail("allocated"))
    with pytest.raises(ValueError, match=r"particles .* would need about [\d.]+ TiB"):
        simulate.run(scene, progress=False, **kw)


def test_the_default_runs_fit_the_memory_estimate():
    for scene in simulate.SCENES:
        get_scene(scene).validate(make_params(scene))
