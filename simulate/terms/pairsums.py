"""Pure pair sums, compiled: the summation density, the continuity rate, the SPH velocity
gradient and the XSPH velocity, and the inlined helpers of every pair loop (minimum
image, small integer powers).

Every function is a pure function of named arrays and the pair index arrays ``i < j``
(each pair once, sorted by i).  The pair geometry is passed as positions ``x`` (N, d),
the periodic box ``box`` (d,) (0 along open axes: no minimum image there) and
``F`` = (dW/dr)/r per pair, so that ∇_i W_ij = F_ij (x_i − x_j) is recomputed in the
loop instead of stored (the gradient for j is −∇_i W_ij).  Per-pair vectors and tensors
are component-first, (d, npair) and (d, d, npair); per-particle ones (N, d), (N, d, d).

The momentum sums (2.1), (4.11) are not here: the model's one pair pass computes them
(:mod:`simulate.terms.pairpass`).  These sums are called by the terms and scenes that
need them outside that pass (summation density, ∇v of the elastic terms, the linearised
rates of a lattice mode).  The loops follow one skeleton (:mod:`simulate.parallel`,
``docs/solver_core.md``): the pairs are cut into one chunk per thread, each chunk
scatters into its own buffer, and the buffers are summed per particle.  The numpy forms
of the same sums are the test oracle in ``tests/sph_oracle.py``.

References: Monaghan (2000) J. Comput. Phys. 159 — continuity (3.2), velocity gradient
(4.10), XSPH (4.14); Monaghan (1992) ARA&A 30 for the summation density.
"""
from __future__ import annotations

import functools
from types import SimpleNamespace

import numba
import numpy as np

from ..parallel import chunk_bounds, chunks, jit, pair_loop, sum_chunks

__all__ = ["kernels", "ipow", "min_image_dx", "summation_density", "continuity_rate",
           "velocity_gradient", "xsph_velocity"]


@jit(inline="always")
def ipow(f, n):
    """f**n by repeated squaring for a small non-negative integer n (the same products
    as the numpy oracle), else the float power."""
    if n == int(n) and 0 <= n <= 16:
        k = int(n)
        if k == 0:
            return 1.0
        out = 1.0
        first = True
        base = f
        while k:
            if k & 1:
                out = base if first else out * base
                first = False
            k >>= 1
            if k:
                base = base * base
        return out
    return f**n


@jit(inline="always")
def min_image_dx(x, box, a, b, k, periodic):
    """Component k of x_a − x_b, minimum image if ``periodic`` (a compile-time constant
    where the caller passes one)."""
    v = x[a, k] - x[b, k]
    if periodic:
        v -= box[k] * np.round(v / box[k])
    return v


def kernels(d, periodic=None):
    """The compiled pair loops for dimension ``d`` and the periodic axes ``periodic``
    (tuple of bool, default none): both are compile-time constants in them (the
    component loops unroll, open axes skip the minimum image).  Compiled on first use
    and cached on disk."""
    per = (False,) * d if periodic is None else tuple(bool(p) for p in periodic)
    return _kernels(d, per)


@functools.cache
def _kernels(d, per):
    # closures capture plain constants only (d, per): functions are module globals, so
    # that the disk cache recognises the compiled code in the next process
    dec = pair_loop("pairsums", d, per, module=__name__)

    @dec
    def summation(m, W, W0, i, j, nchunk):
        n = m.size
        npair = i.size
        buf = np.zeros((nchunk, n, 1))
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            for p in range(lo, hi):
                a, b = i[p], j[p]
                buf[c, a, 0] += m[b] * W[p]
                buf[c, b, 0] += m[a] * W[p]
        s = sum_chunks(buf, nchunk)
        out = np.empty(n)
        for a in range(n):
            out[a] = m[a] * W0[a] + s[a, 0]
        return out

    @dec
    def continuity(m, v, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, 1))
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                vg = 0.0
                for k in range(d):
                    vg += (v[a, k] - v[b, k]) * (min_image_dx(x, box, a, b, k, per[k]) * f)
                buf[c, a, 0] += m[b] * vg
                buf[c, b, 0] += m[a] * vg
        return sum_chunks(buf, nchunk)[:, 0].copy()

    @dec
    def grad_v(V, v, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d * d))
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            g = np.empty(d)
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                Vb, Va = V[b], V[a]
                for q in range(d):
                    g[q] = min_image_dx(x, box, a, b, q, per[q]) * f
                for k in range(d):
                    dv = v[b, k] - v[a, k]
                    for q in range(d):
                        o = dv * g[q]
                        buf[c, a, k * d + q] += Vb * o
                        buf[c, b, k * d + q] += Va * o
        return sum_chunks(buf, nchunk)

    @dec
    def xsph(v, m, rho, W, i, j, eps_x, nchunk):
        n = v.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d))
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            for p in range(lo, hi):
                w = W[p]
                if w == 0.0:
                    continue
                a, b = i[p], j[p]
                s = eps_x * w / (0.5 * (rho[a] + rho[b]))
                for k in range(d):
                    dv = s * (v[b, k] - v[a, k])
                    buf[c, a, k] += m[b] * dv
                    buf[c, b, k] -= m[a] * dv
        out = sum_chunks(buf, nchunk).copy()
        for a in range(n):
            for k in range(d):
                out[a, k] += v[a, k]
        return out

    return SimpleNamespace(summation=summation, continuity=continuity, grad_v=grad_v,
                           xsph=xsph)


def _k(x, box):
    return _kernels(x.shape[1], tuple(b > 0 for b in box.tolist()))


def summation_density(m, W, W0, i, j):
    """ρ_a = m_a W(0, h_a) + Σ_b m_b W_ab (summation density, Monaghan (1992) (2.6))."""
    W0 = np.ascontiguousarray(np.broadcast_to(np.asarray(W0, dtype=float), m.shape))
    return kernels(1).summation(m, W, W0, i, j, chunks(i.size))


def continuity_rate(m, v, x, box, F, i, j):
    """dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab  (3.2)."""
    return _k(x, box).continuity(m, v, x, box, F, i, j, chunks(i.size))


def velocity_gradient(m, rho, v, x, box, F, i, j):
    """The SPH velocity gradient (4.10): (∂v^k/∂x^l)_a = Σ_b (m_b/ρ_b)(v_b^k − v_a^k)
    ∂W_ab/∂x_a^l, as (N, d, d) with [a, k, l].

    For v = G x it gives G · L_a, L_a = Σ_b (m_b/ρ_b)(x_b − x_a) ⊗ ∇_a W_ab the kernel's
    lattice sum (≈ I in the interior of a well-resolved particle set).
    """
    n, d = x.shape
    return _k(x, box).grad_v(m / rho, v, x, box, F, i, j, chunks(i.size)).reshape(n, d, d)


def xsph_velocity(v, m, rho, W, i, j, *, eps_x=0.5):
    """dx_a/dt = v_a + ε_X Σ_b m_b/ρ̄_ab (v_b − v_a) W_ab  (4.14, ε_X = 0.5)."""
    return kernels(v.shape[1]).xsph(v, m, rho, W, i, j, float(eps_x), chunks(i.size))
