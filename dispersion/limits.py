"""Closed-form limits of the dispersion relation (Monaghan 2000, section 3).

* Short wavelength, 2D square lattice, cubic spline, h = Δp, k = π/Δp along x:
  (3.16) and the stability bound (3.17).
* 1D chain, h = Δp, k = π/Δp: (3.18)–(3.19).
* Long wavelength with the Gaussian kernel (3.23): Q of (3.22)/(3.24), the
  dispersion relation (3.25), G(n) of (3.26) with its minimiser, and the
  sound-speed correction of (3.27).

All in units Δp = ρ₀ = c₀ = 1 unless a function takes them.  R is the pair
value R_ab = R_a + R_b (2.7): under (2.8) with P̄ < 0, R = 2ε|P̄|/ρ̄².
"""
from __future__ import annotations

import numpy as np
import sympy as sp
from scipy.optimize import minimize_scalar

from .eos import get_eos

__all__ = ["short_wavelength_2d", "short_wavelength_2d_symbolic", "pressure_coefficient_2d",
           "eps_short_2d", "eps_1d", "R_1d", "G", "G_minimiser", "Q_gaussian",
           "long_wavelength_omega2", "long_wavelength_cs_error", "PAPER_STATEMENTS"]

_s2 = sp.sqrt(2)
_n = sp.Symbol("n", nonnegative=True)

#: Exact coefficient of P̄/ρ̄ in (3.16); the paper rounds it to 5.71.
PRESSURE_COEFF_2D = sp.nsimplify(
    sp.Rational(2, 3) * (3 + 8 * (sp.Rational(3, 2) * (2 - _s2)
                                  - sp.Rational(3, 4) * (2 - _s2) ** 2 / _s2)))


def pressure_coefficient_2d() -> sp.Expr:
    """Exact coefficient of P̄/ρ̄ in (3.16) (the paper prints 5.71).

    Examples
    --------
    >>> round(float(pressure_coefficient_2d()), 4)
    5.7157
    """
    return sp.radsimp(sp.expand(PRESSURE_COEFF_2D))


def _R_factor_2d(n):
    return 1 + 3 * n + 2 * (2 - _s2) ** (3 * n + 1) * (3 * n + 3 - _s2)


def short_wavelength_2d_symbolic(n=_n, Pbar=None, rhobar=None, R=None, dp=None):
    """(3.16) as a sympy expression (symbols P̄, ρ̄, R, Δp by default), exact 5.71.

    Examples
    --------
    >>> e = short_wavelength_2d_symbolic(n=4)
    >>> sorted(str(s) for s in e.free_symbols)
    ['Pbar', 'R', 'dp', 'rhobar']
    """
    Pbar = sp.Symbol("Pbar", real=True) if Pbar is None else Pbar
    rhobar = sp.Symbol("rhobar", positive=True) if rhobar is None else rhobar
    R = sp.Symbol("R", real=True) if R is None else R
    dp = sp.Symbol("dp", positive=True) if dp is None else dp
    return sp.Rational(30, 7) / (sp.pi * dp**2) * (
        pressure_coefficient_2d() * Pbar / rhobar + R * rhobar * _R_factor_2d(n))


def short_wavelength_2d(n, *, Pbar, rhobar, R, dp=1.0, rounded=False):
    """Numeric ω² of (3.16); ``rounded=True`` uses the printed 5.71.

    Examples
    --------
    >>> round(float(short_wavelength_2d(4, Pbar=0.0, rhobar=1.0, R=1.0)), 4)   # 30/(7π)·13.03
    17.7699
    """
    n = np.asarray(n, dtype=float)
    c = 5.71 if rounded else float(pressure_coefficient_2d())
    fac = 1 + 3 * n + 2 * (2 - np.sqrt(2)) ** (3 * n + 1) * (3 * n + 3 - np.sqrt(2))
    return 30 / (7 * np.pi * dp**2) * (c * Pbar / rhobar + R * rhobar * fac)


def eps_short_2d(n, *, approximate=False, rounded=False):
    """Critical ε from (3.16)–(3.17): ε = c / (2 F(n)), F(n) the factor of R ρ̄.

    ``approximate=True`` replaces F(n) by 1 + 3n as the paper does for n > 2;
    ``rounded=True`` uses c = 5.71.  The paper's statement is ε = 0.22 at n = 4.

    Examples
    --------
    >>> round(float(eps_short_2d(4, approximate=True, rounded=True)), 3)
    0.22
    """
    n = np.asarray(n, dtype=float)
    c = 5.71 if rounded else float(pressure_coefficient_2d())
    F = 1 + 3 * n if approximate else (
        1 + 3 * n + 2 * (2 - np.sqrt(2)) ** (3 * n + 1) * (3 * n + 3 - np.sqrt(2)))
    return c / (2 * F)


def R_1d(n, *, Pbar, rhobar):
    """R for marginal stability of the 1D chain at k = π, h = Δp, (3.18).

    Examples
    --------
    >>> R_1d(4, Pbar=-1.0, rhobar=1.0)
    0.2857142857142857
    """
    return float(4 / (3 * float(n) + 2) * abs(Pbar) / rhobar**2) if np.ndim(n) == 0 else \
        4 / (3 * np.asarray(n, dtype=float) + 2) * abs(Pbar) / rhobar**2


def eps_1d(n):
    """ε = 2/(3n + 2), (3.19) (1D, h = Δp, k = π).

    Examples
    --------
    >>> round(float(eps_1d(4)), 4)
    0.1429
    """
    return 2 / (3 * np.asarray(n, dtype=float) + 2)


def G(n, h_over_dp):
    """G(n) = exp(nΔp²/h²) / ((1 + 3n)(n + 1)²), (3.26).

    Examples
    --------
    >>> round(float(G(4, 1.5)), 4)
    0.0182
    """
    n = np.asarray(n, dtype=float)
    return np.exp(n / np.asarray(h_over_dp, dtype=float) ** 2) / ((1 + 3 * n) * (n + 1) ** 2)


def G_minimiser(h_over_dp, *, bounds=(0.0, 50.0)):
    """The n minimising G(n) of (3.26) and the minimum value.

    Setting d ln G/dn = 0 gives Δp²/h² = 3/(1 + 3n) + 2/(n + 1); solved with a bounded
    scalar optimiser.

    Examples
    --------
    >>> n, g = G_minimiser(1.5)
    >>> round(n, 1), round(g, 4)
    (6.0, 0.0155)
    """
    h = float(h_over_dp)
    if not np.isfinite(h) or h <= 0:
        raise ValueError(f"h_over_dp must be positive, got {h_over_dp!r}")
    res = minimize_scalar(lambda x: np.log(G(x, h)), bounds=bounds, method="bounded",
                          options={"xatol": 1e-10})
    return float(res.x), float(G(res.x, h))


def Q_gaussian(k, *, h_over_dp, n):
    """Q of (3.22) for the 2D Gaussian kernel (3.23), per unit R ρ̄:
    Q = exp(nΔp²/h²) exp(−k²h²/(4(n+1))) / (n+1)².

    (The paper's (3.24) writes an extra factor Rρ̄ into Q; it belongs to (3.20).)

    Examples
    --------
    >>> round(float(Q_gaussian(0.0, h_over_dp=1.5, n=4)), 4)
    0.2367
    """
    h = np.asarray(h_over_dp, dtype=float)
    n = np.asarray(n, dtype=float)
    k = np.asarray(k, dtype=float)
    return np.exp(n / h**2) * np.exp(-k**2 * h**2 / (4 * (n + 1))) / (n + 1) ** 2


def _state(rho_ratio, gamma, eps, positive_term=False):
    eos = get_eos("tait")
    P = eos.pressure(rho_ratio, gamma=gamma)
    cs2 = eos.sound_speed2(rho_ratio, gamma=gamma)
    R = np.where(P < 0, 2 * eps * np.abs(P) / rho_ratio**2,
                 0.02 * P / rho_ratio**2 if positive_term else 0.0)
    return P, cs2, R


def long_wavelength_omega2(k, *, h_over_dp, n, eps, rho_ratio, gamma=7.0):
    """ω² of (3.25): k²c_s² + k² R ρ̄ exp(nΔp²/h²)/(n+1)² (Gaussian, W̃ → 1).

    Examples
    --------
    >>> w2 = long_wavelength_omega2(0.1, h_over_dp=1.5, n=4, eps=0.0, rho_ratio=0.95)
    >>> round(float(w2 / 0.1**2), 6)        # c_s^2 = 0.95^6
    0.735092
    """
    P, cs2, R = _state(np.asarray(rho_ratio, float), gamma, np.asarray(eps, float))
    k = np.asarray(k, dtype=float)
    return k**2 * cs2 + k**2 * R * rho_ratio * Q_gaussian(0.0, h_over_dp=h_over_dp, n=n)


def long_wavelength_cs_error(*, h_over_dp, n, eps, rho_ratio, gamma=7.0):
    """Relative error of ω²/k² against c_s² from (3.25): R ρ̄ e^{n/h²} / ((n+1)² c_s²).

    For P̄ < 0, R = 2ε|P̄|/ρ̄² and |P̄|/ρ̄ ≈ c_s²|ρ₀ − ρ̄|/ρ̄, so the error is close to
    2ε e^{n/h²}/(n+1)² · |ρ₀ − ρ̄|/ρ̄ = 0.095 |ρ₀ − ρ̄|/ρ̄ at h = 1.5, n = 4, ε = 0.2.
    The paper's (3.27) prints 0.04: that follows only with R = ε|P̄|/ρ̄² (one particle's
    R_a, not R_a + R_b), which gives 0.047.

    Examples
    --------
    >>> e = long_wavelength_cs_error(h_over_dp=1.5, n=4, eps=0.2, rho_ratio=0.95)
    >>> round(float(e / (0.05 / 0.95)), 3)     # exact Tait |P|: 0.111, linearised: 0.095
    0.111
    """
    P, cs2, R = _state(np.asarray(rho_ratio, float), gamma, np.asarray(eps, float))
    return R * rho_ratio * Q_gaussian(0.0, h_over_dp=h_over_dp, n=n) / cs2


#: The paper's numerical statements of section 3, for studies and the README.
PAPER_STATEMENTS = {
    "G_argmin_h1.0": 2.3, "G_argmin_h1.25": 3.9, "G_min_h1.5": 0.015, "G_argmin_h1.5": 6.0,
    "G_n4_h1.5": 0.018, "G_max_3<n<7_h1.5": 0.024,
    "eps_2d_h1.0_n4_short": 0.22, "eps_1d_h1.0_n4": 0.14, "eps_1d_h1.3_n4": 0.11,
    "eps_1d_h1.5_n4": 0.06, "eps_crit_h1.3_n4_rho0.95": 0.19, "eps_crit_h1.5_n4_rho0.95": 0.10,
    "cs_error_coeff_h1.5_n4_eps0.2": 0.04,
}
