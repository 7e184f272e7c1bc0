"""The symbolic d-dimensional Fourier transform of every kernel (dispersion.fourier).

Asserted against independent computations: scipy quadrature of the Hankel transform of
the numeric kernel at several kh in every dimension (to 1e-9 of W̃(0) = 1); the exact
1D B-spline transforms sinc(κ/2)^n (the n-fold box convolution, to 1e-12); the small-k
expansion W̃ = 1 − κ² m₂/(2d) with the second moment m₂ = ∫ r² W dV by quadrature (finite
for every kernel); the sign results of Dehnen & Aly (2012) sec. 3.2 (Wendland transforms
positive, the 3D B-spline transforms negative somewhere).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import j0

import dispersion
from dispersion import get_kernel
from dispersion.fourier import kernel_fourier

NAMES = sorted(dispersion.KERNELS)
CASES = [(name, dim) for name in NAMES for dim in (1, 2, 3)]
JOINS = {"cubic_spline": [1.0], "quartic": [0.5, 1.5], "quintic": [1.0, 2.0]}
KAPPAS = [0.3, 1.1, 2.5, 4.7, 9.0, 17.0]
SURFACE = {1: 2.0, 2: 2 * math.pi, 3: 4 * math.pi}


def _quad_fourier(ker, dim, kap):
    """W̃(κ) by adaptive quadrature of the radial Hankel integrand, split at the joins."""
    def f(r):
        w = float(ker.w(r, dim=dim))
        if dim == 1:
            return 2 * w * math.cos(kap * r)
        if dim == 2:
            return 2 * math.pi * w * j0(kap * r) * r
        return 4 * math.pi * w * r * r * (math.sin(kap * r) / (kap * r) if r > 0 else 1.0)
    edges = [0.0] + JOINS.get(ker.name, []) + [ker.radius]
    return sum(quad(f, a, b, epsabs=1e-14, epsrel=1e-13, limit=400)[0]
               for a, b in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("name,dim", CASES)
def test_fourier_equals_quadrature(name, dim):
    ker = get_kernel(name)
    ft = kernel_fourier(name, dim)
    got = ft(np.array(KAPPAS))
    want = np.array([_quad_fourier(ker, dim, k) for k in KAPPAS])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert abs(float(ft(0.0)) - 1.0) < 1e-12          # ∫ W = 1
    # h scales k: W̃(k; h) = W̃(kh)
    np.testing.assert_allclose(ft(np.array(KAPPAS) / 1.7, h=1.7), got, rtol=0, atol=1e-13)


@pytest.mark.parametrize("name,order", [("cubic_spline", 4), ("quartic", 5), ("quintic", 6)])
def test_1d_bsplines_are_sinc_powers(name, order):
    """M_n with knots h apart is n boxes of width h convolved: W̃ = (sin(κ/2)/(κ/2))^n, so
    M4 and M6 are non-negative (touching zero at κ = 2π) and M5 is negative on (2π, 4π)."""
    kap = np.linspace(0.05, 60.0, 997)
    ft = kernel_fourier(name, 1)
    np.testing.assert_allclose(ft(kap), np.sinc(kap / (2 * np.pi)) ** order, rtol=0, atol=1e-12)
    assert ft.negative == (order % 2 == 1)
    # a zero of order n is flat: rounding (1e-16) places it to ~(1e-16)^(1/n) ≈ 1e-3 … 1e-2
    assert abs(ft.first_zero - 2 * np.pi) < 1e-2


@pytest.mark.parametrize("name,dim", CASES)
def test_small_k_is_the_second_moment(name, dim):
    """W̃(κ) = 1 − κ² m₂/(2d) + O(κ⁴), m₂ = ∫ r² W dV finite (by quadrature)."""
    ker = get_kernel(name)
    edges = [0.0] + JOINS.get(name, []) + [ker.radius]
    m2 = sum(quad(lambda r: float(ker.w(r, dim=dim)) * SURFACE[dim] * r ** (dim + 1), a, b,
                  epsabs=1e-14, epsrel=1e-13)[0] for a, b in zip(edges[:-1], edges[1:]))
    assert np.isfinite(m2) and 0 < m2 < ker.radius ** 2
    ft = kernel_fourier(name, dim)
    kap = np.array([1e-3, 2e-3])
    slope = (1 - ft(kap)) / kap**2
    np.testing.assert_allclose(slope, m2 / (2 * dim), rtol=1e-5)


@pytest.mark.parametrize("name", ["wendland_c2", "wendland_c4", "wendland_c6"])
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_wendland_transforms_are_positive(name, dim):
    """Wendland's functions are positive definite in the dimension they are built for
    (ψ_{3,k} in 2D and 3D, ψ_{1,k} in 1D): no zero on the scan."""
    ft = kernel_fourier(name, dim)
    assert not ft.negative and np.isnan(ft.first_zero) and ft.min_value > 0


@pytest.mark.parametrize("name", ["cubic_spline", "quartic", "quintic"])
@pytest.mark.parametrize("dim", [2, 3])
def test_bspline_transforms_are_negative_somewhere(name, dim):
    """The radial B-splines in 2D and 3D have negative transforms (Dehnen & Aly 2012
    fig. 1): the scan's minimum is below zero, and quadrature confirms it there."""
    ft = kernel_fourier(name, dim)
    assert ft.negative and ft.first_zero < ft.kappa_min
    assert _quad_fourier(get_kernel(name), dim, ft.kappa_min) < -1e-6


def test_bad_dimension():
    with pytest.raises(ValueError, match="dim must be 1, 2 or 3, got 4"):
        kernel_fourier("cubic_spline", 4)
