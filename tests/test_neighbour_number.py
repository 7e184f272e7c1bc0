"""The neighbour number N_H of every lattice: the count inside the support radius H and
the continuum formula c_d H^d n.

Asserted: just beyond the nearest-neighbour shell the count is 1 + the coordination
number of the crystal (chain 2, square 4, hexagonal 6, simple cubic 6, bcc 8, fcc 12);
the count approaches the continuum formula as H grows, with a relative error that falls
at least like 1/H (a fit over H = 4 … 16, the lattice-point problem's surface term);
support_for_neighbours inverts the continuum formula.
"""
import numpy as np
import pytest

import dispersion

COORDINATION = {"chain": 2, "square": 4, "hexagonal": 6, "cubic": 6, "bcc": 8, "fcc": 12}


@pytest.mark.parametrize("lattice", sorted(COORDINATION))
def test_first_shell_is_the_coordination_number(lattice):
    lat = dispersion.get_lattice(lattice)
    assert int(lat.neighbour_number(1.0 + 1e-6, count=True)) == 1 + COORDINATION[lattice]
    assert int(lat.neighbour_number(1.0 - 1e-6, count=True)) == 1


@pytest.mark.parametrize("lattice", sorted(COORDINATION))
def test_count_approaches_the_continuum(lattice):
    lat = dispersion.get_lattice(lattice)
    H = np.linspace(4.0, 16.0, 25) + 0.013          # off the shells
    rel = np.abs(lat.neighbour_number(H, count=True) / lat.neighbour_number(H) - 1)
    assert np.all(rel * H < 1.5 * lat.dim), (rel * H).max()
    # the worst relative error over the second half is at most 0.6x that over the first
    assert rel[12:].max() < 0.6 * rel[:12].max() or rel[12:].max() < 1e-3


@pytest.mark.parametrize("lattice", sorted(COORDINATION))
def test_support_inverts_the_continuum_formula(lattice):
    lat = dispersion.get_lattice(lattice)
    N = np.array([5.0, 57.0, 400.0])
    np.testing.assert_allclose(lat.neighbour_number(lat.support_for_neighbours(N)), N,
                               rtol=1e-13)
    dim = lat.dim
    c = {1: 2.0, 2: np.pi, 3: 4 * np.pi / 3}[dim]
    np.testing.assert_allclose(lat.neighbour_number(2.5), c * 2.5**dim / lat.volume, rtol=1e-14)


def test_bad_radius():
    with pytest.raises(ValueError, match="H must be positive"):
        dispersion.get_lattice("square").neighbour_number(-1.0)
