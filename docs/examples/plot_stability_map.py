"""
A stability map for your kernel
===============================

Which ε stabilise each branch at every wavevector, against h/Δp, for the Wendland C2
kernel on the hexagonal lattice at ρ̄ = 0.95ρ₀ (a coarse zone grid, for speed).
"""
import tempfile
from pathlib import Path

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

import dispersion
from dispersion.io import atomic_to_netcdf
from figures.maps import stability_map

ds = dispersion.critical_eps(kernel="wendland_c2", lattice=["square", "hexagonal"],
                             h_over_dp=[1.0, 1.2, 1.4, 1.6], n=[2.0, 4.0], rho_ratio=0.95,
                             model="full", k_points=16, refine_iters=8)
d = Path(tempfile.mkdtemp())
atomic_to_netcdf(ds, d / "map.nc")
png = stability_map(d / "map.nc", d / "map.png")
fig, ax = plt.subplots(figsize=(9, 9))
ax.imshow(mpimg.imread(png))
ax.axis("off")
fig.tight_layout()
