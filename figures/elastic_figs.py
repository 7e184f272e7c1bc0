"""Figure of the elastic critical-ε study drawn from saved data (figures only read files).

``elastic_eps_figure(nc_path, fig_path)``: the largest growth rate over the Brillouin zone
against ε for each stress state, per lattice and per treatment of R, both artificial-stress
rules, with the paper's "ε = 0.1 fails, 0.15–0.2 works" for the rings marked
(``python -m studies.elastic_eps``).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402, F401 (the doctests use it)
from matplotlib.lines import Line2D  # noqa: E402

from ._io import load as _open
from ._io import save

__all__ = ["draw_elastic_eps", "elastic_eps_figure"]

_STYLE = {"component": "-", "principal": "--"}


def elastic_eps_figure(nc_path, fig_path, *, xsph=None):
    """Draw :func:`draw_elastic_eps` from ``elastic_eps.nc`` and save it atomically.

    Returns the path of the figure.
    """
    fig = draw_elastic_eps(_open(nc_path), xsph=xsph)
    return save(fig, fig_path)


def draw_elastic_eps(data, *, xsph=None, states=None):
    """Growth rate of the worst mode against ε: rows = lattice, columns = R local / frozen.

    Each colour is a stress state, solid = component rule (4.13), dashed = principal-axis
    rule; the grey band is the ε range the paper found to work for the rings (0.15–0.2),
    the dotted line the ε it found to fail (0.1).  ``xsph`` selects the XSPH coefficient
    (default: the largest saved), ``states`` the states drawn (default: at most 8); the
    first μ, kernel, h/Δp and n of the file are drawn (the rings' material by default).

    Examples
    --------
    >>> ds = xr.Dataset(
    ...     {"growth_max": (("lattice", "rule", "R", "xsph", "mu", "state", "kernel",
    ...                      "h_over_dp", "n", "eps"),
    ...                     np.abs(np.random.default_rng(0).normal(
    ...                         size=(1, 2, 2, 1, 1, 2, 1, 1, 1, 3))))},
    ...     coords={"lattice": ["square"], "rule": ["component", "principal"],
    ...             "R": ["local", "frozen"], "xsph": [0.5], "mu": [0.22], "state": ["a", "b"],
    ...             "kernel": ["cubic_spline"], "h_over_dp": [1.5], "n": [4.0],
    ...             "eps": [0.0, 0.1, 0.2]})
    >>> fig = draw_elastic_eps(ds)
    >>> len(fig.axes)
    2
    """
    ds = data
    xs = float(ds.xsph.max()) if xsph is None else float(xsph)
    ds = ds.sel(xsph=xs)
    for dim in ("mu", "kernel", "h_over_dp", "n"):
        if dim in ds.dims:
            ds = ds.isel({dim: 0})
    if states is not None:
        ds = ds.sel(state=list(states))
    elif ds.sizes["state"] > 8:
        ds = ds.isel(state=np.linspace(0, ds.sizes["state"] - 1, 8).round().astype(int))
    lattices = [str(v) for v in np.atleast_1d(ds.lattice.values)]
    Rs = [str(v) for v in np.atleast_1d(ds.R.values)]
    states = [str(v) for v in np.atleast_1d(ds.state.values)]
    colours = plt.cm.tab10(np.arange(len(states)) % 10)
    fig, axes = plt.subplots(len(lattices), len(Rs), figsize=(5.2 * len(Rs), 3.6 * len(lattices)),
                             squeeze=False, sharex=True)
    eps = ds.eps.values
    for r, lat in enumerate(lattices):
        for c, R in enumerate(Rs):
            ax = axes[r, c]
            ax.axvspan(0.15, 0.2, color="0.85", zorder=0)
            ax.axvline(0.1, color="0.5", ls=":", zorder=0)
            for s, st in enumerate(states):
                for rule, ls in _STYLE.items():
                    if rule not in ds.rule.values:
                        continue
                    g = ds.growth_max.sel(lattice=lat, R=R, rule=rule, state=st).values
                    ax.plot(eps, g, ls=ls, color=colours[s], marker="o", ms=3)
            ax.set_title(f"{lat} lattice, R {R}, XSPH {xs:g}", fontsize=10)
            ax.set_ylabel("max growth rate [c₀/Δp]")
            if r == len(lattices) - 1:
                ax.set_xlabel("artificial-stress coefficient ε (dimensionless)")
            ax.set_ylim(bottom=0)
    handles = [Line2D([], [], color=colours[s], marker="o", ms=3, label=st)
               for s, st in enumerate(states)]
    handles += [Line2D([], [], color="k", ls=ls, label=f"{rule} rule")
                for rule, ls in _STYLE.items()]
    handles += [matplotlib.patches.Patch(color="0.85", label="paper: works (0.15–0.2)"),
                Line2D([], [], color="0.5", ls=":", label="paper: fails (0.1)")]
    fig.legend(handles=handles, loc="lower center", ncol=min(4, len(handles)), fontsize=8,
               frameon=False)
    mat = ""
    if "mu" in data.dims:
        mat = (f" μ = {float(data.mu[0]):g} ρ₀c₀², h = {float(data.h_over_dp[0]):g}Δp, "
               f"n = {float(data.n[0]):g}:")
    import textwrap

    figw, figh = fig.get_size_inches()
    title = textwrap.fill("Elastic lattice under prestress" + mat + " growth of the worst mode "
                          "over the whole Brillouin zone; 0 = below the growth floor (stable)",
                          int(figw * 11))                     # ≈ characters per inch at 10 pt
    fig.suptitle(title, fontsize=10)
    lines = title.count("\n") + 1
    fig.tight_layout(rect=(0, 0.06 + 0.03 * (len(handles) // 4), 1,
                           1 - (0.1 + 0.2 * lines) / figh))
    return fig
