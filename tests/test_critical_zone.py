"""The whole-zone critical-ε search against an independent brute force of the zone.

The brute force knows nothing of the search: for each ε it evaluates the public
``dispersion.dynamical_matrix`` on a dense (|k|, angle) grid covering the irreducible zone
(plus, for the thin complex bands, a denser window where they were first located), takes
the eigenvalues in closed form, labels them by the overlap |X·k̂|² of eigenvectors
computed in closed form (a pair whose overlaps differ by less than LABEL_MARGIN is
"mixed" and counts as transverse-like; a complex pair is unstable for both), and calls ε
unstable if a labelled eigenvalue has Re ω² < −τ max|D| or |Im ω²| > τ max|D|
(τ = 1e-10).

Asserted, for each case and each polarisation (and all branches together): every end e
of every reported stable interval is bracketed by the brute force — stable at
e ± 2 tol on the stable side and unstable on the other, tol = EPS_TOL·max(1, e) — and on
a scan of ε between the ends the brute force agrees with the reported set (which would
catch a missed or invented interval).  The hard cases: the reported h = 1.1Δp square
lattice at ρ̄ = 0.9, 0.95, 0.98 (a complex sheet at the X point), the hexagonal h = 1.3Δp,
ρ̄ = 0.95 case (a complex strip at |k| ≈ 2.81–2.86: the stable set is a union of two
intervals, the first 1.4e-3 wide), a near-degenerate crossing (square, h = 1.3Δp, R
frozen along 45°).
"""
from __future__ import annotations

import numpy as np
import pytest

import dispersion
from dispersion.critical.eps_window import EPS_TOL, LABEL_MARGIN

TAU = 1e-10
COLS = ("transverse", "longitudinal", "all")


def _zone_points(lattice, nk, nth, window=None):
    """Product grids (k, angles): |k| up to the largest zone-boundary distance over the
    irreducible wedge × the wedge's angles (points beyond the zone boundary are masked: the
    polarisation labels are not periodic in k), plus an optional dense window
    ((k_lo, k_hi, n_k), (deg_lo, deg_hi, n_th))."""
    lat = dispersion.get_lattice(lattice)
    th = np.linspace(lat.wedge[0], lat.wedge[1], nth)
    kb = lat.brillouin_kmax(np.stack([np.cos(th), np.sin(th)], -1)).max()
    grids = [(np.linspace(1e-3 * kb, kb, nk), th)]
    if window is not None:
        (k0, k1, nk2), (t0, t1, nt2) = window
        grids.append((np.linspace(k0, k1, nk2), np.radians(np.linspace(t0, t1, nt2))))
    return grids


def _unstable(eps, grids, col, chunk=64, **kw):
    """Brute force: is some (k, angle) point unstable for polarisation ``col`` at ε?"""
    for k, th in grids:
        for i in range(0, th.size, chunk):
            ang = th[i:i + chunk]
            D = dispersion.dynamical_matrix(k, direction=ang, eps=float(eps), **kw).values
            D = D.reshape(k.size, ang.size, 2, 2)
            lat = dispersion.get_lattice(kw["lattice"])
            kb = lat.brillouin_kmax(np.stack([np.cos(ang), np.sin(ang)], -1))
            zone = k[:, None] <= kb[None, :] * (1 + 1e-12)                 # (nk, nang)
            a, b, c, d = D[..., 0, 0], D[..., 0, 1], D[..., 1, 0], D[..., 1, 1]
            disc = (0.25 * (a - d) ** 2 + b * c).astype(complex)
            lam = np.stack([0.5 * (a + d) - np.sqrt(disc), 0.5 * (a + d) + np.sqrt(disc)], -1)
            scale = np.abs(D).max(axis=(-2, -1))[..., None]
            bad = ((lam.real < -TAU * scale) | (np.abs(lam.imag) > TAU * scale)) & zone[..., None]
            if col == "all":
                if bad.any():
                    return True
                continue
            # eigenvectors (b, λ − a) or (λ − d, c), whichever is larger; overlap with k̂
            kh = np.stack([np.cos(ang), np.sin(ang)], -1)[None, :, None, :]
            v1 = np.stack([np.broadcast_to(b[..., None], lam.shape), lam - a[..., None]], -1)
            v2 = np.stack([lam - d[..., None], np.broadcast_to(c[..., None], lam.shape)], -1)
            big1 = np.sum(np.abs(v1) ** 2, -1) >= np.sum(np.abs(v2) ** 2, -1)
            v = np.where(big1[..., None], v1, v2)
            ov = np.abs(np.sum(v * kh, -1)) ** 2 / np.maximum(np.sum(np.abs(v) ** 2, -1),
                                                               1e-300)
            iL = np.argmax(ov, -1)
            bad_L = np.take_along_axis(bad, iL[..., None], -1)[..., 0]
            bad_T = np.take_along_axis(bad, 1 - iL[..., None], -1)[..., 0]
            cplx = (np.abs(lam.imag) > TAU * scale).any(-1)
            mixed = (np.abs(ov[..., 0] - ov[..., 1]) < LABEL_MARGIN) & ~cplx
            if col == "longitudinal":
                hit = bad_L & ~mixed
            else:
                hit = bad_T | (bad_L & mixed)
            if hit.any():
                return True
    return False


def _windows_at(ds, grids):
    """The brute-force grids plus a dense window around every wavevector the search says
    binds an end (a thin band is resolved there): ±0.03/Δp in |k|, ±1.5° in angle."""
    out = list(grids)
    kv = np.concatenate([ds[v].values.reshape(-1, 3) for v in
                         ("kvec_start_branch", "kvec_end_branch", "kvec_crit", "kvec_max")])
    for v in kv:
        if not np.all(np.isfinite(v[:2])):
            continue
        k, th = float(np.hypot(v[0], v[1])), float(np.degrees(np.arctan2(v[1], v[0])))
        dk = max(0.01, 0.03 * k)
        out.append((np.linspace(max(k - dk, 1e-3), k + dk, 201),
                    np.radians(np.linspace(th - 2.0, th + 2.0, 161))))
    return out


def _check(ds, grids, *, n_scan=24, **kw):
    """Brute force at both sides of every reported end and on a scan between them."""
    grids = _windows_at(ds, grids)
    report = []
    for col in COLS:
        if col == "all":
            st, en = ds.stable_start.values, ds.stable_end.values
        else:
            st = ds.stable_start_branch.sel(branch=col).values
            en = ds.stable_end_branch.sel(branch=col).values
        ivs = [(a, b) for a, b in zip(st, en) if np.isfinite(a)]
        ends = sorted({float(x) for iv in ivs for x in iv if np.isfinite(x) and x > 0})

        def inside(e, ivs=ivs):
            return any(a <= e <= b for a, b in ivs)
        for e in ends:
            tol = 2 * EPS_TOL * max(1.0, e)
            for x in (e - tol, e + tol):
                if x < 0:
                    continue
                assert _unstable(x, grids, col, **kw) != inside(x), (col, e, x, ivs)
        # the scan: points not within 2 tol of an end
        hi = 1.5 * max([e for e in ends] + [0.3])
        for x in np.linspace(0, hi, n_scan):
            if any(abs(x - e) < 2 * EPS_TOL * max(1, e) for e in ends):
                continue
            assert _unstable(x, grids, col, **kw) != inside(x), (col, x, ivs)
        report.append((col, [(round(a, 5), round(b, 5)) for a, b in ivs]))
    return report


def test_hexagonal_union_of_two_intervals_fast():
    """Hexagonal, h = 1.3Δp, ρ̄ = 0.95, n = 4 (the reported case): every branch is stable on
    [0.0185, 0.01992) ∪ (0.03934, 2.3362]; between them a complex pair in a strip
    |k| ≈ 2.807–2.864 that moves from 0° to 30° as ε grows.  (The reported 0.0202 and
    0.0394 come from a coarser scan; the brute force here resolves 0.0199.)"""
    kw = dict(lattice="hexagonal", h_over_dp=1.3, n=4.0, rho_ratio=0.95)
    ds = dispersion.critical_eps(**kw)
    st, en = ds.stable_start.values, ds.stable_end.values
    assert int(ds.n_stable_intervals) == 2
    assert abs(st[0] - 0.0185) < 2e-4 and abs(en[0] - 0.01992) < 2e-4
    assert abs(st[1] - 0.03934) < 2e-4 and abs(en[1] - 2.3362) < 2e-4
    grids = _zone_points("hexagonal", 60, 31, window=((2.80, 2.87, 281), (0.0, 30.0, 601)))
    for e, side in ((en[0] + 3e-4, True), (0.03, True), (st[1] - 3e-4, True),
                    (en[0] - 3e-4, False), (st[1] + 3e-4, False)):
        assert _unstable(e, grids, "all", **kw) == side, e


@pytest.mark.slow
@pytest.mark.parametrize("case", [
    dict(lattice="square", h_over_dp=1.1, rho_ratio=0.9),
    dict(lattice="square", h_over_dp=1.1, rho_ratio=0.95),
    dict(lattice="square", h_over_dp=1.1, rho_ratio=0.98),
    dict(lattice="hexagonal", h_over_dp=1.3, rho_ratio=0.95),
    dict(lattice="hexagonal", h_over_dp=1.0, rho_ratio=0.9),
    dict(lattice="square", h_over_dp=1.3, rho_ratio=0.95, local_R=False),
])
def test_zone_search_agrees_with_brute_force(case):
    case = dict(case)
    local_R = case.pop("local_R", True)
    kw = dict(n=4.0, **case)
    ds = dispersion.critical_eps(local_R=local_R, **kw)
    window = None
    if case["lattice"] == "hexagonal" and case["h_over_dp"] == 1.3:
        window = ((2.80, 2.87, 281), (0.0, 30.0, 601))
    if case["lattice"] == "square" and case["h_over_dp"] == 1.1:
        window = ((3.05, np.pi, 181), (0.0, 6.0, 121))
    grids = _zone_points(case["lattice"], 120, 61, window=window)
    report = _check(ds, grids, local_R=local_R, **kw)
    print(case, report)


def test_issue_h11_cases_now_correct():
    """The reported h = 1.1Δp square-lattice cases (full model, R local, n = 4): the old
    7-direction scan reported the all-branch ε_c = 0.1787 at every ρ̄ (windows of zero
    width at 0.9 and 0.98).  The zone search: ρ̄ = 0.9 stable on [0.18026, 0.19872],
    0.95 on [0.17865, 0.19872], 0.98 never — a complex sheet at the X point closes the
    bottom of the window at 0.9 and all of it at 0.98.  Spot checks by the brute force."""
    kw = dict(lattice="square", h_over_dp=1.1, n=4.0)
    ds = dispersion.critical_eps(rho_ratio=[0.9, 0.95, 0.98], **kw)
    assert ds.n_stable_intervals.values.tolist() == [1, 1, 0]
    np.testing.assert_allclose(ds.stable_start.values[:2, 0], [0.18026, 0.17865], atol=2e-4)
    np.testing.assert_allclose(ds.stable_end.values[:2, 0], [0.19872, 0.19872], atol=2e-4)
    assert np.isinf(float(ds.eps_crit.isel(rho_ratio=2)))
    grids = _zone_points("square", 40, 21, window=((3.0, np.pi, 121), (0.0, 6.0, 61)))
    for rho, e, unstable in ((0.9, 0.1790, True), (0.9, 0.19, False), (0.98, 0.19, True)):
        assert _unstable(e, grids, "all", rho_ratio=rho, **kw) == unstable, (rho, e)


def test_stable_tolerance_is_relative_to_D():
    """τ = STABLE_TOL: an eigenvalue −0.5τ·max|D| is stable, −2τ·max|D| is not; an
    imaginary part 0.5τ·max|D| is stable, 2τ·max|D| is not."""
    from dispersion.critical.eps_window import STABLE_TOL, classify
    tau = STABLE_TOL
    kh = np.array([1.0, 0.0])
    zero = np.zeros((2, 2))
    for lam2, ok in ((-0.5 * tau, True), (-2 * tau, False)):
        iv = classify(np.diag([1.0, lam2]), zero, kh, symmetric=True)
        assert bool(iv.stable[0, -1]) == ok
    for im, ok in ((0.5 * tau, True), (2 * tau, False)):
        D0 = np.array([[1.0, im], [-im, 1.0]])                   # eigenvalues 1 ± i·im
        iv = classify(D0, zero, kh, symmetric=False)
        assert bool(iv.stable[0, -1]) == ok


def test_labels_follow_polarisation_through_a_crossing():
    """Square lattice, 45°, ε = 0.2: the two branches cross; by the order of Re ω² the
    'stiffest branch' changes from longitudinal to transverse there, by polarisation the
    longitudinal branch stays x̂+ŷ-polarised (overlap 1 to 1e-9) on both sides."""
    k = np.linspace(0.2, 0.99 * np.pi * np.sqrt(2), 60)     # the M corner is degenerate
    w = dispersion.polarised_omega2(k, direction=np.pi / 4, eps=0.2).values.real
    srt = dispersion.omega2(k, direction=np.pi / 4, eps=0.2).values.real
    cross = np.flatnonzero(np.diff(np.sign(w[:, 1] - w[:, 0])))
    assert cross.size >= 1                                       # they do cross
    m = dispersion.modes(k, direction=np.pi / 4, eps=0.2)
    pol = m.polarisation.values.real                             # (k, branch, dim)
    kh = np.array([1.0, 1.0]) / np.sqrt(2)
    ov = (pol @ kh) ** 2                                         # sorted-order branches
    iL = np.argmax(ov, -1)
    assert np.all(np.abs(np.take_along_axis(srt, iL[:, None], -1)[:, 0] - w[:, 1]) < 1e-12)
    assert np.all(np.abs(np.max(ov, -1) - 1) < 1e-9)
    assert len(set(iL.tolist())) == 2                            # the sort order swaps


def test_kernel_objects_are_accepted():
    """critical_eps takes Kernel objects as omega2 does (make_kernel, gaussian(5)); the
    name becomes the coordinate and the values equal those of the registry kernel."""
    from dispersion.kernels import get_kernel
    a = dispersion.critical_eps(kernel=get_kernel("quintic"), model="paper", direction=0.0,
                                h_over_dp=1.3, k_points=16)
    b = dispersion.critical_eps(kernel="quintic", model="paper", direction=0.0,
                                h_over_dp=1.3, k_points=16)
    assert float(a.eps_crit) == float(b.eps_crit) and a.attrs["kernel"] == "quintic"
    ds = dispersion.critical_eps(kernel=[dispersion.gaussian(5), "cubic_spline"],
                                 model="paper", direction=0.0, h_over_dp=1.3, k_points=16)
    assert ds.kernel.values.tolist() == ["gaussian_5", "cubic_spline"]
    with pytest.raises(ValueError, match="distinct names"):
        dispersion.critical_eps(kernel=["quintic", get_kernel("quintic")], model="paper")


def test_stable_set_is_the_complement_of_the_union():
    """stable_set against a direct count on a fine ε grid for random interval sets."""
    from dispersion.critical.eps_window import stable_set
    rng = np.random.default_rng(3)
    lo = rng.uniform(0, 1, (20, 6))
    hi = lo + rng.uniform(0, 0.3, (20, 6))
    hi[:, 0] = np.where(rng.uniform(size=20) < 0.3, np.inf, hi[:, 0])
    r = stable_set(lo, hi, max_intervals=8)
    e = np.linspace(0, 2, 4001)
    for i in range(20):
        unstable = ((lo[i][:, None] < e) & (e < hi[i][:, None])).any(0)
        ours = np.zeros(e.size, bool)
        for a, b in zip(r["start"][i], r["end"][i]):
            if np.isfinite(a):
                ours |= (e >= a) & (e <= b)
        assert np.array_equal(ours, ~unstable), i
