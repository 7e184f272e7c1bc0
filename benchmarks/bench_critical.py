"""Benchmark: a 10⁴-point critical-ε map for each of the 3 models, through dask (≈ 1 min).

The map is 5 n × 40 h/Δp × 10 ρ̄ × 5 given directions on the square lattice (each searched along its own
|k| line: grid, complex bands, edge refinements; no zone scan).

    python -m benchmarks.bench_critical [--scheduler tcp://host:port] [--chunk 4]
    python -m benchmarks.bench_critical --h-mode variable --model full    # cost of an h mode

Prints the wall and CPU time, map points per second and what the search did (grid
points, refinements, samples per model).  ``--h-mode variable`` / ``grad_h`` (full model
only) gives the cost of the variable-h operators on the same map.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from studies.critical_eps import compute

N = np.array([2.0, 3.0, 4.0, 5.0, 6.0])
H = np.linspace(1.0, 1.6, 40)
RHO = np.linspace(0.90, 0.99, 10)
DIRECTIONS = np.radians([0.0, 11.25, 22.5, 33.75, 45.0])
MODELS = ["paper", "longitudinal", "full"]


def _load():
    try:
        import os
        return "{:.1f} {:.1f} {:.1f}".format(*os.getloadavg())
    except OSError:
        return "n/a"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_critical",
                                description=__doc__.splitlines()[0])
    p.add_argument("--scheduler", default=None)
    p.add_argument("--chunk", type=int, default=4, help="h/Δp values per dask task")
    p.add_argument("--k-points", type=int, default=64)
    p.add_argument("--refine-iters", type=int, default=20)
    p.add_argument("--h-mode", default="fixed", choices=("fixed", "variable", "grad_h"))
    p.add_argument("--model", nargs="+", default=None,
                   help=f"models (default {' '.join(MODELS)}; full only for h modes)")
    a = p.parse_args(argv)
    models = a.model or (MODELS if a.h_mode == "fixed" else ["full"])
    hopts = {} if a.h_mode == "fixed" else {"h_mode": a.h_mode}
    npts = N.size * H.size * RHO.size * DIRECTIONS.size
    t0, c0 = time.perf_counter(), time.process_time()
    ds = compute(lattice="square", n=N, h_over_dp=H, rho_ratio=RHO, model=models,
                 direction=DIRECTIONS,
                 k_points=a.k_points, refine_iters=a.refine_iters, chunk=a.chunk,
                 scheduler=a.scheduler, progress=False, **hopts)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    total = npts * len(models)
    print(f"map: {N.size} n x {H.size} h/dp x {RHO.size} rho x {DIRECTIONS.size} directions "
          f"= {npts} points per model, {len(models)} models ({' '.join(models)}), "
          f"h_mode={a.h_mode}, k_points={a.k_points}, refine_iters={a.refine_iters}")
    print(f"wall time {dt:.2f} s, {total / dt:.0f} (model x point)/s, {npts / dt:.0f} points/s; "
          f"CPU time of this process {cpu:.1f} s (load: {_load()})")
    if "search_stats" in ds.attrs:
        print("search:", ds.attrs["search_stats"])
    else:
        print("eigenvalue evaluations per wavevector (closed form):", ds.attrs["evals_per_k"])
    finite = np.isfinite(ds.eps_crit.values).mean()
    print(f"finite eps_crit (all branches): {100 * finite:.1f} % of points")
    return dt


if __name__ == "__main__":
    main(sys.argv[1:])
