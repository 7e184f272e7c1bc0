"""Cross-check figures drawn from the saved ``cross_check.nc`` and
``elastic_cross_check.nc`` (figures only read files).

``parity_plot(nc_path, fig_path)`` (fluid groups): (a) predicted against measured ω², one
colour per dispersion model, on a symmetric-log scale (ω² < 0 is growth); (b) each
model's error |Δω²| against |ω²| with the match line max(1 % |ω²|, 1e-4); (c) the
leapfrog's error against dt with a dt² guide, when the Dataset has the ``dt`` group.

``elastic_parity_plot(nc_path, fig_path)`` (elastic group): (a) the elastic D(k)'s ω²
against the measured one, symmetric-log axes, one marker per lattice, colour by R
treatment and rule; (b) the relative error of every run case, beside the negative
controls (the engine with the other trace factor and the other rule), with the ±1 % band.
"""
from __future__ import annotations

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402, F401 (the doctests use it)

import matplotlib.pyplot as plt
import numpy as np

from ._io import load as _open
from ._io import save

__all__ = ["draw_parity", "parity_plot", "draw_elastic_parity", "elastic_parity_plot"]

_COLOURS = {"paper": "tab:orange", "longitudinal": "tab:green", "full_frozen": "tab:blue",
            "full_local": "tab:red"}
_MARKERS = {"paper": "s", "longitudinal": "^", "full_frozen": "o", "full_local": "x"}
_SIZES = {"paper": 14, "longitudinal": 16, "full_frozen": 22, "full_local": 12}


def _select(ds, mask):
    """Cases where ``mask`` holds (isel keeps the string dtypes that where() turns to object)."""
    return ds.isel(case=np.flatnonzero(np.asarray(mask)))


def parity_plot(nc_path, fig_path):
    """Draw the parity plot and error panels of a saved cross-check Dataset.

    Parameters
    ----------
    nc_path : path
        ``cross_check.nc`` written by ``python -m studies.cross_check``.
    fig_path : path
        Figure file (written atomically).

    Returns
    -------
    pathlib.Path
        ``fig_path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from dispersion.io import atomic_to_netcdf
    >>> from figures._examples import cross_check_example
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> p = atomic_to_netcdf(cross_check_example(), d / "cc.nc")
    >>> parity_plot(p, d / "cc.png").exists()
    True
    """
    fig = draw_parity(nc_path)
    return save(fig, fig_path)


def draw_parity(data):
    """The figure of :func:`parity_plot` (a path or a Dataset in, a Figure out).

    Examples
    --------
    >>> from figures._examples import cross_check_example
    >>> len(draw_parity(cross_check_example()).axes)        # with the dt panel
    3
    """
    ds = _open(data)
    models = str(ds.attrs.get("models", "paper,longitudinal,full_frozen,full_local")).split(",")
    rel_tol = float(ds.attrs.get("rel_tol", 0.01))
    abs_tol = float(ds.attrs.get("abs_tol", 1e-4))
    has_dt = bool((ds.group == "dt").any())
    fig, axes = plt.subplots(1, 3 if has_dt else 2, figsize=(15 if has_dt else 10, 4.6))
    ax = axes[0]
    meas = ds.omega2_measured.values
    lim = np.nanmax(np.abs(meas)) * 1.3
    for m in models:
        ap = ds[f"applies_{m}"].values.astype(bool)
        ax.scatter(meas[ap], ds[f"omega2_{m}"].values[ap], s=_SIZES.get(m, 12), alpha=0.7,
                   marker=_MARKERS.get(m, "o"), color=_COLOURS.get(m), label=m,
                   facecolors="none" if _MARKERS.get(m) in ("o", "s") else None)
    if "h_mode" in ds:                  # the h-mode cases (files with the hmode group)
        hm = ds.applies_full_local.values.astype(bool) & (ds.h_mode.values != "fixed")
        if hm.any():
            ax.scatter(meas[hm], ds.omega2_full_local.values[hm], s=18, marker="x",
                       color="k", lw=0.8, label="full_local, variable / grad-h h")
    ax.plot([-lim, lim], [-lim, lim], "k-", lw=0.6)
    ax.set_xscale("symlog", linthresh=1e-3)
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel(r"measured $\omega^2$ $(c_0/\Delta p)^2$ ($<0$: growth)")
    ax.set_ylabel(r"predicted $\omega^2$ $(c_0/\Delta p)^2$")
    ax.set_title(f"(a) parity, {ds.sizes['case']} runs (solver: R local)")
    ax.legend(fontsize=8, loc="upper left")
    ax = axes[1]
    a = np.abs(meas)
    for m in models:
        ap = ds[f"applies_{m}"].values.astype(bool)
        err = np.abs(ds[f"abs_diff_{m}"].values)
        ax.scatter(a[ap], np.maximum(err[ap], 1e-12), s=_SIZES.get(m, 12), alpha=0.7,
                   marker=_MARKERS.get(m, "o"), color=_COLOURS.get(m), label=m,
                   facecolors="none" if _MARKERS.get(m) in ("o", "s") else None)
    xs = np.logspace(np.log10(max(np.nanmin(a[a > 0]), 1e-8)), np.log10(lim), 200)
    ax.loglog(xs, np.maximum(rel_tol * xs, abs_tol), "k--", lw=0.8,
              label=f"max({rel_tol:g}|ω²|, {abs_tol:g})")
    ax.set_xlabel(r"$|\omega^2_{meas}|$ $(c_0/\Delta p)^2$")
    ax.set_ylabel(r"$|\omega^2_{model} - \omega^2_{meas}|$ $(c_0/\Delta p)^2$")
    ax.set_title("(b) model error: below the dashed line = match")
    ax.legend(fontsize=7, loc="upper left")
    if has_dt:
        ax = axes[2]
        sel = _select(ds, ds.group == "dt")
        for mode in np.unique(sel["mode"].values):
            s = _select(sel, sel["mode"] == mode).sortby("dt")
            ref = np.abs(s.omega2_full_local.values)
            err = np.abs(s.omega2_measured.values - s.omega2_full_local.values) / ref
            err0 = np.abs(s.omega2_measured_dt0.values - s.omega2_full_local.values) / ref
            lab = f"{s.branch.values[0]} {mode}"
            ax.loglog(s.dt.values, err, "o-", label=f"{lab}: raw")
            ax.loglog(s.dt.values, np.maximum(err0, 1e-16), "x:",
                      label=f"{lab}: phase error removed")
            ax.loglog(s.dt.values, err[-1] * (s.dt.values / s.dt.values[-1]) ** 2, "--",
                      color="0.5", lw=0.8, zorder=0)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(r"$\Delta t$ $(\Delta p/c_0)$")
        ax.set_ylabel(r"$|\omega^2_{meas} - \omega^2_{full,local}| / |\omega^2|$ "
                      "(dimensionless)")
        ax.set_title(r"(c) leapfrog error (grey dashed: $\propto \Delta t^2$)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- elastic group
_ELASTIC_COLOURS = {("component", 0): "tab:blue", ("component", 1): "tab:cyan",
                    ("principal", 0): "tab:red", ("principal", 1): "tab:orange"}
_LATTICE_MARKERS = {"square": "s", "hexagonal": "h"}


def draw_elastic_parity(ds, fig=None):
    """Draw both panels of an elastic-group Dataset ``ds`` into ``fig`` (new if None);
    returns the figure."""
    fig = fig or plt.figure(figsize=(11, 4.6))
    ax1, ax2 = fig.subplots(1, 2)
    ok = np.flatnonzero(ds.status.values == "ok")
    s = ds.isel(case=ok)
    pred, meas = s.omega2_predicted.values, s.omega2_measured.values
    for (rule, loc), col in _ELASTIC_COLOURS.items():
        for lat, mk in _LATTICE_MARKERS.items():
            m = (s.stress_rule.values == rule) & (s.local_R.values == loc) & (
                s.lattice.values == lat)
            if m.any():
                ax1.scatter(pred[m], meas[m], c=col, marker=mk, s=22,
                            label=f"{lat}, {rule}, R {'local' if loc else 'frozen'}")
    lim = 1.2 * max(np.max(np.abs(pred)), np.max(np.abs(meas)), 1e-3)
    ax1.plot([-lim, lim], [-lim, lim], "k-", lw=0.6)
    for ax in (ax1,):
        ax.set_xscale("symlog", linthresh=1e-3)
        ax.set_yscale("symlog", linthresh=1e-3)
    ax1.set_xlabel(r"$\omega^2$, elastic D(k) $(c_0/\Delta p)^2$")
    ax1.set_ylabel(r"$\omega^2$, measured $(c_0/\Delta p)^2$")
    ax1.set_title("(a) engine against solver (ω² < 0: growth)")
    ax1.legend(fontsize=6.5, loc="upper left")
    idx = np.arange(ok.size)
    tol = float(ds.attrs.get("rel_tol", 0.01))
    ax2.axhspan(-100 * tol, 100 * tol, color="0.9", label="±1 %")
    ax2.scatter(idx, 100 * s.rel_err.values, c="k", s=10, label="prediction", zorder=3)
    ax2.scatter(idx, 100 * s.rel_err_other_trace.values, c="tab:purple", marker="x", s=14,
                label="control: trace factor 1/2")
    ax2.scatter(idx, 100 * s.rel_err_other_rule.values, c="tab:green", marker="+", s=18,
                label="control: other rule")
    ax2.set_yscale("symlog", linthresh=0.1)
    ax2.set_xlabel("run case (dimensionless)")
    ax2.set_ylabel("(predicted − measured)/|measured| (%)")
    ax2.set_title("(b) relative error and negative controls")
    ax2.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def elastic_parity_plot(nc_path, fig_path):
    """Draw the figure of a saved elastic-group Dataset into ``fig_path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from figures._examples import elastic_cross_check_example
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "p.png"
    >>> elastic_parity_plot(elastic_cross_check_example(), out).exists()
    True
    """
    ds = _open(nc_path)
    fig = draw_elastic_parity(ds)
    return save(fig, fig_path, dpi=130)
