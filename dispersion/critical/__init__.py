"""The exact critical-ε search of a perfect lattice: every stable ε over the whole zone.

D(k; ε) = D₀(k) + εD₁(k) is affine in ε, so the ε axis is classified exactly at each
wavevector and the union of the unstable ε is made complete over the irreducible zone.
The public entry is :func:`critical_eps` (also :func:`dispersion.critical_eps`).

Module map
----------
``api``         :func:`critical_eps` — the inputs, the search, the Dataset it returns.
``args``        the input checks of :func:`critical_eps` (every value, before any work).
``zone``        the wavevector side: D₀, D₁ at any k, the grids over the zone, refinement.
``eps_window``  the ε axis at one wavevector, classified exactly (ε-polynomials, windows).
``compiled``    that classification for 1×1 and 2×2 D, and grid helpers, in compiled loops.
``search``      the whole-zone search: grid, complex bands, bubbles, every end refined.
``bands``       complex bands along degeneracy curves and the search's small helpers.
``lines``       the wedge's mirror lines and zone edge, sampled just inside and refined.
``witness``     a wavevector unstable just outside every end of every stable interval.
``modes``       what is reported about modes: growth, polarisation, sound-speed change.
"""
from .api import brillouin_kmax, critical_eps, eps_intervals, stable_window
from .args import check_critical_args

__all__ = ["critical_eps", "check_critical_args", "brillouin_kmax", "eps_intervals",
           "stable_window"]
