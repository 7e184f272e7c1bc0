"""Monaghan (2000) Figs. 1–6 — dispersion curves ω/c_s against k — drawn from the saved study.

The curves are computed and saved by ``python -m studies.dispersion_figures --out DIR``
(``fig1.nc`` … ``fig6.nc``); the functions here only read them.  Each figure has two
panels on the same axes: the ``paper`` model ((3.12)–(3.15) as printed) and the
``full`` D(k) (R linearised; longitudinal-like branch solid, transverse-like dashed; the
branches are told apart by polarisation, the largest |X·k̂|², not by the order of ω²).
Unstable points (ω² < 0, or complex ω² for the full model) are drawn as markers on
the k axis at ω = 0, as the paper does; the markers are the paper's ○, ●, ◇.

``python -m figures.dispersion_figs DIR`` writes ``figN.png`` next to the netCDF files.
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from dispersion.io import atomic_savefig  # noqa: E402

__all__ = ["dispersion_figure", "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "draw_all"]

_MARKERS = [dict(marker="o", mfc="none"), dict(marker="o"), dict(marker="D", mfc="none")]
_COLORS = ["C0", "C3", "C2"]
_LABEL = {"n": "n = {:g}", "rho_ratio": "ρ̄/ρ₀ = {:g}", "eps": "ε = {:g}",
          "h_over_dp": "h/Δp = {:g}", "direction": "{:g}°"}


def _load(data) -> xr.Dataset:
    if isinstance(data, xr.Dataset):
        return data
    path = Path(data)
    if not path.is_file():
        raise ValueError(f"no dispersion-figure file at {str(path)!r}; run "
                         "python -m studies.dispersion_figures --out DIR first")
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()


def _label(ds, value):
    varied = ds.attrs["varied"]
    v = np.degrees(value) if varied == "direction" else value
    return _LABEL.get(varied, varied + " = {:g}").format(round(float(v), 6))


def _unstable(ax, k, bad, every, style):
    """Markers at ω = 0 on the k axis for the unstable points (every ``every``-th one)."""
    idx = np.flatnonzero(np.asarray(bad).astype(bool))[::every]
    ax.plot(k[idx], np.zeros(idx.size), ls="none", ms=5, clip_on=False, **style)


def dispersion_figure(data, *, expect=None):
    """Draw one of Figs. 1–6 from a Dataset or a path written by the study.

    Parameters
    ----------
    data : xarray.Dataset or path
        A ``figN.nc`` written by ``python -m studies.dispersion_figures`` (or its Dataset).
    expect : int, optional
        Figure number the data must be (ValueError otherwise).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> fig = dispersion_figure(dispersion_example(3, nk=4))
    >>> [ax.get_title() for ax in fig.axes]
    ['paper (3.12)–(3.15)', 'full D(k), R linearised']
    """
    ds = _load(data)
    number = int(ds.attrs.get("figure", -1))
    if expect is not None and number != expect:
        raise ValueError(f"expected the data of Fig. {expect}, got Fig. {number}")
    k = ds.k.values
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.82, wspace=0.06)
    ymax = 0.0
    for i, case in enumerate(ds.case.values):
        sel = ds.isel(case=i)
        cs = float(sel.c_s)
        style = dict(color=_COLORS[i % 3], **_MARKERS[i % 3])
        every = max(1, k.size // 12)
        lab = _label(ds, case)
        # paper model
        w2 = sel.omega2_paper.values
        om = np.sqrt(np.clip(w2, 0, None)) / cs
        axes[0].plot(k, np.where(w2 >= 0, om, np.nan), "-", markevery=every, ms=5, label=lab,
                     **style)
        _unstable(axes[0], k, sel.unstable_paper.values, every, style)
        ymax = max(ymax, np.nanmax(om))
        # full model, both branches
        for b, ls in ((1, "-"), (0, "--")):
            w2 = sel.omega2_full_real.isel(branch=b).values
            bad = sel.unstable_full.isel(branch=b).values.astype(bool)
            om = np.sqrt(np.clip(w2, 0, None)) / cs
            axes[1].plot(k, np.where(bad, np.nan, om), ls, markevery=every, ms=5,
                         label=lab + (" (longitudinal)" if b == 1 else " (transverse)"), **style)
            _unstable(axes[1], k, bad, every, style)
            ymax = max(ymax, np.nanmax(om))
    for ax, title in zip(axes, ("paper (3.12)–(3.15)", "full D(k), R linearised")):
        ax.set_title(title)
        ax.set_xlabel("k  [1/Δp]")
        ax.set_xlim(0, np.pi)
        ax.set_ylim(0, 1.05 * ymax if ymax > 0 else 1)
        ax.axhline(0, color="k", lw=0.6)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel("ω / c_s  [1/Δp]")
    fig.suptitle(f"Monaghan (2000) Fig. {number}: {ds.attrs.get('caption', '')}\n"
                 "markers on the k axis: unstable (ω² < 0 or complex)", fontsize=9)
    return fig


def fig1(data):
    """Fig. 1, the reference dispersion relation (ρ̄ = 1.05ρ₀, ε = 0).

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> len(fig1(dispersion_example(1, nk=3)).axes)
    2
    """
    return dispersion_figure(data, expect=1)


def fig2(data):
    """Fig. 2, n = 2, 4, 6 at ρ̄ = 0.95ρ₀, ε = 0.2.

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> len(fig2(dispersion_example(2, nk=3)).axes[0].lines) > 0
    True
    """
    return dispersion_figure(data, expect=2)


def fig3(data):
    """Fig. 3, ρ̄/ρ₀ = 0.95, 1.0, 1.05 at n = 4, ε = 0.2.

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> [round(float(x), 4) for x in fig3(dispersion_example(3, nk=3)).axes[1].get_xlim()]
    [0.0, 3.1416]
    """
    return dispersion_figure(data, expect=3)


def fig4(data):
    """Fig. 4, ε = 0.10, 0.125, 0.15 at h = 1.5Δp.

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> fig4(dispersion_example(1, nk=3))
    Traceback (most recent call last):
    ...
    ValueError: expected the data of Fig. 4, got Fig. 1
    """
    return dispersion_figure(data, expect=4)


def fig5(data):
    """Fig. 5, propagation at 0°, 30°, 45° from the x axis.

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> fig5(dispersion_example(5, nk=3)).axes[0].get_legend().get_texts()[1].get_text()
    '30°'
    """
    return dispersion_figure(data, expect=5)


def fig6(data):
    """Fig. 6, h/Δp = 1.0, 1.25, 1.5.

    Examples
    --------
    >>> from figures._examples import dispersion_example
    >>> fig6(dispersion_example(6, nk=3)).axes[0].get_legend().get_texts()[0].get_text()
    'h/Δp = 1'
    """
    return dispersion_figure(data, expect=6)


def draw_all(folder, *, save=True):
    """Draw every ``figN.nc`` found in ``folder``; save ``figN.png`` beside it if ``save``.

    Returns ``{number: Figure}``.

    Examples
    --------
    >>> import tempfile
    >>> draw_all(tempfile.mkdtemp())
    {}
    """
    folder = Path(folder)
    out = {}
    for n, fn in enumerate((fig1, fig2, fig3, fig4, fig5, fig6), start=1):
        path = folder / f"fig{n}.nc"
        if path.is_file():
            fig = fn(path)
            if save:
                atomic_savefig(fig, folder / f"fig{n}.png")
            out[n] = fig
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print("usage: python -m figures.dispersion_figs DIR   (DIR from "
              "python -m studies.dispersion_figures --out DIR)")
        sys.exit(0 if len(sys.argv) == 2 else 2)
    figs = draw_all(sys.argv[1])
    print("wrote " + ", ".join(f"fig{n}.png" for n in figs) if figs else "no figN.nc found")
