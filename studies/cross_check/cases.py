"""The cases of the cross-check: what to run (dicts of ``lattice_mode`` scene parameters).

Four groups (see :mod:`studies.cross_check`): the ``table`` (:func:`case_table`,
:func:`quick_table`), the leapfrog's ``dt`` order (:func:`dt_cases`), critical-ε ``spot``
checks (:func:`spot_cases`) and the never-stable branch (:func:`unstable_cases`).  A case
is a dict with the scene keys of :data:`SCENE_KEYS`, its ``group`` and ``mode_label``, and
the group's own metadata (:data:`CASE_META`).
"""
from __future__ import annotations

import itertools
import math
from numbers import Integral, Real

import numpy as np

import dispersion
from dispersion.api import MODELS as _ENGINE_MODELS
from simulate.mode_analysis import eps_crit_at, nearest_commensurate, propagation_angle
from simulate.scenes import lattice_mode

__all__ = ["ABS_TOL", "CASE_FIELDS", "CASE_META", "DEFAULTS", "FLUID_GROUPS", "GROUPS", "HMODE_DEFAULTS",
           "HMODE_POINTS", "HMODE_VARIANTS", "INTEGRATOR", "LATTICES", "PREDICTIONS",
           "ONE_BRANCH", "REL_TOL", "SCENE_KEYS", "SPOT_POINTS", "TABLE_KERNELS", "TABLES", "box_cells",
           "case_table", "dt_cases", "hmode_cases", "quick_table", "spot_cases", "table_modes",
           "unstable_cases"]

#: The predictions compared (attrs ``omega2_<model>`` of the lattice_mode scene): the
#: engine's models (:data:`dispersion.api.MODELS`), the full one with R frozen and local.
PREDICTIONS = tuple(m for m in _ENGINE_MODELS if m != "full") + ("full_frozen", "full_local")
#: The integrator whose error the ``dt`` group measures (appendix A4–A8), pinned.
INTEGRATOR = "leapfrog"
#: One-branch models describe only the longitudinal branch.
ONE_BRANCH = ("paper", "longitudinal")
#: The kernels of the default table (any of :data:`dispersion.KERNELS` may be given).
TABLE_KERNELS = ("cubic_spline", "quintic", "wendland_c2")
#: The lattices the lattice-mode runs of this study tabulate (the scene's 1D and 2D ones).
LATTICES = ("chain", "square", "hexagonal")
#: The fluid groups (the ``lattice_mode`` scene, one Dataset ``cross_check.nc``).
FLUID_GROUPS = ("table", "dt", "spot", "unstable", "hmode")
#: Every group: the fluid ones and ``elastic`` (the ``elastic_lattice_mode`` scene, its own
#: Dataset ``elastic_cross_check.nc``: :mod:`studies.cross_check.elastic`).
GROUPS = FLUID_GROUPS + ("elastic",)
TABLES = ("default", "full", "quick")
#: Relative tolerance of "the model matches the measurement".
REL_TOL = 0.01
#: Absolute tolerance in (c₀/Δp)² where |ω²| is near 0 (1 % of |ω²| = 0.01).
ABS_TOL = 1e-4

DEFAULTS = {
    "kernels": TABLE_KERNELS,            # kernels of the table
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

#: The keys of a case that are ``lattice_mode`` scene parameters.
SCENE_KEYS = ("kernel", "lattice", "h_over_dp", "n", "eps", "rho_ratio", "cells", "mode",
              "branch")
#: The h-mode keys of a case (scene parameters) and their value where a case omits them:
#: every group but ``hmode`` runs h fixed with summation density.
HMODE_DEFAULTS = {"h_mode": "fixed", "density": "summation", "dp_follows_h": 1}
#: Optional per-group metadata of a case and its type (a missing value is NaN or "").
CASE_META = {"eps_crit_map": float, "eps_crit_k": float, "k_star": float, "delta": float,
             "growth_map": float, "side": str}

#: (units, long_name) of every case key (text keys have no units).
CASE_FIELDS = {
    "group": (None, "group of the case: table, dt, spot or unstable"),
    "kernel": (None, "kernel"), "lattice": (None, "lattice"),
    "h_over_dp": ("1", "smoothing length / particle spacing h/dp"),
    "n": ("1", "artificial-pressure exponent n (2.4)"),
    "eps": ("1", "artificial-pressure coefficient epsilon (2.8)"),
    "rho_ratio": ("1", "lattice density rho_bar/rho0"),
    "cells": ("1", "particles per side of the periodic box"),
    "mode": (None, "mode indices i,j: k = 2 pi (i/Lx, j/Ly)"),
    "mode_label": (None, "where the mode lies in the zone"),
    "branch": (None, "polarisation seeded: longitudinal or transverse"),
    "eps_crit_map": ("1", "critical eps of the map point (dispersion.critical_eps)"),
    "eps_crit_k": ("1", "critical eps at the commensurate k run"),
    "k_star": ("1/dp", "critical wavenumber |k*| of the map"),
    "delta": ("1", "spot checks run at eps_crit_k (1 -/+ delta)"),
    "growth_map": ("c0/dp", "growth rate the map predicts"),
    "side": (None, "spot check below or above eps_crit_k"),
    "h_mode": (None, "smoothing length: fixed, variable (h_a = eta (m/rho_a)^(1/d)) or grad_h"),
    "density": (None, "density: summation or continuity (3.2)"),
    "dp_follows_h": ("1", "1 where dp of f = W/W(dp) follows h, 0 where it is the lattice "
                     "spacing"),
}

_PAPER = DEFAULTS["paper_point"]


# --------------------------------------------------------------------------------------
# input checks (shared with run and the command line)
# --------------------------------------------------------------------------------------
def check_names(name, values, valid):
    """``values`` (a name or several) as a tuple, each one of ``valid``; ValueError naming
    the first that is not."""
    vals = (values,) if isinstance(values, str) else tuple(values)
    if not vals:
        raise ValueError(f"{name} is empty")
    for v in vals:
        if v not in valid:
            raise ValueError(f"unknown {name} {v!r}; choose from {list(valid)}")
    return vals


def check_floats(name, values, *, low, strict):
    """``values`` as a tuple of finite floats > ``low`` (``strict``) or >= ``low``."""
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


def check_int(name, v, low):
    """``v`` as an int >= ``low`` (a bool is not an integer)."""
    if isinstance(v, bool) or not isinstance(v, Integral) or v < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
    return int(v)


def check_run_options(*, steps_per_period, periods, t_cap, amplitude, delta):
    """The run options of :func:`studies.cross_check.run_case` and ``delta``."""
    check_int("steps_per_period", steps_per_period, 8)
    check_floats("periods", periods, low=0.0, strict=True)
    check_floats("t_cap", t_cap, low=0.0, strict=True)
    check_floats("amplitude", amplitude, low=0.0, strict=True)
    (d,) = check_floats("delta", delta, low=0.0, strict=True)
    if d >= 1:
        raise ValueError(f"delta must be in (0, 1), got {delta!r}")
    if not amplitude < 1e-2:
        raise ValueError(f"amplitude must be < 1e-2 dp (linear regime), got {amplitude!r}")


# --------------------------------------------------------------------------------------
# the case table
# --------------------------------------------------------------------------------------
def box_cells(kernel, lattice, h_over_dp):
    """The study's box (particles per side) for a kernel, lattice and h/Δp.

    The scene's smallest box (:func:`simulate.scenes.lattice_mode.min_cells`, twice the
    neighbour-search radius with the Verlet skin), made even and at least 8 in 2D so
    that several commensurate k lie between the longest wave and the zone edge; the
    chain is always ``DEFAULTS["chain_cells"]`` long (cheap, so long wavelengths reach
    far).

    Examples
    --------
    >>> box_cells("cubic_spline", "square", 1.3), box_cells("quintic", "hexagonal", 1.5)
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
    cells = box_cells(kernel, lattice, h)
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
    kernels = check_names("kernel", kernels, tuple(dispersion.KERNELS))
    lattices = check_names("lattice", lattices, LATTICES)
    hs = check_floats("h_over_dp", h_over_dp, low=0.0, strict=True)
    es = check_floats("eps", eps, low=0.0, strict=False)
    rs = check_floats("rho_ratio", rho_ratio, low=0.0, strict=True)
    (n,) = check_floats("n", n, low=0.0, strict=False)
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
    steps = tuple(check_int("dt steps", s, 8) for s in steps)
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
# the h modes
# --------------------------------------------------------------------------------------
#: The h-mode variants of the ``hmode`` group: (h_mode, density, dp_follows_h).
HMODE_VARIANTS = (("variable", "continuity", 1), ("variable", "summation", 1),
                  ("variable", "continuity", 0), ("grad_h", "summation", 1),
                  ("grad_h", "summation", 0))
#: Lattice points of the ``hmode`` group: (lattice, h/Δp, ε, ρ̄/ρ₀), cubic spline, n = 4;
#: the chain under tension is where variable h destabilises (docs/variable_h.md).
HMODE_POINTS = (("chain", 1.5, 0.2, 0.8), ("square", 1.3, 0.2, 0.95),
                ("hexagonal", 1.3, 0.2, 0.9))


def hmode_cases(*, quick=False, points=HMODE_POINTS, variants=HMODE_VARIANTS, n=4.0):
    """The ``hmode`` group: every h-mode variant (:data:`HMODE_VARIANTS`) on the chain,
    square and hexagonal lattices (:data:`HMODE_POINTS`), the reduced modes of
    :func:`table_modes` and both branches in 2D; ``quick``: six cases, each variant at
    least once and each lattice twice (growing and oscillating modes).

    Examples
    --------
    >>> len(hmode_cases()), len(hmode_cases(quick=True))
    (60, 6)
    >>> sorted({(c["h_mode"], c["density"]) for c in hmode_cases(quick=True)})
    [('grad_h', 'summation'), ('variable', 'continuity'), ('variable', 'summation')]
    """
    if quick:
        pts = {p[0]: p for p in points}
        pick = (("chain", "4", "longitudinal", variants[0]),
                ("chain", "8", "longitudinal", variants[3]),
                ("square", "4,0", "longitudinal", variants[1]),
                ("square", "4,0", "transverse", variants[4]),
                ("hexagonal", "4,0", "longitudinal", variants[3]),
                ("hexagonal", "0,4", "longitudinal", variants[2]))
        out = []
        for lat, mode, branch, (hm, dens, fol) in pick:
            _, h, e, r = pts[lat]
            cells = 16 if lat == "chain" else box_cells("cubic_spline", lat, h)
            out.append({"group": "hmode", "kernel": "cubic_spline", "lattice": lat,
                        "h_over_dp": float(h), "n": float(n), "eps": float(e),
                        "rho_ratio": float(r), "cells": cells, "mode": mode,
                        "mode_label": "quick", "branch": branch, "h_mode": hm,
                        "density": dens, "dp_follows_h": int(fol)})
        return out
    out = []
    for (lat, h, e, r), (hm, dens, fol) in itertools.product(points, variants):
        for c in _cases_for("cubic_spline", lat, h, e, r, n, reduced=True, group="hmode"):
            out.append({**c, "h_mode": hm, "density": dens, "dp_follows_h": int(fol)})
    return out


# --------------------------------------------------------------------------------------
# spot checks and the never-stable branch
# --------------------------------------------------------------------------------------
#: Map points of the spot checks: (kernel, lattice, h/Δp), n = 4, ρ̄ = 0.95.
SPOT_POINTS = (("cubic_spline", "square", 1.3), ("cubic_spline", "square", 1.5),
               ("wendland_c2", "square", 1.3), ("quintic", "square", 1.3))


def spot_cases(points=SPOT_POINTS, *, n=4.0, rho_ratio=0.95, delta=DEFAULTS["delta"]):
    """The ``spot`` group: for each map point the longitudinal branch's ε_c and k* from
    :func:`dispersion.critical_eps` (full, R local); the box and mode whose commensurate
    k is nearest k* (:func:`simulate.mode_analysis.nearest_commensurate`); ε_c
    re-evaluated exactly there (:func:`simulate.mode_analysis.eps_crit_at`); runs at
    ε_c(1 − δ), ε_c(1 + δ).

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
                                               cells_min=box_cells(kernel, lattice, h),
                                               cells_max=DEFAULTS["max_cells"])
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
    cmin = box_cells(kernel, lattice, h_over_dp)
    dim = dispersion.get_lattice(lattice).dim
    mass = dispersion.summation_mass(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp,
                                     rho_ratio=rho_ratio)
    for e in eps_values:
        ds = dispersion.critical_eps(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                                     rho_ratio=rho_ratio, model="full", local_R=True, eps=e)
        inf = np.flatnonzero(~np.isfinite(ds.eps_crit_branch.values))
        if inf.size == 0:
            continue
        b = int(inf[0])
        kv = np.asarray(ds.kvec_unstable_branch.values[b])[:dim]
        cells, mode, kc = nearest_commensurate(kv, lattice, cells_min=cmin,
                                               cells_max=DEFAULTS["max_cells"])
        # which polarisation: the map's branch b at k — longitudinal if its |X·k̂| > 0.5
        md = dispersion.modes(float(np.linalg.norm(kc)), kernel=kernel, lattice=lattice,
                              h_over_dp=h_over_dp, n=n, eps=e, rho_ratio=rho_ratio,
                              direction=propagation_angle(kc), local_R=True,
                              mass=mass)
        pol = np.real(np.asarray(md.polarisation.values)).reshape(dim, dim)
        lf = abs(float(pol[b] @ (kc / np.linalg.norm(kc))))     # same branch order as the map
        out.append({"group": "unstable", "kernel": kernel, "lattice": lattice,
                    "h_over_dp": float(h_over_dp), "n": float(n), "eps": float(e),
                    "rho_ratio": float(rho_ratio), "cells": cells, "mode": mode,
                    "mode_label": "most unstable", "branch":
                    "longitudinal" if lf > 0.5 else "transverse",
                    "growth_map": float(ds.growth_max_branch.values[b])})
    return out
