"""Elastic critical ε: the exact interval search against brute force.

Brute force = the public prototype ω² (``elastic_omega2(kvec=...)``) on a k set, with a
scan of ε and a bisection at the first stable value; "stable" = every ω² real (|Im| ≤
1e-10 max|ω²|) and ≥ −γ² (γ the growth-rate floor).  On the same k set (the zone grid,
no refinement) the two agree to 1e-6; the refined search on the default grid agrees with
brute force on a 3x denser grid to the stated tolerance.
"""
import numpy as np
import pytest

from dispersion.elastic import elastic_omega2, stress_state
from dispersion.elastic_critical import elastic_critical_eps, zone_grid
from dispersion.lattices import get_lattice

GT = 1e-3


def _brute(kv, *, eps_hi=1.0, n_scan=101, growth_tol=GT, **kw):
    def stable(e):
        w = elastic_omega2(kvec=kv, eps=e, **kw).values
        scale = np.abs(w).max(axis=-1, keepdims=True)
        return bool(np.all((np.abs(w.imag) <= 1e-10 * scale)
                           & (w.real >= -growth_tol**2 - 1e-10 * scale)))

    grid = np.linspace(0.0, eps_hi, n_scan)
    ok = [stable(e) for e in grid]
    if not any(ok):
        return np.inf
    i = ok.index(True)
    if i == 0:
        return 0.0
    lo, hi = grid[i - 1], grid[i]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
    return hi


CASES = [  # lattice, principal stresses, angle, rule, local_R
    ("square", [0.03, 0.0], np.pi / 4, "component", False),
    ("hexagonal", [0.03, 0.0], 0.0, "principal", False),
    ("hexagonal", [0.03, 0.0], 0.0, "component", True),
    ("hexagonal", [0.03, 0.03], 0.0, "principal", True),
]


@pytest.mark.parametrize("lattice,principal,angle,rule,local", CASES)
def test_critical_eps_equals_brute_force_on_the_grid(lattice, principal, angle, rule, local):
    kw = dict(lattice=lattice, stress_rule=rule, local_R=local, mu=0.22)
    ds = elastic_critical_eps(principal=principal, angle=angle, k_grid=32, refine_iters=0,
                              **kw)
    rho, S = stress_state(principal, angle, mu=0.22)
    kv = zone_grid(get_lattice(lattice), 32)
    e_b = _brute(kv, rho_ratio=rho[0], stress=S[0], **kw)
    assert np.isfinite(e_b) and e_b > 0.01
    assert abs(float(ds.eps_crit) - e_b) < 1e-6 * max(1.0, e_b), (float(ds.eps_crit), e_b)


@pytest.mark.slow
@pytest.mark.parametrize("case,tol", list(zip(CASES, (5e-3, 5e-3, 4e-2, 5e-3))))
def test_refined_search_against_dense_brute_force(case, tol):
    """Refined search from the default 48-grid vs brute force on a 144-grid.  Measured:
    0.15889 / 0.15873, 0.05515 / 0.05506, 0.07934 / 0.08135, 0.02154 / 0.02149.  The third
    (uniaxial, component rule, R local) is set by a narrow flutter band: at
    k ≈ (−0.785, −2.821) ω² is complex for ε ∈ [0.034, 0.081] (growth ≤ 0.0027 c₀/Δp),
    and only grids that sample that sliver of the zone see it (96-grid refined: 0.07889)."""
    lattice, principal, angle, rule, local = case
    kw = dict(lattice=lattice, stress_rule=rule, local_R=local, mu=0.22)
    ds = elastic_critical_eps(principal=principal, angle=angle, **kw)
    rho, S = stress_state(principal, angle, mu=0.22)
    e_b = _brute(zone_grid(get_lattice(lattice), 144), rho_ratio=rho[0], stress=S[0], **kw)
    assert abs(float(ds.eps_crit) - e_b) < tol * e_b, (float(ds.eps_crit), e_b)


def test_growth_rates_and_never_stable_mode():
    """Uniaxial tension along a square-lattice axis: no ε stabilises (the mode k ⊥ σ₁ at
    the zone boundary, where the SPH gradient sum t vanishes and μ cannot act, polarised
    along σ₁, is made *more* unstable by the artificial stress); the growth rate reported
    equals |Im √ω²| of that mode from the public ω²; ``eps_opt`` is a minimum of the
    growth rate over ε."""
    ds = elastic_critical_eps(principal=[0.03, 0.0], angle=0.0, local_R=False,
                              eps=[0.0, 0.2, 1.0], k_grid=24, refine_iters=1)
    assert np.isinf(float(ds.eps_crit))
    g = ds.growth_max.values
    assert g[2] > g[1] > 0
    k = ds.kvec_unstable.sel(eps=1.0).values
    rho, S = stress_state([0.03, 0.0], 0.0, mu=0.22)
    w = elastic_omega2(kvec=k[None], eps=1.0, rho_ratio=rho[0], stress=S[0],
                       local_R=False).values[0]
    assert abs(np.abs(np.sqrt(w.astype(complex)).imag).max() - g[2]) < 1e-12
    assert abs(k[0]) < 1e-12 and abs(abs(k[1]) - np.pi) < 1e-12       # k ⊥ σ₁, zone edge
    eo = float(ds.eps_opt)
    for e in (eo - 0.02, eo + 0.02):
        w = elastic_omega2(kvec=zone_grid(get_lattice("square"), 24), eps=max(e, 0.0),
                           rho_ratio=rho[0], stress=S[0], local_R=False).values
        assert np.abs(np.sqrt(w.astype(complex)).imag).max() >= float(ds.growth_opt) - 1e-9


def test_critical_eps_input_checks():
    with pytest.raises(ValueError, match="not both"):
        elastic_critical_eps(principal=[0.03, 0.0], stress=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="k_grid"):
        elastic_critical_eps(principal=[0.03, 0.0], k_grid=7)
    with pytest.raises(ValueError, match="refine_iters"):
        elastic_critical_eps(principal=[0.03, 0.0], refine_iters=True)
    with pytest.raises(ValueError, match="growth_tol"):
        elastic_critical_eps(principal=[0.03, 0.0], growth_tol=-1.0)
