"""Benchmark: the kernel atlas, ``--quick`` (target ≤ 1 min) or the default (≤ 10 min on
2 cores), as the user runs it.

    python -m benchmarks.bench_atlas                      # --quick
    python -m benchmarks.bench_atlas --case default       # the whole atlas
    python -m benchmarks.bench_atlas --case onset         # the bisected pairing onset
    python -m benchmarks.bench_atlas --case default -- --kernel cubic_spline   # a part
    python -m benchmarks.bench_atlas --case parts         # CPU per job of one kernel

Runs ``python -m studies.kernel_atlas`` in a child process (its default scheduler, local
processes, unless ``--`` passes another) and records the wall time, the CPU time of the
child and its workers (user + system, from ``getrusage(RUSAGE_CHILDREN)``), the load
average before and after, the cores and thread settings, and the exact command.  On a
shared machine the wall time is not the cost: the CPU time is (and CPU / cores is the
wall time the run would take on idle cores if it parallelised perfectly).  The results
go to ``benchmarks/results/atlas.json`` (``--results``), written atomically; a case
replaces its earlier entry.  ``--case parts`` runs, in this process and one after the
other, every job of the default atlas for one kernel (``--kernel``, default the cubic
spline): the CPU time of each (lattice, h rule, group of states solved together), where
the default's time goes.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

from benchmarks.saved import write_atomic

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(HERE, "benchmarks", "results", "atlas.json")
CASES = {"quick": ["--quick"], "default": [], "onset": ["--onset", "--h-mode", "fixed"]}
#: Wall-time targets on 2 idle cores (seconds).
TARGETS = {"quick": 60.0, "default": 600.0}
THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
               "MKL_NUM_THREADS", "DASK_NUM_WORKERS")


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _cores():
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count()


def run(case, extra=(), out=None):
    """Run one case; return its record (dict)."""
    out = out or tempfile.mkdtemp(prefix=f"bench_atlas_{case}_")
    cmd = [sys.executable, "-m", "studies.kernel_atlas", *CASES[case], *extra, "--quiet",
           "--out", out]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load0 = _load()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=HERE, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"bench_atlas: {' '.join(cmd)} failed with exit code {proc.returncode}: "
                 f"{proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else ''}")
    user = after.ru_utime - before.ru_utime
    system = after.ru_stime - before.ru_stime
    cores = _cores()
    return {
        "case": case,
        "command": "python -m studies.kernel_atlas " + " ".join(cmd[3:-2]),
        "output": out,
        "wall_s": round(wall, 2),
        "cpu_s": round(user + system, 2),
        "cpu_user_s": round(user, 2),
        "cpu_system_s": round(system, 2),
        "cpu_over_cores_s": round((user + system) / max(1, cores), 2),
        "target_wall_s": TARGETS.get(case),
        "load_before": load0,
        "load_after": _load(),
        "cores": cores,
        "threads": {v: os.environ.get(v) for v in THREAD_VARS},
        "max_rss_mb": round(after.ru_maxrss / 1024, 1),
        "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
    }


def parts(kernel):
    """CPU time of every job of the default atlas for one kernel (in this process)."""
    import dispersion
    from studies import kernel_atlas as ka
    d = ka.DEFAULTS
    load0, rows = _load(), []
    t_all = time.process_time()
    for lat in ka.LATTICES:
        L = dispersion.get_lattice(lat)
        same = [x for x in ka.LATTICES if dispersion.get_lattice(x).dim == L.dim]
        grid = ka.n_grid(L.dim, same, d["n_max"][L.dim], d["points"])
        hop = L.support_for_neighbours(grid) / dispersion.get_kernel(kernel).radius
        for hm in ka.ATLAS_H_MODES:
            for group in ka.state_groups():
                t = time.process_time()
                ka._job(kernel=kernel, lattice=lat, h_over_dp=hop, h_mode=hm, states=group,
                        n=d["n"], k_points=d["k_points"],
                        n_directions=d["n_directions"][L.dim],
                        refine_iters=d["refine_iters"])
                rows.append({"lattice": lat, "h_mode": hm, "states": "+".join(group),
                             "cpu_s": round(time.process_time() - t, 2)})
    per_lattice = {}
    for r in rows:
        per_lattice[r["lattice"]] = round(per_lattice.get(r["lattice"], 0) + r["cpu_s"], 2)
    return {"case": "parts", "kernel": kernel,
            "command": f"python -m benchmarks.bench_atlas --case parts --kernel {kernel}",
            "settings": "studies.kernel_atlas.DEFAULTS, scheduler: none (in process)",
            "cpu_s": round(time.process_time() - t_all, 2), "cpu_per_lattice_s": per_lattice,
            "jobs": rows, "load_before": load0, "load_after": _load(), "cores": _cores(),
            "threads": {v: os.environ.get(v) for v in THREAD_VARS},
            "started": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_atlas",
                                description=__doc__.splitlines()[0])
    p.add_argument("--case", choices=tuple(CASES) + ("parts",), default="quick",
                   help="quick (--quick), default (the whole atlas), onset "
                        "(--onset --h-mode fixed) or parts (CPU per job of one kernel); "
                        "default quick")
    p.add_argument("--kernel", default="cubic_spline",
                   help="--case parts: the kernel (default cubic_spline)")
    p.add_argument("--results", default=RESULTS,
                   help="results file (JSON; default benchmarks/results/atlas.json)")
    p.add_argument("--out", default=None,
                   help="the study's output folder (default a new temporary folder)")
    p.add_argument("extra", nargs="*",
                   help="after --: further options of python -m studies.kernel_atlas")
    a = p.parse_args(argv)
    try:
        with open(a.results) as f:
            results = json.load(f)
    except FileNotFoundError:
        results = {}
    except (OSError, ValueError) as exc:
        p.exit(2, f"{p.prog}: error: --results {a.results!r}: not a readable JSON file "
                  f"({exc})\n")
    if a.case == "parts":
        try:
            import dispersion
            dispersion.get_kernel(a.kernel)
        except ValueError as exc:
            p.exit(2, f"{p.prog}: error: {exc}\n")
        rec = parts(a.kernel)
        results.setdefault("cases", {})[f"parts {a.kernel}"] = rec
        write_atomic(a.results, results)
        print(f"{rec['command']}: CPU {rec['cpu_s']} s, per lattice "
              f"{rec['cpu_per_lattice_s']}; written to {a.results}")
        return rec
    rec = run(a.case, a.extra, a.out)
    key = a.case if not a.extra else f"{a.case} {' '.join(a.extra)}"
    results.setdefault("note", "wall time on a shared machine is not the cost: see cpu_s "
                               "(child + workers, user + system) and the load average")
    results.setdefault("cases", {})[key] = rec
    write_atomic(a.results, results)
    print(f"{rec['command']}: wall {rec['wall_s']} s, CPU {rec['cpu_s']} s "
          f"(CPU/cores {rec['cpu_over_cores_s']} s), load {rec['load_before']} -> "
          f"{rec['load_after']}; written to {a.results}")
    return rec


if __name__ == "__main__":
    main(sys.argv[1:])
