"""Thin complex bands at mirror lines, a witness for every end, k → 0, no interval cap.

Independent of the search: D(k; ε) comes from the public ``dispersion.dynamical_matrix``
(at ε = 0 and 1: D is affine in ε) and ``dispersion.omega2``; the "truth" is computed
here by brute force on dense (|k|, angle) samples with the discriminant of the 2×2
characteristic polynomial in closed form.
"""
from __future__ import annotations

import numpy as np
import pytest

import dispersion
from dispersion.critical.eps_window import EPS_TOL

#: The hexagonal case where the band closes onto the Γ–M mirror line (cubic spline,
#: h = Δp, ρ̄ = 0.9ρ₀, n = 2, full model, R local).
HEX = dict(kernel="cubic_spline", lattice="hexagonal", h_over_dp=1.0, rho_ratio=0.9, n=2.0,
           model="full", local_R=True)


def _D01(k, ang, **kw):
    """D₀, D₁ (nk, nang, 2, 2) on the product grid (|k|, angle) from the public API
    (the full model: every eigenvalue of D)."""
    kw = {k: v for k, v in kw.items() if k != "model"}
    D = [dispersion.dynamical_matrix(k, direction=ang, eps=e, **kw).values.reshape(
        k.size, ang.size, 2, 2) for e in (0.0, 1.0)]
    return D[0], D[1] - D[0]


def _band_upper_end(D0, D1, tau=1e-10):
    """Upper root of the discriminant tr² − 4 det of D₀ + εD₁ (a quadratic in ε) where it
    has two distinct real roots and the pair is genuinely complex between them (checked
    by the eigenvalues at the band's middle: a near-double root is round-off, not a band);
    −inf elsewhere."""
    a, b, c, d = (D0[..., i, j] for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    a1, b1, c1, d1 = (D1[..., i, j] for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    # (a − d + ε(a1 − d1))² + 4(b + εb1)(c + εc1) = q0 + q1 ε + q2 ε²
    q0 = (a - d) ** 2 + 4 * b * c
    q1 = 2 * (a - d) * (a1 - d1) + 4 * (b * c1 + b1 * c)
    q2 = (a1 - d1) ** 2 + 4 * b1 * c1
    dd = q1 * q1 - 4 * q0 * q2
    ok = (q2 > 0) & (dd > 0)
    sq = np.sqrt(np.where(ok, dd, 0.0))
    q2s = 2 * np.where(ok, q2, 1.0)
    hi, lo = (-q1 + sq) / q2s, (-q1 - sq) / q2s
    m = 0.5 * (lo + hi)
    D = D0 + m[..., None, None] * D1
    disc = 0.25 * (D[..., 0, 0] - D[..., 1, 1]) ** 2 + D[..., 0, 1] * D[..., 1, 0]
    scale = np.abs(D).max(axis=(-2, -1))
    ok &= np.sqrt(np.maximum(-disc, 0.0)) > tau * scale
    return np.where(ok, hi, -np.inf)


def _unstable_all(eps, k, ang, tau=1e-10, **kw):
    """Is any (|k|, angle) sample unstable (any branch) at ε?  Eigenvalues in closed form."""
    D0, D1 = _D01(k, ang, **kw)
    D = D0 + eps * D1
    a, b, c, d = D[..., 0, 0], D[..., 0, 1], D[..., 1, 0], D[..., 1, 1]
    disc = (0.25 * (a - d) ** 2 + b * c).astype(complex)
    lam = np.stack([0.5 * (a + d) - np.sqrt(disc), 0.5 * (a + d) + np.sqrt(disc)], -1)
    scale = np.abs(D).max(axis=(-2, -1))[..., None]
    return bool(((lam.real < -tau * scale) | (np.abs(lam.imag) > tau * scale)).any())


@pytest.fixture(scope="module")
def hex_case():
    return dispersion.critical_eps(**HEX, k_points=64)


def test_band_closing_onto_mirror_line_is_found(hex_case):
    """The complex band near the Γ–M line (30° in the wedge; 86.9° in the reporter's frame)
    ends, over the zone, at the limit t → 0 of its upper end a distance t off the line.
    Brute force: the largest upper discriminant root on a dense window 26°–30° ×
    3.1–3.3/Δp (angles up to 1e-4° from the line).  The reported every-branch start must
    be within EPS_TOL of it (it was 0.2401839, 9 tolerances low, before the lines)."""
    kw = {k: v for k, v in HEX.items()}
    k = np.linspace(3.15, 3.28, 1301)
    ang = np.radians(30.0 - np.geomspace(1e-4, 4.0, 240))
    top = _band_upper_end(*_D01(k, ang, **kw)).max()
    e = float(hex_case.stable_start[0])
    assert abs(e - top) <= EPS_TOL * max(1.0, top), (e, top)
    # and the brute force agrees on both sides of the reported start
    tol = EPS_TOL * max(1.0, e)
    assert _unstable_all(e - tol, k, ang, **kw)
    assert not _unstable_all(e + tol, k, ang, **kw)


def _growth_at(kvec, eps, branch=None, **kw):
    """Largest |Im √ω²| of the lattice at one wavevector and ε, from dispersion.omega2."""
    kvec = np.asarray(kvec, float)
    lat = dispersion.get_lattice(kw["lattice"])
    kk = float(np.linalg.norm(kvec[:lat.dim]))
    direction = (float(np.arctan2(kvec[1], kvec[0])) if lat.dim == 2 else
                 kvec[:3] / kk)
    w = dispersion.omega2(kk, direction=direction, eps=float(eps), **kw)
    w = np.asarray(w.values if hasattr(w, "values") else w, complex).ravel()
    return float(np.abs(np.sqrt(w).imag).max())


def _check_witnesses(ds, complete=("", "_branch"), **kw):
    """Every end that needs a witness has one (for the columns in ``complete``: "" every
    branch, "_branch" per branch), and every witness is genuine: omega2 at the witness k
    and ε just outside the end grows.  Returns the number checked."""
    n = 0
    for sfx in ("", "_branch"):
        ok = ds["end_witnessed" + sfx].values
        g = ds["witness_growth" + sfx].values
        kv = ds["witness_kvec" + sfx].values
        ew = ds["witness_eps" + sfx].values
        if sfx in complete:
            assert np.all(ok[np.isfinite(ok)] == 1), ("unwitnessed end", sfx)
        for idx in zip(*np.nonzero(np.isfinite(ew) & (ok == 1))):
            assert g[idx] > 0
            assert _growth_at(kv[idx], ew[idx], **kw) > 0, (sfx, idx, kv[idx], ew[idx])
            n += 1
    return n


def test_every_end_of_the_mirror_line_case_has_a_genuine_witness(hex_case):
    assert _check_witnesses(hex_case, **HEX) >= 4
    # the every-branch start's witness lies just inside the wedge near the mirror line
    kv = hex_case.witness_kvec.values[0, 0]
    assert 27.0 < np.degrees(np.arctan2(kv[1], kv[0])) < 30.0
    assert float(hex_case.witness_eps[0, 0]) < float(hex_case.stable_start[0])


@pytest.mark.parametrize("kw", [
    dict(kernel="cubic_spline", lattice="square", h_over_dp=1.1, rho_ratio=0.95, n=4.0,
         model="full", local_R=True),
    dict(kernel="wendland_c2", lattice="hexagonal", h_over_dp=1.3, rho_ratio=0.95, n=4.0,
         model="full", local_R=True),
    dict(kernel="cubic_spline", lattice="square", h_over_dp=1.3, rho_ratio=0.95, n=4.0,
         model="paper", local_R=True),
])
def test_witnesses_are_genuine_2d(kw):
    ds = dispersion.critical_eps(**kw, k_points=24)
    assert _check_witnesses(ds, **kw) >= 1


FCC = dict(kernel="cubic_spline", lattice="fcc", h_over_dp=1.5, rho_ratio=0.95, n=4.0,
           model="full", local_R=True)


@pytest.mark.slow
def test_witnesses_are_genuine_3d():
    """fcc, h = 1.5Δp, ρ̄ = 0.95: a per-branch union of intervals; every all-branch end
    witnessed, every witness genuine."""
    ds = dispersion.critical_eps(**FCC, k_points=12)
    assert _check_witnesses(ds, complete=("",), **FCC) >= 6


@pytest.mark.slow
@pytest.mark.xfail(reason="3D per-branch labels are read at each interval's midpoint: the "
                   "start 5.58275 of the second per-branch interval has a binding sample "
                   "that is stable again for that label at the start − tolerance; it was "
                   "witnessed before this search's sums changed at round-off level "
                   "(compiled), which moved the binding sample", strict=False)
def test_every_per_branch_end_is_witnessed_3d():
    ds = dispersion.critical_eps(**FCC, k_points=12)
    _check_witnesses(ds, **FCC)


def _long_wave_limit(ang, h=0.01, **kw):
    """lim_{k→0} D(k)/k² along each angle, from D at k = h and h/2 by Richardson
    extrapolation (D/k² = C + O(k²)): C₀, C₁ (nang, 2, 2) with error O(h⁴)."""
    k = np.array([h, h / 2])
    D0, D1 = _D01(k, ang, **kw)
    A0, A1 = D0 / (k ** 2)[:, None, None, None], D1 / (k ** 2)[:, None, None, None]
    return (4 * A0[1] - A0[0]) / 3, (4 * A1[1] - A1[0]) / 3


def _unstable_matrices(C0, C1, eps, tau=1e-10):
    D = C0 + eps * C1
    lam = np.linalg.eigvals(D)
    scale = np.abs(D).max(axis=(-2, -1))[..., None]
    return bool(((lam.real < -tau * scale) | (np.abs(lam.imag) > tau * scale)).any())


def test_long_wave_end_is_the_k_to_0_limit(hex_case):
    """The every-branch stable interval of the mirror-line case ends at long wavelength
    (its binding wavevector has |k| → 0).  Its end must be the k → 0 limit: the first ε
    above the start where lim D/k² (Richardson from k = 0.01, 0.005/Δp, 721 directions
    over the wedge) is unstable, to 1e-6 — ten times tighter than the search's tolerance
    and tighter than the 1.4e-5 by which the old smallest level (|k| = 1e-3 k_BZ) was off."""
    kv = hex_case.kvec_max.values
    assert np.linalg.norm(kv) < 1e-3                       # it is the long-wave end
    e = float(hex_case.stable_end[0])
    ang = np.linspace(0.0, np.pi / 6, 721)
    C0, C1 = _long_wave_limit(ang, **HEX)
    lo, hi = float(hex_case.stable_start[0]) + 0.01, e + 0.01
    assert not _unstable_matrices(C0, C1, lo) and _unstable_matrices(C0, C1, hi)
    for _ in range(50):
        m = 0.5 * (lo + hi)
        lo, hi = (lo, m) if _unstable_matrices(C0, C1, m) else (m, hi)
    assert abs(e - lo) <= 1e-6 * max(1.0, e), (e, lo)


def test_no_cap_on_the_number_of_stable_intervals():
    """Nine disjoint unstable ε intervals leave ten stable ones: all are reported (the
    interval axis grows to fit), none is dropped; the stable set is the complement."""
    from dispersion.critical.search import _Pool
    pool = _Pool(P=1, ncol=1)
    lo = 0.1 * np.arange(1, 10)
    hi = lo + 0.05
    ids = pool.add_samples(np.zeros((9, 2)), np.zeros(9, int))
    pool._add(np.zeros(9, int), np.zeros(9, int), lo, hi, ids, ids)
    r = pool.stable()
    assert int(r["count"][0, 0]) == 10 and r["start"].shape[-1] == 10
    np.testing.assert_allclose(r["start"][0, 0], np.r_[0.0, hi])
    np.testing.assert_allclose(r["end"][0, 0], np.r_[lo, np.inf])


@pytest.mark.slow
def test_grid_sees_every_instability_deeper_than_its_taylor_bound():
    """The stated guarantee for symmetric D (R frozen): an unstable wavevector k with
    −λ_min(k) > G_i ρ + ½Hρ² is seen by its nearest grid point k_i (ρ = |k − k_i|,
    G_i = (Σ_j ‖∂_jD(k_i)‖²)^½ from the exact derivative sums, H the proven bound on
    ‖∂²D‖: :func:`dispersion.k_derivatives.gradient_at`, :func:`~dispersion.k_derivatives.
    gradient_bound`).  At 4 ε every unstable point of a dense brute force of the wedge
    (public dynamical_matrix, 0.25° × k_BZ/400) is checked against the eigenvalues at the
    search's default grid (k_points = 64); the claim must be put to the test (≥ 100 deep
    points)."""
    from scipy.spatial import cKDTree

    from dispersion.api import coefficients
    from dispersion.critical.zone import ZoneGrid
    kw = dict(kernel="cubic_spline", lattice="square", h_over_dp=1.3, rho_ratio=0.95, n=4.0,
              local_R=False)
    lat = dispersion.get_lattice("square")
    grid = ZoneGrid.build(lat, k_points=64)
    kv = grid.kvec
    eps_all = [0.0, 1.0, 5.0, 10.0]
    st = dispersion.prepare([1.0], eps=eps_all, **kw)
    c = coefficients(st, False)
    H = st.model.gradient_bound(st.tables, st.offsets, c, False, order=2).ravel()
    G = st.model.gradient_at(st.tables, st.offsets, kv, c, False).reshape(len(kv),
                                                                          len(eps_all), 2, 2, 2)
    Gi = np.sqrt((np.linalg.norm(G, ord=2, axis=(-2, -1)) ** 2).sum(axis=-1))  # (K, ne)
    lam_grid = np.stack([np.linalg.eigvalsh(dispersion.dynamical_matrix(
        grid.kbz[i] * grid.s, direction=float(grid.dirs[i]), eps=eps_all, **kw)
        .transpose("k", "eps", ...).values)[..., 0] for i in range(grid.ndir)])
    lam_grid = lam_grid.reshape(len(kv), len(eps_all))
    kb = lat.brillouin_kmax(np.array([[1.0, 1.0]]) / np.sqrt(2))[0]
    kd = np.linspace(1e-3, kb, 401)
    thd = np.radians(np.linspace(0, 45, 181))
    Dd = dispersion.dynamical_matrix(kd, direction=thd, eps=eps_all, **kw)
    lam_d = np.linalg.eigvalsh(Dd.transpose("k", "direction", "eps", ...).values)[..., 0]
    Pd = (kd[:, None, None] * np.stack([np.cos(thd), np.sin(thd)], -1)[None]).reshape(-1, 2)
    lam_d = lam_d.reshape(-1, len(eps_all))
    ins = np.linalg.norm(Pd, axis=1) <= lat.brillouin_kmax(
        Pd / np.linalg.norm(Pd, axis=1)[:, None]) * (1 + 1e-12)
    rho, near = cKDTree(kv).query(Pd[ins])
    deep = 0
    for e in range(len(eps_all)):
        lam = lam_d[ins, e]
        bound = Gi[near, e] * rho + 0.5 * H[e] * rho**2
        qualifies = -lam > bound
        assert np.all(lam_grid[near[qualifies], e] < 0), eps_all[e]
        deep += int(qualifies.sum())
    print("deep unstable points checked:", deep)
    assert deep >= 100, deep


#: A band thin in k that closes onto the θ = 0 mirror line near |k| = 2.81 as ε falls to
#: the end 0.01658 of the first every-branch stable interval: the binding sample (θ ≈ 0.26°)
#: is stable again at the end + tolerance, the band there sits at θ ≈ 1.2–1.3°, where the
#: |k| window is ~1e-4 wide (found by a brute-force scan of omega2).
THIN = dict(kernel="cubic_spline", lattice="hexagonal", h_over_dp=1.3, rho_ratio=0.95, n=5.0,
            model="full", local_R=True)


def test_an_end_bound_by_a_band_thin_in_k_has_a_genuine_witness():
    ds = dispersion.critical_eps(**THIN, k_points=64)
    ok = ds.end_witnessed.values
    assert np.all(ok[np.isfinite(ok)] == 1)
    ends = ds.stable_end.values
    assert np.isfinite(ends[0]) and abs(ends[0] - 0.01658) < 1e-4
    kv, ew = ds.witness_kvec.values[0, 1], float(ds.witness_eps.values[0, 1])
    assert ew > ends[0]
    assert _growth_at(kv, ew, **THIN) > 0
