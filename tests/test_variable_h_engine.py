"""Properties of the variable-h / grad-h operator of the public engine beyond the FD proof.

* the engine's h-mode terms (:class:`dispersion.variable_h.HModeModel`) equal the
  closed-form pure function ``hmode_matrix`` (written once more from docs/variable_h.md) to
  round-off, and ``h_mode="fixed"`` given explicitly is the default engine bit for bit;
* D(ε) = D₀ + εD₁ exactly for every h mode, R frozen and local (the critical-ε machinery
  applies): second differences in ε vanish to 1e-13;
* the whole-zone ``critical_eps`` equals a brute-force scan of ε over a dense k set;
* grad-h is variational: with no artificial pressure D is symmetric (to round-off), the
  variable-h D is not (its h response is not the gradient of an energy);
* bad input raises ValueError naming the value, before any work.
"""
import numpy as np
import pytest

import dispersion
from dispersion import api
from dispersion import operator as op
from dispersion.critical.eps_window import EPS_TOL, STABLE_TOL
from dispersion.variable_h import HSums, hmode_matrix

CHAIN = dict(lattice="chain", h_over_dp=1.5, n=4, eos="linear")
ALL_MODES = [("variable", "continuity", True), ("variable", "continuity", False),
             ("variable", "summation", True), ("grad_h", "summation", True),
             ("grad_h", "summation", False)]


def _closed_form(st, local_R):
    """hmode_matrix on the sums and coefficients of a Setup (the GRID_H broadcast)."""
    c = api.coefficients(st, local_R)
    s = st.sums
    E = op._expand

    def C(a):
        return op._coef_h(np.asarray(a), 0)
    hs = HSums(uW=E(s.get("uW"), 1), uR=E(s.get("uR"), 1), Ch=E(s.get("Ch"), 0),
               Sh=C((c.Om - 1) / (c.lam * c.m)), Shh=None, GR=None, tf=None)
    if st.phys.h_mode == "grad_h":       # S_hh from cw (it enters only there)
        Sh = (c.Om - 1) / (c.lam * c.m)
        d = st.dim
        Shh = (c.cw * c.Om - c.lam * (1 + 1 / d) * c.m * Sh / c.rho) / (c.lam**2 * c.m)
        hs = HSums(uW=hs.uW, uR=hs.uR, Ch=hs.Ch, Sh=C(Sh), Shh=C(Shh), GR=None, tf=None)
    return hmode_matrix(E(s.GW, 2), E(s.GR, 2), E(s.t, 1), E(s.tf, 1), hs, A=C(c.A),
                        Rb=C(c.R), B=C(c.B), kappa=C(c.kappa), m=C(c.m), rho=C(c.rho),
                        h=st.params["h_over_dp"].reshape(1, 1, -1, 1, 1, 1, 1), dim=st.dim,
                        h_mode=st.phys.h_mode, density=st.phys.density)


@pytest.mark.parametrize("h_mode,density,follows", ALL_MODES)
def test_engine_terms_equal_the_closed_form(h_mode, density, follows):
    kw = dict(lattice="hexagonal", h_over_dp=[1.2, 1.4], n=4, eps=[0.1, 0.3],
              rho_ratio=[0.9, 1.05], direction=[0.0, 0.3])
    k = np.linspace(0.2, 3.5, 7)
    for local_R in (True, False):
        st = api.prepare(k, h_mode=h_mode, density=density, dp_follows_h=follows, **kw)
        D = api._matrix(st, local_R)
        ref = _closed_form(st, local_R)
        assert np.max(np.abs(D - ref)) < 1e-13 * np.max(np.abs(ref))
        assert np.max(np.abs(D - api._matrix(st, local_R, xsph=False))) == 0.0


def test_fixed_mode_is_the_default_engine():
    kw = dict(lattice="hexagonal", h_over_dp=[1.2, 1.4], n=4, eps=[0.1, 0.3],
              rho_ratio=[0.9, 1.05], direction=[0.0, 0.3])
    k = np.linspace(0.2, 3.5, 7)
    for local_R in (True, False):
        a = dispersion.dynamical_matrix(k, h_mode="fixed", dp_follows_h=False, dp_f=1.0,
                                        local_R=local_R, **kw)
        b = dispersion.dynamical_matrix(k, local_R=local_R, **kw)
        assert np.array_equal(a.values, b.values)
        c = dispersion.dynamical_matrix(k, density="continuity", local_R=local_R, **kw)
        assert np.array_equal(c.values, b.values)          # no XSPH: the densities agree


@pytest.mark.parametrize("h_mode,density,follows", ALL_MODES)
@pytest.mark.parametrize("lattice", ["chain", "square", "hexagonal"])
def test_D_is_linear_in_eps(lattice, h_mode, density, follows):
    k = np.linspace(0.1, 3.1, 9)
    kw = dict(lattice=lattice, h_over_dp=1.3, n=4, eps=[0.0, 0.7, 1.4, 2.1],
              rho_ratio=[0.9, 1.03], direction=0.2 if lattice != "chain" else 0.0)
    for local_R in (True, False):
        D = dispersion.dynamical_matrix(k, h_mode=h_mode, density=density,
                                        dp_follows_h=follows, local_R=local_R,
                                        **kw).transpose("eps", ...).values
        second = D[2:] - 2 * D[1:-1] + D[:-2]
        assert np.max(np.abs(second)) < 1e-13 * np.max(np.abs(D))
        assert np.max(np.abs(D[1] - D[0])) > 1e-3 * np.max(np.abs(D))   # ε does act


def _stable(w2):
    """Per ε (last axis of w2 (k, eps)), every ω² real and ≥ 0 within τ max|ω²| at each
    wavevector (the search's criterion; the chain has one branch)."""
    scale = np.abs(w2)
    return np.all((w2.real >= -STABLE_TOL * scale) & (np.abs(w2.imag) <= STABLE_TOL * scale),
                  axis=0)


@pytest.mark.parametrize("h_mode,density,follows", [("variable", "continuity", True),
                                                    ("variable", "continuity", False),
                                                    ("grad_h", "summation", True)])
def test_critical_eps_equals_brute_force_scan(h_mode, density, follows):
    """The whole-zone ε_c and ε_max of the chain against a brute force: the public ω² on
    4000 wavevectors of (0, π] plus a dense window around the binding ones, a 0.002 ε scan
    for the first stable value, and the two sides of each end at ±2 EPS_TOL max(1, ε)."""
    rho = 0.4
    kw = dict(h_mode=h_mode, density=density, dp_follows_h=follows, rho_ratio=rho, **CHAIN)
    ds = dispersion.critical_eps(**kw)
    e_c, e_m = float(ds.eps_crit), float(ds.eps_max)
    k = np.concatenate([np.linspace(np.pi / 4000, np.pi, 4000)]
                       + [np.linspace(max(kc - 0.02, 1e-4), min(kc + 0.02, np.pi), 801)
                          for kc in (float(ds.k_crit), float(ds.k_max_branch.squeeze()))
                          if np.isfinite(kc)])

    def stable(e):                       # one vectorised call per 200 values of ε
        e = np.atleast_1d(e)
        return np.concatenate([_stable(dispersion.omega2(k, eps=e[i:i + 200], **kw)
                                       .transpose("k", "eps", ...).values[..., 0])
                               for i in range(0, e.size, 200)])
    scan = np.arange(0.0, 3.0, 0.002)
    ok = list(stable(scan))
    first = ok.index(True)
    assert not ok[0] and scan[first] - 0.002 <= e_c <= scan[first]
    tol = 2 * EPS_TOL * max(1.0, e_c)
    assert stable([e_c - tol, e_c + tol]).tolist() == [False, True]
    if np.isfinite(e_m):                              # the window closes again
        tol = 2 * EPS_TOL * max(1.0, e_m)
        assert stable([e_m - tol, e_m + tol]).tolist() == [True, False]
        after = np.nonzero(~np.array(ok[first:]))[0]
        assert scan[first + after[0]] - 0.002 <= e_m <= scan[first + after[0]]


def test_refinement_never_lowers_eps_crit():
    kw = dict(rho_ratio=[0.3, 0.6], h_mode="variable", **CHAIN)
    a = dispersion.critical_eps(k_points=32, refine_iters=0, **kw).eps_crit.values
    b = dispersion.critical_eps(k_points=32, refine_iters=20, **kw).eps_crit.values
    assert np.all(b >= a - 1e-14) and np.all(b <= a + 0.05)


@pytest.mark.parametrize("lattice,direction", [("chain", 0.0), ("square", 0.4),
                                               ("hexagonal", 0.2)])
def test_grad_h_is_variational_without_artificial_pressure(lattice, direction):
    kw = dict(lattice=lattice, h_over_dp=1.3, eps=0.0, positive_term=False, local_R=False,
              direction=direction, rho_ratio=[0.9, 1.05])
    k = np.linspace(0.3, 3.0, 6)
    D = dispersion.dynamical_matrix(k, h_mode="grad_h", **kw).values
    asym = np.max(np.abs(D - np.swapaxes(D, -1, -2)))
    assert asym < 1e-14 * np.max(np.abs(D))
    if lattice != "chain":
        Dv = dispersion.dynamical_matrix(k, h_mode="variable", **kw).values
        assert np.max(np.abs(Dv - np.swapaxes(Dv, -1, -2))) > 1e-5 * np.max(np.abs(Dv))


@pytest.mark.parametrize("kwargs,match", [
    (dict(h_mode="adaptive"), "h_mode"),
    (dict(h_mode=1), "h_mode"),
    (dict(h_mode="variable", density="sph"), "density"),
    (dict(h_mode="grad_h", density="continuity"), "summation"),
    (dict(h_mode="variable", dp_follows_h="yes"), "dp_follows_h"),
    (dict(h_mode="variable", dp_f=True), "dp_f"),
    (dict(h_mode="variable", dp_f=-1.0), "dp_f"),
    (dict(h_mode="variable", dp_f=5.0), "dp_f"),
    (dict(h_mode="variable", density="summation", mass=0.5), "mass"),
    (dict(h_mode="variable", rho_ratio=-1.0), "rho_ratio"),
    (dict(h_mode="variable", model="paper"), "full"),
    (dict(h_mode="variable", mu=0.2), "fluids only"),
])
def test_bad_input_is_refused_before_work(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dispersion.omega2(1.0, lattice="chain", **kwargs)
    if "model" not in kwargs and "mass" not in kwargs:      # critical_eps has neither
        with pytest.raises(ValueError, match=match):
            dispersion.critical_eps(lattice="chain", **kwargs)
