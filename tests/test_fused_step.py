"""The compiled per-particle work of a step equals its numpy definitions.

Asserted: P and c of every equation of state, compiled from the sympy expression of
:mod:`dispersion.eos` into one loop, equal the dispersion engine's vectorised P and
√(dP/dρ) to round-off (4 ulp of the largest term); the momentum term's per-particle data
(P/ρ², R_a of (2.8), sign) equal the numpy formulas and ``dispersion.particle_R``; the
integrators' compiled updates equal the numpy expressions they replace bit for bit, on
contiguous arrays, strided views and tensors.  (The pair pass with the geometry loop
fused in is checked against the numpy oracle by tests/test_simulate_compiled.py.)
"""
import numpy as np
import pytest

from dispersion import get_eos, particle_R
from dispersion.eos import EOSES
from simulate.integrators import axpy
from simulate.terms.fluid import _compiled_eos, _pressure_data


@pytest.mark.parametrize("name", sorted(EOSES))
@pytest.mark.parametrize("rho0,c0,gamma", [(1.0, 1.0, 7.0), (1.3, 0.7, 5 / 3),
                                            (10.0, 2.5, 1.0)])
def test_compiled_eos_equals_the_engines_eos(name, rho0, c0, gamma):
    rho = rho0 * (0.5 + np.random.default_rng(0).random(5000))
    P, c = np.empty_like(rho), np.empty_like(rho)
    _compiled_eos(name)(rho, rho0, c0, gamma, P, c)
    e = get_eos(name)
    P_ref = e.pressure(rho, rho0=rho0, c0=c0, gamma=gamma)
    c2_ref = e.sound_speed2(rho, rho0=rho0, c0=c0, gamma=gamma)
    eps = np.finfo(float).eps
    scale = c0**2 * rho0 * np.max((rho / rho0) ** max(gamma, 1.0))   # largest term of P
    np.testing.assert_allclose(P, P_ref, rtol=0, atol=4 * eps * scale)
    np.testing.assert_allclose(c, np.sqrt(np.maximum(c2_ref, 0.0)), rtol=8 * eps, atol=0)


def test_pressure_data_equals_the_numpy_formulas():
    rng = np.random.default_rng(1)
    P, rho = rng.normal(size=3000), 0.9 + 0.2 * rng.random(3000)
    PR, rR = rng.normal(size=3000), 0.9 + 0.2 * rng.random(3000)
    P[:10] = 0.0                                       # the sign test at P = 0
    out = _pressure_data(P, rho, PR, rR, 0.2, False, np.empty((3000, 4)))
    local = _pressure_data(P, rho, P, rho, 0.2, True, np.empty((3000, 4)))
    np.testing.assert_array_equal(local[:, 2], P / rho**2)
    np.testing.assert_array_equal(local[:, 1], particle_R(P, rho, 0.2))
    np.testing.assert_array_equal(out[:, 0], P / rho**2)
    np.testing.assert_array_equal(out[:, 1], particle_R(PR, rR, 0.2))
    np.testing.assert_array_equal(out[:, 1], np.where(PR < 0, 0.2 * np.abs(PR) / rR**2, 0.0))
    np.testing.assert_array_equal(out[:, 2], PR / rR**2)
    np.testing.assert_array_equal(out[:, 3], PR > 0)


@pytest.mark.parametrize("shape", [(20000,), (20000, 2), (4000, 3, 3)])
def test_integrator_updates_equal_numpy_bit_for_bit(shape):
    rng = np.random.default_rng(2)
    y, x, z = (rng.normal(size=shape) for _ in range(3))
    a, b = 0.0137, 0.5 * 0.0137 * 0.0137
    np.testing.assert_array_equal(axpy(y, a, x), y + a * x)
    np.testing.assert_array_equal(axpy(y, a, x, b, z), y + a * x + b * z)
    np.testing.assert_array_equal(axpy(y, a, x, z=z, diff=True), y + a * (x - z))
    if len(shape) == 2:                                # a strided view (a column slice)
        wide = rng.normal(size=(shape[0], shape[1] + 1))
        xs = wide[:, :shape[1]]
        np.testing.assert_array_equal(axpy(y, a, xs), y + a * xs)
        np.testing.assert_array_equal(axpy(y, a, x, b, xs), y + a * x + b * xs)
