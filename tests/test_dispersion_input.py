"""Bad input to the dispersion engine raises ValueError naming the offending value.

Each case is checked against omega2 and, where the option exists, dynamical_matrix and
modes (they share the validation), and every message must name the bad value.
"""
from __future__ import annotations

import numpy as np
import pytest

import dispersion
from dispersion import dynamical_matrix, modes, omega2

BAD = [
    # (keyword arguments, regex the message must match)
    (dict(h_over_dp=0.0), r"h_over_dp must be > 0.0, got 0\.0"),
    (dict(h_over_dp=-1.3), r"h_over_dp .* got -1\.3"),
    (dict(h_over_dp=[1.3, -2.0]), r"h_over_dp .* got -2\.0"),
    (dict(h_over_dp=0.5), r"h_over_dp=0\.5 is too small .*cubic_spline.*W\(Δp\) = 0"),
    (dict(h_over_dp=0.3, kernel="quintic"), r"h_over_dp=0\.3 is too small .*quintic"),
    (dict(n=-1), r"n must be >= 0.0, got -1\.0"),
    (dict(n=[4, -0.5]), r"n .* got -0\.5"),
    (dict(rho_ratio=0.0), r"rho_ratio must be > 0.0, got 0\.0"),
    (dict(rho_ratio=-0.95), r"rho_ratio .* got -0\.95"),
    (dict(eps=-0.2), r"eps must be >= 0.0, got -0\.2"),
    (dict(gamma=0.0), r"gamma .* got 0\.0"),
    (dict(kernel="cubic"), r"unknown kernel 'cubic'"),
    (dict(kernel=3), r"kernel must be .* got 3"),
    (dict(lattice="triangular"), r"unknown lattice 'triangular'"),
    (dict(model="exact"), r"unknown model 'exact'"),
    (dict(eos="van_der_waals"), r"unknown equation of state 'van_der_waals'"),
    (dict(lattice="cubic", direction=0.3), r"3D direction .* got 0\.3"),
    (dict(lattice="cubic", direction=[1.0, 0.0]), r"3D direction .* got \[1\.0, 0\.0\]"),
    (dict(lattice="cubic", direction=[0.0, 0.0, 0.0]), r"non-zero, got \[0\.0, 0\.0, 0\.0\]"),
    (dict(lattice="square", direction=[[1.0, 0.0]]), r"2D direction .* shape \(1, 2\)"),
    (dict(lattice="hexagonal", direction=[[1.0, 0.0, 0.0]]), r"2D direction .* shape \(1, 3\)"),
    (dict(lattice="chain", direction=0.3), r"1D direction .* got 0\.3"),
    (dict(direction=np.nan), r"direction must be finite, got nan"),
    (dict(direction=None), r"direction .* got None"),
    (dict(k=np.nan), r"k must be finite, got nan"),
    (dict(k=np.inf), r"k must be finite, got inf"),
    (dict(k=[0.5, -np.inf]), r"k must be finite, got \[0\.5, -inf\]"),
    (dict(k="pi"), r"k must be .* got 'pi'"),
    (dict(k=[]), r"k must be .*non-empty.* got \[\]"),
    (dict(eps=[]), r"eps is empty"),
    (dict(rho_ratio=[]), r"rho_ratio is empty"),
    (dict(n=[]), r"n is empty"),
    (dict(h_over_dp=[]), r"h_over_dp is empty"),
    (dict(direction=[]), r"2D direction .* shape \(0,\)"),
    (dict(eps=np.inf), r"eps must be finite, got inf"),
    (dict(rho_ratio=[[0.95]]), r"rho_ratio must be a number or a 1-D array .* \[\[0\.95\]\]"),
    (dict(xsph=-0.5), r"xsph .* got -0\.5"),
    (dict(mass=0.0), r"mass must be a positive number .* got 0\.0"),
    (dict(positive_term="no"), r"positive_term must be True or False, got 'no'"),
    (dict(local_R="yes"), r"local_R must be True or False, got 'yes'"),
]


def _call(fn, kw):
    kw = dict(kw)
    k = kw.pop("k", 1.0)
    return fn(k, **kw)


@pytest.mark.parametrize("kw,match", BAD, ids=[str(b[0]) for b in BAD])
def test_omega2_rejects(kw, match):
    with pytest.raises(ValueError, match=match):
        _call(omega2, kw)


@pytest.mark.parametrize("kw,match", [b for b in BAD if "model" not in b[0]],
                         ids=[str(b[0]) for b in BAD if "model" not in b[0]])
@pytest.mark.parametrize("fn", [dynamical_matrix, modes])
def test_matrix_and_modes_reject(fn, kw, match):
    with pytest.raises(ValueError, match=match):
        _call(fn, kw)


def test_kernel_without_dimension_form():
    """A user kernel defined only in 2D/3D cannot run on the chain."""
    ker = dispersion.make_kernel((1 - dispersion.q / 2) ** 4 * (2 * dispersion.q + 1), 2,
                                 dims=(2, 3), name="c2_user")
    with pytest.raises(ValueError, match=r"'c2_user' has no 1D form"):
        omega2(1.0, kernel=ker, lattice="chain")


def test_kernel_expression_without_root():
    """A bare expression without a positive root has no support: say so."""
    with pytest.raises(ValueError, match=r"no positive root"):
        omega2(1.0, kernel=dispersion.q**2 + 1)


def test_edge_values_are_accepted():
    """Good values right at the edges are accepted (n = 0, ε = 0, h just above 1/support),
    so the checks above reject exactly the bad side."""
    w = omega2([0.5, 1.0], n=0.0, eps=0.0, h_over_dp=0.5000001)
    assert np.all(np.isfinite(w.values))


def test_validation_happens_before_work(monkeypatch):
    """A bad value is rejected before any lattice sum is computed."""
    import dispersion.api as api

    def boom(*a, **k):
        raise AssertionError("work started before validation")

    import dispersion.models as models
    import dispersion.variable_h as variable_h

    monkeypatch.setattr(api, "lattice_sums", boom)
    for mod in (models, variable_h):
        monkeypatch.setattr(mod, "radial_tables", boom)
    for bad in (dict(rho_ratio=-1.0), dict(model="fancy"), dict(direction=[[1.0, 0.0, 0.0]]),
                dict(h_mode="adaptive"), dict(h_mode="variable", dp_f=5.0),
                dict(h_mode="grad_h", mass=0.5), dict(mu=-0.1), dict(stress=[[1.0, 2.0]]),
                dict(mu=0.2, h_mode="variable"), dict(mu=0.2, model="paper")):
        with pytest.raises(ValueError):
            omega2(1.0, **bad)
