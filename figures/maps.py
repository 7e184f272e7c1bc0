"""Stability-map figures and the critical-ε answer table, drawn from the saved Datasets.

``stability_map(nc_path, fig_path)`` draws, per lattice (rows) and ρ̄/ρ₀ (columns), the
ε for which each polarisation is stable at every k of the Brillouin zone against h/Δp;
``answer_rows(ds)`` formats the practitioner's table and ``answer_table(nc_path,
fig_path)`` draws it as an image.  (``limits_figure`` and ``optimal_n_figure`` draw the
other studies' data: see :mod:`figures.limits_figs`.)  Figures only read files.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402, F401 (the doctests use it)

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ._io import load as _open
from ._io import param as _param
from ._io import save as _save

__all__ = ["stability_map", "answer_rows", "answer_table", "answer_markdown", "fmt_set",
           "UNWITNESSED", "UNWITNESSED_NOTE"]


#: The mark of an end without a witness, and what it means (printed under every table
#: and answer that shows one).
UNWITNESSED = "?"
UNWITNESSED_NOTE = ("?: an end without a witness — no wavevector was found unstable just "
                    "beyond it, so it is not proven to the search's 1e-4 tolerance")


def fmt_set(starts, ends, *, digits=4, witnessed=None):
    """A stable ε set in words: "[0.0185, 0.0199] ∪ [0.0393, 2.336]", "[0.2, ∞)", or
    "never stable" when it is empty.  ``witnessed`` (intervals × (start, end), the
    Dataset's ``end_witnessed``): an end flagged 0 is marked :data:`UNWITNESSED`.

    Examples
    --------
    >>> fmt_set([0.1, 0.5, np.nan], [0.3, np.inf, np.nan])
    '[0.1, 0.3] ∪ [0.5, ∞)'
    >>> fmt_set([0.1], [0.3], witnessed=[[1, 0]])
    '[0.1, 0.3?]'
    >>> fmt_set([np.nan], [np.nan])
    'never stable'
    """
    st, en = np.atleast_1d(starts), np.atleast_1d(ends)
    w = np.ones((st.size, 2)) if witnessed is None else \
        np.asarray(witnessed, float).reshape(st.size, 2)
    parts = []
    for a, b, (wa, wb) in zip(st, en, w):
        if not np.isfinite(a):
            continue
        ma, mb = (UNWITNESSED if x == 0 else "" for x in (wa, wb))
        hi = "∞)" if not np.isfinite(b) else f"{b:.{digits}g}{mb}]"
        parts.append(f"[{a:.{digits}g}{ma}, {hi}")
    return " ∪ ".join(parts) if parts else "never stable"


def _per_h(ds, name, nh):
    """``ds[name]`` as an array with h/Δp first (nh rows; None if ds has no such
    variable) — one read per table block instead of a selection per row."""
    if name not in ds:
        return None
    v = ds[name]
    if "h_over_dp" in v.dims:
        return v.transpose("h_over_dp", ...).values
    return np.broadcast_to(v.values, (nh,) + v.shape)


def _at(a, i):
    return None if a is None else a[i]


def _sel(ds, **kw):
    out = ds
    for dim, val in kw.items():
        if dim in out.dims:
            out = out.sel({dim: val}, method="nearest") if not isinstance(val, str) else \
                out.sel({dim: val})
    return out


def _values(ds, dim):
    if dim in ds.dims:
        return list(ds[dim].values)
    return [_param(ds, dim)] if dim in ("lattice", "kernel", "model") else \
        [float(ds[dim].values)] if dim in ds.coords else []


def _table_n(ds, n=None):
    ns = np.atleast_1d(ds["n"].values)
    target = 4.0 if n is None else float(n)
    return float(ns[np.argmin(np.abs(ns - target))])


def _hmode_note(ds):
    """", h_mode = variable (Δp of f follows h)" for a variable-h map, "" for fixed h."""
    hm = _param(ds, "h_mode", "fixed")
    if hm == "fixed":
        return ""
    follows = "follows h" if int(_param(ds, "dp_follows_h", 1)) else "fixed"
    return (f", h_mode = {hm} ({_param(ds, 'density', '')} density, Δp of f {follows}; "
            f"{_param(ds, 'eos', 'tait')} EOS)")


def answer_rows(ds, *, n=None):
    """The practitioner's table from a critical-ε Dataset (``full`` model; the ``paper``
    model's ε_c beside it when computed).

    Returns ``(title_lines, headers, blocks)`` with ``blocks`` a list of ``(subtitle,
    rows)``, one per (lattice, ρ̄/ρ₀); the table shows n nearest to ``n`` (default 4).

    Examples
    --------
    >>> import dispersion
    >>> ds = dispersion.critical_eps(model=["full", "paper"], h_over_dp=[1.3], k_points=12,
    ...                              n_directions=4, refine_iters=4)
    >>> title, heads, blocks = answer_rows(ds)
    >>> heads[0], blocks[0][1][0][-1]
    ('h/dp', '0.1907')
    """
    nv = _table_n(ds, n)
    sub = _sel(ds, n=nv)
    full = _sel(sub, model="full") if "model" in sub.dims else sub
    paper = _sel(sub, model="paper") if "model" in sub.dims and "paper" in sub.model.values \
        else None
    kern = _param(ds, "kernel")
    ns = " ".join(f"{v:g}" for v in np.atleast_1d(ds["n"].values))
    rhos = " ".join(f"{v:g}" for v in np.atleast_1d(ds["rho_ratio"].values))
    title = [f"Critical artificial-pressure coefficient ε (critical eps): {kern} kernel, n = {nv:g}, "
             f"full model with R from the local pressure (the SPH equations as integrated), "
             f"every wavevector of the Brillouin zone" + _hmode_note(ds),
             f"(computed for n = {ns} and rho/rho0 = {rhos}; every value is in the netCDF "
             f"file; --table-n chooses the n shown)",
             "recommended ε: the smallest that stabilises every branch, else the smallest "
             "that stabilises the compressional branch; growth and sound-speed change "
             "(sound_speed_change: c(ε)/c(0) − 1 at long wavelength) just above it; "
             "'never stable': no ε ≥ 0"]
    heads = ["h/dp", "compressional branch stable for ε", "every branch stable for ε",
             "recommended ε", "fastest growth there [c0/dp]", "its e-folding time [h/c0]",
             "sound-speed change c(ε)/c(0) − 1", "paper model (3.12) ε_c"]
    blocks = []
    for lat in _values(full, "lattice"):
        fl = _sel(full, lattice=lat) if "lattice" in full.dims else full
        pl = (_sel(paper, lattice=lat) if paper is not None and "lattice" in paper.dims
              else paper)
        for rho in np.atleast_1d(fl["rho_ratio"].values):
            f = _sel(fl, rho_ratio=rho)
            p = _sel(pl, rho_ratio=rho) if pl is not None else None
            rows = []
            hs = np.atleast_1d(f["h_over_dp"].values)
            L = f.sel(branch="longitudinal")
            cols = {k: _per_h(f, k, hs.size) for k in (
                "stable_start", "stable_end", "end_witnessed", "eps_recommended",
                "growth_recommended", "efold_time_recommended",
                "sound_speed_change_recommended", "cs2_error_recommended",
                "cs2_error_ap_recommended")}
            lcols = {k: _per_h(L, k, hs.size) for k in (
                "stable_start_branch", "stable_end_branch", "end_witnessed_branch")}
            pes = _per_h(p, "eps_crit", hs.size) if p is not None else None
            for i, hv in enumerate(hs):
                comp = fmt_set(lcols["stable_start_branch"][i], lcols["stable_end_branch"][i],
                               witnessed=_at(lcols["end_witnessed_branch"], i))
                every = fmt_set(cols["stable_start"][i], cols["stable_end"][i],
                                witnessed=_at(cols["end_witnessed"], i))
                rec = float(cols["eps_recommended"][i])
                g = float(cols["growth_recommended"][i])
                te = float(cols["efold_time_recommended"][i])
                dc = (float(cols["sound_speed_change_recommended"][i])
                      if cols["sound_speed_change_recommended"] is not None else
                      _sound_change(cols["cs2_error_recommended"][i],
                                    cols["cs2_error_ap_recommended"][i]))
                pe = float(pes[i]) if pes is not None else np.nan
                rows.append([f"{hv:.3g}", comp, every,
                             "—" if not np.isfinite(rec) else f"{rec:.4g}",
                             "—" if not np.isfinite(rec) else
                             ("0 (stable)" if g == 0 else f"{g:.3g}"),
                             "—" if not np.isfinite(rec) or g == 0 else f"{te:.3g}",
                             "—" if not np.isfinite(rec) else f"{100 * dc:+.2g} %",
                             "— (not computed)" if p is None else
                             "never stable" if not np.isfinite(pe) else f"{pe:.4g}"])
            blocks.append((f"{lat} lattice, rho/rho0 = {rho:g}", rows))
    if any(UNWITNESSED + "]" in c or UNWITNESSED + "," in c
           for _, rows in blocks for row in rows for c in row[1:3]):
        title.append(UNWITNESSED_NOTE)
    return title, heads, blocks


def _sound_change(cs2, ap):
    """c(ε)/c(0) − 1 for files written before ``sound_speed_change`` was stored."""
    from dispersion.critical.modes import sound_speed_change

    return float(sound_speed_change(float(cs2), float(ap)))


#: Cell colours of the table: a stable set / a stable answer, none, not applicable.
STABLE, UNSTABLE, NEUTRAL = "#c7e9c0", "#fcbba1", "white"


def _cell_colour(head, text):
    if "stable for ε" in head:
        return UNSTABLE if text == "never stable" else STABLE
    if head.startswith("fastest growth"):
        return NEUTRAL if text == "—" else STABLE if text == "0 (stable)" else UNSTABLE
    return NEUTRAL


def _tex(text):
    """Cell text for matplotlib: ∞ as mathtext (drawn in every font)."""
    return text.replace("∞", r"$\infty$")


def answer_table(nc_path, fig_path, *, n=None):
    """The table of :func:`answer_rows` as a figure: one block per (lattice, ρ̄/ρ₀), a
    column per quantity, stable sets green and "never stable" red.

    Examples
    --------
    >>> import tempfile, dispersion
    >>> from dispersion.io import atomic_to_netcdf
    >>> d = Path(tempfile.mkdtemp())
    >>> ds = dispersion.critical_eps(model=["full"], h_over_dp=[1.2, 1.4], k_points=8,
    ...                              n_directions=3, refine_iters=2)
    >>> _ = atomic_to_netcdf(ds, d / "m.nc")
    >>> answer_table(d / "m.nc", d / "t.png").exists()
    True
    """
    import textwrap

    title, heads, blocks = answer_rows(_open(nc_path), n=n)
    cols = len(heads)
    labels = [textwrap.fill(h, 18) for h in heads]
    widths = np.array([max([len(w) for w in labels[c].splitlines()] +
                           [len(r[c]) for _, rows in blocks for r in rows]) + 2.0
                       for c in range(cols)])
    widths = widths / widths.sum()
    nrows = sum(len(rows) + 2 for _, rows in blocks)
    fig = plt.figure(figsize=(16, 1.6 + 0.24 * nrows + 0.3 * len(blocks)))
    fig.suptitle("\n".join(textwrap.fill(t, 190) for t in title[:1]), fontsize=10,
                 y=0.995, va="top")
    fig.text(0.5, 0.005, "\n".join(textwrap.fill(t, 200) for t in title[1:]),
             ha="center", va="bottom", fontsize=7.5)
    heights = [len(rows) + 2 for _, rows in blocks]
    top, bottom = 1 - 0.75 / fig.get_figheight(), 0.7 / fig.get_figheight()
    gs = fig.add_gridspec(len(blocks), 1, height_ratios=heights, top=top, bottom=bottom,
                          hspace=0.35)
    for i, (sub, rows) in enumerate(blocks):
        ax = fig.add_subplot(gs[i])
        ax.axis("off")
        ax.set_title(sub.replace("rho/rho0", "ρ̄/ρ₀"), fontsize=9, loc="left",
                     fontweight="bold")
        tab = ax.table(cellText=[[_tex(c) for c in r] for r in rows], colLabels=labels,
                       cellColours=[[_cell_colour(h, c) for h, c in zip(heads, r)]
                                    for r in rows],
                       colWidths=list(widths), loc="upper center", cellLoc="center",
                       bbox=(0, 0, 1, 1))
        tab.auto_set_font_size(False)
        tab.set_fontsize(8)
        for (row, _), cell in tab.get_celld().items():
            if row == 0:
                cell.set_facecolor("#eeeeee")
                cell.get_text().set_fontsize(7.5)
                cell.set_height(cell.get_height() * 2)
    return _save(fig, fig_path)


def answer_markdown(ds, *, n=None) -> str:
    """The table of :func:`answer_rows` as Markdown (one table per lattice and ρ̄/ρ₀).

    Examples
    --------
    >>> import dispersion
    >>> ds = dispersion.critical_eps(model=["full"], h_over_dp=[1.3], k_points=8,
    ...                              n_directions=3, refine_iters=2)
    >>> answer_markdown(ds).splitlines()[0].startswith("**Critical")
    True
    """
    title, heads, blocks = answer_rows(ds, n=n)
    out = [f"**{title[0]}**", "", *title[1:], ""]
    for sub, rows in blocks:
        out += [f"*{sub}*", "", "| " + " | ".join(heads) + " |",
                "|" + "---|" * len(heads)]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        out.append("")
    return "\n".join(out)


def _text_lines(heads, blocks):
    out = []
    widths = [len(h) for h in heads]
    for _, rows in blocks:
        for r in rows:
            widths = [max(w, len(c)) for w, c in zip(widths, r)]
    for sub, rows in blocks:
        out.append(sub)
        out.append("  ".join(h.ljust(w) for h, w in zip(heads, widths)).rstrip())
        for r in rows:
            out.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        out.append("")
    return out


def stability_map(nc_path, fig_path, *, n=None, ymax=0.5):
    """Where each polarisation is stable, per lattice (rows) and ρ̄/ρ₀ (columns).

    x: h/Δp; y: ε.  Shaded at n (default 4): the ε for which the compressional
    (longitudinal-like) branch, the shear (transverse-like) branch, and every branch are
    stable at every k of the zone (``full`` model); red ×: no ε ≥ 0 stabilises every
    branch; lines: the smallest ε that stabilises the compressional branch for each n.

    Examples
    --------
    >>> import tempfile, dispersion
    >>> from dispersion.io import atomic_to_netcdf
    >>> d = Path(tempfile.mkdtemp())
    >>> ds = dispersion.critical_eps(model=["full"], h_over_dp=[1.2, 1.4], n=[4.0],
    ...                              k_points=8, n_directions=3, refine_iters=2)
    >>> _ = atomic_to_netcdf(ds, d / "m.nc")
    >>> stability_map(d / "m.nc", d / "m.png").exists()
    True
    """
    from matplotlib.patches import Patch

    ds = _open(nc_path)
    full = _sel(ds, model="full") if "model" in ds.dims else ds
    nv = _table_n(full, n)
    lats = _values(full, "lattice")
    rhos = list(np.atleast_1d(full["rho_ratio"].values))
    fig, axes = plt.subplots(len(lats), len(rhos), figsize=(max(3.6 * len(rhos) + 0.9, 9.0),
                                                           3.1 * len(lats) + 2.6),
                             squeeze=False, sharex=True, sharey=True)
    colors = {"longitudinal": ("tab:blue", 0.35, None), "transverse": ("tab:orange", 0.35, None),
              "every": ("tab:green", 0.55, "//")}
    ns = np.atleast_1d(full["n"].values)
    shades = plt.cm.viridis(np.linspace(0.0, 0.75, ns.size))
    shades[np.isclose(ns, nv)] = (0, 0, 0, 1)          # the shaded n in black
    for i, lat in enumerate(lats):
        fl = _sel(full, lattice=lat) if "lattice" in full.dims else full
        for j, rho in enumerate(rhos):
            ax = axes[i][j]
            f = _sel(fl, rho_ratio=rho)
            h = np.atleast_1d(f["h_over_dp"].values)
            w = (h[1] - h[0]) if h.size > 1 else 0.05
            fn = _sel(f, n=nv)
            for b, key in ((None, "every"), ("transverse", "transverse"),
                           ("longitudinal", "longitudinal")):
                col, alpha, hatch = colors[key]
                if b is None:
                    st, en = fn.stable_start.values, fn.stable_end.values
                else:
                    if b not in fn.branch.values:
                        continue
                    st = fn.stable_start_branch.sel(branch=b).values
                    en = fn.stable_end_branch.sel(branch=b).values
                for ih, hv in enumerate(h):
                    for a_, e_ in zip(np.atleast_1d(st[ih]), np.atleast_1d(en[ih])):
                        if not np.isfinite(a_) or a_ >= ymax:
                            continue
                        top = min(e_ if np.isfinite(e_) else ymax, ymax)
                        ax.bar(hv, top - a_, bottom=a_, width=0.92 * w, color=col,
                               alpha=alpha, hatch=hatch, edgecolor=col if hatch else "none",
                               linewidth=0)
            never = ~np.isfinite(fn.eps_crit.values)
            ax.plot(h[never], np.full(never.sum(), 0.97 * ymax), "x", color="red", ms=6,
                    mew=1.6, clip_on=False)
            for k, nn in enumerate(ns):
                ec = _sel(f, n=nn).eps_crit_branch.sel(branch="longitudinal").values
                ec = np.where(np.isfinite(ec), ec, np.nan)
                shaded = np.isclose(nn, nv)
                ax.plot(h, ec, marker="osD^v<>p"[k % 8], ms=3.5 if shaded else 3,
                        lw=2.0 if shaded else 1.0, color=shades[k], ls="-" if shaded else "--",
                        label=f"n = {nn:g}: smallest ε stabilising the compressional branch")
                last = np.flatnonzero(np.isfinite(ec) & (ec < ymax))
                if last.size:                      # the n beside its line's last point
                    ax.annotate(f"n={nn:g}", (h[last[-1]], ec[last[-1]]), xytext=(3, 0),
                                textcoords="offset points", fontsize=6.5, color=shades[k],
                                va="center")
            ax.set_ylim(0, ymax)
            ax.set_title(f"{lat}, ρ̄/ρ₀ = {rho:g}", fontsize=9)
            if i == len(lats) - 1:
                ax.set_xlabel("h/Δp")
            if j == 0:
                ax.set_ylabel("artificial-pressure ε")
    handles = [Patch(color="tab:blue", alpha=0.35, label=f"compressional branch stable (n = {nv:g})"),
               Patch(color="tab:orange", alpha=0.35, label=f"shear branch stable (n = {nv:g})"),
               Patch(facecolor="tab:green", alpha=0.55, hatch="//", edgecolor="tab:green",
                     label=f"every branch stable (n = {nv:g})"),
               plt.Line2D([], [], ls="none", marker="x", color="red", mew=1.6,
                          label="no ε ≥ 0 stabilises every branch")]
    lines_h, lines_l = axes[0][-1].get_legend_handles_labels()
    kern = _param(ds, "kernel")
    fig.suptitle(f"Where the artificial pressure cures the tensile instability: {kern} kernel",
                 fontsize=11, y=0.995)
    fig.legend(handles + lines_h, [hh.get_label() for hh in handles] + lines_l,
               loc="upper center", ncol=2, fontsize=7.5, frameon=False,
               bbox_to_anchor=(0.5, 0.965))
    caption = (f"{kern} kernel, full model, R from the local pressure{_hmode_note(ds)}; "
               f"stable = stable at "
               f"every wavevector of the Brillouin zone (exact to {_param(ds, 'eps_tolerance')}"
               f" in ε).  Shading: the ε (y) at which a branch is stable for each h/Δp (x), "
               f"at n = {nv:g}; lines (one per n, labelled at their end; solid: n = {nv:g}): the "
               f"smallest ε that stabilises the compressional branch (missing: never).  Stable ε above {ymax:g} are cut off "
               "(see the table).")
    import textwrap

    figw, figh = fig.get_size_inches()
    fig.text(0.5, 0.005, textwrap.fill(caption, int(figw * 17)), ha="center", va="bottom",
             fontsize=7.5)
    nleg = (len(handles) + len(lines_h) + 1) // 2
    fig.subplots_adjust(left=0.8 / figw, right=1 - 0.25 / figw, bottom=1.2 / figh,
                        top=1 - (0.7 + 0.17 * nleg) / figh, wspace=0.08, hspace=0.28)
    return _save(fig, fig_path)
