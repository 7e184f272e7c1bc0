"""Figures 12–13 of Monaghan (2000) (the colliding rubber rings) drawn only from saved Datasets.

Each function takes a Dataset or a path to a ``rings`` run written by ``python -m
simulate rings`` / ``python -m studies.rings``; nothing is simulated.  Particles are
coloured by the largest principal stress σ₁ of σ = −P I + S (4.6) (tension > 0, in
ρ₀c₀²), computed here from the saved ``P`` and ``S``; lengths in cm, times in μs after
impact (1 cm/c₀ = 11.74 μs).

* :func:`fig12` — the rings at maximum compression, at the first fracture after it (the
  paper's "shortly after maximum compression", ε = 0) and at the end;
* :func:`fig13` — six moments: impact, 500 and 1000 μs after it (the paper's 13b, c)
  and three later ones as the rings bounce off and oscillate (13d–f);
* :func:`fragments_figure` — fragments of the more broken ring against time, one line
  per run, and the most fragments against ε;
* :func:`animation` — a GIF of two runs side by side (matplotlib's pillow writer).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402, F401 (the doctests use it)

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402, F401 (the doctests use it)

from ._io import load

__all__ = ["load", "sigma1", "fig12", "fig13", "fragments_figure", "caption", "animation"]

#: Colour scale of σ₁ (ρ₀c₀²): symmetric about 0, tension red.
SIGMA_LIM = 0.03


def sigma1(P, S):
    """Largest principal value of σ = −P I + S (2D), per particle.

    Examples
    --------
    >>> round(float(sigma1(np.array([0.01]), np.array([[[0.03, 0.0], [0.0, -0.03]]]))[0]), 12)
    0.02
    """
    a, d = S[..., 0, 0] - P, S[..., 1, 1] - P
    b = 0.5 * (S[..., 0, 1] + S[..., 1, 0])
    return 0.5 * (a + d) + np.hypot(0.5 * (a - d), b)


def caption(ds):
    """ε, rule, XSPH, rotation and resolution of a rings run.

    Examples
    --------
    >>> caption(xr.Dataset(attrs={"param_eps": 0.2, "param_stress_rule": "principal",
    ...                           "param_xsph": 0.5, "param_rotate": 0.0, "param_dp": 0.1}))
    'ε = 0.2, principal rule, XSPH 0.5, Δp = 0.1 cm'
    """
    a = ds.attrs
    s = (f"ε = {float(a['param_eps']):g}, {a['param_stress_rule']} rule, "
         f"XSPH {float(a['param_xsph']):g}, Δp = {float(a['param_dp']):g} cm")
    rot = float(a.get("param_rotate", 0.0))
    return s + (f", scene rotated {rot:g}°" if rot else "")


def _us(ds, t):
    return (t - float(ds.attrs["t_impact"])) * float(ds.attrs["time_unit_us"])


def _panel(ax, ds, k, norm, size):
    x = ds.x.values[k]
    s1 = sigma1(ds.P.values[k], ds.S.values[k])
    sc = ax.scatter(x[:, 0], x[:, 1], c=s1, s=size, cmap="coolwarm", norm=norm,
                    linewidths=0, rasterized=True)
    ax.set_aspect("equal")
    fr = ds.fragments.values[k]
    ax.set_title(f"{_us(ds, float(ds.time.values[k])):.0f} μs after impact, "
                 f"fragments {fr[0]}, {fr[1]}", fontsize=9)
    return sc


def _figure(ds, ks, ncols, labels=None):
    nrows = int(np.ceil(len(ks) / ncols))
    x = ds.x.values
    lo, hi = x.min(axis=(0, 1)), x.max(axis=(0, 1))
    w, h = hi - lo
    pw = 4.2
    ph = pw * h / w + 0.7
    fig, axes = plt.subplots(nrows, ncols, figsize=(pw * ncols + 1.4, ph * nrows + 0.9),
                             sharex=True, sharey=True, squeeze=False)
    norm = matplotlib.colors.Normalize(-SIGMA_LIM, SIGMA_LIM)
    size = 1.2 * (float(ds.attrs["param_dp"]) / 0.1) ** 2
    sc = None
    for n, (ax, k) in enumerate(zip(axes.flat, ks)):
        sc = _panel(ax, ds, k, norm, size)
        if labels:
            ax.set_title(f"({labels[n]}) " + ax.get_title(), fontsize=9)
        ax.set_xlim(lo[0] - 0.2, hi[0] + 0.2)
        ax.set_ylim(lo[1] - 0.2, hi[1] + 0.2)
    for ax in axes.flat[len(ks):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("x [cm]")
    for ax in axes[:, 0]:
        ax.set_ylabel("y [cm]")
    fig.subplots_adjust(left=0.07, right=0.86, bottom=0.09, top=0.86, wspace=0.08,
                        hspace=0.3)
    cax = fig.add_axes([0.885, 0.15, 0.018, 0.65])
    cb = fig.colorbar(sc, cax=cax, extend="both")
    cb.set_label("σ₁ [ρ₀c₀²]")
    return fig


def fig12(ds):
    """Maximum compression (the largest E_el), the first snapshot after it with a ring
    in pieces (the paper's "shortly after maximum compression" for ε = 0; if none, the
    next snapshot) and the end of the run.

    Examples
    --------
    >>> from figures._examples import rings_example
    >>> fig = fig12(rings_example())
    >>> len(fig.axes)          # three panels and the colour bar
    4
    """
    ds = load(ds)
    t = ds.time.values
    t_mc = float(ds.attrs["t_max_compression"])
    if not np.isfinite(t_mc):              # the run ended before maximum compression
        names = {0: "start", t.size // 2: "middle",
                 t.size - 1: "end: maximum compression not reached"}
        ks = sorted(names)
        fig = _figure(ds, ks, 3, labels=[names[k] for k in ks])
    else:
        k0 = int(np.argmin(np.abs(t - t_mc)))
        broken = np.flatnonzero((ds.fragments.values.max(axis=1) > 1) &
                                (np.arange(t.size) > k0))
        k1 = int(broken[0]) if broken.size else min(k0 + 1, t.size - 1)
        fig = _figure(ds, [k0, k1, t.size - 1], 3,
                      labels=["maximum compression", "first fracture" if broken.size
                              else "after it", "end"])
    fig.suptitle(f"Fig. 12 analogue; {caption(ds)}; colour: largest principal stress "
                 f"(tension > 0)", fontsize=9)
    return fig


def fig13(ds):
    """Six moments: impact, 500 and 1000 μs after it, and three later ones to the end
    (those after the run's end are left out, not drawn as copies of its last snapshot).

    Examples
    --------
    >>> from figures._examples import rings_example
    >>> fig = fig13(rings_example())      # ends at t = 14 cm/c0, before 500 μs after impact
    >>> [ax.get_title().split(")")[0] for ax in fig.axes if ax.get_visible()][:2]
    ['(a: impact', '(b: end of the run']
    """
    ds = load(ds)
    t = ds.time.values
    ti, us = float(ds.attrs["t_impact"]), float(ds.attrs["time_unit_us"])
    t5, t10 = ti + 500 / us, ti + 1000 / us
    later = list(np.linspace(t10, t[-1], 4)[1:]) if t[-1] > t10 else [t[-1]]
    wanted = [ti, t5, t10] + later
    names = ["impact", "500 μs after impact", "1000 μs after impact"] + (
        ["rebound"] * 3 if t[-1] > t10 else ["end of the run"])
    # moments the run did not reach are left out (not drawn as copies of its last snapshot)
    ks, labels = [], []
    for w, name in zip(wanted, names):
        k = int(np.argmin(np.abs(t - w)))
        if w <= t[-1] + 1e-9 and k not in ks:
            ks.append(k)
            labels.append(f"{'abcdef'[len(ks) - 1]}: {name}")
    if not ks:
        ks, labels = [t.size - 1], ["a: end of the run (before impact)"]
    fig = _figure(ds, ks, 3, labels=labels)
    missing = "" if len(ks) == 6 else (f"; {6 - len(ks)} of the paper's six moments are after "
                                       f"this run's end")
    fig.suptitle(f"Fig. 13 analogue: impact, 500 and 1000 μs after it, rebound{missing}; "
                 f"{caption(ds)}; colour: largest principal stress (tension > 0)",
                 fontsize=9)
    return fig


def fragments_figure(paths):
    """Left: fragments of the more broken ring against time after impact (XSPH runs, one
    line per ε and rule); right: the most fragments over the run against ε, per rule and
    XSPH.

    Examples
    --------
    >>> from figures._examples import rings_example
    >>> fig = fragments_figure([rings_example()])
    >>> fig.axes[0].get_xlabel()
    'time after impact [μs]'
    """
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12.0, 4.4), width_ratios=[1.6, 1])
    runs = [load(p) for p in paths]
    eps_all = sorted({float(d.attrs["param_eps"]) for d in runs})
    cmap = plt.get_cmap("viridis")
    colour = {e: cmap(i / max(len(eps_all) - 1, 1)) for i, e in enumerate(eps_all)}
    dps = sorted({float(d.attrs["param_dp"]) for d in runs}, reverse=True)
    # several resolutions (the study's resolution set): each named, finer ones thinner
    res = (lambda dp: f", Δp {dp:g} cm") if len(dps) > 1 else (lambda dp: "")
    width = {dp: 1.5 / (1 + i) for i, dp in enumerate(dps)}
    summary = {}
    for ds in runs:
        a = ds.attrs
        e, rule, xs = float(a["param_eps"]), a["param_stress_rule"], float(a["param_xsph"])
        dp = float(a["param_dp"])
        fr = ds.fragments.values.max(axis=1)
        summary.setdefault((rule, xs, dp), []).append((e, int(fr.max())))
        if xs > 0:
            ax.plot(_us(ds, ds.time.values), fr + (0.04 if rule == "principal" else 0.0),
                    "-" if rule == "component" else "--", color=colour[e], lw=width[dp],
                    label=f"ε = {e:g}, {rule}{res(dp)}")
    ax.set_xlabel("time after impact [μs]")
    ax.set_ylabel("fragments of the more broken ring (dimensionless)")
    ax.legend(fontsize=6, ncol=2)
    rules = {d.attrs["param_stress_rule"] for d in runs}
    ax.set_title("XSPH 0.5; solid: component rule, dashed: principal (offset 0.04)"
                 if len(rules) > 1 else f"XSPH 0.5, {rules.pop()} rule"
                 + ("; finer Δp thinner" if len(dps) > 1 else ""), fontsize=9)
    for (rule, xs, dp), pts in sorted(summary.items()):
        pts.sort()
        ax2.plot([p[0] for p in pts], [p[1] for p in pts],
                 ("o-" if rule == "component" else "s--"), alpha=1.0 if xs > 0 else 0.5,
                 lw=width[dp], label=f"{rule}, XSPH {xs:g}{res(dp)}")
    ax2.set_xlabel("ε (dimensionless)")
    ax2.set_ylabel("most fragments of a ring (dimensionless)")
    ax2.legend(fontsize=7)
    ax2.set_title("1 = no fracture", fontsize=9)
    fig.tight_layout()
    return fig


def animation(ds_a, ds_b, path, *, every=1, fps=8):
    """GIF of two runs side by side (e.g. ε = 0 and ε = 0.2), one frame per saved snapshot
    (``every``-th), written with matplotlib's pillow writer to ``path``; returns the path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from figures._examples import rings_example
    >>> p = animation(rings_example(), rings_example(), pathlib.Path(tempfile.mkdtemp()) / "a.gif",
    ...               every=4)
    >>> p.stat().st_size > 0
    True
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    a, b = load(ds_a), load(ds_b)
    n = min(a.sizes["time"], b.sizes["time"])
    frames = list(range(0, n, every))
    lo = np.minimum(a.x.values.min(axis=(0, 1)), b.x.values.min(axis=(0, 1)))
    hi = np.maximum(a.x.values.max(axis=(0, 1)), b.x.values.max(axis=(0, 1)))
    w, h = hi - lo
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 10.0 * 0.5 * h / w + 1.2), sharey=True)
    fig.subplots_adjust(left=0.07, right=0.88, bottom=0.1, top=0.85, wspace=0.05)
    norm = matplotlib.colors.Normalize(-SIGMA_LIM, SIGMA_LIM)
    size = 0.8 * (float(a.attrs["param_dp"]) / 0.1) ** 2
    scs = []
    for ax, ds in zip(axes, (a, b)):
        sc = ax.scatter(ds.x.values[0][:, 0], ds.x.values[0][:, 1],
                        c=sigma1(ds.P.values[0], ds.S.values[0]), s=size, cmap="coolwarm",
                        norm=norm, linewidths=0)
        ax.set_xlim(lo[0] - 0.2, hi[0] + 0.2)
        ax.set_ylim(lo[1] - 0.2, hi[1] + 0.2)
        ax.set_aspect("equal")
        ax.set_xlabel("x [cm]")
        scs.append(sc)
    axes[0].set_ylabel("y [cm]")
    cb = fig.colorbar(scs[-1], cax=fig.add_axes([0.9, 0.2, 0.015, 0.55]), extend="both")
    cb.set_label("σ₁ [ρ₀c₀²]")

    def draw(k):
        for ax, sc, ds in zip(axes, scs, (a, b)):
            sc.set_offsets(ds.x.values[k])
            sc.set_array(sigma1(ds.P.values[k], ds.S.values[k]))
            ax.set_title(f"{caption(ds)}\n{_us(ds, float(ds.time.values[k])):.0f} μs after "
                         f"impact, fragments {', '.join(map(str, ds.fragments.values[k]))}",
                         fontsize=8)
        return scs

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)

    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=fps))
    tmp.replace(path)
    plt.close(fig)
    return path
