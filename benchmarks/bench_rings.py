"""Benchmark of the colliding rubber rings (issue 12; the issue-15 target: the paper's
resolution, ≈ 4 400 particles, from the start to well past separation, t = 140 cm/c₀, in
under a minute on this 2-core machine).

``python -m benchmarks.bench_rings [--t-end 140] [--repeat 2] [--threads 1 2] [--profile]``
prints, per thread count, the particles, steps, the best wall and CPU time of
``--repeat`` runs of ``simulate.run("rings")`` (default parameters: ε = 0.2, component
rule, XSPH 0.5, dt = 0.3 h/c_L; after a warm-up run that loads the compiled kernels) and
particle-steps/s; the load average is printed with each line (the machine is shared:
CPU time is what an idle core would take).  ``--profile`` adds a cProfile breakdown of a
one-thread run (``--profile-t-end``, default 20) by the solver's phases.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time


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


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_rings",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=140.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--profile-t-end", type=float, default=20.0)
    a = ap.parse_args(argv)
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
