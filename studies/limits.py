"""Study: section-3 limit formulas vs the exact lattice sums over h/Δp and n (default run ≈ 3 s).

``python -m studies.limits`` compares, for the cubic spline on the square lattice and the
chain (short wavelength) and the Gaussian on the square lattice (long wavelength):

* (3.16) ω²(k = π, x axis) and its stability bound (3.17) — derived at h = Δp;
* (3.19) ε = 2/(3n + 2) for the chain at k = π — derived at h = Δp;
* (3.25) the artificial-pressure part of ω²/k² as k → 0 (Gaussian, integrals for sums);

against :func:`dispersion.omega2` (model ``paper``, ρ̄/ρ₀ = 0.95, ε = 0.2), and writes
``limits.nc``, ``limits.png`` and a table at n = 4.

Error measures (each meaningful where the exact value is ≈ 0, so no division by a
round-off zero):

* ε at k = π: the **difference** ε_formula − ε_lattice (ε is already a ratio; the lattice
  value is 0, not 1e-33, where the lattice is stable without artificial pressure);
* ω²(π) = A + εC (A the pressure part, C the artificial-pressure part per unit ε): the
  difference **relative to the size of its terms**, |A| + ε|C| (ω² itself crosses 0);
* the long-wavelength artificial-pressure part of ω²/k²: the **relative** error; it is
  positive under tension, which the study requires (ρ̄/ρ₀ < 1: for P̄ ≥ 0, R = 0 and there
  is nothing to compare).
"""
from __future__ import annotations

import argparse
from numbers import Real

import numpy as np
import xarray as xr

import dispersion
from dispersion import limits
from dispersion.io import param_attrs

from ._common import add_common_args, add_grid_args, cli, fail, grid_values, output_dir, print_table
from ._common import save as save_netcdf

__all__ = ["SMOKE", "compute", "main"]

K_LONG = 0.01          # wavenumber of the long-wavelength comparison (1/Δp)

#: default grids (tuples: immutable defaults)
_H_DEFAULT = tuple(np.linspace(1.0, 1.6, 7))
_N_DEFAULT = tuple(np.arange(1.0, 9.0))

#: A tiny run for the smoke test of every study.
SMOKE = ["--h", "1.0", "1.5", "--n", "4"]

_LONG_NAMES = {
    "omega2_short_lattice": "omega^2 at k = pi along x, lattice sums (cubic spline, square)",
    "omega2_short_formula": "omega^2 at k = pi along x, formula (3.16)",
    "omega2_short_terms": "|A| + eps |C|: size of the pressure and artificial-pressure terms "
                          "of omega^2(pi) = A + eps C",
    "error_short_omega2": "(3.16) minus lattice sums, relative to the size of its terms",
    "eps_short_lattice": "critical eps at k = pi along x, lattice sums (-A/C, 0 if A >= 0)",
    "eps_short_formula": "critical eps at k = pi, formula (3.17) with the exact F(n)",
    "error_short_eps": "eps from (3.17) minus eps from the lattice sums",
    "eps_1d_lattice": "critical eps at k = pi on the chain, lattice sums",
    "eps_1d_formula": "critical eps at k = pi on the chain, formula (3.19) 2/(3n + 2)",
    "error_1d_eps": "eps from (3.19) minus eps from the lattice sums",
    "ap_long_lattice": "artificial-pressure part of omega^2/k^2 at k = k_long, lattice sums "
                       "(Gaussian): (omega^2(eps) - omega^2(0))/k^2",
    "ap_long_formula": "artificial-pressure part of omega^2/k^2, formula (3.25) minus c_s^2",
    "rel_error_long_ap": "(3.25) minus lattice sums, relative to the lattice sums",
    "cs2_error_eps0_gaussian": "omega^2/(k^2 c_s^2) - 1 at eps = 0 (the kernel sums' own "
                               "error)",
}
_UNITS = {"omega2_short_lattice": "(c0/dp)^2", "omega2_short_formula": "(c0/dp)^2",
          "omega2_short_terms": "(c0/dp)^2", "ap_long_lattice": "c0^2",
          "ap_long_formula": "c0^2"}


#: ε below this is round-off: A is a lattice sum of O(1) terms in double precision (on the
#: chain at h = 1.5Δp, k = π, A = W''-like sums vanish exactly and leave ε ≈ 1e-33)
EPS_ROUNDOFF = 1e-12


def _critical_eps(A, C):
    """ε at which A + εC = 0 turns stable: max(−A/C, 0) for C > 0 (values below
    :data:`EPS_ROUNDOFF` are 0); for C ≤ 0 (artificial pressure does not help) 0 if
    A ≥ 0, else inf."""
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(C > 0, np.maximum(-A / np.where(C > 0, C, 1.0), 0.0),
                     np.where(A >= 0, 0.0, np.inf))
    return np.where(e < EPS_ROUNDOFF, 0.0, e)


def _check(name, v, *, low, high=None):
    if isinstance(v, bool) or not isinstance(v, Real) or not np.isfinite(v) or v <= low \
            or (high is not None and v >= high):
        rng = f"in ({low:g}, {high:g})" if high is not None else f"> {low:g}"
        raise ValueError(f"{name} must be a finite number {rng}, got {v!r}")
    return float(v)


def compute(*, h_over_dp=_H_DEFAULT, n=_N_DEFAULT, rho_ratio=0.95,
            eps=0.2) -> xr.Dataset:
    """Limit formulas vs lattice sums on the (h_over_dp, n) grid.

    Parameters
    ----------
    h_over_dp, n : sequence of float
        Grid of h/Δp and of the exponent n.
    rho_ratio : float
        ρ̄/ρ₀ < 1 (tension: the artificial pressure is on).
    eps : float
        ε > 0 of the ω² and long-wavelength comparisons.

    Returns
    -------
    xarray.Dataset
        On (h_over_dp, n): the lattice and formula values and the errors of the module
        docstring (``error_short_omega2``, ``error_short_eps``, ``error_1d_eps``,
        ``rel_error_long_ap``).

    Examples
    --------
    >>> ds = compute(h_over_dp=[1.0, 1.5], n=[4.0]).sel(n=4.0)
    >>> abs(float(ds.error_short_omega2.sel(h_over_dp=1.0))) < 1e-12    # exact at h = Δp
    True
    >>> float(ds.eps_1d_lattice.sel(h_over_dp=1.5)), float(ds.error_1d_eps.sel(h_over_dp=1.5))
    (0.0, 0.14285714285714285)
    """
    h = np.atleast_1d(np.asarray(h_over_dp, dtype=float))
    nn = np.atleast_1d(np.asarray(n, dtype=float))
    for name, v in (("h_over_dp", h), ("n", nn)):
        if v.size == 0:
            raise ValueError(f"{name} is empty")
    eps = _check("eps", eps, low=0.0)
    rho_ratio = _check("rho_ratio", rho_ratio, low=0.0, high=1.0)
    dispersion.prepare(1.0, h_over_dp=h, n=nn, eps=eps, rho_ratio=rho_ratio)   # validates
    eos = dispersion.get_eos("tait")
    P = float(eos.pressure(rho_ratio))
    R = 2 * eps * abs(P) / rho_ratio**2
    # short wavelength, square lattice, k = π along x: ω² = A + εC
    w = dispersion.omega2(np.pi, model="paper", h_over_dp=h, n=nn, eps=[0.0, 1.0],
                          rho_ratio=rho_ratio, direction=0.0)
    w = w.transpose("h_over_dp", "n", "eps").values
    A, C = w[..., 0], w[..., 1] - w[..., 0]
    w_lat = A + eps * C
    terms = np.abs(A) + eps * np.abs(C)
    w_formula = np.broadcast_to(limits.short_wavelength_2d(nn, Pbar=P, rhobar=rho_ratio, R=R),
                                w_lat.shape)
    e_lat = _critical_eps(A, C)
    e_formula = np.broadcast_to(limits.eps_short_2d(nn), e_lat.shape)
    # 1D chain, k = π
    w1 = dispersion.omega2(np.pi, lattice="chain", model="paper", h_over_dp=h, n=nn,
                           eps=[0.0, 1.0], rho_ratio=rho_ratio, direction=0.0)
    w1 = w1.transpose("h_over_dp", "n", "eps").values
    e1_lat = _critical_eps(w1[..., 0], w1[..., 1] - w1[..., 0])
    e1_formula = np.broadcast_to(limits.eps_1d(nn), e1_lat.shape)
    # long wavelength, Gaussian, the artificial-pressure part of ω²/k²
    wl = dispersion.omega2(K_LONG, kernel="gaussian", model="paper", h_over_dp=h, n=nn,
                           eps=[0.0, eps], rho_ratio=rho_ratio, direction=0.0)
    wl = wl.transpose("h_over_dp", "n", "eps").values
    ap_lat = (wl[..., 1] - wl[..., 0]) / K_LONG**2          # > 0 under tension
    cs2 = float(eos.sound_speed2(rho_ratio))
    ap_formula = np.broadcast_to(
        limits.long_wavelength_omega2(K_LONG, h_over_dp=h[:, None], n=nn[None, :], eps=eps,
                                      rho_ratio=rho_ratio) / K_LONG**2 - cs2, ap_lat.shape)
    cs_lat = wl[..., 0] / K_LONG**2 / cs2 - 1

    dims = ("h_over_dp", "n")
    data = {
        "omega2_short_lattice": w_lat, "omega2_short_formula": w_formula,
        "omega2_short_terms": terms, "error_short_omega2": (w_formula - w_lat) / terms,
        "eps_short_lattice": e_lat, "eps_short_formula": e_formula,
        "error_short_eps": e_formula - e_lat,
        "eps_1d_lattice": e1_lat, "eps_1d_formula": e1_formula,
        "error_1d_eps": e1_formula - e1_lat,
        "ap_long_lattice": ap_lat, "ap_long_formula": ap_formula,
        "rel_error_long_ap": (ap_formula - ap_lat) / ap_lat,
        "cs2_error_eps0_gaussian": cs_lat,
    }
    return xr.Dataset(
        {k: (dims, np.asarray(v), {"long_name": _LONG_NAMES[k], "units": _UNITS.get(k, "1")})
         for k, v in data.items()},
        coords={"h_over_dp": h, "n": nn},
        attrs=param_attrs({"rho_ratio": rho_ratio, "eps": eps, "k_long": K_LONG,
                           "model": "paper", "kernel_short": "cubic_spline",
                           "kernel_long": "gaussian", "lattice_short": "square, chain",
                           "lattice_long": "square", "direction": 0.0, "gamma": 7.0}))


def main(argv=None):
    """Command line entry point (``python -m studies.limits --help``)."""
    p = argparse.ArgumentParser(prog="python -m studies.limits",
                                description=__doc__.splitlines()[0])
    add_grid_args(p, h="1.0:1.6:7", n="1:8:8")
    p.add_argument("--rho", type=float, default=0.95, help="ρ̄/ρ₀ < 1 (default 0.95)")
    p.add_argument("--eps", type=float, default=0.2, help="ε > 0 (default 0.2)")
    add_common_args(p, name="limits", scheduler=False)
    a = p.parse_args(argv)
    try:
        h, n = grid_values(a)
        _check("eps", a.eps, low=0.0)
        _check("rho_ratio (--rho)", a.rho, low=0.0, high=1.0)
        dispersion.prepare(1.0, h_over_dp=h, n=n, eps=a.eps, rho_ratio=a.rho)
        out = output_dir(a.out)
    except ValueError as exc:
        fail(p, exc)
    ds = compute(h_over_dp=h, n=n, rho_ratio=a.rho, eps=a.eps)
    nc = save_netcdf(ds, out / "limits.nc", source="python -m studies.limits", argv=argv,
                     title="Monaghan (2000) section-3 limit formulas against the exact "
                           "lattice sums")
    from figures.limits_figs import limits_figure
    png = limits_figure(nc, out / "limits.png")
    sub = ds.sel(n=4.0, method="nearest")
    rows = [[float(hv)] + [float(sub[v].sel(h_over_dp=hv)) for v in (
        "eps_short_lattice", "eps_short_formula", "eps_1d_lattice", "eps_1d_formula",
        "error_short_omega2", "rel_error_long_ap")] for hv in ds.h_over_dp.values]
    print(f"n = {float(sub.n):g}, rho/rho0 = {a.rho:g}, eps = {a.eps:g}: critical eps at "
          "k = pi from the lattice sums and from (3.17), (3.19); error of (3.16) relative to "
          "the size of its terms; relative error of the artificial-pressure part of (3.25)")
    print_table(rows, ["h/dp", "eps2d_sum", "eps2d_3.17", "eps1d_sum", "eps1d_3.19",
                       "err_3.16", "err_3.25"])
    print(f"wrote {nc} and {png}")
    return ds


if __name__ == "__main__":
    cli(main, "python -m studies.limits")
