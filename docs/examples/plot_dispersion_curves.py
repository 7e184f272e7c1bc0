"""
Dispersion curves of a lattice under tension
============================================

ω²(k) of every branch of a square lattice (cubic spline, h = 1.3Δp, ρ̄ = 0.95ρ₀) along x,
without and with the artificial pressure (n = 4, ε = 0.2): ω² < 0 is a growing mode.
The branches are ordered by ω²: the upper (compressional) one is cured at short
wavelength, the lower (shear) one stays negative near k = π/Δp for every ε.
"""
import matplotlib.pyplot as plt
import numpy as np

import dispersion

k = np.linspace(0.05, np.pi, 80)
fig, ax = plt.subplots(figsize=(6, 4))
for eps, ls in ((0.0, "--"), (0.2, "-")):
    w2 = dispersion.omega2(k, kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4,
                           eps=eps, rho_ratio=0.95, direction=0.0, model="full").real
    for b, c, name in ((0, "tab:orange", "lower (shear near k = π)"),
                       (1, "tab:blue", "upper (compressional)")):
        ax.plot(k, w2.isel(branch=b), ls, color=c, label=f"{name} branch, ε = {eps:g}")
ax.axhline(0, color="k", lw=0.6)
ax.set_xlabel("k [1/Δp] (along x)")
ax.set_ylabel("ω² [(c₀/Δp)²]")
ax.set_title("Square lattice, cubic spline, h = 1.3Δp, ρ̄/ρ₀ = 0.95")
ax.legend(fontsize=8)
fig.tight_layout()
