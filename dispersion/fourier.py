"""The d-dimensional Fourier transform of an SPH kernel, derived symbolically.

For a radial kernel ``W(r, h) = σ_d/h^d w(r/h)`` the transform
W̃(k) = ∫ W(r) e^{−ik·r} d^d r depends on κ = kh alone and is the Hankel transform of
the radial profile:

* 1D: W̃ = 2σ ∫₀^R w(q) cos(κq) dq;
* 2D: W̃ = 2πσ ∫₀^R w(q) J₀(κq) q dq;
* 3D: W̃ = 4πσ ∫₀^R w(q) sin(κq)/(κq) q² dq,

R the support in units of h.  For a piecewise polynomial w each monomial integrates in
closed form (sympy builds the sum): q^n cos/sin by n-fold integration by parts, and
q^m J₀ by the recursion ∫₀^X t^m J₀ = X^m J₁ + (m−1)X^{m−1}J₀ − (m−1)² ∫₀^X t^{m−2}J₀,
which ends in ∫₀^X J₀ = X J₀ + (πX/2)(J₁H₀ − J₀H₁) (H the Struve functions) or
∫₀^X t J₀ = X J₁.  That closed form cancels badly at small κ (terms κ^{−n−2}), so
below κR = :data:`SERIES_SWITCH` the transform is summed from its exact moment series
W̃ = Σ_j (−1)^j κ^{2j} m_{2j} c_{d,j}, m_{2j} = ∫ W r^{2j} d^d r, c_{d,j} = 1/(2j)!,
1/(4^j j!²), 1/(2j+1)! in 1D, 2D, 3D (:data:`SERIES_TERMS` terms).  A kernel that is not
a piecewise polynomial (the truncated Gaussian, whose 2D integral has no closed form)
is integrated by Gauss–Legendre quadrature on its support (``method`` says which).

The sign of W̃ decides the pairing instability in the continuum limit (Dehnen & Aly
2012, MNRAS 425, 1068, sec. 3.2): a kernel whose W̃ is negative at some κ lets a lattice
under positive pressure pair at large neighbour numbers.  W̃ is scanned on
0 < κR ≤ :data:`SCAN_KR` (:data:`SCAN_POINTS` points); ``negative`` is min W̃ <
−:data:`NEGATIVE_TOL` (W̃(0) = 1), and ``first_zero`` the first κ where W̃ changes sign
or touches zero (a local minimum below :data:`TOUCH_REL` times max|W̃| within ±π in κ,
as sinc⁴ of the 1D M4 does
at κ = 2π), refined to 1e-12 in κ where W̃ is steep; a zero of order n is flat and
rounding places it only to ~(1e-16)^(1/n) (1e-3 for the 1D M5).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.special
import sympy as sp
from scipy.optimize import brentq, minimize_scalar

from .kernels import get_kernel

__all__ = ["KernelFourier", "kernel_fourier", "kappa", "SERIES_SWITCH", "SERIES_TERMS",
           "SCAN_KR", "SCAN_POINTS", "NEGATIVE_TOL"]

#: The dimensionless wavenumber κ = kh of every transform expression.
kappa = sp.Symbol("kappa", positive=True)

SERIES_SWITCH = 4.0      # κR below which the moment series is summed
SERIES_TERMS = 40        # terms of the moment series (κR < 4: error < 1e-30)
SCAN_KR = 200.0          # the sign scan covers 0 < κR <= SCAN_KR
SCAN_POINTS = 20001      # points of the sign scan
NEGATIVE_TOL = 1e-12     # W̃ < −NEGATIVE_TOL (W̃(0) = 1) counts as negative
TOUCH_REL = 1e-8         # a local minimum below TOUCH_REL x max|W̃| within ±π touches zero
_GL_NODES = 600          # Gauss–Legendre nodes for non-polynomial kernels


class StruveH(sp.Function):
    """The Struve function H_ν(x) (evaluated by scipy.special.struve)."""

    nargs = 2


_MODULES = [{"StruveH": scipy.special.struve, "besselj": scipy.special.jv}, "numpy"]


@dataclass(frozen=True, eq=False)
class KernelFourier:
    """W̃(κ) of one kernel in one dimension (κ = kh; W̃(0) = 1).

    Attributes
    ----------
    kernel, dim : the kernel's name and the dimension.
    expr : sympy expression in :data:`kappa` (closed form), or None (quadrature).
    method : ``"closed form"`` or ``"gauss-legendre"``.
    negative : bool — W̃ < −NEGATIVE_TOL somewhere on the scan.
    min_value, kappa_min : the smallest W̃ on the scan and where (κ = kh).
    first_zero : first κ where W̃ changes sign or touches zero (nan if none on the scan).
    kappa_scan : the end of the scan (κ = SCAN_KR/R).

    Examples
    --------
    >>> ft = kernel_fourier("wendland_c2", 3)
    >>> ft.negative, round(float(ft(0.0)), 12)
    (False, 1.0)
    >>> ft3 = kernel_fourier("cubic_spline", 3)
    >>> ft3.negative, round(ft3.first_zero, 3)          # where the 1D sinc⁴ touches zero
    (True, 6.283)
    """

    kernel: str
    dim: int
    expr: object
    method: str
    negative: bool
    min_value: float
    kappa_min: float
    first_zero: float
    kappa_scan: float
    _fn: object = None

    def __call__(self, k, h=1.0):
        """W̃ at wavenumber k (1/length) for smoothing length h (vectorised)."""
        return self._fn(np.asarray(k, dtype=float) * float(h))


def _cos_sin_integral(n, a, b, trig):
    """∫_a^b q^n cos(κq) dq (trig="cos") or sin, closed form by parts."""
    out = 0
    for j in range(n + 1):
        u = sp.expand((-1) ** j * (-sp.I) ** (j + 1))
        re, im = sp.re(u), sp.im(u)
        coeff = sp.factorial(n) / sp.factorial(n - j) / kappa ** (j + 1)
        for x, sign in ((b, 1), (a, -1)):
            if trig == "cos":
                val = re * sp.cos(kappa * x) - im * sp.sin(kappa * x)
            else:
                val = im * sp.cos(kappa * x) + re * sp.sin(kappa * x)
            out += sign * coeff * x ** (n - j) * val
    return out


@functools.cache
def _bessel_moment(m):
    """∫₀^X t^m J₀(t) dt as a sympy expression in the symbol X (the recursion above)."""
    X = sp.Symbol("X", nonnegative=True)
    if m == 0:
        J0, J1 = sp.besselj(0, X), sp.besselj(1, X)
        return X, X * J0 + sp.pi * X / 2 * (J1 * StruveH(0, X) - J0 * StruveH(1, X))
    if m == 1:
        return X, X * sp.besselj(1, X)
    _, prev = _bessel_moment(m - 2)
    Xp, _ = _bessel_moment(0)
    prev = prev.subs(Xp, X)
    return X, (X ** m * sp.besselj(1, X) + (m - 1) * X ** (m - 1) * sp.besselj(0, X)
               - (m - 1) ** 2 * prev)


def _closed_form(pieces, dim, sigma):
    total = 0
    for a, b, poly in pieces:
        for (n,), c in poly.terms():
            if dim == 1:
                total += 2 * c * _cos_sin_integral(n, a, b, "cos")
            elif dim == 3:
                total += 4 * sp.pi * c / kappa * _cos_sin_integral(n + 1, a, b, "sin")
            else:
                X, M = _bessel_moment(n + 1)
                total += 2 * sp.pi * c * kappa ** (-(n + 2)) * (
                    M.subs(X, kappa * b) - (M.subs(X, kappa * a) if a != 0 else 0))
    return sigma * total


def _series_coefficients(pieces, dim, sigma):
    """Exact Taylor coefficients a_j of W̃ = Σ a_j κ^{2j} (from the moments m_{2j})."""
    surface = {1: 2, 2: 2 * sp.pi, 3: 4 * sp.pi}[dim]
    out = []
    for j in range(SERIES_TERMS):
        p = 2 * j + dim - 1
        m2j = surface * sigma * sum(c * (b ** (n + p + 1) - a ** (n + p + 1)) / (n + p + 1)
                                    for a, b, poly in pieces for (n,), c in poly.terms())
        c = {1: 1 / sp.factorial(2 * j), 2: sp.Rational(1, 4 ** j) / sp.factorial(j) ** 2,
             3: 1 / sp.factorial(2 * j + 1)}[dim]
        out.append(float((-1) ** j * m2j * c))
    return np.array(out)


def _quadrature_fn(ker, dim):
    x, wts = np.polynomial.legendre.leggauss(_GL_NODES)
    R = ker.radius
    qq = 0.5 * R * (x + 1)
    wq = 0.5 * R * wts * ker.w(qq, dim=dim)

    def f(kk):
        kk = np.asarray(kk, dtype=float)
        arg = kk[..., None] * qq
        if dim == 1:
            kern = 2 * np.cos(arg)
        elif dim == 2:
            kern = 2 * np.pi * scipy.special.j0(arg) * qq
        else:
            kern = 4 * np.pi * np.sinc(arg / np.pi) * qq ** 2
        return kern @ wq

    return f


def _piecewise_fn(expr, coeffs, R):
    closed = sp.lambdify(kappa, expr, _MODULES, cse=True)   # each J, H, cos once per κ

    def f(kk):
        kk = np.asarray(kk, dtype=float)
        small = np.abs(kk) * R < SERIES_SWITCH
        out = np.empty(kk.shape)
        x2 = kk[small] ** 2
        out[small] = np.polynomial.polynomial.polyval(x2, coeffs)
        big = ~small
        if np.any(big):
            out[big] = closed(np.abs(kk[big]))
        return out

    return f


def _scan(fn, R):
    kk = np.linspace(0.0, SCAN_KR / R, SCAN_POINTS)
    F = fn(kk)
    i_min = int(np.argmin(F))
    negative = bool(F[i_min] < -NEGATIVE_TOL)
    first = np.nan
    sign = np.nonzero((F[:-1] > 0) & (F[1:] <= 0))[0]
    # a touching zero: a local minimum far below the transform's size around it (±π)
    width = max(int(np.pi / (kk[1] - kk[0])), 1)
    local = np.abs(F)
    near = _running_max(local, width)
    touch = np.nonzero((F[1:-1] <= F[:-2]) & (F[1:-1] <= F[2:])
                       & (np.abs(F[1:-1]) < TOUCH_REL * near[1:-1]))[0] + 1
    cands = []
    if sign.size:
        i = int(sign[0])
        cands.append(brentq(lambda x: float(fn(np.array([x]))[0]), kk[i], kk[i + 1],
                            xtol=1e-12) if F[i + 1] < 0 else kk[i + 1])
    if touch.size:
        i = int(touch[0])
        res = minimize_scalar(lambda x: float(fn(np.array([x]))[0]), bounds=(kk[i - 1], kk[i + 1]),
                              method="bounded", options={"xatol": 1e-12})
        cands.append(float(res.x))
    if cands:
        first = float(min(cands))
    return negative, float(F[i_min]), float(kk[i_min]), first, float(kk[-1])


def _running_max(a, width):
    """max(a[i − width : i + width + 1]) for every i (vectorised, sliding window)."""
    pad = np.pad(a, width, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(pad, 2 * width + 1).max(axis=1)


def kernel_fourier(kernel, dim: int) -> KernelFourier:
    """The d-dimensional Fourier transform of a kernel's radial profile, W̃(kh).

    Parameters
    ----------
    kernel : name or :class:`dispersion.Kernel`
    dim : 1, 2 or 3

    Returns
    -------
    KernelFourier
        Callable ``ft(k, h=1)`` (vectorised), with the closed form ``expr`` in κ = kh,
        ``negative`` (the sign test), ``first_zero``, ``min_value``, ``kappa_min``.

    Examples
    --------
    >>> ft = kernel_fourier("quartic", 1)          # the 1D M5 is sinc⁵(κ/2): negative
    >>> ft.negative, round(ft.first_zero, 2)       # 2π, a flat fifth-order zero
    (True, 6.28)
    """
    ker = get_kernel(kernel)
    if isinstance(dim, bool) or dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    ker._check_dim(dim)
    key = ("fourier", dim)
    if key in ker._cache:
        return ker._cache[key]
    pieces = ker.pieces(dim)
    R = ker.radius
    if pieces is None:
        expr, method, fn = None, "gauss-legendre", _quadrature_fn(ker, dim)
    else:
        sigma = ker.sigma(dim)
        expr = _closed_form(pieces, dim, sigma)
        fn = _piecewise_fn(expr, _series_coefficients(pieces, dim, sigma), R)
        method = "closed form"
    negative, fmin, kmin, first, kscan = _scan(fn, R)
    out = KernelFourier(ker.name, dim, expr, method, negative, fmin, kmin, first, kscan, fn)
    ker._cache[key] = out
    return out
