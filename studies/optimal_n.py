"""Study: best exponent n — G(n) of (3.26) vs lattice-sum cost at ε_c (default run ≈ 5 s).

``python -m studies.optimal_n`` computes, for each kernel and h/Δp, the exact critical ε
for n = 1 … 8 (:func:`dispersion.critical_eps`, wedge scan, ρ̄/ρ₀ = 0.95) and the accuracy
cost of running at that ε: the artificial-pressure part of the long-wavelength
ω²/(k²c_s²), which is linear in ε, so cost(n) = ε_c(n) · cs2_error_ap(ε = 1).  The paper's
estimate is the n minimising G(n).

The cost curves are often flat to 1 % over several n, so the study reports the band of n
within 1 % of the minimum cost (``best_n`` its smallest n, ``best_n_max`` its largest;
``n_argmin`` the grid minimum itself) and flags (``best_at_edge``) a band that reaches an
end of the scanned n: the best n may then lie outside the scan.  Writes ``optimal_n.nc``,
``optimal_n.png`` and prints the band per kernel and h/Δp.
"""
from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

import dispersion
from dispersion import limits
from dispersion.critical import check_critical_args
from dispersion.io import param_attrs

from ._common import (
    add_common_args,
    add_grid_args,
    cli,
    closing,
    compute_chunks,
    connect,
    fail,
    grid_values,
    output_dir,
    print_table,
)
from ._common import save as save_netcdf

__all__ = ["BAND", "SMOKE", "compute", "main", "band_text"]

#: Costs within this fraction of the minimum count as equally good.
BAND = 0.01
#: A tiny run for the smoke test of every study.
SMOKE = ["--kernel", "cubic_spline", "--h", "1.3", "--n", "2", "4", "--k-points", "8",
         "--n-directions", "2", "--refine-iters", "4", "--scheduler", "sync", "--quiet"]


def _job(**kw):
    return dispersion.critical_eps(**kw)


#: default grids (tuples: immutable defaults)
_H_DEFAULT = tuple(np.linspace(1.0, 1.6, 7))
_N_DEFAULT = tuple(np.arange(1.0, 9.0))


def _band(cost, nn):
    """The band of n whose cost is within :data:`BAND` of the minimum over n (the costs are
    often flat in n), its ends, the grid minimum and the edge flag (see the module doc)."""
    finite = np.isfinite(cost)
    near = finite & (cost <= (1 + BAND) * cost.where(finite).min("n"))
    some = finite.any("n")
    out = xr.Dataset()
    out["within_band"] = near.astype(np.int8).assign_attrs(
        long_name=f"1 where the cost is within {100 * BAND:g}% of the minimum over n",
        units="1")
    out["best_n"] = cost["n"].where(near).min("n").where(some).assign_attrs(
        long_name=f"smallest n with cost within {100 * BAND:g}% of the minimum", units="1")
    out["best_n_max"] = cost["n"].where(near).max("n").where(some).assign_attrs(
        long_name=f"largest n with cost within {100 * BAND:g}% of the minimum", units="1")
    idx = cost.where(finite, np.inf).argmin("n")
    out["n_argmin"] = xr.DataArray(nn[idx.values], dims=idx.dims, coords=idx.coords).where(
        some).assign_attrs(long_name="n of the smallest cost on the scanned grid", units="1")
    edge = (out["best_n"] == nn.min()) | (out["best_n_max"] == nn.max())
    out["best_at_edge"] = (edge & some).astype(np.int8).assign_attrs(
        long_name=f"1 where the band within {100 * BAND:g}% of the minimum cost reaches an "
                  "end of the scanned n (the best n may lie outside the scan)", units="1")
    return out


def compute(*, kernel=("cubic_spline", "quintic", "wendland_c2", "gaussian"),
            h_over_dp=_H_DEFAULT, n=_N_DEFAULT, rho_ratio=0.95,
            model="longitudinal", k_points=48, n_directions=5, refine_iters=20,
            scheduler=None, progress=True) -> xr.Dataset:
    """ε_c(n), the cost at ε_c, G(n), and the best n per (kernel, h/Δp).

    Examples
    --------
    >>> ds = compute(kernel=["cubic_spline"], h_over_dp=[1.3], n=[2.0, 4.0], k_points=8,
    ...              n_directions=2, refine_iters=5, progress=False)
    >>> sorted(ds.best_n.dims)
    ['h_over_dp', 'kernel']
    """
    jobs = plan_jobs(kernel=kernel, h_over_dp=h_over_dp, n=n, rho_ratio=rho_ratio,
                     model=model, k_points=k_points, n_directions=n_directions,
                     refine_iters=refine_iters)
    return run_jobs(jobs, scheduler=scheduler, progress=progress)


def plan_jobs(*, kernel, h_over_dp, n, rho_ratio, model, k_points, n_directions,
              refine_iters):
    """The checked arguments (every one, once, before any work) and one
    :func:`dispersion.critical_eps` job per kernel."""
    kernels = [kernel] if isinstance(kernel, str) else list(kernel)
    h = np.atleast_1d(np.asarray(h_over_dp, dtype=float))
    nn = np.atleast_1d(np.asarray(n, dtype=float))
    check_critical_args(kernel=kernels, lattice="square", h_over_dp=h, n=nn,
                        rho_ratio=rho_ratio, model=model, direction=None, gamma=7.0, eps=1.0,
                        eos="tait", positive_term=True, k_points=k_points,
                        n_directions=n_directions, refine_iters=refine_iters)
    return [dict(kernel=k, h_over_dp=h, n=nn, rho_ratio=rho_ratio, model=model, eps=1.0,
                 k_points=k_points, n_directions=n_directions, refine_iters=refine_iters)
            for k in kernels]


def run_jobs(jobs, *, scheduler=None, progress=True) -> xr.Dataset:
    """Run the jobs of :func:`plan_jobs` and assemble the Dataset of :func:`compute`."""
    kernels = [j["kernel"] for j in jobs]
    h, nn = jobs[0]["h_over_dp"], jobs[0]["n"]
    rho_ratio, model = jobs[0]["rho_ratio"], jobs[0]["model"]
    k_points, n_directions, refine_iters = (jobs[0][k] for k in ("k_points", "n_directions",
                                                                 "refine_iters"))
    parts = compute_chunks(_job, jobs, scheduler=scheduler, progress=progress)
    ds = xr.concat([p.assign_coords(kernel=k) for p, k in zip(parts, kernels)], dim="kernel",
                   join="outer", combine_attrs="override")
    ec = ds["eps_crit"]
    cost = ec * np.abs(ds["cs2_error_ap"])                   # linear in ε
    out = xr.Dataset(
        {
            "eps_crit": ec,
            "cs2_error_ap_at_crit": cost.assign_attrs(
                long_name="|artificial-pressure part of ω²/(k²c_s²)| at ε = ε_c"),
            "G": (("h_over_dp", "n"), limits.G(nn[None, :], h[:, None]),
                  {"long_name": "G(n) of (3.26)"}),
        })
    out = out.merge(_band(cost, nn))
    out["G_argmin_n"] = ("h_over_dp", np.array([limits.G_minimiser(v)[0] for v in h]),
                         {"long_name": "n minimising G(n), (3.26)", "units": "1"})
    out["G"].attrs["units"] = "1"
    out["cs2_error_ap_at_crit"].attrs["units"] = "1"
    out.attrs = param_attrs({"rho_ratio": rho_ratio, "model": model, "lattice": "square",
                             "k_points": k_points, "n_directions": n_directions,
                             "refine_iters": refine_iters, "band": BAND, "gamma": 7.0})
    return out.transpose("kernel", "h_over_dp", "n", ...)


def band_text(ds, kernel, h_over_dp):
    """``"2 (2-8)*"``: best n, the band within 1 % of the minimum, ``*`` at the scan's edge.

    Examples
    --------
    >>> ds = xr.Dataset({"best_n": (("kernel", "h_over_dp"), [[2.0]]),
    ...                  "best_n_max": (("kernel", "h_over_dp"), [[8.0]]),
    ...                  "best_at_edge": (("kernel", "h_over_dp"), [[1]])},
    ...                 coords={"kernel": ["cubic_spline"], "h_over_dp": [1.3]})
    >>> band_text(ds, "cubic_spline", 1.3)
    '2 (2-8)*'
    """
    s = ds.sel(kernel=kernel, h_over_dp=h_over_dp)
    lo, hi = float(s.best_n), float(s.best_n_max)
    if not np.isfinite(lo):
        return "none"
    band = f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
    return f"{lo:g} ({band})" + ("*" if int(s.best_at_edge) else "")


def main(argv=None):
    """Command line entry point (``python -m studies.optimal_n --help``)."""
    p = argparse.ArgumentParser(prog="python -m studies.optimal_n",
                                description=__doc__.splitlines()[0])
    p.add_argument("--kernel", nargs="+",
                   default=["cubic_spline", "quintic", "wendland_c2", "gaussian"])
    add_grid_args(p, h="1.0:1.6:7", n="1:8:8")
    p.add_argument("--rho", type=float, default=0.95, help="ρ̄/ρ₀ (default 0.95)")
    p.add_argument("--model", default="longitudinal")
    p.add_argument("--k-points", type=int, default=48)
    p.add_argument("--n-directions", type=int, default=5)
    p.add_argument("--refine-iters", type=int, default=20)
    add_common_args(p, name="optimal_n")
    a = p.parse_args(argv)
    try:
        h, n = grid_values(a)
        jobs = plan_jobs(kernel=a.kernel, h_over_dp=h, n=n, rho_ratio=a.rho, model=a.model,
                         k_points=a.k_points, n_directions=a.n_directions,
                         refine_iters=a.refine_iters)
        out = output_dir(a.out)
        scheduler = connect(a.scheduler)
    except ValueError as exc:
        fail(p, exc)
    with closing(scheduler):
        ds = run_jobs(jobs, scheduler=scheduler, progress=not a.quiet)
    nc = save_netcdf(ds, out / "optimal_n.nc", source="python -m studies.optimal_n",
                     argv=argv, title="best artificial-pressure exponent n: G(n) of (3.26) "
                                      "against the lattice-sum cost at the critical eps")
    from figures.limits_figs import optimal_n_figure
    png = optimal_n_figure(nc, out / "optimal_n.png")
    rows = [[float(hv), float(ds.G_argmin_n.sel(h_over_dp=hv))]
            + [band_text(ds, k, hv) for k in ds.kernel.values] for hv in ds.h_over_dp.values]
    print(f"best n (smallest long-wavelength cost at its eps_c), model {a.model}, "
          f"rho/rho0 = {a.rho}; in brackets the n within {100 * BAND:g}% of the minimum "
          f"cost; G_argmin from (3.26)")
    print_table(rows, ["h/dp", "G_argmin"] + [str(k) for k in ds.kernel.values])
    if int(ds.best_at_edge.sum()):
        print(f"* the band reaches an end of the scanned n = {n.min():g}...{n.max():g}: "
              "the best n may lie outside it")
    print(f"wrote {nc} and {png}")
    return ds


if __name__ == "__main__":
    cli(main, "python -m studies.optimal_n")
