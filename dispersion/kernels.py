"""SPH smoothing kernels, each defined once as a sympy expression in q = r/h.

A :class:`Kernel` holds the dimensionless shape ``w(q)`` for each spatial
dimension it supports and its support radius in units of h.  The
normalisation ``sigma_d`` (so that ``W(r, h) = sigma_d / h**d * w(r/h)``
integrates to one) is computed exactly by sympy, and ``W``, ``dW/dr`` and
``d2W/dr2`` are derived symbolically and vectorised once with
:func:`sympy.lambdify`.  The dispersion engine and the time-domain solver both
take their kernels from here.

References
----------
* cubic spline M4: Monaghan & Lattanzio (1985), A&A 149, 135; the form of
  Monaghan (2000) section 2 (support 2h).
* quartic M5: Monaghan & Lattanzio (1985); Price (2012), J. Comput. Phys. 231, 759,
  eq. (8) (support 2.5h).
* quintic M6: Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214 (support 3h).
* Wendland C2, C4, C6: Wendland (1995), Adv. Comput. Math. 4, 389; the
  q = r/h, support-2h forms of Dehnen & Aly (2012), MNRAS 425, 1068
  (psi_{3,k} for 2D/3D, psi_{1,k} for 1D).
* Gaussian: Monaghan (2000) (3.23), truncated at ``q = truncate`` and
  renormalised exactly over the truncated support.

:func:`kernel_fourier` gives each kernel's d-dimensional Fourier transform
(:mod:`dispersion.fourier`), whose sign decides the pairing instability in the
continuum limit (Dehnen & Aly 2012, sec. 3.2).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

__all__ = ["q", "Kernel", "get_kernel", "make_kernel", "gaussian", "KERNELS"]

#: The dimensionless radius r/h in every kernel expression.
q = sp.Symbol("q", nonnegative=True)

_SURFACE = {1: sp.Integer(2), 2: 2 * sp.pi, 3: 4 * sp.pi}


@dataclass(frozen=True, eq=False)
class Kernel:
    """A radial SPH kernel ``W(r, h) = sigma_d / h**d * w(r / h)``.

    Parameters
    ----------
    name : str
        Registry name, e.g. ``"cubic_spline"``.
    support : sympy.Rational or int
        Support radius in units of h: ``w(q) = 0`` for ``q >= support``.
    shapes : dict
        ``{dim: w(q)}``, one sympy expression in :data:`q` per supported
        dimension, valid on ``0 <= q < support`` (outside it w is taken as 0).
    reference : str
        Where the formula comes from.

    Examples
    --------
    >>> k = get_kernel("cubic_spline")
    >>> float(k.sigma(2) * sp.pi * 7 / 10)      # 10 / (7 pi) in 2D
    1.0
    >>> round(float(k.W(1.0, 1.0, dim=2) / k.W(1.3, 1.3, dim=2)), 6)
    1.69
    """

    name: str
    support: sp.Expr
    shapes: dict
    reference: str = ""
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def dims(self) -> tuple:
        """Spatial dimensions this kernel is defined for."""
        return tuple(sorted(self.shapes))

    @property
    def radius(self) -> float:
        """Support radius in units of h, as a float."""
        return float(self.support)

    def _check_dim(self, dim):
        if dim not in self.shapes:
            raise ValueError(
                f"kernel {self.name!r} has no {dim}D form; it is defined for dims {self.dims}")

    def shape(self, dim: int) -> sp.Expr:
        """The dimensionless shape w(q) as a Piecewise expression (0 outside the support)."""
        self._check_dim(dim)
        return sp.Piecewise((self.shapes[dim], q < self.support), (0, True))

    def sigma(self, dim: int) -> sp.Expr:
        """Exact normalisation constant sigma_d (so that the integral of W is 1)."""
        self._check_dim(dim)
        key = ("sigma", dim)
        if key not in self._cache:
            integral = sp.integrate(self.shapes[dim] * _SURFACE[dim] * q ** (dim - 1),
                                    (q, 0, self.support))
            self._cache[key] = sp.nsimplify(sp.simplify(1 / integral)) if integral.is_rational \
                else sp.simplify(1 / integral)
        return self._cache[key]

    def expr(self, dim: int, derivative: int = 0) -> sp.Expr:
        """sigma_d * d^j w / dq^j as a Piecewise sympy expression in q (h = 1)."""
        key = ("expr", dim, derivative)
        if key not in self._cache:
            self._check_dim(dim)
            inner = sp.diff(self.shapes[dim], q, derivative)
            self._cache[key] = self.sigma(dim) * sp.Piecewise((inner, q < self.support), (0, True))
        return self._cache[key]

    def _numeric(self, dim: int, derivative: int):
        key = ("num", dim, derivative)
        if key not in self._cache:
            self._check_dim(dim)
            inner = sp.lambdify(q, sp.diff(self.shapes[dim], q, derivative), "numpy")
            sig = float(self.sigma(dim))
            rad = self.radius

            def f(qq, inner=inner, sig=sig, rad=rad):
                qq = np.asarray(qq, dtype=float)
                inside = qq < rad
                val = inner(np.where(inside, qq, 0.0))
                return np.where(inside, sig * np.broadcast_to(val, qq.shape), 0.0)

            self._cache[key] = f
        return self._cache[key]

    def w(self, qq, *, dim: int, derivative: int = 0):
        """``sigma_d * w^(j)(q)`` evaluated on an array of q (vectorised)."""
        return self._numeric(dim, derivative)(qq)

    def W(self, r, h, *, dim: int):
        """Kernel value W(r, h); r and h broadcast."""
        h = np.asarray(h, dtype=float)
        return self.w(np.asarray(r) / h, dim=dim) / h ** dim

    def dW(self, r, h, *, dim: int):
        """Radial derivative dW/dr at (r, h)."""
        h = np.asarray(h, dtype=float)
        return self.w(np.asarray(r) / h, dim=dim, derivative=1) / h ** (dim + 1)

    def d2W(self, r, h, *, dim: int):
        """Second radial derivative d2W/dr2 at (r, h)."""
        h = np.asarray(h, dtype=float)
        return self.w(np.asarray(r) / h, dim=dim, derivative=2) / h ** (dim + 2)

    def all_derivatives(self, r, h, *, dim: int):
        """``(W, dW/dr, d2W/dr2)`` in one call (one q computation)."""
        h = np.asarray(h, dtype=float)
        qq = np.asarray(r) / h
        return (self.w(qq, dim=dim) / h ** dim,
                self.w(qq, dim=dim, derivative=1) / h ** (dim + 1),
                self.w(qq, dim=dim, derivative=2) / h ** (dim + 2))

    def pieces(self, dim: int):
        """The exact polynomial pieces ``[(a, b, sympy.Poly in q), ...]`` of w(q) on
        [0, support) (normalisation not included), or None when w is not a piecewise
        polynomial (the Gaussian)."""
        self._check_dim(dim)
        key = ("pieces", dim)
        if key not in self._cache:
            self._cache[key] = _exact_pieces(self.shapes[dim], 0, self.support)
        return self._cache[key]

    def __repr__(self):
        return f"Kernel({self.name!r}, support={self.support}h, dims={self.dims})"


def _exact_pieces(expr, lower, upper):
    """Polynomial pieces of a (nested) Piecewise in q on [lower, upper), or None."""
    args = expr.args if isinstance(expr, sp.Piecewise) else ((expr, sp.true),)
    out, lo = [], lower
    for e, cond in args:
        if lo >= upper:
            break
        if cond == sp.true:
            up = upper
        elif isinstance(cond, (sp.StrictLessThan, sp.LessThan)) and cond.lhs == q:
            up = cond.rhs if cond.rhs < upper else upper
        else:
            return None
        if isinstance(e, sp.Piecewise):
            inner = _exact_pieces(e, lo, up)
            if inner is None:
                return None
            out.extend(inner)
        else:
            try:
                poly = sp.Poly(sp.expand(e), q)
            except sp.PolynomialError:
                return None
            if not all(c.is_number for c in poly.all_coeffs()):
                return None
            out.append((sp.nsimplify(lo), sp.nsimplify(up), poly))
        lo = up
    return out


def make_kernel(expr, support, *, name: str = "custom", dims=(1, 2, 3), reference: str = ""):
    """Build a :class:`Kernel` from a user's sympy expression.

    Parameters
    ----------
    expr : sympy.Expr or dict
        w(q) in the symbol :data:`q` (any single free symbol is renamed to q),
        or ``{dim: expr}`` for dimension-specific forms.
    support : number
        Support radius in units of h (w is taken as zero beyond it).
    name : str, optional
        Name recorded in results.
    dims : tuple of int, optional
        Dimensions the expression is valid for (ignored when expr is a dict).

    Examples
    --------
    >>> k = make_kernel((1 - q / 2) ** 4 * (2 * q + 1), 2, dims=(2, 3))
    >>> k.sigma(2) == 7 / (4 * sp.pi)
    True
    """
    shapes = dict(expr) if isinstance(expr, dict) else {int(d): expr for d in dims}
    if isinstance(support, (bool, np.bool_, str, bytes)) or not isinstance(
            support, (int, float, np.integer, np.floating, sp.Expr)):
        raise ValueError(f"kernel support must be a positive finite number, got {support!r}")
    support = sp.nsimplify(support)
    if not (support.is_positive and support.is_finite):
        raise ValueError(f"kernel support must be a positive finite number, got {support!r}")
    clean = {}
    for d, e in shapes.items():
        if isinstance(d, bool) or int(d) not in _SURFACE:
            raise ValueError(f"kernel dimension must be 1, 2 or 3, got {d!r}")
        clean[int(d)] = _check_shape(e, support, int(d))
    return Kernel(name=name, support=support, shapes=clean, reference=reference)


def _check_shape(e, support, dim):
    """w(q) as a sympy expression in :data:`q`, checked: a sympy expression (not a string or
    an array), in one symbol, finite and positive at q = 0, finite on the support, with
    W' not identically zero (a top-hat exerts no pressure force and has ω² ≡ 0)."""
    if not isinstance(e, sp.Expr) or isinstance(e, sp.MatrixBase):
        raise ValueError(f"kernel expression ({dim}D) must be a sympy expression in "
                         f"dispersion.q, got {e!r} ({type(e).__name__})")
    free = e.free_symbols
    if len(free) > 1:
        raise ValueError(f"kernel expression must depend on q alone, got symbols {free}")
    if free and free != {q}:
        e = e.subs(free.pop(), q)
    if not e.free_symbols:
        what = "zero" if e == 0 else f"the constant {e}"
        raise ValueError(f"kernel expression ({dim}D) is {what}: a top-hat has W' = 0, so "
                         "no pressure force and omega2 = 0 at every k"
                         + (", and w = 0 cannot be normalised" if e == 0 else ""))
    f = sp.lambdify(q, e, "numpy")
    qs = np.linspace(0.0, float(support), 65)[:-1]
    with np.errstate(all="ignore"):
        vals = np.broadcast_to(np.asarray(f(qs), dtype=complex), qs.shape)
    bad = ~np.isfinite(vals) | (np.abs(vals.imag) > 0)
    if np.any(bad):
        raise ValueError(f"kernel expression {e} ({dim}D) is not real and finite on "
                         f"0 <= q < {support}: {vals[bad][0]} at q = {qs[bad][0]:.4g}")
    if not vals[0].real > 0:
        raise ValueError(f"kernel expression {e} ({dim}D) must be positive at q = 0, got "
                         f"{vals[0].real:.6g}")
    # a nonzero W' at a sample proves it is not identically zero (cheap); only a kernel
    # whose samples all vanish is simplified (0.16 s a dimension for a Piecewise)
    dw = sp.diff(e, q)
    with np.errstate(all="ignore"):
        dvals = np.broadcast_to(np.asarray(sp.lambdify(q, dw, "numpy")(qs), dtype=complex),
                                qs.shape)
    if not np.any(np.abs(dvals) > 0) and sp.simplify(dw) == 0:
        raise ValueError(f"kernel expression {e} ({dim}D) has W' = 0 (a top-hat): no "
                         "pressure force, omega2 = 0 at every k")
    return e


def _cubic():
    w = sp.Piecewise((1 - sp.Rational(3, 2) * q**2 + sp.Rational(3, 4) * q**3, q < 1),
                     ((2 - q) ** 3 / 4, True))
    return make_kernel(w, 2, name="cubic_spline",
                       reference="Monaghan & Lattanzio 1985; Monaghan 2000 sec. 2")


def _quartic():
    h = sp.Rational(1, 2)
    w = sp.Piecewise(((5 * h - q) ** 4 - 5 * (3 * h - q) ** 4 + 10 * (h - q) ** 4, q < h),
                     ((5 * h - q) ** 4 - 5 * (3 * h - q) ** 4, q < 3 * h),
                     ((5 * h - q) ** 4, True))
    return make_kernel(w, sp.Rational(5, 2), name="quartic",
                       reference="Monaghan & Lattanzio 1985; Price 2012 (8) (M5)")


def _quintic():
    w = sp.Piecewise(((3 - q) ** 5 - 6 * (2 - q) ** 5 + 15 * (1 - q) ** 5, q < 1),
                     ((3 - q) ** 5 - 6 * (2 - q) ** 5, q < 2),
                     ((3 - q) ** 5, True))
    return make_kernel(w, 3, name="quintic", reference="Morris, Fox & Zhu 1997 (M6)")


def _wendland(order):
    s = 1 - q / 2
    forms = {
        2: ({1: s**3 * (sp.Rational(3, 2) * q + 1)},
            s**4 * (2 * q + 1)),
        4: ({1: s**5 * (2 * q**2 + sp.Rational(5, 2) * q + 1)},
            s**6 * (sp.Rational(35, 12) * q**2 + 3 * q + 1)),
        6: ({1: s**7 * (sp.Rational(21, 8) * q**3 + sp.Rational(19, 4) * q**2
                        + sp.Rational(7, 2) * q + 1)},
            s**8 * (4 * q**3 + sp.Rational(25, 4) * q**2 + 4 * q + 1)),
    }[order]
    shapes = {1: forms[0][1], 2: forms[1], 3: forms[1]}
    return make_kernel(shapes, 2, name=f"wendland_c{order}",
                       reference="Wendland 1995; Dehnen & Aly 2012 (psi_{1,k} in 1D, psi_{3,k} in 2D/3D)")


def gaussian(truncate=3):
    """The Gaussian kernel of Monaghan (2000) (3.23), ``w = exp(-q**2)``, truncated at
    ``q = truncate`` and renormalised exactly over the truncated support.

    Examples
    --------
    >>> g = gaussian(3)
    >>> abs(float(g.sigma(2) * sp.pi) - 1) < 2e-4    # close to the untruncated 1/pi
    True
    """
    return make_kernel(sp.exp(-q**2), truncate, name="gaussian" if truncate == 3 else
                       f"gaussian_{sp.nsimplify(truncate)}",
                       reference="Monaghan 2000 (3.23), truncated and renormalised")


#: Registry of named kernels (built lazily by :func:`get_kernel`).
KERNELS = {
    "cubic_spline": _cubic,
    "quartic": _quartic,
    "quintic": _quintic,
    "wendland_c2": functools.partial(_wendland, 2),
    "wendland_c4": functools.partial(_wendland, 4),
    "wendland_c6": functools.partial(_wendland, 6),
    "gaussian": gaussian,
}


@functools.cache
def _named(name):
    return KERNELS[name]()


def get_kernel(kernel) -> Kernel:
    """Return a :class:`Kernel` from a registry name, a Kernel, or a sympy expression.

    A bare sympy expression is taken as w(q) on a support found as its first
    positive root, which must exist; pass :func:`make_kernel` for anything else.

    Examples
    --------
    >>> get_kernel("wendland_c2").dims
    (1, 2, 3)
    """
    if isinstance(kernel, Kernel):
        return kernel
    if isinstance(kernel, str):
        if kernel not in KERNELS:
            raise ValueError(f"unknown kernel {kernel!r}; choose one of {sorted(KERNELS)}"
                             " or pass a sympy expression / dispersion.make_kernel(...)")
        return _named(kernel)
    if isinstance(kernel, sp.Expr):
        e = kernel
        free = e.free_symbols
        if len(free) != 1:
            raise ValueError(f"a kernel expression needs exactly one free symbol (q), got {free}")
        sym = free.pop()
        roots = sorted(r for r in sp.solve(sp.Eq(e, 0), sym) if r.is_real and r > 0)
        if not roots:
            raise ValueError(f"kernel expression {kernel} has no positive root to serve as "
                             "its support; use dispersion.make_kernel(expr, support)")
        return make_kernel(e, roots[0], name=f"custom:{kernel}")
    raise ValueError(f"kernel must be a name, a Kernel or a sympy expression, got {kernel!r}")
