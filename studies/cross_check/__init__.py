"""Study: every dispersion model's ω² measured on the time-domain solver, fluid and elastic (default run ≈ 3 min on 2 cores; ``--full`` ≈ 9 min).

``python -m studies.cross_check`` runs the ``lattice_mode`` scene (one eigenmode of a
periodic lattice, measured ω² from a cos ωt / cosh γt fit) for a table of cases and
compares the measurement with every dispersion model: ``paper`` (3.12 as printed),
``longitudinal`` (k̂·D·k̂, R frozen), ``full_frozen`` and ``full_local`` (all eigenvalues
of D(k), R frozen or linearised from the local pressure as the algorithm computes it).
The groups of independent runs go through dask together (local processes by default,
``--scheduler tcp://host:port`` for an existing cluster; same numbers either way):

``table``
    Kernels × lattices × h/Δp × ε × ρ̄/ρ₀ × commensurate k (long wavelength → zone
    edge) × branch.  The default is a designed subset (the paper's point h/Δp = 1.3,
    ε = 0.2, ρ̄ = 0.95 with every kernel, lattice, k and branch, plus the whole
    h × ε × ρ̄ factorial with a balanced kernel assignment on fewer k); ``--full`` is
    the whole product.
``dt``
    The leapfrog's own error: ω² measured at 25, 50, 100, 200 steps per period; the
    fitted order (expected 2) separates integrator error from model error.
``spot``
    Critical-ε spot checks: map points of :func:`dispersion.critical_eps` (full
    model, R local, longitudinal branch); ε_c is re-evaluated exactly at the
    commensurate wavevector nearest k* (cells chosen to make it close) and runs at
    ε_c(1 − δ) must grow, at ε_c(1 + δ) must not.
``unstable``
    A branch the maps flag ε_c = ∞ (transverse, under tension): its most unstable
    commensurate mode grows at the predicted rate for several ε.
``hmode``
    The solver's h modes against the engine's D(k) of the same ``h_mode``: variable h
    (continuity and summation density, Δp of f following h or fixed) and grad-h, on the
    chain, square and hexagonal lattices (60 cases; 6 with ``--table quick``).
    The one-branch models (paper, longitudinal) exist for fixed h only.
``elastic``
    The ``elastic_lattice_mode`` scene (the rings' prestressed solid) against the elastic
    D(k) of :func:`dispersion.modes`, with negative controls (:mod:`studies.cross_check.elastic`:
    384 cases, 7 with ``--table quick``); its table is ``elastic_cross_check.nc``.

A model *matches* a case when |ω²_model − ω²_measured| ≤ max(1 % |ω²_measured|,
1e-4 (c₀/Δp)²): the absolute floor matters only for |ω²| < 0.01, where one period is
longer than 63 Δp/c₀.  Writes ``cross_check.nc`` and the parity plot
``cross_check.png`` (fluid groups), ``elastic_cross_check.nc`` and
``elastic_cross_check.png`` (elastic group) to ``--out`` (default ``out/cross_check/``)
and prints the tables.

The package: :mod:`~studies.cross_check.cases` (what to run),
:mod:`~studies.cross_check.run` (one case → a :class:`Result`; all cases → a Dataset),
:mod:`~studies.cross_check.analysis` (statistics and verdicts from the Dataset),
:mod:`~studies.cross_check.elastic` (the elastic group: cases, runs, Dataset, summary),
:mod:`~studies.cross_check.cli` (the command line).  The physics helpers it uses
(commensurate k, branch ω², ε_c at one k, the leapfrog's phase error) are in
:mod:`simulate.mode_analysis`.
"""
from __future__ import annotations

from .analysis import dt_order, summarise
from .cases import (
    ABS_TOL,
    DEFAULTS,
    FLUID_GROUPS,
    GROUPS,
    LATTICES,
    PREDICTIONS,
    REL_TOL,
    SPOT_POINTS,
    TABLE_KERNELS,
    box_cells,
    case_table,
    dt_cases,
    hmode_cases,
    quick_table,
    spot_cases,
    table_modes,
    unstable_cases,
)
from .cli import main
from .run import Result, compute, run_case, to_dataset

__all__ = ["ABS_TOL", "DEFAULTS", "FLUID_GROUPS", "GROUPS", "LATTICES", "PREDICTIONS", "TABLE_KERNELS", "REL_TOL",
           "SMOKE", "SPOT_POINTS", "Result", "box_cells", "case_table", "compute", "dt_cases",
           "dt_order", "hmode_cases", "main", "quick_table", "run_case", "spot_cases", "summarise",
           "table_modes", "to_dataset", "unstable_cases"]

#: A tiny run for the smoke test of every study (two quick-table cases, no cluster).
SMOKE = ["--table", "quick", "--groups", "table", "--max-cases", "2", "--scheduler", "sync",
         "--quiet"]
