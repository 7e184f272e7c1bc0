"""Figures 7–11 of Monaghan (2000) drawn only from saved simulate Datasets.

Each function takes an :class:`xarray.Dataset` or a path to a ``.nc`` file
written by ``python -m simulate`` / ``studies.paper_scenes`` and returns a
matplotlib Figure (Agg backend); nothing is computed beyond what the file holds.

* :func:`fig7`, :func:`fig8` — disk particle positions after the last step
  (ε = 0 and ε = 0.2);
* :func:`fig9` — velocity against x at t = 2.26 with the exact ζ(t)x;
* :func:`fig10` — velocity near the centre at t = 2.94;
* :func:`fig11` — density of the central particle against time with (4.3).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

__all__ = ["fig7", "fig8", "fig9", "fig10", "fig11", "disk_positions", "load"]


def load(ds):
    """A Dataset from a Dataset or a netCDF path."""
    if isinstance(ds, xr.Dataset):
        return ds
    with xr.open_dataset(ds, engine="scipy") as f:
        return f.load()


def _label(ds):
    a = ds.attrs
    return (f"ε = {a.get('param.eps')}, n = {a.get('param.n')}, {a.get('integrator')}"
            + ("" if "param.h_follows" not in a else
               f", h {'follows' if a['param.h_follows'] else 'fixed'}"))


def disk_positions(ds, *, title=None):
    """Particle positions of a disk Dataset at its last snapshot."""
    ds = load(ds)
    x = ds.x.isel(time=-1).values
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(x[:, 0], x[:, 1], ".", ms=2, color="k")
    ax.set_aspect("equal")
    ax.locator_params(nbins=5)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    steps = int(ds.attrs.get("steps_done", -1))
    clump = ds.attrs.get("clumping_fraction", np.nan)
    ax.set_title(title or f"disk, ρ̄/ρ₀ = {ds.attrs.get('param.rho_ratio')}, {_label(ds)}\n"
                 f"after {steps} steps; clumping fraction {clump:.3f}", fontsize=9)
    fig.tight_layout()
    return fig


def fig7(ds):
    """Fig. 7: the disk after 1000 steps without artificial pressure (ε = 0)."""
    return disk_positions(ds)


def fig8(ds):
    """Fig. 8: as Fig. 7 with n = 4, ε = 0.2."""
    return disk_positions(ds)


def _velocity_at(ds_list, t, *, xlim=None):
    fig, ax = plt.subplots(figsize=(6, 4))
    for ds, style in zip(ds_list, ("o", "s", "^", "v")):
        ds = load(ds)
        s = ds.sel(time=t, method="nearest")
        x, v = s.x.values, s.v.values
        sel = slice(None) if xlim is None else (x > xlim[0]) & (x < xlim[1])
        ax.plot(x[sel], v[sel], style, ms=3, mfc="none", label=_label(ds))
    ds0 = load(ds_list[0])
    zeta0 = ds0.attrs.get("param.zeta0", 1.0)
    tt = float(ds0.sel(time=t, method="nearest").time)
    xx = np.linspace(*(xlim or (float(ds0.x.sel(time=tt).min()), float(ds0.x.sel(time=tt).max()))),
                     200)
    ax.plot(xx, zeta0 / (1 + zeta0 * tt) * xx, "k-", lw=1, label="exact ζ(t)x (4.2)")
    ax.set_xlabel("x")
    ax.set_ylabel("v (units of c₀)")
    ax.set_title(f"1D expansion, t = {tt:.2f}", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fig9(*datasets):
    """Fig. 9: velocity against position at t = 2.26 (ε = 0 and ε = 0.2 Datasets)."""
    return _velocity_at(datasets, 2.26)


def fig10(*datasets, half_width=2.0):
    """Fig. 10: velocity of particles near the centre at t = 2.94."""
    return _velocity_at(datasets, 2.94, xlim=(-half_width, half_width))


def fig11(*datasets):
    """Fig. 11: density of the particle next to the centre against time, with (4.3)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for ds in datasets:
        ds = load(ds)
        ax.plot(ds.step_time.values, ds.rho_centre.values, label=_label(ds))
    ds0 = load(datasets[0])
    ax.plot(ds0.step_time.values, ds0.rho_centre_exact.values, "k--", lw=1,
            label="exact ρ₀/(1 + ζ₀t) (4.3)")
    ax.set_xlabel("t")
    ax.set_ylabel("ρ of the central particle")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    ax.set_title("1D expansion: central density", fontsize=9)
    fig.tight_layout()
    return fig
