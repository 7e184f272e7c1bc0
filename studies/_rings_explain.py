"""The rings explained: the stress states of the rings at maximum
compression and the elastic ε_c of :func:`dispersion.critical_eps` there.

From a saved ``rings`` run: at the snapshot nearest the maximum compression (largest
E_el) every particle's principal total stresses σ₁ ≥ σ₂ and the angle of σ₁ to the grid's
x axis (:func:`principal_stresses`).  The tensile particles (σ₁ > 0.005
ρ₀c₀²) give the distribution; three representative states are its 50th, 90th and 99th
percentiles of σ₁, each with the median σ₂ of the particles in a ±2.5 % band of the
quantile around it, evaluated at the two extreme orientations of the square grid — σ₁
along a lattice axis (0°) and along a diagonal (45°) — since a ring's hoop tension takes
every angle (the share of tensile particles within 15° of an axis is reported).  For each
state and rule: ``dispersion.critical_eps`` (square lattice, h = 1.5Δp, n = 4, μ, R local
as the solver computes it, XSPH as the run, growth floor 1e-3 c₀/Δp as
``studies.elastic_eps``), its ε_c and the largest growth rate at ε = 0, 0.1, 0.15, 0.2,
0.3.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

import dispersion

__all__ = ["principal_stresses", "tension_states", "explain", "EPS_GROWTH", "QUANTILES"]

EPS_GROWTH = (0.0, 0.1, 0.15, 0.2, 0.3)
QUANTILES = (0.5, 0.9, 0.99)
TENSION_MIN = 0.005


def principal_stresses(P, S):
    """Principal total stresses σ₁ ≥ σ₂ and the angle of σ₁ from the x axis (rad) of
    σ = −P I + S (4.6), per particle (2D, closed form).

    Examples
    --------
    >>> s1, s2, th = principal_stresses(np.array([0.0]), np.array([[[0.0, 1.0], [1.0, 0.0]]]))
    >>> float(s1[0]), float(s2[0]), round(float(np.degrees(th[0])), 6)
    (1.0, -1.0, 45.0)
    """
    P = np.asarray(P, float)
    S = np.asarray(S, float)
    a, b, d = S[..., 0, 0] - P, 0.5 * (S[..., 0, 1] + S[..., 1, 0]), S[..., 1, 1] - P
    m, r = 0.5 * (a + d), np.hypot(0.5 * (a - d), b)
    return m + r, m - r, 0.5 * np.arctan2(2 * b, a - d)


def compression_snapshot(ds):
    """Index of the snapshot at maximum compression, or the last one where the run ended
    before it (``t_max_compression`` NaN)."""
    t, t_mc = ds.time.values, float(ds.attrs["t_max_compression"])
    return int(np.argmin(np.abs(t - t_mc))) if np.isfinite(t_mc) else t.size - 1


def tension_states(ds, quantiles=QUANTILES):
    """(states, info) of a rings Dataset at maximum compression: states a list of
    (quantile, σ₁, σ₂) and info the share of tensile particles and of those with σ₁ within
    15° of a lattice axis, and the time used."""

    t = ds.time.values
    k = compression_snapshot(ds)
    rot = np.radians(float(ds.attrs.get("param_rotate", 0.0)))
    s1, s2, th = principal_stresses(ds.P.values[k], ds.S.values[k])
    th = th - rot                                 # angle to the (rotated) grid's axis
    ten = s1 > TENSION_MIN
    fold = np.abs((np.degrees(th[ten]) + 45.0) % 90.0 - 45.0)      # 0: axis, 45: diagonal
    out = []
    for q in quantiles:
        v = float(np.quantile(s1[ten], q))
        lo, hi = np.quantile(s1[ten], [max(q - 0.025, 0), min(q + 0.025, 1)])
        band = ten & (s1 >= lo) & (s1 <= hi)
        out.append((q, v, float(np.median(s2[band]))))
    info = {"time": float(t[k]), "tension_share": float(np.mean(ten)),
            "axis_share": float(np.mean(fold < 15.0)),
            "diagonal_share": float(np.mean(fold > 30.0))}
    return out, info


def explain(ds, *, quick=False):
    """ε_c and growth rates at the run's representative tension states, both rules and both
    orientations (``quick``: the 90th percentile at 45° on a coarse zone grid): a Dataset (dims ``quantile``, ``angle``, ``rule``, ``eps``)."""
    states, info = tension_states(ds, (0.9,) if quick else QUANTILES)
    kw = dict(k_points=12, refine_iters=2) if quick else {}
    mu = float(ds.attrs["param_mu"])
    tf = float(ds.attrs["param_trace_factor"])
    xsph = float(ds.attrs["param_xsph"])
    angles = (45.0,) if quick else (0.0, 45.0)
    rules = ("component", "principal")
    ec = np.full((len(states), len(angles), len(rules)), np.nan)
    gr = np.full(ec.shape + (len(EPS_GROWTH),), np.nan)
    for a, (_, s1, s2) in enumerate(states):
        for b, ang in enumerate(angles):
            rho, S = dispersion.stress_state([s1, s2], np.radians(ang), mu=mu,
                                             trace_factor=tf, eos="linear")
            for c, rule in enumerate(rules):
                r = dispersion.critical_eps(lattice="square", h_over_dp=1.5, n=4,
                                            rho_ratio=float(rho[0]), stress=S[0], mu=mu,
                                            stress_rule=rule, local_R=True, xsph=xsph,
                                            eps=np.asarray(EPS_GROWTH), growth_tol=1e-3,
                                            eos="linear", trace_factor=tf, **kw)
                ec[a, b, c] = float(r.eps_crit.values)
                gr[a, b, c] = np.asarray(r.growth_max.values, float)
    q = [s[0] for s in states]
    return xr.Dataset(
        {"sigma1": ("quantile", [s[1] for s in states],
                    {"units": "rho0 c0^2", "long_name": "largest principal stress of the "
                                                        "state (the quantile of the run's)"}),
         "sigma2": ("quantile", [s[2] for s in states],
                    {"units": "rho0 c0^2", "long_name": "median smaller principal stress "
                                                        "in the quantile's band"}),
         "eps_crit": (("quantile", "angle", "rule"), ec,
                      {"units": "1", "long_name": "smallest stable epsilon (inf: none) of "
                                                  "the square lattice in that state"}),
         "growth_max": (("quantile", "angle", "rule", "eps"), gr,
                        {"units": "c0/dp", "long_name": "largest growth rate over the zone"})},
        coords={"quantile": ("quantile", q, {"units": "1", "long_name": "quantile of sigma1 "
                                                                         "over tensile "
                                                                         "particles"}),
                "angle": ("angle", list(angles), {"units": "degree",
                                                  "long_name": "sigma1 axis to the grid x"}),
                "rule": ("rule", list(rules), {"long_name": "artificial-stress rule"}),
                "eps": ("eps", list(EPS_GROWTH), {"units": "1", "long_name": "epsilon"})},
        attrs={"t_state": info["time"], "tension_share": info["tension_share"],
               "axis_share": info["axis_share"], "diagonal_share": info["diagonal_share"],
               "run_stress_rule": str(ds.attrs["param_stress_rule"]),
               "run_eps": float(ds.attrs["param_eps"])})
