"""Study: the paper's fluid scenes (disk, 1D expansion) saved as .nc with Figs 7–11 (~4 min).

``python -m studies.paper_scenes --out DIR`` runs

* the disk (50×50 grid, 1000 steps) with ε = 0 and ε = 0.2, and the disk again
  with seed displacements 1e-8, 1e-6 (default) and 1e-4 Δp for both ε;
* the 1D expansion with ε = 0 and 0.2, both integrators, h following the
  expansion (default) and h fixed; and ε = 0 with seeds 0, 1e-8 … 1e-2 Δp;

saves every Dataset, draws Figs 7–11 from the saved files
(:mod:`figures.paper_sims`) and prints a table (clumping fraction, velocity
error at t = 2.26, central-density error up to t = 5), also written to
``DIR/paper_scenes_table.txt``.  ``--quick`` runs tiny versions (smoke test).
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import simulate
from simulate.scenes.expansion_1d import exact_rho, exact_zeta


def _expansion_metrics(ds, *, t_v=2.26, t_rho=5.0, inner=6.0):
    out = {}
    if t_v in set(np.round(ds.time.values, 9)):
        s = ds.sel(time=t_v)
        x0 = ds.x0.values
        lim = inner * ds.attrs["param.half_length"] / 10.0
        sel = (np.abs(x0) > 0.05 * lim) & (np.abs(x0) < lim)
        vex = exact_zeta(t_v, ds.attrs["param.zeta0"]) * s.x.values[sel]
        out["v_err"] = float(np.max(np.abs(s.v.values[sel] - vex) / np.abs(vex)))
    else:
        out["v_err"] = float("nan")
    t = ds.step_time.values
    sel = t <= t_rho + 1e-9
    ex = exact_rho(t[sel], ds.attrs["param.rho0"], ds.attrs["param.zeta0"])
    out["rho_err"] = float(np.max(np.abs(ds.rho_centre.values[sel] / ex - 1)))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m studies.paper_scenes", description=__doc__)
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    from figures import paper_sims as F

    os.makedirs(args.out, exist_ok=True)
    prog = not args.quiet
    path = lambda name: os.path.join(args.out, name)  # noqa: E731
    disk_kw = dict(grid=12, steps=20) if args.quick else {}
    exp_kw = dict(half_length=2.0, t_end=2.3) if args.quick else {}
    rows = []
    # ---- disk
    disk = {}
    for seed in ((1e-6,) if args.quick else (1e-8, 1e-6, 1e-4)):
        for eps in (0.0, 0.2):
            name = f"disk_eps{eps}_seed{seed:g}.nc"
            ds = simulate.run("disk", eps=eps, seed=seed, out=path(name), progress=prog,
                              **disk_kw)
            disk[eps, seed] = path(name)
            rows.append(("disk", f"eps={eps} seed={seed:g}dp", ds.attrs["clumping_fraction"],
                         float(ds.r_min.values[-1] / ds.attrs["dp"]), np.nan, np.nan))
    F.fig7(disk[0.0, 1e-6]).savefig(path("fig7_disk_eps0.png"), dpi=120)
    F.fig8(disk[0.2, 1e-6]).savefig(path("fig8_disk_eps0.2.png"), dpi=120)
    # ---- 1D expansion
    exp = {}
    for h_follows in (True, False):
        for integ in ("leapfrog", "midpoint"):
            for eps in (0.0, 0.2):
                name = f"expansion_eps{eps}_{integ}_h{'follows' if h_follows else 'fixed'}.nc"
                ds = simulate.run("expansion_1d", eps=eps, integrator=integ, h_follows=h_follows,
                                  out=path(name), progress=prog, **exp_kw)
                exp[eps, integ, h_follows] = path(name)
                m = _expansion_metrics(ds)
                interior = np.abs(ds.x0.values) < 0.6 * ds.attrs["param.half_length"]
                xs = np.sort(ds.x.isel(time=-1).values[interior])
                gaps = np.diff(xs)
                rows.append(("expansion_1d", f"eps={eps} {integ} h_{'follows' if h_follows else 'fixed'}",
                             float(np.mean(gaps < 0.5 * gaps.mean())), float(gaps.min() / gaps.mean()),
                             m["v_err"], m["rho_err"]))
    # ---- 1D expansion, ε = 0: how the onset depends on the seed size
    for seed in ((1e-6,) if args.quick else (0.0, 1e-8, 1e-6, 1e-4, 1e-2)):
        name = f"expansion_eps0.0_seed{seed:g}.nc"
        ds = simulate.run("expansion_1d", eps=0.0, seed=seed, out=path(name), progress=prog,
                          **exp_kw)
        m = _expansion_metrics(ds)
        t = ds.step_time.values
        err = np.abs(ds.rho_centre.values / exact_rho(t, ds.attrs["param.rho0"],
                                                      ds.attrs["param.zeta0"]) - 1)
        onset = float(t[np.argmax(err > 0.1)]) if np.any(err > 0.1) else float("nan")
        rows.append(("expansion_1d", f"eps=0.0 seed={seed:g}dp onset t={onset:.2f}", np.nan,
                     np.nan, m["v_err"], m["rho_err"]))
    for hf in (True, False):
        tag = "hfollows" if hf else "hfixed"
        pair = (exp[0.0, "leapfrog", hf], exp[0.2, "leapfrog", hf])
        F.fig9(*pair).savefig(path(f"fig9_velocity_t2.26_{tag}.png"), dpi=120)
        F.fig10(*pair).savefig(path(f"fig10_velocity_t2.94_{tag}.png"), dpi=120)
        F.fig11(*pair, exp[0.0, "midpoint", hf], exp[0.2, "midpoint", hf]).savefig(
            path(f"fig11_central_density_{tag}.png"), dpi=120)
    head = (f"{'scene':13s} {'case':34s} {'clumping':>9s} {'min gap*':>10s} "
            f"{'v err t=2.26':>12s} {'rho_c err t<=5':>14s}")
    lines = [head] + [f"{a:13s} {b:34s} {c:9.4f} {d:10.4f} {e:12.2e} {f:14.2e}"
                      for a, b, c, d, e, f in rows]
    lines.append("clumping: disk: share of particles with nearest neighbour < dp/2 after the "
                 "last step; expansion: share of interior (|x0| < 0.6 L) gaps < half the mean gap "
                 "at t_end.  *min gap: disk r_min/dp, expansion min/mean interior gap.  v err: "
                 "max |v - zeta x|/|zeta x| for 0.03 L < |x0| < 0.6 L; rho_c err: max over t <= 5; "
                 "onset: first t with the central density 10 % off (4.3).")
    text = "\n".join(lines)
    print(text)
    with open(path("paper_scenes_table.txt"), "w") as fh:
        fh.write(text + "\n")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
