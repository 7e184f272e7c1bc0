"""Work–precision figures drawn from the saved ``speed_vs_error.nc`` (figures only read files).

One figure per problem, log–log, error against wall time, the default settings marked
with a star: :func:`draw_expansion` ((a) dt series per integrator at h/Δp = 2, (b) Δp
series at fixed h), :func:`draw_lattice` (ω² error per integrator over steps per
period), :func:`draw_dispersion` (ε_c error of the critical-ε map, one line per
``refine_iters`` over ``k_points``); :func:`draw_all` saves the three.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ._io import load as _open
from ._io import save

__all__ = ["draw_all", "draw_dispersion", "draw_expansion", "draw_lattice", "example"]

_COLOURS = {"leapfrog": "tab:blue", "leapfrog1": "tab:green", "midpoint": "tab:red"}
_MARKERS = {"leapfrog": "o", "leapfrog1": "s", "midpoint": "^"}
#: Errors below this (exact to round-off) are drawn at it.
FLOOR = 1e-12
_TIME = "wall time [s]"


def _rows(ds, problem, **eq):
    m = ds.problem.values == problem
    for k, v in eq.items():
        m &= ds[k].values == v
    return np.flatnonzero(m)


def _order(ds, name):
    v = ds.attrs.get(f"order_{name}")
    return "" if v is None or not np.isfinite(v) else f", order {v:.2f}"


def _star(ax, ds, s, label):
    if s.size:
        ax.plot(ds.wall_time.values[s], np.maximum(ds.error.values[s], FLOOR), "*", ms=16,
                color="gold", mec="k", zorder=5, label=label)


def _series(ax, ds, problem, by="integrator", annotate="dt", fmt="{:g}"):
    for i in [x for x in _COLOURS if x in set(ds.integrator.values[_rows(ds, problem)])]:
        s = _rows(ds, problem, integrator=i, default=0)
        if not s.size:
            continue
        s = s[np.argsort(-ds.dt.values[s])]                  # coarse to fine
        x, y = ds.wall_time.values[s], np.maximum(ds.error.values[s], FLOOR)
        ax.plot(x, y, marker=_MARKERS[i], color=_COLOURS[i],
                label=f"{i}{_order(ds, f'{problem}_{i}')}")
        for k in (0, -1):
            ax.annotate(f"{annotate} {fmt.format(float(ds[annotate].values[s[k]]))}",
                        (x[k], y[k]), textcoords="offset points", xytext=(4, 4), fontsize=7,
                        color=_COLOURS[i])


def _tidy(ax, loc="best"):
    ax.grid(True, which="both", alpha=0.3)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if ax.get_lines():
        ax.legend(fontsize=7, loc=loc, framealpha=0.7)


def draw_expansion(path):
    """(a) Central-density error against wall time of the 1D expansion's dt series (one
    line per integrator, the fitted dt order in the legend), (b) the Δp series at fixed h;
    the scene's default settings as a star in each.

    Examples
    --------
    >>> fig = draw_expansion(example())
    >>> [len(ax.get_lines()) for ax in fig.axes]
    [2, 2]
    """
    ds = _open(path)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    _series(a, ds, "expansion_dt")
    _star(a, ds, _rows(ds, "expansion_dt", default=1),
          "scene default (Δp 0.1, h/Δp 1.5, CFL 0.2, leapfrog)")
    a.set_title("(a) time error alone: h/Δp = 2, dt halved", fontsize=10)
    s = _rows(ds, "expansion_dp", default=0)
    if s.size:
        s = s[np.argsort(-ds.dp.values[s])]                  # coarse to fine
        x, y = ds.wall_time.values[s], np.maximum(ds.error.values[s], FLOOR)
        b.plot(x, y, "o-", color="tab:purple",
               label=f"leapfrog, dt = {float(ds.dt.values[s[0]]):g}{_order(ds, 'expansion_dp')}")
        for k in range(s.size):
            b.annotate(f"Δp {float(ds.dp.values[s[k]]):.3g}", (x[k], y[k]),
                       textcoords="offset points", xytext=(4, 4), fontsize=7)
    _star(b, ds, _rows(ds, "expansion_dp", default=1),
          "scene default (Δp 0.1, CFL 0.2, leapfrog)")
    b.set_title("(b) space error: Δp → 0 at fixed h = 0.15", fontsize=10)
    t_dt = ds.t_end.values[_rows(ds, "expansion_dt")]
    t_dp = ds.t_end.values[_rows(ds, "expansion_dp")]
    for ax, t in ((a, t_dt), (b, t_dp)):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(_TIME)
        tt = f" at t = {t[0]:g}" if t.size else ""
        ax.set_ylabel(f"max |ρ/ρ_exact − 1|, |x| < x_w{tt} (dimensionless)", fontsize=9)
        _tidy(ax)
    win = ""
    if "window" in ds:
        wa, wb = (ds.window.values[_rows(ds, p)] for p in ("expansion_dt", "expansion_dp"))
        win = "; x_w = " + ", ".join(f"{w[0]:g} in ({n})" for w, n in ((wa, "a"), (wb, "b"))
                                      if w.size)
    fig.suptitle("1D expansion against the exact solution (4.2)–(4.4): error against cost "
                 f"(one thread{win})", fontsize=11)
    return fig


def draw_lattice(path):
    """Relative error of the measured ω² of a lattice mode against the engine, against
    wall time, one line per integrator over steps per period; default star.

    Examples
    --------
    >>> fig = draw_lattice(example())
    >>> len(fig.axes[0].get_lines())
    2
    """
    ds = _open(path)
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    _series(ax, ds, "lattice", annotate="steps_per_period", fmt="{:.0f}")
    for t in ax.texts:
        t.set_text(t.get_text().replace("steps_per_period", "steps/period"))
    _star(ax, ds, _rows(ds, "lattice", default=1),
          "scene default (200 steps/period, leapfrog)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(_TIME)
    ax.set_ylabel("|ω²_measured / ω²_engine − 1| (dimensionless)")
    _tidy(ax)
    ax.set_title("Square-lattice mode k = π/2 along x (h/Δp 1.3, ε 0.2, ρ̄ 0.95, 64 "
                 "particles): ω² error against cost", fontsize=9)
    return fig


def draw_dispersion(path):
    """ε_c error of the critical-ε map against its wall time, one line per
    ``refine_iters`` over ``k_points``; the engine's default (64, 20) as a star.

    Examples
    --------
    >>> fig = draw_dispersion(example())
    >>> len(fig.axes[0].get_lines())          # two refine_iters series and the floor
    3
    """
    ds = _open(path)
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    d = _rows(ds, "dispersion", reference=0)
    cmap = plt.get_cmap("viridis")
    refs = np.unique(ds.refine_iters.values[d])
    for n, ri in enumerate(refs):
        s = d[ds.refine_iters.values[d] == ri]
        s = s[np.argsort(ds.k_points.values[s])]
        x, y = ds.wall_time.values[s], np.maximum(ds.error.values[s], FLOOR)
        lab = f"refine_iters {int(ri)}" + (_order(ds, "dispersion_k_points") if ri == 0
                                           else "")
        col = cmap(n / max(1, refs.size - 1) * 0.85)
        ax.plot(x, y, "o-", color=col, label=lab)
        if "error_median" in ds:
            ax.plot(x, np.maximum(ds.error_median.values[s], FLOOR), "--", color=col, lw=0.8,
                    label="median over the map" if n == refs.size - 1 else None)
        for k in range(s.size):
            ax.annotate(f"{int(ds.k_points.values[s[k]])}", (x[k], y[k]), fontsize=7,
                        textcoords="offset points", xytext=(3, 3), color=col)
    _star(ax, ds, d[ds.default.values[d] == 1], "engine default (k_points 64, refine 20)")
    if np.any(ds.error.values[d] < FLOOR):
        ax.axhline(FLOOR, color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(_TIME)
    ax.set_ylabel("max (solid), median (dashed) |ε_c − ε_c,ref| over the map "
                  "(dimensionless)", fontsize=8)
    _tidy(ax)
    ref = _rows(ds, "dispersion", reference=1)
    rtxt = (f"reference k_points {int(ds.k_points.values[ref[0]])}, refine "
            f"{int(ds.refine_iters.values[ref[0]])}") if ref.size else "no reference"
    nk = ds.sizes.get("kernel", 0) * ds.sizes.get("h_over_dp_map", 0)
    ax.set_title(f"Whole-zone critical ε (longitudinal branch), {nk} map points; numbers: "
                 f"k_points;\n{rtxt}; lines in order of k_points",
                 fontsize=9)
    return fig


def draw_all(path, out):
    """Draw the three figures of ``path`` into folder ``out`` (atomically); return the paths."""
    out = Path(out)
    ds = _open(path)
    done = []
    for name, fn, probs in (("expansion", draw_expansion, ("expansion_dt", "expansion_dp")),
                            ("lattice", draw_lattice, ("lattice",)),
                            ("dispersion", draw_dispersion, ("dispersion",))):
        if not any(p in set(ds.problem.values) for p in probs):
            continue
        fig = fn(ds)
        done.append(save(fig, out / f"speed_vs_error_{name}.png"))
    return done


def example() -> xr.Dataset:
    """A stand-in for ``speed_vs_error.nc``: two runs of each problem (the doctests' data)."""
    prob = np.array(["expansion_dt"] * 2 + ["expansion_dp"] * 2 + ["lattice"] * 2
                    + ["dispersion"] * 3)
    nan = np.nan
    data = {
        "problem": ("run", prob),
        "integrator": ("run", np.array(["leapfrog"] * 6 + [""] * 3)),
        "default": ("run", np.array([0, 1, 0, 1, 0, 1, 0, 0, 0])),
        "reference": ("run", np.array([0] * 8 + [1])),
        "wall_time": ("run", np.array([0.1, 0.2, 0.3, 0.1, 0.05, 0.3, 0.5, 0.9, 5.0]),
                      {"units": "s"}),
        "error": ("run", np.array([1e-4, 1e-2, 1e-3, 1e-2, 5e-3, 1e-4, 1e-2, 0.0, 0.0])),
        "dt": ("run", np.array([0.02, 0.03, 0.005, 0.03, 0.1, 0.02, nan, nan, nan])),
        "dp": ("run", np.array([0.075, 0.1, 0.06, 0.1, nan, nan, nan, nan, nan])),
        "t_end": ("run", np.array([2.0, 2.0, 1.0, 1.0, nan, nan, nan, nan, nan])),
        "steps_per_period": ("run", np.array([-1, -1, -1, -1, 25, 200, -1, -1, -1])),
        "k_points": ("run", np.array([-1] * 6 + [8, 64, 256])),
        "refine_iters": ("run", np.array([-1] * 6 + [0, 20, 40])),
    }
    return xr.Dataset(data, coords={"run": np.arange(prob.size)},
                      attrs={"order_expansion_dt_leapfrog": 2.0})
