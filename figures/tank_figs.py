"""The sinking box (Monaghan 2000 sec. 5, Fig. 14) drawn only from saved Datasets.

Each function takes :class:`xarray.Dataset` objects or paths to ``.nc`` files written by
``simulate.run("sinking_box", ...)`` / ``studies.sinking_box`` (SI units) and returns a
matplotlib Figure (Agg backend), or writes a GIF; nothing is computed beyond what the
files hold.

* :func:`fig14` — fluid velocity vectors at t = 0.28 s for ε = 0 and ε = 0.2 side by
  side, the box and the walls drawn, with a scale arrow (m/s);
* :func:`trajectories` — the box bottom against time for both ε at each resolution, and
  the ε = 0.2 − ε = 0 difference;
* :func:`animation` — particles coloured by speed over the run (pillow writer).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402, F401 (the doctests use it)

from ._io import load

__all__ = ["load", "fig14", "trajectories", "animation", "caption"]

_KIND = {"fluid": 0, "wall": 1, "box": 2, "lost": 3}


def _kind(ds, k):
    return ds.kind.values[k] if "time" in ds.kind.dims else ds.kind.values


def caption(ds):
    """The run's parameters a reader needs (from the attrs).

    Examples
    --------
    >>> ds = xr.Dataset(attrs={"param_eps": 0.2, "param_n": 4.0, "dp": 0.01,
    ...                        "param_alpha": 0.05, "param_c0": 20.0, "param_box_mass": 20.0})
    >>> caption(ds)
    'eps = 0.2, n = 4, dp = 0.01 m, alpha = 0.05, c0 = 20 m/s, box 20 kg/m'
    """
    a = ds.attrs
    return (f"eps = {a['param_eps']:g}, n = {a['param_n']:g}, dp = {a['dp']:g} m, "
            f"alpha = {a['param_alpha']:g}, c0 = {a['param_c0']:g} m/s, "
            f"box {a['param_box_mass']:g} kg/m")


def _panel(ax, ds, t, scale, stride=1):
    k = int(np.argmin(np.abs(ds.time.values - t)))
    kind = _kind(ds, k)
    x, v = ds.x.values[k], ds.v.values[k]
    fl = np.flatnonzero(kind == _KIND["fluid"])[::stride]
    q = ax.quiver(x[fl, 0], x[fl, 1], v[fl, 0], v[fl, 1], np.hypot(v[fl, 0], v[fl, 1]),
                  cmap="viridis", angles="xy", scale_units="xy", scale=scale, width=0.0025,
                  clim=(0, None))
    for name, style in (("wall", dict(c="0.3", s=2)), ("box", dict(c="C3", s=3)),
                        ("lost", dict(c="m", s=8, marker="x"))):
        sel = kind == _KIND[name]
        if np.any(sel):
            ax.scatter(x[sel, 0], x[sel, 1], **style)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{caption(ds)}\nt = {ds.time.values[k]:.3f} s, box bottom "
                 f"{float(ds.box_bottom.values[k]):.3f} m, P_min "
                 f"{float(ds.p_min.values[k]):.0f} Pa", fontsize=8)
    return q


def fig14(ds0, ds2, t=0.28, *, ymax=None, arrow=1.0):
    """Velocity vectors of the fluid at time ``t`` for the two runs (ε = 0 left, ε = 0.2
    right), the scale arrow ``arrow`` m/s; the full tank, y up to the highest particle."""
    ds0, ds2 = load(ds0), load(ds2)
    L = float(ds0.attrs["param_tank_length"])
    top = ymax or 1.05 * max(float(np.nanmax(ds.surface.values)) for ds in (ds0, ds2))
    top = max(top, float(ds0.attrs["box_y0"]) + float(ds0.attrs["param_box_height"]))
    fig, axes = plt.subplots(2, 1, figsize=(10, 1.4 + 2 * 8.6 * top / L), sharex=True,
                             constrained_layout=True)
    scale = arrow / (0.06 * L)            # the arrow is 6 % of the tank length long
    stride = max(1, int(ds0.attrs["n_fluid"]) // 2500)      # at most ~2500 arrows
    for ax, ds in zip(axes, (ds0, ds2)):
        q = _panel(ax, ds, t, scale, stride)
        ax.set_xlim(-0.02 * L, 1.02 * L)
        ax.set_ylim(-0.02 * L, top)
        ax.quiverkey(q, 0.85, 0.9, arrow, f"{arrow:g} m/s", labelpos="E", coordinates="axes")
    axes[0].set_xlabel("")
    fig.suptitle("Fig. 14: box sinking into a tank, fluid velocity (colour: speed, m/s)"
                 + (f", every {stride}nd particle" if stride == 2 else
                    f", every {stride}th particle" if stride > 2 else ""), fontsize=10)
    fig.colorbar(q, ax=list(axes), shrink=0.6, label="speed (m/s)")
    return fig


def trajectories(runs):
    """``runs`` = {dp: (ds or path ε = 0, ds or path ε = 0.2)}: box bottom against time and
    the difference ε = 0.2 − ε = 0."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for c, (dp, (f0, f2)) in enumerate(sorted(runs.items(), reverse=True)):
        d0, d2 = load(f0), load(f2)
        a1.plot(d0.step_time, d0.box_y - 0.5 * d0.attrs["param_box_height"], f"C{c}-",
                label=f"dp = {dp:g} m, eps = 0")
        a1.plot(d2.step_time, d2.box_y - 0.5 * d2.attrs["param_box_height"], f"C{c}--",
                label=f"dp = {dp:g} m, eps = 0.2")
        n = min(d0.sizes["time"], d2.sizes["time"])
        a2.plot(d0.time[:n], 1e3 * (d2.box_bottom.values[:n] - d0.box_bottom.values[:n]),
                f"C{c}o-", ms=3, label=f"dp = {dp:g} m")
    a1.axvline(0.28, c="0.6", lw=0.8)
    a1.axhline(0.1, c="0.6", lw=0.8)
    a1.plot([0.0, 0.28], [0.2, 0.1], "kx", label="paper: 0.2 m at 0, 0.1 m at 0.28 s")
    a1.set_xlabel("t (s)")
    a1.set_ylabel("box bottom above the floor (m)")
    a1.legend(fontsize=7)
    a2.set_xlabel("t (s)")
    a2.set_ylabel("box bottom, eps 0.2 minus eps 0 (mm)")
    a2.axhline(0, c="0.6", lw=0.8)
    a2.legend(fontsize=7)
    fig.tight_layout()
    return fig


def animation(ds, path, *, fps=10):
    """GIF of the particles coloured by speed (fluid), box and walls, every snapshot."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    ds = load(ds)
    L = float(ds.attrs["param_tank_length"])
    top = float(ds.attrs["param_wall_height"])
    fig, ax = plt.subplots(figsize=(8, 0.8 + 8 * top / L))
    vmax = float(np.nanmax(np.hypot(ds.v.values[..., 0], ds.v.values[..., 1])))

    def draw(k):
        ax.clear()
        kind = _kind(ds, k)
        x, v = ds.x.values[k], ds.v.values[k]
        fl = kind == _KIND["fluid"]
        ax.scatter(x[fl, 0], x[fl, 1], c=np.hypot(v[fl, 0], v[fl, 1]), s=2, vmin=0,
                   vmax=vmax, cmap="viridis")
        ax.scatter(x[kind == 1, 0], x[kind == 1, 1], c="0.3", s=1)
        ax.scatter(x[kind == 2, 0], x[kind == 2, 1], c="C3", s=2)
        ax.set_xlim(-0.02 * L, 1.02 * L)
        ax.set_ylim(-0.02 * L, top)
        ax.set_aspect("equal")
        ax.set_title(f"{caption(ds)}   t = {ds.time.values[k]:.2f} s (colour: speed, 0 to "
                     f"{vmax:.2f} m/s)", fontsize=8)

    anim = FuncAnimation(fig, draw, frames=ds.sizes["time"])
    tmp = str(path) + ".tmp.gif"
    anim.save(tmp, writer=PillowWriter(fps=fps))
    plt.close(fig)
    import os
    os.replace(tmp, path)
