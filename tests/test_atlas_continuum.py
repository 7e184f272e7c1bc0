"""The continuum limit of the lattice ω²: at large h/Δp the longitudinal branch of the
engine approaches the Fourier-transform prediction.

Linearising (2.1) with summation or continuity density about a uniform state and
replacing the lattice sums by integrals (Σ_b → n∫dV) gives, with W̃ the kernel's
Fourier transform (:func:`dispersion.kernel_fourier`, W̃(0) = 1),

    ω² = k² [c_s² W̃(kh)² + (2P̄/ρ̄) W̃(kh) (1 − W̃(kh))]

(Σ(1 − cos k·r)∇∇W → n k kᵀ W̃ and Σ sin(k·r)∇W → −n k W̃).  Under positive pressure it is
negative exactly where W̃ < 0: the continuum pairing criterion of Dehnen & Aly (2012).
The lattice differs by the aliased terms W̃(|G ± k| h), G the reciprocal vectors, which
fall with h.  Asserted (ideal gas γ = 5/3 at ρ₀, no artificial pressure, k along x):
the error max|ω²_lattice − ω²_continuum| / max|ω²_continuum| over 0.1 ≤ k ≤ k_max falls
with h by the stated factor and is below the stated tolerance at the largest h; for the
1D M5, whose W̃ = sinc⁵(kh/2) is negative for 2π < kh < 4π, the lattice ω² is negative
there as predicted.
"""
import numpy as np
import pytest

import dispersion
from dispersion.fourier import kernel_fourier

GAMMA = 5.0 / 3.0


def _continuum(kernel, dim, k, h):
    eos = dispersion.get_eos("polytropic")
    P, cs2 = float(eos.pressure(1.0, gamma=GAMMA)), float(eos.sound_speed2(1.0, gamma=GAMMA))
    Wt = kernel_fourier(kernel, dim)(k, h)
    return k**2 * (cs2 * Wt**2 + 2 * P * Wt * (1 - Wt))


def _lattice(kernel, lattice, k, h):
    d = [1.0, 0.0, 0.0] if dispersion.get_lattice(lattice).dim == 3 else 0.0
    w = dispersion.omega2(k, kernel=kernel, lattice=lattice, h_over_dp=h, eps=0.0,
                          rho_ratio=1.0, eos="polytropic", gamma=GAMMA, positive_term=False,
                          direction=d).values.real
    return w.max(axis=-1) if w.ndim > 1 else w          # the longitudinal branch


def _error(kernel, lattice, k, h):
    c = _continuum(kernel, dispersion.get_lattice(lattice).dim, k, h)
    return float(np.max(np.abs(_lattice(kernel, lattice, k, h) - c)) / np.max(np.abs(c)))


# kernel, lattice, h values, k_max, tolerance at the largest h, required drop over the hs
CASES = [("quartic", "chain", (3.0, 8.0), 1.6, 1e-3, 0.2),
         ("cubic_spline", "chain", (3.0, 8.0), 1.6, 2e-2, 0.3),
         ("cubic_spline", "cubic", (2.0, 3.5), 1.4, 5e-3, 0.3),
         ("wendland_c2", "cubic", (2.0, 3.5), 1.4, 3e-3, 0.3)]


@pytest.mark.parametrize("kernel,lattice,hs,kmax,tol,drop", CASES)
def test_lattice_omega2_approaches_the_fourier_prediction(kernel, lattice, hs, kmax, tol,
                                                          drop):
    k = np.linspace(0.1, kmax, 12)
    e_small, e_large = (_error(kernel, lattice, k, h) for h in hs)
    assert e_large < tol, e_large
    assert e_large < drop * e_small, (e_small, e_large)


@pytest.mark.parametrize("h", [6.0, 8.0])
def test_negative_transform_pairs_the_chain_where_predicted(h):
    """M5 chain: ω² < 0 exactly on the k where kh lies in the negative lobe (2π, 4π)."""
    k = np.linspace(0.1, 1.6, 31)
    kh = k * h
    w = _lattice("quartic", "chain", k, h)
    inside = (kh > 2 * np.pi + 0.3) & (kh < 4 * np.pi - 0.3)
    outside = (kh < 2 * np.pi - 0.3)
    assert np.all(w[inside] < 0) and np.all(w[outside] > 0)
