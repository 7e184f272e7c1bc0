"""Figures of the section-3 formulas drawn from saved data (figures only read files).

``limits_figure(nc_path, fig_path)``: the limit formulas (3.16)–(3.19), (3.25) against the
exact lattice sums (``python -m studies.limits``); ``optimal_n_figure(nc_path, fig_path)``:
G(n) of (3.26) and the lattice-sum cost of each n at its ε_c (``python -m
studies.optimal_n``).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from dispersion.io import atomic_savefig  # noqa: E402

__all__ = ["limits_figure", "optimal_n_figure"]


def _open(path):
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()


def _save(fig, fig_path):
    atomic_savefig(fig, fig_path)
    plt.close(fig)
    return Path(fig_path)


def limits_figure(nc_path, fig_path):
    """Relative error of the section-3 limit formulas against the lattice sums.

    Examples
    --------
    >>> import tempfile
    >>> from dispersion.io import atomic_to_netcdf
    >>> from figures._examples import limits_example
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = atomic_to_netcdf(limits_example(), d / "l.nc")
    >>> limits_figure(d / "l.nc", d / "l.png").exists()
    True
    """
    ds = _open(nc_path)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for name in [v for v in ds.data_vars if v.startswith("rel_error")]:
        da = ds[name]
        if "n" in da.dims:
            da = da.sel(n=4.0, method="nearest")
        ax.plot(ds["h_over_dp"], np.abs(da), marker="o", ms=3, label=name[10:])
    ax.set_yscale("log")
    ax.set_xlabel("h/Δp")
    ax.set_ylabel("|relative error| (n = 4)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, fig_path)


def optimal_n_figure(nc_path, fig_path, *, h_over_dp=1.3):
    """G(n) of (3.26) per h/Δp, and the lattice-sum cost at ε_c per kernel (at h_over_dp).

    Examples
    --------
    >>> import tempfile
    >>> from dispersion.io import atomic_to_netcdf
    >>> from figures._examples import optimal_n_example
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = atomic_to_netcdf(optimal_n_example(), d / "o.nc")
    >>> optimal_n_figure(d / "o.nc", d / "o.png").exists()
    True
    """
    ds = _open(nc_path)
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.6))
    for hv in ds["h_over_dp"].values:
        axes[0].plot(ds["n"], ds["G"].sel(h_over_dp=hv), marker="o", ms=3, label=f"h/Δp={hv:g}")
    sub = ds.sel(h_over_dp=h_over_dp, method="nearest")
    for k in np.atleast_1d(sub["kernel"].values):
        axes[1].plot(sub["n"], sub["cs2_error_ap_at_crit"].sel(kernel=k), marker="o", ms=3,
                     label=str(k))
    axes[0].set_ylabel("G(n), eq. (3.26)")
    axes[1].set_ylabel(f"|Δω²/(k²c_s²)| at ε_c, h/Δp={float(sub.h_over_dp):g}")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("n")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, fig_path)
