"""Command line of the work–precision study: ``python -m studies.speed_vs_error [--help]``."""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from dispersion.io import param_attrs

from .._common import add_common_args, closing, connect, fail, output_dir, print_table, save
from .cases import DEFAULTS, INTEGRATORS, PROBLEMS, check_options, jobs, settings
from .run import compute

__all__ = ["main", "print_summary"]


def _floats(name, values, *, integer=False, positive=True):
    if values is None:
        return None
    out = []
    for v in values:
        try:
            x = int(v) if integer else float(v)
        except ValueError:
            raise ValueError(f"{name}: not {'an integer' if integer else 'a number'}: "
                             f"{v!r}") from None
        if not np.isfinite(x) or (x <= 0 if positive else x < 0):
            raise ValueError(f"{name} must be {'positive' if positive else '>= 0'}, got {v!r}")
        out.append(x)
    if len(out) < (3 if name in ("--dt", "--ratios", "--steps", "--k-points") else 1):
        raise ValueError(f"{name} needs at least 3 values to fit an order, got {values!r}")
    return tuple(out)


def _parser():
    p = argparse.ArgumentParser(
        prog="python -m studies.speed_vs_error",
        description="Work-precision: error against wall time of the solver (1D expansion "
                    "against (4.2)-(4.4), lattice-mode omega^2 against the engine) over dt, "
                    "dp and the integrators, and of the critical-eps map over its "
                    "resolution settings (default ~3 min on one free core; --quick ~1 min).")
    add_common_args(p, name="speed_vs_error", local="sync (serial: clean timings)")
    p.add_argument("--quick", action="store_true",
                   help="three resolutions per series and a cheaper reference map")
    p.add_argument("--problems", default=",".join(PROBLEMS),
                   help=f"comma-separated subset of {','.join(PROBLEMS)} (default all)")
    p.add_argument("--integrators", default=",".join(INTEGRATORS),
                   help=f"comma-separated subset of {','.join(INTEGRATORS)} (default all)")
    p.add_argument("--repeat", type=int, default=DEFAULTS["repeat"],
                   help="time every call this many times, keep the minimum (default 1)")
    p.add_argument("--dt", nargs="+", help=f"expansion time steps (default "
                   f"{' '.join(map(str, DEFAULTS['exp_dt']))})")
    p.add_argument("--ratios", nargs="+", help=f"expansion h/dp at fixed h (default "
                   f"{' '.join(map(str, DEFAULTS['exp_ratios']))})")
    p.add_argument("--steps", nargs="+", help=f"lattice steps per period (default "
                   f"{' '.join(map(str, DEFAULTS['lat_steps']))})")
    p.add_argument("--k-points", nargs="+", help=f"critical-eps map k_points (default "
                   f"{' '.join(map(str, DEFAULTS['disp_k_points']))})")
    p.add_argument("--refine-iters", nargs="+", help=f"critical-eps map refine_iters "
                   f"(default {' '.join(map(str, DEFAULTS['disp_refine']))})")
    p.add_argument("--ref", nargs=2, metavar=("K_POINTS", "REFINE_ITERS"),
                   help="the reference map's settings (default "
                        f"{DEFAULTS['disp_ref']['k_points']} "
                        f"{DEFAULTS['disp_ref']['refine_iters']})")
    p.add_argument("--kernels", help="comma-separated kernels of the map (default "
                   f"{','.join(DEFAULTS['disp_setup']['kernel'])})")
    p.add_argument("--h", nargs="+", help="h/dp of the map (default "
                   f"{' '.join(map(str, DEFAULTS['disp_setup']['h_over_dp']))})")
    p.add_argument("--no-figure", action="store_true")
    return p


def _overrides(args):
    ov = {"exp_dt": _floats("--dt", args.dt), "exp_ratios": _floats("--ratios", args.ratios),
          "lat_steps": _floats("--steps", args.steps, integer=True),
          "disp_k_points": _floats("--k-points", args.k_points, integer=True),
          "disp_refine": _floats("--refine-iters", args.refine_iters, integer=True,
                                 positive=False)}
    if args.ref is not None:
        kp, ri = _floats("--ref", args.ref[:1], integer=True) + _floats(
            "--ref", args.ref[1:], integer=True, positive=False)
        ov["disp_ref"] = {"k_points": kp, "refine_iters": ri}
    setup = {}
    if args.kernels is not None:
        import dispersion

        names = tuple(k for k in args.kernels.split(",") if k)
        if not names:
            raise ValueError("--kernels is empty")
        for k in names:
            dispersion.get_kernel(k)                    # ValueError naming it
        setup["kernel"] = names
    if args.h is not None:
        import dispersion

        setup["h_over_dp"] = _floats("--h", args.h)
        for k in setup.get("kernel", DEFAULTS["disp_setup"]["kernel"]):
            r = dispersion.get_kernel(k).radius
            low = [h for h in setup["h_over_dp"] if not h * r > 1.0]
            if low:
                raise ValueError(f"--h {low[0]:g} is too small for kernel {k!r}: W(dp) = 0 "
                                 f"unless h/dp > {1.0 / r:.6g}")
    ov["disp_setup"] = setup or None
    if args.ratios is not None and min(ov["exp_ratios"]) <= 0.5:
        raise ValueError(f"--ratios must exceed 0.5 (W(dp) = 0 otherwise), got {args.ratios}")
    return ov


def print_summary(ds):
    """Print each problem's error and cost, and the fitted orders."""
    for prob in np.unique(ds.problem.values):
        s = np.flatnonzero(ds.problem.values == prob)
        print(f"\n{prob}:")
        if prob == "dispersion":
            rows = [[int(ds.k_points[i]), int(ds.refine_iters[i]), float(ds.error[i]),
                     float(ds.wall_time[i]), "reference" if ds.reference[i] else
                     ("default" if ds.default[i] else "")] for i in s]
            print_table(rows, ["k_points", "refine", "max|eps_c err|", "wall s", ""])
            continue
        rows = [[str(ds.integrator.values[i]), float(ds.dt[i]), float(ds.dt_courant[i]),
                 float(ds.h_over_dp[i]), int(ds.n_particles[i]), int(ds.steps[i]),
                 float(ds.error[i]), float(ds.wall_time[i]),
                 "default" if ds.default[i] else ""] for i in s]
        print_table(rows, ["integrator", "dt", "c0 dt/h", "h/dp", "N", "steps", "error",
                           "wall s", ""])
    print("\nobserved orders:")
    for k, v in ds.attrs.items():
        if k.startswith("order_"):
            print(f"  {k[6:]}: {v:.3f}")


def main(argv=None):
    """Command line: run, save ``speed_vs_error.nc`` and its figures, print the tables.

    Bad input ends it before any work: one line on stderr, exit code 2.
    """
    p = _parser()
    args = p.parse_args(argv)
    try:
        problems = tuple(x for x in args.problems.split(",") if x)
        integrators = tuple(x for x in args.integrators.split(",") if x)
        check_options(problems=problems, integrators=integrators, repeat=args.repeat)
        ov = _overrides(args)
        conf = settings(quick=args.quick, **ov)
        out = output_dir(args.out)
        scheduler = connect(args.scheduler)
    except ValueError as exc:
        fail(p, exc)
    t0 = time.perf_counter()
    with closing(scheduler):
        todo = jobs(problems, integrators, quick=args.quick, **ov)
        print(f"{len(todo)} jobs ({', '.join(problems)})", file=sys.stderr)
        ds = compute(todo, repeat=args.repeat, scheduler=scheduler, progress=not args.quiet)
    elapsed = time.perf_counter() - t0
    params = {"quick": bool(args.quick), "problems": ",".join(problems),
              "integrators": ",".join(integrators), "repeat": args.repeat,
              "scheduler": str(args.scheduler or "sync"),
              **{k: np.asarray(v, float) for k, v in conf.items()
                 if isinstance(v, tuple) and all(isinstance(x, (int, float)) for x in v)},
              "disp_ref_k_points": conf["disp_ref"]["k_points"],
              "disp_ref_refine_iters": conf["disp_ref"]["refine_iters"]}
    ds.attrs.update(param_attrs(params))
    ds.attrs["elapsed_s"] = elapsed
    path = save(ds, out / "speed_vs_error.nc", title="Work-precision: error against wall "
                "time of the SPH solver and of the critical-eps search",
                source="python -m studies.speed_vs_error", argv=argv)
    if not args.no_figure:
        from figures.speed_vs_error import draw_all
        for f in draw_all(path, out):
            print(f"wrote {f}")
    print_summary(ds)
    print(f"\n{ds.sizes['run']} jobs in {elapsed:.1f} s wall; wrote {path}")
    return ds
