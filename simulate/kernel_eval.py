"""Fast exact evaluation of a dispersion kernel's W and dW/dr: compiled, from the table.

The kernel is defined once, as a sympy expression, in :mod:`dispersion.kernels`.
For piecewise-polynomial kernels (cubic spline, quintic, Wendland) this module
reads the polynomial pieces out of that same expression, re-expands each
about its upper end (no cancellation near the support edge) and stores the
coefficients (normalisation included) as a table; the compiled pair loops evaluate
it with Horner's rule (:func:`kernel_table_eval`, inlined into them), exact to
round-off — no kernel formula is written by hand.  Kernels that are not piecewise
polynomials (the truncated Gaussian) fall back to :meth:`Kernel.W` / :meth:`Kernel.dW`
(numpy, from the lambdified expression).
"""
from __future__ import annotations

import functools

import numba
import numpy as np
import sympy as sp

from dispersion.kernels import get_kernel, q

from .parallel import chunk_bounds, chunks, jit, pair_loop

__all__ = ["PairKernel", "kernel_table_eval", "table_wdw", "pair_wf", "uniform_h_powers",
           "pair_kernel_values", "pair_geometry"]


def _pieces(kernel, dim):
    """[(upper_q, poly coefficients high→low), ...] of w(q) in ``dim`` D, or None if it is
    not polynomial pieces: the kernel's exact pieces (:meth:`dispersion.Kernel.pieces`),
    each expanded about its upper end — no cancellation near the support edge, e.g.
    (2 - q)^3 = -s^3 with s = q - 2."""
    pieces = kernel.pieces(dim)
    if pieces is None:
        return None
    out = []
    for _, upper, poly in pieces:
        shifted = sp.Poly(sp.expand(poly.as_expr().subs(q, q + upper)), q)
        out.append((float(upper), [float(c) for c in shifted.all_coeffs()]))
    return out


@jit(inline="always")
def kernel_table_eval(qq, breaks, uppers, C, dC):
    """(w, dw/dq) at one q from the piece table: piece k = number of breaks ≤ q (the last
    row, beyond the support, is zero), Horner in s = q − upper_k."""
    k = 0
    for b in range(breaks.size):
        if qq >= breaks[b]:
            k += 1
    s = qq - uppers[k]
    nc = C.shape[1]
    w = C[k, 0] * s if nc > 1 else C[k, 0]
    for p in range(1, nc):
        w += C[k, p]
        if p < nc - 1:
            w *= s
    nd = dC.shape[1]
    dw = dC[k, 0] * s if nd > 1 else dC[k, 0]
    for p in range(1, nd):
        dw += dC[k, p]
        if p < nd - 1:
            dw *= s
    return w, dw


@jit
def _table_values(r, h, d, breaks, uppers, C, dC):
    n = r.size
    W = np.empty(n)
    dW = np.empty(n)
    for p in range(n):
        hp = h[p]
        w, dw = kernel_table_eval(r[p] / hp, breaks, uppers, C, dC)
        W[p] = w / hp**d
        dW[p] = dw / hp ** (d + 1)
    return W, dW


@jit(inline="always")
def table_wdw(qq, breaks, uppers, C, dC):
    """(w, dw/dq) from a piece table given as tuples (the callers pass compile-time
    constants, so the search and Horner's rule unroll with the coefficients folded in)."""
    k = 0
    for b in range(len(breaks)):
        if qq >= breaks[b]:
            k += 1
    s = qq - uppers[k]
    row, drow = C[k], dC[k]
    nc, nd = len(row), len(drow)
    w = row[0] * s if nc > 1 else row[0]
    for p in range(1, nc):
        w += row[p]
        if p < nc - 1:
            w *= s
    dw = drow[0] * s if nd > 1 else drow[0]
    for p in range(1, nd):
        dw += drow[p]
        if p < nd - 1:
            dw *= s
    return w, dw


@jit(inline="always")
def pair_wf(x, box, a, b, per, h, uniform, hinv0, hd0, hd10, breaks, uppers, C, dC, dx):
    """One pair's geometry, what every loop that evaluates the kernel inlines: x_a − x_b
    (minimum image along the axes ``per``) into ``dx``, and (r, W, F = (dW/dr)/r, 0 at
    r = 0) with h_ab = h[0] (``uniform``: 1/h, 1/h^d, 1/h^(d+1) given) or (h_a + h_b)/2."""
    d = dx.size
    r2 = 0.0
    for k in range(d):
        dxk = x[a, k] - x[b, k]
        if per[k]:
            dxk -= box[k] * np.round(dxk / box[k])
        dx[k] = dxk
        r2 += dxk * dxk
    r = np.sqrt(r2)
    if uniform:
        hinv, hd, hd1 = hinv0, hd0, hd10
    else:
        hinv = 2.0 / (h[a] + h[b])
        hd = hinv**d
        hd1 = hd * hinv
    w, dw = table_wdw(r * hinv, breaks, uppers, C, dC)
    return r, w * hd, (dw * hd1 / r if r > 0 else 0.0)


@jit(inline="always")
def uniform_h_powers(h, d):
    """1/h, 1/h^d, 1/h^(d+1) of h[0] (the uniform-h constants of :func:`pair_wf`)."""
    h0 = h[0]
    hinv0 = 1.0 / h0
    hd0 = hinv0**d
    return hinv0, hd0, hd0 * hinv0


@functools.cache
def _geometry_kernel(d, per, breaks, uppers, C, dC):
    """The compiled pair-geometry loop of one kernel table (tuples: compile-time constants),
    one dimension and one set of periodic axes (closures capture only these constants, so
    the disk cache recognises the compiled code in the next process)."""

    @pair_loop("geometry", d, per, breaks, uppers, C, dC, module=__name__)
    def geometry(x, box, i, j, h, uniform, W, F, nchunk):
        npair = i.size
        rmin = np.full(nchunk, np.inf)
        hinv0, hd0, hd10 = uniform_h_powers(h, d)
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            rm = np.inf
            dx = np.empty(d)
            for p in range(lo, hi):
                a, b = i[p], j[p]
                r, wp, f = pair_wf(x, box, a, b, per, h, uniform, hinv0, hd0, hd10, breaks,
                                   uppers, C, dC, dx)
                rm = min(rm, r)
                W[p] = wp
                F[p] = f
            rmin[c] = rm
        return W, F, rmin.min()

    return geometry


def pair_kernel_values(kernel, x, box, i, j, h, uniform, nchunk, out=None):
    """W_ij and F_ij = (dW/dr)/r per pair (i, j) (0 at r = 0) of a piecewise-polynomial
    ``kernel`` (:class:`PairKernel`), minimum image along the axes with box > 0,
    h_ij = h[0] if ``uniform`` else (h_i + h_j)/2; also min r.

    ∇_i W_ij = F_ij (x_i − x_j): the compiled term loops recompute x_i − x_j instead of
    storing it (24 bytes a pair instead of 56).
    """
    per = tuple(bool(b > 0) for b in box)
    W, F = (np.empty(i.size), np.empty(i.size)) if out is None else out
    return _geometry_kernel(kernel.dim, per, *kernel.table_tuples)(
        x, box, i, j, h, bool(uniform), W, F, nchunk)


class PairKernel:
    """W(r, h) and dW/dr(r, h) of one kernel in one dimension, vectorised over pairs.

    Parameters
    ----------
    kernel : str or Kernel
        Any name accepted by :func:`dispersion.get_kernel`.
    dim : int
        Spatial dimension (selects the normalisation and shape).

    Examples
    --------
    >>> pk = PairKernel("cubic_spline", dim=2)
    >>> from dispersion import get_kernel
    >>> r = np.linspace(0, 3, 7)
    >>> W, dW = pk(r, 1.3)
    >>> bool(np.allclose(W, get_kernel("cubic_spline").W(r, 1.3, dim=2), rtol=1e-13, atol=0))
    True
    """

    def __init__(self, kernel, *, dim):
        self.kernel = get_kernel(kernel)
        if dim not in self.kernel.dims:
            raise ValueError(f"kernel {self.kernel.name!r} has no {dim}D form")
        self.dim = int(dim)
        self.radius = self.kernel.radius
        sig = float(self.kernel.sigma(dim))
        pieces = _pieces(self.kernel, dim)
        self._table = None
        self._tuples = None
        if pieces is not None:
            deg = max(len(c) for _, c in pieces) - 1
            nb = len(pieces)
            C = np.zeros((nb + 1, deg + 1))           # last row: outside support → 0
            for k, (_, c) in enumerate(pieces):
                C[k, deg + 1 - len(c):] = sig * np.asarray(c)
            dC = np.zeros((nb + 1, deg))
            for p in range(deg):
                dC[:, p] = C[:, p] * (deg - p)
            self._breaks = np.array([u for u, _ in pieces])
            self._uppers = np.r_[self._breaks, self._breaks[-1]]
            self._table = (np.ascontiguousarray(C), np.ascontiguousarray(dC))

    @property
    def table_tuples(self):
        """:attr:`table` as nested tuples (the constants of the compiled loops)."""
        if self._tuples is None:
            b, u, C, dC = self.table
            self._tuples = (tuple(b.tolist()), tuple(u.tolist()),
                            tuple(tuple(r) for r in C.tolist()),
                            tuple(tuple(r) for r in dC.tolist()))
        return self._tuples

    @property
    def table(self):
        """(breaks, uppers, C, dC) of the piecewise polynomial (normalisation included),
        or None for a kernel that is not piecewise polynomial."""
        if self._table is None:
            return None
        return self._breaks, self._uppers, self._table[0], self._table[1]

    def __call__(self, r, h):
        """(W, dW/dr) at distances r with smoothing lengths h (broadcast)."""
        h = np.asarray(h, dtype=float)
        r = np.asarray(r, dtype=float)
        d = self.dim
        if self._table is None:
            qq = r / h
            return (self.kernel.w(qq, dim=d) / h**d,
                    self.kernel.w(qq, dim=d, derivative=1) / h ** (d + 1))
        shape = np.broadcast_shapes(r.shape, h.shape)
        rr = np.ascontiguousarray(np.broadcast_to(r, shape), dtype=float).ravel()
        hh = np.ascontiguousarray(np.broadcast_to(h, shape), dtype=float).ravel()
        W, dW = _table_values(rr, hh, d, *self.table)
        return W.reshape(shape), dW.reshape(shape)

    def W0(self, h):
        """W(0, h), the self-contribution to the summation density."""
        return self(np.zeros_like(np.asarray(h, dtype=float)), h)[0]


@jit
def _pair_distance(x, box, i, j):
    npair = i.size
    d = x.shape[1]
    r = np.empty(npair)
    for p in range(npair):
        a, b = i[p], j[p]
        r2 = 0.0
        for k in range(d):
            dxk = x[a, k] - x[b, k]
            if box[k] > 0:
                dxk -= box[k] * np.round(dxk / box[k])
            r2 += dxk * dxk
        r[p] = np.sqrt(r2)
    return r


def pair_geometry(kernel, x, box, i, j, h, uniform, out=None):
    """(W, F, r_min) of the pairs (i, j): W = W(r_ij, h_ij), F = (dW/dr)/r (0 at r = 0),
    h_ij = h[0] if ``uniform`` else (h_i + h_j)/2, minimum image along box > 0.

    Compiled from the kernel's piece table; a kernel without one (the Gaussian) gets r
    compiled and W, dW/dr from its lambdified expression.  ``out`` = (W, F) arrays of
    length npair to write into (the model recycles them in large runs).
    """
    if kernel.table is not None:
        return pair_kernel_values(kernel, x, box, i, j, h, uniform, chunks(i.size), out)
    r = _pair_distance(x, box, i, j)
    hp = h[0] if uniform else 0.5 * (h[i] + h[j])
    W, dW = kernel(r, hp)
    with np.errstate(invalid="ignore", divide="ignore"):
        F = np.where(r > 0, dW / r, 0.0)
    return W, F, float(np.min(r, initial=np.inf))
