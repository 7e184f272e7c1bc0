"""The literature's kernel claims checked against the engine and a saved kernel atlas
(``python -m studies.kernel_atlas --claims``; docs/kernel_atlas.md).

* Swegle et al. (1995): at k = π/Δp in 1D the SPH chain is unstable iff W″(Δp)σ > 0
  (σ = −P̄ the stress).  At k = π the density term vanishes (Σ sin(πb)W′ = 0) and
  ω²(π) = 8 m P̄/ρ̄² Σ_{odd b>0} W″(bΔp) exactly: Swegle's nearest-neighbour form is its
  first term.  Checked on every kernel over an h/Δp grid, in tension and compression.
* Dehnen & Aly (2012): Wendland kernels free of pairing at every N_H; B-splines pair above
  a threshold N_H; in the continuum limit a lattice is unstable iff W̃ < 0 somewhere.
  Read from the atlas file (longitudinal growth of the positive-pressure states).
* Monaghan (2000) sec. 3 for the other kernels: the N_H (h/Δp) that minimises ε_c in
  tension at n = 4, per kernel and lattice (from the atlas file).
"""
from __future__ import annotations

import numpy as np

import dispersion

__all__ = ["swegle_rows", "pairing_rows", "continuum_rows", "eps_min_rows", "GROWTH_TOL"]

GROWTH_TOL = 1e-4          # the atlas's stable threshold (c₀/Δp)


def swegle_rows(kernels, *, points=40):
    """Per kernel: how many (h/Δp, state) cases Swegle's W″(Δp)σ > 0 gets right against the
    engine's sign of ω²(π), the same for the exact odd-neighbour sum, and the smallest h/Δp
    where Swegle's form fails (or '-')."""
    rows = []
    for name in kernels:
        ker = dispersion.get_kernel(name)
        h = np.linspace(1.05 / ker.radius, 3.0, points)
        agree_sw = agree_ex = total = 0
        first_fail = np.inf
        for rho in (0.95, 1.05):            # tension (σ > 0) and compression (σ < 0)
            P = float(dispersion.get_eos("tait").pressure(rho))
            sigma = -P
            w2 = dispersion.omega2(np.pi, kernel=name, lattice="chain", h_over_dp=h, eps=0.0,
                                   rho_ratio=rho, positive_term=False).values.real
            w2 = np.ravel(w2)
            scale = np.max(np.abs(w2))
            unstable = w2 < -1e-12 * scale
            marginal = np.abs(w2) <= 1e-12 * scale
            w2pp = ker.d2W(1.0, h, dim=1)
            odd = np.arange(1, int(np.ceil(ker.radius * h.max())) + 2, 2, dtype=float)
            exact = np.sum(ker.d2W(odd[None, :], h[:, None], dim=1), axis=1)
            sw = sigma * w2pp > 0
            ex = sigma * exact > 0
            ok = ~marginal
            agree_sw += int(np.sum((sw == unstable) & ok))
            agree_ex += int(np.sum((ex == unstable) & ok))
            total += int(np.sum(ok))
            bad = h[(sw != unstable) & ok]
            if bad.size:
                first_fail = min(first_fail, float(bad.min()))
        rows.append([name, f"{agree_sw}/{total}", f"{agree_ex}/{total}",
                     "-" if not np.isfinite(first_fail) else f"{first_fail:.3f}"])
    return rows


def _dims(ds, d):
    return np.nonzero(ds.lattice_dim.values == d)[0]


def pairing_rows(ds, *, state="ideal_gas", h_mode="grad_h"):
    """Per kernel and 3D lattice of the atlas: the N_H bracket of the first pairing (the
    last stable N_H below the first unstable one, longitudinal branch), the largest
    longitudinal growth and the N_H range scanned."""
    rows = []
    hm = h_mode if h_mode in ds.h_mode.values else str(ds.h_mode.values[0])
    for k in ds.kernel.values:
        for i in _dims(ds, 3):
            s = ds.sel(kernel=k, state=state, h_mode=hm).isel(lattice=i)
            N = s.N_H.values
            g = s.growth_longitudinal.values
            bad = np.nonzero(g > GROWTH_TOL)[0]
            if bad.size == 0:
                br = f"none up to {N[-1]:.0f}"
            elif bad[0] == 0:
                br = f"< {N[0]:.3g}"
            else:
                br = f"{N[bad[0] - 1]:.3g}-{N[bad[0]]:.3g}"
            rows.append([str(k), str(s.lattice.values), br, f"{g.max():.3g}",
                         f"{s.growth_transverse.values.max():.3g}"])
    return rows


def continuum_rows(ds):
    """Per kernel: the sign of W̃ in 3D, its first zero, and whether the 3D lattices pair
    (longitudinal growth, either positive state, either h rule) at the largest N_H."""
    rows = []
    idx = _dims(ds, 3)
    for k in ds.kernel.values:
        ft = dispersion.kernel_fourier(str(k), 3)
        top = ds.sel(kernel=k, state=["ideal_gas", "tait_compressed"]).isel(
            lattice=idx, point=-1)
        g = float(top.growth_longitudinal.max()) if idx.size else np.nan
        pairs = "yes" if g > GROWTH_TOL else "no"
        rows.append([str(k), "negative" if ft.negative else "positive",
                     f"{ft.min_value:.2g}",
                     "-" if not np.isfinite(ft.first_zero) else f"{ft.first_zero:.3f}",
                     pairs, f"{g:.3g}",
                     "yes" if (pairs == "yes") == ft.negative else "no"])
    return rows


def eps_min_rows(ds, *, h_mode="fixed"):
    """Per kernel and lattice: the N_H (and h/Δp) of the atlas grid with the smallest finite
    ε_c in tension, and that ε_c."""
    rows = []
    hm = h_mode if h_mode in ds.h_mode.values else str(ds.h_mode.values[0])
    for k in ds.kernel.values:
        for lt in ds.lattice.values:
            s = ds.sel(kernel=k, lattice=lt, state="tension", h_mode=hm)
            e = s.eps_crit.values
            fin = np.isfinite(e)
            if not fin.any():
                rows.append([str(k), str(lt), "never", "-", "-"])
                continue
            j = int(np.argmin(np.where(fin, e, np.inf)))
            rows.append([str(k), str(lt), f"{e[j]:.4f}", f"{float(s.N_H[j]):.3g}",
                         f"{float(s.h_over_dp[j]):.3g}"])
    return rows
