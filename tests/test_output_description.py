"""Every scene's output describes itself (:func:`dispersion.io.check_described`): units and
long names on every variable, parameters as ``param_*``, the ``dim`` coordinate x/y/z,
title/source/history/version; and the helpers themselves (units algebra, prefixes,
writability checks) behave as documented."""
import numpy as np
import pytest
import xarray as xr

import simulate
from dispersion import io

#: A tiny run of every scene (a new scene must be added here, and so described).
TINY = {"expansion_1d": dict(half_length=1.0, t_end=0.05),
        "disk": dict(grid=8, steps=4),
        "lattice_mode": dict(cells=8, mode="4,0", t_end=0.5),
        "sinking_box": dict(dp=0.04, t_end=0.004, snapshot_dt=0.002),
        "rings": dict(dp=0.4, t_end=0.5),
        "elastic_lattice_mode": dict(cells=10, periods=0.1, steps_per_period=60),
        "glass": dict(cells=8, t_end=0.5)}


def test_every_scene_is_checked():
    assert set(simulate.SCENES) == set(TINY)


@pytest.mark.parametrize("scene", sorted(TINY))
def test_scene_output_describes_itself(tmp_path, scene):
    ds = simulate.run(scene, progress=False, out=tmp_path / "o.nc", **TINY[scene])
    io.check_described(ds)
    with xr.open_dataset(tmp_path / "o.nc", engine="scipy") as saved:
        io.check_described(saved)
        assert not [k for k in saved.attrs if k.startswith("param") and
                    not k.startswith("param_")]
        assert saved.attrs["param_eps"] == ds.attrs["param_eps"]
        if "dim" in saved.dims:
            assert saved.dim.values.tolist() == list("xyz"[:saved.sizes["dim"]])


def test_units_follow_the_scene_unit_system():
    """lattice_mode works in dp = rho0 = c0 = 1, the disk in its own length/time/mass
    (2D), the expansion in its own (1D: density is mass/length, pressure a force)."""
    lat = simulate.run("lattice_mode", progress=False, **TINY["lattice_mode"])
    assert [lat[v].attrs["units"] for v in ("x", "v", "rho", "P", "time", "E_kin")] == [
        "dp", "c0", "rho0", "rho0 c0^2", "dp/c0", "rho0 c0^2 dp^2"]
    disk = simulate.run("disk", progress=False, **TINY["disk"])
    assert [disk[v].attrs["units"] for v in ("x", "v", "rho", "P")] == [
        "length", "length/time", "mass/length^2", "mass/time^2"]
    exp = simulate.run("expansion_1d", progress=False, **TINY["expansion_1d"])
    assert [exp[v].attrs["units"] for v in ("rho", "P", "momentum")] == [
        "mass/length", "length mass/time^2", "length mass/time"]


@pytest.mark.parametrize("dims, system, dim, expected", [
    ((1, 0, 0), "reduced", 2, "dp"), ((0, -2, 0), "reduced", 3, "c0^2/dp^2"),
    ("density", "reduced", 3, "rho0"), ((0, 0, 1), "reduced", 3, "rho0 dp^3"),
    ((0, 0, 0), "scene", 2, "1"), ("pressure", "scene", 3, "mass/(length time^2)"),
])
def test_units_of(dims, system, dim, expected):
    """Reduced units: length^a time^b mass^c = dp^(a+b+dc) c0^(-b) rho0^c (mass = rho0 dp^d,
    time = dp/c0), written out independently here."""
    assert io.units_of(dims, system=system, dim=dim) == expected


def test_describe_keeps_own_attrs_renames_dots_and_rejects_collisions():
    ds = xr.Dataset({"omega2_x": ("k", [1.0], {"units": "custom"}), "flag": ("k", [True])},
                    coords={"k": [0.5]}, attrs={"momentum.eps": 0.2, "eps": 0.1, "units": "u"})
    out = io.describe(ds, title="t", source="s", param_names=("eps",))
    assert out.omega2_x.attrs["units"] == "custom" and out.flag.attrs["units"] == "1"
    assert out.attrs["momentum_eps"] == 0.2 and out.attrs["param_eps"] == 0.1
    assert out.attrs["unit_system"] == "u" and "units" not in out.attrs
    with pytest.raises(ValueError, match="both become 'param_eps'"):
        io.describe(xr.Dataset(attrs={"param.eps": 1, "param_eps": 2}), title="t", source="s")
    with pytest.raises(ValueError, match="omega2_x: no long_name"):
        io.check_described(out)
    with pytest.raises(ValueError, match="title must be a non-empty string"):
        io.describe(ds, title="", source="s")


def test_history_appends():
    a = io.describe(xr.Dataset(), title="t", source="first")
    b = io.describe(a, title="t", source="second")
    lines = b.attrs["history"].splitlines()
    assert len(lines) == 2 and lines[0].endswith("first") and lines[1].endswith("second")


@pytest.mark.parametrize("path, kind, needle", [
    ("/proc/x.nc", "file", "not writable"), ("/proc/x/y", "folder", "not writable"),
    ("", "file", "is empty"), (True, "folder", "must be a path"),
])
def test_check_writable_rejects(path, kind, needle):
    with pytest.raises(ValueError, match=needle):
        io.check_writable(path, kind=kind, name="out")


def test_simulate_out_is_checked_before_any_work(tmp_path, monkeypatch):
    """``simulate.run(..., out=...)`` with a folder, "" or /proc: ValueError naming it,
    before the scene is built."""
    from simulate.scenes import disk

    monkeypatch.setattr(disk, "build", lambda p: pytest.fail("work started"))
    for out, needle in ((tmp_path, "is a folder"), ("", "is empty"),
                        ("/proc/x.nc", "not writable")):
        with pytest.raises(ValueError, match=needle):
            simulate.run("disk", out=out, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_netcdf3_attribute_types_survive(tmp_path):
    """param_* values that netCDF3 cannot hold (bool, None, tuples) are stored as
    int / "" / 1-D arrays and read back."""
    ds = io.describe(xr.Dataset({"a": ("n", np.arange(2.0))}), title="t", source="s",
                     params={"flag": True, "none": None, "pair": (1, 2)},
                     units={"a": "1"}, long_names={"a": "a", "n": "n"})
    p = io.atomic_to_netcdf(ds, tmp_path / "a.nc")
    with xr.open_dataset(p, engine="scipy") as back:
        assert back.attrs["param_flag"] == 1 and back.attrs["param_none"] == ""
        assert back.attrs["param_pair"].tolist() == [1, 2]
