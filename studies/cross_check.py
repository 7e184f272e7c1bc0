"""Study: every dispersion model's ω² measured on the time-domain solver (default run ≈ 2 min on 2 cores; ``--full`` ≈ 7 min).

``python -m studies.cross_check`` runs the ``lattice_mode`` scene (one eigenmode of a
periodic lattice, measured ω² from a cos ωt / cosh γt fit) for a table of cases and
compares the measurement with every dispersion model: ``paper`` (3.12 as printed),
``longitudinal`` (k̂·D·k̂, R frozen), ``full_frozen`` and ``full_local`` (all eigenvalues
of D(k), R frozen or linearised from the local pressure as the algorithm computes it).
Four groups of independent runs go through dask together (local processes by default,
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

A model *matches* a case when |ω²_model − ω²_measured| ≤ max(1 % |ω²_measured|,
1e-4 (c₀/Δp)²): the absolute floor matters only for |ω²| < 0.01, where one period is
longer than 63 Δp/c₀.  Writes ``cross_check.nc`` and the parity plot
``cross_check.png`` to ``--out`` (default ``out/cross_check/``) and prints a table.
"""
from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
import time
import warnings
from numbers import Integral, Real

import numpy as np
import xarray as xr

import dispersion
import simulate
from simulate.scenes import lattice_mode
from simulate.scenes.lattice_mode import lattice_positions, parse_mode, wavevector

from ._common import add_common_args, atomic_to_netcdf, compute_chunks, output_dir, print_table

__all__ = ["ABS_TOL", "DEFAULTS", "MODELS", "REL_TOL", "case_table", "compute", "dt_cases",
           "dt_order", "main", "min_cells", "quick_table", "run_case", "spot_cases",
           "summarise", "table_modes", "unstable_cases"]

#: Dispersion models compared (attrs ``omega2_<model>`` of the lattice_mode scene).
MODELS = ("paper", "longitudinal", "full_frozen", "full_local")
#: The integrator whose error the ``dt`` group measures (appendix A4–A8), pinned.
INTEGRATOR = "leapfrog"
#: One-branch models describe only the longitudinal branch.
ONE_BRANCH = ("paper", "longitudinal")
KERNELS = ("cubic_spline", "quintic", "wendland_c2")
LATTICES = ("chain", "square", "hexagonal")
GROUPS = ("table", "dt", "spot", "unstable")
TABLES = ("default", "full", "quick")
#: Relative tolerance of "the model matches the measurement".
REL_TOL = 0.01
#: Absolute tolerance in (c₀/Δp)² where |ω²| is near 0 (1 % of |ω²| = 0.01).
ABS_TOL = 1e-4

DEFAULTS = {
    "kernels": KERNELS,                  # kernels of the table
    "lattices": LATTICES,                # chain (1D), square and hexagonal (2D)
    "h_over_dp": (1.0, 1.3, 1.5),        # smoothing length / particle spacing
    "eps": (0.0, 0.1, 0.2),              # artificial-pressure coefficient ε
    "rho_ratio": (0.95, 1.05),           # ρ̄/ρ₀: tension and compression
    "n": 4.0,                            # artificial-pressure exponent
    "paper_point": {"h_over_dp": 1.3, "eps": 0.2, "rho_ratio": 0.95},  # Monaghan's case
    "steps_per_period": 100,             # leapfrog steps per period (or e-folding time)
    "periods": 2.0,                      # run length in periods (or e-folding times)
    "t_cap": 120.0,                      # longest run (Δp/c₀): near-zero |ω²| gets < 1 period
    "amplitude": 1e-5,                   # mode amplitude (Δp): linear regime
    "delta": 0.1,                        # spot checks at ε_c(1 ∓ δ)
    "dt_steps": (25, 50, 100, 200),      # steps per period of the dt-order runs
    "chain_cells": 32,                   # chain length (cheap, so long wavelengths reach far)
    "max_cells": 24,                     # largest 2D box of the spot checks' k* search
}

_PAPER = DEFAULTS["paper_point"]


# --------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------
def _check_names(name, values, valid):
    vals = (values,) if isinstance(values, str) else tuple(values)
    if not vals:
        raise ValueError(f"{name} is empty")
    for v in vals:
        if v not in valid:
            raise ValueError(f"unknown {name} {v!r}; choose from {list(valid)}")
    return vals


def _check_floats(name, values, *, low, strict):
    vals = np.atleast_1d(np.asarray(values, dtype=object))
    if vals.size == 0:
        raise ValueError(f"{name} is empty")
    out = []
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) \
                or (v <= low if strict else v < low):
            raise ValueError(f"{name} must be finite and {'>' if strict else '>='} {low}, "
                             f"got {v!r}")
        out.append(float(v))
    return tuple(out)


def _check_int(name, v, low):
    if isinstance(v, bool) or not isinstance(v, Integral) or v < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
    return int(v)


def _check_run_options(*, steps_per_period, periods, t_cap, amplitude, delta):
    _check_int("steps_per_period", steps_per_period, 8)
    _check_floats("periods", periods, low=0.0, strict=True)
    _check_floats("t_cap", t_cap, low=0.0, strict=True)
    _check_floats("amplitude", amplitude, low=0.0, strict=True)
    (d,) = _check_floats("delta", delta, low=0.0, strict=True)
    if d >= 1:
        raise ValueError(f"delta must be in (0, 1), got {delta!r}")
    if not amplitude < 1e-2:
        raise ValueError(f"amplitude must be < 1e-2 dp (linear regime), got {amplitude!r}")


# --------------------------------------------------------------------------------------
# the case table
# --------------------------------------------------------------------------------------
def min_cells(kernel, lattice, h_over_dp):
    """The study's box (particles per side): the scene's smallest box
    (:func:`simulate.scenes.lattice_mode.min_cells`, twice the neighbour-search radius
    with the Verlet skin), made even and at least 8 in 2D so that several commensurate
    k lie between the longest wave and the zone edge; the chain is always
    ``DEFAULTS["chain_cells"]`` long (cheap, so long wavelengths reach far).

    Examples
    --------
    >>> min_cells("cubic_spline", "square", 1.3), min_cells("quintic", "hexagonal", 1.5)
    (8, 12)
    """
    if lattice == "chain":
        return DEFAULTS["chain_cells"]
    c = lattice_mode.min_cells(lattice, kernel, h_over_dp)
    return max(c + c % 2, 8)


def table_modes(lattice, cells, *, reduced=False):
    """Commensurate modes ``(mode, label)`` from the longest wave to the zone edge.

    chain: k = 2π i/L, i = 1, L/8, L/4, 3L/8, L/2 (k = π); square: along x (long, mid,
    X = (π, 0)) and the diagonal (mid, M = (π, π)); hexagonal (rectangular supercell,
    k = 2π(i/L_x, j/L_y)): along x (long, mid, k = π), oblique (L/4, L/4) and the
    M point (0, L/2) on the y axis.  ``reduced`` keeps the mid and zone-edge ones.

    Examples
    --------
    >>> [m for m, _ in table_modes("square", 8)]
    ['1,0', '2,0', '4,0', '2,2', '4,4']
    """
    c = cells
    q = max(1, c // 4)
    if lattice == "chain":
        full = [(f"{i}", lab) for i, lab in ((1, "long"), (c // 8, "k/kBZ=1/4"),
                                            (c // 4, "k/kBZ=1/2"), (3 * c // 8, "k/kBZ=3/4"),
                                            (c // 2, "edge"))]
        keep = ("k/kBZ=1/2", "edge")
    elif lattice == "square":
        full = [("1,0", "long x"), (f"{q},0", "mid x"), (f"{c // 2},0", "X edge"),
                (f"{q},{q}", "mid diagonal"), (f"{c // 2},{c // 2}", "M corner")]
        keep = ("long x", "X edge", "M corner")
    else:
        full = [("1,0", "long x"), (f"{q},0", "mid x"), (f"{c // 2},0", "k=pi x"),
                (f"{q},{q}", "oblique"), (f"0,{c // 2}", "M edge y")]
        keep = ("k=pi x", "M edge y")
    return [(m, lab) for m, lab in full if not reduced or lab in keep]


def _branches(lattice):
    return ("longitudinal",) if lattice == "chain" else ("longitudinal", "transverse")


def _cases_for(kernel, lattice, h, eps, rho, n, *, reduced, group="table"):
    cells = min_cells(kernel, lattice, h)
    out = []
    for (mode, label), branch in itertools.product(table_modes(lattice, cells, reduced=reduced),
                                                   _branches(lattice)):
        out.append({"group": group, "kernel": kernel, "lattice": lattice,
                    "h_over_dp": float(h), "n": float(n), "eps": float(eps),
                    "rho_ratio": float(rho), "cells": cells, "mode": mode,
                    "mode_label": label, "branch": branch})
    return out


def _dedupe(cases):
    seen, out = set(), []
    for c in cases:
        key = tuple(sorted((k, v) for k, v in c.items() if k != "mode_label"))
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


def case_table(*, full=False, kernels=DEFAULTS["kernels"], lattices=DEFAULTS["lattices"],
               h_over_dp=DEFAULTS["h_over_dp"], eps=DEFAULTS["eps"],
               rho_ratio=DEFAULTS["rho_ratio"], n=DEFAULTS["n"]):
    """The cases of the ``table`` group (list of dicts of scene parameters).

    ``full``: the whole product kernels × lattices × h × ε × ρ̄ × modes × branches.
    Default design: (a) the paper's point (h/Δp = 1.3, ε = 0.2, ρ̄ = 0.95, if in the
    ranges) with every kernel, lattice, mode and branch; (b) every (h, ε, ρ̄)
    combination once, its kernel assigned Latin-square fashion
    (kernel index = (i_h + i_ε) mod 3, so each kernel meets every h and every ε), on the
    reduced modes of every lattice.

    Examples
    --------
    >>> len(case_table()), len(case_table(full=True))
    (279, 1350)
    """
    kernels = _check_names("kernel", kernels, KERNELS)
    lattices = _check_names("lattice", lattices, LATTICES)
    hs = _check_floats("h_over_dp", h_over_dp, low=0.0, strict=True)
    es = _check_floats("eps", eps, low=0.0, strict=False)
    rs = _check_floats("rho_ratio", rho_ratio, low=0.0, strict=True)
    (n,) = _check_floats("n", n, low=0.0, strict=False)
    cases = []
    if full:
        for ker, lat, h, e, r in itertools.product(kernels, lattices, hs, es, rs):
            cases += _cases_for(ker, lat, h, e, r, n, reduced=False)
        return cases
    paper = (_PAPER["h_over_dp"], _PAPER["eps"], _PAPER["rho_ratio"])
    if paper[0] in hs and paper[1] in es and paper[2] in rs:
        for ker, lat in itertools.product(kernels, lattices):
            cases += _cases_for(ker, lat, *paper, n, reduced=False)
    for (ih, h), (ie, e), r in itertools.product(enumerate(hs), enumerate(es), rs):
        ker = kernels[(ih + ie) % len(kernels)]
        for lat in lattices:
            cases += _cases_for(ker, lat, h, e, r, n, reduced=True)
    return _dedupe(cases)


def quick_table():
    """A representative subset of the table (runs in ≈ 15 s): the paper's point on the
    square lattice (both branches, mid k and zone edge, growing and oscillating), a
    compressed hexagonal case (Wendland C2), a chain case with ε = 0.1, the quintic
    kernel at h/Δp = 1.0 (a transverse |ω²| < 0.01 that needs the absolute floor) and a
    slow stable mode (ω² = 0.0013, 0.1 period) among fast-growing ones (cubic spline,
    h/Δp = 1.0, ε = 0).

    Examples
    --------
    >>> len(quick_table())
    9
    """
    base = {"group": "table", "n": 4.0, **_PAPER}
    sq = {**base, "kernel": "cubic_spline", "lattice": "square", "cells": 8}
    return [
        {**sq, "mode": "2,0", "mode_label": "mid x", "branch": "longitudinal"},
        {**sq, "mode": "4,0", "mode_label": "X edge", "branch": "longitudinal"},
        {**sq, "mode": "4,0", "mode_label": "X edge", "branch": "transverse"},
        {**sq, "mode": "2,2", "mode_label": "mid diagonal", "branch": "transverse"},
        {**base, "kernel": "wendland_c2", "lattice": "hexagonal", "cells": 8, "mode": "2,2",
         "mode_label": "oblique", "branch": "longitudinal", "rho_ratio": 1.05, "eps": 0.1},
        {**base, "kernel": "cubic_spline", "lattice": "chain", "cells": 16, "mode": "5",
         "mode_label": "mid", "branch": "longitudinal", "eps": 0.1, "h_over_dp": 1.5},
        {**base, "kernel": "quintic", "lattice": "square", "cells": 8, "mode": "2,0",
         "mode_label": "mid x", "branch": "longitudinal", "h_over_dp": 1.0, "eps": 0.0,
         "rho_ratio": 1.05},
        {**base, "kernel": "quintic", "lattice": "square", "cells": 8, "mode": "2,0",
         "mode_label": "mid x", "branch": "transverse", "h_over_dp": 1.0, "eps": 0.0,
         "rho_ratio": 1.05},
        {**base, "kernel": "cubic_spline", "lattice": "square", "cells": 8, "mode": "1,0",
         "mode_label": "long x", "branch": "transverse", "h_over_dp": 1.0, "eps": 0.0},
    ]


def dt_cases(steps=DEFAULTS["dt_steps"]):
    """The ``dt`` group: the paper's point, square lattice, cubic spline, at each number
    of steps per period — a stable longitudinal mode (k = π/2 along x) and the growing
    transverse zone-edge mode.

    Examples
    --------
    >>> [c["steps_per_period"] for c in dt_cases()][:4]
    [25, 50, 100, 200]
    """
    steps = tuple(_check_int("dt steps", s, 8) for s in steps)
    if len(steps) < 3:
        raise ValueError(f"dt steps needs at least 3 values to fit an order, got {steps!r}")
    base = {"group": "dt", "kernel": "cubic_spline", "lattice": "square", "n": 4.0,
            "cells": 8, **_PAPER}
    out = []
    for (mode, label, branch), s in itertools.product(
            (("2,0", "mid x", "longitudinal"), ("4,0", "X edge", "transverse")), steps):
        out.append({**base, "mode": mode, "mode_label": label, "branch": branch,
                    "steps_per_period": s})
    return out


# --------------------------------------------------------------------------------------
# predictions used to place the spot checks
# --------------------------------------------------------------------------------------
def _box(lattice, cells):
    return lattice_positions(lattice, cells)[1]


def _kvec(lattice, cells, mode):
    dim = dispersion.get_lattice(lattice).dim
    return wavevector(parse_mode(mode, dim), _box(lattice, cells))


def _angle(kvec):
    if kvec.size == 1:
        return 0.0 if kvec[0] > 0 else np.pi
    return float(np.arctan2(kvec[1], kvec[0]))


def _mass(kernel, lattice, h, rho):
    return dispersion.summation_mass(kernel=kernel, lattice=lattice, h_over_dp=h,
                                     rho_ratio=rho)


def branch_omega2(kvec, branch, *, kernel, lattice, h_over_dp, n, eps, rho_ratio,
                  local_R=True):
    """ω² (real part) of the ``longitudinal``/``transverse`` eigenvalue of D(k), chosen
    by the lattice_mode scene's :func:`~simulate.scenes.lattice_mode.branch_index`
    (largest/smallest |Re X · k̂|).

    Examples
    --------
    At ε = 0 under tension R vanishes, so along x it is the k̂·D·k̂ model's value:

    >>> kw = dict(kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4.0, eps=0.0,
    ...           rho_ratio=0.95)
    >>> w = branch_omega2(np.array([np.pi, 0.0]), "longitudinal", **kw)
    >>> ref = dispersion.omega2(np.pi, model="longitudinal", direction=0.0,
    ...                         mass=_mass("cubic_spline", "square", 1.3, 0.95), **kw)
    >>> round(w, 4), bool(abs(w - float(ref)) < 1e-12)
    (-0.0791, True)
    """
    kvec = np.asarray(kvec, float)
    kk = float(np.linalg.norm(kvec))
    md = dispersion.modes(kk, kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                          eps=eps, rho_ratio=rho_ratio, direction=_angle(kvec),
                          local_R=local_R, mass=_mass(kernel, lattice, h_over_dp, rho_ratio))
    w = np.asarray(md.omega2.values).reshape(-1)
    pol = np.asarray(md.polarisation.values).reshape(w.size, -1)
    return float(np.real(w[lattice_mode.branch_index(branch, pol, kvec / kk)]))


# --------------------------------------------------------------------------------------
# spot checks and the never-stable branch
# --------------------------------------------------------------------------------------
def nearest_commensurate(kvec, lattice, *, cells_min, cells_max=DEFAULTS["max_cells"]):
    """(cells, mode) of the periodic box in [cells_min, cells_max] (even) whose
    commensurate wavevector is nearest ``kvec``; returns (cells, mode string, k-vector).

    Examples
    --------
    >>> c, m, k = nearest_commensurate(np.array([2.747, 0.0]), "square", cells_min=8)
    >>> c, m, round(float(k[0]), 4)
    (16, '7,0', 2.7489)
    """
    kvec = np.asarray(kvec, float)
    best = None
    for c in range(cells_min + cells_min % 2, cells_max + 1, 2):
        box = np.asarray(_box(lattice, c))
        idx = np.rint(kvec * box / (2 * np.pi)).astype(int)
        for d in itertools.product(*[(-1, 0, 1)] * kvec.size):
            m = idx + np.asarray(d)
            if not np.any(m):
                continue
            k = 2 * np.pi * m / box
            err = float(np.linalg.norm(k - kvec))
            if best is None or err < best[0] - 1e-12:
                best = (err, c, ",".join(str(int(v)) for v in m), k)
    return best[1], best[2], best[3]


def eps_crit_at(kvec, branch, *, kernel, lattice, h_over_dp, n, rho_ratio, eps_hi=5.0):
    """ε at which the branch's ω²(k) at this exact wavevector crosses zero (full model,
    R local): D = D₀ + εD₁, found by a root bracket on [0, eps_hi]; NaN if no crossing.

    Examples
    --------
    >>> round(eps_crit_at(np.array([np.pi, 0.0]), "longitudinal", kernel="cubic_spline",
    ...       lattice="square", h_over_dp=1.3, n=4.0, rho_ratio=0.95), 4)
    0.1498
    """
    from scipy.optimize import brentq

    def f(e):
        return branch_omega2(kvec, branch, kernel=kernel, lattice=lattice,
                             h_over_dp=h_over_dp, n=n, eps=e, rho_ratio=rho_ratio)

    lo, hi = f(0.0), f(eps_hi)
    if not (lo < 0 < hi):
        return float("nan")
    return float(brentq(f, 0.0, eps_hi, xtol=1e-14, rtol=1e-13))


#: Map points of the spot checks: (kernel, lattice, h/Δp), n = 4, ρ̄ = 0.95.
SPOT_POINTS = (("cubic_spline", "square", 1.3), ("cubic_spline", "square", 1.5),
               ("wendland_c2", "square", 1.3), ("quintic", "square", 1.3))


def spot_cases(points=SPOT_POINTS, *, n=4.0, rho_ratio=0.95, delta=DEFAULTS["delta"]):
    """The ``spot`` group: for each map point the longitudinal branch's ε_c and k* from
    :func:`dispersion.critical_eps` (full, R local); the box and mode whose commensurate
    k is nearest k*; ε_c re-evaluated exactly there; runs at ε_c(1 − δ), ε_c(1 + δ).

    Examples
    --------
    >>> [round(c["eps"], 4) for c in spot_cases(SPOT_POINTS[:1])]
    [0.1349, 0.1648]
    """
    out = []
    for kernel, lattice, h in points:
        ds = dispersion.critical_eps(kernel=kernel, lattice=lattice, h_over_dp=h, n=n,
                                     rho_ratio=rho_ratio, model="full", local_R=True)
        lf = ds.longitudinal_fraction_branch.fillna(-1.0).values
        b = int(np.argmax(lf))
        e_map = float(ds.eps_crit_branch.values[b])
        if not np.isfinite(e_map) or e_map <= 0:
            continue
        dim = dispersion.get_lattice(lattice).dim
        kstar = np.asarray(ds.kvec_crit_branch.values[b])[:dim]
        cells, mode, kc = nearest_commensurate(kstar, lattice,
                                               cells_min=min_cells(kernel, lattice, h))
        pars = {"kernel": kernel, "lattice": lattice, "h_over_dp": h, "n": n,
                "rho_ratio": rho_ratio}
        e_k = eps_crit_at(kc, "longitudinal", **pars)
        for side, sign in (("below", -1), ("above", +1)):
            out.append({"group": "spot", **pars, "eps": e_k * (1 + sign * delta),
                        "cells": cells, "mode": mode, "mode_label": f"spot {side}",
                        "branch": "longitudinal", "eps_crit_map": e_map,
                        "eps_crit_k": e_k, "k_star": float(np.linalg.norm(kstar)),
                        "delta": float(delta), "side": side})
    return out


def unstable_cases(*, kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4.0,
                   rho_ratio=0.95, eps_values=(0.2, 0.5, 1.0)):
    """The ``unstable`` group: a branch the map flags ε_c = ∞ (its most unstable mode at
    each ε from :func:`dispersion.critical_eps`, at the nearest commensurate k), run to
    show it growing at the predicted rate whatever ε.

    Examples
    --------
    >>> [(c["mode"], c["branch"]) for c in unstable_cases(eps_values=(0.2,))]
    [('4,0', 'transverse')]
    """
    out = []
    cmin = min_cells(kernel, lattice, h_over_dp)
    dim = dispersion.get_lattice(lattice).dim
    for e in eps_values:
        ds = dispersion.critical_eps(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                                     rho_ratio=rho_ratio, model="full", local_R=True, eps=e)
        inf = np.flatnonzero(~np.isfinite(ds.eps_crit_branch.values))
        if inf.size == 0:
            continue
        b = int(inf[0])
        kv = np.asarray(ds.kvec_unstable_branch.values[b])[:dim]
        cells, mode, kc = nearest_commensurate(kv, lattice, cells_min=cmin)
        # which polarisation: the map's branch b at k — longitudinal if its |X·k̂| > 0.5
        md = dispersion.modes(float(np.linalg.norm(kc)), kernel=kernel, lattice=lattice,
                              h_over_dp=h_over_dp, n=n, eps=e, rho_ratio=rho_ratio,
                              direction=_angle(kc), local_R=True,
                              mass=_mass(kernel, lattice, h_over_dp, rho_ratio))
        pol = np.real(np.asarray(md.polarisation.values)).reshape(dim, dim)
        lf = abs(float(pol[b] @ (kc / np.linalg.norm(kc))))     # same branch order as the map
        out.append({"group": "unstable", "kernel": kernel, "lattice": lattice,
                    "h_over_dp": float(h_over_dp), "n": float(n), "eps": float(e),
                    "rho_ratio": float(rho_ratio), "cells": cells, "mode": mode,
                    "mode_label": "most unstable", "branch":
                    "longitudinal" if lf > 0.5 else "transverse",
                    "growth_map": float(ds.growth_max_branch.values[b])})
    return out


# --------------------------------------------------------------------------------------
# one case
# --------------------------------------------------------------------------------------
_SCENE_KEYS = ("kernel", "lattice", "h_over_dp", "n", "eps", "rho_ratio", "cells", "mode",
               "branch")


def _scene_params(case, *, steps_per_period, periods, amplitude):
    """The lattice_mode Params of a case (R local as the algorithm, summation density,
    the pinned integrator, one snapshot interval: only the per-step amplitude is used)."""
    return simulate.make_params(
        lattice_mode, **{k: case[k] for k in _SCENE_KEYS}, local_R=True, amplitude=amplitude,
        steps_per_period=steps_per_period, periods=periods, snapshots=1,
        integrator=INTEGRATOR, density="summation")


def _null_row(case, p, err, *, t_cap):
    """A null mode (the scene's :class:`~simulate.scenes.lattice_mode.NullModeError`,
    e.g. Wendland C2, chain, h = 1.5, k = π: ω² = 1e-33): it has no period to count
    ``periods`` in, so it is recorded, not run."""
    mass = _mass(case["kernel"], case["lattice"], case["h_over_dp"], case["rho_ratio"])
    w_max, g_max, _ = lattice_mode.lattice_extremes(p, mass=mass)     # memoised by plan
    nan = float("nan")
    out = {**case, "omega_max_lattice": w_max, "growth_max_lattice": g_max,
           "t_max": min(float(t_cap), p.max_efold / g_max if g_max > 0 else np.inf),
           "status": "null mode", "steps_per_period": 0, "periods": 0.0,
           "omega2_planned": err.omega2, "omega2_measured": nan, "omega2_measured_fd": nan,
           "fit_residual": nan, "fit_form": "none", "dt": nan, "duration": nan,
           "k": float(np.linalg.norm(_kvec(case["lattice"], case["cells"], case["mode"]))),
           "n_particles": 0, "wall_time": 0.0, "growth_factor": nan, "final_ratio": nan,
           "energy_drift_relative": nan, "dt_max": nan, "dt_limited": 0, "run_capped": 0}
    for m in MODELS:
        out[f"omega2_{m}"] = nan
    out.update({"omega2_full_local_imag": nan, "kx": nan, "ky": nan})
    return out


def run_case(case, *, steps_per_period=DEFAULTS["steps_per_period"],
             periods=DEFAULTS["periods"], t_cap=DEFAULTS["t_cap"],
             amplitude=DEFAULTS["amplitude"]):
    """Run the lattice_mode scene for one case; return a flat dict of scalars.

    ``periods`` periods (or e-folding times) at ``steps_per_period`` steps; the case's
    own ``steps_per_period`` (dt group) overrides the default.  R is always computed
    from the local pressure (``local_R=True``), as the algorithm does.

    The scene plans the run (:func:`simulate.scenes.lattice_mode.plan`): it bounds the
    step by its ``dt_max`` (0.5 min(2/ω_max, h/c̄) over the box's modes, so a slow mode
    among fast ones gets more steps per period) and caps the run at ``max_efold`` = 12
    e-foldings of the box's fastest-growing mode (so round-off-seeded modes stay
    linear; its RunCappedWarning is silenced here and recorded as ``run_capped``).
    The study adds only its own policy: a run longer than ``t_cap`` (Δp/c₀) is given
    ``t_end = t_cap`` instead (a near-zero |ω²| then runs part of a period, which the
    cos ωt fit still resolves), and a null mode is recorded as status "null mode".
    """
    p = _scene_params(case, steps_per_period=case.get("steps_per_period", steps_per_period),
                      periods=periods, amplitude=amplitude)
    try:
        plan = lattice_mode.plan(p)
    except lattice_mode.NullModeError as err:
        return _null_row(case, p, err, t_cap=t_cap)
    if plan["run"]["t_end_requested"] > t_cap:
        p = dataclasses.replace(p, t_end=float(t_cap))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lattice_mode.RunCappedWarning)   # in run_capped
        ds = simulate.run("lattice_mode", progress=False, **dataclasses.asdict(p))
    wall = time.perf_counter() - t0
    a = ds.attrs
    amp = np.asarray(ds.mode_amplitude.values)
    out = {**case, "omega_max_lattice": float(a["omega_max_lattice"]),
           "growth_max_lattice": float(a["growth_max_lattice"]),
           "t_max": min(float(t_cap), float(a["t_cap"])), "status": "ok",
           "steps_per_period": round(float(a["mode_time"]) / float(a["dt"])),
           "periods": float(a["periods_run"]), "omega2_planned": plan["omega2"],
           "omega2_measured": float(a["omega2_measured"]),
           "omega2_measured_fd": float(a["omega2_measured_fd"]),
           "fit_residual": float(a["fit_residual"]), "fit_form": str(a["fit_form"]),
           "dt": float(a["dt"]), "duration": float(a["t_end"]), "k": float(a["k"]),
           "n_particles": int(a["n_particles"]), "wall_time": wall,
           "growth_factor": float(np.max(np.abs(amp)) / abs(amp[0])),
           "final_ratio": float(amp[-1] / amp[0]),
           "energy_drift_relative": float(a["energy_drift_relative"]),
           "dt_max": float(a["dt_max"]), "dt_limited": int(a["dt_limited"]),
           "run_capped": int(a["run_capped"])}
    for m in MODELS:
        out[f"omega2_{m}"] = float(a[f"omega2_{m}"])
    out["omega2_full_local_imag"] = float(a.get("omega2_full_local_imag", 0.0))
    kv = np.asarray(a["kvec"], float).reshape(-1)
    out["kx"] = float(kv[0])
    out["ky"] = float(kv[1]) if kv.size > 1 else 0.0
    return out


def _job(case, opts):
    return run_case(case, **opts)


# --------------------------------------------------------------------------------------
# the whole study
# --------------------------------------------------------------------------------------
_FLOAT_META = ("eps_crit_map", "eps_crit_k", "k_star", "delta", "growth_map")
_STR_META = ("side",)


def _leapfrog_corrected(w2, dt):
    """ω² with the leapfrog's phase error removed: a Störmer–Verlet orbit of ω_true has
    the exact frequency ω_fit = (2/dt) arcsin(ω_true dt/2), so ω²_true =
    (4/dt²) sin²(ω_fit dt/2) (sinh² and a minus sign for growth)."""
    w2 = np.asarray(w2, float)
    dt = np.asarray(dt, float)
    s = np.sqrt(np.abs(w2)) * dt / 2
    return np.where(w2 >= 0, 4 / dt**2 * np.sin(s) ** 2, -4 / dt**2 * np.sinh(s) ** 2)


def to_dataset(rows, *, options):
    """Rows of :func:`run_case` → Dataset on ``case`` with differences and verdicts."""
    cols = {}
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    for k in keys:
        vals = [r.get(k) for r in rows]
        if k in _FLOAT_META:
            cols[k] = np.asarray([np.nan if v is None else v for v in vals], float)
        elif k in _STR_META or any(isinstance(v, str) for v in vals):
            cols[k] = np.asarray(["" if v is None else str(v) for v in vals], dtype=str)
        else:
            cols[k] = np.asarray(vals)
    ds = xr.Dataset({k: ("case", v) for k, v in cols.items()},
                    coords={"case": np.arange(len(rows))})
    meas = ds.omega2_measured
    ds["omega2_measured_dt0"] = ("case", _leapfrog_corrected(meas.values, ds.dt.values))
    scale = np.maximum(np.abs(meas), 1e-300)
    tol = np.maximum(REL_TOL * np.abs(meas), ABS_TOL)
    ran = ds.status == "ok"
    is_long = (ds.branch == "longitudinal") & ran
    for m in MODELS:
        d = ds[f"omega2_{m}"] - meas
        ds[f"abs_diff_{m}"] = d
        ds[f"rel_diff_{m}"] = d / scale
        ds[f"abs_diff_dt0_{m}"] = ds[f"omega2_{m}"] - ds.omega2_measured_dt0
        ds[f"applies_{m}"] = is_long if m in ONE_BRANCH else ran
        ds[f"match_{m}"] = (np.abs(d) <= tol) & ds[f"applies_{m}"]
    ds["tolerance"] = ("case", tol.values)
    ds["integrator_rel_error_estimate"] = ds.omega2_measured * ds.dt**2 / 12
    units = {"omega2": "(c0/dp)^2", "dt": "dp/c0", "duration": "dp/c0", "k": "1/dp",
             "kx": "1/dp", "ky": "1/dp", "wall_time": "s"}
    for v in ds.data_vars:
        for pre, u in units.items():
            if v == pre or v.startswith((pre + "_", "abs_diff")):
                ds[v].attrs["units"] = "(c0/dp)^2" if v.startswith("abs_diff") else u
    ds.omega2_measured.attrs["long_name"] = "omega^2 fitted to the mode amplitude (cos/cosh)"
    ds.omega2_measured_dt0.attrs["long_name"] = ("measured omega^2 with the leapfrog's exact "
                                                 "phase error (4/dt^2) sin^2(w dt/2) removed")
    ds.attrs.update({
        "title": "cross-check: dispersion models against the time-domain solver",
        "models": ",".join(MODELS), "rel_tol": REL_TOL, "abs_tol": ABS_TOL,
        "match_rule": "|omega2_model - omega2_measured| <= max(rel_tol |omega2_measured|, "
                      "abs_tol); paper/longitudinal apply to the longitudinal branch only",
        "local_R_in_solver": 1, "integrator": INTEGRATOR, "density": "summation",
        "units": "dp = rho0 = c0 = 1",
        "reference": "Monaghan 2000, J. Comput. Phys. 159, sec. 3; DESIGN.md",
        **{f"option_{k}": v for k, v in options.items()},
    })
    return ds


def check_scheduler(scheduler):
    if scheduler is None or scheduler in ("threads", "sync", "processes"):
        return
    if hasattr(scheduler, "submit"):                   # a distributed.Client
        return
    if not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"scheduler must be omitted, 'threads', 'sync', 'processes' or an "
                         f"address like tcp://host:port, got {scheduler!r}")


def compute(cases, *, steps_per_period=DEFAULTS["steps_per_period"],
            periods=DEFAULTS["periods"], t_cap=DEFAULTS["t_cap"],
            amplitude=DEFAULTS["amplitude"], scheduler="processes", progress=True):
    """Run every case as an independent dask task and gather the Dataset.

    Parameters
    ----------
    cases : list of dict
        From :func:`case_table`, :func:`quick_table`, :func:`dt_cases`,
        :func:`spot_cases`, :func:`unstable_cases` (concatenate as wanted).
    steps_per_period, periods, t_cap, amplitude
        Run options (see :func:`run_case`).
    scheduler : None, "threads", "sync", "processes", address or distributed.Client
        ``processes`` (default) uses every local core (the solver holds the GIL, so
        threads give no speed-up); an address runs on an existing dask.distributed
        cluster.  Results are identical either way.

    Returns
    -------
    xarray.Dataset
        On dim ``case``: the case parameters, ``omega2_measured`` (and ``_dt0``, the
        leapfrog phase error removed), ``omega2_<model>``, ``abs_diff_<model>``,
        ``rel_diff_<model>``, ``match_<model>``, ``dt``, ``duration``, …

    Examples
    --------
    >>> ds = compute(quick_table()[:1], scheduler="sync", progress=False)
    >>> bool(ds.match_full_local[0]), ds.sizes["case"]
    (True, 1)
    """
    _check_run_options(steps_per_period=steps_per_period, periods=periods, t_cap=t_cap,
                       amplitude=amplitude, delta=0.5)
    check_scheduler(scheduler)
    if len(cases) == 0:
        raise ValueError("cases is empty")
    for c in cases:
        missing = [k for k in _SCENE_KEYS + ("group",) if k not in c]
        if missing:
            raise ValueError(f"case {c!r} lacks {missing}")
        _check_names("kernel", c["kernel"], dispersion.KERNELS)
        _check_names("lattice", c["lattice"], ("chain", "square", "hexagonal", "cubic"))
        _check_names("branch", c["branch"], ("longitudinal", "transverse"))
        parse_mode(c["mode"], dispersion.get_lattice(c["lattice"]).dim)
    opts = {"steps_per_period": steps_per_period, "periods": periods, "t_cap": t_cap,
            "amplitude": amplitude}
    rows = compute_chunks(_job, [{"case": c, "opts": opts} for c in cases],
                          scheduler=scheduler, progress=progress)
    return to_dataset(rows, options=opts)


def _select(ds, mask):
    """Cases where ``mask`` holds (isel keeps the string dtypes that where() turns to object)."""
    return ds.isel(case=np.flatnonzero(np.asarray(mask)))


def dt_order(ds):
    """Order p of the leapfrog's error in ω² from the ``dt`` group, per series.

    Two estimates: the slope of log|ω²_measured − ω²_full_local| against log dt (uses the
    model), and a model-free one, log₂ of the ratio of successive differences of
    ω²_measured at halved dt.  Also the spread of the phase-corrected ω²_dt0.

    Returns a list of dicts (one per series).
    """
    sel = _select(ds, ds.group == "dt")
    out = []
    if sel.sizes.get("case", 0) == 0:
        return out
    for mode in np.unique(sel["mode"].values):
        s = _select(sel, sel["mode"] == mode).sortby("dt")
        dt = s.dt.values
        w = s.omega2_measured.values
        err = np.abs(w - s.omega2_full_local.values)
        slope = float(np.polyfit(np.log(dt), np.log(err), 1)[0])
        dif = np.abs(np.diff(w))
        free = np.log(dif[1:] / dif[:-1]) / np.log(dt[2:] / dt[1:-1]) if dif.size > 1 else []
        out.append({"mode": str(mode), "branch": str(s.branch.values[0]),
                    "omega2_full_local": float(s.omega2_full_local.values[0]),
                    "order_fit": slope, "order_model_free": [float(v) for v in free],
                    "rel_err": (err / np.abs(s.omega2_full_local.values)).tolist(),
                    "steps_per_period": s.steps_per_period.values.astype(int).tolist(),
                    "dt0_spread_rel": float(np.ptp(s.omega2_measured_dt0.values)
                                            / abs(s.omega2_full_local.values[0]))})
    return out


def summarise(ds):
    """Per-model error statistics, dt order, spot-check and unstable-branch verdicts.

    Returns a dict (also what :func:`main` prints and stores in attrs).
    """
    out = {"models": {}}
    tab_all = _select(ds, ds.group == "table")
    tab = _select(tab_all, tab_all.status == "ok")
    out["null_modes"] = [
        {k: (str(tab_all[k].values[i]) if tab_all[k].dtype.kind in "US" else
             float(tab_all[k].values[i]))
         for k in ("kernel", "lattice", "h_over_dp", "eps", "rho_ratio", "mode", "branch",
                   "omega2_planned")}
        for i in np.flatnonzero(tab_all.status.values != "ok")]
    if tab.sizes.get("case", 0):
        for m in MODELS:
            ap = tab[f"applies_{m}"].astype(bool).values
            rel = np.abs(tab[f"rel_diff_{m}"].values[ap])
            ab = np.abs(tab[f"abs_diff_{m}"].values[ap])
            big = np.abs(tab.omega2_measured.values[ap]) >= 0.01
            paper = ap & (tab.kernel.values == "cubic_spline") & np.isclose(
                tab.h_over_dp.values, 1.3) & np.isclose(tab.eps.values, 0.2) & np.isclose(
                tab.rho_ratio.values, 0.95) & (tab.lattice.values == "square")
            out["models"][m] = {
                "cases": int(ap.sum()), "match": int(tab[f"match_{m}"].values[ap].sum()),
                "max_rel": float(rel[big].max()) if big.any() else float("nan"),
                "median_rel": float(np.median(rel[big])) if big.any() else float("nan"),
                "max_abs_small": float(ab[~big].max()) if (~big).any() else float("nan"),
                "max_abs_dt0": float(np.abs(tab[f"abs_diff_dt0_{m}"].values[ap]).max()),
                "paper_point_max_rel": float(np.abs(tab[f"rel_diff_{m}"].values[paper]).max())
                if paper.any() else float("nan")}
        out["describes"] = [m for m, v in out["models"].items()
                            if v["match"] == v["cases"] and v["cases"] == tab.sizes["case"]]
    out["dt_order"] = dt_order(ds)
    spot = _select(ds, ds.group == "spot")
    out["spot"] = []
    for i in range(spot.sizes.get("case", 0)):
        s = spot.isel(case=i)
        grows = bool(s.omega2_measured < 0 and s.growth_factor > 1.5)
        steady = bool(s.omega2_measured > 0 and s.growth_factor < 1 + 1e-3)
        out["spot"].append({
            "kernel": str(s.kernel.values), "h_over_dp": float(s.h_over_dp),
            "side": str(s.side.values), "eps": float(s.eps),
            "eps_crit_map": float(s.eps_crit_map), "eps_crit_k": float(s.eps_crit_k),
            "k_star": float(s.k_star), "k": float(s.k), "cells": int(s.cells),
            "mode": str(s["mode"].values), "omega2_measured": float(s.omega2_measured),
            "omega2_full_local": float(s.omega2_full_local),
            "growth_factor": float(s.growth_factor), "duration": float(s.duration),
            "ok": grows if str(s.side.values) == "below" else steady})
    un = _select(ds, ds.group == "unstable")
    out["unstable"] = []
    for i in range(un.sizes.get("case", 0)):
        s = un.isel(case=i)
        g_meas = float(np.sqrt(max(-float(s.omega2_measured), 0.0)))
        g_pred = float(np.sqrt(max(-float(s.omega2_full_local), 0.0)))
        out["unstable"].append({"eps": float(s.eps), "mode": str(s["mode"].values),
                                "branch": str(s.branch.values), "growth_measured": g_meas,
                                "growth_full_local": g_pred,
                                "growth_map": float(s.growth_map),
                                "rel_err": abs(g_meas / g_pred - 1) if g_pred else np.inf})
    return out


def _print_summary(ds, summ, elapsed):
    tab = _select(ds, ds.group == "table")
    if summ["models"]:
        print(f"\n{tab.sizes['case']} table cases; match = |Δω²| <= max({REL_TOL:g}·|ω²|, "
              f"{ABS_TOL:g}); relative errors over |ω²| >= 0.01")
        rows = [[m, f"{v['match']}/{v['cases']}", v["median_rel"], v["max_rel"],
                 v["max_abs_small"], v["max_abs_dt0"], v["paper_point_max_rel"]]
                for m, v in summ["models"].items()]
        print_table(rows, ["model", "match", "median rel", "max rel", "max abs |w2|<.01",
                           "max abs dt0", "paper pt rel"])
        print("model(s) matching every case:", ", ".join(summ["describes"]) or "none")
        for z in summ["null_modes"]:
            print(f"not run (null mode, |ω²| = {abs(z['omega2_planned']):.1e} <= "
                  f"{lattice_mode.NULL_OMEGA2_REL:g} x the lattice's largest): {z}")
        # a short per-case table: the paper's point on the square lattice
        sel = _select(tab, (tab.kernel == "cubic_spline") & (tab.lattice == "square")
                      & (tab.h_over_dp == 1.3) & (tab.eps == 0.2) & (tab.rho_ratio == 0.95))
        if sel.sizes.get("case", 0):
            print("\npaper's point (cubic spline, square, h/dp=1.3, n=4, eps=0.2, rho=0.95):")
            rows = [[str(sel["mode"].values[i]), str(sel.branch.values[i]), sel.k.values[i],
                     sel.omega2_measured.values[i]]
                    + [sel[f"omega2_{m}"].values[i] for m in MODELS]
                    for i in range(sel.sizes["case"])]
            print_table(rows, ["mode", "branch", "k", "measured"] + list(MODELS))
    for d in summ["dt_order"]:
        print(f"\ndt order ({d['branch']} mode {d['mode']}, ω² = {d['omega2_full_local']:.4g}):"
              f" fit {d['order_fit']:.3f}, model-free {np.round(d['order_model_free'], 3)}; "
              f"rel err {np.array2string(np.asarray(d['rel_err']), precision=2)} at "
              f"{d['steps_per_period']} steps/period; phase-corrected spread "
              f"{d['dt0_spread_rel']:.1e}")
    if summ["spot"]:
        print("\ncritical-eps spot checks (full model, R local, longitudinal branch, n=4, "
              "rho=0.95):")
        rows = [[s["kernel"], s["h_over_dp"], s["eps_crit_map"], s["k_star"], s["mode"],
                 s["cells"], s["k"], s["eps_crit_k"], s["side"], s["eps"],
                 s["omega2_measured"], s["growth_factor"], "ok" if s["ok"] else "FAIL"]
                for s in summ["spot"]]
        print_table(rows, ["kernel", "h", "eps_c map", "k*", "mode", "cells", "k", "eps_c(k)",
                           "side", "eps", "w2 meas", "max|a|/a0", ""])
    if summ["unstable"]:
        print("\nbranch with eps_c = inf (transverse, tension): growth rates")
        rows = [[u["eps"], u["mode"], u["branch"], u["growth_measured"],
                 u["growth_full_local"], u["growth_map"], u["rel_err"]]
                for u in summ["unstable"]]
        print_table(rows, ["eps", "mode", "branch", "measured", "full_local", "map", "rel err"])
    if "run_capped" in ds and int(ds.run_capped.sum()):
        print(f"\n{int(ds.run_capped.sum())} runs shortened by the scene to 12 e-foldings of "
              f"the box's fastest-growing mode (variable run_capped)")
    print(f"\n{ds.sizes['case']} runs in {elapsed:.1f} s wall "
          f"({float(ds.wall_time.sum()):.1f} s of solver time)")


def _attrs_from_summary(summ):
    a = {}
    for m, v in summ.get("models", {}).items():
        for k, x in v.items():
            a[f"summary_{m}_{k}"] = x
    a["summary_describes"] = ",".join(summ.get("describes", []))
    for d in summ["dt_order"]:
        a[f"summary_dt_order_{d['branch']}"] = d["order_fit"]
    a["summary_spot_ok"] = int(all(s["ok"] for s in summ["spot"])) if summ["spot"] else -1
    return a


def _parser():
    p = argparse.ArgumentParser(
        prog="python -m studies.cross_check",
        description="Measure omega^2 of lattice eigenmodes on the time-domain solver and "
                    "compare every dispersion model (default ~2 min on 2 cores).")
    add_common_args(p, name="cross_check")
    p.add_argument("--table", choices=TABLES, default="default",
                   help="default: designed subset; full: the whole product; quick: 8 cases")
    p.add_argument("--full", action="store_true", help="same as --table full")
    p.add_argument("--groups", default=",".join(GROUPS),
                   help=f"comma-separated subset of {','.join(GROUPS)} (default all)")
    p.add_argument("--steps-per-period", type=int, default=DEFAULTS["steps_per_period"])
    p.add_argument("--periods", type=float, default=DEFAULTS["periods"])
    p.add_argument("--t-cap", type=float, default=DEFAULTS["t_cap"])
    p.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"],
                   help="seeded mode amplitude in dp (default 1e-5)")
    p.add_argument("--delta", type=float, default=DEFAULTS["delta"],
                   help="spot checks at eps_c (1 -/+ delta)")
    p.add_argument("--max-cases", type=int, default=None,
                   help="run only the first N cases (smoke tests)")
    p.add_argument("--no-figure", action="store_true")
    return p


def main(argv=None):
    """Command line: run, save ``cross_check.nc`` (+ figure), print the tables."""
    args = _parser().parse_args(argv)
    groups = tuple(g for g in args.groups.split(",") if g)
    _check_names("group", groups, GROUPS)
    _check_run_options(steps_per_period=args.steps_per_period, periods=args.periods,
                       t_cap=args.t_cap, amplitude=args.amplitude, delta=args.delta)
    check_scheduler(args.scheduler)
    if args.max_cases is not None:
        _check_int("--max-cases", args.max_cases, 1)
    out = output_dir(args.out)
    table = "full" if args.full else args.table
    t0 = time.perf_counter()
    cases = []
    if "table" in groups:
        cases += quick_table() if table == "quick" else case_table(full=table == "full")
    if "dt" in groups:
        cases += dt_cases()
    if "spot" in groups:
        cases += spot_cases(delta=args.delta)
    if "unstable" in groups:
        cases += unstable_cases()
    if args.max_cases is not None:
        cases = cases[:_check_int("--max-cases", args.max_cases, 1)]
    print(f"{len(cases)} runs ({', '.join(groups)}; table {table})", file=sys.stderr)
    ds = compute(cases, steps_per_period=args.steps_per_period, periods=args.periods,
                 t_cap=args.t_cap, amplitude=args.amplitude,
                 scheduler=args.scheduler or "processes",
                 progress=not args.quiet)
    elapsed = time.perf_counter() - t0
    ds.attrs.update({"table": table, "groups": ",".join(groups), "elapsed_s": elapsed,
                     "scheduler": str(args.scheduler or "processes"),
                     "command": "python -m studies.cross_check " + " ".join(
                         sys.argv[1:] if argv is None else argv)})
    path = atomic_to_netcdf(ds, out / "cross_check.nc")     # saved before any summary
    summ = summarise(ds)
    ds.attrs.update(_attrs_from_summary(summ))
    path = atomic_to_netcdf(ds, out / "cross_check.nc")
    if not args.no_figure:
        from figures.cross_check import parity_plot
        parity_plot(path, out / "cross_check.png")
    _print_summary(ds, summ, elapsed)
    print(f"wrote {path}")
    return ds


if __name__ == "__main__":
    main()
