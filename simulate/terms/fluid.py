"""Fluid terms: equation of state, momentum with artificial pressure, Monaghan viscosity.

The EOS is evaluated per particle from the one sympy expression of :mod:`dispersion.eos`;
momentum (pressure + artificial pressure) and viscosity hand their per-particle data to
the model's pair pass (:mod:`simulate.terms.pairpass`), which evaluates Π_ab and
R_ab f^n in its loop (the AP pair rule compiled from :mod:`dispersion.artificial_pressure`).

References: Monaghan (2000) J. Comput. Phys. 159 — momentum (2.1), artificial pressure
(2.3)–(2.9), Tait EOS (2.2), linear EOS (4.1); Monaghan (1992) ARA&A 30 for the
viscosity Π_ab.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from dispersion.artificial_pressure import particle_R
from dispersion.eos import get_eos
from dispersion.eos import rho as _rho_sym

from .base import Term, check_num, check_R_from, register
from .pairpass import PressureSource, ViscositySource

__all__ = ["internal_energy", "EquationOfState", "Momentum", "Viscosity"]


# --------------------------------------------------------------------------- pure functions
@functools.cache
def _u_expr(eos_name):
    e = get_eos(eos_name)
    # expanded first: a sum of powers, integrated term by term (10x faster than sympy's
    # heuristic Risch on the Tait fraction, 0.2 s against 2 s)
    return sp.integrate(sp.expand(e.expr / _rho_sym**2), _rho_sym)


@functools.cache
def _u_fn(eos_name):
    from dispersion.eos import c0, gamma, rho0
    return sp.lambdify((_rho_sym, rho0, c0, gamma), _u_expr(eos_name), "numpy")


@functools.cache
def _generic_fns(eos_name):
    """P(ρ; ρ0, c0, γ) and dP/dρ lambdified from the expression in :mod:`dispersion.eos`
    with the parameters as arguments (the same operations as the engine's)."""
    from dispersion.eos import c0, gamma, rho0
    e = get_eos(eos_name)
    args = (_rho_sym, rho0, c0, gamma)
    return (sp.lambdify(args, e.expr, "numpy"),
            sp.lambdify(args, sp.diff(e.expr, _rho_sym), "numpy"))


@functools.lru_cache(maxsize=64)
def _eos_fns(eos_name, rho0_, c0_, gamma_):
    """P(ρ), c²(ρ) = dP/dρ and u(ρ) − u(ρ0) of one EOS at given parameters, from the
    expression in :mod:`dispersion.eos`: P and c² called with scalar parameters (no
    broadcasting, 3x faster than the engine's wrappers, the same values); u with the
    parameters substituted as exact rationals (the Piecewise of u in γ resolved, and no
    15-digit constants)."""
    from dispersion.eos import c0, gamma, rho0
    fP, fc2 = _generic_fns(eos_name)
    sub = {sym: sp.nsimplify(val, rational=True)
           for sym, val in ((rho0, rho0_), (c0, c0_), (gamma, gamma_))}
    u = sp.piecewise_fold(_u_expr(eos_name).subs(sub))
    fu = sp.lambdify(_rho_sym, u, "numpy")
    u0 = float(fu(float(rho0_)))

    def pressure(r):
        out = fP(r, rho0_, c0_, gamma_)
        return out if np.ndim(out) else np.full_like(r, out)

    def sound_speed2(r):
        out = fc2(r, rho0_, c0_, gamma_)            # a constant for the linear EOS
        return out if np.ndim(out) else np.full_like(r, out)

    def energy(r):
        return np.asarray(fu(r), dtype=float) - u0

    return pressure, sound_speed2, energy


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
    return _eos_fns(name, float(rho0), float(c0), float(gamma))[2](np.asarray(rho, float))


@functools.lru_cache(maxsize=64)
def _kernel_at(kernel, r, h):
    """W(r, h) as a read-only 1-element array (uniform h, fixed Δp of f)."""
    out = kernel(np.array([r]), np.array([h]))[0]
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _kernel_at_dp(kernel, h, h_over_dp):
    """W(Δp, h), Δp = h/h_over_dp, as a read-only 1-element array (uniform h: the same
    every evaluation)."""
    hp = np.array([h])
    out = kernel(hp / h_over_dp, hp)[0]
    out.setflags(write=False)
    return out


# --------------------------------------------------------------------------- terms
@register
@dataclass(frozen=True)
class EquationOfState(Term):
    """P and c from :mod:`dispersion.eos` (Tait 2.2, linear 4.1, polytropic, isothermal); the potential of the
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
        pressure, sound_speed2, energy = _eos_fns(get_eos(self.eos).name, float(self.rho0),
                                                  float(self.c0), float(self.gamma))
        ctx.aux["P"] = pressure(ctx.rho)
        ctx.aux["c"] = np.sqrt(np.maximum(sound_speed2(ctx.rho), 0.0))

        # internal energy of the recorded state, evaluated only when the solver records
        # diagnostics
        def e_int():
            s = ctx.recorded
            rho = ctx.rho if s is None else s.rho
            return float(np.sum(ctx.state.m * energy(rho)))

        ctx.deferred["E_int"] = e_int


@register
@dataclass(frozen=True)
class Momentum(Term):
    """Pressure and artificial-pressure part of the pair coefficient (2.1), (2.4).

    Adds P_a/ρ_a² + P_b/ρ_b² + R_ab f_ab^n, f_ab = W(r_ab, h_ab)/W(Δp_ab, h_ab),
    Δp_ab = h_ab / ``h_over_dp`` (``dp_follows_h=True``: Δp of f follows h) or the fixed
    ``dp`` (``dp_follows_h=False``).  ``R_from="frozen"`` evaluates R_ab from the
    state fields ``P_R`` and ``rho_R`` (e.g. the unperturbed lattice) instead of
    the local pressures — the linearisation with R frozen.  Energy: the frozen-R
    potential Σ m_a m_b R_ab W_ab f_ab^n/(n + 1) of the artificial pressure (``E_ap``)
    and the rate of work of its forces (``P_ap``, integrated as ``W_ap``).

    With the grad-h smoothing rule (:class:`simulate.smoothing.GradH`, which provides
    Ω_a) it is the grad-h momentum equation instead (Springel & Hernquist 2002;
    Price 2012; ``docs/variable_h.md``): −Σ_b m_b [(A_a/Ω_a + ½R_ab f_a^n) ∇_aW(r_ab, h_a)
    + (A_b/Ω_b + ½R_ab f_b^n) ∇_aW(r_ab, h_b)], f_a = W(r_ab, h_a)/W(Δp_a, h_a) with
    Δp_a = h_a/``h_over_dp`` or ``dp``, in its own compiled pass
    (:func:`simulate.terms.gradh.gradh_momentum`).
    """

    eps: float = 0.0            # artificial-pressure coefficient ε (2.8); 0 = off
    n: float = 4.0              # exponent of f (2.4)
    h_over_dp: float = 1.3      # h/Δp, gives the Δp of f = W(r)/W(Δp) (2.3)
    positive_term: bool = True  # the 0.01 positive-pressure term (2.9)
    R_from: str = "local"       # "local" (the algorithm, 2.8) or "frozen" (state P_R, rho_R)
    dp_follows_h: bool = True   # Δp of f = h/h_over_dp (True) or the fixed dp (False)
    dp: float | None = None     # the fixed Δp of f (dp_follows_h=False only)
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
        check_R_from(self.R_from)
        if not isinstance(self.dp_follows_h, (bool, np.bool_)):
            raise ValueError(f"dp_follows_h must be True or False, got {self.dp_follows_h!r}")
        if self.dp_follows_h:
            if self.dp is not None:
                raise ValueError(f"dp={self.dp!r} is the fixed Δp of f: it needs "
                                 "dp_follows_h=False (with True Δp = h/h_over_dp)")
        else:
            if self.dp is None:
                raise ValueError("dp_follows_h=False needs dp, the fixed Δp of f (2.3)")
            check_num("dp", self.dp, low=0, strict=True)

    @property
    def reads(self):
        return ("P_R", "rho_R") if self.R_from == "frozen" else ()

    def _W_dp(self, ctx):
        """W(Δp, h) of f per pair (or one value for uniform h)."""
        if self.dp_follows_h:
            if ctx.uniform_h:
                return _kernel_at_dp(ctx.kernel, float(ctx.h[0]), float(self.h_over_dp))
            hp = ctx.h_pair
            return ctx.kernel(hp / self.h_over_dp, hp)[0]
        if ctx.uniform_h:
            W_dp = _kernel_at(ctx.kernel, float(self.dp), float(ctx.h[0]))
        else:
            W_dp = ctx.kernel(float(self.dp), ctx.h_pair)[0]
        if not np.all(W_dp > 0):
            raise ValueError(f"dp={self.dp!r} is beyond the kernel support of some pair "
                             f"(h down to {float(np.min(ctx.h)):.4g}): W(dp, h) = 0, f undefined")
        return W_dp

    def __call__(self, ctx):
        P, rho, s = ctx.aux["P"], ctx.rho, ctx.state
        with_ap = self.eps > 0 or self.positive_term
        grad_h = "omega" in ctx.aux               # the grad-h rule solved h, ρ and Ω
        W_dp = np.ones(1)
        if with_ap and not grad_h:
            W_dp = self._W_dp(ctx)
        A = P / rho**2
        if self.R_from == "frozen":
            PR, rR = s.P_R, s.rho_R
            AR = PR / rR**2
        else:
            PR, rR, AR = P, rho, A
        # per particle: P/ρ², R_a (2.8), the P/ρ² of the R-source and its sign
        pdata = np.empty((s.n, 4))
        pdata[:, 0] = A
        pdata[:, 1] = particle_R(PR, rR, self.eps)
        pdata[:, 2] = AR
        pdata[:, 3] = PR > 0
        if grad_h:
            self._grad_h(ctx, pdata, with_ap)
            return
        # E_ap (frozen-R potential R W^{n+1}/((n+1) W(Δp)^n)) and P_ap (rate of work of the
        # AP forces, exact budget for local R) come out of the pair pass
        ctx.add_source("pressure", PressureSource(pdata, W_dp, self.n, self.positive_term,
                                                  with_ap, ctx.kind_pair_matrix(self.on)))

    def _grad_h(self, ctx, pdata, with_ap):
        """The grad-h momentum equation (its own pass; E_ap, P_ap from it)."""
        s, h = ctx.state, ctx.h
        wdp = np.ones_like(h)
        if with_ap:
            dpa = h / self.h_over_dp if self.dp_follows_h else np.full_like(h, self.dp)
            wdp = ctx.kernel(dpa, h)[0]
            if not np.all(wdp > 0):
                raise ValueError(f"Δp of f is beyond the kernel support at h down to "
                                 f"{float(np.min(h)):.4g}: W(dp, h) = 0, f undefined")
        out = ctx.ops.gradh_momentum(ctx.kernel, s.m, s.x, s.v, ctx.box, ctx.i, ctx.j, h,
                                     pdata=pdata, omega=ctx.aux["omega"], wdp=wdp, n=self.n,
                                     positive_term=self.positive_term, with_ap=with_ap,
                                     mask=ctx.kind_pair_matrix(self.on), kind=ctx.kind)
        ctx.add_rate("v", out["acc"])
        ctx.aux["E_ap"], ctx.aux["P_ap"] = out["E_ap"], out["P_ap"]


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
        s = ctx.state
        vdata = np.empty((s.n, 3))
        vdata[:, 0] = ctx.aux["c"]
        vdata[:, 1] = ctx.rho
        vdata[:, 2] = ctx.h
        ctx.aux["visc"] = (self.alpha, self.beta)
        # Π_ab in the pair pass; max |μ_ab| (over interacting pairs) and the rate of work of
        # the viscous forces P_visc (dissipation when < 0) come out of it
        ctx.add_source("viscosity", ViscositySource(vdata, ctx.uniform_h, self.alpha, self.beta,
                                                    self.always_on,
                                                    ctx.kind_pair_matrix(self.on)))
