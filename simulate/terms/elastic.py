"""Elastic-solid terms: the deviatoric stress rate (4.8)–(4.10) and the momentum (4.11)
with the artificial stress (4.12)–(4.13), after Monaghan (2000) sec. 4.3.

The solid (the conventions :mod:`dispersion.elastic` linearises):

* σ = −P I + S (4.6), P from the EOS (P = c₀²(ρ − ρ₀), (4.7), for the rings) — the EOS
  term provides P;
* :class:`StressRate` — (4.8) with the SPH velocity gradient of (4.10)
  L_a = Σ_b (m_b/ρ_b)(v_b − v_a) ⊗ ∇_a W_ab (``grad_v``, summed in the model's pair
  pass), ε̇ = sym L, Ω = antisym L:
  dS/dt = 2μ(ε̇ − t_f tr ε̇ I) + S Ωᵀ + Ω S;
* :class:`ElasticMomentum` — (4.11) through the pair pass's tensor source:
  dv_a/dt = Σ_b m_b (σ_a/ρ_a² + σ_b/ρ_b² + (R_a + R_b) f_ab^n − Π_ab I)·∇_a W_ab,
  f = W(r)/W(Δp) (2.3), with the gradient ∇_a (w.r.t. x_a).  The paper prints
  ∂W/∂x_b, i.e. −∇_a W: with σ = −P I that would make a positive pressure attract, so
  the printed sign is a typo (with ∇_a, σ = −P I gives (2.1) exactly).  Π_ab (Monaghan's
  viscosity, :class:`~simulate.terms.fluid.Viscosity`) enters the same pair pass as a
  scalar coefficient, i.e. as −Π_ab I.  R_a by the rule of :mod:`dispersion.artificial_stress`
  (``component``: (4.13) as printed with the 1/ρ_a² of (2.8); ``principal``: Gray,
  Monaghan & Swift 2001), from the local σ_a, ρ_a, compiled here (:func:`particle_stress`;
  a test checks it equals :func:`dispersion.artificial_stress.particle_R_stress`).

**Trace factor.** ``trace_factor`` t_f = 1/3 is (4.8) as printed (default): in 2D it is
plane strain, the out-of-plane strain rate zero and S_zz = −(S_xx + S_yy), so the
longitudinal wave speed is √(c₀² + (4/3)μ/ρ₀) — the 3D deviator of a body infinitely
long in z, which is what "rubber cylinders" are.  t_f = 1/2 is the strictly 2D deviator
(tr S = 0, longitudinal speed √(c₀² + μ/ρ₀)).  1/3 is the default because it is what the
paper prints and because the cylinders are plane-strain bodies.

**Energy.** The elastic (shear) energy that makes the budget close is, with the plane-
strain out-of-plane component S_zz = −tr S included,

    E_el = Σ_a m_a [S_a:S_a + c (tr S_a)²] / (4μρ_a),   c = t_f/(1 − d t_f)

(c = 1 for t_f = 1/3 in 2D; for d t_f = 1, tr S stays 0 and c = 0): then
d/dt [S:S + c (tr S)²]/(4μ) = S:ε̇ exactly (the Jaumann terms do no work,
S:(SΩᵀ + ΩS) = 0), the continuum power of the deviatoric stress.  In SPH the
momentum equation's power is −Σ_a (m_a/ρ_a) S_a : ε̇'_a with the velocity gradient
weighted m_b/ρ_a instead of m_b/ρ_b, and 1/ρ_a in E_el changes with ρ: both leave a
residual of second order in the strain (hypoelastic Hooke–Jaumann is not exactly
conservative), so the exact budget uses the work of the deviatoric forces, ``W_dev``
(``E_budget``), and ``E_total`` uses E_el; their difference is that residual.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dispersion.artificial_stress import STRESS_RULES

from ..parallel import jit
from .base import Term, check_num, check_R_from, register
from .fluid import _kernel_at_dp
from .pairpass import TensorSource

__all__ = ["StressRate", "ElasticMomentum", "stress_rate", "particle_stress",
           "positive_part", "elastic_energy", "energy_coefficient"]


# --------------------------------------------------------------------------- compiled forms
@jit(inline="always")
def _positive_part_2(a, b, d, out):
    """Positive part σ⁺ = Q diag(max(λ, 0)) Qᵀ of the symmetric [[a, b], [b, d]] into out
    (closed form: λ± = m ± r; one positive eigenvalue: λ₊ (σ − λ₋ I)/(λ₊ − λ₋))."""
    m = 0.5 * (a + d)
    h = 0.5 * (a - d)
    r = np.sqrt(h * h + b * b)
    lp, lm = m + r, m - r
    if lm >= 0.0:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1] = a, b, b, d
    elif lp <= 0.0:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1] = 0.0, 0.0, 0.0, 0.0
    else:
        s = lp / (lp - lm)
        out[0, 0] = s * (a - lm)
        out[0, 1] = s * b
        out[1, 0] = s * b
        out[1, 1] = s * (d - lm)


@jit
def _stress_kernel(P, rho, S, eps, principal, with_R):
    """A = σ/ρ² and B = R (4.13) per particle, σ = −P I + S."""
    n, d = S.shape[0], S.shape[1]
    A = np.empty((n, d, d))
    B = np.zeros((n, d, d))
    sig = np.empty((d, d))
    pos = np.empty((d, d))
    for a in range(n):
        ir2 = 1.0 / (rho[a] * rho[a])
        for i in range(d):
            for j in range(d):
                sig[i, j] = S[a, i, j]
            sig[i, i] -= P[a]
        for i in range(d):
            for j in range(d):
                A[a, i, j] = sig[i, j] * ir2
        if not with_R:
            continue
        if not principal:
            for i in range(d):
                for j in range(d):
                    if sig[i, j] > 0.0:
                        B[a, i, j] = -eps * sig[i, j] * ir2
            continue
        if d == 1:
            pos[0, 0] = max(sig[0, 0], 0.0)
        elif d == 2:
            _positive_part_2(sig[0, 0], 0.5 * (sig[0, 1] + sig[1, 0]), sig[1, 1], pos)
        else:
            lam, Q = np.linalg.eigh(sig)
            for i in range(d):
                for j in range(d):
                    s = 0.0
                    for k in range(d):
                        if lam[k] > 0.0:
                            s += Q[i, k] * lam[k] * Q[j, k]
                    pos[i, j] = s
        for i in range(d):
            for j in range(d):
                B[a, i, j] = -eps * pos[i, j] * ir2
    return A, B


@jit
def _rate_kernel(S, L, mu, tf):
    """(4.8): 2μ(ε̇ − t_f tr ε̇ I) + S Ωᵀ + Ω S, computed for i ≤ j and mirrored (exactly
    symmetric)."""
    n, d = S.shape[0], S.shape[1]
    out = np.empty((n, d, d))
    om = np.empty((d, d))
    for a in range(n):
        tr = 0.0
        for i in range(d):
            tr += L[a, i, i]
        for i in range(d):
            for j in range(d):
                om[i, j] = 0.5 * (L[a, i, j] - L[a, j, i])
        for i in range(d):
            for j in range(i, d):
                e = 0.5 * (L[a, i, j] + L[a, j, i])
                if i == j:
                    e -= tf * tr
                jau = 0.0
                for k in range(d):
                    jau += S[a, i, k] * om[j, k] + om[i, k] * S[a, k, j]
                v = 2.0 * mu * e + jau
                out[a, i, j] = v
                out[a, j, i] = v
    return out


def positive_part(sigma):
    """The positive part σ⁺ of symmetric (N, d, d) tensors (the compiled closed form of
    the principal-axis rule, d ≤ 2; numba's eigh in 3D): ``particle_stress`` at P = 0,
    ρ = 1, ε = −1.

    Examples
    --------
    >>> positive_part(np.array([[[0.0, 1.0], [1.0, 0.0]]])).round(12).tolist()
    [[[0.5, 0.5], [0.5, 0.5]]]
    """
    sigma = np.ascontiguousarray(sigma, dtype=float)
    n = sigma.shape[0]
    return _stress_kernel(np.zeros(n), np.ones(n), sigma, -1.0, True, True)[1]


def particle_stress(P, rho, S, eps, rule="component"):
    """Per particle A = σ/ρ² and the artificial stress B = R_a of (4.13) (``component``)
    or of the principal-axis rule (``principal``), σ = −P I + S (4.6).

    The compiled form of :func:`dispersion.artificial_stress.particle_R_stress` (which
    the numpy oracle calls; a test checks they agree to round-off).

    Parameters
    ----------
    P, rho : (N,) arrays
    S : (N, d, d) array (symmetric)
    eps : float
    rule : {"component", "principal"}

    Returns
    -------
    A, B : (N, d, d) arrays (B zero for eps = 0)

    Examples
    --------
    >>> A, B = particle_stress(np.array([0.0]), np.array([1.0]),
    ...                        np.array([[[0.0, 1.0], [1.0, 0.0]]]), 0.2, "principal")
    >>> (B.round(12) + 0.0).tolist()
    [[[-0.1, -0.1], [-0.1, -0.1]]]
    """
    if rule not in STRESS_RULES:
        raise ValueError(f"unknown stress_rule {rule!r}; choose one of {list(STRESS_RULES)}")
    return _stress_kernel(np.ascontiguousarray(P, dtype=float),
                          np.ascontiguousarray(rho, dtype=float),
                          np.ascontiguousarray(S, dtype=float), float(eps),
                          rule == "principal", eps != 0)


def stress_rate(S, grad_v, mu, trace_factor):
    """dS/dt of (4.8)–(4.10) per particle from the SPH velocity gradient ``grad_v``
    (N, d, d), [a, k, l] = (∂v^k/∂x^l)_a: 2μ(ε̇ − t_f tr ε̇ I) + S Ωᵀ + Ω S.

    Examples
    --------
    A rigid rotation (L = Ω) of an unstressed particle gives no stress rate; a uniaxial
    strain rate ε̇_xx = 1 gives 2μ(1 − t_f) along x and −2μ t_f across:

    >>> L = np.array([[[0.0, -1.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]]])
    >>> (stress_rate(np.zeros((2, 2, 2)), L, 0.3, 1 / 3).round(12) + 0.0).tolist()
    [[[0.0, 0.0], [0.0, 0.0]], [[0.4, 0.0], [0.0, -0.2]]]
    """
    return _rate_kernel(np.ascontiguousarray(S, dtype=float),
                        np.ascontiguousarray(grad_v, dtype=float), float(mu),
                        float(trace_factor))


def energy_coefficient(trace_factor, dim):
    """c of E_el = Σ m [S:S + c (tr S)²]/(4μρ): t_f/(1 − d t_f), or 0 when d t_f = 1
    (then tr S stays 0).

    Examples
    --------
    >>> energy_coefficient(1 / 3, 2), energy_coefficient(0.5, 2)
    (1.0, 0.0)
    """
    den = 1.0 - dim * trace_factor
    return 0.0 if abs(den) < 1e-12 else round(trace_factor / den, 15)


def elastic_energy(m, rho, S, mu, trace_factor):
    """E_el = Σ_a m_a [S_a:S_a + c (tr S_a)²]/(4μρ_a) (module docstring); 0 for μ = 0.

    Examples
    --------
    >>> S = np.array([[[0.1, 0.0], [0.0, 0.0]]])
    >>> round(elastic_energy(np.ones(1), np.ones(1), S, 0.25, 1 / 3), 12)   # (0.01 + 0.01)/1
    0.02
    """
    if mu == 0:
        return 0.0
    c = energy_coefficient(trace_factor, S.shape[1])
    ss = np.einsum("aij,aij->a", S, S)
    tr = np.trace(S, axis1=1, axis2=2)
    return float(np.sum(m * (ss + c * tr * tr) / rho) / (4.0 * mu))


# --------------------------------------------------------------------------- terms
@register
@dataclass(frozen=True)
class StressRate(Term):
    """The deviatoric stress rate (4.8)–(4.10) from ``grad_v``: the rate of the state
    field ``S``.  Energy: the potential E_el (module docstring) and the work of the
    deviatoric stress forces, ``P_dev`` = (power of the tensor source) − (its artificial-
    stress part) + Σ_a m_a P_a ρ̇_a/ρ_a² (minus the pressure's power), integrated as
    ``W_dev``."""

    mu: float = 0.22             # shear modulus μ (ρ₀c₀²)
    trace_factor: float = 1 / 3  # t_f of (4.8): 1/3 plane strain (printed), 1/2 strictly 2D
    stage = "body"              # after the pair pass, which sums grad_v
    name = "stress_rate"
    needs = ("grad_v",)
    reads = ("S",)
    rates = ("S",)
    potential = "E_el"
    work = ("W_dev", "P_dev")

    def __post_init__(self):
        check_num("mu", self.mu, low=0)
        check_num("trace_factor", self.trace_factor, low=0)
        if self.trace_factor > 1:
            raise ValueError(f"trace_factor must be in [0, 1], got {self.trace_factor!r}")

    def __call__(self, ctx):
        s = ctx.state
        ctx.add_rate("S", ctx.ops.stress_rate(s.S, ctx.aux["grad_v"], self.mu,
                                              self.trace_factor))

        def e_el():
            r = ctx.recorded if ctx.recorded is not None else s
            return elastic_energy(s.m, r.rho, r.S, self.mu, self.trace_factor)

        def p_dev():
            P = ctx.aux.get("P")
            pres = 0.0
            if P is not None:
                drho = ctx.rates.get("rho")
                if drho is None:                    # summation density: its rate, (3.2)
                    drho = ctx.ops.continuity_rate(s.m, s.v, s.x, ctx.box, ctx.F, ctx.i, ctx.j)
                pres = float(np.sum(s.m * P * drho / ctx.rho**2))
            return ctx.aux.get("P_stress", 0.0) - ctx.aux.get("P_as", 0.0) + pres

        ctx.deferred["E_el"] = e_el
        ctx.deferred["P_dev"] = p_dev


@register
@dataclass(frozen=True)
class ElasticMomentum(Term):
    """Momentum with stress (4.11): σ/ρ² = (−P I + S)/ρ² and the artificial stress
    R (4.12)–(4.13) with f^n (2.3) handed to the model's pair pass as its tensor source.

    ``stress_rule``: ``component`` (4.13) as printed, not frame-invariant, or
    ``principal`` (Gray, Monaghan & Swift 2001).  The Δp of f = W(r)/W(Δp) is
    h/``h_over_dp``.  ``R_from="frozen"`` evaluates R_a from the state fields ``P_R``,
    ``rho_R``, ``S_R`` (the reference pressure, density and deviatoric stress of each
    particle, e.g. the prestressed lattice) instead of the local σ_a, ρ_a — with the
    reference at the uniform prestress exactly what the dispersion engine linearises with
    ``local_R=False`` (R̄ constant, only f^n and ∇W move); σ_a/ρ_a² stays local.
    Energy: R (local or frozen) enters as a force without a potential; the rate of work
    of its forces is ``P_as`` (integrated as ``W_as``).

    Examples
    --------
    >>> ElasticMomentum(eps=0.2, R_from="frozen").reads
    ('S', 'P_R', 'rho_R', 'S_R')
    """

    eps: float = 0.0            # artificial-stress coefficient ε (4.13); 0 = off
    n: float = 4.0              # exponent of f
    h_over_dp: float = 1.5      # h/Δp, gives the Δp of f = W(r)/W(Δp) (2.3)
    stress_rule: str = "component"
    R_from: str = "local"       # "local" (4.13) or "frozen" (state P_R, rho_R, S_R)
    stage = "pair"
    name = "elastic_momentum"
    needs = ("P",)
    provides = ("sigma_over_rho2", "R_stress")
    work = ("W_as", "P_as")

    def __post_init__(self):
        check_num("eps", self.eps, low=0)
        check_num("n", self.n, low=0)
        check_num("h_over_dp", self.h_over_dp, low=0, strict=True)
        if not isinstance(self.stress_rule, str) or self.stress_rule not in STRESS_RULES:
            raise ValueError(f"unknown stress_rule {self.stress_rule!r}; choose one of "
                             f"{list(STRESS_RULES)}")
        check_R_from(self.R_from)

    @property
    def reads(self):
        return ("S", "P_R", "rho_R", "S_R") if self.R_from == "frozen" else ("S",)

    def stresses(self, ctx):
        """σ_a/ρ_a² from the local state and R_a (4.12)–(4.13) per particle from the
        local state or (``R_from="frozen"``) from the reference fields."""
        s = ctx.state
        if self.R_from == "local":
            return ctx.ops.particle_stress(ctx.aux["P"], ctx.rho, s.S, self.eps,
                                           self.stress_rule)
        A, _ = ctx.ops.particle_stress(ctx.aux["P"], ctx.rho, s.S, 0.0, self.stress_rule)
        _, B = ctx.ops.particle_stress(s.P_R, s.rho_R, s.S_R, self.eps, self.stress_rule)
        return A, B

    def __call__(self, ctx):
        A, B = self.stresses(ctx)
        ctx.aux["sigma_over_rho2"], ctx.aux["R_stress"] = A, B
        W_dp = np.ones(1)
        if self.eps > 0:
            if ctx.uniform_h:
                W_dp = _kernel_at_dp(ctx.kernel, float(ctx.h[0]), float(self.h_over_dp))
            else:
                hp = ctx.h_pair
                W_dp = ctx.kernel(hp / self.h_over_dp, hp)[0]
        ctx.add_source("tensor", TensorSource(A, B if self.eps > 0 else None, W_dp, self.n))
