"""Bounds on the k-derivatives of D(k) and the exact first derivative, from the same
finite lattice sums as D (:mod:`dispersion.operator`): what the whole-zone search's grid
guarantee rests on (docs/critical_eps.md, "What the search guarantees").
"""
from __future__ import annotations

import numpy as np

from .operator import MatrixTerm, OuterTerm

__all__ = ["gradient_bound", "gradient_at"]


def _term_tables(tables, name):
    from .lattice_sums import LATTICE_SUMS
    try:
        return tables[LATTICE_SUMS[name][0]]
    except KeyError:
        raise ValueError(f"no radial table for the lattice sum {name!r}") from None


def _bounded_terms(terms):
    for term in terms:
        if not isinstance(term, (MatrixTerm, OuterTerm)):
            raise ValueError(f"the term {term.name!r} is neither a matrix nor an outer term: "
                             "its k-derivatives are not bounded here")
    return terms


def gradient_bound(tables, offsets, coef, terms, order=1) -> np.ndarray:
    """L ≥ ‖∂D/∂k‖₂ (``order`` 1) or H ≥ ‖∂²D/∂k²‖₂ (``order`` 2) at every k and along
    every unit direction u, per (h, n) and (ε, ρ̄, γ): shape (nh·nn, ne, nr, ng) for
    ``tables`` on the (h, n) × offsets layout of
    :func:`dispersion.lattice_sums.radial_tables` (leading axis Np = nh·nn).

    Each lattice sum is a finite sum over the offsets r_b, so its p-th k-derivative along u
    is Σ_b (r_b·u)^p·(±sin or ±cos k·r_b)·T_b, bounded by the k-independent absolute sums
    a_p[T] = Σ_b |r_b|^p ‖T_b‖₂; then, with the product rule,

        ‖∂(c S)‖ ≤ |c| a₁[S],           ‖∂²(c S)‖ ≤ |c| a₂[S],
        ‖∂(c u vᵀ)‖ ≤ |c| (a₁[u] a₀[v] + a₀[u] a₁[v]),
        ‖∂²(c u vᵀ)‖ ≤ |c| (a₂[u] a₀[v] + 2 a₁[u] a₁[v] + a₀[u] a₂[v]).

    With the mean-value theorem ‖D(k) − D(k′)‖₂ ≤ L |k − k′|, and for symmetric D Weyl's
    inequality gives |λ_i(k) − λ_i(k′)| ≤ L |k − k′|; H bounds the remainder of the
    first-order Taylor expansion (:func:`gradient_at`).  Matrix and outer terms only (the
    fluid operator without XSPH); ValueError for another term.

    Examples
    --------
    One neighbour pair ±r in 1D with Hessian table T: D = c Σ_b (1 − cos k r_b) T_b =
    2cT(1 − cos kr), whose slope 2cTr sin(kr) peaks at 2|c T| r and whose curvature
    2cTr² cos(kr) at 2|c T| r² — the bounds:

    >>> t = {"HW": np.array([[[[3.0]], [[3.0]]]])}
    >>> off = np.array([[0.5], [-0.5]])
    >>> term = MatrixTerm("pressure", "GW", lambda c: c, "")
    >>> [float(gradient_bound(t, off, np.full((1, 1, 1), -2.0), (term,), order=p).ravel()[0])
    ...  for p in (1, 2)]
    [6.0, 3.0]
    """
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    r = np.linalg.norm(np.asarray(offsets, float), axis=1)          # (M,)

    def a(name, matrix):                            # (a0, a1, a2), (Np,) each
        T = _term_tables(tables, name)
        g = (np.linalg.norm(T, ord=2, axis=(-2, -1)) if matrix
             else np.linalg.norm(T, axis=-1))                       # (Np, M)
        return [(g * r**p).sum(axis=1) for p in range(3)]

    L = 0.0
    for term in _bounded_terms(terms):
        if isinstance(term, MatrixTerm):
            bound = a(term.sum, True)[order]
        else:
            u, v = a(term.left, False), a(term.right, False)
            bound = (u[1] * v[0] + u[0] * v[1] if order == 1
                     else u[2] * v[0] + 2 * u[1] * v[1] + u[0] * v[2])
        L = L + np.abs(term.coefficient(coef))[None] * bound[:, None, None, None]
    return np.asarray(L)


def gradient_at(tables, offsets, kvec, coef, terms) -> np.ndarray:
    """∂D/∂k_j at the wavevectors ``kvec`` (K, d), from the same finite lattice sums as D
    (Σ_b r_bj sin(k·r_b) T_b for a (1 − cos) sum, Σ_b r_bj cos(k·r_b) g_b for a sin sum):
    shape (K, Np, ne, nr, ng, d_j, d, d) (layouts as :func:`gradient_bound`).  Matrix and
    outer terms only, without XSPH.  With the bound H of :func:`gradient_bound` (order 2),
    ‖D(k) − D(k_i)‖₂ ≤ G_i |k − k_i| + ½H|k − k_i|², G_i = (Σ_j ‖∂_jD(k_i)‖₂²)^½, which
    for symmetric D bounds how far an eigenvalue can fall between grid points.

    Examples
    --------
    The 1D pair of :func:`gradient_bound`: ∂D/∂k = 2cTr sin(kr), at kr = π/2 the peak:

    >>> t = {"HW": np.array([[[[3.0]], [[3.0]]]])}
    >>> term = MatrixTerm("pressure", "GW", lambda c: c, "")
    >>> g = gradient_at(t, np.array([[0.5], [-0.5]]), np.array([[np.pi]]),
    ...                 np.full((1, 1, 1), -2.0), (term,))
    >>> g.shape, round(float(g.ravel()[0]), 12)
    ((1, 1, 1, 1, 1, 1, 1, 1), -6.0)
    """
    R = np.asarray(offsets, float)                                  # (M, d)
    ph = np.asarray(kvec, float) @ R.T                              # (K, M)
    sn, cs = np.sin(ph), np.cos(ph)

    def c_of(term):                                 # (1, 1, ne, nr, ng, 1, 1, 1)
        c = np.asarray(term.coefficient(coef), float)
        return c.reshape((1, 1) + c.shape + (1, 1, 1))

    def vec(name):                                  # v (K, Np, 1,1,1, d), ∂_j v (…, j, d)
        g = _term_tables(tables, name)                              # (Np, M, d)
        v = np.einsum("km,pmx->kpx", sn, g)[:, :, None, None, None, :]
        dv = np.einsum("km,mj,pmx->kpjx", cs, R, g)[:, :, None, None, None]
        return v, dv

    out = 0.0
    for term in _bounded_terms(terms):
        if isinstance(term, MatrixTerm):
            T = _term_tables(tables, term.sum)                      # (Np, M, d, d)
            part = np.einsum("km,mj,pmxy->kpjxy", sn, R, T)[:, :, None, None, None]
        else:
            u, du = vec(term.left)
            v, dv = vec(term.right)
            part = (du[..., :, None] * v[..., None, None, :]
                    + u[..., None, :, None] * dv[..., None, :])
        out = out + c_of(term) * part
    return np.asarray(out)
