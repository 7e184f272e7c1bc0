"""Pure pair sums: scatter of pair quantities, density, pair-force application, ∇v, XSPH.

Every function is a pure function of named arrays and the pair index arrays ``i < j``
(each pair once).  ``dx`` = x_i − x_j and ``gW`` = ∇_i W_ij are stored component-first,
shape (d, npair) (contiguous per component, which is what makes the gathers and
bincounts fast); the gradient for j is −gW.  Per-pair tensors are (d, d, npair);
per-particle tensors (N, d, d).  Pair → particle sums use :func:`scatter`
(``np.bincount``, much faster than ``np.add.at``).

References: Monaghan (2000) J. Comput. Phys. 159 — momentum (2.1), (4.11), continuity
(3.2), velocity gradient (4.10), XSPH (4.14); Monaghan (1992) ARA&A 30 for the summation
density.
"""
from __future__ import annotations

import numpy as np

__all__ = ["scatter", "scatter_vec", "scatter_tensor", "ipow", "summation_density",
           "continuity_rate", "pair_acceleration", "tensor_pair_acceleration",
           "velocity_gradient", "xsph_velocity"]


def scatter(i, j, w_i, w_j, n):
    """Particle sums s_a = Σ_{pairs (a, ·)} w_i + Σ_{pairs (·, a)} w_j via bincount.

    Examples
    --------
    >>> scatter(np.array([0, 0]), np.array([1, 2]), np.array([1.0, 2.0]),
    ...         np.array([10.0, 20.0]), 3).tolist()
    [3.0, 10.0, 20.0]
    """
    return np.bincount(i, weights=w_i, minlength=n) + np.bincount(j, weights=w_j, minlength=n)


def scatter_vec(i, j, w_i, w_j, n):
    """:func:`scatter` for (d, npair) weights → (n, d)."""
    d = w_i.shape[0]
    out = np.empty((n, d))
    for k in range(d):                                  # over dimensions, not particles
        out[:, k] = scatter(i, j, w_i[k], w_j[k], n)
    return out


def scatter_tensor(i, j, w_i, w_j, n):
    """:func:`scatter` for (d, d, npair) weights → (n, d, d)."""
    d = w_i.shape[0]
    out = np.empty((n, d, d))
    for k in range(d):                                  # over components, not particles
        for m in range(d):
            out[:, k, m] = scatter(i, j, w_i[k, m], w_j[k, m], n)
    return out


def ipow(f, n):
    """f**n, by repeated squaring when n is a small non-negative integer (30x faster
    than the float power for n = 4).

    Examples
    --------
    >>> ipow(np.array([2.0]), 4).tolist(), ipow(np.array([4.0]), 0.5).tolist()
    ([16.0], [2.0])
    """
    if float(n).is_integer() and 0 <= n <= 16:
        n = int(n)
        if n == 0:
            return np.ones_like(f)
        out = None                                      # 1 * base = base exactly
        base = f
        while n:
            if n & 1:
                out = base if out is None else out * base
            n >>= 1
            if n:
                base = base * base
        return out.copy() if out is f else out
    return f**n


def summation_density(m, W, W0, i, j):
    """ρ_a = m_a W(0, h_a) + Σ_b m_b W_ab (summation density, Monaghan 1992 eq. 2.6)."""
    n = m.shape[0]
    return m * W0 + scatter(i, j, m[j] * W, m[i] * W, n)


def continuity_rate(m, vgW, i, j, *, m_i=None, m_j=None):
    """dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab  (3.2); ``vgW`` = (v_i − v_j)·∇_i W_ij."""
    m_i = np.take(m, i) if m_i is None else m_i
    m_j = np.take(m, j) if m_j is None else m_j
    w_i = m_j * vgW
    w_j = w_i if m_j is m_i else m_i * vgW               # equal masses: one product
    return scatter(i, j, w_i, w_j, m.shape[0])


def pair_acceleration(m, coef, gW, i, j, *, m_i=None, m_j=None):
    """dv_a/dt = −Σ_b m_b coef_ab ∇_a W_ab for a symmetric pair coefficient (2.1)."""
    m_i = m[i] if m_i is None else m_i
    m_j = m[j] if m_j is None else m_j
    d, n = gW.shape[0], m.shape[0]
    out = np.empty((n, d))
    ci = m_i * coef
    if np.ndim(m_i) == 0 and np.ndim(m_j) == 0 and m_i == m_j:
        # equal masses: the i-side weight is exactly minus the j-side one
        for k in range(d):
            w = ci * gW[k]
            out[:, k] = np.bincount(j, weights=w, minlength=n) - np.bincount(i, weights=w,
                                                                            minlength=n)
        return out
    cj = -m_j * coef
    for k in range(d):                                  # over dimensions, not particles
        out[:, k] = scatter(i, j, cj * gW[k], ci * gW[k], n)
    return out


def tensor_pair_acceleration(m, T, gW, i, j):
    """dv_a/dt = Σ_b m_b T_ab · ∇_a W_ab for a symmetric (T_ab = T_ba) per-pair tensor
    T (d, d, npair) — the form of (4.11) with T = σ_a/ρ_a² + σ_b/ρ_b² + R_ab f^n − Π_ab I.

    For T = −coef I it is :func:`pair_acceleration`.

    Examples
    --------
    >>> i, j = np.array([0]), np.array([1])
    >>> gW = np.array([[0.5], [0.0]])
    >>> T = -2.0 * np.eye(2)[:, :, None]
    >>> bool(np.allclose(tensor_pair_acceleration(np.ones(2), T, gW, i, j),
    ...                  pair_acceleration(np.ones(2), np.array([2.0]), gW, i, j)))
    True
    """
    f = np.einsum("klp,lp->kp", T, gW)                  # T_ab · ∇_a W_ab, (d, npair)
    n = m.shape[0]
    return scatter_vec(i, j, np.take(m, j)[None, :] * f, -np.take(m, i)[None, :] * f, n)


def velocity_gradient(m, rho, v, gW, i, j):
    """The SPH velocity gradient (4.10): (∂v^k/∂x^l)_a = Σ_b (m_b/ρ_b)(v_b^k − v_a^k)
    ∂W_ab/∂x_a^l, as (N, d, d) with [a, k, l].

    For v = G x it gives G · L_a, L_a = Σ_b (m_b/ρ_b)(x_b − x_a) ⊗ ∇_a W_ab the kernel's
    lattice sum (≈ I in the interior of a well-resolved particle set).
    """
    n = m.shape[0]
    vt = np.ascontiguousarray(v.T)
    dv = np.take(vt, j, axis=1) - np.take(vt, i, axis=1)          # v_j − v_i, (d, npair)
    outer = dv[:, None, :] * gW[None, :, :]                       # (d, d, npair)
    Vj = np.take(m, j) / np.take(rho, j)
    Vi = np.take(m, i) / np.take(rho, i)
    # a = i, b = j: V_j (v_j − v_i) ⊗ ∇_i W;  a = j, b = i: V_i (v_i − v_j) ⊗ (−∇_i W)
    return scatter_tensor(i, j, Vj * outer, Vi * outer, n)


def xsph_velocity(v, m, rho, W, i, j, *, eps_x=0.5):
    """dx_a/dt = v_a + ε_X Σ_b m_b/ρ̄_ab (v_b − v_a) W_ab  (4.14, ε_X = 0.5)."""
    rbar = 0.5 * (rho[i] + rho[j])
    w = (eps_x * W / rbar)[None, :] * (v[j] - v[i]).T
    return v + scatter_vec(i, j, m[j][None, :] * w, -m[i][None, :] * w, m.shape[0])
