"""The kernel atlas figure: stable/unstable bands over the neighbour number N_H, one row
per kernel and one column per lattice, with the critical ε of the tension state.

Reads only the files written by ``python -m studies.kernel_atlas`` (and, if given, the
bisected pairing onsets of ``python -m studies.kernel_atlas --onset``, drawn as ▼ on the
ideal-gas bands).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import NullFormatter, ScalarFormatter  # noqa: E402

from ._io import load, save  # noqa: E402

__all__ = ["atlas_figure", "BANDS"]

#: Bands of every panel, bottom to top: (state, h_mode, label).
BANDS = (("tension", "fixed", "tension, eps=0, fixed h"),
         ("tension", "grad_h", "tension, eps=0, grad-h"),
         ("ideal_gas", "fixed", "ideal gas, fixed h"),
         ("ideal_gas", "grad_h", "ideal gas, grad-h"),
         ("tait_compressed", "fixed", "Tait 1.05 rho0, fixed h"),
         ("tait_compressed", "grad_h", "Tait 1.05 rho0, grad-h"))
_COLOURS = ListedColormap(["#d9f0d3", "#d7301f", "#fdae61"])   # stable, longit., transv.


def _edges(N):
    """Cell edges of a geometric N_H grid (log-midpoints, extended at the ends)."""
    N = np.asarray(N, float)
    if N.size == 1:
        return np.array([N[0] / 1.2, N[0] * 1.2])
    mid = np.sqrt(N[:-1] * N[1:])
    return np.concatenate([[N[0] ** 2 / mid[0]], mid, [N[-1] ** 2 / mid[-1]]])


def atlas_figure(src, path, onset=None):
    """Write the atlas figure for a saved atlas (path or Dataset) to ``path``; ``onset``: a
    saved ``kernel_atlas_onset.nc`` (path or Dataset) whose bisected onsets are marked."""
    ds = load(src)
    ons = None if onset is None else load(onset)
    kernels, lattices = list(ds.kernel.values), list(ds.lattice.values)
    bands = [b for b in BANDS if b[1] in ds.h_mode.values]
    nk, nl = len(kernels), len(lattices)
    width, height = max(2.9 * nl + 2.6, 11.0), 1.6 * nk + 2.2
    fig, axes = plt.subplots(nk, nl, figsize=(width, height), squeeze=False, sharey=True)
    tol = float(ds.attrs["growth_tol"])
    for i, k in enumerate(kernels):
        for j, lt in enumerate(lattices):
            ax = axes[i, j]
            s = ds.sel(kernel=k, lattice=lt)
            N = s.N_H.values
            code = np.zeros((len(bands), N.size))
            for b, (st, hm, _) in enumerate(bands):
                c = s.sel(state=st, h_mode=hm)
                gl, gt = c.growth_longitudinal.values, c.growth_transverse.values
                code[b] = np.where(np.maximum(gl, gt) <= tol, 0, np.where(gl >= gt, 1, 2))
            ax.pcolormesh(_edges(N), np.arange(len(bands) + 1), code, cmap=_COLOURS,
                          vmin=-0.5, vmax=2.5, shading="flat")
            for b, (st, hm, _) in enumerate(bands):
                if (ons is None or st != "ideal_gas" or k not in ons.kernel.values
                        or lt not in ons.lattice.values or hm not in ons.h_mode.values):
                    continue
                x = float(ons.pairing_onset_hi.sel(kernel=k, lattice=lt, h_mode=hm))
                if np.isfinite(x):
                    ax.plot([x], [b + 0.5], "kv", ms=5)
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ticks = [t for t in (2, 5, 10, 20, 50, 100, 200, 400) if N[0] <= t <= N[-1]]
            ax.set_xticks(ticks)
            ax.set_yticks(np.arange(len(bands)) + 0.5)
            ax.set_yticklabels([b[2] for b in bands], fontsize=6)
            ax.tick_params(axis="x", labelsize=7)
            tw = ax.twinx()
            for hm, ls in (("fixed", "-"), ("grad_h", "--")):
                if hm not in ds.h_mode.values:
                    continue
                e = s.sel(state="tension", h_mode=hm).eps_crit.values
                e = np.where(np.isfinite(e), e, np.nan)
                tw.plot(N, e, "k" + ls, lw=1.0, marker=".", ms=3)
                never = ~np.isfinite(s.sel(state="tension", h_mode=hm).eps_crit.values)
                tw.plot(N[never], np.full(never.sum(), 0.98), "kx", ms=4)
            tw.set_ylim(0, 1.0)
            tw.tick_params(axis="y", labelsize=6)
            if j == nl - 1:
                tw.set_ylabel("tension eps_c", fontsize=7)
            else:
                tw.set_yticklabels([])
            ax.set_title(f"{k}, {lt} ({int(s.lattice_dim)}D)", fontsize=8)
            if i == nk - 1:
                ax.set_xlabel("neighbour number N_H (continuum)", fontsize=7)
    handles = [Patch(color=_COLOURS(0), label="stable"),
               Patch(color=_COLOURS(1), label="unstable, longitudinal fastest "
                                               "(pairing / tensile clumping)"),
               Patch(color=_COLOURS(2), label="unstable, transverse fastest"),
               plt.Line2D([], [], color="k", ls="-", marker=".", label="eps_c fixed h "
                          "(right axis; x: no eps stabilises)"),
               plt.Line2D([], [], color="k", ls="--", marker=".", label="eps_c grad-h")]
    if ons is not None:
        handles.append(plt.Line2D([], [], color="k", ls="", marker="v",
                                  label=f"first pairing onset, bisected to "
                                        f"{100 * float(ons.attrs['onset_rtol']):g} % in N_H"))
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("Kernel atlas: stability of perfect SPH lattices over the neighbour number\n"
                 f"tension: Tait, rho = 0.95 rho0, n = {ds.attrs['n']:g};  ideal gas gamma = 5/3 "
                 "at rho0 and Tait at 1.05 rho0\nwithout artificial pressure;  growth <= "
                 f"{tol:g} c0/dp counts as stable", fontsize=9)
    fig.subplots_adjust(left=1.9 / width, right=1 - 0.5 / width, top=1 - 1.0 / height,
                        bottom=1.0 / height, wspace=0.15, hspace=0.55)
    return save(fig, path, dpi=110)
