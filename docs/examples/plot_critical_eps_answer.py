"""
The critical-ε answer for one kernel and lattice
================================================

What ``tensile eps`` prints: the stable ε set over the whole Brillouin zone, the
recommended ε and, at ε = 0.2, stable or the fastest-growing mode.
"""
from studies._tensile import answer, words

for lattice in ("hexagonal", "square"):
    print(words(answer(kernel="wendland_c2", lattice=lattice, h_over_dp=1.3,
                        rho_ratio=0.95, eps=0.2, k_points=24, refine_iters=10)))
    print()
