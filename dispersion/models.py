"""Which linearised SPH equations one call of the engine describes: the options and the operator.

Every public entry point (:func:`dispersion.omega2`, ``dynamical_matrix``, ``modes``,
``polarised_omega2``, :func:`dispersion.critical_eps`) takes one
:class:`dispersion.Physics` (validated when made, before any work) and builds one
operator model (:func:`dispersion.api.build_model`) that says which radial tables,
lattice sums, coefficients and terms of :mod:`dispersion.operator` make up D(k); this
module holds their common base and the fixed-h fluid:

* :class:`FluidModel` — the fluid with h fixed, (2.1)–(2.9) (today's engine, bit for bit);
* :class:`dispersion.variable_h.HModeModel` — h_a = η(m/ρ_a)^{1/d}: ``h_mode="variable"``
  (pair mean h, continuity or summation density) or ``"grad_h"`` (Ω_a terms;
  docs/variable_h.md);
* :class:`dispersion.elastic.SolidModel` — the elastic solid (4.6)–(4.14) with shear
  modulus μ, deviatoric prestress S̄ and the artificial stress (4.12)–(4.13)
  (docs/elastic_dispersion.md).

One assembly (:func:`dispersion.operator.assemble_xsph`), one sorted eigen-solver and one
whole-zone critical-ε search serve all of them: every D here is affine in ε.

Units: Δp = ρ₀ = c₀ = 1; stresses and μ in ρ₀c₀².
"""
from __future__ import annotations

import numpy as np

from . import k_derivatives as kd
from . import operator as op
from .lattice_sums import LATTICE_SUMS, h_tables, radial_tables
from .physics import Resolved

__all__ = ["OperatorModel", "FluidModel", "check_dp_f"]


def check_dp_f(kernel, dim, h, dp_f):
    """W(Δp_f, h) > 0 for every h, else f = W/W(Δp) is undefined (ValueError)."""
    if dp_f == 1.0:
        return
    w = kernel.W(float(dp_f), np.asarray(h, float), dim=dim)
    if np.any(w <= 0):
        bad = float(np.asarray(h, float)[w <= 0][0])
        raise ValueError(f"dp_f={dp_f!r} is beyond the kernel support at h_over_dp={bad!r}: "
                         "W(Δp) = 0, f undefined")


class OperatorModel:
    """What every operator model shares: the fluid's radial tables (with ``dp_f``), the mass
    ρ̄V, coefficients on the (ε, ρ̄, γ) grid, XSPH and the assembly."""

    layout = op.GRID
    spec = LATTICE_SUMS
    #: The one-branch models (``paper``, ``longitudinal``) are defined for the fluid only.
    projected = False

    def __init__(self, phys: Resolved):
        self.phys = phys

    def symmetric(self, local_R):
        return False

    def tables(self, kernel, dim, offsets, h, n):
        tab = radial_tables(kernel, dim, offsets, h, n)
        if self.phys.dp_f != 1.0:           # f = W/W(Δp_f): the base tables with that Δp
            ht = h_tables(kernel, dim, offsets, h, n, dp_f=self.phys.dp_f)
            tab["HR"], tab["gWf"] = ht["HR"], ht["gWf"]
        return tab

    def mass(self, kernel, lattice, params, mass):
        """(nr,) particle masses: ρ̄V or the given one."""
        rho = params["rho_ratio"]
        return rho * lattice.volume if mass is None else np.full_like(rho, float(mass))

    def take(self, coef, ih, ir, ig):
        """The coefficients of M parameter points (indices into h, ρ̄, γ), POINTS layout."""
        return op.take_points(coef, ir, ig)

    def invariant(self, lattice, coef):
        """D(gk) = g D(k) gᵀ for every point-group element g of the lattice (so the
        irreducible wedge of directions suffices)."""
        return True

    def chi(self, sums, coef, layout=None):
        """The XSPH factor χ (4.14) in the layout's form, None without XSPH."""
        if self.phys.xsph == 0.0:
            return None
        return op.xsph_factor(sums, coef, self.phys.xsph, layout or self.layout)

    def matrix(self, sums, coef, local_R, layout=None, *, xsph=True):
        """D from the sums and coefficients (any layout), with XSPH unless ``xsph`` False."""
        lay = layout or self.layout
        chi = self.chi(sums, coef, lay) if xsph else None
        return op.assemble_xsph(sums, coef, self.terms(local_R), lay, chi=chi,
                                summation=self.phys.density == "summation")

    def gradient_bound(self, tables, offsets, coef, local_R, order=1):
        """L ≥ ‖∂D/∂k‖₂ (H ≥ ‖∂²D/∂k²‖₂ for ``order`` 2) over the whole zone
        (:func:`dispersion.k_derivatives.gradient_bound`), (nh·nn, ne, nr, ng); without XSPH
        (ValueError with it)."""
        return kd.gradient_bound(tables, offsets, coef, self._no_xsph_terms(local_R), order)

    def gradient_at(self, tables, offsets, kvec, coef, local_R):
        """∂D/∂k_j at ``kvec`` (:func:`dispersion.k_derivatives.gradient_at`); without XSPH."""
        return kd.gradient_at(tables, offsets, kvec, coef, self._no_xsph_terms(local_R))

    def _no_xsph_terms(self, local_R):
        if self.phys.xsph != 0.0:
            raise ValueError("the k-derivatives of D with XSPH (xsph != 0) are not bounded "
                             "here")
        return self.terms(local_R)

    def attrs(self):
        p = self.phys
        out = {"h_mode": p.h_mode, "density": p.density}
        if p.dp_f != 1.0:
            out["dp_f"] = p.dp_f
        return out


class FluidModel(OperatorModel):
    """The fixed-h fluid: D = m[2Ā G_W + R̄ G_R] + m²(B t + κ t_f) tᵀ (:mod:`dispersion.operator`).

    Examples
    --------
    >>> from dispersion import Physics
    >>> from dispersion.api import build_model
    >>> m = build_model(Physics().resolve(2))
    >>> m.name, m.symmetric(local_R=False), m.symmetric(local_R=True)
    ('fluid', True, False)
    """

    name = "fluid"
    projected = True

    def symmetric(self, local_R):
        return not local_R

    def coefficients(self, params, eos, mass, tables, *, local_R):
        return op.fluid_coefficients(params, eos, mass, positive_term=self.phys.positive_term,
                                     local_R=local_R)

    def terms(self, local_R):
        return op.fluid_terms(local_R)

    def cs2_ref(self, coef):
        """(nr, ng) reference ω²/k² of the long-wave longitudinal branch: c_s² (3.10)."""
        return coef.cs2[0]
