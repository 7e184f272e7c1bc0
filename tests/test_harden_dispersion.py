"""Bad input, dispersion side: every bad input is a ValueError naming it before any work
(a bool is never a number, a 2D direction is never a vector, a kernel must be a real
kernel, the memory a call needs is estimated first), and an XSPH factor that turns
negative is said, with the physics of it checked against a brute-force sum."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import sympy as sp

import dispersion
import dispersion.api as api
from dispersion import q
from dispersion.lattices import Lattice


@pytest.fixture
def no_work(monkeypatch):
    """Every lattice-point enumeration and lattice sum fails the test if reached."""
    def boom(*a, **k):
        raise AssertionError("work started before validation")
    monkeypatch.setattr(api, "lattice_sums", boom)
    monkeypatch.setattr(Lattice, "offsets", boom)


@pytest.mark.parametrize("name, value", [
    ("h_over_dp", True), ("eps", True), ("n", False), ("rho_ratio", [0.95, True]),
    ("gamma", np.array([True])), ("k", True), ("mass", True), ("direction", True),
])
def test_a_bool_is_never_a_number(no_work, name, value):
    kw = {name: value}
    k = kw.pop("k", 1.0)
    with pytest.raises(ValueError, match=name):
        dispersion.omega2(k, **kw)


def test_critical_eps_rejects_a_bool_number(no_work):
    with pytest.raises(ValueError, match="h_over_dp"):
        dispersion.critical_eps(h_over_dp=True, k_points=4)


@pytest.mark.parametrize("direction, needle", [
    ([1, 0, 0], "looks like a Cartesian vector"), ([1, 0], "looks like a Cartesian vector"),
    ([0, -1], "looks like a Cartesian vector"), ([0.3, 0.3], "repeated angles"),
    ("x", "angle in radians"), ([[1.0, 0.0]], "2D direction"),
])
def test_a_2d_direction_is_an_angle_not_a_vector(no_work, direction, needle):
    for lattice in ("square", "hexagonal"):
        with pytest.raises(ValueError, match=needle) as e:
            dispersion.omega2(1.0, lattice=lattice, direction=direction)
        assert "direction" in str(e.value)


def test_float_angles_are_still_angles():
    """[0.0, 1.0] (floats) are two angles in radians: the same ω² as each angle alone."""
    both = dispersion.omega2(1.0, direction=[0.0, 1.0]).values
    one = [dispersion.omega2(1.0, direction=a).values for a in (0.0, 1.0)]
    np.testing.assert_allclose(both, np.array(one), rtol=1e-13)


def test_direction_none_names_the_zone_search():
    with pytest.raises(ValueError, match="critical_eps"):
        dispersion.omega2(1.0, direction=None)


def _chi_brute(k, direction, xsph, h=1.3):
    """χ = 1 − ε_X Σ_b (m/ρ̄)(1 − cos k·r_b) W(r_b) (4.14) by a plain loop over the square
    lattice's neighbours, m/ρ̄ = Δp² = 1 (the engine's default mass ρ̄V)."""
    ker = dispersion.get_kernel("cubic_spline")
    kv = k * np.array([np.cos(direction), np.sin(direction)])
    s = 0.0
    for i in range(-4, 5):
        for j in range(-4, 5):
            r = np.hypot(i, j)
            if 0 < r < 2 * h:
                s += (1 - np.cos(kv @ [i, j])) * float(ker.W(r, h, dim=2))
    return 1.0 - xsph * s


def test_xsph_sign_flip_is_said_and_is_the_factor_chi():
    """ω²(ε_X) = χ ω²(0) with χ from a brute-force neighbour sum (4.14), to 1e-12; at the
    zone corner k = π√2 (45°) χ < 0 for ε_X = 10: a XsphSignWarning giving the value and a
    bound that keeps χ > 0; ε_X = 0.5 gives none over the zone's edge."""
    k, th = np.pi * np.sqrt(2), np.pi / 4
    base = dispersion.omega2(k, direction=th).values
    with pytest.warns(api.XsphSignWarning, match=r"reaches -\d.*xsph < 0\.68"):
        w = dispersion.omega2(k, direction=th, xsph=10.0).values
    chi = _chi_brute(k, th, 10.0)
    assert chi < 0
    np.testing.assert_allclose(np.sort(w.real), np.sort(chi * base.real), rtol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dispersion.omega2(np.linspace(0.1, np.pi, 8), direction=[0.0, th], xsph=0.5)


@pytest.mark.parametrize("expr, support, needle", [
    ("abc", 2, "must be a sympy expression"),
    (np.array([1.0]), 2, "must be a sympy expression"),
    (sp.Integer(0), 2, "is zero"),
    (sp.Integer(1), 2, "top-hat"),
    (sp.Piecewise((1, q < 1), (sp.Rational(1, 2), True)), 2, "top-hat"),
    (1 / q, 2, "not real and finite"),
    (q - 1, 2, "positive at q = 0"),
    ((2 - q) ** 3, True, "support"),
    ((2 - q) ** 3, "2", "support"),
])
def test_make_kernel_rejects(expr, support, needle):
    with pytest.raises(ValueError, match=needle):
        dispersion.make_kernel(expr, support)


def test_memory_is_estimated_before_allocating(no_work):
    """h/Δp = 2000 (5e7 neighbours, ≈ 9 GiB) and a Gaussian on a support of 1e6 h are
    refused with the estimate, before a single lattice point is built."""
    with pytest.raises(ValueError, match=r"h_over_dp=2000.*GiB"):
        dispersion.omega2(1.0, h_over_dp=2000)
    big = dispersion.make_kernel(sp.exp(-q**2), 1e6)
    with pytest.raises(ValueError, match=r"TiB"):
        dispersion.omega2(1.0, kernel=big)


def test_lattice_points_are_estimated_before_allocating(monkeypatch):
    """The guard at the enumeration itself (summation_mass has no lattice sums): the grid
    is refused before np.meshgrid runs."""
    monkeypatch.setattr(np, "meshgrid", lambda *a, **k: pytest.fail("allocated"))
    big = dispersion.make_kernel(sp.exp(-q**2), 1e6)
    with pytest.raises(ValueError, match=r"lattice points within r = 1\.3e\+06.*TiB"):
        dispersion.summation_mass(kernel=big)


def test_memory_limit_is_configurable(monkeypatch):
    monkeypatch.setenv("TENSILE_MAX_BYTES", "1000")
    with pytest.raises(ValueError, match="limit 1000 B"):
        dispersion.omega2(np.linspace(0.1, 3, 50))
    monkeypatch.setenv("TENSILE_MAX_BYTES", "lots")
    with pytest.raises(ValueError, match="TENSILE_MAX_BYTES must be a number"):
        dispersion.omega2(1.0)


def test_local_R_jump_across_zero_pressure_is_the_kink_of_the_rule():
    """With R from the local pressure ω² jumps across P̄ = 0: κ = ∂R/∂ρ is −εB in tension
    and +0.01B (positive term) under compression, so the jump is proportional to
    Δκ = (ε + 0.01·positive_term)B and does not shrink as |P̄| → 0; with R frozen ω² is
    continuous.  The README's numbers (k = π/2, ε = 0.2: 0.5603 vs 0.6293, 11 %)."""
    def w(rho, eps, pt=True, local=True):
        return float(dispersion.polarised_omega2(np.pi / 2, eps=eps, rho_ratio=rho,
                                                 local_R=local, positive_term=pt)
                     .sel(branch="longitudinal").real)
    jumps = {}
    for d in (1e-6, 1e-9):
        for eps in (0.0, 0.2, 0.4):
            for pt in (True, False):
                jumps[d, eps, pt] = w(1 - d, eps, pt) - w(1 + d, eps, pt)
    per = [jumps[1e-9, e, pt] / (e + 0.01 * pt) for e in (0.0, 0.2, 0.4) for pt in (True, False)
           if e + 0.01 * pt > 0]
    np.testing.assert_allclose(per, per[0], rtol=1e-5)        # ∝ Δκ = (ε + 0.01)B
    assert per[0] < -0.3                                      # a real jump ...
    np.testing.assert_allclose(jumps[1e-6, 0.2, True], jumps[1e-9, 0.2, True], rtol=1e-3)  # O(δ)
    assert abs(jumps[1e-9, 0.0, False]) < 1e-6                 # ... and none without a kink
    assert abs(w(1 - 1e-9, 0.2, local=False) - w(1 + 1e-9, 0.2, local=False)) < 1e-6
    below, above = w(1 - 1e-8, 0.2), w(1 + 1e-8, 0.2)
    assert (round(below, 4), round(above, 4), round(w(1 - 1e-8, 0.2, local=False), 4)) == (
        0.5603, 0.6293, 0.6260)
    assert round(1 - below / above, 2) == 0.11
