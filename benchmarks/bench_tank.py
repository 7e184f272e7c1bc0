"""Benchmark of the sinking-box scene: wall time and particle-steps/s, 1 and 2 threads.

``python -m benchmarks.bench_tank [--dp 0.01] [--t-end 0.4] [--repeat 3] [--threads 1 2]``
runs
``simulate.run("sinking_box", dp=..., t_end=...)`` (default: the scene's default run,
Δp = 0.01 m to 0.4 s) after a short warm-up (compilation), each thread count
``--repeat`` times in this process, and prints the minimum wall time, the CPU time of
that run, the steps, the particles (fluid + wall + box: every particle is carried
through the pair search and the boundary pass) and particle-steps/s = particles × steps
/ wall time.  The machine is shared: the load average is printed; the minimum of the
repeats is the least disturbed run.  The rows go to ``benchmarks/results/tank.json``
(``--out``; ``--out ''`` writes nothing).
"""
from __future__ import annotations

import argparse
import os
import time

import simulate
from benchmarks.saved import RESULTS_DIR, command, write_atomic
from benchmarks.saved import load_average as _load

RESULTS = os.path.join(RESULTS_DIR, "tank.json")


def bench(dp=0.01, t_end=0.4, threads=(1, 2), repeat=3):
    """Rows (threads, wall s, CPU s, steps, particles, particle-steps/s), best of ``repeat``."""
    simulate.run("sinking_box", dp=dp, t_end=0.002, snapshot_dt=0.001, progress=False,
                 threads=max(threads))
    simulate.run("sinking_box", dp=dp, t_end=0.002, snapshot_dt=0.001, progress=False,
                 threads=1)
    rows = []
    for n in threads:
        best = None
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            ds = simulate.run("sinking_box", dp=dp, t_end=t_end, progress=False, threads=n)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if best is None or wall < best[0]:
                best = (wall, cpu, int(ds.attrs["steps_done"]), int(ds.attrs["n_particles"]))
        wall, cpu, steps, N = best
        rows.append((n, wall, cpu, steps, N, N * steps / wall))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dp", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=0.4)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--out", default=RESULTS, help="results file (JSON); '' for none")
    args = ap.parse_args(argv)
    if not (args.dp > 0 and args.t_end > 0 and args.repeat >= 1
            and all(t >= 1 for t in args.threads)):
        ap.exit(2, "bench_tank: --dp, --t-end, --repeat and --threads must be positive\n")
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    load0 = _load()
    print(f"sinking_box dp = {args.dp:g} m, t_end = {args.t_end:g} s; load average "
          f"{load0:.2f} before (shared machine: min of {args.repeat} repeats)")
    print(f"{'threads':>7s} {'wall s':>8s} {'CPU s':>8s} {'steps':>6s} {'particles':>9s} "
          f"{'particle-steps/s':>17s}")
    rows = []
    for n, wall, cpu, steps, N, rate in bench(args.dp, args.t_end, tuple(args.threads),
                                              args.repeat):
        print(f"{n:7d} {wall:8.2f} {cpu:8.2f} {steps:6d} {N:9d} {rate:17.3e}")
        rows.append({"threads": n, "best_wall": wall, "cpu": cpu, "steps": steps, "N": N,
                     "particle_steps_per_s": rate})
    load1 = _load()
    print(f"load average {load1:.2f} after")
    if args.out:
        write_atomic(args.out, {"command": command("benchmarks.bench_tank", argv),
                                "started": started, "dp": args.dp, "t_end": args.t_end,
                                "repeat": args.repeat, "load": [load0, load1], "rows": rows})
        print(f"results written to {args.out}")


if __name__ == "__main__":
    main()
