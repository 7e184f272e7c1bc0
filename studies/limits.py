"""Study: section-3 limit formulas vs the exact lattice sums over h/Δp and n (default run ≈ 5 s).

``python -m studies.limits`` compares, for the cubic spline on the square lattice and the
chain (short wavelength) and the Gaussian on the square lattice (long wavelength):

* (3.16) ω²(k = π, x axis) and its stability bound (3.17) — derived at h = Δp;
* (3.19) ε = 2/(3n + 2) for the chain at k = π — derived at h = Δp;
* (3.25) the artificial-pressure part of ω²/k² as k → 0 (Gaussian, integrals for sums);

against :func:`dispersion.omega2` (model ``paper``, ρ̄/ρ₀ = 0.95, ε = 0.2), and writes
``limits.nc`` with the relative errors, ``limits.png``, and a table at n = 4.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import xarray as xr

import dispersion
from dispersion import limits

from ._common import (
    add_common_args,
    add_grid_args,
    atomic_to_netcdf,
    grid_values,
    output_dir,
    print_table,
)

__all__ = ["compute", "main"]

K_LONG = 0.01          # wavenumber of the long-wavelength comparison (1/Δp)


#: default grids (tuples: immutable defaults)
_H_DEFAULT = tuple(np.linspace(1.0, 1.6, 7))
_N_DEFAULT = tuple(np.arange(1.0, 9.0))


def compute(*, h_over_dp=_H_DEFAULT, n=_N_DEFAULT, rho_ratio=0.95,
            eps=0.2) -> xr.Dataset:
    """Limit formulas vs lattice sums on the (h_over_dp, n) grid.

    Examples
    --------
    >>> ds = compute(h_over_dp=[1.0], n=[4.0])
    >>> abs(float(ds.rel_error_short_omega2.squeeze())) < 1e-12    # (3.16) is exact at h = Δp
    True
    """
    h = np.atleast_1d(np.asarray(h_over_dp, dtype=float))
    nn = np.atleast_1d(np.asarray(n, dtype=float))
    for name, v in (("h_over_dp", h), ("n", nn)):
        if v.size == 0:
            raise ValueError(f"{name} is empty")
    if not np.isfinite(eps) or eps <= 0:
        raise ValueError(f"eps must be > 0 for this comparison, got {eps!r}")
    dispersion.prepare(1.0, h_over_dp=h, n=nn, eps=eps, rho_ratio=rho_ratio)   # validates
    eos = dispersion.get_eos("tait")
    P = float(eos.pressure(rho_ratio))
    R = 2 * eps * abs(P) / rho_ratio**2 if P < 0 else 0.0
    # short wavelength, square lattice, k = π along x
    w = dispersion.omega2(np.pi, model="paper", h_over_dp=h, n=nn, eps=[0.0, 1.0],
                          rho_ratio=rho_ratio, direction=0.0)
    w = w.transpose("h_over_dp", "n", "eps").values
    w_lat = w[..., 0] + eps * (w[..., 1] - w[..., 0])
    w_formula = np.broadcast_to(limits.short_wavelength_2d(nn, Pbar=P, rhobar=rho_ratio, R=R),
                                w_lat.shape)
    e_lat = np.maximum(-w[..., 0] / (w[..., 1] - w[..., 0]), 0.0)
    e_formula = np.broadcast_to(limits.eps_short_2d(nn), e_lat.shape)
    # 1D chain, k = π
    w1 = dispersion.omega2(np.pi, lattice="chain", model="paper", h_over_dp=h, n=nn,
                           eps=[0.0, 1.0], rho_ratio=rho_ratio, direction=0.0)
    w1 = w1.transpose("h_over_dp", "n", "eps").values
    e1_lat = np.maximum(-w1[..., 0] / (w1[..., 1] - w1[..., 0]), 0.0)
    e1_formula = np.broadcast_to(limits.eps_1d(nn), e1_lat.shape)
    # long wavelength, Gaussian, the artificial-pressure part of ω²/k²
    wl = dispersion.omega2(K_LONG, kernel="gaussian", model="paper", h_over_dp=h, n=nn,
                           eps=[0.0, eps], rho_ratio=rho_ratio, direction=0.0)
    wl = wl.transpose("h_over_dp", "n", "eps").values
    ap_lat = (wl[..., 1] - wl[..., 0]) / K_LONG**2
    cs2 = float(eos.sound_speed2(rho_ratio))
    ap_formula = (limits.long_wavelength_omega2(K_LONG, h_over_dp=h[:, None], n=nn[None, :],
                                                eps=eps, rho_ratio=rho_ratio) / K_LONG**2
                  - cs2)
    cs_lat = wl[..., 0] / K_LONG**2 / cs2 - 1

    dims = ("h_over_dp", "n")

    def rel(a, b):
        return (a - b) / np.where(b == 0, np.nan, b)
    ds = xr.Dataset(
        {
            "omega2_short_lattice": (dims, w_lat, {"units": "(c0/dp)^2"}),
            "omega2_short_formula": (dims, w_formula, {"long_name": "eq. (3.16), exact 5.7157"}),
            "rel_error_short_omega2": (dims, rel(w_formula, w_lat)),
            "eps_short_lattice": (dims, e_lat, {"long_name": "−A/C at k = π, x axis"}),
            "eps_short_formula": (dims, e_formula, {"long_name": "eq. (3.17) with exact F(n)"}),
            "rel_error_short_eps": (dims, rel(e_formula, e_lat)),
            "eps_1d_lattice": (dims, e1_lat, {"long_name": "chain, −A/C at k = π"}),
            "eps_1d_formula": (dims, e1_formula, {"long_name": "eq. (3.19)"}),
            "rel_error_1d_eps": (dims, rel(e1_formula, e1_lat)),
            "ap_long_lattice": (dims, ap_lat,
                                {"long_name": "(ω²(ε) − ω²(0))/k², Gaussian"}),
            "ap_long_formula": (dims, np.broadcast_to(ap_formula, ap_lat.shape),
                                {"long_name": "eq. (3.25) minus c_s²"}),
            "rel_error_long_ap": (dims, rel(np.broadcast_to(ap_formula, ap_lat.shape), ap_lat)),
            "cs2_error_eps0_gaussian": (dims, cs_lat, {
                "long_name": "ω²/(k²c_s²) − 1 at ε = 0 (kernel-sum error)"}),
        },
        coords={"h_over_dp": h, "n": nn},
        attrs={"rho_ratio": rho_ratio, "eps": eps, "k_long": K_LONG, "model": "paper",
               "version": dispersion.__version__, "study": "python -m studies.limits",
               "reference": "Monaghan 2000, eqs. 3.16-3.19, 3.25"},
    )
    return ds


def main(argv=None):
    """Command line entry point (``python -m studies.limits --help``)."""
    p = argparse.ArgumentParser(prog="python -m studies.limits",
                                description=__doc__.splitlines()[0])
    add_grid_args(p, h="1.0:1.6:7", n="1:8:8")
    p.add_argument("--rho", type=float, default=0.95, help="ρ̄/ρ₀ (default 0.95)")
    p.add_argument("--eps", type=float, default=0.2)
    add_common_args(p, name="limits")
    a = p.parse_args(argv)
    try:
        h, n = grid_values(a)
        if not np.isfinite(a.eps) or a.eps <= 0:
            raise ValueError(f"eps must be > 0, got {a.eps!r}")
        dispersion.prepare(1.0, h_over_dp=h, n=n, eps=a.eps, rho_ratio=a.rho)
        out = output_dir(a.out)
    except ValueError as exc:
        p.error(str(exc))
    ds = compute(h_over_dp=h, n=n, rho_ratio=a.rho, eps=a.eps)
    nc = atomic_to_netcdf(ds, out / "limits.nc")
    from figures.limits_figs import limits_figure
    png = limits_figure(nc, out / "limits.png")
    sub = ds.sel(n=4.0, method="nearest")
    rows = [[float(hv), float(sub.eps_short_lattice.sel(h_over_dp=hv)),
             float(sub.eps_short_formula.sel(h_over_dp=hv)),
             float(sub.eps_1d_lattice.sel(h_over_dp=hv)),
             float(sub.eps_1d_formula.sel(h_over_dp=hv)),
             float(sub.rel_error_long_ap.sel(h_over_dp=hv))] for hv in ds.h_over_dp.values]
    print(f"n = {float(sub.n):g}: eps at k = pi from the lattice sums vs (3.17) and (3.19); "
          "relative error of (3.25)")
    print_table(rows, ["h/dp", "eps2d_sum", "eps2d_3.17", "eps1d_sum", "eps1d_3.19",
                       "err_3.25"])
    print(f"wrote {nc} and {png}")
    return ds


if __name__ == "__main__":
    main(sys.argv[1:])
