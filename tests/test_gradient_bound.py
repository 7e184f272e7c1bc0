"""The bound L ≥ ‖∂D/∂k‖₂ behind the whole-zone search's grid guarantee.

:func:`dispersion.k_derivatives.gradient_bound` bounds the k-derivative of every lattice sum
by absolute sums over the offsets (a proof, see its docstring).  Checked here against
the engine's own D(k) (the public ``dynamical_matrix``): the largest chord slope
‖D(k) − D(k′)‖₂ / |k − k′| over a dense sample of the zone — along the radial lines, and
across directions at fixed |k| — never exceeds L, for 2D and 3D lattices, three kernels,
R frozen (symmetric D) and local (non-symmetric), at several ε.  A slope above the bound
would disprove it.  The bound is loose by the cancellations it ignores: the worst slope
found is 4.7–13.5 % of it in these cases (asserted ≥ 4 %, so that a bound inflated by an error
is caught too).
"""
import numpy as np
import pytest

import dispersion
from dispersion.api import coefficients

CASES = [
    dict(kernel="cubic_spline", lattice="square", h_over_dp=1.3, rho_ratio=0.95, n=4.0,
         local_R=False),
    dict(kernel="wendland_c2", lattice="hexagonal", h_over_dp=1.5, rho_ratio=0.9, n=3.0,
         local_R=True),
    dict(kernel="quintic", lattice="square", h_over_dp=1.0, rho_ratio=0.98, n=6.0,
         local_R=True),
    dict(kernel="cubic_spline", lattice="fcc", h_over_dp=1.2, rho_ratio=0.93, n=4.0,
         local_R=False),
]
EPS = [0.0, 0.3, 2.0]


def _directions(dim, count):
    if dim == 2:
        return np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    rng = np.random.default_rng(3)
    v = rng.standard_normal((count, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def _khat(dim, dirs):
    return np.stack([np.cos(dirs), np.sin(dirs)], -1) if dim == 2 else dirs


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c['kernel']}-{c['lattice']}")
def test_no_chord_of_D_is_steeper_than_the_bound(case):
    lat = dispersion.get_lattice(case["lattice"])
    kw = {k: v for k, v in case.items()}
    k = np.linspace(1e-3, 2.2 * np.pi, 700)                 # beyond the zone edge: any k
    dirs = _directions(lat.dim, 48 if lat.dim == 2 else 40)
    D = dispersion.dynamical_matrix(k, direction=dirs, eps=EPS, **kw)
    D = D.transpose("direction", "k", "eps", ...).values.reshape(len(dirs), len(k), len(EPS),
                                                                lat.dim, lat.dim)
    st = dispersion.prepare(k[:1], eps=EPS, direction=dirs[0], **kw)
    L = st.model.gradient_bound(st.tables, st.offsets, coefficients(st, kw["local_R"]),
                                kw["local_R"]).reshape(len(EPS))
    P = _khat(lat.dim, dirs)[:, None, :] * k[None, :, None]                 # (ndir, nk, d)
    worst = np.zeros(len(EPS))
    for ax in (0, 1):                                      # radial chords, then across
        dD = np.diff(D, axis=ax)
        dk = np.linalg.norm(np.diff(P, axis=ax), axis=-1)[..., None]
        slope = np.linalg.norm(dD, ord=2, axis=(-2, -1)) / dk
        worst = np.maximum(worst, slope.reshape(-1, len(EPS)).max(axis=0))
    print("worst slope / L:", np.round(worst / L, 3))
    assert np.all(worst <= L * (1 + 1e-12)), (worst, L)
    assert np.all(worst >= 0.04 * L), (worst / L)          # a bound that says something


def test_the_bound_refuses_what_it_does_not_cover():
    st = dispersion.prepare([1.0], eps=[0.2], xsph=0.5)
    with pytest.raises(ValueError, match="XSPH"):
        st.model.gradient_bound(st.tables, st.offsets, coefficients(st, False), False)


def _setup(case, eps, k0=1.0, direction=None):
    lat = dispersion.get_lattice(case["lattice"])
    d = direction if direction is not None else (0.0 if lat.dim == 2 else [1.0, 0.0, 0.0])
    st = dispersion.prepare([k0], eps=eps, direction=d, **case)
    return lat, st, coefficients(st, case["local_R"])


def _D(case, kvec, eps):
    """The public D(k) at wavevectors (K, d): (K, ne, d, d)."""
    lat = dispersion.get_lattice(case["lattice"])
    k = np.linalg.norm(kvec, axis=1)
    out = []
    for kk, kv in zip(k, kvec):
        dr = np.arctan2(kv[1], kv[0]) if lat.dim == 2 else kv / kk
        D = dispersion.dynamical_matrix([kk], direction=dr, eps=eps, **case)
        out.append(D.transpose("k", "eps", ...).values.reshape(len(eps), lat.dim,
                                                                         lat.dim))
    return np.array(out)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c['kernel']}-{c['lattice']}")
def test_the_exact_k_derivative_equals_central_differences_of_D(case):
    """∂D/∂k_j from the derivative lattice sums against (D(k + δe_j) − D(k − δe_j))/2δ of
    the public dynamical_matrix, δ = 1e-5 (error ≈ δ²‖∂³D‖ ≈ 1e-9), at 6 random k."""
    lat, st, c = _setup(case, EPS)
    rng = np.random.default_rng(7)
    kv = rng.uniform(-3.0, 3.0, size=(6, lat.dim))
    G = st.model.gradient_at(st.tables, st.offsets, kv, c, case["local_R"])
    G = G.reshape(len(kv), len(EPS), lat.dim, lat.dim, lat.dim)          # (K, ne, j, x, y)
    d = 1e-5
    for jx in range(lat.dim):
        e = np.zeros(lat.dim)
        e[jx] = d
        fd = (_D(case, kv + e, EPS) - _D(case, kv - e, EPS)) / (2 * d)
        scale = np.abs(fd).max()
        np.testing.assert_allclose(G[:, :, jx], fd, rtol=0, atol=1e-7 * scale)


@pytest.mark.parametrize("case", CASES[:2] + CASES[3:], ids=lambda c: c["lattice"])
def test_eigenvalues_fall_no_faster_than_the_taylor_bound(case):
    """For symmetric D (R frozen) Weyl + Taylor: λ_min(D(k)) ≥ λ_min(D(k_i)) − G_iρ − ½Hρ²
    with ρ = |k − k_i|, G_i = (Σ_j ‖∂_jD(k_i)‖²)^½ — checked on 300 random pairs up to ρ =
    0.15/Δp (a grid cell is ≈ 0.07); and H is never exceeded by second differences."""
    case = dict(case, local_R=False)
    lat, st, c = _setup(case, EPS)
    H = st.model.gradient_bound(st.tables, st.offsets, c, False, order=2).reshape(len(EPS))
    rng = np.random.default_rng(11)
    ki = rng.uniform(-3.0, 3.0, size=(300, lat.dim))
    du = rng.standard_normal((300, lat.dim))
    du /= np.linalg.norm(du, axis=1)[:, None]
    rho = rng.uniform(0.0, 0.15, size=300)
    k = ki + rho[:, None] * du
    G = st.model.gradient_at(st.tables, st.offsets, ki, c, False)
    G = G.reshape(len(ki), len(EPS), lat.dim, lat.dim, lat.dim)
    Gi = np.sqrt((np.linalg.norm(G, ord=2, axis=(-2, -1)) ** 2).sum(axis=-1))   # (K, ne)
    lam_i = np.linalg.eigvalsh(_D(case, ki, EPS))[..., 0]
    lam = np.linalg.eigvalsh(_D(case, k, EPS))[..., 0]
    lower = lam_i - Gi * rho[:, None] - 0.5 * H[None] * rho[:, None] ** 2
    assert np.all(lam >= lower - 1e-12), float((lower - lam).max())
    # second differences along random lines never exceed H
    dd = 0.05
    sec = (_D(case, ki + dd * du, EPS) - 2 * _D(case, ki, EPS) + _D(case, ki - dd * du, EPS))
    curv = np.linalg.norm(sec, ord=2, axis=(-2, -1)).max(axis=0) / dd**2
    assert np.all(curv <= H), (curv, H)
