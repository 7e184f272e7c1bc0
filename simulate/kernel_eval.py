"""Fast exact evaluation of a dispersion kernel's W and dW/dr on pair arrays.

The kernel is defined once, as a sympy expression, in :mod:`dispersion.kernels`.
For piecewise-polynomial kernels (cubic spline, quintic, Wendland) this module
reads the polynomial pieces out of that same expression, re-expands each
about its upper end (no cancellation near the support edge) and evaluates
them with Horner's rule, which is exact to round-off and
about ten times faster than the generic lambdified ``Piecewise`` (0.2 ms
against 2.3 ms for 25 000 pairs).  Kernels that are not piecewise polynomials
(the truncated Gaussian) fall back to :meth:`Kernel.W` / :meth:`Kernel.dW`.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from dispersion.kernels import get_kernel, q

__all__ = ["PairKernel"]


def _pieces(expr, support, upper_bound=None):
    """[(upper_q, poly coefficients high→low), ...] or None if not polynomial pieces.

    Nested ``Piecewise`` (as :func:`dispersion.make_kernel` builds them) are
    flattened; pieces beyond the support are dropped.
    """
    top = float(support) if upper_bound is None else upper_bound
    args = expr.args if isinstance(expr, sp.Piecewise) else ((expr, True),)
    out, lower = [], 0.0
    for e, cond in args:
        if lower >= top:
            break
        if cond is True or cond == sp.true:
            upper = top
        elif isinstance(cond, (sp.StrictLessThan, sp.LessThan)) and cond.lhs == q:
            upper = min(float(cond.rhs), top)
        else:
            return None
        if isinstance(e, sp.Piecewise):
            inner = _pieces(e, support, upper)
            if inner is None:
                return None
            out.extend(inner)
        else:
            try:
                # expanded about the piece's upper end: no cancellation near the
                # support edge, e.g. (2 - q)^3 = -s^3 with s = q - 2
                poly = sp.Poly(sp.expand(e.subs(q, q + sp.nsimplify(upper))), q)
            except sp.PolynomialError:
                return None
            coeffs = poly.all_coeffs()
            if not all(c.is_number for c in coeffs):
                return None
            out.append((upper, [float(c) for c in coeffs]))
        lower = upper
    return out


def _horner(c, s):
    """(…(c[0] s + c[1]) s + …) s + c[-1] for coefficient rows c, in place (the same
    operations as ``w = w * s + c[p]``)."""
    out = c[0] * s if len(c) > 1 else c[0].copy()
    for p in range(1, len(c)):
        out += c[p]
        if p < len(c) - 1:
            out *= s
    return out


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
        pieces = _pieces(self.kernel.shape(dim), self.kernel.support)
        self._table = None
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
            self._table = (C, dC)
            # one gather per evaluation: rows = upper end, W coefficients, dW coefficients
            self._rows = np.ascontiguousarray(np.vstack([self._uppers, C.T, dC.T]))

    def __call__(self, r, h):
        """(W, dW/dr) at distances r with smoothing lengths h (broadcast)."""
        h = np.asarray(h, dtype=float)
        qq = np.asarray(r, dtype=float) / h
        d = self.dim
        if self._table is None:
            return (self.kernel.w(qq, dim=d) / h**d,
                    self.kernel.w(qq, dim=d, derivative=1) / h ** (d + 1))
        C, dC = self._table
        # piece index (breaks are few): number of breaks at or below q; the last
        # row of the tables (beyond the support) is zero
        idx = (qq >= self._breaks[0]).view(np.uint8)
        for b in self._breaks[1:]:
            idx = idx + (qq >= b).view(np.uint8)
        G = np.take(self._rows, idx.astype(np.intp), axis=1)
        s = qq - G[0]
        k = C.shape[1]
        W, dW = _horner(G[1:k + 1], s), _horner(G[k + 1:], s)
        return W / h**d, dW / h ** (d + 1)

    def W0(self, h):
        """W(0, h), the self-contribution to the summation density."""
        return self(np.zeros_like(np.asarray(h, dtype=float)), h)[0]
