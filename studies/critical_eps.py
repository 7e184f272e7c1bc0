"""Study: exact critical-ε stability maps over h/Δp, n, ρ̄/ρ₀, models (default run ≈ 7 s).

``python -m studies.critical_eps`` computes :func:`dispersion.critical_eps` chunk by chunk
(chunks of h/Δp) through dask — locally with threads by default, or on an existing
dask.distributed cluster with ``--scheduler tcp://host:port`` — writes
``critical_eps.nc`` and the stability-map figure ``critical_eps.png`` to ``--out``
(default ``out/critical_eps/``) and prints ε_c for n = 4, ρ̄/ρ₀ = 0.95.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import xarray as xr

import dispersion
from dispersion.critical import check_critical_args

from ._common import (
    add_common_args,
    add_grid_args,
    check_scheduler,
    compute_chunks,
    fail,
    float_range,
    grid_values,
    output_dir,
    parameter_names,
    print_table,
    save,
    split,
)

__all__ = ["compute", "main", "paper_table", "DEFAULTS"]

#: Default map (the issue's): cubic spline, square lattice, all three models.
DEFAULTS = {
    "kernel": "cubic_spline",                 # kernel name
    "lattice": "square",                      # lattice name
    "n": [2.0, 3.0, 4.0, 5.0, 6.0],           # artificial-pressure exponent
    "h_over_dp": np.linspace(1.0, 1.6, 13),   # smoothing length / particle spacing
    "rho_ratio": [0.9, 0.95, 0.98],           # ρ̄/ρ₀ (P̄ < 0: tension)
    "model": ["paper", "longitudinal", "full"],
    "eps": 0.2,                               # ε at which growth rates are reported
    "k_points": 64,                           # wavenumbers per direction
    "n_directions": 7,                        # wedge directions (0°–45° on the square lattice)
    "refine_iters": 20,                       # golden-section iterations of the k refinement
    "chunk": 2,                               # h/Δp values per dask task
}

#: A tiny run for the smoke test of every study.
SMOKE = ["--n", "4", "--h", "1.3", "--rho", "0.95", "--model", "paper", "--k-points", "8",
         "--n-directions", "2", "--refine-iters", "5", "--quiet"]


def _job(**kw):
    return dispersion.critical_eps(**kw)


def compute(*, kernel=DEFAULTS["kernel"], lattice=DEFAULTS["lattice"], n=DEFAULTS["n"],
            h_over_dp=DEFAULTS["h_over_dp"], rho_ratio=DEFAULTS["rho_ratio"],
            model=DEFAULTS["model"], eps=DEFAULTS["eps"], direction=None, local_R=True,
            k_points=DEFAULTS["k_points"], n_directions=DEFAULTS["n_directions"],
            refine_iters=DEFAULTS["refine_iters"], chunk=DEFAULTS["chunk"], scheduler=None,
            progress=True) -> xr.Dataset:
    """The critical-ε map, computed in chunks of h/Δp through dask.

    Same result for any ``chunk`` and ``scheduler`` (each chunk is an independent call of
    :func:`dispersion.critical_eps`).

    Examples
    --------
    >>> ds = compute(n=[4.0], h_over_dp=[1.3, 1.5], rho_ratio=[0.95], model=["paper"],
    ...              k_points=8, n_directions=2, refine_iters=10, progress=False)
    >>> ds.eps_crit.dims
    ('model', 'h_over_dp', 'n', 'rho_ratio')
    """
    kw = dict(kernel=kernel, lattice=lattice, n=np.atleast_1d(np.asarray(n, float)),
              rho_ratio=np.atleast_1d(np.asarray(rho_ratio, float)),
              model=list(np.atleast_1d(model)), eps=eps, direction=direction,
              local_R=local_R, k_points=k_points, n_directions=n_directions,
              refine_iters=refine_iters)
    h = np.atleast_1d(np.asarray(h_over_dp, dtype=float))
    check_critical_args(kernel=kernel, lattice=lattice, h_over_dp=h, n=kw["n"],
                        rho_ratio=kw["rho_ratio"], model=kw["model"], direction=direction,
                        gamma=7.0, eps=eps, eos="tait", positive_term=True,
                        k_points=k_points, n_directions=n_directions,
                        refine_iters=refine_iters)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    jobs = [dict(kw, h_over_dp=part) for part in split(h, chunk)]
    parts = compute_chunks(_job, jobs, scheduler=scheduler, progress=progress)
    ds = xr.concat(parts, dim="h_over_dp", data_vars="all", coords="minimal",
                   compat="override", join="outer", combine_attrs="override")
    ds.attrs["h_over_dp"] = repr(h.tolist())
    ds.attrs["study"] = "python -m studies.critical_eps"
    order = [d for d in ("kernel", "lattice", "model", "h_over_dp", "n", "rho_ratio",
                         "direction", "eps", "branch", "xyz") if d in ds.dims]
    return ds.transpose(*order, ...)


def _table(ds):
    sub = ds
    for dim, val in (("n", 4.0), ("rho_ratio", 0.95)):
        if dim in sub.dims:
            sub = sub.sel({dim: val}, method="nearest")
    models = list(np.atleast_1d(sub["model"].values)) if "model" in sub.dims else [
        ds.attrs["model"]]
    rows = []
    for hv in sub["h_over_dp"].values:
        row = [float(hv)]
        for m in models:
            s = sub.sel(h_over_dp=hv, model=m) if "model" in sub.dims else sub.sel(h_over_dp=hv)
            row.append(float(s["eps_crit"]))
            if m == "full" and "branch" in s.dims:
                row.append(float(s["eps_crit_branch"].isel(branch=-1)))
                row.append(float(s["eps_max_branch"].isel(branch=-1)))
        rows.append(row)
    heads = ["h/dp"]
    for m in models:
        heads.append(f"{m}")
        if m == "full":
            heads += ["full:top", "full:top_max"]
    print("critical eps (wedge scan), n = 4, rho/rho0 = 0.95; "
          "full:top = stiffest branch, _max = end of its stable window")
    print_table(rows, heads)


def paper_table():
    """The paper's section-3 statements against our ε_c per model (x axis unless noted).

    Returns rows ``[statement, paper value, paper model, longitudinal, full stiffest
    branch (local R), full all branches]``; printed by ``--paper-table``.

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
            txt = f"{lo:.4f}" + (f"-{hi:.4f}" if np.isfinite(lo) and np.isfinite(hi) else "")
            if show_stable:
                txt += " (stable)" if grow == 0 else " (unstable)"
            return txt
        for m in models:
            s = ds.sel(model=m)
            if m == "full":
                top = s.isel(branch=-1)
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


def main(argv=None):
    """Command line entry point (``python -m studies.critical_eps --help``)."""
    p = argparse.ArgumentParser(prog="python -m studies.critical_eps",
                                description=__doc__.splitlines()[0])
    p.add_argument("--kernel", default=DEFAULTS["kernel"])
    p.add_argument("--lattice", default=DEFAULTS["lattice"])
    add_grid_args(p, h="1.0:1.6:13", n=DEFAULTS["n"])
    p.add_argument("--rho", nargs="+", default=[str(v) for v in DEFAULTS["rho_ratio"]],
                   help="ρ̄/ρ₀ values or start:stop:num")
    p.add_argument("--model", nargs="+", default=DEFAULTS["model"])
    p.add_argument("--eps", type=float, default=DEFAULTS["eps"],
                   help="ε at which growth rates are reported (default 0.2)")
    p.add_argument("--direction", default="wedge",
                   help="'wedge' (scan the irreducible wedge) or an angle in degrees (2D)")
    p.add_argument("--frozen-R", action="store_true", help="full model with R frozen")
    p.add_argument("--k-points", type=int, default=DEFAULTS["k_points"])
    p.add_argument("--n-directions", type=int, default=DEFAULTS["n_directions"])
    p.add_argument("--refine-iters", type=int, default=DEFAULTS["refine_iters"])
    p.add_argument("--chunk", type=int, default=DEFAULTS["chunk"], help="h values per task")
    p.add_argument("--paper-table", action="store_true",
                   help="print the paper's section-3 statements vs our ε_c per model and exit")
    add_common_args(p, name="critical_eps")
    a = p.parse_args(argv)
    if a.paper_table:
        print("Monaghan 2000 sec. 3 (cubic spline, square lattice unless 1D, rho/rho0 = 0.95, "
              "x axis): paper vs our eps_c (lo-hi: bounded stable window)")
        print_table(paper_table(), ["statement", "paper", "paper-model", "longitudinal",
                                    "full:stiffest(local R)", "full:all"])
        return None
    try:
        direction = None if a.direction == "wedge" else np.radians(float(a.direction))
    except ValueError:
        p.error(f"--direction must be 'wedge' or an angle in degrees, got {a.direction!r}")
    try:
        h, n = grid_values(a)
        rho = float_range(a.rho, "rho_ratio")
        check_critical_args(kernel=a.kernel, lattice=a.lattice, h_over_dp=h, n=n,
                            rho_ratio=rho, model=a.model, direction=direction, gamma=7.0,
                            eps=a.eps, eos="tait", positive_term=True, k_points=a.k_points,
                            n_directions=a.n_directions, refine_iters=a.refine_iters)
        out = output_dir(a.out)
        check_scheduler(a.scheduler)
    except ValueError as exc:
        fail(p, exc)
    ds = compute(kernel=a.kernel, lattice=a.lattice, n=n, h_over_dp=h, rho_ratio=rho,
                 model=a.model, eps=a.eps, direction=direction, local_R=not a.frozen_R,
                 k_points=a.k_points, n_directions=a.n_directions,
                 refine_iters=a.refine_iters, chunk=a.chunk, scheduler=a.scheduler,
                 progress=not a.quiet)
    nc = save(ds, out / "critical_eps.nc", title=ds.attrs["title"], argv=argv,
              source="python -m studies.critical_eps",
              param_names=parameter_names(dispersion.critical_eps))
    from figures.maps import stability_map
    png = stability_map(nc, out / "critical_eps.png")
    _table(ds)
    print(f"wrote {nc} and {png}")
    return ds


if __name__ == "__main__":
    main(sys.argv[1:])
