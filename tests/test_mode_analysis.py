"""simulate.mode_analysis: the commensurate-k search against brute force, the leapfrog's
phase error against an integrated orbit, ε_c at one k against the sign of ω² around it."""
import itertools

import numpy as np
import pytest

from simulate import mode_analysis as ma
from simulate.scenes.lattice_mode import lattice_positions


@pytest.mark.parametrize("lattice, kvec", [("square", (2.747, 0.0)), ("square", (1.1, 0.7)),
                                           ("hexagonal", (2.2, 1.3)), ("chain", (2.0,))])
def test_nearest_commensurate_is_the_brute_force_minimum(lattice, kvec):
    """Every mode index in a window of ±cells of every even box: none is nearer."""
    kvec = np.asarray(kvec)
    cells, mode, k = ma.nearest_commensurate(kvec, lattice, cells_min=8, cells_max=16)
    best = np.inf
    for c in range(8, 17, 2):
        box = np.asarray(lattice_positions(lattice, c)[1])
        for m in itertools.product(range(-c, c + 1), repeat=kvec.size):
            if any(m):
                best = min(best, float(np.linalg.norm(2 * np.pi * np.asarray(m) / box - kvec)))
    assert np.linalg.norm(k - kvec) == pytest.approx(best, abs=1e-12)
    np.testing.assert_allclose(k, ma.mode_wavevector(lattice, cells, mode), rtol=1e-14)


@pytest.mark.parametrize("omega2", [0.7, -0.3])
def test_leapfrog_true_omega2_inverts_an_integrated_orbit(omega2):
    """Störmer–Verlet on a'' = −ω² a: fit the orbit's frequency by the exact recurrence
    a_{n+1} + a_{n-1} = 2 cos(ω_fit dt) a_n (cosh for growth) and map back: ω² to 1e-12."""
    dt, steps = 0.3, 40
    a, v = 1.0, 0.0
    xs = [a]
    for _ in range(steps):
        v += -omega2 * a * dt / 2
        a += v * dt
        v += -omega2 * a * dt / 2
        xs.append(a)
    xs = np.asarray(xs)
    c = np.sum((xs[2:] + xs[:-2]) * xs[1:-1]) / (2 * np.sum(xs[1:-1] ** 2))   # least squares
    w_fit = np.arccos(c) / dt if c <= 1 else -np.arccosh(c) / dt
    w2_fit = w_fit**2 if c <= 1 else -(w_fit**2)
    assert abs(w2_fit - omega2) > 1e-3 * abs(omega2)          # the phase error is real
    assert float(ma.leapfrog_true_omega2(w2_fit, dt)) == pytest.approx(omega2, rel=1e-12)


def test_eps_crit_at_separates_unstable_from_stable():
    kw = dict(kernel="cubic_spline", lattice="square", h_over_dp=1.5, n=4.0, rho_ratio=0.95)
    k = ma.mode_wavevector("square", 16, "7,0")
    e = ma.eps_crit_at(k, "longitudinal", **kw)
    below = ma.branch_omega2(k, "longitudinal", eps=e * (1 - 1e-6), **kw)
    above = ma.branch_omega2(k, "longitudinal", eps=e * (1 + 1e-6), **kw)
    assert below < 0 < above
