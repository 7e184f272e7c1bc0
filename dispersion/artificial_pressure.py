"""The artificial-pressure rule of Monaghan (2000), written once.

The pair term added to P_a/ρ_a² + P_b/ρ_b² in the momentum equation (2.4) is
``R_ab f_ab^n`` with f_ab = W(r_ab)/W(Δp) (2.3) and

* R_ab = R_a + R_b, R_a = ε|P_a|/ρ_a² if P_a < 0, else 0   (2.7)–(2.8);
* if P_a > 0 and P_b > 0: R_ab = 0.01 (P_a/ρ_a² + P_b/ρ_b²)  (2.9),
  switchable with ``positive_term``.

The per-particle R_a is :func:`particle_rule`, one function for arrays (:func:`particle_R`)
and for the solver's compiled per-particle loop.
:func:`indexed_pair_R` (particle arrays and pair indices, the
per-particle parts computed once) and :func:`pair_R` go through one pair rule,
:func:`_pair_rule`.  Its one-pair form :func:`pair_rule` is what the solver's compiled
pair loops call (numba compiles this same function; a doctest checks it against
:func:`_pair_rule` on every branch).  The dispersion engine
calls :func:`linearised_R` for the uniform state, which gives R̄ and
κ = ∂R_ab/∂ρ_b (the response of R to one particle's density).
"""
from __future__ import annotations

import numpy as np

__all__ = ["POSITIVE_COEFF", "particle_rule", "particle_R", "pair_R", "pair_rule", "indexed_pair_R",
           "linearised_R"]

#: Coefficient of the small positive-pressure term, (2.9).
POSITIVE_COEFF = 0.01


def particle_rule(P, rho, eps):
    """R_a = ε|P_a|/ρ_a² where P_a < 0, else 0 (2.8), written once for numpy arrays and
    for one particle's floats (what numba compiles into the solver's per-particle loop):
    the sign test multiplies (1 or 0), so no branch and no ``np.where`` is needed.

    Examples
    --------
    >>> particle_rule(-1.0, 1.0, 0.2), particle_rule(1.0, 1.0, 0.2)
    (0.2, 0.0)
    """
    return eps * abs(P) / rho**2 * (P < 0)


def particle_R(P, rho, eps):
    """Per-particle R_a = ε|P_a|/ρ_a² where P_a < 0, else 0 (2.8): :func:`particle_rule`
    on arrays.

    Examples
    --------
    >>> particle_R(np.array([-1.0, 1.0]), 1.0, 0.2).tolist()
    [0.2, 0.0]
    """
    return particle_rule(np.asarray(P, dtype=float), np.asarray(rho, dtype=float), eps)


def pair_R(P_a, rho_a, P_b, rho_b, eps, *, positive_term=True):
    """R_ab for arrays of pairs (2.7)–(2.9).

    Examples
    --------
    >>> pair_R(-1.0, 1.0, -1.0, 1.0, 0.2).item()
    0.4
    >>> pair_R(1.0, 1.0, 1.0, 1.0, 0.2).item()            # 0.01 (1 + 1)
    0.02
    >>> pair_R(1.0, 1.0, 1.0, 1.0, 0.2, positive_term=False).item()
    0.0
    """
    P_a = np.asarray(P_a, dtype=float)
    P_b = np.asarray(P_b, dtype=float)
    return _pair_rule(particle_R(P_a, rho_a, eps), particle_R(P_b, rho_b, eps),
                      (P_a > 0) & (P_b > 0),
                      lambda: P_a / np.asarray(rho_a, float) ** 2
                      + P_b / np.asarray(rho_b, float) ** 2, positive_term)


def _pair_rule(R_a, R_b, both_positive, A_sum, positive_term):
    """R_ab = R_a + R_b (2.7), replaced by 0.01 (P_a/ρ_a² + P_b/ρ_b²) where both
    pressures are positive (2.9); ``A_sum`` is evaluated only when that term is on."""
    R = R_a + R_b
    if positive_term:
        R = np.where(both_positive, POSITIVE_COEFF * A_sum(), R)
    return R


def pair_rule(R_a, R_b, both_positive, A_sum, positive_term):
    """:func:`_pair_rule` for one pair (plain Python on floats, so that numba can compile
    it into the solver's pair loops): R_a + R_b (2.7), or 0.01 (P_a/ρ_a² + P_b/ρ_b²) =
    0.01 ``A_sum`` where both pressures are positive and ``positive_term`` (2.9).

    Examples
    --------
    >>> Ra, Rb, pos, A = np.array([0.3, 0.0]), np.array([0.1, 0.0]), np.array([False, True]), np.array([0.0, 2.0])
    >>> all(pair_rule(Ra[k], Rb[k], pos[k], A[k], pt) == _pair_rule(Ra, Rb, pos, lambda: A, pt)[k]
    ...     for k in range(2) for pt in (True, False))
    True
    """
    if positive_term and both_positive:
        return POSITIVE_COEFF * A_sum
    return R_a + R_b


def indexed_pair_R(P, rho, i, j, eps, *, positive_term=True, A_pair=None):
    """:func:`pair_R` of the pairs (i, j) of particle arrays P, ρ, with the per-particle
    parts (R_a of 2.8, P_a/ρ_a², the signs) evaluated once per particle and gathered:
    the same floating-point operations on the same values, so bit-identical to
    ``pair_R`` on gathered arrays, and about 10x less work (``A_pair`` = P_i/ρ_i² +
    P_j/ρ_j² per pair, if already known).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> P, rho = rng.normal(size=50), 1 + 0.1 * rng.random(50)
    >>> i, j = rng.integers(0, 50, (2, 400))
    >>> all(np.array_equal(indexed_pair_R(P, rho, i, j, 0.2, positive_term=pt),
    ...                    pair_R(P[i], rho[i], P[j], rho[j], 0.2, positive_term=pt))
    ...     for pt in (True, False))
    True
    """
    Ra = particle_R(P, rho, eps)
    pos = P > 0

    def A_sum():
        if A_pair is not None:
            return A_pair
        A = P / rho**2
        return np.take(A, i) + np.take(A, j)

    return _pair_rule(np.take(Ra, i), np.take(Ra, j), np.take(pos, i) & np.take(pos, j),
                      A_sum, positive_term)


def linearised_R(Pbar, rhobar, B, eps, *, positive_term=True):
    """R̄ and κ = ∂R_ab/∂ρ_b for a uniform state (ρ̄, P̄), arrays broadcast.

    Under (2.8) with P̄ < 0, R̄ = 2ε|P̄|/ρ̄² and κ = −εB; under (2.9) with P̄ > 0,
    R̄ = 0.02 P̄/ρ̄² and κ = 0.01 B.  At P̄ = 0 exactly the rule is not
    differentiable; R̄ = κ = 0 is returned.

    Examples
    --------
    >>> [float(x) for x in linearised_R(-1.0, 1.0, 2.0, 0.2)]
    [0.4, -0.4]
    """
    Pbar = np.asarray(Pbar, dtype=float)
    A = Pbar / np.asarray(rhobar, dtype=float) ** 2
    B = np.asarray(B, dtype=float)
    eps = np.asarray(eps, dtype=float)
    neg = Pbar < 0
    Rbar = np.where(neg, -2 * eps * A, 0.0)
    kappa = np.where(neg, -eps * B, 0.0)
    if positive_term:
        pos = Pbar > 0
        Rbar = np.where(pos, 2 * POSITIVE_COEFF * A, Rbar)
        kappa = np.where(pos, POSITIVE_COEFF * B, kappa)
    return Rbar, kappa
