"""Figures of the section-3 formulas drawn from saved data (figures only read files).

``limits_figure(nc_path, fig_path)``: the limit formulas (3.16)–(3.19), (3.25) against the
exact lattice sums (``python -m studies.limits``); ``optimal_n_figure(nc_path, fig_path)``:
G(n) of (3.26) and the lattice-sum cost of each n at its ε_c (``python -m
studies.optimal_n``).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402, F401 (the doctests use it)

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from ._io import load as _open
from ._io import save as _save

__all__ = ["draw_limits", "draw_optimal_n", "limits_figure", "optimal_n_figure"]


def limits_figure(nc_path, fig_path, *, n=4.0):
    """Draw :func:`draw_limits` from a saved ``limits.nc`` and save it (atomically).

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
    return _save(draw_limits(nc_path, n=n), fig_path)


def draw_limits(data, *, n=4.0):
    """The section-3 limit formulas against the exact lattice sums, at exponent ``n``.

    (a) the critical ε at k = π from the lattice sums and from (3.17) (square lattice) and
    (3.19) (chain), against h/Δp; (b) the errors of the two ω² formulas in per cent:
    (3.16) relative to the size of its terms and the artificial-pressure part of (3.25)
    relative to the lattice sums (see ``python -m studies.limits --help``).

    Parameters
    ----------
    data : path or xarray.Dataset
        ``limits.nc`` of ``python -m studies.limits``.
    n : float
        The exponent shown (nearest on the file's grid).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from figures._examples import limits_example
    >>> [ax.get_title()[:3] for ax in draw_limits(limits_example()).axes]
    ['(a)', '(b)']
    """
    ds = _open(data).sel(n=n, method="nearest")
    h = ds["h_over_dp"].values
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    ax = axes[0]
    for lat, form, name, col in (("eps_short_lattice", "eps_short_formula",
                                  "square lattice, (3.17)", "C0"),
                                 ("eps_1d_lattice", "eps_1d_formula", "chain, (3.19)", "C1")):
        ax.plot(h, ds[lat], "o-", color=col, ms=4,
                label=f"{name.split(',')[0]}: exact lattice sums")
        ax.plot(h, ds[form], "--", color=col, label=f"{name.split(', ')[0]}: formula "
                f"{name.split(', ')[1]} (derived at h = Δp)")
    ax.set_xlabel("h/Δp  (dimensionless)")
    ax.set_ylabel("critical ε at k = π/Δp  (dimensionless)")
    ax.set_ylim(bottom=0)
    ax.set_title("(a) ε needed for stability at the shortest wavelength", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    ax = axes[1]
    ax.axhline(0, color="k", lw=0.6)
    ax.plot(h, 100 * ds["error_short_omega2"], "o-", color="C2", ms=4,
            label="ω²(k = π), (3.16): error / (|pressure term| + ε|artificial term|)")
    ax.plot(h, 100 * ds["rel_error_long_ap"], "s-", color="C3", ms=4,
            label="long-wave artificial-pressure part of ω²/k², (3.25): relative error")
    ax.set_xlabel("h/Δp  (dimensionless)")
    ax.set_ylabel("error of the formula  (%)")
    ax.set_title("(b) ω² formulas against the lattice sums", fontsize=9)
    ax.legend(fontsize=7)
    a = ds.attrs
    fig.suptitle(f"Monaghan (2000) section-3 limits vs exact lattice sums: n = {float(ds.n):g}, "
                 f"ρ̄/ρ₀ = {a.get('param_rho_ratio', '?')}, ε = {a.get('param_eps', '?')} "
                 "(cubic spline; Gaussian for (3.25))", fontsize=9)
    fig.tight_layout()
    return fig


def optimal_n_figure(nc_path, fig_path, *, h_over_dp=1.3):
    """Draw :func:`draw_optimal_n` from a saved ``optimal_n.nc`` and save it (atomically).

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
    return _save(draw_optimal_n(nc_path, h_over_dp=h_over_dp), fig_path)


def draw_optimal_n(data, *, h_over_dp=1.3):
    """The best exponent n: (a) G(n) of (3.26) per h/Δp; (b) the lattice-sum cost at ε_c
    against n per kernel at ``h_over_dp``, filled where within the band of the minimum;
    (c) that band (best n to the largest n within it) against h/Δp per kernel, with the
    n minimising G(n); an open marker flags a band reaching an end of the scanned n.

    Parameters
    ----------
    data : path or xarray.Dataset
        ``optimal_n.nc`` of ``python -m studies.optimal_n``.
    h_over_dp : float
        h/Δp of panel (b) (nearest on the file's grid).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from figures._examples import optimal_n_example
    >>> len(draw_optimal_n(optimal_n_example()).axes)
    3
    """
    ds = _open(data)
    band = float(ds.attrs.get("param_band", 0.01))
    n = ds["n"].values
    kernels = [str(k) for k in np.atleast_1d(ds["kernel"].values)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    for hv in ds["h_over_dp"].values:
        g = ds["G"].sel(h_over_dp=hv)
        line, = ax.plot(n, g, marker="o", ms=3, label=f"h/Δp = {hv:g}")
        ax.plot(float(ds["G_argmin_n"].sel(h_over_dp=hv)), float(g.min()), "v",
                color=line.get_color(), ms=5)
    ax.set_yscale("log")
    ax.set_xlabel("exponent n  (dimensionless)")
    ax.set_ylabel("G(n), (3.26)  (dimensionless)")
    ax.set_title("(a) the paper's estimate (▼: G's minimum over real n)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    sub = ds.sel(h_over_dp=h_over_dp, method="nearest")
    ax = axes[1]
    for k in kernels:
        c = sub["cs2_error_ap_at_crit"].sel(kernel=k).values
        near = sub["within_band"].sel(kernel=k).values.astype(bool)
        line, = ax.plot(n, c, "-", lw=1, label=k)
        ax.plot(n[near], c[near], "o", color=line.get_color(), ms=5)
        ax.plot(n[~near], c[~near], "o", color=line.get_color(), ms=5, mfc="none")
    ax.set_yscale("log")
    ax.set_xlabel("exponent n  (dimensionless)")
    ax.set_ylabel("cost: |artificial-pressure part of ω²/(k²c_s²)| at ε_c  (dimensionless)",
                  fontsize=8)
    ax.set_title(f"(b) cost at h/Δp = {float(sub.h_over_dp):g} (filled: within "
                 f"{100 * band:g}% of the minimum)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[2]
    h = ds["h_over_dp"].values
    width = 0.6 * (np.min(np.diff(h)) if h.size > 1 else 0.1)
    handles = []
    for i, k in enumerate(kernels):
        off = (i - (len(kernels) - 1) / 2) * width / max(len(kernels), 1)
        lo = ds["best_n"].sel(kernel=k).values
        hi = ds["best_n_max"].sel(kernel=k).values
        edge = ds["best_at_edge"].sel(kernel=k).values.astype(bool)
        col = f"C{i}"
        ax.vlines(h + off, lo, hi, color=col, lw=3, alpha=0.5)
        ax.plot((h + off)[~edge], lo[~edge], "o", color=col, ms=5)
        ax.plot((h + off)[edge], lo[edge], "o", color=col, ms=6, mfc="white")
        handles.append(Line2D([], [], color=col, lw=3, alpha=0.6, label=k))
    g, = ax.plot(h, ds["G_argmin_n"], "k--", lw=1, label="n minimising G(n), (3.26)")
    ax.axhspan(n.min(), n.max(), color="0.92", zorder=0)
    handles += [Line2D([], [], ls="none", marker="o", color="k", label="best n (smallest in "
                       "the band)"),
                Line2D([], [], ls="none", marker="o", color="k", mfc="white",
                       label="band reaches an end of the scanned n"),
                Patch(color="0.92", label=f"scanned n = {n.min():g}…{n.max():g}"), g]
    ax.set_xlabel("h/Δp  (dimensionless)")
    ax.set_ylabel("exponent n  (dimensionless)")
    ax.set_title(f"(c) bars: the n within {100 * band:g}% of the minimum cost", fontsize=9)
    ax.set_ylim(n.min() - 0.5, n.max() + 0.5 + 0.45 * (n.max() - n.min()))
    ax.legend(handles=handles, fontsize=6.5, loc="upper left", ncol=2)
    a = ds.attrs
    fig.suptitle(f"Best artificial-pressure exponent n: model {a.get('param_model', '?')}, "
                 f"ρ̄/ρ₀ = {a.get('param_rho_ratio', '?')}, square lattice", fontsize=10)
    fig.tight_layout()
    return fig
