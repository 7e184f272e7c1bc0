"""Which linearised SPH equations one call of the engine describes: the options and the operator.

Every public entry point (:func:`dispersion.omega2`, ``dynamical_matrix``, ``modes``,
``polarised_omega2``, :func:`dispersion.critical_eps`) takes the same physics options,
validated here (:func:`physics`) before any work, and builds one operator model
(:func:`build_model`) that says which radial tables, lattice sums, coefficients and terms
of :mod:`dispersion.operator` make up D(k):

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

from dataclasses import dataclass
from numbers import Real

import numpy as np

from . import operator as op
from .checks import check_flag
from .lattice_sums import LATTICE_SUMS, radial_tables

__all__ = ["H_MODES", "DENSITIES", "STRESS_RULES", "Physics", "physics", "build_model",
           "OperatorModel", "FluidModel", "check_number", "check_dp_f"]

#: Smoothing-length rules: fixed h; h_a = η(m/ρ_a)^{1/d} with the pair mean h_ab
#: (``variable``); h and ρ solved together with the Ω_a terms (``grad_h``).
H_MODES = ("fixed", "variable", "grad_h")
#: Density rules: continuity (3.2) or summation.
DENSITIES = ("continuity", "summation")
#: Artificial-stress rules of a solid: (4.13) as printed, or principal axes (Gray,
#: Monaghan & Swift 2001).
STRESS_RULES = ("component", "principal")


def check_number(name, value, *, low=None, high=None, strict_low=False):
    """A finite real number (never a bool or a string) within the bounds.

    Examples
    --------
    >>> check_number("mu", 0.22, low=0.0)
    0.22
    >>> check_number("mu", True, low=0.0)
    Traceback (most recent call last):
    ...
    ValueError: mu must be a number, got True
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Real, np.number)) \
            or isinstance(value, complex):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (v <= low if strict_low else v < low):
        raise ValueError(f"{name} must be {'>' if strict_low else '>='} {low}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high}, got {value!r}")
    return v


def _choice(name, value, options, *, allow_none=False):
    if allow_none and value is None:
        return None
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; choose one of {list(options)}")
    return value


def _stress(stress, dim):
    if stress is None:
        return None
    if isinstance(stress, (str, bytes, bool, np.bool_)):
        raise ValueError(f"stress must be a {dim}x{dim} array in rho0*c0^2, got {stress!r}")
    try:
        S = np.array(stress, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"stress must be a {dim}x{dim} array in rho0*c0^2, got {stress!r}"
                         ) from None
    if np.asarray(stress).dtype == bool:
        raise ValueError(f"stress must be numbers, not bools: {stress!r}")
    if S.shape != (dim, dim):
        raise ValueError(f"stress must be a {dim}x{dim} array (the deviatoric prestress S̄ "
                         f"in rho0*c0^2), got shape {S.shape}")
    if not np.all(np.isfinite(S)):
        raise ValueError(f"stress must be finite, got {stress!r}")
    if np.max(np.abs(S - S.T)) > 1e-14 * max(1.0, float(np.max(np.abs(S)))):
        raise ValueError(f"stress must be symmetric, got {S.tolist()!r}")
    return 0.5 * (S + S.T)


@dataclass(frozen=True)
class Physics:
    """The validated physics options of one call (see :func:`physics`)."""

    dim: int
    h_mode: str
    density: str                # resolved: "continuity" or "summation"
    dp_follows_h: bool
    dp_f: float
    solid: bool
    mu: float
    stress: np.ndarray          # (d, d) S̄ (zeros for a fluid)
    stress_rule: str            # "" for a fluid
    trace_factor: float
    switch_slope: float
    positive_term: bool
    xsph: float

    @property
    def uniform_xsph(self):
        """χ multiplies the whole D: summation density and no stress-driven terms (a
        fluid), so every term follows the positions."""
        return self.density == "summation" and not self.solid


def physics(*, dim, h_mode="fixed", density=None, dp_follows_h=True, dp_f=1.0, mu=0.0,
            stress=None, stress_rule=None, trace_factor=1 / 3, switch_slope=0.0,
            positive_term=None, xsph=0.0) -> Physics:
    """Validate and resolve the physics options (cheap; before any work).

    Parameters
    ----------
    dim : int
        Dimension of the lattice.
    h_mode : {"fixed", "variable", "grad_h"}
        Fixed h (default), h_a = η(m/ρ_a)^{1/d} with the pair mean h, or grad-h (Ω_a).
    density : {None, "continuity", "summation"}
        None: ``summation`` for the fixed-h fluid (χ of XSPH multiplies D, as always; at
        fixed h the two densities give the same D without XSPH) and for ``grad_h`` (it has
        no continuity form), ``continuity`` for ``variable`` and for solids (the scenes').
    dp_follows_h : bool
        Δp of f = W/W(Δp) (2.3) follows h (Δp = h/η) or stays fixed (h modes only).
    dp_f : float > 0
        Δp of f at the unperturbed lattice, in lattice spacings (1: the spacing).
    mu : float >= 0
        Shear modulus in ρ₀c₀² (0: no shear stiffness).
    stress : None or (d, d) array
        Deviatoric prestress S̄ in ρ₀c₀² (symmetric); the total stress is σ̄ = −P̄I + S̄ with
        P̄ from ``rho_ratio`` and the EOS.
    stress_rule : {None, "component", "principal"}
        Artificial-stress rule of a solid (None: ``component`` (4.13) as printed).
    trace_factor : float in [0, 1]
        t_f of (4.8): 1/3 as printed, 1/2 for a strictly 2D deviator (solids).
    switch_slope : float in [0, 1]
        Slope of the stress rule where a stress component (or principal stress) is exactly
        zero (:mod:`dispersion.artificial_stress`; solids, R local).
    positive_term : None or bool
        The 0.01 positive-pressure term (2.9) of the fluid rule; None: True for a fluid.
        The artificial-stress rules of a solid have no such term (True is refused).
    xsph : float >= 0
        XSPH coefficient ε_X of (4.14).

    The operator is a **solid** when ``mu > 0``, ``stress`` is non-zero or a
    ``stress_rule`` is given; otherwise the fluid (2.1)–(2.9), so with ``mu=0`` and zero
    ``stress`` every result is the fluid's.

    Examples
    --------
    >>> p = physics(dim=2)
    >>> p.solid, p.density, p.positive_term
    (False, 'summation', True)
    >>> physics(dim=2, mu=0.22).density
    'continuity'
    >>> physics(dim=2, h_mode="grad_h", density="continuity")
    Traceback (most recent call last):
    ...
    ValueError: h_mode='grad_h' solves h and the summation density together: density must be 'summation', got 'continuity'
    """
    h_mode = _choice("h_mode", h_mode, H_MODES)
    density = _choice("density", density, DENSITIES, allow_none=True)
    follows = check_flag("dp_follows_h", dp_follows_h)
    dpf = check_number("dp_f", dp_f, low=0.0, strict_low=True)
    mu_v = check_number("mu", mu, low=0.0)
    S = _stress(stress, dim)
    rule = _choice("stress_rule", stress_rule, STRESS_RULES, allow_none=True)
    tf = check_number("trace_factor", trace_factor, low=0.0, high=1.0)
    sl = check_number("switch_slope", switch_slope, low=0.0, high=1.0)
    pt = None if positive_term is None else check_flag("positive_term", positive_term)
    xs = check_number("xsph", xsph, low=0.0)
    solid = mu_v > 0 or (S is not None and bool(np.any(S != 0))) or rule is not None
    if h_mode == "grad_h" and density not in (None, "summation"):
        raise ValueError("h_mode='grad_h' solves h and the summation density together: "
                         f"density must be 'summation', got {density!r}")
    if solid:
        if h_mode != "fixed":
            raise ValueError(f"h_mode={h_mode!r} is derived for fluids only: a solid (mu > 0, "
                             "a stress or a stress_rule) needs h_mode='fixed'")
        if pt:
            raise ValueError("positive_term=True: the artificial-stress rules of a solid "
                             "(4.13) have no positive-pressure term (2.9); leave it None")
    if density is None:
        density = ("summation" if h_mode == "grad_h" or (h_mode == "fixed" and not solid)
                   else "continuity")
    return Physics(dim=dim, h_mode=h_mode, density=density, dp_follows_h=follows, dp_f=dpf,
                   solid=solid, mu=mu_v, stress=np.zeros((dim, dim)) if S is None else S,
                   stress_rule=(rule or "component") if solid else "", trace_factor=tf,
                   switch_slope=sl, positive_term=(True if pt is None else pt) and not solid,
                   xsph=xs)


def check_dp_f(kernel, dim, h, dp_f):
    """W(Δp_f, h) > 0 for every h, else f = W/W(Δp) is undefined (ValueError)."""
    if dp_f == 1.0:
        return
    w = kernel.W(float(dp_f), np.asarray(h, float), dim=dim)
    if np.any(w <= 0):
        bad = float(np.asarray(h, float)[w <= 0][0])
        raise ValueError(f"dp_f={dp_f!r} is beyond the kernel support at h_over_dp={bad!r}: "
                         "W(Δp) = 0, f undefined")


def build_model(phys: Physics):
    """The operator model of the options: :class:`FluidModel`, an h mode or a solid."""
    if phys.solid:
        from .elastic import SolidModel
        return SolidModel(phys)
    if phys.h_mode != "fixed":
        from .variable_h import HModeModel
        return HModeModel(phys)
    return FluidModel(phys)


class OperatorModel:
    """What every operator model shares: the fluid's radial tables (with ``dp_f``), the mass
    ρ̄V, coefficients on the (ε, ρ̄, γ) grid, XSPH and the assembly."""

    layout = op.GRID
    spec = LATTICE_SUMS
    #: The one-branch models (``paper``, ``longitudinal``) are defined for the fluid only.
    projected = False

    def __init__(self, phys: Physics):
        self.phys = phys

    def symmetric(self, local_R):
        return False

    def tables(self, kernel, dim, offsets, h, n):
        tab = radial_tables(kernel, dim, offsets, h, n)
        if self.phys.dp_f != 1.0:           # f = W/W(Δp_f): the base tables with that Δp
            from .variable_h import h_tables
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
    >>> m = build_model(physics(dim=2))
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
