"""The compiled operations the model and the terms call (through ``ctx.ops``).

One namespace, so that a test can run the same model and terms on another
implementation of the same operations (``tests/sph_oracle.py``, the numpy oracle) and
compare the rates to round-off.  A later physics family adds its compiled operations
here (or calls them directly if it needs no oracle).
"""
from .kernel_eval import pair_geometry
from .neighbours import find_pairs
from .terms.boundary import boundary_force
from .terms.elastic import particle_stress, stress_rate
from .terms.gradh import gradh_density, gradh_momentum
from .terms.pairpass import pair_pass
from .terms.pairsums import continuity_rate, summation_density, velocity_gradient, xsph_velocity
from .terms.rigid import body_sums

__all__ = ["pair_geometry", "find_pairs", "pair_pass", "gradh_density", "gradh_momentum",
           "continuity_rate", "summation_density", "velocity_gradient", "xsph_velocity",
           "boundary_force", "body_sums", "particle_stress", "stress_rate"]
