"""Every study, found by discovery, run once at its tiny ``SMOKE`` size into a temporary
folder: its files describe themselves (units, long names, parameters as ``param_*``,
title/source/history/version), bad ``--out`` and ``--scheduler`` values end it in one line
with exit code 2 before any work, and the figures' doctest stand-ins match the real
files.  A new ``studies/NAME.py`` (or package) without ``SMOKE`` fails here."""
import importlib
import pkgutil
import re
import subprocess
import sys
import time

import matplotlib
import matplotlib.figure
import matplotlib.pyplot as plt
import matplotlib.text
import numpy as np
import pytest
import xarray as xr

import studies
from dispersion.io import check_described
from figures import _examples
from studies import _common

#: One worker runs this module (``--dist loadgroup``): its fixture runs every study once,
#: which each worker otherwise repeated (about 100 s each on 2 cores).
pytestmark = pytest.mark.xdist_group("study_smoke")

STUDIES = sorted(m.name for m in pkgutil.iter_modules(studies.__path__)
                 if not m.name.startswith("_"))
#: Functions that start the work of a study (patched to fail in the "before any work" tests).
WORK = ("compute", "compute_chunks", "compute_figure", "case_table", "quick_table",
        "spot_cases", "dt_cases", "unstable_cases", "jobs")


def _study(name):
    return importlib.import_module(f"studies.{name}")


#: Every text a figure draws (titles, labels, legends, captions, table cells), per study,
#: recorded as each figure is saved during the smoke runs.
DRAWN = {}


def _texts(fig):
    """The visible strings of a figure, walked from its artists."""
    return [t.get_text() for t in fig.findobj(matplotlib.text.Text)
            if t.get_visible() and t.get_text()]


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """{study: (output folder, seconds)} after running every study's SMOKE."""
    out = {}
    savefig = matplotlib.figure.Figure.savefig

    def recording(fig, fname, *args, **kwargs):
        DRAWN.setdefault(current, []).append((str(fname), _texts(fig)))
        return savefig(fig, fname, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(matplotlib.figure.Figure, "savefig", recording)
        for name in STUDIES:
            current = name
            folder = tmp_path_factory.mktemp(name)
            t0 = time.perf_counter()
            _study(name).main(list(_study(name).SMOKE) + ["--out", str(folder)])
            out[name] = (folder, time.perf_counter() - t0)
            plt.close("all")
    return out


@pytest.mark.parametrize("name", STUDIES)
def test_no_figure_says_none_or_nan(smoke, name):
    """Every figure a smoke run draws names its real parameters: no "None" or "nan" in
    any title, label, legend, caption or table cell (the map once said "None kernel")."""
    assert DRAWN.get(name), f"{name} saved no figure"
    bad = re.compile(r"\b(None|nan|NaN)\b")
    for fname, texts in DRAWN[name]:
        assert texts, fname
        for t in texts:
            assert not bad.search(t), (fname, t)


def test_discovery_finds_every_study_with_a_smoke_config():
    assert {"critical_eps", "cross_check", "dispersion_figures", "limits", "optimal_n",
            "paper_scenes"} <= set(STUDIES)
    for name in STUDIES:
        mod = _study(name)
        assert callable(mod.main), name
        assert isinstance(mod.SMOKE, list) and all(isinstance(a, str) for a in mod.SMOKE), name
        assert "--out" not in mod.SMOKE, name


@pytest.mark.parametrize("name", STUDIES)
def test_smoke_output_describes_itself(smoke, name):
    folder, _ = smoke[name]          # the time is reported, not asserted (no timed tests)
    files = sorted(folder.glob("*.nc"))
    assert files, f"{name} wrote no netCDF file"
    assert list(folder.glob("*.png")), f"{name} drew no figure"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")], "temporary left"
    for path in files:
        with xr.open_dataset(path, engine="scipy") as ds:
            check_described(ds)                       # units, long_name, global attrs
            assert ds.attrs["version"] == importlib.import_module("dispersion").__version__
            params = [k for k in ds.attrs if k.lower().startswith("param")]
            assert params and all(k.startswith("param_") for k in params), (path.name, params)
            assert "python -m studies." in ds.attrs["history"] or \
                "simulate.run" in ds.attrs["source"], path.name


def test_paper_scenes_smoke_files_and_figures(smoke):
    folder, _ = smoke["paper_scenes"]
    names = {p.name for p in folder.iterdir()}
    for f in ("fig7_disk_eps0.png", "fig8_disk_eps0.2.png", "fig9_velocity_t2.26_hfollows.png",
              "fig10_velocity_t2.94_hfollows.png", "fig11_central_density_hfixed.png",
              "paper_scenes_table.txt", "disk_eps0.0_seed1e-06.nc", "paper_scenes.nc"):
        assert f in names
    with xr.open_dataset(folder / "paper_scenes.nc", engine="scipy") as ds:
        assert ds.sizes["run"] == 2 + 8 + 1
        assert set(ds.file.values) <= names
    with xr.open_dataset(folder / "disk_eps0.0_seed1e-06.nc", engine="scipy") as ds:
        assert ds.x.attrs["units"] == "length" and ds.dim.values.tolist() == ["x", "y"]
        assert ds.attrs["param_eps"] == 0.0 and ds.attrs["param_seed"] == 1e-6


def test_cross_check_smoke_file(smoke):
    folder, _ = smoke["cross_check"]
    with xr.open_dataset(folder / "cross_check.nc", engine="scipy") as ds:
        assert ds.sizes["case"] == 2
        for m in ("paper", "longitudinal", "full_frozen", "full_local"):
            assert f"omega2_{m}" in ds and f"rel_diff_{m}" in ds and f"abs_diff_{m}" in ds
        assert ds.omega2_measured.attrs["units"] == "(c0/dp)^2"
        assert ds.attrs["param_table"] == "quick" and "summary_describes" in ds.attrs


@pytest.mark.parametrize("example, study, file", [
    (_examples.cross_check_example, "cross_check", "cross_check.nc"),
    (_examples.elastic_cross_check_example, "elastic_cross_check", "elastic_cross_check.nc"),
    (lambda: _examples.dispersion_example(5), "dispersion_figures", "fig5.nc"),
    (_examples.limits_example, "limits", "limits.nc"),
    (_examples.optimal_n_example, "optimal_n", "optimal_n.nc"),
    (_examples.rings_example, "rings", "rings_eps0.2_principal_xsph0.5.nc"),
])
def test_figure_stand_ins_match_the_real_files(smoke, example, study, file):
    """What the figures' doctests draw has the layout of what the studies write."""
    fake = example()
    with xr.open_dataset(smoke[study][0] / file, engine="scipy") as real:
        assert set(fake.variables) <= set(real.variables), set(fake.variables) - set(
            real.variables)
        for v in fake.variables:
            assert fake[v].dims == real[v].dims, v
        assert set(fake.attrs) <= set(real.attrs), set(fake.attrs) - set(real.attrs)


def _no_work(monkeypatch, name):
    _study(name)
    for mod in [m for key, m in list(sys.modules.items())
                if key == "studies" or key.startswith("studies.")]:
        for w in WORK:
            if hasattr(mod, w):
                monkeypatch.setattr(mod, w, lambda *a, **k: pytest.fail("work started"))


@pytest.mark.parametrize("name", STUDIES)
@pytest.mark.parametrize("kind", ["proc", "file", "empty"])
def test_unwritable_out_fails_before_any_work(tmp_path, monkeypatch, capsys, name, kind):
    """``/proc/x.nc`` (cannot be created), an existing file where the output folder is
    expected, and ``""``: exit code 2, one line naming --out, nothing run."""
    if kind == "file":
        (tmp_path / "x.nc").write_text("a file")
    out = {"proc": "/proc/x.nc", "file": str(tmp_path / "x.nc"), "empty": ""}[kind]
    _no_work(monkeypatch, name)
    with pytest.raises(SystemExit) as e:
        _study(name).main(list(_study(name).SMOKE) + ["--out", out])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err, err
    assert ("empty" in err) if kind == "empty" else (out in err and "not writable" in err)


def _takes_scheduler(name, capsys):
    with pytest.raises(SystemExit):
        _study(name).main(["--help"])
    text = capsys.readouterr().out
    assert "missing parent folders are created" in " ".join(text.split()), name
    return "--scheduler" in text


@pytest.mark.parametrize("name", STUDIES)
def test_unreachable_scheduler_fails_fast_naming_it(tmp_path, monkeypatch, capsys, name):
    if not _takes_scheduler(name, capsys):
        pytest.skip(f"{name} runs one vectorised call: no --scheduler")
    monkeypatch.setattr(_common, "CONNECT_TIMEOUT", 0.3)
    _no_work(monkeypatch, name)
    argv = [a for a in _study(name).SMOKE]
    if "--scheduler" in argv:
        i = argv.index("--scheduler")
        del argv[i:i + 2]
    with pytest.raises(SystemExit) as e:
        _study(name).main(argv + ["--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "tcp://127.0.0.1:1" in err, err


def test_unreachable_scheduler_on_the_command_line(tmp_path):
    """The real command with the real 3 s connection timeout: one line, no traceback,
    exit 2 (the subprocess timeout only guards against a hang; speed is not asserted)."""
    r = subprocess.run([sys.executable, "-m", "studies.optimal_n", "--scheduler",
                        "tcp://127.0.0.1:1", "--out", str(tmp_path)], capture_output=True,
                       text=True, timeout=300, check=False)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "tcp://127.0.0.1:1" in lines[0] and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())


def test_history_records_the_command(smoke):
    with xr.open_dataset(smoke["limits"][0] / "limits.nc", engine="scipy") as ds:
        line = ds.attrs["history"].splitlines()[-1]
        assert line.split(" ", 1)[1].startswith("python -m studies.limits --h 1.0 1.5 --n 4")
        assert np.isfinite(ds.error_1d_eps).all()


#: How an axis label states its units: "[1/Δp]", "(dimensionless)", "(%)" or mathtext
#: "$(c_0/\Delta p)^2$", "$(\Delta p/c_0)$".
UNIT_RE = r"\[.+\]|\((dimensionless|%)\)|\$\((c_0|\\Delta)"


def _axis_labels_have_units(fig):
    """Every axis that shows its tick labels is labelled with its units (a panel sharing
    an axis with its neighbour shows none)."""
    fig.canvas.draw()                                  # tick labels exist once drawn
    for ax in fig.axes:
        for ticks, label in ((ax.get_xticklabels(), ax.get_xlabel()),
                             (ax.get_yticklabels(), ax.get_ylabel())):
            if any(t.get_visible() and t.get_text() for t in ticks):
                assert re.search(UNIT_RE, label or ""), repr(label)


def test_expansion_figures_tell_the_runs_apart(smoke):
    """Fig. 9: a second panel holds v − ζ(t)x, on an axis fitted to it (not to v), with
    one curve per ε that differ; Fig. 11: all four runs drawn, plus a panel of midpoint
    minus leapfrog per ε; every axis has units; the captions name the seed, the viscosity
    and how h is set."""
    from figures import paper_sims as F

    folder, _ = smoke["paper_scenes"]
    f = {(e, i): folder / f"expansion_eps{e}_{i}_hfollows.nc"
         for e in (0.0, 0.2) for i in ("leapfrog", "midpoint")}
    fig = F.fig9(f[0.0, "leapfrog"], f[0.2, "leapfrog"])
    top, diff = fig.axes
    (lo, hi), (dlo, dhi) = top.get_ylim(), diff.get_ylim()
    assert dhi - dlo < 0.5 * (hi - lo)
    d0, d2 = (np.asarray(line.get_ydata()) for line in diff.get_lines()[:2])
    assert np.max(np.abs(d0 - d2)) > 0.01 * np.max(np.abs(d0))
    caption = top.get_title()
    assert "seed 1e-06" in caption and "viscosity α = 1" in caption and "h follows" in caption
    _axis_labels_have_units(fig)
    fig11 = F.fig11(f[0.0, "leapfrog"], f[0.2, "leapfrog"], f[0.0, "midpoint"],
                    f[0.2, "midpoint"])
    a, b, c = fig11.axes
    labels = [t.get_text() for t in a.get_legend().get_texts()]
    assert len(set(labels)) == 5 and len(a.get_lines()) == 5          # 4 runs + (4.3)
    assert len(c.get_lines()) == 2 and all("midpoint − leapfrog" in t.get_text()
                                           for t in c.get_legend().get_texts())
    assert "seed" in fig11._suptitle.get_text() and "viscosity" in fig11._suptitle.get_text()
    _axis_labels_have_units(fig11)
    fig7 = F.fig7(folder / "disk_eps0.0_seed1e-06.nc")
    _axis_labels_have_units(fig7)
    assert "seed 1e-06" in fig7.axes[0].get_title()
    plt.close("all")


def test_study_figures_label_every_axis_with_units(smoke):
    from figures import cross_check, dispersion_figs, limits_figs

    figs = [limits_figs.draw_limits(smoke["limits"][0] / "limits.nc"),
            limits_figs.draw_optimal_n(smoke["optimal_n"][0] / "optimal_n.nc"),
            cross_check.draw_parity(smoke["cross_check"][0] / "cross_check.nc"),
            dispersion_figs.fig5(smoke["dispersion_figures"][0] / "fig5.nc")]
    for fig in figs:
        _axis_labels_have_units(fig)
    plt.close("all")
