"""Before/after in one alternating run: the same calls timed on two source trees.

    python -m benchmarks.ab --before /tmp/before_src [--repeat 3] [--busy]
        [--out benchmarks/results/ab.json]

Each case runs in a fresh process with ``PYTHONPATH`` set to one tree, alternating
before, after, before, after … ``--repeat`` times; inside the process the case is called
twice to compile and warm up (numba's cache lives beside each tree's sources; a second call
was measured still ~30 % slower than a third) and then timed three times, the fastest
kept (wall and this process's CPU time).  The best of the repeats is reported, and the ratio
after/before of the wall and of the CPU time; ``--busy`` starts one busy process per core
(pure Python loops) for the whole run, so the numbers are those of a loaded machine.  The
solver runs with ``SIMULATE_THREADS`` unset (its default policy) unless ``--threads`` is
given.  Only public calls that both trees have are used (``simulate.run``,
``dispersion.omega2``, ``dispersion.critical_eps``), so any two commits can be compared.
A command case (``--cases "main job (python -m studies.critical_eps)"``) is timed as a
user meets it instead: the whole command in a fresh process, start to exit, its CPU time
that of the process and every process it started (``RUSAGE_CHILDREN``), after one
untimed run per tree (numba's disk cache filled, as on a user's second run).
The JSON holds every repeat, the trees' commits, the load average and the command.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.saved import command, write_atomic

HERE = str(Path(__file__).resolve().parents[1])

#: name -> (setup, the timed statement); both run in the tree under test.
CASES = {
    "disk 300 steps": ("import simulate",
                       "simulate.run('disk', steps=300, progress=False)"),
    "expansion_1d": ("import simulate",
                     "simulate.run('expansion_1d', progress=False)"),
    "rings to t = 8 (200 steps)": ("import simulate",
                                   "simulate.run('rings', t_end=8.0, progress=False)"),
    "lattice_mode square": ("import simulate",
                            "simulate.run('lattice_mode', progress=False)"),
    "omega2 200 k x 16 dir x 3 eps": (
        "import dispersion, numpy as np; k = np.linspace(0.05, 3.1, 200); "
        "d = np.linspace(0, np.pi / 4, 16)",
        "dispersion.omega2(k, direction=d, eps=[0.0, 0.2, 0.4], lattice='hexagonal')"),
    "critical_eps one case (whole zone)": (
        "import dispersion",
        "dispersion.critical_eps(kernel='cubic_spline', lattice='square', h_over_dp=1.3, "
        "n=4.0, rho_ratio=0.95, model='full')"),
}

#: name -> a command's arguments after ``python``: timed as a user runs it, a fresh process
#: (and the processes it starts) from start to exit; ``{out}`` is a scratch directory.
#: One untimed run per tree first fills numba's disk cache.
COMMANDS = {
    "main job (python -m studies.critical_eps)": ["-m", "studies.critical_eps", "--quiet",
                                                  "--out", "{out}"],
}

_WORKER = """
import json, os, sys, time
{setup}
def case():
    {stmt}
for _ in range(2):                       # compile, load and warm every cache (the second
    case()                               # call is still ~30 % slower than the third)
best = None
for _ in range(3):                       # the best of three calls in this process
    t0, c0 = time.perf_counter(), time.process_time()
    case()
    r = {{"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}}
    best = r if best is None or r["wall"] < best["wall"] else best
print(json.dumps(best))
"""


def _commit(tree):
    """The tree's commit: git's, else the first line of a ``.commit`` file (a ``git
    archive REV`` unpacked has no .git: ``echo REV > DIR/.commit``), else "unknown"."""
    try:
        return subprocess.run(["git", "-C", tree, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        mark = Path(tree) / ".commit"
        return mark.read_text().split()[0] if mark.is_file() else "unknown"


def _run_command(tree, name, env):
    import resource
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        args = [a.format(out=out) for a in COMMANDS[name]]
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, *args], env=env, cwd=tree, capture_output=True,
                           text=True)
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{name} failed in {tree}:\n{r.stderr[-2000:]}")
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return {"wall": wall, "cpu": cpu}


def _run(tree, name, threads):
    env = {**os.environ, "PYTHONPATH": tree}
    env.pop("SIMULATE_THREADS", None)
    if threads is not None:
        env["SIMULATE_THREADS"] = str(threads)
    if name in COMMANDS:
        return _run_command(tree, name, env)
    setup, stmt = CASES[name]
    r = subprocess.run([sys.executable, "-c", _WORKER.format(setup=setup, stmt=stmt)],
                       env=env, cwd=tree, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{name} failed in {tree}:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _spin(stop):
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.ab",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="source tree of the 'before' code")
    ap.add_argument("--repeat", type=int, default=3, help="alternations (default 3)")
    ap.add_argument("--busy", action="store_true", help="one busy process per core")
    ap.add_argument("--threads", type=int, default=None,
                    help="SIMULATE_THREADS for both trees (default: unset, the policy)")
    ap.add_argument("--cases", default=",".join(CASES),
                    help="comma-separated case names (default: every call case; the "
                         "commands: " + ", ".join(COMMANDS) + ")")
    ap.add_argument("--out", default=None, help="JSON file to write (atomically)")
    a = ap.parse_args(argv)
    names = [c for c in a.cases.split(",") if c]
    unknown = [c for c in names if c not in CASES and c not in COMMANDS]
    if unknown or a.repeat < 1 or not Path(a.before).is_dir():
        ap.error(f"bad --cases {unknown}, --repeat {a.repeat} or --before {a.before!r}")
    stop, spinners = mp.Event(), []
    if a.busy:
        spinners = [mp.Process(target=_spin, args=(stop,), daemon=True)
                    for _ in range(os.cpu_count() or 1)]
        for s in spinners:
            s.start()
    trees = {"before": str(Path(a.before).resolve()), "after": HERE}
    rows = []
    try:
        load0 = os.getloadavg()[0]
        for name in names:
            reps = {"before": [], "after": []}
            if name in COMMANDS:                 # a user's second run: the cache is warm
                for side in ("before", "after"):
                    _run(trees[side], name, a.threads)
            for _ in range(a.repeat):
                for side in ("before", "after"):
                    reps[side].append(_run(trees[side], name, a.threads))
            best = {s: {k: min(r[k] for r in reps[s]) for k in ("wall", "cpu")}
                    for s in reps}
            row = {"case": name, "kind": "command" if name in COMMANDS else "call",
                   "before": best["before"], "after": best["after"],
                   "wall_ratio": best["after"]["wall"] / best["before"]["wall"],
                   "cpu_ratio": best["after"]["cpu"] / best["before"]["cpu"],
                   "repeats": reps}
            rows.append(row)
            print(f"{name:36s} before {best['before']['wall']:7.3f} s wall "
                  f"{best['before']['cpu']:7.3f} s CPU | after {best['after']['wall']:7.3f} s "
                  f"wall {best['after']['cpu']:7.3f} s CPU | after/before wall "
                  f"{row['wall_ratio']:.3f} CPU {row['cpu_ratio']:.3f}", flush=True)
    finally:
        stop.set()
        for s in spinners:
            s.join(timeout=5)
    result = {"command": command("benchmarks.ab", argv),
              "before": {"tree": trees["before"], "commit": _commit(trees["before"])},
              "after": {"tree": trees["after"], "commit": _commit(trees["after"])},
              "busy": a.busy, "threads": a.threads, "cores": os.cpu_count(),
              "load_average_start": load0, "load_average_end": os.getloadavg()[0],
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cases": rows}
    if a.out:
        write_atomic(a.out, result)
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
