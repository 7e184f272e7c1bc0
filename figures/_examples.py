"""Small Datasets in the layout the studies save, for the figures' doctests.

``figures`` never imports ``studies`` or ``simulate`` (it only reads saved data), so its
examples draw these synthetic stand-ins; ``tests/test_studies_smoke.py`` checks that every
variable, dim and attribute a stand-in has is also in the real study's output.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

__all__ = ["cross_check_example", "elastic_cross_check_example", "dispersion_example", "rings_example",
           "limits_example", "optimal_n_example"]


def cross_check_example() -> xr.Dataset:
    """Four cases of ``cross_check.nc``: two table cases and a two-step ``dt`` series."""
    meas = np.array([0.398, -0.0221, 0.3975, 0.3979])
    models = ("paper", "longitudinal", "full_frozen", "full_local")
    pred = {"paper": [0.441, np.nan, 0.441, 0.441], "longitudinal": [0.452, np.nan, 0.452, 0.452],
            "full_frozen": [0.452, -0.0221, 0.452, 0.452],
            "full_local": [0.39803, -0.0221, 0.39803, 0.39803]}
    applies = {"paper": [1, 0, 1, 1], "longitudinal": [1, 0, 1, 1], "full_frozen": [1, 1, 1, 1],
               "full_local": [1, 1, 1, 1]}
    data = {"group": ("case", np.array(["table", "table", "dt", "dt"])),
            "mode": ("case", np.array(["2,0", "4,0", "2,0", "2,0"])),
            "branch": ("case", np.array(["longitudinal", "transverse", "longitudinal",
                                         "longitudinal"])),
            "omega2_measured": ("case", meas, {"units": "(c0/dp)^2"}),
            "omega2_measured_dt0": ("case", meas + [0.0, 0.0, 5e-4, 1e-4], {"units": "(c0/dp)^2"}),
            "dt": ("case", np.array([0.1, 0.2, 0.2, 0.1]), {"units": "dp/c0"})}
    for m in models:
        p = np.asarray(pred[m], float)
        data[f"omega2_{m}"] = ("case", p, {"units": "(c0/dp)^2"})
        data[f"abs_diff_{m}"] = ("case", p - meas, {"units": "(c0/dp)^2"})
        data[f"applies_{m}"] = ("case", np.asarray(applies[m], np.int8))
    return xr.Dataset(data, coords={"case": np.arange(4)},
                      attrs={"models": ",".join(models), "rel_tol": 0.01, "abs_tol": 1e-4})


def elastic_cross_check_example() -> xr.Dataset:
    """Three cases of ``elastic_cross_check.nc`` (the elastic group of the cross-check)."""
    pred = np.array([0.33, 0.061, -0.008])
    meas = pred * np.array([1.0002, 0.9995, 1.001])
    data = {"status": ("case", np.array(["ok", "ok", "ok"])),
            "lattice": ("case", np.array(["square", "hexagonal", "square"])),
            "stress_rule": ("case", np.array(["component", "principal", "component"])),
            "local_R": ("case", np.array([1.0, 0.0, 1.0])),
            "omega2_predicted": ("case", pred), "omega2_measured": ("case", meas),
            "rel_err": ("case", (pred - meas) / np.abs(meas)),
            "rel_err_other_trace": ("case", np.array([0.07, 0.002, 0.0])),
            "rel_err_other_rule": ("case", np.array([0.0, 0.03, -0.2]))}
    return xr.Dataset(data, coords={"case": np.arange(3)}, attrs={"rel_tol": 0.01})


def dispersion_example(number=3, nk=6) -> xr.Dataset:
    """One ``figN.nc`` of ``studies.dispersion_figures``: three cases of a toy relation
    ω² = c_s² (2 − 2 cos k)(1 − a k²), unstable where a > 0 makes it negative."""
    varied, values = {1: ("rho_ratio", [1.05]), 4: ("eps", [0.1, 0.125, 0.15]),
                      5: ("direction", list(np.radians([0.0, 30.0, 45.0]))),
                      6: ("h_over_dp", [1.0, 1.25, 1.5])}.get(number, ("rho_ratio",
                                                                       [0.95, 1.0, 1.05]))
    k = np.linspace(np.pi / nk, np.pi, nk)
    cs = np.linspace(0.86, 0.95, len(values))[:, None]
    a = np.linspace(0.12, 0.0, len(values))[:, None]
    paper = cs**2 * (2 - 2 * np.cos(k)) * (1 - a * k**2)
    full = np.stack([0.5 * paper, paper], axis=-1)
    return xr.Dataset(
        {"omega2_paper": (("case", "k"), paper, {"units": "(c0/dp)^2"}),
         "omega2_full_real": (("case", "k", "branch"), full, {"units": "(c0/dp)^2"}),
         "omega2_full_imag": (("case", "k", "branch"), 0 * full, {"units": "(c0/dp)^2"}),
         "c_s": (("case",), cs[:, 0], {"units": "c0"}),
         "unstable_paper": (("case", "k"), (paper < 0).astype(np.int8)),
         "unstable_full": (("case", "k", "branch"), (full < 0).astype(np.int8))},
        coords={"case": np.asarray(values, float), "k": k, "branch": [0, 1]},
        attrs={"figure": number, "varied": varied, "caption": "toy example"})


def limits_example() -> xr.Dataset:
    """``limits.nc`` of ``studies.limits`` on a 3 × 2 (h/Δp, n) grid (toy values)."""
    h, n = np.array([1.0, 1.3, 1.6]), np.array([2.0, 4.0])
    dims = ("h_over_dp", "n")
    one = np.ones((h.size, n.size))
    eps2, eps1 = 0.2194 * one, 2 / (3 * n + 2) * one
    data = {"eps_short_formula": eps2, "eps_short_lattice": eps2 * (1.6 - h)[:, None] / 0.6,
            "eps_1d_formula": eps1, "eps_1d_lattice": eps1 * (1.6 - h)[:, None] / 0.6,
            "error_short_omega2": (h - 1.0)[:, None] * one,
            "rel_error_long_ap": -0.3 * (h - 1.0)[:, None] * one}
    return xr.Dataset({k: (dims, v) for k, v in data.items()}, coords={"h_over_dp": h, "n": n},
                      attrs={"param_rho_ratio": 0.95, "param_eps": 0.2})


def optimal_n_example() -> xr.Dataset:
    """``optimal_n.nc`` of ``studies.optimal_n``: one kernel, two h/Δp, n = 1 … 4."""
    h, n = np.array([1.0, 1.3]), np.arange(1.0, 5.0)
    cost = 0.01 * (1 + 1 / n**3)[None, None, :] * np.ones((1, 2, 1))
    G = np.exp(n[None, :] / h[:, None] ** 2) / ((1 + 3 * n[None, :]) * (n[None, :] + 1) ** 2)
    near = (cost <= 1.01 * cost.min(-1, keepdims=True)).astype(np.int8)
    kh = ("kernel", "h_over_dp")
    return xr.Dataset({"cs2_error_ap_at_crit": (kh + ("n",), cost), "G": (("h_over_dp", "n"), G),
                       "within_band": (kh + ("n",), near),
                       "best_n": (kh, [[3.0, 3.0]]), "best_n_max": (kh, [[4.0, 4.0]]),
                       "best_at_edge": (kh, [[1, 1]]), "G_argmin_n": ("h_over_dp", [2.26, 4.31])},
                      coords={"kernel": ["cubic_spline"], "h_over_dp": h, "n": n},
                      attrs={"param_model": "longitudinal", "param_rho_ratio": 0.95,
                             "param_band": 0.01})


def rings_example(nt=8) -> xr.Dataset:
    """A ``rings`` run in the layout ``simulate.run("rings")`` saves: two coarse rings of
    40 particles each approaching along x (no stress in ring 1, a hoop tension in ring 0)."""
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    one = 3.5 * np.stack([np.cos(th), np.sin(th)], 1)
    t = np.linspace(0.0, 14.0, nt)
    x = np.stack([np.vstack([one - [4.1 - 0.05 * tt, 0], one + [4.1 - 0.05 * tt, 0]])
                  for tt in t])
    S = np.zeros((nt, 80, 2, 2))
    S[:, :40, 0, 0] = 0.02 * np.cos(th)
    P = np.full((nt, 80), -0.005)
    frag = np.ones((nt, 2), np.int32)
    frag[nt // 2, 0] = 2
    return xr.Dataset(
        {"x": (("time", "particle", "dim"), x, {"units": "cm"}),
         "P": (("time", "particle"), P, {"units": "rho0 c0^2"}),
         "S": (("time", "particle", "dim", "dim2"), S, {"units": "rho0 c0^2"}),
         "fragments": (("time", "ring"), frag, {"units": "1"})},
        coords={"time": ("time", t, {"units": "cm/c0"}),
                "ring": ("particle", np.repeat(np.arange(2, dtype=np.int32), 40))},
        attrs={"t_impact": 1.7, "time_unit_us": 11.737, "t_max_compression": 7.0,
               "param_eps": 0.2, "param_stress_rule": "principal", "param_xsph": 0.5,
               "param_rotate": 0.0, "param_dp": 0.4})
