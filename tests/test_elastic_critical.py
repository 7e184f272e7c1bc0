"""Critical ε of a prestressed solid: the engine's whole-zone search against brute force.

``dispersion.critical_eps`` with the solid's options (``mu``, ``stress``, ``stress_rule``,
``growth_tol``) runs the same exact search as for fluids, over every direction modulo
inversion (a prestress breaks the lattice's point symmetry).  The brute force knows nothing
of the search: D₀ and D₁ from the public ``dispersion.dynamical_matrix`` on a dense polar
grid of the half zone (|k| up to the zone boundary, directions over [0, π]) plus a dense
window around every wavevector the search says binds an end; eigenvalues in closed form;
"stable" = every ω² real and ≥ −γ² within τ max|D + γ²I| (τ = 1e-10, γ the growth floor).
Asserted: each end e of the reported stable set is bracketed — unstable on one side and
stable on the other at e ± 2 EPS_TOL max(1, e).
"""
import numpy as np
import pytest

import dispersion
from dispersion.critical.eps_window import EPS_TOL
from dispersion.elastic import stress_state

GT = 1e-3
TAU = 1e-10
MAT = dict(mu=0.22, h_over_dp=1.5, n=4, eos="linear")


def _polar(lattice, nk, nth, windows=()):
    lat = dispersion.get_lattice(lattice)
    th = np.linspace(0.0, np.pi, nth)
    kb = lat.brillouin_kmax(np.stack([np.cos(th), np.sin(th)], -1)).max()
    grids = [(np.linspace(1e-3 * kb, kb, nk), th)]
    for kv in windows:
        if not np.all(np.isfinite(kv[:2])):
            continue
        k, t = float(np.hypot(kv[0], kv[1])), float(np.arctan2(kv[1], kv[0]))
        dk = max(0.01, 0.03 * k)
        grids.append((np.linspace(max(k - dk, 1e-3), k + dk, 81),
                      np.linspace(t - np.radians(2), t + np.radians(2), 81)))
    return grids


class Brute:
    """D₀, D₁ of the public engine on the grids (zone points only), and stability at ε."""

    def __init__(self, grids, lattice, **kw):
        lat = dispersion.get_lattice(lattice)
        self.D0, self.D1 = [], []
        for k, th in grids:
            D = dispersion.dynamical_matrix(k, direction=th, eps=[0.0, 1.0], lattice=lattice,
                                            **kw).transpose("k", "direction", "eps", ...).values
            kb = lat.brillouin_kmax(np.stack([np.cos(th), np.sin(th)], -1))
            zone = k[:, None] <= kb[None, :] * (1 + 1e-12)
            self.D0.append(D[:, :, 0][zone])
            self.D1.append((D[:, :, 1] - D[:, :, 0])[zone])
        self.D0, self.D1 = np.concatenate(self.D0), np.concatenate(self.D1)

    def stable(self, eps, growth_tol=GT):
        D = self.D0 + eps * self.D1 + growth_tol**2 * np.eye(2)
        a, b, c, d = D[:, 0, 0], D[:, 0, 1], D[:, 1, 0], D[:, 1, 1]
        root = np.sqrt((0.25 * (a - d) ** 2 + b * c).astype(complex))
        lam = np.stack([0.5 * (a + d) - root, 0.5 * (a + d) + root], -1)
        scale = np.abs(D).max(axis=(-2, -1))[:, None]
        return bool(np.all((lam.real >= -TAU * scale) & (np.abs(lam.imag) <= TAU * scale)))


def _check(ds, lattice, nk, nth, **kw):
    kv = np.concatenate([ds[v].values.reshape(-1, 3) for v in
                         ("kvec_start_branch", "kvec_end_branch", "kvec_crit", "kvec_max")])
    brute = Brute(_polar(lattice, nk, nth, kv), lattice, **kw)
    st, en = ds.stable_start.values, ds.stable_end.values
    ends = sorted({float(x) for x in np.concatenate([st, en]) if np.isfinite(x) and x > 0})
    assert ends, "a finite stable interval is expected in these cases"

    def inside(e):
        return any(a <= e <= b for a, b in zip(st, en) if np.isfinite(a))
    for e in ends:
        tol = 2 * EPS_TOL * max(1.0, e)
        for x in (e - tol, e + tol):
            assert brute.stable(x) == inside(x), (e, x, list(zip(st, en)))
    return ends


CASES = [  # lattice, principal stresses, angle, rule, local_R
    ("square", [0.03, 0.0], np.pi / 4, "component", False),
    ("hexagonal", [0.03, 0.0], 0.0, "principal", False),
    ("hexagonal", [0.03, 0.0], 0.0, "component", True),
    ("hexagonal", [0.03, 0.03], 0.0, "principal", True),
]


@pytest.mark.parametrize("lattice,principal,angle,rule,local", CASES[:2])
def test_solid_critical_eps_against_brute_force(lattice, principal, angle, rule, local):
    """Two cheap cases by default (k_points 24); the search's ε_c with R frozen matches the
    prototype's 0.1589 (square, 45°) and 0.0551 (hexagonal, along x) from the 48-grid."""
    rho, S = stress_state(principal, angle, mu=0.22)
    kw = dict(rho_ratio=rho[0], stress=S[0], stress_rule=rule, local_R=local, **MAT)
    ds = dispersion.critical_eps(lattice=lattice, growth_tol=GT, k_points=24, **kw)
    assert ds.attrs["direction"].startswith("whole Brillouin zone (every direction")
    _check(ds, lattice, 160, 241, **kw)


@pytest.mark.slow
@pytest.mark.parametrize("lattice,principal,angle,rule,local", CASES)
def test_solid_critical_eps_against_dense_brute_force(lattice, principal, angle, rule, local):
    rho, S = stress_state(principal, angle, mu=0.22)
    kw = dict(rho_ratio=rho[0], stress=S[0], stress_rule=rule, local_R=local, xsph=0.5, **MAT)
    ds = dispersion.critical_eps(lattice=lattice, growth_tol=GT, **kw)
    _check(ds, lattice, 400, 721, **kw)


def test_growth_rates_and_never_stable_mode():
    """Uniaxial tension along a square-lattice axis: no ε stabilises (the mode k ⊥ σ₁ at
    the zone boundary, where the SPH gradient sum t vanishes and μ cannot act, polarised
    along σ₁, is made *more* unstable by the artificial stress); the growth rate reported
    equals |Im √ω²| of that mode from the public ω²."""
    rho, S = stress_state([0.03, 0.0], 0.0, mu=0.22)
    kw = dict(rho_ratio=rho[0], stress=S[0], local_R=False, **MAT)
    ds = dispersion.critical_eps(eps=[0.0, 0.2, 1.0], k_points=24, growth_tol=GT, **kw)
    assert np.isinf(float(ds.eps_crit))
    g = ds.growth_max.values
    assert g[2] > g[1] > 0
    k = ds.kvec_unstable_branch.sel(eps=1.0, branch="transverse").values[:2]
    w = dispersion.omega2(float(np.hypot(*k)), direction=float(np.arctan2(k[1], k[0])),
                          eps=1.0, **kw).values
    assert abs(np.abs(np.sqrt(w.astype(complex)).imag).max() - g[2]) < 1e-9
    assert abs(k[0]) < 1e-6 and abs(abs(k[1]) - np.pi) < 1e-6       # k ⊥ σ₁, zone edge


def test_unstressed_solid_keeps_the_wedge():
    """Without prestress the principal rule keeps the lattice's symmetry (the irreducible
    wedge suffices); the component rule with R local on the hexagonal lattice does not
    (its frame is not one of the lattice's)."""
    base = dict(rho_ratio=0.98, k_points=8, refine_iters=2, **MAT)
    ds = dispersion.critical_eps(lattice="square", stress_rule="principal", **base)
    assert ds.attrs["direction"] == "whole irreducible Brillouin zone"
    ds = dispersion.critical_eps(lattice="hexagonal", stress_rule="component", **base)
    assert ds.attrs["direction"].startswith("whole Brillouin zone (every direction")
