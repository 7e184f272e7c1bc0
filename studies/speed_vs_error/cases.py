"""What the work–precision study runs: the jobs of each problem and their input checks.

Four problems, each a series of independent jobs (one solver run or one critical-ε map):

``expansion_dt``
    The 1D expansion (:mod:`simulate.scenes.expansion_1d`) at h/Δp = 2, where the
    cubic-spline lattice sums are exact and the error of the central density at t = 2 is
    the time discretisation alone; dt halved, every integrator.
``expansion_dp``
    The same at fixed h = 0.15 (the scene's default h = 1.5 × 0.1) with Δp → 0
    (h/Δp = 1.5, 2.5, 3.5, 4.5: half-integer, because at integer ratios the spatial error
    vanishes), t = 1, dt small enough that the spatial error dominates.
``lattice``
    One eigenmode of the square lattice (:mod:`simulate.scenes.lattice_mode`, the paper's
    point h/Δp = 1.3, ε = 0.2, ρ̄ = 0.95, k = π/2 along x): measured ω² against the
    engine's (:func:`dispersion.omega2`, full model, R local) over steps per period and
    every integrator.  The engine is exact for the discrete lattice at every Δp, so this
    problem has no Δp axis.
``dispersion``
    The whole-zone critical-ε map (:func:`dispersion.critical_eps`, longitudinal branch)
    over its resolution settings (``k_points`` × ``refine_iters``) against a converged
    reference map.
"""
from __future__ import annotations

import itertools

import numpy as np

__all__ = ["DEFAULTS", "INTEGRATORS", "PROBLEMS", "QUICK", "check_options", "jobs", "settings"]

INTEGRATORS = ("leapfrog", "leapfrog1", "midpoint")
PROBLEMS = ("expansion_dt", "expansion_dp", "lattice", "dispersion")

#: Settings of the default run (≈ 2 min on one free core).
DEFAULTS = {
    # expansion, time error: dp = 0.075, h/dp = 2, L = 5 (133 particles), t = 2
    "exp_dt": (0.04, 0.02, 0.01, 0.005),
    "exp_dt_setup": dict(dp=0.075, h_over_dp=2.0, half_length=5.0, t_end=2.0),
    # expansion, space error: h = 0.15 fixed, L = 3, t = 1, dt = 0.005
    "exp_ratios": (1.5, 2.5, 3.5, 4.5),
    "exp_dp_setup": dict(h=0.15, half_length=3.0, t_end=1.0, dt=0.005),
    "exp_window": 1.0,            # error over particles with |x0| < window (dt series)
    "exp_dp_window": 0.5,         # (dp series)
    # lattice mode
    "lat_steps": (16, 25, 50, 100, 200),
    "lat_setup": dict(lattice="square", kernel="cubic_spline", h_over_dp=1.3, eps=0.2,
                      rho_ratio=0.95, cells=8, mode="2,0", branch="longitudinal",
                      periods=2.0),
    # critical-eps map: 3 kernels x 4 h/dp on the square lattice
    "disp_k_points": (4, 8, 16, 32, 64),
    "disp_refine": (0, 5, 10, 20),
    "disp_ref": dict(k_points=256, refine_iters=40),
    "disp_setup": dict(kernel=("cubic_spline", "quintic", "wendland_c2"), lattice="square",
                       h_over_dp=(1.0, 1.3, 1.6, 2.0), n=4.0, rho_ratio=0.95),
    "integrators": INTEGRATORS,
    "repeat": 1,
}

#: ``--quick``: three resolutions of each series (the fewest an order is fitted from).
QUICK = {"exp_dt": (0.04, 0.02, 0.01), "exp_ratios": (1.5, 2.5, 3.5),
         "lat_steps": (25, 50, 100), "disp_k_points": (4, 8, 16), "disp_refine": (0, 10),
         "disp_ref": dict(k_points=64, refine_iters=30)}

#: The solver scenes' and the engine's own defaults, marked in the figures.
SCENE_DEFAULTS = {"expansion": dict(dp=0.1, h_over_dp=1.5, cfl=0.2, integrator="leapfrog"),
                  "lattice": dict(steps_per_period=200, integrator="leapfrog"),
                  "dispersion": dict(k_points=64, refine_iters=20)}


def check_options(*, problems, integrators, repeat):
    """ValueError naming the bad value (before any work).

    Examples
    --------
    >>> check_options(problems=("lattice",), integrators=("leapfrog",), repeat=1)
    >>> check_options(problems=("lattice",), integrators=("euler",), repeat=1)
    Traceback (most recent call last):
    ...
    ValueError: unknown integrator 'euler'; choose from leapfrog, leapfrog1, midpoint
    """
    for name, values, valid in (("problem", problems, PROBLEMS),
                                ("integrator", integrators, INTEGRATORS)):
        if not values:
            raise ValueError(f"no {name} given; choose from {', '.join(valid)}")
        for v in values:
            if v not in valid:
                raise ValueError(f"unknown {name} {v!r}; choose from {', '.join(valid)}")
    if isinstance(repeat, bool) or not isinstance(repeat, (int, np.integer)) or repeat < 1:
        raise ValueError(f"--repeat must be a positive integer, got {repeat!r}")


def settings(*, quick=False, **overrides):
    """The study's settings: :data:`DEFAULTS`, with :data:`QUICK` if ``quick``, then the
    non-None ``overrides`` (names of :data:`DEFAULTS`; dicts are updated, not replaced).

    Examples
    --------
    >>> settings(quick=True, exp_dt=(0.1, 0.05, 0.025))["exp_dt"]
    (0.1, 0.05, 0.025)
    """
    c = {**DEFAULTS, **(QUICK if quick else {})}
    for k, v in overrides.items():
        if k not in DEFAULTS:
            raise ValueError(f"unknown setting {k!r}; known: {', '.join(DEFAULTS)}")
        if v is None:
            continue
        c[k] = {**c[k], **v} if isinstance(c[k], dict) else v
    return c


def jobs(problems=PROBLEMS, integrators=INTEGRATORS, *, quick=False, **overrides):
    """Every job of the study (dicts of keyword arguments of :func:`run.run_job`).

    Each solver series also gets one run at the scene's default settings (``default=1``);
    the dispersion series gets its reference map (``reference=1``).

    Examples
    --------
    >>> js = jobs(("expansion_dt",), ("leapfrog",), quick=True)
    >>> [j["dt"] for j in js]
    [0.04, 0.02, 0.01, None]
    """
    c = settings(quick=quick, **overrides)
    out = []
    if "expansion_dt" in problems:
        for integ, dt in itertools.product(integrators, c["exp_dt"]):
            out.append({"problem": "expansion_dt", "integrator": integ, "dt": dt,
                        **c["exp_dt_setup"], "window": c["exp_window"]})
        # the scene's default resolution and step (CFL), at the same t: total error
        d = SCENE_DEFAULTS["expansion"]
        out.append({"problem": "expansion_dt", "integrator": d["integrator"], "dt": None,
                    "dp": d["dp"], "h_over_dp": d["h_over_dp"], "cfl": d["cfl"],
                    "half_length": c["exp_dt_setup"]["half_length"],
                    "t_end": c["exp_dt_setup"]["t_end"], "window": c["exp_window"],
                    "default": 1})
    if "expansion_dp" in problems:
        s = c["exp_dp_setup"]
        for r in c["exp_ratios"]:
            out.append({"problem": "expansion_dp", "integrator": "leapfrog", "dt": s["dt"],
                        "dp": s["h"] / r, "h_over_dp": float(r),
                        "half_length": s["half_length"], "t_end": s["t_end"],
                        "window": c["exp_dp_window"]})
        d = SCENE_DEFAULTS["expansion"]
        out.append({"problem": "expansion_dp", "integrator": d["integrator"], "dt": None,
                    "dp": d["dp"], "h_over_dp": d["h_over_dp"], "cfl": d["cfl"],
                    "half_length": s["half_length"], "t_end": s["t_end"],
                    "window": c["exp_dp_window"], "default": 1})
    if "lattice" in problems:
        d = SCENE_DEFAULTS["lattice"]
        for integ, st in itertools.product(integrators, c["lat_steps"]):
            out.append({"problem": "lattice", "integrator": integ, "steps_per_period": st,
                        **c["lat_setup"],
                        "default": int(st == d["steps_per_period"]
                                       and integ == d["integrator"])})
    if "dispersion" in problems:
        d = SCENE_DEFAULTS["dispersion"]
        out.append({"problem": "dispersion", **c["disp_ref"], **c["disp_setup"],
                    "reference": 1})
        for kp, ri in itertools.product(c["disp_k_points"], c["disp_refine"]):
            out.append({"problem": "dispersion", "k_points": kp, "refine_iters": ri,
                        **c["disp_setup"],
                        "default": int(kp == d["k_points"] and ri == d["refine_iters"])})
    return out
