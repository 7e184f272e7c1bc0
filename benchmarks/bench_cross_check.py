"""Benchmark: wall time of the cross-check's default table (≈ 2 min on 2 cores; ``--full`` ≈ 7 min).

    python -m benchmarks.bench_cross_check [--full] [--scheduler tcp://host:port]

Runs the ``table`` group of :mod:`studies.cross_check` (no dt, spot or unstable runs)
and prints the wall time, runs per second, the solver time summed over the runs (the
parallel speed-up is their ratio) and the load average, which on a shared machine
explains most of the spread.
"""
from __future__ import annotations

import argparse
import os
import time

from studies.cross_check import case_table, compute


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_cross_check",
                                description=__doc__.splitlines()[0])
    p.add_argument("--full", action="store_true", help="the whole product")
    p.add_argument("--scheduler", default="processes")
    a = p.parse_args(argv)
    cases = case_table(full=a.full)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    ds = compute(cases, scheduler=a.scheduler, progress=False)
    wall = time.perf_counter() - t0
    solver = float(ds.wall_time.sum())
    print(f"{len(cases)} cases ({'full' if a.full else 'default'} table) on "
          f"{a.scheduler} ({os.cpu_count()} cores): wall {wall:.1f} s, "
          f"{len(cases) / wall:.2f} runs/s, solver time {solver:.1f} s "
          f"(speed-up {solver / wall:.2f}); load average before "
          f"{load0[0]:.1f}, after {os.getloadavg()[0]:.1f}")
    print(f"{int(ds.match_full_local.sum())}/{int((ds.status == 'ok').sum())} cases "
          f"matched by full_local")
    return wall


if __name__ == "__main__":
    main()
