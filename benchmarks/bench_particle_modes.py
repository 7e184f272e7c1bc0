"""Benchmark of :func:`dispersion.particle_modes`: time and memory for 10³, 10⁴, 10⁵ particles.

    python -m benchmarks.bench_particle_modes [--sizes 1000 10000 100000] [--modes 20] [--solid]

A 2D disordered tension state (square lattice jittered by 0.1 Δp, ρ̄ = 0.95ρ₀ with the
summation mass, cubic spline h = 1.3Δp, ε = 0.2, R local, summation density), the fastest
``--modes`` modes by the sparse solve.  Each size runs in its own process, so that its
peak resident memory (``ru_maxrss``) is its own; reported per particle.  Targets: 10⁴ in
≤ 30 s and 10⁵ in ≤ 5 min on 2 cores.  The machine's load (``os.getloadavg``) is
printed with every row, and the process's CPU time (all its threads) beside the wall
time: on a shared machine compare only rows of one run.  The rows go to
``benchmarks/results/particle_modes.json`` (``--out``; ``--out ''`` writes nothing).

``--solid``: the elastic solid instead (the same jittered lattice, ρ_a = 0.97ρ₀(1 ± 1 %),
a random deviatoric stress |S_a^ij| ≤ 0.03ρ₀c₀² per particle, μ = 0.22, P = c₀²(ρ − ρ₀),
ε = 0.2, principal rule, R local, continuity density): its D and both Arnoldi solves
(smallest real part, and the first-order system's rightmost for flutter pairs); rows to
``benchmarks/results/particle_modes_solid.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from benchmarks.saved import RESULTS_DIR, command, write_atomic

RESULTS = os.path.join(RESULTS_DIR, "particle_modes.json")
RESULTS_SOLID = os.path.join(RESULTS_DIR, "particle_modes_solid.json")
#: the solid's state, as the performance page describes it
SOLID_STATE = ("a disordered 2D elastic solid (square lattice jittered by 0.1Δp, ρ_a = "
               "0.97ρ₀(1 ± 1 %), random deviatoric stress |S_a^ij| ≤ 0.03ρ₀c₀², μ = 0.22, "
               "linear EOS, ε = 0.2, principal rule, R local, continuity density; both "
               "Arnoldi solves, the second for flutter pairs)")


def one(n_particles, n_modes, solid=False):
    from dispersion.lattices import get_lattice
    from dispersion.particle_modes import _eigen, flutter_search
    from dispersion.particles import configuration, particle_dynamical_matrix, particle_physics
    cells = int(round(np.sqrt(n_particles)))
    rng = np.random.default_rng(0)
    x, box = get_lattice("square").supercell(cells)
    x = np.mod(x + 0.1 * rng.standard_normal(x.shape), box)
    if solid:
        N = len(x)
        a = 0.03 * (2 * rng.random((N, 2, 2)) - 1)
        rho = 0.97 * (1 + 0.01 * (2 * rng.random(N) - 1))
        ph = particle_physics(eps=0.2, mu=0.22, eos="linear", stress_rule="principal")
        cf = configuration(x, mass=0.97, h=1.3, dp=1.0, box=box, rho=rho, kernel=ph.kernel,
                           density="continuity", solid=True,
                           stress=0.5 * (a + np.swapaxes(a, 1, 2)))
    else:
        ph = particle_physics(eps=0.2)
        cf = configuration(x, mass=0.95 / 1.0031, h=1.3, dp=1.0, box=box, kernel=ph.kernel,
                           density="summation")
    c0 = time.process_time()
    t0 = time.perf_counter()
    D, _ = particle_dynamical_matrix(cf, ph)
    t1 = time.perf_counter()
    c1 = time.process_time()
    lam, _ = _eigen(D, n_modes, flutter=flutter_search(D, ph))
    t2 = time.perf_counter()
    cpu = time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    g = np.abs(np.sqrt(lam.astype(complex)).imag)
    return {"N": len(x), "build_s": t1 - t0, "eigs_s": t2 - t1, "cpu_s": cpu,
            "build_cpu_s": c1 - c0, "nnz_per_row": D.nnz / D.shape[0],
            "peak_rss_bytes": rss, "growth_max": float(g.max()), "load": os.getloadavg()[0]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--solid", action="store_true", help="the elastic solid (docstring)")
    ap.add_argument("--out", help="results file (JSON; default benchmarks/results/"
                                  "particle_modes[_solid].json); '' for none")
    a = ap.parse_args(argv)
    if a.out is None:
        a.out = RESULTS_SOLID if a.solid else RESULTS
    if a.one:
        print(json.dumps(one(a.one, a.modes, a.solid)))
        return
    if a.modes < 1 or any(n < 4 for n in a.sizes):
        ap.exit(2, f"bench_particle_modes: --modes must be >= 1 and --sizes >= 4, got "
                   f"{a.modes}, {a.sizes}\n")
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    rows = []
    print(f"{'N':>7} {'build s':>8} {'eigs s':>8} {'total s':>8} {'nnz/row':>8} "
          f"{'cpu s':>8} {'B/particle':>10} {'growth':>7} {'load':>5}")
    for n in a.sizes:
        out = subprocess.run([sys.executable, "-m", "benchmarks.bench_particle_modes",
                              "--one", str(n), "--modes", str(a.modes)]
                             + (["--solid"] if a.solid else []),
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{r['N']:>7} {r['build_s']:>8.2f} {r['eigs_s']:>8.1f} "
              f"{r['build_s'] + r['eigs_s']:>8.1f} {r['nnz_per_row']:>8.0f} {r['cpu_s']:>8.1f} "
              f"{r['peak_rss_bytes'] / r['N']:>10.0f} {r['growth_max']:>7.4f} {r['load']:>5.1f}",
              flush=True)
        rows.append(r)
        if a.out:
            write_atomic(a.out, {"command": command("benchmarks.bench_particle_modes", argv),
                                 "started": started, "modes": a.modes, "rows": rows,
                                 **({"state": SOLID_STATE} if a.solid else {})})
    if a.out:
        print(f"results written to {a.out}")


if __name__ == "__main__":
    main()
