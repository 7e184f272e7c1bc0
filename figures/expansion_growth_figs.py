"""Figures of ``studies.expansion_growth`` drawn only from its saved ``expansion_growth.nc``.

* :func:`fig_rates` — growth rate of the fastest mode against time: the engine's
  frozen-state prediction (lines) and the Fourier measurement (markers; filled where
  compared), one colour per run (h mode, ε);
* :func:`fig_onset` — onset time (central density 10 % off) against the seed size, with
  the linear-growth prediction;
* :func:`fig_remedies` — |ρ_c/ρ_exact − 1| against time for each remedy, and the worst
  departure to t = 5 against ε (variable h) beside the engine's ε_c along the path.

Every caption names the seed, the viscosity and the h mode of the runs it shows.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402, F401 (the doctests use it)

from ._io import fmt, save
from ._io import load as _open

__all__ = ["draw_all", "fig_onset", "fig_rates", "fig_remedies", "run_caption"]


def run_caption(ds, i):
    """Seed, viscosity, h mode and Δp of f of run ``i``.

    Examples
    --------
    >>> ds = xr.Dataset({"seed": ("run", [1e-8]), "alpha": ("run", [0.0]),
    ...                  "h_mode": ("run", ["variable"]), "density": ("run", ["continuity"]),
    ...                  "dp_follows_h": ("run", [1]), "eps": ("run", [0.2])})
    >>> run_caption(ds, 0)
    'ε = 0.2, seed 1e-08 Δp, α = 0 (no viscosity), h mode variable (continuity), Δp of f follows h'
    """
    mode = str(ds.h_mode.values[i])
    alpha = float(ds.alpha.values[i])
    dp = "" if mode == "fixed" else (", Δp of f follows h" if int(ds.dp_follows_h.values[i])
                                     else ", Δp of f fixed at Δp₀")
    return (f"ε = {float(ds.eps.values[i]):g}, seed {float(ds.seed.values[i]):g} Δp, "
            f"α = {alpha:g}" + (" (no viscosity)" if alpha == 0 else "")
            + f", h mode {mode} ({ds.density.values[i]}){dp}")


def fig_rates(data):
    """Predicted against measured growth rate of the fastest mode (the ``rate`` runs)."""
    ds = _open(data)
    fig, ax = plt.subplots(figsize=(8.6, 5.4))
    t = ds.time.values
    for j, i in enumerate(ds.rate_run.values):
        c = f"C{j % 10}"
        pred = ds.rate_predicted.values[j]
        meas = ds.rate_measured.values[j]
        cmp = ds.compared.values[j].astype(bool)
        ax.plot(t, pred, "-", color=c, lw=1.2, label=str(ds.label.values[i]))
        ax.plot(t[~cmp], meas[~cmp], "o", color=c, ms=3, mfc="none", alpha=0.5)
        ax.plot(t[cmp], meas[cmp], "o", color=c, ms=4)
    lo, hi = (float(v) for v in np.atleast_1d(ds.attrs.get("rate_window", (1.5, 4.5))))
    ax.axvspan(lo, hi, color="0.9", zorder=0)
    ax.set_xlabel("t (scene time units)")
    ax.set_ylabel("growth rate of the fastest mode (1/time)")
    ax.set_ylim(bottom=-0.5)
    err = ds.attrs.get("rate_reference_case_max_rel_error", np.nan)
    seeds = sorted({float(s) for s in ds.seed.values[ds.rate_run.values]})
    alphas = sorted({float(a) for a in ds.alpha.values[ds.rate_run.values]})
    ax.set_title("1D expansion: lines = engine at the run's frozen state, dots = Fourier "
                 "measurement (filled: compared)\n"
                 f"seed {', '.join(f'{s:g}' for s in seeds)} Δp, α = "
                 f"{', '.join(f'{a:g}' for a in alphas)} (no viscosity), h mode per curve; "
                 f"variable h, ε = 0.2: max |meas/pred − 1| = {fmt(err, '.3f')} in t ∈ [{lo:g}, {hi:g}]",
                 fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def fig_onset(data):
    """Onset time against seed size (``seed`` runs) and the linear prediction."""
    ds = _open(data)
    sel = np.flatnonzero(ds.group.values == "seed")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    s = ds.seed.values[sel]
    pos = s > 0
    ax.semilogx(s[pos], ds.onset.values[sel][pos], "o", label="measured")
    ax.semilogx(s[pos], ds.onset_predicted.values[sel][pos], "x-", lw=0.8,
                label="linear growth, engine's rate on the exact path")
    for i in sel[~pos]:
        ax.text(0.02, 0.04, f"seed 0: {'no onset' if not np.isfinite(ds.onset.values[i]) else ds.onset.values[i]} "
                f"by t = {ds.t_stop.values[i]:g}", transform=ax.transAxes, fontsize=8)
    ax.set_xlabel("seed (random displacement, units of Δp)")
    ax.set_ylabel("onset: first t with ρ_c 10 % off (4.3)")
    i0 = sel[0] if sel.size else 0
    ax.set_title("1D expansion: onset against seed size\n" + run_caption(ds, i0).split(
        ", seed")[0] + "," + run_caption(ds, i0).split("Δp,", 1)[-1], fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_remedies(data):
    """Central-density departure per remedy, and against ε with the engine's ε_c."""
    ds = _open(data)
    rem = np.flatnonzero(ds.group.values == "remedy")
    scan = [i for i in rem if str(ds.h_mode.values[i]) == "variable"
            and int(ds.dp_follows_h.values[i]) and float(ds.alpha.values[i]) == 0]
    others = [i for i in rem if i not in scan or float(ds.eps.values[i]) == 0.2]
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    for j, i in enumerate(others):
        a.semilogy(ds.t_dev.values, ds.rho_dev.values[i], color=f"C{j}", lw=1.1,
                   label=f"{ds.label.values[i]} ({ds.status.values[i]})")
    a.axhline(0.05, color="k", ls="--", lw=0.8, label="5 %")
    a.set_ylim(1e-6, 1e2)
    a.set_xlabel("t")
    a.set_ylabel("|ρ_c/ρ_exact − 1|")
    a.set_title("(a) remedies at ε = 0.2, seed "
                f"{float(ds.seed.values[rem[0]]) if rem.size else 0:g} Δp; α = 0 unless "
                "labelled", fontsize=8)
    a.legend(fontsize=7)
    e = ds.eps.values[scan]
    o = np.argsort(e)
    b.semilogy(e[o], ds.rho_err.values[scan][o], "o-", label="measured, max over t ≤ 5")
    b.axhline(0.05, color="k", ls="--", lw=0.8, label="5 %")
    ec = ds.attrs.get("eps_crit_path_variable", np.nan)
    b.axvline(ec, color="C3", lw=1, label=f"engine ε_c along the path {fmt(ec, '.3f', 'not computed')}")
    meas = ds.attrs.get("eps_holds_measured", np.nan)
    b.set_xlabel("ε")
    b.set_ylabel("max |ρ_c/ρ_exact − 1|, t ≤ 5")
    b.set_title(f"(b) variable h, Δp of f follows h, α = 0, seed "
                f"{float(ds.seed.values[scan[0]]) if scan else 0:g} Δp: holds from ε = "
                f"{fmt(meas, 'g', 'none of the ε run')}", fontsize=8)
    b.legend(fontsize=7)
    fig.tight_layout()
    return fig


def draw_all(data, folder):
    """Write the three figures to ``folder`` (atomically); returns their paths."""
    folder = Path(folder)
    ds = _open(data)
    out = []
    for fn, name in ((fig_rates, "expansion_growth_rates.png"),
                     (fig_onset, "expansion_growth_onset.png"),
                     (fig_remedies, "expansion_growth_remedies.png")):
        if fn is fig_rates and "rate_run" not in ds.coords:
            continue
        fig = fn(ds)
        out.append(save(fig, folder / name))
    return out
