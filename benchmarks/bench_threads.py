"""Benchmark of the solver's thread count: the default against one and two threads, on an
idle and on a busy machine.

``python -m benchmarks.bench_threads`` times, for the disk (1976 particles, 1000 steps) and
the rubber rings (4 392 particles, to t = 4 cm/c₀, about 100 steps), every thread setting — the default
(:func:`simulate.parallel.default_threads`: the cores other processes leave free), one
thread, two threads — each in a fresh process (after a warm-up run that loads the compiled
code), in two conditions:

* ``idle``: the machine as it is (on a shared machine that is not idle: the load average is
  recorded with every number, and the machine's busy time less the benchmark's own);
* ``busy``: the benchmark first starts one spinning process per core (``while True: pass``,
  each ending by itself after ``--busy-limit`` seconds) and stops them at the end.

The settings alternate within each round (``--repeat`` rounds), so a change of the
machine's load falls on all of them alike; the best and the median wall time of each are
printed.  ``--layers omp,workqueue,tbb`` repeats the two-thread and default settings under
each numba threading layer (``NUMBA_THREADING_LAYER``; tbb needs the ``tbb`` package, found
through ``LD_LIBRARY_PATH``).  The results go to ``benchmarks/results/threads.json``
(``--out``), written atomically, for the performance page.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

from benchmarks.saved import command, write_atomic

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(HERE, "benchmarks", "results", "threads.json")

#: scene -> (run parameters, warm-up parameters)
SCENES = {"disk": (dict(steps=1000), dict(steps=2)),
          "rings": (dict(t_end=4.0, snapshot_every=4.0), dict(t_end=0.02, snapshot_every=1.0))}
SETTINGS = ("default", "1", "2")


def _machine():
    """(1-min load average, machine busy CPU seconds, total CPU seconds) now."""
    from simulate.parallel import _cpu_sample
    s = _cpu_sample()
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    return load, s


def _worker(spec):
    """One timing in this process (the env carries the thread setting); JSON on stdout."""
    import simulate
    from simulate.parallel import others_busy
    run, warm = SCENES[spec["scene"]]
    simulate.run(spec["scene"], progress=False, **warm)
    load0, s0 = _machine()
    t0, c0 = time.perf_counter(), time.process_time()
    ds = simulate.run(spec["scene"], progress=False, **run)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    load1, s1 = _machine()
    import numba
    n, steps = int(ds.sizes["particle"]), int(ds.attrs["steps_done"])
    print(json.dumps({"wall": wall, "cpu": cpu, "N": n, "steps": steps,
                      "particle_steps_per_s": n * steps / wall,
                      "threads_used": int(ds.attrs["threads"]),
                      "layer": numba.threading_layer(),
                      "load_before": load0, "load_after": load1,
                      "others_busy_cores": others_busy(s0, s1)}))


def _child(scene, setting, layer):
    env = dict(os.environ)
    env.pop("SIMULATE_THREADS", None)
    if setting != "default":
        env["SIMULATE_THREADS"] = setting
    if layer:
        env["NUMBA_THREADING_LAYER"] = layer
    proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_threads", "--worker",
                           json.dumps({"scene": scene})], cwd=HERE, env=env,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ["(no message)"]
        return {"error": tail[0]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


SPIN = "import time\nt = time.monotonic() + {limit}\nwhile time.monotonic() < t:\n    pass\n"


def start_busy(n, limit):
    """``n`` spinning processes, each ending by itself after ``limit`` seconds."""
    return [subprocess.Popen([sys.executable, "-c", SPIN.format(limit=float(limit))])
            for _ in range(n)]


def stop_busy(procs):
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()


def _summary(rows):
    walls = [r["wall"] for r in rows if "wall" in r]
    if not walls:
        return None
    best = min(walls)
    r0 = next(r for r in rows if r.get("wall") == best)
    return {"best_wall": best, "median_wall": statistics.median(walls), "runs": len(walls),
            "N": r0["N"], "steps": r0["steps"], "best_particle_steps_per_s":
            r0["N"] * r0["steps"] / best,
            "threads_used": sorted({r["threads_used"] for r in rows if "wall" in r}),
            "layer": r0["layer"],
            "load": [min(r["load_before"] for r in rows if "wall" in r),
                     max(r["load_after"] for r in rows if "wall" in r)]}


def markdown(result):
    """The results file as a markdown table (for the performance page)."""
    lines = ["| scene | machine | threads | best s | median s | particle-steps/s | threads used "
             "| load (1 min) |", "| --- | --- | --- | ---: | ---: | ---: | --- | --- |"]
    for c in result["cases"]:
        s = c["summary"]
        name = c["setting"] + (f" ({c['layer_requested']})" if c["layer_requested"] else "")
        if s is None:
            lines.append(f"| {c['scene']} | {c['condition']} | {name} | failed | | | | |")
            continue
        lines.append(f"| {c['scene']} | {c['condition']} | {name} | {s['best_wall']:.2f} | "
                     f"{s['median_wall']:.2f} | {s['best_particle_steps_per_s']:.3g} | "
                     f"{', '.join(map(str, s['threads_used']))} | "
                     f"{s['load'][0]:.1f}–{s['load'][1]:.1f} |")
    return "\n".join(lines)


def _args(argv):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_threads",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", default="disk,rings", help="comma list of disk, rings")
    p.add_argument("--conditions", default="idle,busy", help="comma list of idle, busy")
    p.add_argument("--repeat", type=int, default=2, help="rounds of alternating settings")
    p.add_argument("--layers", default="", help="comma list of numba threading layers "
                   "(omp, workqueue, tbb); default: numba's choice only")
    p.add_argument("--busy-limit", type=float, default=1800.0,
                   help="seconds after which each spinning process ends by itself")
    p.add_argument("--out", default=RESULTS, help="results file (JSON)")
    p.add_argument("--markdown", action="store_true",
                   help="print the results file (--out) as a markdown table; run nothing")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker:
        return a
    for name, allowed in (("scenes", SCENES), ("conditions", ("idle", "busy")),
                          ("layers", ("omp", "workqueue", "tbb"))):
        vals = [v for v in getattr(a, name).split(",") if v]
        bad = [v for v in vals if v not in allowed]
        if bad:
            p.error(f"--{name}: unknown {bad[0]!r}; choose from {', '.join(allowed)}")
        setattr(a, name, vals)
    if a.repeat < 1:
        p.error(f"--repeat must be >= 1, got {a.repeat}")
    if not a.busy_limit > 0:
        p.error(f"--busy-limit must be > 0, got {a.busy_limit}")
    return a


def main(argv=None):
    a = _args(argv)
    if a.worker:
        _worker(json.loads(a.worker))
        return
    if a.markdown:
        with open(a.out) as f:
            print(markdown(json.load(f)))
        return
    from simulate.parallel import cores
    ncores = cores()
    configs = [(s, None) for s in SETTINGS]
    for layer in a.layers:
        configs += [("2", layer), ("default", layer)]
    result = {"machine": {"cores": ncores, "cpu_count": os.cpu_count(),
                          "python": sys.version.split()[0]},
              "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "note": "wall times on a machine shared with other jobs unless load ~ 0",
              "command": command("benchmarks.bench_threads", argv), "cases": []}
    print(f"{'scene':6} {'cond':5} {'setting':14} {'best s':>7} {'median s':>8} "
          f"{'p-steps/s':>10} {'threads':>7} {'load':>11}")
    for scene in a.scenes:
        for cond in a.conditions:
            busy = start_busy(ncores, a.busy_limit) if cond == "busy" else []
            try:
                runs = {c: [] for c in configs}
                for _ in range(a.repeat):
                    for c in configs:
                        runs[c].append(_child(scene, *c))
            finally:
                stop_busy(busy)
            for (setting, layer), rows in runs.items():
                s = _summary(rows)
                case = {"scene": scene, "condition": cond, "setting": setting,
                        "layer_requested": layer, "runs": rows, "summary": s}
                result["cases"].append(case)
                name = setting + (f" ({layer})" if layer else "")
                if s is None:
                    print(f"{scene:6} {cond:5} {name:14} failed: {rows[0].get('error')}")
                    continue
                print(f"{scene:6} {cond:5} {name:14} {s['best_wall']:7.2f} "
                      f"{s['median_wall']:8.2f} {s['best_particle_steps_per_s']:10.3g} "
                      f"{','.join(map(str, s['threads_used'])):>7} "
                      f"{s['load'][0]:5.2f}-{s['load'][1]:5.2f}", flush=True)
            write_atomic(a.out, result)
    print(f"results written to {a.out}")


if __name__ == "__main__":
    main()
