"""Kernel tests: normalisation, first moments, derivatives, support and literature constants.

Every check is against an independent computation: numerical quadrature of the
numeric (lambdified) kernel, sympy differentiation of the source expression,
central finite differences, or normalisation constants from the literature.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad
from scipy.special import erf

import dispersion
from dispersion import get_kernel, make_kernel, q

NAMES = sorted(dispersion.KERNELS)
CASES = [(name, dim) for name in NAMES for dim in get_kernel(name).dims]
SURFACE = {1: 2.0, 2: 2 * math.pi, 3: 4 * math.pi}   # S_d, area of the unit sphere


def _joins(kernel):
    """Breakpoints of the piecewise kernels (where quad should split the interval)."""
    return {"cubic_spline": [1.0], "quartic": [0.5, 1.5],
            "quintic": [1.0, 2.0]}.get(kernel.name, [])


def _radial_integral(f, kernel, h):
    """∫_0^{R h} f(r) dr, split at the piece joins, to ~1e-13 absolute."""
    edges = [0.0] + [j * h for j in _joins(kernel)] + [kernel.radius * h]
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        val, err = quad(f, a, b, epsabs=1e-13, epsrel=1e-12, limit=200)
        assert err < 1e-12
        total += val
    return total


def test_every_registered_kernel_has_every_dimension():
    # Every kernel has its 1D/2D/3D forms.
    assert CASES == [(n, d) for n in NAMES for d in (1, 2, 3)]


@pytest.mark.parametrize("h", [1.0, 1.7])
@pytest.mark.parametrize("name,dim", CASES)
def test_normalisation_by_quadrature(name, dim, h):
    """∫ W dV = S_d ∫ W(r) r^{d-1} dr = 1 to 1e-10, for the numeric W at two h."""
    ker = get_kernel(name)
    val = _radial_integral(lambda r: float(ker.W(r, h, dim=dim)) * SURFACE[dim] * r ** (dim - 1),
                           ker, h)
    assert abs(val - 1.0) < 1e-10


@pytest.mark.parametrize("name,dim", CASES)
def test_first_moment(name, dim):
    """∫ x_i ∂_j W dV = −δ_ij, i.e. (S_d/d) ∫ W'(r) r^d dr = −1.

    Integration by parts gives −1 plus the boundary term (S_d/d) R^d W(R−), which
    vanishes for kernels continuous at the support edge.  The truncated Gaussian
    jumps by W(R−) there, so its first moment is −1 + (S_d/d) R^d W(R−) (≈ 1e-3):
    that is asserted too — it is the lattice-independent floor of its sound-speed
    error.
    """
    ker = get_kernel(name)
    h = 1.2
    val = _radial_integral(lambda r: float(ker.dW(r, h, dim=dim)) * SURFACE[dim] * r**dim / dim,
                           ker, h)
    R = ker.radius * h
    edge = SURFACE[dim] / dim * R**dim * float(ker.W(R * (1 - 1e-15), h, dim=dim))
    assert abs(val - (-1.0 + edge)) < 1e-10
    if name != "gaussian":
        assert abs(edge) < 1e-12
    else:
        assert 1e-4 < edge < 1e-2        # stated: the truncated Gaussian misses −1 by this


def _sympy_derivative(ker, dim, order):
    return sp.diff(ker.sigma(dim) * ker.shapes[dim], q, order)


@pytest.mark.parametrize("name,dim", CASES)
def test_derivatives_equal_sympy(name, dim):
    """Vectorised dW, d2W equal sympy.diff of the source expression (evalf, 30 digits)."""
    ker = get_kernel(name)
    rng = np.random.default_rng(1234)
    qs = rng.uniform(0.0, ker.radius, 12)
    h = 1.3
    for order, fn in ((0, ker.W), (1, ker.dW), (2, ker.d2W)):
        ref_expr = _sympy_derivative(ker, dim, order)
        num = fn(qs * h, h, dim=dim)
        ref = np.array([float(ref_expr.subs(q, sp.Float(x, 30)).evalf(30)) for x in qs])
        ref = ref / h ** (dim + order)
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(num, ref, rtol=1e-12, atol=1e-13 * scale)


@pytest.mark.parametrize("name,dim", CASES)
def test_derivatives_equal_finite_differences(name, dim):
    """dW ≈ (W(r+δ) − W(r−δ)) / 2δ and d2W ≈ the same of dW, away from the piece joins."""
    ker = get_kernel(name)
    h = 0.9
    rng = np.random.default_rng(99)
    qs = rng.uniform(0.02, ker.radius - 0.02, 40)
    qs = np.array([x for x in qs if all(abs(x - j) > 0.02 for j in _joins(ker))])
    r = qs * h
    delta = 1e-5
    for f, df in ((ker.W, ker.dW), (ker.dW, ker.d2W)):
        fd = (f(r + delta, h, dim=dim) - f(r - delta, h, dim=dim)) / (2 * delta)
        exact = df(r, h, dim=dim)
        scale = np.max(np.abs(exact))
        np.testing.assert_allclose(fd, exact, rtol=0, atol=1e-7 * scale)


# Literature normalisations, for W = sigma_d / h^d * w(q) with the shapes of kernels.py.
# cubic spline M4: Monaghan & Lattanzio (1985); Monaghan (2000) eq. after (2.2), 10/(7π) in 2D.
# quintic M6: Morris, Fox & Zhu (1997); 1/120, 7/(478π), 1/(120π) (the 3D value 3/(359π)
#   found in some codes is a known misprint; (S_3 ∫ w q² dq)^{-1} = 1/(120π)).
# Wendland: Dehnen & Aly (2012) Table 1 for support H = 2h: C2 5/4, 7/π, 21/(2π);
#   C4 3/2, 9/π, 495/(32π); C6 55/32, 78/(7π), 1365/(64π), divided by 2^d.
PI = sp.pi
LITERATURE = {
    ("cubic_spline", 1): sp.Rational(2, 3),
    ("cubic_spline", 2): 10 / (7 * PI),
    ("cubic_spline", 3): 1 / PI,
    ("quartic", 1): sp.Rational(1, 24),          # Price 2012 (8), support 2.5h
    ("quartic", 2): 96 / (1199 * PI),
    ("quartic", 3): 1 / (20 * PI),
    ("quintic", 1): sp.Rational(1, 120),
    ("quintic", 2): 7 / (478 * PI),
    ("quintic", 3): 1 / (120 * PI),
    ("wendland_c2", 1): sp.Rational(5, 4) / 2,
    ("wendland_c2", 2): 7 / (4 * PI),
    ("wendland_c2", 3): 21 / (16 * PI),
    ("wendland_c4", 1): sp.Rational(3, 2) / 2,
    ("wendland_c4", 2): 9 / (4 * PI),
    ("wendland_c4", 3): 495 / (32 * PI) / 8,
    ("wendland_c6", 1): sp.Rational(55, 32) / 2,
    ("wendland_c6", 2): 78 / (7 * PI) / 4,
    ("wendland_c6", 3): 1365 / (64 * PI) / 8,
}


@pytest.mark.parametrize("key", sorted(LITERATURE))
def test_literature_normalisation(key):
    name, dim = key
    sigma = get_kernel(name).sigma(dim)
    assert sp.simplify(sigma - LITERATURE[key]) == 0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_gaussian_truncated_normalisation(dim):
    """sigma_d of exp(−q²) on q < 3 equals the closed form over the truncated ball
    (1D √π erf 3; 2D π(1 − e^{−9}); 3D π^{3/2} erf 3 − 6π e^{−9}), close to π^{−d/2}."""
    closed = {1: math.sqrt(math.pi) * erf(3.0),
              2: math.pi * (1 - math.exp(-9.0)),
              3: math.pi**1.5 * erf(3.0) - 6 * math.pi * math.exp(-9.0)}[dim]
    sigma = float(get_kernel("gaussian").sigma(dim))
    assert abs(sigma * closed - 1.0) < 1e-13
    assert abs(sigma * math.pi ** (dim / 2) - 1.0) < 1e-3


@pytest.mark.parametrize("name,dim", CASES)
def test_compact_support(name, dim):
    """W, W', W'' vanish at and beyond the support radius (for several h)."""
    ker = get_kernel(name)
    for h in (0.7, 1.0, 1.3):
        r = ker.radius * h * np.array([1.0 + 1e-12, 1.0 + 1e-9, 1.5, 10.0])
        for fn in (ker.W, ker.dW, ker.d2W):
            assert np.all(fn(r, h, dim=dim) == 0.0)
        for order in (0, 1, 2):                  # exactly on the support edge, q = R
            assert ker.w(ker.radius, dim=dim, derivative=order) == 0.0
        inside = ker.radius * h * 0.99
        assert ker.W(inside, h, dim=dim) > 0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cubic_spline_continuity_at_joins(dim):
    """M4 is C²: W, W', W'' are continuous at q = 1 and vanish continuously at q = 2;
    w''' jumps at q = 1 (from 9/2 to −3/2), so the spline is not C³ there."""
    ker = get_kernel("cubic_spline")
    sig = float(ker.sigma(dim))
    d = 1e-9
    for j in (1.0, 2.0):
        for order in (0, 1, 2):
            lo = ker.w(j - d, dim=dim, derivative=order)
            hi = ker.w(j + d, dim=dim, derivative=order) if j < 2 else 0.0
            assert abs(lo - hi) < 1e-7 * sig
    lo3 = float(sp.diff(ker.shapes[dim], q, 3).subs(q, sp.Rational(1, 2)))
    hi3 = float(sp.diff(ker.shapes[dim], q, 3).subs(q, sp.Rational(3, 2)))
    assert lo3 == 4.5 and hi3 == -1.5


@pytest.mark.parametrize("name", ["quartic", "quintic", "wendland_c2", "wendland_c4",
                                  "wendland_c6"])
def test_smooth_kernels_continuity(name):
    """Quartic (C³), quintic (C⁴) and Wendland kernels are at least C²: W, W', W'' continuous at the joins
    and at the support edge."""
    ker = get_kernel(name)
    d = 1e-9
    for dim in ker.dims:
        for j in _joins(ker) + [ker.radius]:
            for order in (0, 1, 2):
                lo = ker.w(j - d, dim=dim, derivative=order)
                hi = ker.w(j + d, dim=dim, derivative=order)
                assert abs(lo - hi) < 1e-6 * float(ker.sigma(dim))


def test_user_kernel_end_to_end():
    """A user's sympy expression (Lucy 1977, written in its own symbol x, support found as the
    first positive root) runs through omega2, and its long-wavelength sound speed is the
    continuum one to the lattice-sum error at h = 3Δp."""
    x = sp.Symbol("x")
    u = x / 2
    lucy = (1 + 3 * u) * (1 - u) ** 3
    ker = get_kernel(lucy)
    assert ker.radius == 2.0
    assert sp.simplify(ker.sigma(2) - 5 / (4 * sp.pi)) == 0          # Lucy 2D: 5/(πH²), H = 2h
    k = 1e-3
    w2 = dispersion.omega2(k, kernel=lucy, h_over_dp=3.0, eps=0.0, rho_ratio=1.05,
                           model="full", local_R=False, positive_term=False)
    assert w2.dims == ("branch",)
    omega_over_k = float(np.sqrt(w2.isel(branch=1))) / k
    assert abs(omega_over_k / float(w2.c_s) - 1) < 1e-3
    # the same expression through make_kernel in q gives the same numbers
    ker2 = make_kernel(lucy.subs(x, q), 2, name="lucy")
    w2b = dispersion.omega2(k, kernel=ker2, h_over_dp=3.0, eps=0.0, rho_ratio=1.05,
                            model="full", local_R=False, positive_term=False)
    np.testing.assert_allclose(w2b.values, w2.values, rtol=1e-13)


def test_user_kernel_equals_builtin_wendland():
    """Wendland C2 typed in by a user reproduces the built-in one in omega2 (1e-13)."""
    expr = (1 - q / 2) ** 4 * (2 * q + 1)
    ker = make_kernel(expr, 2, dims=(2, 3))
    k = np.linspace(0.1, np.pi, 7)
    a = dispersion.omega2(k, kernel=ker, direction=0.4)
    b = dispersion.omega2(k, kernel="wendland_c2", direction=0.4)
    np.testing.assert_allclose(a.values, b.values, rtol=1e-12, atol=1e-14)
