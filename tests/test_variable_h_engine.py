"""Properties of the variable-h / grad-h engine (dispersion.variable_h) beyond the FD proof.

* ``h_mode="fixed"`` is today's engine bit for bit, and the pure ``hmode_matrix`` reproduces
  ``api._matrix`` to round-off (so the extra terms are all that differs);
* D(ε) = D₀ + εD₁ exactly for every h mode, R frozen and local (the critical-ε machinery
  of dispersion.critical applies): second differences in ε vanish to 1e-13;
* the prototype critical-ε search equals a brute-force scan of ε over the same k grid;
* grad-h is variational: with no artificial pressure D is symmetric (to round-off), the
  variable-h D is not (its h response is not the gradient of an energy);
* bad input raises ValueError naming the value, before any work.
"""
import numpy as np
import pytest

import dispersion
from dispersion import api
from dispersion import operator as op
from dispersion.variable_h import (
    critical_eps_hmode,
    dynamical_matrix_hmode,
    hmode_matrix,
    omega2_hmode,
    prepare_hmode,
)

CHAIN = dict(lattice="chain", h_over_dp=1.5, n=4, eos="linear")
ALL_MODES = [("variable", "continuity", True), ("variable", "continuity", False),
             ("variable", "summation", True), ("grad_h", "summation", True),
             ("grad_h", "summation", False)]


def test_fixed_mode_is_todays_engine():
    kw = dict(lattice="hexagonal", h_over_dp=[1.2, 1.4], n=4, eps=[0.1, 0.3],
              rho_ratio=[0.9, 1.05], direction=[0.0, 0.3])
    k = np.linspace(0.2, 3.5, 7)
    for local_R in (True, False):
        a = dynamical_matrix_hmode(k, h_mode="fixed", local_R=local_R, **kw)
        b = dispersion.dynamical_matrix(k, local_R=local_R, **kw)
        assert np.array_equal(a.values, b.values)
        # the pure function (forced: dp_f given as a different float path) agrees too
        hst = prepare_hmode(k, h_mode="fixed", **kw)
        _c = api.coefficients(hst.st, local_R)
        A, Rb, B, kap, m = _c.A, _c.R, _c.B, _c.kappa, _c.m
        E, C = op._expand, (lambda c: op._coef(c, 0))
        D = hmode_matrix(E(hst.st.sums.GW, 2), E(hst.hs.GR, 2), E(hst.st.sums.t, 1),
                         E(hst.hs.tf, 1), None, A=C(A), Rb=C(Rb), B=C(B), kappa=C(kap), m=C(m),
                         rho=1.0, h=1.0, dim=2, h_mode="fixed")
        ref = api._matrix(hst.st, local_R)
        assert np.max(np.abs(D - ref)) < 1e-13 * np.max(np.abs(ref))


@pytest.mark.parametrize("h_mode,density,follows", ALL_MODES)
@pytest.mark.parametrize("lattice", ["chain", "square", "hexagonal"])
def test_D_is_linear_in_eps(lattice, h_mode, density, follows):
    k = np.linspace(0.1, 3.1, 9)
    kw = dict(lattice=lattice, h_over_dp=1.3, n=4, eps=[0.0, 0.7, 1.4, 2.1],
              rho_ratio=[0.9, 1.03], direction=0.2 if lattice != "chain" else 0.0)
    for local_R in (True, False):
        D = dynamical_matrix_hmode(k, h_mode=h_mode, density=density, dp_follows_h=follows,
                                   local_R=local_R, **kw).transpose("eps", ...).values
        second = D[2:] - 2 * D[1:-1] + D[:-2]
        assert np.max(np.abs(second)) < 1e-13 * np.max(np.abs(D))
        assert np.max(np.abs(D[1] - D[0])) > 1e-3 * np.max(np.abs(D))   # ε does act


@pytest.mark.parametrize("h_mode,density,follows", [("variable", "continuity", True),
                                                    ("variable", "continuity", False),
                                                    ("grad_h", "summation", True)])
def test_critical_eps_equals_brute_force_scan(h_mode, density, follows):
    """ε_c over the k grid from the closed form = the smallest ε of a fine scan at which
    every k of the same grid is stable (to the scan step)."""
    rho = 0.4
    ds = critical_eps_hmode(rho_ratio=rho, h_mode=h_mode, density=density,
                            dp_follows_h=follows, k_points=48, refine=0, **CHAIN)
    kgrid = np.pi * np.arange(1, 49) / 48
    eps = np.arange(0.0, 3.0, 0.002)
    w2 = omega2_hmode(kgrid, h_mode=h_mode, density=density, dp_follows_h=follows, eps=eps,
                      rho_ratio=rho, **CHAIN).isel(branch=0).real.values    # (k, eps)
    stable = np.all(w2 >= 0, axis=0)
    assert stable.any() and not stable[0]
    first = np.nonzero(stable)[0][0]                 # first stable scan value
    assert eps[first] - 0.002 - 1e-12 <= float(ds.eps_crit) <= eps[first] + 1e-12
    # the window ends where the scan turns unstable again (or beyond the scan)
    after = np.nonzero(~stable[first:])[0]
    if after.size:
        end = eps[first + after[0]]
        assert end - 0.002 - 1e-12 <= float(ds.eps_max) <= end + 1e-12
    else:
        assert float(ds.eps_max) >= eps[-1]


def test_refinement_never_lowers_eps_crit():
    kw = dict(rho_ratio=[0.3, 0.6], h_mode="variable", **CHAIN)
    a = critical_eps_hmode(k_points=32, refine=0, **kw).eps_crit.values
    b = critical_eps_hmode(k_points=32, refine=16, **kw).eps_crit.values
    assert np.all(b >= a - 1e-14) and np.all(b <= a + 0.05)


@pytest.mark.parametrize("lattice,direction", [("chain", 0.0), ("square", 0.4),
                                               ("hexagonal", 0.2)])
def test_grad_h_is_variational_without_artificial_pressure(lattice, direction):
    kw = dict(lattice=lattice, h_over_dp=1.3, eps=0.0, positive_term=False, local_R=False,
              direction=direction, rho_ratio=[0.9, 1.05])
    k = np.linspace(0.3, 3.0, 6)
    D = dynamical_matrix_hmode(k, h_mode="grad_h", **kw).values
    asym = np.max(np.abs(D - np.swapaxes(D, -1, -2)))
    assert asym < 1e-14 * np.max(np.abs(D))
    if lattice != "chain":
        Dv = dynamical_matrix_hmode(k, h_mode="variable", **kw).values
        assert np.max(np.abs(Dv - np.swapaxes(Dv, -1, -2))) > 1e-5 * np.max(np.abs(Dv))


@pytest.mark.parametrize("kwargs,match", [
    (dict(h_mode="adaptive"), "h_mode"),
    (dict(h_mode="variable", density="sph"), "density"),
    (dict(h_mode="grad_h", density="continuity"), "summation"),
    (dict(h_mode="variable", dp_follows_h="yes"), "dp_follows_h"),
    (dict(h_mode="variable", dp_f=True), "dp_f"),
    (dict(h_mode="variable", dp_f=-1.0), "dp_f"),
    (dict(h_mode="variable", dp_f=5.0), "dp_f"),
    (dict(h_mode="variable", density="summation", mass=0.5), "mass"),
    (dict(h_mode="variable", rho_ratio=-1.0), "rho_ratio"),
])
def test_bad_input_is_refused_before_work(kwargs, match):
    with pytest.raises(ValueError, match=match):
        omega2_hmode(1.0, lattice="chain", **kwargs)


def test_omega2_hmode_refuses_a_model_option():
    with pytest.raises(ValueError, match="full"):
        omega2_hmode(1.0, lattice="chain", model="paper")
