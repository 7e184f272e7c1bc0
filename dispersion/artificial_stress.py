"""The artificial-stress rules for elastic solids, written once (Monaghan 2000 (4.12)–(4.13);
Gray, Monaghan & Swift 2001), and their exact linearisation about a uniform stress.

The momentum equation (4.11) adds ``R_ab f_ab^n`` to σ_a/ρ_a² + σ_b/ρ_b², with
R_ab = R_a + R_b (4.12), f = W(r)/W(Δp) (2.3) and, per particle,

* ``component`` — (4.13) as printed, with the 1/ρ_a² of the fluid rule (2.8):
  R_a^ij = −ε σ_a^ij/ρ_a² where σ_a^ij > 0, else 0 (component by component, in the
  frame of the coordinates; not frame-invariant);
* ``principal`` — Gray, Monaghan & Swift (2001): σ_a = Q diag(σ'_k) Qᵀ,
  R'_k = −ε σ'_k/ρ_a² where σ'_k > 0, else 0, R_a = Q diag(R'_k) Qᵀ; i.e.
  R_a = −ε σ_a⁺/ρ_a² with σ⁺ the positive part of the symmetric matrix σ_a.

At μ = 0 (σ = −P I) both give R_a = −ε|P_a|/ρ_a² I for P_a < 0: minus the fluid R_a of
(2.8) times I (the elastic R enters (4.11) with +, the fluid R enters (2.4) with −), and
no positive-pressure term (2.9).

Linearisation (:func:`linearised_R_stress`): R(σ, ρ) = ℛ(σ)/ρ², so
δR = 𝓛[δσ]/ρ̄² − 2 R̄ δρ/ρ̄ with 𝓛 = ∂ℛ/∂σ at σ̄, a 4-index tensor:

* component: 𝓛^{ijpq} = −ε H(σ̄^ij) δ^ip δ^jq;
* principal: the Daleckii–Krein formula for a function g applied to the eigenvalues,
  g(s) = max(s, 0): in the eigenbasis of σ̄, δℛ'_kl = −ε g[σ'_k, σ'_l] δσ'_kl with the
  divided difference g[a, b] = (g(a) − g(b))/(a − b) for a ≠ b and g'(a) for a = b.  The
  off-diagonal terms are the rotation of the principal axes with the stress; equal
  principal stresses (degenerate Q) need no special case.

The switch points σ̄^ij = 0 (component) or σ'_k = 0 (principal) are where g is not
differentiable: the response to a perturbation is piecewise linear there, so no linear D
exists.  ``switch_slope`` sets the slope H(0) used there: 0 (default; the rule's strict
``> 0`` and the fluid engine's convention at P̄ = 0), 1 (the active side) or 0.5 (the
central finite difference, which is also the exact first-harmonic response of one Bloch
mode: max(cos φ, 0) = 1/π + ½ cos φ + …).  A value is at a switch when
|value| ≤ ``SWITCH_TOL`` · max|σ̄|.

Everything is linear in ε: the functions here return the ε = 1 values.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .checks import check_choice

__all__ = ["STRESS_RULES", "StressRule", "SWITCH_TOL", "particle_R_stress",
           "linearised_R_stress"]

#: Relative size below which a stress component / principal stress counts as a switch point.
SWITCH_TOL = 1e-12


@dataclass(frozen=True)
class StressRule:
    """One artificial-stress rule: R_a = −ε ℛ(σ_a)/ρ_a² and its linearisation.

    ``part(sigma)`` gives ℛ(σ) (..., d, d); ``linearised(sigma_bar, scale, switch_slope,
    inv_r2)`` gives (R̄, 𝓛) at ε = 1: R̄ = −ℛ(σ̄)/ρ̄² and 𝓛 = ∂R/∂σ at fixed ρ (..., d, d, d,
    d), ``scale`` = max|σ̄| (keepdims) for the switch points, ``inv_r2`` = 1/ρ̄² (..., 1, 1).
    A new rule is one entry of :data:`STRESS_RULES` (its name is then a valid
    ``stress_rule`` of :class:`dispersion.Physics` and of the engine).
    """

    name: str
    part: Callable
    linearised: Callable
    reference: str = ""


def _heaviside(x, scale, switch_slope):
    tol = SWITCH_TOL * scale
    return np.where(np.abs(x) <= tol, switch_slope, np.where(x > 0, 1.0, 0.0))


def _component_part(sigma):
    return np.where(sigma > 0, sigma, 0.0)


def _component_linearised(sigma_bar, scale, sl, inv_r2):
    eye = np.eye(sigma_bar.shape[-1])
    H = _heaviside(sigma_bar, scale, sl)
    Rbar = -H * np.where(np.abs(sigma_bar) <= SWITCH_TOL * scale, 0.0, sigma_bar) * inv_r2
    L = -(H * inv_r2)[..., :, :, None, None] * eye[:, None, :, None] * eye[None, :, None, :]
    return Rbar, L


def _principal_part(sigma):
    lam, Q = np.linalg.eigh(sigma)
    return np.einsum("...ik,...k,...jk->...ij", Q, np.maximum(lam, 0.0), Q)


def _principal_linearised(sigma_bar, scale, sl, inv_r2):
    lam, Q = np.linalg.eigh(sigma_bar)
    sc = scale[..., 0]
    tol = SWITCH_TOL * sc
    g = np.where(np.abs(lam) <= tol, 0.0, np.maximum(lam, 0.0))
    Hl = _heaviside(lam, sc, sl)
    dl = lam[..., :, None] - lam[..., None, :]
    close = np.abs(dl) <= tol[..., None]
    dd = np.where(close, 0.5 * (Hl[..., :, None] + Hl[..., None, :]),
                  (g[..., :, None] - g[..., None, :]) / np.where(close, 1.0, dl))
    Rbar = -np.einsum("...ik,...k,...jk->...ij", Q, g, Q) * inv_r2
    L = -np.einsum("...ik,...jl,...kl,...pk,...ql->...ijpq", Q, Q, dd, Q, Q) \
        * inv_r2[..., None, None]
    return Rbar, L


#: The artificial-stress rules of a solid, by name: (4.13) as printed, or principal axes
#: (Gray, Monaghan & Swift 2001).  The one declaration of the choice.
STRESS_RULES = {
    "component": StressRule("component", _component_part, _component_linearised,
                            "Monaghan 2000 (4.13)"),
    "principal": StressRule("principal", _principal_part, _principal_linearised,
                            "Gray, Monaghan & Swift 2001"),
}


def _rule(rule):
    return STRESS_RULES[check_choice("stress_rule", rule, STRESS_RULES)]


def particle_R_stress(sigma, rho, eps, *, rule="component"):
    """Per-particle artificial stress R_a (d×d) of (4.13) or the principal-axis rule.

    Parameters
    ----------
    sigma : array (..., d, d)
        Total stress σ_a = −P_a I + S_a (symmetric), in ρ₀c₀².
    rho : array (...)
        Density ρ_a.
    eps : float
        ε of (4.13).
    rule : str
        A name of :data:`STRESS_RULES` (``component``, ``principal``).

    Returns
    -------
    array (..., d, d)

    Examples
    --------
    >>> s = np.array([[0.0, 1.0], [1.0, 0.0]])          # pure shear in the lattice frame
    >>> (particle_R_stress(s, 1.0, 0.2, rule="component") + 0.0).tolist()
    [[0.0, -0.2], [-0.2, 0.0]]
    >>> (particle_R_stress(s, 1.0, 0.2, rule="principal").round(12) + 0.0).tolist()
    [[-0.1, -0.1], [-0.1, -0.1]]
    """
    r = _rule(rule)
    sigma = np.asarray(sigma, dtype=float)
    rho = np.asarray(rho, dtype=float)[..., None, None]
    return -eps * r.part(sigma) / rho**2


def linearised_R_stress(sigma_bar, rho_bar, *, rule="component", switch_slope=0.0):
    """R̄ and the derivative tensors of R(σ, ρ) at a uniform state, for ε = 1.

    Parameters
    ----------
    sigma_bar : array (..., d, d)
        Uniform total stress σ̄ (symmetric).
    rho_bar : array (...)
    rule : str
        A name of :data:`STRESS_RULES`.
    switch_slope : float in [0, 1]
        Slope H(0) of the rule at a switch point (see the module docstring).

    Returns
    -------
    Rbar : array (..., d, d)
        R(σ̄, ρ̄) at ε = 1 (multiply by ε).
    L : array (..., d, d, d, d)
        ∂R/∂σ at ε = 1: δR^ij = L^ijpq δσ^pq (at fixed ρ; L already includes 1/ρ̄²).
    dR_drho : array (..., d, d)
        ∂R/∂ρ at fixed σ, = −2 R̄/ρ̄.

    Examples
    --------
    >>> s = np.diag([0.03, -0.01])
    >>> Rb, L, dr = linearised_R_stress(s, 1.0, rule="principal")
    >>> (Rb.round(12) + 0.0).tolist()
    [[-0.03, 0.0], [0.0, 0.0]]
    >>> float(L[0, 1, 0, 1])          # rotation of the axes: −g[σ1, σ2] = −0.03/0.04
    -0.75
    """
    r = _rule(rule)
    sl = float(switch_slope)
    if not 0.0 <= sl <= 1.0:
        raise ValueError(f"switch_slope must be in [0, 1], got {switch_slope!r}")
    sigma_bar = np.asarray(sigma_bar, dtype=float)
    rho = np.asarray(rho_bar, dtype=float)
    scale = np.max(np.abs(sigma_bar), axis=(-2, -1), keepdims=True)
    inv_r2 = (1.0 / rho**2)[..., None, None]
    Rbar, L = r.linearised(sigma_bar, scale, sl, inv_r2)
    return Rbar, L, -2.0 * Rbar / rho[..., None, None]
