"""The symbolic d-dimensional Fourier transform of every kernel (dispersion.fourier).

Asserted against independent computations: scipy quadrature of the Hankel transform of
the numeric kernel at several kh in every dimension (to 1e-9 of W̃(0) = 1), for every
kernel and up to the end of the sign scan (kh·R up to 180, where the 1D and 3D integrals
use QUADPACK's oscillatory rule); the truncated Gaussian, which kernel_fourier integrates
by Gauss–Legendre in every dimension, also against its closed form in 1D and 3D (the
Faddeeva function w(z), to 1e-13); the exact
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
from scipy.special import j0, wofz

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


def _quad_fourier_oscillatory(ker, dim, kap):
    """W̃(κ) at large κ: 1D and 3D with QUADPACK's weighted cos/sin rule (QAWO, no
    subdivision limit from the oscillation), 2D split into pieces of one J₀ period."""
    edges = [0.0] + JOINS.get(ker.name, []) + [ker.radius]
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if dim == 1:
            total += 2 * quad(lambda r: float(ker.w(r, dim=1)), a, b, weight="cos",
                              wvar=kap, epsabs=1e-14, limit=400)[0]
        elif dim == 3:
            total += 4 * math.pi / kap * quad(lambda r: float(ker.w(r, dim=3)) * r, a, b,
                                              weight="sin", wvar=kap, epsabs=1e-14,
                                              limit=400)[0]
        else:
            cuts = np.linspace(a, b, int(np.ceil((b - a) * kap / math.pi)) + 1)
            total += sum(quad(lambda r: 2 * math.pi * float(ker.w(r, dim=2)) * j0(kap * r)
                              * r, c, d, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
                         for c, d in zip(cuts[:-1], cuts[1:]))
    return total


@pytest.mark.parametrize("name,dim", CASES)
def test_fourier_equals_quadrature_up_to_the_scan_end(name, dim):
    """Where the sign scan decides (large kh, the tail lobes of ~1e-5): the same
    agreement with quadrature, at kh·R = 60, 120, 180 (the scan ends at 200)."""
    ker = get_kernel(name)
    ft = kernel_fourier(name, dim)
    kaps = np.array([60.0, 120.0, 180.0]) / ker.radius
    want = np.array([_quad_fourier_oscillatory(ker, dim, k) for k in kaps])
    np.testing.assert_allclose(ft(kaps), want, rtol=0, atol=1e-9)


def _gaussian_closed(dim, kap, a=3.0):
    """∫₀^a e^{−q²} cos(κq) dq = (√π/2)[e^{−κ²/4} − e^{−a²} Re(e^{iaκ} w(κ/2 + ia))] (1D;
    from erf(z) = 1 − e^{−z²} w(iz)) and, by parts, ∫₀^a q e^{−q²} sin(κq) dq =
    −e^{−a²} sin(κa)/2 + (κ/2) ∫₀^a e^{−q²} cos(κq) dq (3D: W̃ ∝ that / κ); normalised
    by the κ → 0 limits (√π/2) erf(a) and (√π/4) erf(a) − (a/2) e^{−a²}."""
    kap = np.asarray(kap, float)
    c = 0.5 * math.sqrt(math.pi) * (np.exp(-kap**2 / 4) - math.exp(-a * a) * np.real(
        np.exp(1j * a * kap) * wofz(kap / 2 + 1j * a)))
    if dim == 1:
        return c / (0.5 * math.sqrt(math.pi) * math.erf(a))
    s = -0.5 * math.exp(-a * a) * np.sin(kap * a) + 0.5 * kap * c
    return s / kap / (0.25 * math.sqrt(math.pi) * math.erf(a) - 0.5 * a * math.exp(-a * a))


@pytest.mark.parametrize("dim", [1, 3])
def test_truncated_gaussian_equals_its_closed_form(dim):
    """kernel_fourier has no closed form for the (non-polynomial) Gaussian and uses
    600-node Gauss–Legendre in every dimension; in 1D and 3D the truncated transform has
    one (Faddeeva function), which it must equal on the whole scan, sign and minimum
    included (the negative tail lobes of the truncation)."""
    ft = kernel_fourier("gaussian", dim)
    assert ft.method == "gauss-legendre" and ft.expr is None
    kap = np.linspace(0.01, ft.kappa_scan, 4001)
    want = _gaussian_closed(dim, kap)
    np.testing.assert_allclose(ft(kap), want, rtol=0, atol=1e-13)
    assert ft.negative == bool(want.min() < -1e-12)
    np.testing.assert_allclose(ft.min_value, want.min(), rtol=1e-3)
    first = kap[np.argmax(want < 0)]
    assert abs(ft.first_zero - first) <= kap[1] - kap[0]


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
