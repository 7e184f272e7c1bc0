"""Benchmark of the SPH solver: pair interactions/s and particle-steps/s (disk, 1D expansion).

Run ``python benchmarks/bench_simulate.py`` (about a minute).  Also times the two
neighbour-search back-ends.  A particle-step is one particle advanced one time
step (two rate evaluations with the predictor–corrector integrators); a pair
interaction is one pair (within the Verlet list) in one rate evaluation.

Printed on this 2-core machine at load average 1.1 (wall = CPU time):
disk ε = 0.2, 1 976 particles, 1 000 steps: leapfrog (two evaluations per
step) 6.3 s → 3.1e5 particle-steps/s, 7.1e6 pair interactions/s (22 500
pairs per evaluation, 40 neighbour searches); leapfrog1 (one evaluation per
step) 3.65 s → 5.4e5 particle-steps/s; disk ε = 0 3.0e5 (leapfrog).  1D
expansion (200 particles, overhead-bound): 1.1e5 (leapfrog), 1.7e5 (leapfrog1).
Neighbour search, 2 000 particles: kdtree 1.5 ms (periodic 2.4), cell list
7.1 ms (8.7); 40 000: kdtree 36 ms (47), cell list 147 ms (179).
(Before the per-particle artificial-pressure R, equal-mass scalars, one-gather
kernel and deferred diagnostics: leapfrog 7.5 s, leapfrog1 4.2 s.  Splitting the
pairs over 2 threads was slower: numpy's ~10 µs ops on 11 000 pairs contend
for the GIL.)
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

import simulate
from simulate.neighbours import find_pairs

CASES = (("disk", dict(eps=0.2)), ("disk", dict(eps=0.0)),
         ("disk", dict(eps=0.2, integrator="leapfrog1")),
         ("expansion_1d", dict(eps=0.2)),
         ("expansion_1d", dict(eps=0.2, integrator="leapfrog1")))


def _time_run(scene, repeat=1, **kw):
    simulate.run(scene, progress=False, **{**kw, **({"steps": 2} if scene == "disk" else
                                                      {"t_end": 0.05})})
    best, cpu = np.inf, np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        ds = simulate.run(scene, progress=False, **kw)
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return ds, best, cpu


def _pairs_per_eval(ds, scene, **kw):
    mod = simulate.get_scene(scene)
    built = mod.build(simulate.make_params(mod, **kw))
    ctx = built.model.rates(built.state)
    return ctx.i.size


def _worker(k):
    """Time case ``k`` once (after a warm-up run) in this process; print JSON."""
    scene, kw = CASES[k]
    ds, t, cpu = _time_run(scene, **kw)
    print(json.dumps({"wall": t, "cpu": cpu, "steps": int(ds.attrs["steps_done"]),
                      "N": int(ds.sizes["particle"])}))


def ab(ref_src, repeat=3):
    """Before/after in one run: each case timed ``repeat`` times in fresh processes,
    alternating the reference tree ``ref_src`` (on PYTHONPATH) and this tree; best of each."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    me = os.path.abspath(__file__)
    print(f"before: {ref_src}\nafter:  {here}\n(best of {repeat}, alternating)")
    print(f"{'scene':14s} {'opts':28s} {'N':>5s} {'steps':>5s} {'before s':>8s} {'after s':>8s} "
          f"{'after/before':>12s} {'cpu ratio':>9s} {'p-steps/s before':>16s} {'after':>9s}")
    for k, (scene, kw) in enumerate(CASES):
        best = {"before": np.inf, "after": np.inf}
        cpu = {"before": np.inf, "after": np.inf}
        info = None
        for _ in range(repeat):
            for which, path in (("before", ref_src), ("after", here)):
                env = dict(os.environ, PYTHONPATH=path)
                out = subprocess.run([sys.executable, me, "--worker", str(k)], env=env,
                                     capture_output=True, text=True, check=True, cwd=path)
                r = json.loads(out.stdout.strip().splitlines()[-1])
                best[which] = min(best[which], r["wall"])
                cpu[which] = min(cpu[which], r["cpu"])
                info = r
        opts = ",".join(f"{a}={b}" for a, b in kw.items())
        ps = info["N"] * info["steps"]
        print(f"{scene:14s} {opts:28s} {info['N']:5d} {info['steps']:5d} {best['before']:8.2f} "
              f"{best['after']:8.2f} {best['after'] / best['before']:12.3f} "
              f"{cpu['after'] / cpu['before']:9.3f} {ps / best['before']:16.3g} "
              f"{ps / best['after']:9.3g}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ab", metavar="SRC", help="before/after table against the source tree "
                    "SRC (e.g. a `git archive` of main in /tmp)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker is not None:
        return _worker(a.worker)
    if a.ab:
        return ab(a.ab, a.repeat)
    cores = os.cpu_count()
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    print(f"machine: {cores} cores (load average {load:.2f} at start)")
    rows = []
    for scene, kw in CASES:
        ds, t, cpu = _time_run(scene, **kw)
        steps = int(ds.attrs["steps_done"])
        N = ds.sizes["particle"]
        npair = _pairs_per_eval(ds, scene, **kw)
        evals = steps * (1 if kw.get("integrator") == "leapfrog1" else 2)
        rows.append((scene, kw, N, steps, t, cpu, N * steps / t, N * steps / cpu,
                     npair * evals / t, int(ds.attrs["neighbour_searches"])))
    print("rates per wall second and per CPU second of this process (the CPU figure is what an "
          "idle machine would give when other jobs share the cores)")
    print(f"{'scene':14s} {'opts':28s} {'N':>5s} {'steps':>5s} {'wall s':>6s} {'cpu s':>6s} "
          f"{'p-steps/s wall':>14s} {'p-steps/s cpu':>13s} {'pair-int/s':>10s} {'searches':>8s}")
    for scene, kw, N, steps, t, cpu, ps, pc, pi, ns in rows:
        opts = ",".join(f"{k}={v}" for k, v in kw.items())
        print(f"{scene:14s} {opts:28s} {N:5d} {steps:5d} {t:6.2f} {cpu:6.2f} {ps:14.3g} {pc:13.3g} "
              f"{pi:10.3g} {ns:8d}")
    print("\nneighbour search (2D, radius 2.6, uniform random, density 1 per unit area):")
    rng = np.random.default_rng(0)
    for n in (2000, 40000):
        L = np.sqrt(n)
        x = rng.random((n, 2)) * L
        for box in (None, [L, L]):
            line = f"  N={n:6d} {'periodic' if box else 'open    '}"
            for backend in ("kdtree", "cells"):
                find_pairs(x, 2.6, box=box, backend=backend)
                t0 = time.perf_counter()
                reps = 5
                for _ in range(reps):
                    i, _ = find_pairs(x, 2.6, box=box, backend=backend)
                line += f"  {backend}: {(time.perf_counter() - t0) / reps * 1e3:7.2f} ms"
            print(line + f"  ({i.size} pairs)")


if __name__ == "__main__":
    main()
