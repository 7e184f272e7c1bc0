"""Figures 7–11 of Monaghan (2000) drawn only from saved simulate Datasets.

Each function takes :class:`xarray.Dataset` objects or paths to ``.nc`` files written
by ``python -m simulate`` / ``studies.paper_scenes`` and returns a matplotlib Figure
(Agg backend); nothing is computed beyond what the files hold.  Axis units come from
the variables' ``units``; every caption names ε, n, the integrator, the seed, the
viscosity and how h is set (the parameters a reader needs to reproduce the run).

* :func:`fig7`, :func:`fig8` — disk particle positions after the last step
  (ε = 0 and ε = 0.2);
* :func:`fig9` — velocity against x at t = 2.26 with the exact ζ(t)x (4.2), and the
  difference from it (which tells ε = 0 from ε = 0.2 at a glance);
* :func:`fig10` — the same near the centre at t = 2.94;
* :func:`fig11` — density of the central particle against time with (4.3), its relative
  error, and midpoint minus leapfrog (the integrators agree to < 1 %, so their curves
  would otherwise hide each other).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402, F401 (the doctests use it)

from ._io import load, param

__all__ = ["caption", "disk_positions", "fig7", "fig8", "fig9", "fig10", "fig11", "load"]

_EPS_COLOURS = {0.0: "C3", 0.2: "C0"}
_STYLES = {"leapfrog": "-", "midpoint": "--", "leapfrog1": "-."}


def _p(ds, name, default=None):
    return param(ds, name, default)


def _label(ds):
    """Short legend label: ε, n, integrator."""
    return f"ε = {_p(ds, 'eps')}, n = {_p(ds, 'n')}, {_p(ds, 'integrator', ds.attrs.get('integrator'))}"


_H_MODES = {"fixed": "h fixed",
            "variable": "h follows each particle, h_a = η m/ρ_a (h mode variable)",
            "grad_h": "h follows each particle, grad-h (h_a, ρ_a solved together, Ω_a terms)",
            "global": "h follows the mean expansion, h(t) = η⟨m/ρ⟩ (h mode global)"}


def caption(ds):
    """The run parameters a reader needs: seed, viscosity, h mode and Δp of f, time step.

    Examples
    --------
    >>> caption(xr.Dataset(attrs={"param_seed": 1e-6, "param_alpha": 1.0, "param_beta": 0.0,
    ...                           "param_visc_always_on": 1, "param_h_mode": "variable",
    ...                           "param_dp_follows_h": 1, "param_dt": 0.0,
    ...                           "param_cfl": 0.2}))
    'seed 1e-06 Δp, viscosity α = 1, β = 0 (all pairs), h follows each particle, h_a = η m/ρ_a (h mode variable), Δp of f follows h, CFL step 0.2'

    Files saved before ``h_mode`` (the boolean ``h_follows``) are still described:

    >>> caption(xr.Dataset(attrs={"param_alpha": 0.0, "param_h_follows": 0}))
    'viscosity α = 0, β = 0, h fixed'
    """
    parts = []
    seed = _p(ds, "seed")
    if seed is not None:
        parts.append(f"seed {float(seed):g} Δp")
    if _p(ds, "alpha") is not None:
        on = _p(ds, "visc_always_on")
        parts.append(f"viscosity α = {float(_p(ds, 'alpha')):g}, β = {float(_p(ds, 'beta', 0)):g}"
                     + ("" if on is None else " (all pairs)" if int(on) else
                        " (approaching pairs)"))
    mode = _p(ds, "h_mode")
    if mode is None and _p(ds, "h_follows") is not None:     # files of earlier versions
        mode = "variable" if int(_p(ds, "h_follows")) else "fixed"
    if mode is not None:
        parts.append(_H_MODES.get(str(mode), f"h mode {mode}"))
        follows = _p(ds, "dp_follows_h")
        if follows is not None and str(mode) != "fixed":
            parts.append("Δp of f follows h" if int(follows) else "Δp of f fixed at Δp₀")
    dt = _p(ds, "dt")
    if dt is not None:
        parts.append(f"dt = {float(dt):g}" if float(dt) > 0 else
                     f"CFL step {float(_p(ds, 'cfl', 0)):g}")
    return ", ".join(parts)


def _units(ds, name):
    u = ds[name].attrs.get("units") if name in ds.variables else None
    return f" [{u}]" if u and u != "1" else ""


def disk_positions(ds, *, title=None):
    """Particle positions of a disk Dataset at its last snapshot."""
    ds = load(ds)
    x = ds.x.isel(time=-1).values
    fig, ax = plt.subplots(figsize=(5, 5.4))
    ax.plot(x[:, 0], x[:, 1], ".", ms=2, color="k")
    ax.set_aspect("equal")
    ax.locator_params(nbins=5)
    ax.set_xlabel("x" + _units(ds, "x"))
    ax.set_ylabel("y" + _units(ds, "x"))
    steps = int(ds.attrs.get("steps_done", -1))
    clump = ds.attrs.get("clumping_fraction", np.nan)
    ax.set_title(title or f"disk, ρ̄/ρ₀ = {_p(ds, 'rho_ratio')}, {_label(ds)}\n"
                 f"after {steps} steps; clumping fraction {clump:.3f}\n{caption(ds)}",
                 fontsize=8)
    fig.tight_layout()
    return fig


def fig7(ds):
    """Fig. 7: the disk after 1000 steps without artificial pressure (ε = 0)."""
    return disk_positions(ds)


def fig8(ds):
    """Fig. 8: as Fig. 7 with n = 4, ε = 0.2."""
    return disk_positions(ds)


def _colour(ds, i):
    return _EPS_COLOURS.get(float(_p(ds, "eps", -1)), f"C{i + 2}")


def _velocity_at(ds_list, t, *, xlim=None, name, interior=0.6):
    dss = [load(d) for d in ds_list]
    half = _p(dss[0], "half_length")
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 2]})
    zeta0 = float(_p(dss[0], "zeta0", 1.0))
    for i, (ds, marker) in enumerate(zip(dss, ("o", "s", "^", "v"))):
        s = ds.sel(time=t, method="nearest")
        tt = float(s.time)
        x, v = s.x.values, s.v.values
        sel = np.ones(x.shape, bool) if xlim is None else (x > xlim[0]) & (x < xlim[1])
        order = np.argsort(x[sel])
        exact = zeta0 / (1 + zeta0 * tt) * x[sel][order]
        kw = dict(color=_colour(ds, i), ms=3, mfc="none", label=_label(ds))
        ax.plot(x[sel][order], v[sel][order], marker, **kw)
        inner = np.ones(order.size, bool) if half is None or "x0" not in ds else (
            np.abs(ds.x0.values[sel][order]) < interior * float(half))
        ax2.plot(x[sel][order][inner], (v[sel][order] - exact)[inner], marker + "-", lw=0.6,
                 **kw)
    ds0 = dss[0]
    tt = float(ds0.sel(time=t, method="nearest").time)
    lo, hi = xlim or (float(ds0.x.sel(time=tt).min()), float(ds0.x.sel(time=tt).max()))
    xx = np.linspace(lo, hi, 200)
    ax.plot(xx, zeta0 / (1 + zeta0 * tt) * xx, "k-", lw=1, label="exact ζ(t)x (4.2)")
    ax2.axhline(0, color="k", lw=1)
    ax.set_ylabel("v" + _units(ds0, "v"))
    ax2.set_ylabel("v − ζ(t)x" + _units(ds0, "v"))
    ax2.set_xlabel("x" + _units(ds0, "x"))
    ax.set_title(f"{name}: 1D expansion, velocity at t = {tt:.2f}{_units(ds0, 'time')}\n"
                 f"{caption(ds0)}", fontsize=8)
    ax2.set_title("difference from the exact solution" + (
        "" if half is None else f", interior |x₀| < {interior:g} L (free ends left out)"),
        fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fig9(*datasets):
    """Fig. 9: velocity against position at t = 2.26 (ε = 0 and ε = 0.2 Datasets), and
    its difference from the exact ζ(t)x."""
    return _velocity_at(datasets, 2.26, name="Fig. 9")


def fig10(*datasets, half_width=2.0):
    """Fig. 10: velocity of particles near the centre at t = 2.94, and its difference
    from ζ(t)x."""
    return _velocity_at(datasets, 2.94, xlim=(-half_width, half_width), name="Fig. 10")


def fig11(*datasets):
    """Fig. 11: density of the particle next to the centre against time, with (4.3).

    Panels: (a) ρ_c(t) and the exact ρ₀/(1 + ζ₀t); (b) |ρ_c/ρ_exact − 1| (log scale: a
    5 % drift and a 1000 % departure on one axis); (c) when two runs share ε but differ
    in integrator, |second − first| of (b)'s quantity (so curves that overlap in (a)
    and (b) are still told apart).
    """
    dss = [load(d) for d in datasets]
    groups = {}
    for ds in dss:
        groups.setdefault(float(_p(ds, "eps", -1)), []).append(ds)
    pairs = [(g[0], d) for g in groups.values() for d in g[1:]]
    fig, axes = plt.subplots(1, 3 if pairs else 2, figsize=(15 if pairs else 10.5, 4.4))
    ds0 = dss[0]
    for i, ds in enumerate(dss):
        t = ds.step_time.values
        integ = _p(ds, "integrator", ds.attrs.get("integrator"))
        ls = _STYLES.get(integ, ":")
        kw = dict(color=_colour(ds, i), ls=ls, lw=1.4 if ls == "-" else 1.0,
                  label=f"ε = {_p(ds, 'eps')}, {integ}")
        axes[0].plot(t, ds.rho_centre.values, **kw)
        axes[1].plot(t, np.abs(ds.rho_centre.values / ds.rho_centre_exact.values - 1), **kw)
    axes[0].plot(ds0.step_time.values, ds0.rho_centre_exact.values, "k-", lw=0.8, alpha=0.6,
                 label="exact ρ₀/(1 + ζ₀t) (4.3)")
    tu, ru = _units(ds0, "step_time"), _units(ds0, "rho_centre")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("ρ of the central particle" + ru)
    axes[0].set_title("(a) central density", fontsize=9)
    axes[1].set_ylabel("|ρ_c / ρ_exact − 1|  (dimensionless)")
    axes[1].set_title("(b) relative error against (4.3)", fontsize=9)
    axes[1].set_yscale("log")
    axes[1].set_ylim(bottom=1e-5)
    for a, ds in pairs:
        t = a.step_time.values
        if ds.step_time.size == t.size and np.allclose(ds.step_time.values, t):
            d = (ds.rho_centre.values - a.rho_centre.values) / a.rho_centre_exact.values
        else:                                  # different steps (CFL): compare on a's times
            d = (np.interp(t, ds.step_time.values, ds.rho_centre.values)
                 - a.rho_centre.values) / a.rho_centre_exact.values
        axes[2].plot(t, np.abs(d), color=_colour(a, 0),
                     label=f"ε = {_p(a, 'eps')}: {_p(ds, 'integrator')} − "
                           f"{_p(a, 'integrator')}")
    if pairs:
        axes[2].set_yscale("log")
        axes[2].set_ylim(bottom=1e-7)
        axes[2].set_ylabel("|difference of ρ_c / ρ_exact|  (dimensionless)")
        axes[2].set_title("(c) between the integrators (curves of (a), (b) that overlap)",
                          fontsize=9)
    for ax in axes:
        ax.set_xlabel("t" + tu)
        ax.legend(fontsize=7)
    fig.suptitle(f"Fig. 11: 1D expansion, central density; {caption(ds0)}", fontsize=9)
    fig.tight_layout()
    return fig
