"""Fluid terms: equation of state, momentum with artificial pressure, Monaghan viscosity.

Pure functions of named arrays (pair index arrays ``i < j``, component-first (d, npair)
pair vectors, see :mod:`simulate.terms.pairsums`) and the :class:`Term` objects that
adapt them to the evaluation context.

References: Monaghan (2000) J. Comput. Phys. 159 — momentum (2.1), artificial pressure
(2.3)–(2.9), Tait EOS (2.2), linear EOS (4.1); Monaghan (1992) ARA&A 30 for the
viscosity Π_ab.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from dispersion.artificial_pressure import indexed_pair_R
from dispersion.eos import get_eos
from dispersion.eos import rho as _rho_sym

from .base import Term, check_num, register
from .pairsums import ipow

__all__ = ["pair_pressure_coefficient", "artificial_pressure_coefficient", "viscosity_Pi",
           "internal_energy", "EquationOfState", "Momentum", "Viscosity"]


# --------------------------------------------------------------------------- pure functions
def pair_pressure_coefficient(P, rho, i, j):
    """P_a/ρ_a² + P_b/ρ_b² per pair (2.1)."""
    A = P / rho**2
    return np.take(A, i) + np.take(A, j)


def artificial_pressure_coefficient(P, rho, W, W_dp, i, j, *, eps, n, positive_term=True,
                                    A_pair=None):
    """R_ab f_ab^n with f_ab = W_ab/W(Δp) (2.3)–(2.9); R_ab from
    :func:`dispersion.artificial_pressure.indexed_pair_R`.

    Returns ``(Rf, R)`` per pair.
    """
    R = indexed_pair_R(P, rho, i, j, eps, positive_term=positive_term, A_pair=A_pair)
    return R * ipow(W / W_dp, n), R


def viscosity_Pi(vij, dx, r2, h, c, rho, i, j, *, alpha, beta, always_on=False):
    """Monaghan's artificial viscosity Π_ab and μ_ab (Monaghan 1992 eq. 4.1).

    Π_ab = (−α c̄_ab μ_ab + β μ_ab²)/ρ̄_ab, μ_ab = h_ab v_ab·r_ab/(r_ab² + 0.01 h_ab²),
    applied to approaching pairs (v_ab·r_ab < 0) only, or to every pair if
    ``always_on`` (as Monaghan 2000 does for the 1D expansion).
    """
    vr = np.einsum("kp,kp->p", vij, dx)
    mu = h * vr / (r2 + 0.01 * h**2)
    cbar = 0.5 * (np.take(c, i) + np.take(c, j))
    rbar = 0.5 * (np.take(rho, i) + np.take(rho, j))
    Pi = (-alpha * cbar * mu + beta * mu**2) / rbar
    if not always_on:
        approaching = vr < 0
        Pi = np.where(approaching, Pi, 0.0)
        mu = np.where(approaching, mu, 0.0)
    return Pi, mu


@functools.cache
def _u_expr(eos_name):
    e = get_eos(eos_name)
    return sp.integrate(e.expr / _rho_sym**2, _rho_sym)


@functools.cache
def _u_fn(eos_name):
    from dispersion.eos import c0, gamma, rho0
    return sp.lambdify((_rho_sym, rho0, c0, gamma), _u_expr(eos_name), "numpy")


def internal_energy(rho, *, eos, rho0, c0, gamma):
    """Specific internal energy u(ρ) = ∫_{ρ0}^{ρ} P/ρ'² dρ' of a barotropic EOS.

    Derived by sympy from the EOS expression in :mod:`dispersion.eos`, so
    du/dρ = P/ρ² holds exactly (the energy budget of continuity + momentum).

    Examples
    --------
    >>> float(internal_energy(1.0, eos="linear", rho0=1.0, c0=1.0, gamma=7.0))
    0.0
    """
    name = get_eos(eos).name
    f = _u_fn(name)
    return np.asarray(f(np.asarray(rho, float), rho0, c0, gamma) - _u_ref(name, rho0, c0, gamma),
                      dtype=float)


@functools.lru_cache(maxsize=64)
def _u_ref(eos_name, rho0, c0, gamma):
    """The integration constant f(ρ0) of :func:`internal_energy` (the same every step)."""
    return _u_fn(eos_name)(rho0, rho0, c0, gamma)


@functools.lru_cache(maxsize=64)
def _kernel_at_dp(kernel, h, h_over_dp):
    """W(Δp, h), Δp = h/h_over_dp, as a read-only 1-element array (uniform h: the same
    every evaluation)."""
    hp = np.array([h])
    out = kernel(hp / h_over_dp, hp)[0]
    out.setflags(write=False)
    return out


def _masked(x, mask):
    return x if mask is None else np.where(mask, x, 0.0)


# --------------------------------------------------------------------------- terms
@register
@dataclass(frozen=True)
class EquationOfState(Term):
    """P and c from :mod:`dispersion.eos` (Tait 2.2 or linear 4.1); the potential of the
    pressure forces is the internal energy E_int = Σ_a m_a u(ρ_a)."""

    eos: str = "tait"
    rho0: float = 1.0       # reference density
    c0: float = 1.0         # sound speed at rho0
    gamma: float = 7.0      # Tait exponent (ignored by the linear EOS)
    stage = "eos"
    name = "eos"
    provides = ("P", "c")
    potential = "E_int"
    outputs = ("P",)

    def __post_init__(self):
        get_eos(self.eos)
        check_num("rho0", self.rho0, low=0, strict=True)
        check_num("c0", self.c0, low=0, strict=True)
        check_num("gamma", self.gamma, low=0, strict=True)

    def __call__(self, ctx):
        e = get_eos(self.eos)
        kw = dict(rho0=self.rho0, c0=self.c0, gamma=self.gamma)
        ctx.aux["P"] = e.pressure(ctx.rho, **kw)
        ctx.aux["c"] = np.sqrt(np.maximum(e.sound_speed2(ctx.rho, **kw), 0.0))
        # internal energy of the recorded state, evaluated only when the solver records
        # diagnostics
        def e_int():
            s = ctx.recorded
            rho = ctx.rho if s is None else s.rho
            return float(np.sum(ctx.state.m * internal_energy(rho, eos=self.eos, **kw)))

        ctx.deferred["E_int"] = e_int


@register
@dataclass(frozen=True)
class Momentum(Term):
    """Pressure and artificial-pressure part of the pair coefficient (2.1), (2.4).

    Adds P_a/ρ_a² + P_b/ρ_b² + R_ab f_ab^n, f_ab = W(r_ab, h_ab)/W(Δp_ab, h_ab),
    Δp_ab = h_ab / ``h_over_dp``.  ``R_from="frozen"`` evaluates R_ab from the
    state fields ``P_R`` and ``rho_R`` (e.g. the unperturbed lattice) instead of
    the local pressures — the linearisation with R frozen.  Energy: the frozen-R
    potential Σ m_a m_b R_ab W_ab f_ab^n/(n + 1) of the artificial pressure (``E_ap``)
    and the rate of work of its forces (``P_ap``, integrated as ``W_ap``).
    """

    eps: float = 0.0            # artificial-pressure coefficient ε (2.8); 0 = off
    n: float = 4.0              # exponent of f (2.4)
    h_over_dp: float = 1.3      # h/Δp, gives the Δp of f = W(r)/W(Δp) (2.3)
    positive_term: bool = True  # the 0.01 positive-pressure term (2.9)
    R_from: str = "local"       # "local" (the algorithm, 2.8) or "frozen" (state P_R, rho_R)
    stage = "pair"
    name = "momentum"
    needs = ("P",)
    potential = "E_ap"
    work = ("W_ap", "P_ap")
    on_kind = "pairs"

    def __post_init__(self):
        check_num("eps", self.eps, low=0)
        check_num("n", self.n, low=0)
        check_num("h_over_dp", self.h_over_dp, low=0, strict=True)
        if self.R_from not in ("local", "frozen"):
            raise ValueError(f"R_from must be 'local' or 'frozen', got {self.R_from!r}")

    @property
    def reads(self):
        return ("P_R", "rho_R") if self.R_from == "frozen" else ()

    def __call__(self, ctx):
        P, rho, i, j = ctx.aux["P"], ctx.rho, ctx.i, ctx.j
        mask = ctx.pair_mask(self.on)
        coef = pair_pressure_coefficient(P, rho, i, j)
        if self.eps > 0 or self.positive_term:
            hp = ctx.h_pair
            if hp.size and (ctx.uniform_h or hp[0] == hp.min() == hp.max()):  # one value
                W_dp = _kernel_at_dp(ctx.kernel, float(hp[0]), float(self.h_over_dp))
            else:
                W_dp = ctx.kernel(hp / self.h_over_dp, hp)[0]
            if self.R_from == "frozen":
                PR, rR, A_pair = ctx.state.P_R, ctx.state.rho_R, None
            else:
                PR, rR, A_pair = P, rho, coef               # P_a/ρ_a² + P_b/ρ_b² again
            Rf, R = artificial_pressure_coefficient(PR, rR, ctx.W, W_dp, i, j, eps=self.eps,
                                                    n=self.n, positive_term=self.positive_term,
                                                    A_pair=A_pair)
            Rf = _masked(Rf, mask)
            coef = coef + Rf
            # potential of the frozen-R pair force: R W^{n+1} / ((n+1) W(Δp)^n)
            ctx.deferred["E_ap"] = lambda: float(np.sum(ctx.m_i * ctx.m_j * Rf * ctx.W
                                                       / (self.n + 1)))
            # rate of work of the artificial-pressure forces (exact budget for local R)
            ctx.deferred["P_ap"] = lambda: float(-np.sum(ctx.m_i * ctx.m_j * Rf * ctx.vij_dot_gW))
        ctx.add_pair_coef(_masked(coef, mask))


@register
@dataclass(frozen=True)
class Viscosity(Term):
    """Monaghan artificial viscosity Π_ab added to the pair coefficient (2.1); the rate of
    work of its forces is ``P_visc`` (integrated as ``E_visc``)."""

    alpha: float = 0.01         # linear (bulk) coefficient α
    beta: float = 0.02          # quadratic coefficient β
    always_on: bool = False     # True: also for receding pairs (the 1D expansion test)
    stage = "pair"
    name = "viscosity"
    needs = ("c",)
    provides = ("mu_max", "visc")
    work = ("E_visc", "P_visc")
    on_kind = "pairs"

    def __post_init__(self):
        check_num("alpha", self.alpha, low=0)
        check_num("beta", self.beta, low=0)

    def __call__(self, ctx):
        r2 = ctx.r**2
        hp = ctx.h_pair[0] if ctx.uniform_h and ctx.h_pair.size else ctx.h_pair
        Pi, mu = viscosity_Pi(ctx.vij, ctx.dx, r2, hp, ctx.aux["c"], ctx.rho,
                              ctx.i, ctx.j, alpha=self.alpha, beta=self.beta,
                              always_on=self.always_on)
        mask = ctx.pair_mask(self.on)
        Pi, mu = _masked(Pi, mask), _masked(mu, mask)
        ctx.aux["mu_max"] = float(np.max(np.abs(mu), initial=0.0))
        ctx.aux["visc"] = (self.alpha, self.beta)
        # rate of work of the viscous forces (dissipation when < 0)
        ctx.deferred["P_visc"] = lambda: float(-np.sum(ctx.m_i * ctx.m_j * Pi * ctx.vij_dot_gW))
        ctx.add_pair_coef(Pi)
