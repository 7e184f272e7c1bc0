"""Study: the weighted box sinking into a wave tank, ε = 0 against ε = 0.2, at several resolutions (sec. 5, Fig. 14).

``python -m studies.sinking_box [--dp 0.02,0.01] [--out DIR] [--scheduler ...]`` runs the
``sinking_box`` scene (SI units, :mod:`simulate.scenes.sinking_box`) with ε = 0 and
ε = 0.2 at each Δp (default 0.02 and 0.01 m: ≈ 500 and 2000 fluid particles, about 15 s
and 2 min on one core; add 0.0075 for a third resolution), as independent dask tasks
(local processes by default, ``--scheduler tcp://host:port`` for a cluster), saves each
run's Dataset, and reports per resolution:

* the box trajectory difference between ε = 0 and 0.2: max over t ≤ t_end of
  |y_box(0.2) − y_box(0)|, relative to the box's drop by then (the paper: ~1 %);
* where and when P < 0: the first time the fluid pressure falls below −0.05 ρ₀gH, the
  share of the P < −0.05 ρ₀gH particles at t = 0.28 s that are in the wave's tip (above
  the still-water level, right of the box), and the place of the minimum;
* the velocity difference between the two runs at t = 0.28 s, particle by particle (both
  start from the same state): rms |v(0.2) − v(0)| / rms |v(0)| away from the tip and in it;
* the resolution dependence: the box bottom at 0.28 s and the velocity field at each Δp
  (``resolution`` rows: the change against the finest).

Figures (:mod:`figures.tank_figs`, from the saved files only): Fig. 14 (velocity vectors
at 0.28 s, both ε) and the box trajectories; ``--gif`` also an animation of the finest
ε = 0.2 run.  Summary: ``sinking_box.nc`` (self-describing) and ``sinking_box_table.txt``.
``--quick`` runs tiny versions (smoke test).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

import simulate
from dispersion.io import atomic_savefig, atomic_write_text

from ._common import add_common_args, cli, closing, compute_chunks, connect, fail, output_dir, save

__all__ = ["SMOKE", "jobs", "main", "run_job", "compare"]

#: A tiny run for the smoke test of every study.
SMOKE = ["--quick", "--quiet", "--scheduler", "sync"]

#: Time of Fig. 14 and of the comparisons (s).
T_FIG = 0.28
#: Negative-pressure threshold in units of ρ₀gH (below the SPH pressure noise of the
#: still tank, tests/test_sinking_box.py).
P_NEG = 0.05

_QUICK = dict(t_end=0.03, snapshot_dt=0.01)


def _file(dp, eps):
    return f"sinking_box_dp{dp:g}_eps{eps:g}.nc"


def jobs(dps=(0.02, 0.01), *, quick=False):
    """The runs: one ``run_job`` keyword dict per (Δp, ε) (without ``folder``).

    Examples
    --------
    >>> [j["file"] for j in jobs((0.02,))]
    ['sinking_box_dp0.02_eps0.nc', 'sinking_box_dp0.02_eps0.2.nc']
    """
    out = []
    for dp in ((0.04,) if quick else dps):
        for eps in (0.0, 0.2):
            params = dict(dp=float(dp), eps=eps, **(_QUICK if quick else {}))
            out.append(dict(file=_file(dp, eps), params=params))
    return out


def run_job(*, file, folder, params):
    """Run one case into ``folder/file`` (atomically); return its file name and status."""
    ds = simulate.run("sinking_box", out=Path(folder) / file, progress=False, threads=1,
                      **params)
    return {"file": file, "status": ds.attrs["status"]}


def _tip(x, p, kind):
    """Fluid particles of the wave's tip: above the still water, right of the box."""
    H = p["param_depth"]
    right = p["param_box_x0"] + p["param_box_width"]
    return (kind == 0) & (x[:, 1] > H + 0.5 * p["dp"]) & (x[:, 0] > right)


def _near_boundary(x, p, box_bottom):
    """Fluid within 2h of a wall or of the box surface (the boundary-force layers)."""
    h2 = 2 * p["param_h_over_dp"] * p["dp"]
    L = p["param_tank_length"]
    near = (x[:, 1] < h2) | (x[:, 0] < h2) | (x[:, 0] > L - h2)
    x0, x1 = p["param_box_x0"], p["param_box_x0"] + p["param_box_width"]
    y0, y1 = box_bottom, box_bottom + p["param_box_height"]
    dx = np.maximum(np.maximum(x0 - x[:, 0], x[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - x[:, 1], x[:, 1] - y1), 0.0)
    return near | (np.hypot(dx, dy) < h2)


def _cell_mean(x, v, L, top, size):
    """Mean velocity per square cell of side ``size`` (NaN where empty)."""
    nx, ny = int(np.ceil(L / size)), int(np.ceil(top / size))
    ix = np.clip((x[:, 0] / size).astype(int), 0, nx - 1)
    iy = np.clip((x[:, 1] / size).astype(int), 0, ny - 1)
    c = ix * ny + iy
    n = np.bincount(c, minlength=nx * ny)
    out = np.stack([np.bincount(c, v[:, k], nx * ny) for k in range(2)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return out / n[:, None], n


def _at(ds, t):
    k = int(np.argmin(np.abs(ds.time.values - t)))
    return ds.isel(time=k)


def compare(f0, f2, t=T_FIG):
    """The numbers of one resolution from the ε = 0 and ε = 0.2 files (module docstring).

    Returns a dict of floats (NaN where undefined, e.g. no P < 0)."""
    a, b = xr.open_dataset(f0), xr.open_dataset(f2)
    try:
        p = a.attrs
        nf = int(p["n_fluid"])
        rho0gH = p["param_rho0"] * p["param_g"] * p["param_depth"]
        t = min(t, float(a.time.values[-1]), float(b.time.values[-1]))
        drop = float(a.box_bottom.values[0] - a.box_bottom.values[-1])
        n = min(a.sizes["time"], b.sizes["time"])
        dy = np.abs(b.box_position.values[:n, 1] - a.box_position.values[:n, 1])
        out = {"dp": float(p["dp"]), "t": t, "drop_eps0": drop,
               "drop_eps02": float(b.box_bottom.values[0] - b.box_bottom.values[-1]),
               "bottom_t_eps0": float(_at(a, t).box_bottom), "bottom_t_eps02":
               float(_at(b, t).box_bottom), "traj_diff": float(np.max(dy)),
               "traj_diff_rel": float(np.max(dy) / drop) if drop > 0 else np.nan}
        for tag, ds in (("eps0", a), ("eps02", b)):
            neg = ds.P_min.values < -P_NEG * rho0gH
            st = ds.step_time.values
            out[f"t_neg_{tag}"] = float(st[np.argmax(neg)]) if np.any(neg) else np.nan
            s = _at(ds, t)
            kind = s.kind.values[:nf] if "time" in ds.kind.dims else ds.kind.values[:nf]
            x = s.x.values[:nf]
            P = s.P.values[:nf]
            negp = (kind == 0) & (P < -P_NEG * rho0gH)
            tip = _tip(x, p, kind)
            wall = _near_boundary(x, p, float(s.box_bottom)) & ~tip
            out[f"n_neg_{tag}"] = float(np.sum(negp))
            for where, sel in (("tip", tip), ("wall", wall), ("bulk", ~tip & ~wall)):
                out[f"neg_in_{where}_{tag}"] = float(np.sum(negp & sel) / np.sum(negp)) \
                    if np.any(negp) else np.nan
            # first snapshot with P < 0 in the tip
            t_tip = np.nan
            for k in range(ds.sizes["time"]):
                sk = ds.isel(time=k)
                kk = sk.kind.values[:nf] if "time" in ds.kind.dims else kind
                xk = sk.x.values[:nf]
                if np.any(_tip(xk, p, kk) & (sk.P.values[:nf] < -P_NEG * rho0gH)):
                    t_tip = float(sk.time)
                    break
            out[f"t_neg_tip_{tag}"] = t_tip
            out[f"p_min_{tag}"] = float(s.p_min) / rho0gH
            out[f"p_min_x_{tag}"] = float(s.p_min_x)
            out[f"p_min_y_{tag}"] = float(s.p_min_y)
            out[f"n_lost_{tag}"] = float(ds.attrs["n_lost"])
        sa, sb = _at(a, t), _at(b, t)
        kind = sa.kind.values[:nf] if "time" in a.kind.dims else a.kind.values[:nf]
        both = (kind == 0) & ((sb.kind.values[:nf] if "time" in b.kind.dims
                               else b.kind.values[:nf]) == 0)
        va, vb = sa.v.values[:nf], sb.v.values[:nf]
        tip = _tip(sa.x.values[:nf], p, kind) & both
        away = both & ~tip
        size = 4 * p["dp"]
        top = p["param_wall_height"]
        L = p["param_tank_length"]
        ca, na = _cell_mean(sa.x.values[:nf][both], va[both], L, top, size)
        cb, nb = _cell_mean(sb.x.values[:nf][both], vb[both], L, top, size)
        ctip, _ = _cell_mean(sa.x.values[:nf][both], tip[both][:, None] * np.ones((1, 2)),
                             L, top, size)
        full = (na >= 4) & (nb >= 4)
        for tag, sel in (("away", full & (ctip[:, 0] == 0)), ("tip", full & (ctip[:, 0] > 0))):
            if np.any(sel):
                num = np.sqrt(np.mean(np.sum((cb[sel] - ca[sel]) ** 2, axis=1)))
                den = np.sqrt(np.mean(np.sum(ca[sel] ** 2, axis=1)))
                out[f"dvc_{tag}"] = float(num / den)
            else:
                out[f"dvc_{tag}"] = np.nan
        for tag, sel in (("away", away), ("tip", tip)):
            if np.any(sel):
                num = np.sqrt(np.mean(np.sum((vb[sel] - va[sel]) ** 2, axis=1)))
                den = np.sqrt(np.mean(np.sum(va[sel] ** 2, axis=1)))
                out[f"dv_{tag}"] = float(num / den)
                out[f"n_{tag}"] = float(np.sum(sel))
            else:
                out[f"dv_{tag}"], out[f"n_{tag}"] = np.nan, 0.0
        return out
    finally:
        a.close()
        b.close()


_UNITS = {"dp": ("m", "particle spacing"), "t": ("s", "comparison time"),
          "drop_eps0": ("m", "box drop by t_end, eps = 0"),
          "drop_eps02": ("m", "box drop by t_end, eps = 0.2"),
          "bottom_t_eps0": ("m", "box bottom at t, eps = 0"),
          "bottom_t_eps02": ("m", "box bottom at t, eps = 0.2"),
          "traj_diff": ("m", "max |y_box(0.2) - y_box(0)| over the snapshots"),
          "traj_diff_rel": ("1", "traj_diff / drop_eps0"),
          "dv_away": ("1", "rms |v(0.2) - v(0)| / rms |v(0)| at t away from the tip"),
          "dv_tip": ("1", "the same in the tip (above still water, right of the box)"),
          "dvc_away": ("1", "rms |<v>(0.2) - <v>(0)| / rms |<v>(0)| of the 4 dp cell means, "
                            "cells without tip particles"),
          "dvc_tip": ("1", "the same for cells holding tip particles"),
          "n_away": ("1", "particles away from the tip"), "n_tip": ("1", "tip particles")}
for _tag, _e in (("eps0", "eps = 0"), ("eps02", "eps = 0.2")):
    _UNITS.update({f"t_neg_{_tag}": ("s", f"first time P < -{P_NEG} rho0 g H, {_e}"),
                   f"n_neg_{_tag}": ("1", f"particles with P < -{P_NEG} rho0 g H at t, {_e}"),
                   f"neg_in_tip_{_tag}": ("1", f"share of them in the tip, {_e}"),
                   f"neg_in_wall_{_tag}": ("1", f"share within 2h of a wall or the box, {_e}"),
                   f"neg_in_bulk_{_tag}": ("1", f"share elsewhere, {_e}"),
                   f"t_neg_tip_{_tag}": ("s", f"first snapshot with P < -{P_NEG} rho0 g H in "
                                              f"the tip, {_e}"),
                   f"p_min_{_tag}": ("1", f"minimum pressure at t / (rho0 g H), {_e}"),
                   f"p_min_x_{_tag}": ("m", f"x of the minimum, {_e}"),
                   f"p_min_y_{_tag}": ("m", f"y of the minimum, {_e}"),
                   f"n_lost_{_tag}": ("1", f"fluid particles that left the tank, {_e}")})


def _summary(rows):
    data = {k: ("dp", np.array([r[k] for r in rows], float),
                {"units": u, "long_name": ln}) for k, (u, ln) in _UNITS.items() if k != "dp"}
    return xr.Dataset(data, coords={"dp": ("dp", np.array([r["dp"] for r in rows]),
                                           {"units": "m", "long_name": "particle spacing"})})


def _table(rows):
    lines = [f"{'dp (m)':>7s} {'drop':>7s} {'traj diff':>9s} {'rel':>6s} "
             f"{'t P<0 any':>9s} {'t P<0 tip':>9s} {'P<0 at t: tip/wall/bulk':>24s} "
             f"{'Pmin/rho0gH':>11s} {'dv away':>7s} {'dv tip':>6s} {'dvc away':>8s} "
             f"{'dvc tip':>7s} {'bottom@t':>8s} {'lost':>4s}"]
    for r in rows:
        for tag, e in (("eps0", "0"), ("eps02", "0.2")):
            first = tag == "eps0"
            lead = (f"{r['dp']:7.4f} {r['drop_eps0']:7.4f} {r['traj_diff']:9.2e} "
                    f"{r['traj_diff_rel']:6.2%}" if first else " " * 33)
            lines.append(
                f"{lead} {r[f't_neg_{tag}']:9.3f} {r[f't_neg_tip_{tag}']:9.3f} "
                f"{r[f'neg_in_tip_{tag}']:8.2f}/{r[f'neg_in_wall_{tag}']:.2f}/"
                f"{r[f'neg_in_bulk_{tag}']:.2f}{'':7s} {r[f'p_min_{tag}']:11.2f} "
                + (f"{r['dv_away']:7.3f} {r['dv_tip']:6.3f} {r['dvc_away']:8.3f} "
                   f"{r['dvc_tip']:7.3f}" if first else " " * 32)
                + f" {r[f'bottom_t_{tag}']:8.4f} {int(r[f'n_lost_{tag}']):4d}  eps={e}")
    lines.append(f"t = {rows[0]['t']:g} s (Fig. 14).  drop: eps = 0 box drop by t_end; traj "
                 "diff: max |y_box(0.2) - y_box(0)| over the snapshots, rel: / drop.  t P<0: "
                 f"first step with P < -{P_NEG} rho0 g H anywhere / first snapshot with it in "
                 "the tip (above still water, right of the box); P<0 at t: share of those "
                 "particles in the tip, within 2h of a wall or the box, elsewhere; dv: rms "
                 "|v(0.2) - v(0)| / rms |v(0)| per particle at t; dvc: the same of 4 dp cell "
                 "means; lost: fluid particles that left the tank.")
    if len(rows) > 1:
        f = rows[-1]
        lines.append(f"resolution (against the finest dp = {f['dp']:g} m):")
        for r in rows[:-1]:
            lines.append(f"  dp = {r['dp']:g}: box bottom at t differs by "
                         f"{r['bottom_t_eps0'] - f['bottom_t_eps0']:+.4f} m (eps 0), "
                         f"{r['bottom_t_eps02'] - f['bottom_t_eps02']:+.4f} m (eps 0.2)")
    return "\n".join(lines)


def _figures(folder, dps, gif=False):
    import matplotlib.pyplot as plt

    from figures import tank_figs as F

    def draw(fig, name):
        atomic_savefig(fig, folder / name)
        plt.close(fig)
    fine = dps[-1]
    draw(F.fig14(folder / _file(fine, 0.0), folder / _file(fine, 0.2), t=T_FIG),
         "fig14_velocity_t0.28.png")
    draw(F.trajectories({dp: (folder / _file(dp, 0.0), folder / _file(dp, 0.2)) for dp in dps}),
         "box_trajectory.png")
    if gif:
        F.animation(folder / _file(fine, 0.2), folder / "sinking_box_eps0.2.gif")


def main(argv=None):
    """Command line (``python -m studies.sinking_box --help``); returns the summary rows."""
    ap = argparse.ArgumentParser(prog="python -m studies.sinking_box",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--dp", default="0.02,0.01",
                    help="comma-separated particle spacings in m, coarse to fine "
                         "(default 0.02,0.01; 0.0075 adds ~4 min per eps on one core)")
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    ap.add_argument("--gif", action="store_true", help="also the animation (GIF)")
    add_common_args(ap, name="sinking_box", local="processes")
    args = ap.parse_args(argv)
    try:
        try:
            dps = sorted({float(s) for s in args.dp.split(",") if s.strip()}, reverse=True)
        except ValueError:
            raise ValueError(f"--dp must be comma-separated numbers, got {args.dp!r}") from None
        if not dps or min(dps) <= 0:
            raise ValueError(f"--dp must be positive spacings, got {args.dp!r}")
        folder = output_dir(args.out)
        scheduler = connect(args.scheduler or "processes")
    except ValueError as exc:
        fail(ap, exc)
    if args.quick:
        dps = [0.04]
    todo = jobs(dps, quick=args.quick)
    with closing(scheduler):
        done = compute_chunks(run_job, [dict(j, folder=str(folder)) for j in todo],
                              scheduler=scheduler, progress=not args.quiet)
    bad = [d for d in done if d["status"] != "ok"]
    rows = [compare(folder / _file(dp, 0.0), folder / _file(dp, 0.2)) for dp in dps]
    _figures(folder, dps, gif=args.gif)
    text = _table(rows)
    if bad:
        text += "\nSTOPPED runs: " + "; ".join(f"{d['file']}: {d['status']}" for d in bad)
    print(text)                                       # --quiet silences the progress bar only
    atomic_write_text(text + "\n", folder / "sinking_box_table.txt")
    save(_summary(rows), folder / "sinking_box.nc", source="python -m studies.sinking_box",
         argv=argv, title="Monaghan (2000) sec. 5: weighted box sinking into a wave tank, "
                          "eps = 0 against 0.2", params={"quick": args.quick,
                                                         "dp": ",".join(f"{d:g}" for d in dps)},
         units={k: u for k, (u, _) in _UNITS.items()},
         comment="one row per particle spacing; each run's own Dataset is "
                 "sinking_box_dp<dp>_eps<eps>.nc in the same folder; SI units")
    return rows


if __name__ == "__main__":
    cli(main, "python -m studies.sinking_box")
