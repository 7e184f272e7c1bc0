"""Study: work–precision — error against wall time of the solver and of the critical-ε search (default ≈ 3 min on one free core, ``--quick`` ≈ 1 min).

``python -m studies.speed_vs_error`` runs four series of independent jobs
(:mod:`~studies.speed_vs_error.cases`) through dask (serial by default, so the timings
are not disturbed by each other; ``--scheduler processes`` or ``tcp://host:port``
trades that for speed), each job timed on one thread after an untimed warm-up:

* ``expansion_dt`` — the 1D expansion's central density at t = 2 against (4.3), at
  h/Δp = 2 (space error zero), dt halved, for leapfrog, leapfrog1 and midpoint;
* ``expansion_dp`` — the same at t = 1 for Δp → 0 at fixed h (the scene's default h);
* ``lattice`` — a square-lattice eigenmode's measured ω² against
  :func:`dispersion.omega2` over steps per period, every integrator;
* ``dispersion`` — ε_c of the whole-zone search over ``k_points`` × ``refine_iters``
  against a converged reference map.

The solver series each get one run at the scene's default settings, marked in the
figures.  Writes ``speed_vs_error.nc`` (dim ``run``; fitted orders as attrs
``order_<series>``) and the figures ``speed_vs_error_expansion.png``,
``speed_vs_error_lattice.png``, ``speed_vs_error_dispersion.png`` (drawn from the file by
:mod:`figures.speed_vs_error`) to ``--out`` (default ``out/speed_vs_error/``), and prints
the tables.  How to read them: ``docs/speed_vs_error.md``.
"""
from __future__ import annotations

from .cases import DEFAULTS, INTEGRATORS, PROBLEMS, QUICK, jobs, settings
from .cli import main
from .run import compute, fit_order, fit_orders, run_job, to_dataset

__all__ = ["DEFAULTS", "INTEGRATORS", "PROBLEMS", "QUICK", "SMOKE", "compute", "fit_order",
           "fit_orders", "jobs", "main", "run_job", "settings", "to_dataset"]

#: A tiny run for the smoke test of every study (a few seconds, no cluster).
SMOKE = ["--quick", "--integrators", "leapfrog", "--problems",
         "expansion_dt,lattice,dispersion", "--kernels", "cubic_spline", "--h", "1.6",
         "--k-points", "4", "8", "16", "--refine-iters", "0", "--ref", "32", "10",
         "--scheduler", "sync", "--quiet"]
