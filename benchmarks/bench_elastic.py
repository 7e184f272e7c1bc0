"""Benchmark of the engine's elastic solid operator, ≈ 1 min.

    python -m benchmarks.bench_elastic [--repeat 3]

On the square lattice with the rings' material (cubic spline, h = 1.5Δp, n = 4, μ = 0.22,
principal rule, R local, XSPH 0.5):

* ``dispersion.dynamical_matrix`` of the solid on 10⁴ wavevectors × 10 ε against the
  fluid's at the same size — matrices/s;
* the 2×2 eigenvalues in closed form (the engine's ``operator.eigvals``) against
  ``np.linalg.eigvals`` on 2·10⁵ matrices;
* ``dispersion.critical_eps`` of the solid for the 21 stress states of
  ``studies.elastic_eps`` one after another (one (lattice, rule, R, XSPH) column of the
  study's map: whole zone, 48 radial levels, growth floor 1e-3) against the fluid's
  whole-zone search at the same parameters.

Best of ``--repeat`` runs (the searches: one run); the machine is shared, so compare only
numbers from one run.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import dispersion
from dispersion import operator as op

MAT = dict(lattice="square", h_over_dp=1.5, n=4, eos="linear")
SOLID = dict(mu=0.22, stress_rule="principal", xsph=0.5)


def _best(f, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_elastic")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    k = np.linspace(0.05, np.pi, 100)
    ang = np.linspace(0.0, np.pi, 100)
    eps = np.linspace(0.0, 0.3, 10)
    rho, S = dispersion.stress_state([0.03, 0.0], np.pi / 4, mu=0.22)
    n = k.size * ang.size * eps.size
    ts = _best(lambda: dispersion.dynamical_matrix(k, direction=ang, eps=eps, rho_ratio=rho[0],
                                                   stress=S[0], **SOLID, **MAT), args.repeat)
    tf = _best(lambda: dispersion.dynamical_matrix(k, direction=ang, eps=eps, rho_ratio=rho[0],
                                                   **MAT), args.repeat)
    print(f"dynamical_matrix, {k.size} k x {ang.size} directions x {eps.size} eps = {n} "
          f"matrices, R local: solid {ts:.3f} s ({n / ts:.3g}/s), fluid {tf:.3f} s "
          f"({n / tf:.3g}/s): solid/fluid {ts / tf:.1f}x")
    D = np.random.default_rng(1).normal(size=(200000, 2, 2))
    t1 = _best(lambda: op.eigvals(D, False), args.repeat)
    t2 = _best(lambda: np.linalg.eigvals(D), args.repeat)
    print(f"2x2 eigenvalues of {D.shape[0]} matrices: closed form {t1:.3f} s, "
          f"np.linalg.eigvals {t2:.3f} s ({t2 / t1:.1f}x)")
    from studies.elastic_eps import states
    st = states()
    t0 = time.perf_counter()
    for _, s1, s2, a in st:                       # the study's tasks, one after another
        r, Sb = dispersion.stress_state([s1, s2], np.radians(a), mu=0.22)
        dispersion.critical_eps(rho_ratio=r[0], stress=Sb[0], growth_tol=1e-3,
                                eps=[0.0, 0.1, 0.15, 0.2], **SOLID, **MAT)
    t = time.perf_counter() - t0
    t0 = time.perf_counter()
    dispersion.critical_eps(rho_ratio=0.97, eps=[0.0, 0.1, 0.15, 0.2], xsph=0.5, **MAT)
    tfl = time.perf_counter() - t0
    print(f"critical_eps of the solid, {len(st)} states (whole zone, k_points 48): {t:.1f} s "
          f"({t / len(st):.2f} s per state); the fluid at rho 0.97 (wedge): {tfl:.2f} s")


if __name__ == "__main__":
    main()
