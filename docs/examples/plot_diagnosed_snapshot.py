"""
Diagnosing a particle configuration
===================================

Will *these* particles clump, where and how fast?  :func:`dispersion.particle_modes`
linearises the SPH equations about a given configuration and returns its fastest-growing
modes.  Here: a 16 × 16 square lattice in tension (summation density ρ̄ = 0.95 ρ₀,
periodic box, cubic spline, h = 1.3 Δp, Tait EOS), perfect and jittered by 0.1 Δp, without
and with the artificial pressure (ε = 0 and 0.2).  The table printed below gives the
fastest growth rate, the mode's wavelength and its participation (the share of particles
that move: 1 for a lattice wave, small for a local clump).  The figure shows the jittered
state at ε = 0.2, coloured by the amplitude of its fastest mode, with arrows for the
displacement.  ``python -m studies.diagnose FILE`` does the same for a saved snapshot.
"""
import matplotlib.pyplot as plt
import numpy as np

import dispersion
from dispersion.lattices import get_lattice

lattice, box = get_lattice("square").supercell(16)
jittered = np.mod(lattice + 0.1 * np.random.default_rng(0).standard_normal(lattice.shape),
                  box)
mass = dispersion.summation_mass(kernel="cubic_spline", lattice="square", h_over_dp=1.3,
                                 rho_ratio=0.95)
kw = dict(mass=mass, h=1.3, dp=1.0, box=box, kernel="cubic_spline", n_modes=6)

print(f"{'state':9} {'eps':>4} {'growth c0/dp':>12} {'wavelength dp':>13} "
      f"{'participation':>13}")
for name, x in (("perfect", lattice), ("jittered", jittered)):
    for eps in (0.0, 0.2):
        ds = dispersion.particle_modes(x, eps=eps, **kw)
        print(f"{name:9} {eps:4.1f} {float(ds.growth[0]):12.3f} "
              f"{float(ds.wavelength[0]):13.2f} {float(ds.participation[0]):13.3f}")

u = ds.displacement[0].values            # the last one: jittered, eps = 0.2
amp = np.linalg.norm(u, axis=1)
fig, ax = plt.subplots(figsize=(6.4, 5.6))
sc = ax.scatter(jittered[:, 0], jittered[:, 1], c=amp / amp.max(), s=30, cmap="viridis")
big = amp > 0.1 * amp.max()
ax.quiver(jittered[big, 0], jittered[big, 1], u[big, 0], u[big, 1], color="crimson",
          width=0.004)
ax.set_aspect("equal")
ax.set_xlabel("x / Δp")
ax.set_ylabel("y / Δp")
fig.colorbar(sc, ax=ax, label="|displacement| of the fastest mode / max")
g = float(ds.growth[0])
ax.set_title(f"jittered lattice, ρ̄ = 0.95ρ₀, ε = 0.2: fastest growth {g:.3f} c₀/Δp\n"
             f"(e-folding {1 / g:.1f} Δp/c₀), participation "
             f"{float(ds.participation[0]):.3f}", fontsize=9)
fig.tight_layout()
