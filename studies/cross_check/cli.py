"""Command line of the cross-check: ``python -m studies.cross_check [--help]``."""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from dispersion.io import param_attrs
from simulate.scenes import lattice_mode

from .._common import add_common_args, closing, connect, fail, output_dir, print_table, save
from . import elastic
from .analysis import attrs_from_summary, select, summarise
from .cases import (
    ABS_TOL,
    DEFAULTS,
    FLUID_GROUPS,
    GROUPS,
    PREDICTIONS,
    REL_TOL,
    TABLES,
    case_table,
    check_int,
    check_names,
    check_run_options,
    dt_cases,
    hmode_cases,
    quick_table,
    spot_cases,
    unstable_cases,
)
from .run import check_scheduler, compute

__all__ = ["main", "print_summary"]


def print_summary(ds, summ, elapsed):
    """Print the tables of :func:`~studies.cross_check.analysis.summarise`."""
    tab = select(ds, ds.group == "table")
    if summ["models"]:
        print(f"\n{tab.sizes['case']} table cases; match = |Δω²| <= max({REL_TOL:g}·|ω²|, "
              f"{ABS_TOL:g}); relative errors over |ω²| >= 0.01")
        rows = [[m, f"{v['match']}/{v['cases']}", v["median_rel"], v["max_rel"],
                 v["max_abs_small"], v["max_abs_dt0"], v["paper_point_max_rel"]]
                for m, v in summ["models"].items()]
        print_table(rows, ["model", "match", "median rel", "max rel", "max abs |w2|<.01",
                           "max abs dt0", "paper pt rel"])
        print("model(s) matching every case:", ", ".join(summ["describes"]) or "none")
        for z in summ["null_modes"]:
            print(f"not run (null mode, |ω²| = {abs(z['omega2_planned']):.1e} <= "
                  f"{lattice_mode.NULL_OMEGA2_REL:g} x the lattice's largest): {z}")
        # a short per-case table: the paper's point on the square lattice
        sel = select(tab, (tab.kernel == "cubic_spline") & (tab.lattice == "square")
                      & (tab.h_over_dp == 1.3) & (tab.eps == 0.2) & (tab.rho_ratio == 0.95))
        if sel.sizes.get("case", 0):
            print("\npaper's point (cubic spline, square, h/dp=1.3, n=4, eps=0.2, rho=0.95):")
            rows = [[str(sel["mode"].values[i]), str(sel.branch.values[i]), sel.k.values[i],
                     sel.omega2_measured.values[i]]
                    + [sel[f"omega2_{m}"].values[i] for m in PREDICTIONS]
                    for i in range(sel.sizes["case"])]
            print_table(rows, ["mode", "branch", "k", "measured"] + list(PREDICTIONS))
    for d in summ["dt_order"]:
        print(f"\ndt order ({d['branch']} mode {d['mode']}, ω² = {d['omega2_full_local']:.4g}):"
              f" fit {d['order_fit']:.3f}, model-free {np.round(d['order_model_free'], 3)}; "
              f"rel err {np.array2string(np.asarray(d['rel_err']), precision=2)} at "
              f"{d['steps_per_period']} steps/period; phase-corrected spread "
              f"{d['dt0_spread_rel']:.1e}")
    if summ["spot"]:
        print("\ncritical-eps spot checks (full model, R local, longitudinal branch, n=4, "
              "rho=0.95):")
        rows = [[s["kernel"], s["h_over_dp"], s["eps_crit_map"], s["k_star"], s["mode"],
                 s["cells"], s["k"], s["eps_crit_k"], s["side"], s["eps"],
                 s["omega2_measured"], s["growth_factor"], "ok" if s["ok"] else "FAIL"]
                for s in summ["spot"]]
        print_table(rows, ["kernel", "h", "eps_c map", "k*", "mode", "cells", "k", "eps_c(k)",
                           "side", "eps", "w2 meas", "max|a|/a0", ""])
    if summ["unstable"]:
        print("\nbranch with eps_c = inf (transverse, tension): growth rates")
        rows = [[u["eps"], u["mode"], u["branch"], u["growth_measured"],
                 u["growth_full_local"], u["growth_map"], u["rel_err"]]
                for u in summ["unstable"]]
        print_table(rows, ["eps", "mode", "branch", "measured", "full_local", "map", "rel err"])
    if summ.get("hmode"):
        print("\nh modes (full model, R local; the engine's h_mode, density, dp_follows_h):")
        rows = [[h["h_mode"], h["density"], "follows h" if h["dp_follows_h"] else "fixed",
                 h["lattices"], f"{h['match']}/{h['cases']}", h["growing"], h["max_rel"],
                 h["max_rel_dt0"], h["max_abs_small"]] for h in summ["hmode"]]
        print_table(rows, ["h_mode", "density", "dp of f", "lattices", "match", "growing",
                           "max rel", "max rel dt0", "max abs |w2|<.01"])
    if "run_capped" in ds and int(ds.run_capped.sum()):
        print(f"\n{int(ds.run_capped.sum())} runs shortened by the scene to 12 e-foldings of "
              f"the box's fastest-growing mode (variable run_capped)")
    print(f"\n{ds.sizes['case']} runs in {elapsed:.1f} s wall "
          f"({float(ds.wall_time.sum()):.1f} s of solver time)")


def _parser():
    p = argparse.ArgumentParser(
        prog="python -m studies.cross_check",
        description="Measure omega^2 of lattice eigenmodes on the time-domain solver and "
                    "compare every dispersion model, fluid and elastic (default ~3 min on 2 "
                    "cores: the fluid groups ~1 min, the elastic group's 384 cases ~141 s "
                    "in one process).")
    add_common_args(p, name="cross_check", local="processes")
    p.add_argument("--table", choices=TABLES, default="default",
                   help="default: designed subset; full: the whole product; quick: 9 cases "
                        "(and 6 h-mode cases of the hmode group, 60 otherwise; 7 elastic "
                        "cases, 384 otherwise)")
    p.add_argument("--full", action="store_true", help="same as --table full")
    p.add_argument("--groups", default=",".join(GROUPS),
                   help=f"comma-separated subset of {','.join(GROUPS)} (default all)")
    p.add_argument("--steps-per-period", type=int, default=DEFAULTS["steps_per_period"])
    p.add_argument("--periods", type=float, default=DEFAULTS["periods"])
    p.add_argument("--t-cap", type=float, default=DEFAULTS["t_cap"])
    p.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"],
                   help="seeded mode amplitude in dp (default 1e-5)")
    p.add_argument("--delta", type=float, default=DEFAULTS["delta"],
                   help="spot checks at eps_c (1 -/+ delta)")
    p.add_argument("--max-cases", type=int, default=None,
                   help="run only the first N cases of the fluid groups and of the elastic "
                        "group (smoke tests)")
    p.add_argument("--no-figure", action="store_true")
    return p


def main(argv=None):
    """Command line: run, save ``cross_check.nc`` (+ figure), print the tables.

    Bad input (a value, an unwritable ``--out``, a scheduler address that does not
    answer) ends it before any run: one line on stderr, exit code 2.
    """
    p = _parser()
    args = p.parse_args(argv)
    try:
        groups = tuple(g for g in args.groups.split(",") if g)
        check_names("group", groups, GROUPS)
        check_run_options(steps_per_period=args.steps_per_period, periods=args.periods,
                          t_cap=args.t_cap, amplitude=args.amplitude, delta=args.delta)
        check_scheduler(args.scheduler)
        if args.max_cases is not None:
            check_int("--max-cases", args.max_cases, 1)
        out = output_dir(args.out)
        scheduler = connect(args.scheduler or "processes")
    except ValueError as exc:
        fail(p, exc)
    table = "full" if args.full else args.table
    fluid = [g for g in groups if g in FLUID_GROUPS]
    out_ds = {}
    with closing(scheduler):
        if fluid:
            out_ds["fluid"] = _run_fluid(args, fluid, table, scheduler, out, argv)
        if "elastic" in groups:
            out_ds["elastic"] = _run_elastic(args, table, scheduler, out, argv)
    return out_ds["fluid"] if "fluid" in out_ds else out_ds["elastic"]


def _run_fluid(args, groups, table, scheduler, out, argv):
    """The fluid groups: run, save ``cross_check.nc`` (+ figure), print the tables."""
    t0 = time.perf_counter()
    cases = []
    if "table" in groups:
        cases += quick_table() if table == "quick" else case_table(full=table == "full")
    if "dt" in groups:
        cases += dt_cases()
    if "spot" in groups:
        cases += spot_cases(delta=args.delta)
    if "unstable" in groups:
        cases += unstable_cases()
    if "hmode" in groups:
        cases += hmode_cases(quick=table == "quick")
    if args.max_cases is not None:
        cases = cases[:args.max_cases]
    print(f"{len(cases)} runs ({', '.join(groups)}; table {table})", file=sys.stderr)
    ds = compute(cases, steps_per_period=args.steps_per_period, periods=args.periods,
                 t_cap=args.t_cap, amplitude=args.amplitude, scheduler=scheduler,
                 progress=not args.quiet)
    elapsed = time.perf_counter() - t0
    ds.attrs.update({**param_attrs({"table": table, "groups": ",".join(groups)}),
                     "elapsed_s": elapsed, "scheduler": str(args.scheduler or "processes")})
    kw = dict(title=ds.attrs["title"], source="python -m studies.cross_check", argv=argv)
    path = save(ds, out / "cross_check.nc", **kw)     # saved before any summary
    summ = summarise(ds)
    ds.attrs.update(attrs_from_summary(summ))
    path = save(ds, out / "cross_check.nc", **kw)
    if not args.no_figure:
        from figures.cross_check import parity_plot
        parity_plot(path, out / "cross_check.png")
    print_summary(ds, summ, elapsed)
    print(f"wrote {path}")
    return ds


def _run_elastic(args, table, scheduler, out, argv):
    """The elastic group: run, save ``elastic_cross_check.nc`` (+ figure), print its
    table (the quick set with ``--table quick``, else the full set)."""
    t0 = time.perf_counter()
    set_name = "quick" if table == "quick" else "full"
    cases = elastic.case_list(set_name)[:args.max_cases]
    print(f"{len(cases)} elastic cases (set {set_name})", file=sys.stderr)
    ds = elastic.compute(cases, scheduler=scheduler, progress=not args.quiet)
    elapsed = time.perf_counter() - t0
    summ = elastic.summarise(ds)
    ds.attrs.update({**param_attrs({"set": set_name}), "elapsed_s": elapsed,
                     "scheduler": str(args.scheduler or "processes")})
    ds.attrs.update({f"summary_{k}": v for k, v in summ.items() if not isinstance(v, dict)})
    path = save(ds, out / "elastic_cross_check.nc", title=ds.attrs["title"],
                source="python -m studies.cross_check", argv=argv)
    if not args.no_figure:
        from figures.cross_check import elastic_parity_plot
        elastic_parity_plot(path, out / "elastic_cross_check.png")
    elastic.print_results(ds, summ)
    print(f"\n{ds.sizes['case']} elastic cases in {elapsed:.1f} s wall; wrote {path}")
    return ds
