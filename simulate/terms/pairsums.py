"""Pure pair sums, compiled: scatter of pair quantities, density, pair-force application
(scalar and tensor channels), the SPH velocity gradient, XSPH, pair energy sums.

Every function is a pure function of named arrays and the pair index arrays ``i < j``
(each pair once, sorted by i).  The pair geometry is passed as positions ``x`` (N, d),
the periodic box ``box`` (d,) (0 along open axes: no minimum image there) and
``F`` = (dW/dr)/r per pair, so that ∇_i W_ij = F_ij (x_i − x_j) is recomputed in the
loop instead of stored (the gradient for j is −∇_i W_ij).  Per-pair vectors and tensors
are component-first, (d, npair) and (d, d, npair); per-particle ones (N, d), (N, d, d).

The loops follow one pattern (docs/solver_core.md): the pairs are cut into one chunk per
thread (:func:`simulate.parallel.chunks`), each chunk scatters into its own buffer,
and the buffers are summed per particle.  The numpy forms of the same sums are the test
oracle in ``tests/sph_oracle.py``.

References: Monaghan (2000) J. Comput. Phys. 159 — momentum (2.1), (4.11), continuity
(3.2), velocity gradient (4.10), XSPH (4.14); Monaghan (1992) ARA&A 30 for the summation
density.
"""
from __future__ import annotations

import functools
from types import SimpleNamespace

import numba
import numpy as np

from ..parallel import chunks, jit, variant

__all__ = ["kernels", "scatter", "scatter_vec", "scatter_tensor", "ipow", "summation_density",
           "continuity_rate", "pair_acceleration", "tensor_pair_acceleration",
           "velocity_gradient", "xsph_velocity", "pair_sum", "pair_power", "pair_powers",
           "particle_tensor_acceleration", "pair_dx"]


@jit(inline="always")
def pair_dx(x, box, a, b, k):
    """Component k of x_a − x_b, minimum image where box[k] > 0."""
    dxk = x[a, k] - x[b, k]
    if box[k] > 0:
        dxk -= box[k] * np.round(dxk / box[k])
    return dxk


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


def kernels(d, periodic=None):
    """The compiled pair loops for dimension ``d`` and the periodic axes ``periodic``
    (tuple of bool, default none): both are compile-time constants in them (the
    component loops unroll, open axes skip the minimum image).  Compiled on first use
    and cached on disk."""
    per = (False,) * d if periodic is None else tuple(bool(p) for p in periodic)
    return _kernels(d, per)


@jit(inline="always")
def _pdx(x, box, a, b, k, periodic):
    """Component k of x_a − x_b, minimum image if ``periodic`` (a compile-time constant
    where the caller passes one)."""
    v = x[a, k] - x[b, k]
    if periodic:
        v -= box[k] * np.round(v / box[k])
    return v


@jit(inline="always")
def _finish(buf, nchunk):
    """Σ over the chunk axis of buf (nchunk, n, k); chunk 0 itself if alone (serial:
    a second parallel region costs more to compile than it saves)."""
    if nchunk == 1:
        return buf[0]
    _, n, k = buf.shape
    out = np.empty((n, k))
    for a in range(n):
        for q in range(k):
            s = buf[0, a, q]
            for c in range(1, nchunk):
                s += buf[c, a, q]
            out[a, q] = s
    return out


@functools.cache
def _kernels(d, per):
    # closures capture plain constants only (d, per): functions are module globals, so
    # that the disk cache recognises the compiled code in the next process
    dec = variant(("pairsums", d, per))

    @dec
    def scatter_(i, j, w_i, w_j, n, nchunk):
        k, npair = w_i.shape
        buf = np.zeros((nchunk, n, k))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            for p in range(lo, hi):
                a, b = i[p], j[p]
                for q in range(k):
                    buf[c, a, q] += w_i[q, p]
                    buf[c, b, q] += w_j[q, p]
        return _finish(buf, nchunk)

    @dec
    def summation(m, W, W0, i, j, nchunk):
        n = m.size
        npair = i.size
        buf = np.zeros((nchunk, n, 1))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            for p in range(lo, hi):
                a, b = i[p], j[p]
                buf[c, a, 0] += m[b] * W[p]
                buf[c, b, 0] += m[a] * W[p]
        s = _finish(buf, nchunk)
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
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                vg = 0.0
                for k in range(d):
                    vg += (v[a, k] - v[b, k]) * (_pdx(x, box, a, b, k, per[k]) * f)
                buf[c, a, 0] += m[b] * vg
                buf[c, b, 0] += m[a] * vg
        return _finish(buf, nchunk)[:, 0].copy()

    @dec
    def pair_acc(m, coef, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                cf = coef[p]
                for k in range(d):
                    g = _pdx(x, box, a, b, k, per[k]) * f
                    buf[c, a, k] -= m[b] * cf * g
                    buf[c, b, k] += m[a] * cf * g
        return _finish(buf, nchunk)

    @dec
    def tensor_acc(m, T, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            g = np.empty(d)
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                for k in range(d):
                    g[k] = _pdx(x, box, a, b, k, per[k]) * f
                for k in range(d):
                    tg = 0.0
                    for q in range(d):
                        tg += T[k, q, p] * g[q]
                    buf[c, a, k] += m[b] * tg
                    buf[c, b, k] -= m[a] * tg
        return _finish(buf, nchunk)

    @dec
    def grad_v(V, v, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d * d))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            g = np.empty(d)
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                Vb, Va = V[b], V[a]
                for q in range(d):
                    g[q] = _pdx(x, box, a, b, q, per[q]) * f
                for k in range(d):
                    dv = v[b, k] - v[a, k]
                    for q in range(d):
                        o = dv * g[q]
                        buf[c, a, k * d + q] += Vb * o
                        buf[c, b, k * d + q] += Va * o
        return _finish(buf, nchunk)

    @dec
    def xsph(v, m, rho, W, i, j, eps_x, nchunk):
        n = v.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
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
        out = _finish(buf, nchunk).copy()
        for a in range(n):
            for k in range(d):
                out[a, k] += v[a, k]
        return out

    @dec
    def psum(m, A, B, i, j, nchunk):
        npair = i.size
        part = np.zeros(nchunk)
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            s = 0.0
            for p in range(lo, hi):
                s += m[i[p]] * m[j[p]] * A[p] * B[p]
            part[c] = s
        return part.sum()

    @dec
    def ppower(m, coefs, v, x, box, F, i, j, nchunk):
        nq, npair = coefs.shape
        part = np.zeros((nchunk, nq))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                vg = 0.0
                for k in range(d):
                    vg += (v[a, k] - v[b, k]) * (_pdx(x, box, a, b, k, per[k]) * f)
                w = m[a] * m[b] * vg
                for q in range(nq):
                    part[c, q] += w * coefs[q, p]
        out = np.zeros(nq)
        for q in range(nq):
            for c in range(nchunk):
                out[q] -= part[c, q]
        return out

    @dec
    def ptensor_acc(m, A, B, wB, x, box, F, i, j, nchunk):
        n = x.shape[0]
        npair = i.size
        has_B = wB.size > 0
        buf = np.zeros((nchunk, n, d))
        for c in numba.prange(nchunk):
            lo, hi = c * npair // nchunk, (c + 1) * npair // nchunk
            g = np.empty(d)
            for p in range(lo, hi):
                f = F[p]
                if f == 0.0:
                    continue
                a, b = i[p], j[p]
                for k in range(d):
                    g[k] = _pdx(x, box, a, b, k, per[k]) * f
                wp = wB[p] if has_B else 0.0
                for k in range(d):
                    tg = 0.0
                    for q in range(d):
                        t = A[a, k, q] + A[b, k, q]
                        if has_B:
                            t += wp * (B[a, k, q] + B[b, k, q])
                        tg += t * g[q]
                    buf[c, a, k] += m[b] * tg
                    buf[c, b, k] -= m[a] * tg
        return _finish(buf, nchunk)

    return SimpleNamespace(ptensor_acc=ptensor_acc, scatter=scatter_, summation=summation, continuity=continuity,
                           pair_acc=pair_acc, tensor_acc=tensor_acc, grad_v=grad_v, xsph=xsph,
                           psum=psum, ppower=ppower)


def _k(x, box):
    return _kernels(x.shape[1], tuple(b > 0 for b in box.tolist()))


def scatter(i, j, w_i, w_j, n):
    """Particle sums s_a = Σ_{pairs (a, ·)} w_i + Σ_{pairs (·, a)} w_j.

    Examples
    --------
    >>> scatter(np.array([0, 0]), np.array([1, 2]), np.array([1.0, 2.0]),
    ...         np.array([10.0, 20.0]), 3).tolist()
    [3.0, 10.0, 20.0]
    """
    w_i = np.ascontiguousarray(w_i, dtype=float).reshape(1, -1)
    w_j = np.ascontiguousarray(w_j, dtype=float).reshape(1, -1)
    return kernels(1).scatter(i, j, w_i, w_j, int(n), chunks(i.size))[:, 0].copy()


def scatter_vec(i, j, w_i, w_j, n):
    """:func:`scatter` for (d, npair) weights → (n, d)."""
    return kernels(1).scatter(i, j, np.ascontiguousarray(w_i, dtype=float),
                               np.ascontiguousarray(w_j, dtype=float), int(n), chunks(i.size))


def scatter_tensor(i, j, w_i, w_j, n):
    """:func:`scatter` for (d, d, npair) weights → (n, d, d)."""
    d = w_i.shape[0]
    out = kernels(1).scatter(i, j, np.ascontiguousarray(w_i, dtype=float).reshape(d * d, -1),
                              np.ascontiguousarray(w_j, dtype=float).reshape(d * d, -1),
                              int(n), chunks(i.size))
    return out.reshape(n, d, d)


def summation_density(m, W, W0, i, j):
    """ρ_a = m_a W(0, h_a) + Σ_b m_b W_ab (summation density, Monaghan (1992) (2.6))."""
    W0 = np.ascontiguousarray(np.broadcast_to(np.asarray(W0, dtype=float), m.shape))
    return kernels(1).summation(m, W, W0, i, j, chunks(i.size))


def continuity_rate(m, v, x, box, F, i, j):
    """dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab  (3.2)."""
    return _k(x, box).continuity(m, v, x, box, F, i, j, chunks(i.size))


def pair_acceleration(m, coef, x, box, F, i, j):
    """dv_a/dt = −Σ_b m_b coef_ab ∇_a W_ab for a symmetric pair coefficient (2.1)."""
    return _k(x, box).pair_acc(m, coef, x, box, F, i, j, chunks(i.size))


def tensor_pair_acceleration(m, T, x, box, F, i, j):
    """dv_a/dt = Σ_b m_b T_ab · ∇_a W_ab for a symmetric (T_ab = T_ba) per-pair tensor
    T (d, d, npair) — the form of (4.11) with T = σ_a/ρ_a² + σ_b/ρ_b² + R_ab f^n − Π_ab I.

    For T = −coef I it is :func:`pair_acceleration`.

    Examples
    --------
    >>> x, box, F = np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros(2), np.array([-0.5])
    >>> i, j = np.array([0]), np.array([1])
    >>> T = -2.0 * np.eye(2)[:, :, None]
    >>> bool(np.allclose(tensor_pair_acceleration(np.ones(2), T, x, box, F, i, j),
    ...                  pair_acceleration(np.ones(2), np.array([2.0]), x, box, F, i, j)))
    True
    """
    return _k(x, box).tensor_acc(m, np.ascontiguousarray(T, dtype=float), x, box, F, i, j,
                                 chunks(i.size))


def particle_tensor_acceleration(m, A, x, box, F, i, j, *, B=None, wB=None):
    """dv_a/dt = Σ_b m_b [(A_a + A_b) + w_ab (B_a + B_b)] · ∇_a W_ab for per-particle
    tensors A, B (N, d, d) and a per-pair weight w (npair,) — the stress form of (4.11):
    A = σ/ρ² (σ = −P I + S), B = R^ij the artificial stress (4.12), w = f_ab^n (2.3),
    without building a (d, d, npair) array.

    Examples
    --------
    With A = −(P/ρ²) I this is the pressure force of :func:`pair_acceleration`:

    >>> x, box, F = np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros(2), np.array([-0.5])
    >>> i, j = np.array([0]), np.array([1])
    >>> A = -np.eye(2)[None].repeat(2, axis=0)
    >>> bool(np.allclose(particle_tensor_acceleration(np.ones(2), A, x, box, F, i, j),
    ...                  pair_acceleration(np.ones(2), np.array([2.0]), x, box, F, i, j)))
    True
    """
    A = np.ascontiguousarray(A, dtype=float)
    if B is None:
        B3, w = _EMPTY3, _EMPTY1
    else:
        B3 = np.ascontiguousarray(B, dtype=float)
        w = np.ascontiguousarray(wB, dtype=float)
    return _k(x, box).ptensor_acc(m, A, B3, w, x, box, F, i, j, chunks(i.size))


_EMPTY1 = np.zeros(0)
_EMPTY3 = np.zeros((0, 0, 0))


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


def pair_sum(m, A, B, i, j):
    """Σ_pairs m_i m_j A_p B_p (e.g. the artificial-pressure potential, B = W/(n + 1))."""
    return float(kernels(1).psum(m, A, B, i, j, chunks(i.size)))


def pair_powers(m, coefs, v, x, box, F, i, j):
    """Rates of work of scalar-channel pair forces, −Σ_pairs m_i m_j coef_ij
    (v_i − v_j)·∇_i W_ij (what their forces add to the kinetic energy per unit time),
    for each row of ``coefs`` (k, npair), in one pass."""
    coefs = np.ascontiguousarray(coefs, dtype=float)
    return _k(x, box).ppower(m, coefs, v, x, box, F, i, j, chunks(i.size))


def pair_power(m, coef, v, x, box, F, i, j):
    """:func:`pair_powers` of one coefficient."""
    return float(pair_powers(m, coef[None, :], v, x, box, F, i, j)[0])
