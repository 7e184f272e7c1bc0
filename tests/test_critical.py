"""critical_eps: closed form against brute-force bisection in ε, the paper's section-3
statements, the branch physics, and input validation."""
import numpy as np
import pytest
import sympy as sp

import dispersion
from dispersion import limits
from dispersion.critical import api as critical
from dispersion.critical import brillouin_kmax, critical_eps
from dispersion.critical.zone import S0

# ----------------------------------------------------------------------------------------
# independent oracle: ω² from the public dispersion.omega2, bisection in ε
# ----------------------------------------------------------------------------------------


def _stable_fn(model, branch, *, kgrid, direction, **kw):
    """stable(ε): every k of the grid has real ω² ≥ 0 on the chosen branch (None: all)."""
    def stable(e):
        w = dispersion.omega2(kgrid, model=model, eps=float(e), direction=direction, **kw)
        w = np.asarray(w.values)
        # "stable" is relative to the scale of D at each k (the documented tolerance)
        scale = (np.max(np.abs(w), axis=-1) if model == "full" else np.abs(w)) + 1e-300
        if model == "full":
            w = w[:, branch] if branch is not None else w
            scale = scale if branch is not None else scale[:, None]
        bad = (np.real(w) < -1e-10 * scale) | (np.abs(np.imag(w)) > 1e-10 * scale)
        return not bool(bad.any())
    return stable


def _bisect_lower(stable, hi=1.0, n_scan=101, tol=1e-10):
    """Smallest stable ε on [0, hi]: first stable point of a scan, then bisection."""
    grid = np.linspace(0.0, hi, n_scan)
    states = [stable(e) for e in grid]
    if states[0]:
        return 0.0
    i = next(j for j, s in enumerate(states) if s)
    lo, up = grid[i - 1], grid[i]
    while up - lo > tol:
        mid = 0.5 * (lo + up)
        lo, up = (lo, mid) if stable(mid) else (mid, up)
    return up


def _bisect_upper(stable, lo, hi, tol=1e-10):
    """End of the stable run starting at lo (stable(lo) true, stable(hi) false)."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


CASES = [  # kernel, lattice, model, h/Δp, direction, local_R
    ("cubic_spline", "square", "paper", 1.3, 0.0, False),
    ("cubic_spline", "square", "longitudinal", 1.5, np.pi / 4, False),
    ("quintic", "hexagonal", "paper", 1.0, 0.0, False),
    ("wendland_c2", "chain", "full", 1.3, 0.0, True),
    ("cubic_spline", "square", "full", 1.3, 0.0, False),
    ("gaussian", "square", "longitudinal", 1.2, 0.3, False),
    ("cubic_spline", "cubic", "paper", 1.3, [1.0, 0.0, 0.0], False),
]


@pytest.mark.parametrize("kernel, lattice, model, h, direction, local_R", CASES)
def test_closed_form_equals_bisection(kernel, lattice, model, h, direction, local_R):
    K = 40
    lat = dispersion.get_lattice(lattice)
    khat = dispersion.direction_vector(direction, lat.dim)[0]
    # the search's k grid: j/K of the zone boundary and the k -> 0 level S0
    kgrid = brillouin_kmax(lattice, khat)[0] * np.r_[S0, np.arange(1, K + 1) / K]
    kw = dict(kernel=kernel, lattice=lattice, h_over_dp=h, n=4, rho_ratio=0.95)
    ds = critical_eps(model=model, direction=direction, local_R=local_R, k_points=K,
                      refine_iters=0, **kw)
    branch = None
    if model == "full":                              # the stiffest branch (the last)
        branch = ds.sizes["branch"] - 1
        ours = float(ds.eps_crit_branch.isel(branch=branch))
    else:
        ours = float(ds.eps_crit)
    stable = _stable_fn(model, branch, kgrid=kgrid, direction=direction, local_R=local_R,
                        **kw)
    ref = _bisect_lower(stable)
    assert abs(ours - ref) < 1e-6, (ours, ref)


def test_stable_window_upper_end_equals_bisection():
    # the chain with R from the local pressure: κ = −εB softens long waves, so the
    # stable window is bounded above.
    K = 40
    kw = dict(kernel="cubic_spline", lattice="chain", h_over_dp=1.3, n=4, rho_ratio=0.95)
    ds = critical_eps(model="full", direction=0.0, k_points=K, refine_iters=0, **kw)
    lo, up = float(ds.eps_crit), float(ds.eps_max)
    assert np.isfinite(up) and up > lo
    stable = _stable_fn("full", None, kgrid=np.pi * np.r_[S0, np.arange(1, K + 1) / K],
                        direction=0.0,
                        local_R=True, **kw)
    assert abs(up - _bisect_upper(stable, lo + 1e-6, 100 * up)) < 1e-6 * max(1, up)


def test_refinement_matches_a_fine_grid():
    # h/Δp = 1.5: the critical k lies inside the zone (≈ 2.78), between grid points.
    kw = dict(model="paper", direction=0.0, h_over_dp=1.5)
    coarse = critical_eps(k_points=16, refine_iters=0, **kw)
    refined = critical_eps(k_points=16, **kw)              # default refine_iters
    fine = critical_eps(k_points=4000, refine_iters=0, **kw)
    assert float(refined.eps_crit) >= float(coarse.eps_crit)
    assert abs(float(refined.eps_crit) - float(fine.eps_crit)) < 1e-6
    assert abs(float(refined.k_crit) - float(fine.k_crit)) < 2e-3


def test_brillouin_zone_boundaries():
    assert np.allclose(brillouin_kmax("square", [[1.0, 0.0]]), np.pi)
    assert np.allclose(brillouin_kmax("square", [[1.0, 1.0]] / np.sqrt(2)), np.pi * np.sqrt(2))
    # hexagonal zone: K corner along a bond (4π/3), M edge centre at 30° (2π/√3)
    assert np.allclose(brillouin_kmax("hexagonal", [[1.0, 0.0]]), 4 * np.pi / 3)
    u = [[np.cos(np.pi / 6), np.sin(np.pi / 6)]]
    assert np.allclose(brillouin_kmax("hexagonal", u), 2 * np.pi / np.sqrt(3))
    assert np.allclose(brillouin_kmax("chain", [[1.0]]), np.pi)


# ----------------------------------------------------------------------------------------
# the paper's statements of section 3 (n = 4, ρ̄ = 0.95ρ₀, γ = 7, cubic spline)
# ----------------------------------------------------------------------------------------
P = limits.PAPER_STATEMENTS


def _paper_x(h, n=4, model="paper", **kw):
    return critical_eps(model=model, direction=0.0, h_over_dp=h, n=n, rho_ratio=0.95, **kw)


def test_paper_eps_crit_h13_reproduces():
    # paper: "approximately 0.19" (x axis).  The printed model (3.12) gives 0.1907.
    ds = _paper_x(1.3)
    assert abs(float(ds.eps_crit) - P["eps_crit_h1.3_n4_rho0.95"]) < 0.005
    assert abs(float(ds.k_crit) - np.pi) < 1e-6       # at the zone boundary


def test_paper_eps_crit_h15_does_not_reproduce():
    # paper: "the critical ε = 0.10" at h/Δp = 1.5.  (3.12) as printed gives 0.0744 at
    # k ≈ 2.78 (not at π); the paper's figure 4 only tried ε = 0.10, 0.125, 0.15 and found
    # them stable, which 0.0744 < 0.10 is consistent with.  Checked against bisection on a
    # fine k grid with the public ω².
    ds = _paper_x(1.5, k_points=200, refine_iters=0)
    ours = float(ds.eps_crit)
    kg = np.pi * np.r_[S0, np.arange(1, 201) / 200]
    ref = _bisect_lower(_stable_fn("paper", None, kgrid=kg, direction=0.0, h_over_dp=1.5,
                                   n=4, rho_ratio=0.95))
    assert abs(ours - ref) < 1e-6
    assert ours < P["eps_crit_h1.5_n4_rho0.95"] - 0.02
    assert int(_paper_x(1.5, eps=0.10).stable) == 1


@pytest.mark.parametrize("model", ["paper", "longitudinal"])
def test_h1_just_unstable_at_eps02(model):
    ds = _paper_x(1.0, model=model, eps=0.2)
    assert 0.2 < float(ds.eps_crit) < 0.23          # "just unstable"
    assert int(ds.stable) == 0
    assert float(ds.growth_max) < 0.35 * float(ds.growth_max_eps0)   # much reduced


def test_n2_unstable_at_eps02_near_pi():
    ds = _paper_x(1.3, n=2, eps=0.2)
    assert int(ds.stable) == 0
    ratio = float(ds.eps_crit) / float(_paper_x(1.3).eps_crit)
    assert 1.4 < ratio < 2.2                        # paper: "approximately twice"
    k_u = float(np.linalg.norm(ds.kvec_unstable_branch.isel(branch=0).values))
    assert abs(k_u - np.pi) < 0.3                   # "instability appearing for k close to π"


def test_short_wavelength_3_17_exact():
    # (3.16)-(3.17) at h = Δp, k = π, x axis: our lattice sum equals the exact closed form
    # (5.7157/(2F(n))) to rounding; the paper's rounded 0.22 follows.
    ds = _paper_x(1.0)
    assert abs(float(ds.eps_crit) - float(limits.eps_short_2d(4))) < 1e-12
    assert abs(float(ds.eps_crit) - P["eps_2d_h1.0_n4_short"]) < 0.005


def _eps_1d_k_pi(h, n=4):
    """Independent hand formula for the chain at k = π (only nearest neighbours count):
    ε = W''(1) / (n W'(1)²/W(1) + W''(1)), from the kernel's sympy expression."""
    ker = dispersion.get_kernel("cubic_spline")
    q = dispersion.q
    w = ker.shape(1)
    x = 1.0 / h
    vals = [float(sp.diff(w, q, i).subs(q, x)) for i in range(3)]
    # piecewise shapes: sympy gives the value of the branch that holds at q
    return vals[2] / (n * vals[1] ** 2 / vals[0] + vals[2])


@pytest.mark.parametrize("h, paper, reproduces", [(1.0, 0.14, True), (1.3, 0.11, False),
                                                  (1.5, 0.06, False)])
def test_1d_chain_values(h, paper, reproduces):
    ds = critical_eps(lattice="chain", model="paper", h_over_dp=h, rho_ratio=0.95)
    ours = float(ds.eps_crit)
    # at k = π our lattice sum equals the hand formula from the kernel's derivatives
    w = dispersion.omega2(np.pi, lattice="chain", model="paper", h_over_dp=h, eps=[0, 1],
                          rho_ratio=0.95).values
    assert abs(max(-w[0] / (w[1] - w[0]), 0.0) - max(_eps_1d_k_pi(h), 0.0)) < 1e-9
    assert ours >= max(_eps_1d_k_pi(h), 0.0) - 1e-12
    if reproduces:
        assert abs(ours - float(limits.eps_1d(4))) < 1e-9 and abs(ours - paper) < 0.005
    else:
        assert abs(ours - paper) > 0.04             # the paper's value is not reproduced


# ----------------------------------------------------------------------------------------
# branches, models, outputs
# ----------------------------------------------------------------------------------------
def test_transverse_branch_never_stabilised_under_tension():
    ds = critical_eps(model="full", direction=0.0, h_over_dp=1.3, eps=0.2)
    assert np.isinf(float(ds.eps_crit_branch.isel(branch=0)))
    assert np.isinf(float(ds.eps_crit))
    assert float(ds.growth_max_branch.isel(branch=0)) > 0
    kv = ds.kvec_unstable_branch.isel(branch=0).values
    assert np.all(np.isfinite(kv))
    # the stiffest branch along x is the longitudinal one, polarisation x̂
    assert np.allclose(ds.polarisation_branch.isel(branch=1).values, [1, 0, 0], atol=1e-9)
    assert abs(float(ds.longitudinal_fraction_branch.isel(branch=1)) - 1) < 1e-9


def test_full_frozen_along_x_equals_longitudinal():
    h = np.array([1.2, 1.3, 1.4])
    a = critical_eps(model="full", local_R=False, direction=0.0, h_over_dp=h)
    b = critical_eps(model="longitudinal", direction=0.0, h_over_dp=h)
    assert np.allclose(a.eps_crit_branch.isel(branch=1), b.eps_crit, atol=1e-9)


def test_positive_pressure_needs_no_eps():
    ds = critical_eps(model=["paper", "full"], rho_ratio=1.02, h_over_dp=1.3, k_points=16)
    assert np.all(ds.eps_crit.values == 0)


def test_map_dims_and_attrs():
    ds = critical_eps(kernel=["cubic_spline", "quintic"], model=["paper", "full"],
                      h_over_dp=[1.3, 1.5], n=[3.0, 4.0], k_points=8, n_directions=2,
                      refine_iters=5)
    assert ds.eps_crit.dims == ("kernel", "model", "h_over_dp", "n")
    assert ds.attrs["version"] == dispersion.__version__
    assert ds.stable.dtype == np.int8
    assert set(ds.attrs) >= {"k_points", "n_directions", "local_R", "rho_ratio"}
    # a parameter point equals a single call (chunking cannot change results)
    one = critical_eps(kernel="quintic", model="paper", h_over_dp=1.5, n=3.0, k_points=8,
                       n_directions=2, refine_iters=5)
    sel = ds.sel(kernel="quintic", model="paper", h_over_dp=1.5, n=3.0)
    assert float(sel.eps_crit) == float(one.eps_crit)


def test_cs2_error_matches_long_wavelength_limit_form():
    """The reported long-wavelength sound-speed error of the artificial pressure equals
    (3.25)'s R ρ̄ e^{nΔp²/h²}/((n+1)² c_s²) for the Gaussian kernel where the lattice sum
    approaches the integral (h = 3Δp; W^{n+1} is negligible at the 3h truncation):
    to 1e-3 relative."""
    from dispersion import limits
    ds = critical_eps(kernel="gaussian", model="paper", h_over_dp=3.0, n=4, rho_ratio=0.95,
                      eps=[0.1, 0.2], direction=0.0, k_points=8, refine_iters=0)
    ref = limits.long_wavelength_cs_error(h_over_dp=3.0, n=4, eps=np.array([0.1, 0.2]),
                                          rho_ratio=0.95)
    np.testing.assert_allclose(ds.cs2_error_ap.values.ravel(), ref, rtol=1e-3)


# ----------------------------------------------------------------------------------------
# validation: fails before any work, naming the bad value
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    ({"h_over_dp": []}, "h_over_dp is empty"),
    ({"eps": -0.1}, "eps must be >= 0"),
    ({"kernel": "spline9"}, "unknown kernel 'spline9'"),
    ({"lattice": "triangular"}, "unknown lattice 'triangular'"),
    ({"model": ["paper", "fancy"]}, "unknown model 'fancy'"),
    ({"k_points": 1}, "k_points"),
    ({"n": [4.0, -1.0]}, "n must be >= 0"),
    ({"h_over_dp": 0.4}, r"h_over_dp=.*0\.4.* is too small"),
])
def test_bad_input_fails_before_work(monkeypatch, kw, match):
    def boom(*a, **k):
        raise AssertionError("work started")
    monkeypatch.setattr(critical, "_block", boom)
    with pytest.raises(ValueError, match=match):
        critical_eps(**kw)


def test_wedge_scan_refines_the_angle():
    # paper model, h/Δp = 1.6: the critical direction is inside the wedge (≈ 21°)
    scan = critical_eps(model="paper", h_over_dp=1.6, n_directions=4)
    dense = critical_eps(model="paper", h_over_dp=1.6, direction=np.linspace(0, np.pi / 4, 61))
    best = float(dense.eps_crit.max())
    assert float(scan.eps_crit) >= best - 1e-9
    assert float(scan.eps_crit) - best < 1e-4
    assert 0.0 < float(scan.direction_crit) < np.pi / 4
