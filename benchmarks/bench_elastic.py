"""Benchmark of the elastic D(k) prototype (issue 13), ~30 s.

    python -m benchmarks.bench_elastic [--repeat 3]

Times, on the square lattice with the rings' material (cubic spline, h = 1.5Δp, n = 4):

* ``elastic_D01``: D₀ and D₁ for 10⁴ wavevectors × 20 stress states with R local (the
  full assembly: lattice sums, 3-index δS tensor, rule linearisation) — matrices/s;
* the 2×2 eigenvalues in closed form (``eigvals_sorted``) against ``np.linalg.eigvals``
  on 2·10⁵ matrices;
* ``elastic_critical_eps`` for 21 stress states (48-grid, 4 refinement rounds, growth
  rates and ε_opt) — what one model of ``python -m studies.elastic_eps`` costs.

Best of ``--repeat`` runs; the machine is shared, so compare only numbers from one run.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from dispersion.elastic import eigvals_sorted, elastic_D01, prepare_elastic
from dispersion.elastic_critical import elastic_critical_eps, zone_grid


def _best(f, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def states(n=20, seed=0):
    """A batch of (ρ̄, S̄) states for the assembly benchmark.

    Examples
    --------
    >>> rho, S = states(3)
    >>> rho.shape, S.shape
    ((3,), (3, 2, 2))
    """
    rng = np.random.default_rng(seed)
    A = 0.03 * rng.normal(size=(n, 2, 2))
    return 1.0 - 0.02 * rng.random(n), 0.5 * (A + np.swapaxes(A, 1, 2))


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_elastic")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    rho, S = states(20)
    st = prepare_elastic(rho_ratio=rho, stress=S, stress_rule="principal", local_R=True,
                         xsph=0.5)
    kv = zone_grid(st.lattice, 100)[:10000]
    t = _best(lambda: elastic_D01(st, kv), args.repeat)
    n = kv.shape[0] * rho.size
    print(f"elastic_D01: {kv.shape[0]} k x {rho.size} states = {n} (D0, D1) pairs in "
          f"{t:.3f} s: {n / t:.3g} pairs/s ({len(st.offsets)} offsets)")
    D = np.random.default_rng(1).normal(size=(200000, 2, 2))
    t1 = _best(lambda: eigvals_sorted(D), args.repeat)
    t2 = _best(lambda: np.linalg.eigvals(D), args.repeat)
    print(f"2x2 eigenvalues of {D.shape[0]} matrices: closed form {t1:.3f} s, "
          f"np.linalg.eigvals {t2:.3f} s ({t2 / t1:.1f}x)")
    principal = np.array([[0.03, 0.0]] * 15 + [[0.03, 0.03], [0.03, -0.03], [0.03, -0.01]] * 2)
    angle = np.radians(np.r_[np.tile([0, 15, 30, 45, 135], 3), [0, 0, 0, 45, 45, 45]])
    t = _best(lambda: elastic_critical_eps(principal=principal, angle=angle,
                                           stress_rule="principal", local_R=True, xsph=0.5),
              1)
    print(f"elastic_critical_eps, {len(angle)} states, 48-grid + 4 refinements: {t:.2f} s")


if __name__ == "__main__":
    main()
