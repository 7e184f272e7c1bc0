"""Stability-map figures drawn from the saved critical-ε Datasets (figures only read files).

``stability_map(nc_path, fig_path)`` draws ε_c against h/Δp for each n, one panel per
model, with the stable region (ε ≥ ε_c, up to the stable-window end ε_max) shaded.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from dispersion.io import atomic_savefig  # noqa: E402

__all__ = ["stability_map"]


def _open(path):
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()


def _save(fig, fig_path):
    atomic_savefig(fig, fig_path)
    plt.close(fig)
    return Path(fig_path)


def stability_map(nc_path, fig_path, *, rho_ratio=0.95, ymax=0.5):
    """ε_c(h/Δp) per n, one panel per model, the stable region shaded.

    For the ``full`` model the all-branch ε_c is inf whenever P̄ < 0 (the transverse
    branch buckles), so the panel shows the stiffest branch (the last ``branch``).

    Examples
    --------
    >>> import tempfile, dispersion
    >>> from dispersion.io import atomic_to_netcdf
    >>> d = Path(tempfile.mkdtemp())
    >>> ds = dispersion.critical_eps(model=["paper"], h_over_dp=[1.2, 1.4], n=[4.0],
    ...                             k_points=8, n_directions=2, refine_iters=5)
    >>> _ = atomic_to_netcdf(ds, d / "m.nc")
    >>> stability_map(d / "m.nc", d / "m.png").exists()
    True
    """
    ds = _open(nc_path)
    if "rho_ratio" in ds.dims:
        ds = ds.sel(rho_ratio=rho_ratio, method="nearest")
    models = (list(np.atleast_1d(ds["model"].values)) if "model" in ds.coords
              else [ds.attrs.get("model")])
    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 3.6), squeeze=False,
                             sharey=True)
    for ax, model in zip(axes[0], models):
        sub = ds.sel(model=model) if "model" in ds.dims else ds
        if model == "full" and "branch" in sub.dims:
            bmax = int(sub["eps_crit_branch"].notnull().sum("branch").max()) - 1
            ec = sub["eps_crit_branch"].isel(branch=bmax)
            em = sub["eps_max_branch"].isel(branch=bmax)
            title = f"full (stiffest branch {bmax}; all branches: inf)"
        else:
            ec, em = sub["eps_crit"], sub["eps_max"]
            title = str(model)
        h = sub["h_over_dp"].values
        for nv in np.atleast_1d(sub["n"].values):
            e = (ec.sel(n=nv) if "n" in ec.dims else ec).squeeze().values
            top = (em.sel(n=nv) if "n" in em.dims else em).squeeze().values
            e = np.where(np.isfinite(e), e, np.nan)
            top = np.where(np.isfinite(top), np.minimum(top, ymax), ymax)
            line, = ax.plot(h, e, marker="o", ms=3, label=f"n = {nv:g}")
            ax.fill_between(h, e, top, where=np.isfinite(e), color=line.get_color(), alpha=0.06)
        ax.set_xlabel("h/Δp")
        ax.set_title(title, fontsize=9)
        ax.set_ylim(0, ymax)
    axes[0][0].set_ylabel("critical ε (stable above, shaded)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle(f"{ds.attrs.get('kernel')} / {ds.attrs.get('lattice')}, ρ̄/ρ₀ = {rho_ratio}",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, fig_path)
