"""Study: which ε cures the tensile instability — every branch, the whole zone, square and hexagonal (default run ≈ 15 s on 2 idle cores).

``python -m studies.critical_eps`` answers, for the cubic spline on the square and the
hexagonal lattice and each h/Δp, n and ρ̄/ρ₀: the smallest ε that stabilises the
compressional (longitudinal-like) branch, its stable ε set, whether any ε stabilises every
branch, and if not how fast the worst mode grows at the recommended ε (and its e-folding
time in h/c₀), and what that ε costs at long wavelength (the sound-speed change) — with
the ``full`` model (R from the local pressure, as the SPH equations are integrated) over
the whole Brillouin zone (:func:`dispersion.critical_eps`).  It runs chunk by chunk
(chunks of h/Δp) through dask — local processes by default, or an existing
dask.distributed cluster with ``--scheduler tcp://host:port`` — writes ``critical_eps.nc``,
the map ``critical_eps.png``, the table ``critical_eps_table.png`` and
``critical_eps_table.txt``/``.md`` to ``--out`` (default ``out/critical_eps/``) and prints the table.
``--h-mode variable`` or ``grad_h`` maps the same with each particle's h following its
density (h_a = η(m/ρ_a)^{1/d}, Δp of f following h unless ``--dp-fixed``;
docs/variable_h.md); ``--eos linear`` uses P = c₀²(ρ − ρ₀) (4.1) instead of Tait.

``--solid`` maps the same for a prestressed SPH solid instead (the artificial stress
(4.12)–(4.13) over the stress state, μ, both rules, R frozen or local, XSPH; ≈ 3 min on 2
cores): its options are listed by ``python -m studies.critical_eps --solid --help``, its
code is :mod:`studies.critical_eps.solid` (``python -m studies.elastic_eps`` is the same).
"""
from __future__ import annotations

import argparse
import functools
import sys

import numpy as np
import xarray as xr

import dispersion
from dispersion.critical import check_critical_args
from dispersion.eos import EOSES
from dispersion.io import atomic_write_text
from dispersion.physics import H_MODES

from .._common import (
    add_common_args,
    add_grid_args,
    check_scheduler,
    compute_chunks,
    fail,
    float_range,
    grid_values,
    local_workers,
    output_dir,
    parameter_names,
    print_table,
    save,
    side_by_side,
    split,
)

__all__ = ["compute", "main", "paper_table", "DEFAULTS"]

#: Default map: cubic spline, square and hexagonal lattices, all three models.
DEFAULTS = {
    "kernel": "cubic_spline",                 # kernel name
    "lattice": ["square", "hexagonal"],       # lattice names
    "n": [2.0, 3.0, 4.0, 5.0, 6.0],           # artificial-pressure exponent
    "h_over_dp": np.linspace(1.0, 1.6, 13),   # smoothing length / particle spacing
    "rho_ratio": [0.9, 0.95, 0.98],           # ρ̄/ρ₀ (P̄ < 0: tension)
    "model": ["full", "paper", "longitudinal"],
    "eps": 0.2,                               # ε at which growth rates are reported
    "k_points": 64,                           # radial levels of the zone grid
    "n_directions": None,                     # zone grid directions (None: automatic)
    "refine_iters": 20,                       # golden-section iterations of the refinements
    "chunk": None,                            # h/Δp values per task (None: one task per
                                              # lattice and worker; 2 lattices: all 13)
    "table_n": 4.0,                           # n of the printed table (nearest computed)
    "h_mode": "fixed",                        # smoothing-length rule (fixed, variable, grad_h)
    "eos": "tait",                            # equation of state
}

#: A tiny run for the smoke test of every study.
SMOKE = ["--lattice", "hexagonal", "--n", "4", "--h", "1.3", "--rho", "0.95", "--model",
         "full", "--k-points", "8", "--n-directions", "4", "--refine-iters", "5",
         "--scheduler", "sync", "--quiet"]


def _job(**kw):
    return dispersion.critical_eps(**kw)


def compute(*, kernel=DEFAULTS["kernel"], lattice=DEFAULTS["lattice"], n=DEFAULTS["n"],
            h_over_dp=DEFAULTS["h_over_dp"], rho_ratio=DEFAULTS["rho_ratio"],
            model=DEFAULTS["model"], eps=DEFAULTS["eps"], direction=None, local_R=True,
            k_points=DEFAULTS["k_points"], n_directions=DEFAULTS["n_directions"],
            refine_iters=DEFAULTS["refine_iters"], chunk=DEFAULTS["chunk"], scheduler=None,
            progress=True, h_mode=DEFAULTS["h_mode"], dp_follows_h=True, density=None,
            eos=DEFAULTS["eos"]) -> xr.Dataset:
    """The critical-ε map, computed in chunks of h/Δp through dask.

    Same result for any ``scheduler``, and for any ``chunk`` to rounding (each chunk is an
    independent call of :func:`dispersion.critical_eps`, whose zero-padded offset sets
    differ per chunk: the default map's ε ends move by ≤ 1.4e-9, far below the search's
    1e-4 tolerance; chunk 1 against 7: every end within 1.4e-5 of the tolerance).  Each
    task is one lattice; by default as many tasks as local workers (the two default
    lattices with all 13 h/Δp each on 2 cores): every call of
    :func:`dispersion.critical_eps` has a fixed cost (set-up, the refinements' lock-step
    overhead, the Dataset) that more, smaller tasks pay more often (one h/Δp per task
    took 63 CPU-s against 37 with seven, 2026-12-22), and the two lattices cost about the
    same, so two tasks of one lattice each end together.

    Examples
    --------
    >>> ds = compute(n=[4.0], h_over_dp=[1.3, 1.5], rho_ratio=[0.95], model=["paper"],
    ...              k_points=8, n_directions=2, refine_iters=10, progress=False,
    ...              scheduler="sync")
    >>> ds.eps_crit.dims
    ('lattice', 'model', 'h_over_dp', 'n', 'rho_ratio')
    """
    jobs, h = map_jobs(kernel=kernel, lattice=lattice, n=n, h_over_dp=h_over_dp,
                       rho_ratio=rho_ratio, model=model, eps=eps, direction=direction,
                       local_R=local_R, k_points=k_points, n_directions=n_directions,
                       refine_iters=refine_iters, chunk=chunk, h_mode=h_mode,
                       dp_follows_h=dp_follows_h, density=density, eos=eos)
    return run_jobs(jobs, h, scheduler=scheduler, progress=progress)


def _names(values):
    """A list of names as plain ``str`` (messages then quote 'x', not np.str_('x'))."""
    return [str(x) if isinstance(x, np.str_) else x for x in np.atleast_1d(values)]


def map_jobs(*, kernel, lattice, n, h_over_dp, rho_ratio, model, eps, direction, local_R,
             k_points, n_directions, refine_iters, chunk, h_mode, dp_follows_h, density,
             eos):
    """Every option of :func:`compute` checked (once, before any work: ValueError naming
    the value) and the map cut into its tasks: (the keyword sets of
    :func:`dispersion.critical_eps`, one per chunk of h/Δp; the h/Δp values)."""
    kw = dict(kernel=kernel, lattice=lattice if isinstance(lattice, str) else _names(lattice), n=np.atleast_1d(np.asarray(n, float)),
              rho_ratio=np.atleast_1d(np.asarray(rho_ratio, float)),
              model=[model] if isinstance(model, str) else _names(model), eps=eps,
              direction=direction,
              local_R=local_R, k_points=k_points, n_directions=n_directions,
              refine_iters=refine_iters, eos=eos)
    hopts = {} if h_mode == "fixed" and dp_follows_h is True and density is None else dict(
        h_mode=h_mode, dp_follows_h=dp_follows_h, density=density)
    kw.update(hopts)
    h = np.atleast_1d(np.asarray(h_over_dp, dtype=float))
    check_critical_args(kernel=kernel, lattice=lattice, h_over_dp=h, n=kw["n"],
                        rho_ratio=kw["rho_ratio"], model=kw["model"], direction=direction,
                        gamma=7.0, eps=eps, eos=eos, positive_term=None,
                        k_points=k_points, n_directions=n_directions,
                        refine_iters=refine_iters, **hopts)
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(
            chunk, (int, np.integer)) or chunk < 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    # one lattice per task (a name stays a name: no lattice dim, as the engine gives)
    lattices = [kw["lattice"]] if isinstance(kw["lattice"], str) else \
        [[lat] for lat in kw["lattice"]]
    if chunk is None:                   # as many tasks as workers, lattices first
        per_lattice = -(-local_workers() // len(lattices))
        chunk = max(1, -(-h.size // per_lattice))
    jobs = [dict(kw, lattice=lat, h_over_dp=part) for lat in lattices
            for part in split(h, chunk)]
    return jobs, h


def run_jobs(jobs, h, *, scheduler=None, progress=True) -> xr.Dataset:
    """The tasks of :func:`map_jobs` computed through dask and put together as one map."""
    parts = compute_chunks(_job, jobs, scheduler=scheduler, progress=progress)
    opts = dict(data_vars="all", coords="minimal", compat="override", join="outer",
                combine_attrs="override")
    by_lattice = {}
    for job, part in zip(jobs, parts):       # the h/Δp chunks of each lattice, in order
        by_lattice.setdefault(str(job["lattice"]), []).append(part)
    rows = [xr.concat(p, dim="h_over_dp", **opts) for p in by_lattice.values()]
    ds = rows[0] if len(rows) == 1 else xr.concat(rows, dim="lattice", **opts)
    ds.attrs["h_over_dp"] = repr(h.tolist())
    ds.attrs["study"] = "python -m studies.critical_eps"
    order = [d for d in ("kernel", "lattice", "model", "h_over_dp", "n", "rho_ratio",
                         "direction", "eps", "branch", "xyz") if d in ds.dims]
    return ds.transpose(*order, ...)


def _table(ds, *, n=None):
    """Print the practitioner's table (:func:`figures.maps.answer_rows`)."""
    from figures.maps import _text_lines, answer_rows
    title, heads, blocks = answer_rows(ds, n=n)
    text = "\n".join(list(title) + [""] + _text_lines(heads, blocks))
    print(text)
    return text


def paper_table():
    """The paper's section-3 statements against our ε_c per model (x axis unless noted).

    Returns rows ``[statement, paper value (published), paper model (3.12), longitudinal
    model, full model: compressional branch (R local), full model: every branch]``;
    printed by ``--paper-table``.

    Examples
    --------
    >>> rows = paper_table()            # doctest: +SKIP
    """
    from dispersion import limits

    P = limits.PAPER_STATEMENTS
    models = ["paper", "longitudinal", "full"]

    def row(label, paper, *, eps=0.2, show_stable=False, **kw):
        ds = dispersion.critical_eps(model=models, direction=0.0, rho_ratio=0.95, eps=eps,
                                     **kw)
        out = [label, paper]

        def fmt(lo, hi, grow):
            if not np.isfinite(lo):                 # no ε stabilises: said in words
                txt = "never"
            else:
                txt = f"{lo:.4f}" + (f"-{hi:.4f}" if np.isfinite(hi) else "")
            if show_stable:
                txt += " (stable)" if grow == 0 else " (unstable)"
            return txt
        for m in models:
            s = ds.sel(model=m)
            if m == "full":
                top = s.sel(branch="longitudinal")
                out.append(fmt(float(top.eps_crit_branch), float(top.eps_max_branch),
                               float(top.growth_max_branch)))
            out.append(fmt(float(s.eps_crit), float(s.eps_max), float(s.growth_max)))
        return out

    return [
        row("eps_c, h/dp=1.3, n=4", f"{P['eps_crit_h1.3_n4_rho0.95']}", h_over_dp=1.3, n=4),
        row("eps_c, h/dp=1.5, n=4", f"{P['eps_crit_h1.5_n4_rho0.95']}", h_over_dp=1.5, n=4),
        row("h/dp=1.0, n=4 at eps=0.2", "just unstable", h_over_dp=1.0, n=4,
            show_stable=True),
        row("n=2, h/dp=1.3 at eps=0.2", "unstable", h_over_dp=1.3, n=2, show_stable=True),
        row("(3.17) h=dp, n=4, k=pi", f"{P['eps_2d_h1.0_n4_short']}", h_over_dp=1.0, n=4),
        row("1D chain h/dp=1.0, n=4", f"{P['eps_1d_h1.0_n4']}", h_over_dp=1.0, n=4,
            lattice="chain"),
        row("1D chain h/dp=1.3, n=4", f"{P['eps_1d_h1.3_n4']}", h_over_dp=1.3, n=4,
            lattice="chain"),
        row("1D chain h/dp=1.5, n=4", f"{P['eps_1d_h1.5_n4']}", h_over_dp=1.5, n=4,
            lattice="chain"),
    ]


def _parser():
    """The fluid map's options (the solid's: :func:`studies.critical_eps.solid.main`)."""
    p = argparse.ArgumentParser(prog="python -m studies.critical_eps",
                                description=__doc__.splitlines()[0])
    p.add_argument("--solid", action="store_true",
                   help="map a prestressed elastic solid instead (its options: --solid "
                        "--help; writes elastic_eps.nc)")
    p.add_argument("--kernel", default=DEFAULTS["kernel"],
                   help=f"kernel name (default {DEFAULTS['kernel']}; "
                        "dispersion.KERNELS lists them)")
    p.add_argument("--lattice", nargs="+", default=DEFAULTS["lattice"],
                   help=f"lattices (default {' '.join(DEFAULTS['lattice'])}; also chain, "
                        "cubic, bcc, fcc)")
    add_grid_args(p, h="1.0:1.6:13", n=DEFAULTS["n"])
    p.add_argument("--rho", nargs="+", default=[str(v) for v in DEFAULTS["rho_ratio"]],
                   help="ρ̄/ρ₀ values or start:stop:num (default "
                        f"{' '.join(str(v) for v in DEFAULTS['rho_ratio'])})")
    p.add_argument("--model", nargs="+", default=None,
                   help="full (every eigenvalue of D(k)), paper ((3.12) as printed), "
                        "longitudinal (k̂·D·k̂, R frozen); the table uses full and paper "
                        "(default all three; full only with --h-mode variable/grad_h)")
    p.add_argument("--h-mode", default=DEFAULTS["h_mode"],
                   choices=H_MODES,
                   help="smoothing length: fixed (default), variable (h_a = eta (m/rho_a)^(1/d),"
                        " pair mean) or grad_h (Omega terms); docs/variable_h.md")
    p.add_argument("--dp-fixed", action="store_true",
                   help="with --h-mode: the dp of f = W/W(dp) stays fixed (default: follows h)")
    p.add_argument("--density", default=None, choices=("continuity", "summation"),
                   help="density rule (default: continuity for variable h, summation for "
                        "grad_h; at fixed h the two give the same D)")
    p.add_argument("--eos", default=DEFAULTS["eos"], choices=tuple(EOSES),
                   help="equation of state: tait (2.2, gamma 7; default), linear (4.1), or a gas "
                        "with a background pressure, polytropic or isothermal "
                        "(dispersion.eos)")
    p.add_argument("--eps", type=float, default=DEFAULTS["eps"],
                   help="ε at which growth rates are also reported (default 0.2)")
    p.add_argument("--direction", default="zone",
                   help="'zone' or 'wedge' (the whole Brillouin zone; default) or one angle "
                        "in degrees from the x axis (2D lattices); the Python API "
                        "(dispersion.critical_eps) takes radians and direction=None instead")
    p.add_argument("--frozen-R", action="store_true", help="full model with R frozen")
    p.add_argument("--k-points", type=int, default=DEFAULTS["k_points"],
                   help=f"radial levels of the zone grid (default {DEFAULTS['k_points']})")
    p.add_argument("--n-directions", type=int, default=DEFAULTS["n_directions"],
                   help="directions of the zone grid over the wedge (default: automatic, "
                        "the angular spacing at the zone boundary matching the radial one)")
    p.add_argument("--refine-iters", type=int, default=DEFAULTS["refine_iters"],
                   help="golden-section iterations refining each candidate "
                        f"(default {DEFAULTS['refine_iters']})")
    p.add_argument("--chunk", type=int, default=DEFAULTS["chunk"],
                   help="h/Δp values per dask task, one lattice each (default: as many "
                        "tasks as local workers — the two default lattices, all 13 h/Δp "
                        "each, the least CPU on 2 cores; 1 balances better on a cluster)")
    p.add_argument("--table-n", type=float, default=DEFAULTS["table_n"],
                   help="n shown in the table and shaded in the map (nearest computed; "
                        f"default {DEFAULTS['table_n']})")
    p.add_argument("--paper-table", action="store_true",
                   help="print the paper's section-3 statements vs our ε_c per model and exit")
    add_common_args(p, name="critical_eps", local="processes")
    return p


def main(argv=None):
    """Command line entry point (``python -m studies.critical_eps --help``; with
    ``--solid`` the solid's map, :func:`studies.critical_eps.solid.main`)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--solid" in argv:
        from .solid import main as solid_main
        return solid_main([a for a in argv if a != "--solid"],
                          prog="python -m studies.critical_eps --solid", name="critical_eps")
    p = _parser()
    a = p.parse_args(argv)
    if a.paper_table:
        given = [opt for opt in ("kernel", "lattice", "h", "n", "rho", "model", "h_mode",
                                 "density", "eos", "eps", "direction", "out", "scheduler")
                 if getattr(a, opt, None) != p.get_default(opt)]
        if given:
            fail(p, ValueError("--paper-table prints the paper's fixed cases and takes no map "
                               f"options; got --{', --'.join(g.replace('_', '-') for g in given)}"))
        print("Monaghan 2000 sec. 3 (cubic spline, square lattice unless 1D, rho/rho0 = 0.95, "
              "x axis): paper values (published) vs our eps_c per model (lo-hi: bounded "
              "stable window; 'never': no eps stabilises)")
        print_table(paper_table(), ["statement", "paper value (published)",
                                    "paper model (3.12)", "longitudinal model",
                                    "full: compressional (R local)", "full: every branch"])
        return None
    try:
        direction = None if a.direction in ("zone", "wedge") else np.radians(float(a.direction))
    except ValueError:
        p.error(f"--direction must be 'zone', 'wedge' or an angle in degrees, got "
                f"{a.direction!r}")
    models = a.model or (DEFAULTS["model"] if a.h_mode == "fixed" else ["full"])
    try:
        h, n = grid_values(a)
        rho = float_range(a.rho, "rho_ratio")
        jobs, h = map_jobs(kernel=a.kernel, lattice=a.lattice, n=n, h_over_dp=h,
                           rho_ratio=rho, model=models, eps=a.eps, direction=direction,
                           local_R=not a.frozen_R, k_points=a.k_points,
                           n_directions=a.n_directions, refine_iters=a.refine_iters,
                           chunk=a.chunk, h_mode=a.h_mode, dp_follows_h=not a.dp_fixed,
                           density=a.density, eos=a.eos)
        if "full" not in models:
            raise ValueError(f"--model must include 'full' (the table's answer), got {models}")
        out = output_dir(a.out)
        check_scheduler(a.scheduler)
    except ValueError as exc:
        fail(p, exc)
    ds = run_jobs(jobs, h, scheduler=a.scheduler or "processes", progress=not a.quiet)
    nc = save(ds, out / "critical_eps.nc", title=ds.attrs["title"], argv=argv,
              source="python -m studies.critical_eps",
              param_names=parameter_names(dispersion.critical_eps))
    from figures.maps import answer_markdown, answer_table, stability_map

    def here():                       # the map and the text tables, while a process of its
        # own draws the table figure (2.7 s)
        png = stability_map(nc, out / "critical_eps.png", n=a.table_n)
        txt = atomic_write_text(_table(ds, n=a.table_n) + "\n", out / "critical_eps_table.txt")
        md = atomic_write_text(answer_markdown(ds, n=a.table_n) + "\n",
                               out / "critical_eps_table.md")
        return png, txt, md
    (png, txt, md), tab = side_by_side([
        (here, ()),
        (functools.partial(answer_table, n=a.table_n), (nc, out / "critical_eps_table.png"))])
    print(f"wrote {nc}, {png}, {tab}, {txt} and {md}")
    return ds
