"""Elastic cross-check figure drawn from the saved ``elastic_cross_check.nc`` (figures only
read files).

``parity_plot(nc_path, fig_path)``: (a) the elastic D(k)'s ω² against the measured one,
symmetric-log axes (ω² < 0 is growth), one marker per lattice, colour by R treatment and
rule; (b) the relative error of every run case, beside the negative controls (the engine
with the other trace factor and the other rule), with the ±1 % band.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402, F401 (the doctests use it)

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ._io import load as _open
from ._io import save

__all__ = ["draw_parity", "example", "parity_plot"]

_COLOURS = {("component", 0): "tab:blue", ("component", 1): "tab:cyan",
            ("principal", 0): "tab:red", ("principal", 1): "tab:orange"}
_MARKERS = {"square": "s", "hexagonal": "h"}


def example() -> xr.Dataset:
    """Three cases in the layout of ``elastic_cross_check.nc`` (for the doctest)."""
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


def draw_parity(ds, fig=None):
    """Draw both panels of ``ds`` into ``fig`` (new if None); returns the figure."""
    fig = fig or plt.figure(figsize=(11, 4.6))
    ax1, ax2 = fig.subplots(1, 2)
    ok = np.flatnonzero(ds.status.values == "ok")
    s = ds.isel(case=ok)
    pred, meas = s.omega2_predicted.values, s.omega2_measured.values
    for (rule, loc), col in _COLOURS.items():
        for lat, mk in _MARKERS.items():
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


def parity_plot(nc_path, fig_path):
    """Draw the figure of a saved elastic cross-check Dataset into ``fig_path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "p.png"
    >>> parity_plot(example(), out).exists()
    True
    """
    ds = _open(nc_path)
    fig = draw_parity(ds)
    return save(fig, fig_path, dpi=130)
