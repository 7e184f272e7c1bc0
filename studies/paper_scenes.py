"""Study: the paper's fluid scenes (disk, 1D expansion) saved as .nc with Figs 7–11 (≈ 1 min on 2 cores).

``python -m studies.paper_scenes [--out DIR]`` (default ``out/paper_scenes/``) runs

* the disk (50×50 grid, 1000 steps) with ε = 0 and ε = 0.2, and the disk again
  with seed displacements 1e-8, 1e-6 (default) and 1e-4 Δp for both ε;
* the 1D expansion with ε = 0 and 0.2, both integrators, h following the
  expansion (default) and h fixed; and ε = 0 with seeds 0, 1e-8 … 1e-2 Δp;

as independent dask tasks (local processes by default, ``--scheduler tcp://host:port``
for a cluster; the same numbers either way), saves every run's Dataset (atomically,
by :func:`simulate.run`), draws Figs 7–11 from the saved files
(:mod:`figures.paper_sims`) and prints a table (clumping fraction, velocity error at
t = 2.26, central-density error up to t = 5, onset of the ε = 0 departure), also saved
as ``paper_scenes.nc`` (self-describing) and ``paper_scenes_table.txt``.  ``--quick``
runs tiny versions (smoke test).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

import simulate
from dispersion.io import atomic_savefig, atomic_write_text
from simulate.scenes.expansion_1d import exact_rho, exact_zeta

from ._common import add_common_args, cli, closing, compute_chunks, connect, fail, output_dir, save

__all__ = ["SMOKE", "jobs", "main", "run_job"]

#: A tiny run for the smoke test of every study.
SMOKE = ["--quick", "--quiet", "--scheduler", "sync"]

#: Times of the velocity figures (Figs 9, 10) and the density comparison (Fig. 11).
T_VELOCITY, T_VELOCITY_CENTRE, T_RHO = 2.26, 2.94, 5.0

_ROW = {  # (units, long_name) of the summary variables, on dim "run"
    "scene": (None, "scene"), "case": (None, "what varies in this run"),
    "file": (None, "the run's netCDF file in the output folder"),
    "clumping": ("1", "disk: share of particles with nearest neighbour < dp/2 after the last "
                      "step; expansion: share of interior (|x0| < 0.6 L) gaps < half the "
                      "mean gap at t_end"),
    "min_gap": ("1", "disk: r_min/dp; expansion: min/mean interior gap at t_end"),
    "v_err": ("1", f"max |v - zeta x|/|zeta x| for 0.03 L < |x0| < 0.6 L at t = {T_VELOCITY}"),
    "rho_err": ("1", f"max |rho_centre/rho_exact - 1| for t <= {T_RHO}, (4.3)"),
    "onset": ("time", "first t with the central density 10 % off (4.3); NaN: never"),
}


def _expansion_metrics(ds, *, t_v=T_VELOCITY, t_rho=T_RHO, inner=6.0):
    a = ds.attrs
    out = {}
    if t_v in set(np.round(ds.time.values, 9)):
        s = ds.sel(time=t_v)
        x0 = ds.x0.values
        lim = inner * a["param_half_length"] / 10.0
        sel = (np.abs(x0) > 0.05 * lim) & (np.abs(x0) < lim)
        vex = exact_zeta(t_v, a["param_zeta0"]) * s.x.values[sel]
        out["v_err"] = float(np.max(np.abs(s.v.values[sel] - vex) / np.abs(vex)))
    else:
        out["v_err"] = float("nan")
    t = ds.step_time.values
    err = np.abs(ds.rho_centre.values / exact_rho(t, a["param_rho0"], a["param_zeta0"]) - 1)
    out["rho_err"] = float(np.max(err[t <= t_rho + 1e-9]))
    out["onset"] = float(t[np.argmax(err > 0.1)]) if np.any(err > 0.1) else float("nan")
    interior = np.abs(ds.x0.values) < 0.6 * a["param_half_length"]
    gaps = np.diff(np.sort(ds.x.isel(time=-1).values[interior]))
    out["clumping"] = float(np.mean(gaps < 0.5 * gaps.mean()))
    out["min_gap"] = float(gaps.min() / gaps.mean())
    return out


def run_job(*, scene, case, file, folder, params):
    """Run one scene into ``folder/file`` (atomically) and return its summary row."""
    ds = simulate.run(scene, out=Path(folder) / file, progress=False, **params)
    row = {"scene": scene, "case": case, "file": file}
    if scene == "disk":
        row.update(clumping=float(ds.attrs["clumping_fraction"]),
                   min_gap=float(ds.r_min.values[-1] / ds.attrs["dp"]),
                   v_err=float("nan"), rho_err=float("nan"), onset=float("nan"))
    else:
        row.update(_expansion_metrics(ds))
    return row


def jobs(*, quick=False):
    """The runs of the study: a list of ``run_job`` keyword dicts (without ``folder``).

    Examples
    --------
    >>> len(jobs()), len(jobs(quick=True))
    (19, 11)
    """
    disk_kw = dict(grid=12, steps=20) if quick else {}
    exp_kw = dict(half_length=2.0, t_end=2.3) if quick else {}
    out = []
    for seed in ((1e-6,) if quick else (1e-8, 1e-6, 1e-4)):
        for eps in (0.0, 0.2):
            out.append(dict(scene="disk", case=f"eps={eps} seed={seed:g}dp",
                            file=f"disk_eps{eps}_seed{seed:g}.nc",
                            params=dict(eps=eps, seed=seed, **disk_kw)))
    for h_mode in ("variable", "fixed"):
        tag = "follows" if h_mode == "variable" else "fixed"
        for integ in ("leapfrog", "midpoint"):
            for eps in (0.0, 0.2):
                out.append(dict(scene="expansion_1d", case=f"eps={eps} {integ} h_{tag}",
                                file=f"expansion_eps{eps}_{integ}_h{tag}.nc",
                                params=dict(eps=eps, integrator=integ, h_mode=h_mode,
                                            **exp_kw)))
    # ε = 0: how the onset depends on the seed size
    for seed in ((1e-6,) if quick else (0.0, 1e-8, 1e-6, 1e-4, 1e-2)):
        out.append(dict(scene="expansion_1d", case=f"eps=0.0 seed={seed:g}dp",
                        file=f"expansion_eps0.0_seed{seed:g}.nc",
                        params=dict(eps=0.0, seed=seed, **exp_kw)))
    return out


def _figures(folder):
    """Figs 7–11 from the saved files (atomically)."""
    import matplotlib.pyplot as plt

    from figures import paper_sims as F

    def draw(fig, name):
        atomic_savefig(fig, folder / name)
        plt.close(fig)
    draw(F.fig7(folder / "disk_eps0.0_seed1e-06.nc"), "fig7_disk_eps0.png")
    draw(F.fig8(folder / "disk_eps0.2_seed1e-06.nc"), "fig8_disk_eps0.2.png")
    for tag in ("follows", "fixed"):
        f = {(e, i): folder / f"expansion_eps{e}_{i}_h{tag}.nc"
             for e in (0.0, 0.2) for i in ("leapfrog", "midpoint")}
        pair = (f[0.0, "leapfrog"], f[0.2, "leapfrog"])
        draw(F.fig9(*pair), f"fig9_velocity_t2.26_h{tag}.png")
        draw(F.fig10(*pair), f"fig10_velocity_t2.94_h{tag}.png")
        draw(F.fig11(*pair, f[0.0, "midpoint"], f[0.2, "midpoint"]),
             f"fig11_central_density_h{tag}.png")


def _table(rows):
    head = (f"{'scene':13s} {'case':27s} {'clumping':>9s} {'min gap*':>10s} "
            f"{'v err t=2.26':>12s} {'rho_c err t<=5':>14s} {'onset t':>8s}")
    lines = [head] + [f"{r['scene']:13s} {r['case']:27s} {r['clumping']:9.4f} "
                      f"{r['min_gap']:10.4f} {r['v_err']:12.2e} {r['rho_err']:14.2e} "
                      f"{r['onset']:8.2f}" for r in rows]
    lines.append("clumping: disk: share of particles with nearest neighbour < dp/2 after the "
                 "last step; expansion: share of interior (|x0| < 0.6 L) gaps < half the mean gap "
                 "at t_end.  *min gap: disk r_min/dp, expansion min/mean interior gap.  v err: "
                 "max |v - zeta x|/|zeta x| for 0.03 L < |x0| < 0.6 L; rho_c err: max over t <= 5; "
                 "onset: first t with the central density 10 % off (4.3).")
    return "\n".join(lines)


def _summary(rows):
    data = {}
    for k, (units, long_name) in _ROW.items():
        vals = [r[k] for r in rows]
        arr = np.asarray(vals, dtype=str if isinstance(vals[0], str) else float)
        data[k] = ("run", arr, {"long_name": long_name} | ({"units": units} if units else {}))
    return xr.Dataset(data, coords={"run": ("run", np.arange(len(rows)),
                                            {"long_name": "run index", "units": "1"})})


def main(argv=None):
    """Command line (``python -m studies.paper_scenes --help``); returns the table rows."""
    ap = argparse.ArgumentParser(prog="python -m studies.paper_scenes",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    add_common_args(ap, name="paper_scenes", local="processes")
    args = ap.parse_args(argv)
    try:
        folder = output_dir(args.out)
        scheduler = connect(args.scheduler or "processes")
    except ValueError as exc:
        fail(ap, exc)
    todo = jobs(quick=args.quick)
    with closing(scheduler):
        rows = compute_chunks(run_job, [dict(j, folder=str(folder)) for j in todo],
                              scheduler=scheduler, progress=not args.quiet)
    _figures(folder)
    text = _table(rows)
    print(text)
    atomic_write_text(text + "\n", folder / "paper_scenes_table.txt")
    save(_summary(rows), folder / "paper_scenes.nc", source="python -m studies.paper_scenes",
         argv=argv, title="Monaghan (2000) section 4 fluid scenes: disk and 1D expansion "
                          "summary", params={"quick": args.quick},
         comment="one run per row; each run's own Dataset is the file named in 'file'; "
                 "time in the expansion scene's time unit")
    return [(r["scene"], r["case"], r["clumping"], r["min_gap"], r["v_err"], r["rho_err"])
            for r in rows]


if __name__ == "__main__":
    cli(main, "python -m studies.paper_scenes")
