"""Benchmark of the colliding rubber rings (the target: the paper's
resolution, ≈ 4 400 particles, from the start to well past separation, t = 140 cm/c₀, in
under a minute on this 2-core machine).

``python -m benchmarks.bench_rings [--t-end 140] [--repeat 2] [--threads 1 2] [--profile]``
prints, per thread count, the particles, steps, the best wall and CPU time of
``--repeat`` runs of ``simulate.run("rings")`` (default parameters: ε = 0.2, component
rule, XSPH 0.5, dt = 0.3 h/c_L; after a warm-up run that loads the compiled kernels) and
particle-steps/s; the load average is printed with each line (the machine is shared:
CPU time is what an idle core would take).  ``--profile`` adds a cProfile breakdown of a
one-thread run (``--profile-t-end``, default 20) by the solver's phases.

``--scale`` estimates the cost of the rings at Δp, Δp/2 and Δp/4 (≈ 4.4k, 17.6k, 70k
particles) to t = 140 cm/c₀ from a short one-thread run at each (``--scale-steps``
steps, principal rule, ε = 0.2, XSPH 0.5): CPU time per particle-step (what an idle core
takes, close to the wall time only on an idle machine), the steps to t = 140 (dt ∝ Δp),
and the CPU time of the whole run on one core; written to
``benchmarks/results/rings_scale.json``.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time

from benchmarks.saved import command


def _load():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def time_rings(threads, t_end, repeat, **kw):
    """(best wall, CPU of that run, steps, particles) of ``repeat`` rings runs."""
    import simulate

    simulate.run("rings", t_end=0.2, progress=False, threads=threads, **kw)   # warm-up
    best = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        ds = simulate.run("rings", t_end=t_end, progress=False, threads=threads, **kw)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if best is None or wall < best[0]:
            best = (wall, cpu, int(ds.attrs["steps_done"]), int(ds.sizes["particle"]))
    return best


def profile(t_end, top=18):
    """cProfile of a one-thread run: the functions with the largest own time."""
    import simulate

    simulate.run("rings", t_end=0.2, progress=False, threads=1)
    pr = cProfile.Profile()
    pr.enable()
    simulate.run("rings", t_end=t_end, progress=False, threads=1)
    pr.disable()
    st = pstats.Stats(pr)
    total = st.total_tt
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    print(f"\nprofile: one thread, t_end = {t_end:g}, total {total:.1f} s (own time)")
    for (file, line, name), (_, nc, tt, ct, _) in rows:
        where = f"{os.path.basename(file)}:{line} {name}"
        print(f"  {tt:7.2f} s {100 * tt / total:5.1f} %  cum {ct:7.2f} s  calls {nc:7d}  "
              f"{where}")


SCALE_DP = (0.1, 0.05, 0.025)


def scale(steps, out, cmd=None, threads=1):
    """Short runs at each Δp of :data:`SCALE_DP` on ``threads`` threads: the cost of a run
    to t = 140 cm/c₀ (CPU and wall time per particle-step)."""
    import json

    import numpy as np

    from benchmarks.saved import write_atomic
    from simulate.scenes.rings import Params, build

    rows = []
    print(f"\nscale: {threads} thread(s), {steps} steps each, extrapolated to t = 140 cm/c0")
    print(f"{'dp cm':>6s} {'particles':>9s} {'dt':>8s} {'steps@140':>9s} {'cpu/p-step':>10s} "
          f"{'p-steps/s':>10s} {'est. cpu min':>12s} {'est. wall min':>13s} {'load':>5s}")
    for dp in SCALE_DP:
        dt = build(Params(dp=dp)).run["dt"]
        load = _load()
        kw = dict(dp=dp, eps=0.2, stress_rule="principal", xsph=0.5,
                  snapshot_every=steps * dt)
        wall, cpu, done, n = time_rings(threads, steps * dt * (1 - 1e-9), 1, **kw)
        per = cpu / (n * done)
        total = int(np.ceil(140.0 / dt))
        row = {"dp": dp, "N": n, "dt": dt, "steps_140": total, "steps_timed": done,
               "wall": wall, "cpu": cpu, "cpu_per_particle_step": per,
               "cpu_particle_steps_per_s": 1 / per, "wall_particle_steps_per_s": n * done / wall,
               "estimated_cpu_s_140": per * n * total,
               "estimated_wall_s_140": wall / done * total, "threads": threads, "load": load}
        rows.append(row)
        print(f"{dp:6.3f} {n:9d} {dt:8.4f} {total:9d} {per:10.3g} {1 / per:10.3g} "
              f"{row['estimated_cpu_s_140'] / 60:12.1f} "
              f"{row['estimated_wall_s_140'] / 60:13.1f} {load:5.1f}", flush=True)
    write_atomic(out, {"note": f"CPU and wall time per particle-step of a short run on "
                       f"{threads} thread(s); estimates assume it stays constant over the "
                       "run", "command": cmd, "threads": threads, "rows": rows})
    print(f"results written to {out}")
    return json.dumps(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_rings",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=140.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--profile-t-end", type=float, default=20.0)
    ap.add_argument("--scale", action="store_true",
                    help="estimate the cost at dp, dp/2, dp/4 to t = 140 (only that)")
    ap.add_argument("--scale-steps", type=int, default=30)
    ap.add_argument("--scale-threads", type=int, default=1,
                    help="threads of each --scale run (default 1)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "results", "rings_scale.json"))
    a = ap.parse_args(argv)
    if a.scale:
        if a.scale_steps < 1 or a.scale_threads < 1:
            ap.exit(2, "bench_rings: --scale-steps and --scale-threads must be positive\n")
        scale(a.scale_steps, a.out, command("benchmarks.bench_rings", argv), a.scale_threads)
        return
    if a.repeat < 1 or not a.t_end > 0 or any(t < 1 for t in a.threads):
        ap.exit(2, "bench_rings: --repeat, --t-end and --threads must be positive\n")
    print(f"rings, t_end = {a.t_end:g} cm/c0, best of {a.repeat}")
    print(f"{'threads':>7s} {'particles':>9s} {'steps':>6s} {'wall s':>8s} {'cpu s':>8s} "
          f"{'p-steps/s':>10s} {'load':>5s}")
    for th in a.threads:
        load = _load()
        wall, cpu, steps, n = time_rings(th, a.t_end, a.repeat)
        print(f"{th:7d} {n:9d} {steps:6d} {wall:8.1f} {cpu:8.1f} {n * steps / wall:10.3g} "
              f"{load:5.1f}", flush=True)
    if a.profile:
        profile(a.profile_t_end)


if __name__ == "__main__":
    main(sys.argv[1:])
