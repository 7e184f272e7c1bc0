"""Benchmark of the ``full`` 2D dispersion model on 10⁶ (k, parameter) points (~10 s).

    python -m benchmarks.bench_dispersion [--nk 1000] [--repeat 3] [--profile] [--out FILE]

Times ``dispersion.omega2(model="full")`` on the square lattice with 1000 k values ×
1000 parameter combinations (10 ε × 10 ρ̄ × 10 n), for R frozen (real symmetric D)
and R linearised (``local_R=True``, complex eigenvalues), and prints

* points/s — (k, parameter) points, i.e. 2×2 matrices built and diagonalised;
* lattice-term evaluations/s — points × offsets inside the support (|r_b| < 2h) / time:
  the number of per-offset terms an explicit lattice sum would evaluate for the same
  result.  The engine does fewer: the sums depend only on (k, h, n), and D is linear
  in the (ε, ρ̄) coefficients, so they are contracted once and combined.

``--profile`` adds a cProfile listing of the slowest functions.  The numbers (wall and CPU
time of the best run, with the load average) go to ``benchmarks/results/dispersion.json``
(``--out``; ``--out ''`` writes nothing).
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time

import numpy as np

import dispersion
from benchmarks.saved import RESULTS_DIR, command, load_average, write_atomic

RESULTS = os.path.join(RESULTS_DIR, "dispersion.json")


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:            # not on Linux
        return os.cpu_count()


def setup(nk=1000, ne=10, nr=10, nn=10, h=1.3):
    """Arguments of the benchmark call: nk k values × (ne ε × nr ρ̄ × nn n) parameters.

    Examples
    --------
    >>> kw = setup(nk=4, ne=2, nr=2, nn=2)
    >>> kw["k"].size * kw["eps"].size * kw["rho_ratio"].size * kw["n"].size
    32
    """
    return dict(k=np.linspace(np.pi / nk, np.pi, nk), lattice="square", kernel="cubic_spline",
                h_over_dp=h, eps=np.linspace(0.0, 0.3, ne), rho_ratio=np.linspace(0.9, 1.05, nr),
                n=np.linspace(1.0, 6.0, nn), direction=0.3, model="full")


def offsets_in_support(lattice="square", kernel="cubic_spline", h=1.3):
    """Number of lattice offsets with 0 < |r_b| < support·h.

    Examples
    --------
    >>> offsets_in_support(h=1.0)              # square, cubic spline, r < 2: 8 neighbours
    8
    """
    ker = dispersion.get_kernel(kernel)
    return len(dispersion.get_lattice(lattice).offsets(ker.radius * h))


def run(nk=1000, repeat=3, local_R=False):
    """Best-of-``repeat`` wall time (s), the CPU time of that run (s, all threads) and the
    number of points of one benchmark call.

    Examples
    --------
    >>> t, cpu, npts = run(nk=10, repeat=1)
    >>> npts
    10000
    """
    kw = setup(nk=nk)
    best, best_cpu = np.inf, np.nan
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        w2 = dispersion.omega2(local_R=local_R, **kw)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, best_cpu = wall, cpu
    npts = w2.size // w2.sizes["branch"]
    return best, best_cpu, npts


def main(argv=None):
    """Command line: print core count, points/s and lattice-term evaluations/s.

    Examples
    --------
    >>> main(["--nk", "2", "--repeat", "1", "--out", ""])   # doctest: +ELLIPSIS
    cores available: ...
    square lattice, cubic spline, h = 1.3Δp: 20 offsets inside the support
    full model, local_R=False: 2e+03 points in ...
    full model, local_R=True : 2e+03 points in ...
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nk", type=int, default=1000, help="number of k values (× 1000 params)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    ap.add_argument("--profile", action="store_true", help="print a cProfile listing")
    ap.add_argument("--out", default=RESULTS, help="results file (JSON); '' for none")
    a = ap.parse_args(argv)
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    if a.nk < 1 or a.repeat < 1:
        ap.exit(2, f"bench_dispersion: --nk and --repeat must be >= 1, got {a.nk}, {a.repeat}\n")
    M = offsets_in_support()
    print(f"cores available: {_cores()}  (numpy {np.__version__})")
    print(f"square lattice, cubic spline, h = 1.3Δp: {M} offsets inside the support")
    rows = []
    for local_R in (False, True):
        dispersion.omega2(local_R=local_R, **setup(nk=8))          # warm the caches
        load = load_average()
        t, cpu, npts = run(a.nk, a.repeat, local_R)
        rows.append({"local_R": local_R, "points": npts, "offsets": M, "best_wall": t,
                     "cpu": cpu, "points_per_s": npts / t, "repeat": a.repeat,
                     "load_before": load, "load_after": load_average()})
        print(f"full model, local_R={local_R!s:5}: {npts:.3g} points in {t:.3f} s  ->  "
              f"{npts / t:.3g} points/s, {npts * M / t:.3g} lattice-term evaluations/s")
    if a.out:
        write_atomic(a.out, {"command": command("benchmarks.bench_dispersion", argv),
                             "machine": {"cores": _cores(), "numpy": np.__version__},
                             "started": started, "rows": rows})
        print(f"results written to {a.out}")
    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        dispersion.omega2(local_R=True, **setup(nk=a.nk))
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
