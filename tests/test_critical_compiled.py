"""The compiled ε-axis classification (dispersion.critical.compiled) against independent
checks: the labels and stability of D₀ + εD₁ from numpy's general eigen-solver at random ε,
the array implementation of the same classification, and quartics with known roots."""
import numpy as np
import pytest

from dispersion import Physics
from dispersion.critical import compiled
from dispersion.critical.eps_window import (
    EPS_CAP,
    LABEL_MARGIN,
    STABLE_TOL,
    _classify_array,
    classify,
)
from dispersion.critical.zone import Sampler, ZoneGrid


def _grid_D(lattice, model, local_R):
    s = Sampler(Physics(local_R=local_R), lattice, model, h_over_dp=np.array([1.0, 1.1, 1.3, 1.6]),
                rho_ratio=np.array([0.9, 0.98]))
    kv = ZoneGrid.build(s.lattice, k_points=24).kvec
    D0, D1 = s.grid(kv)
    return D0, D1, kv / np.linalg.norm(kv, axis=1)[:, None], s.symmetric


def _brute(D0, D1, kh, eps):
    """Stable (T, L, all) at ε from np.linalg.eig: labels by the largest |X·k̂|², a mixed
    pair (overlaps within LABEL_MARGIN, real) counted as transverse, complex unstable."""
    D = D0 + eps * D1
    w, v = np.linalg.eig(D)
    scale = np.abs(D).max(axis=(-2, -1))[..., None]
    unst = (w.real < -STABLE_TOL * scale) | (np.abs(w.imag) > STABLE_TOL * scale)
    ov = np.abs(np.einsum("...i,...ib->...b", kh.astype(complex), v)) ** 2
    ov = ov / np.sum(np.abs(v) ** 2, axis=-2)
    iL = np.argmax(ov, -1)
    uL = np.take_along_axis(unst, iL[..., None], -1)[..., 0]
    uT = np.take_along_axis(unst, 1 - iL[..., None], -1)[..., 0]
    cplx = np.abs(w.imag).max(-1) > STABLE_TOL * scale[..., 0]
    amb = (np.abs(ov[..., 0] - ov[..., 1]) < LABEL_MARGIN) & ~cplx
    uT = uT | (amb & uL)
    uL = uL & ~amb
    return np.stack([~uT, ~uL, ~uT & ~uL], -1)


@pytest.mark.parametrize("lattice,local_R", [("square", True), ("hexagonal", True),
                                             ("square", False)])
def test_compiled_labels_and_stability_match_a_general_eigensolver(lattice, local_R):
    D0, D1, kh, sym = _grid_D(lattice, "full", local_R)
    iv = classify(D0, D1, kh, symmetric=sym)
    rng = np.random.default_rng(3)
    checked = 0
    for eps in np.concatenate([rng.uniform(0, 0.5, 12), rng.uniform(0.5, 6, 6)]):
        i = iv.at(eps)
        got = np.take_along_axis(iv.stable, i[..., None, None], -2)[..., 0, :]
        want = _brute(D0, D1, kh[None], eps)
        # away from a breakpoint (there either side is right) and from the margin itself
        fin = np.where(np.isfinite(iv.start), iv.start, np.inf)
        far = np.min(np.abs(fin - eps), -1) > 1e-6 * (1 + eps)
        assert np.array_equal(got[far], want[far]), eps
        checked += far.sum()
    assert checked > 0.9 * 18 * D0.shape[0] * D0.shape[1]


@pytest.mark.parametrize("model", ["full", "paper"])
@pytest.mark.parametrize("exact", [True, False])
def test_compiled_classification_agrees_with_the_array_code(model, exact):
    D0, D1, kh, sym = _grid_D("hexagonal", model, True)
    a = _classify_array(D0, D1, kh, symmetric=sym, exact_labels=exact)
    b = classify(D0, D1, kh, symmetric=sym, exact_labels=exact)
    assert a.start.shape == b.start.shape
    for eps in np.linspace(0.0, 3.0, 61) + 1.234e-3:
        sa = np.take_along_axis(a.stable, a.at(eps)[..., None, None], -2)[..., 0, :]
        sb = np.take_along_axis(b.stable, b.at(eps)[..., None, None], -2)[..., 0, :]
        near = np.zeros(sa.shape[:-1], bool)
        for iv in (a, b):
            fin = np.where(np.isfinite(iv.start), iv.start, np.inf)
            near |= np.min(np.abs(fin - eps), -1) < 1e-7 * (1 + eps)
        assert np.array_equal(sa[~near], sb[~near]), eps


def test_quartic_isolation_finds_known_roots():
    rng = np.random.default_rng(7)
    out = np.empty(4)
    work = np.empty(21)
    for _ in range(300):
        n_real = rng.integers(0, 5)
        roots = np.sort(rng.uniform(-0.5, 8.0, n_real))
        poly = np.poly(roots)                                    # descending, real roots
        if n_real < 4:                                           # complex pairs for the rest
            for _ in range((4 - n_real) // 2):
                re, im = rng.uniform(-1, 5), rng.uniform(0.05, 2)
                poly = np.polymul(poly, [1.0, -2 * re, re * re + im * im])
            if (4 - n_real) % 2:
                poly = np.polymul(poly, [1.0, 50.0 + rng.uniform(0, 1)])   # a negative root
        p = (rng.uniform(0.5, 3) * poly)[::-1].copy()             # ascending
        compiled._roots4(p, out, 0, EPS_CAP, work)
        want = roots[roots >= 0]
        got = out[np.isfinite(out)]
        assert got.size == want.size, (roots, got)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12)


def test_local_extrema_and_running_max_match_numpy():
    grid = ZoneGrid.build("hexagonal", k_points=12)
    rng = np.random.default_rng(0)
    g = np.round(rng.normal(size=(5, grid.K)), 1)
    g[0, 3], g[1, 5], g[2, 8] = -np.inf, np.nan, np.inf
    nb = np.where(grid.neighbours >= 0, grid.neighbours, 0)
    for maximum in (True, False):
        gg = g if maximum else -g
        gn = np.where(grid.neighbours >= 0, gg[..., nb], -np.inf)
        want = np.isfinite(gg) & (gg >= gn.max(axis=-1))
        assert np.array_equal(compiled.local_extrema(g, grid.neighbours, maximum=maximum), want)
    key = np.sort(rng.integers(0, 20, 300))
    x = rng.normal(size=300)
    new = np.r_[True, key[1:] != key[:-1]]
    want = np.concatenate([np.maximum.accumulate(x[key == k]) for k in np.unique(key)])
    assert np.array_equal(compiled.running_max(x, new), want)


def test_phase_sums_match_numpy_and_keep_precision_as_k_goes_to_zero():
    rng = np.random.default_rng(3)
    M, Mo, d = 40, 30, 3
    kv = rng.normal(size=(M, d))
    kv[:5] *= 1e-7                                   # the long-wavelength level
    off = rng.normal(size=(Mo, d)) * 3
    even, odd = rng.normal(size=(6, Mo, 4)), rng.normal(size=(6, Mo, 2))
    row = rng.integers(0, 6, M)
    se, so = compiled.phase_sums(kv, off, even, odd, row)
    ph = kv @ off.T
    ref_e = np.einsum("pm,pmf->pf", 1.0 - np.cos(ph), even[row])
    ref_o = np.einsum("pm,pmf->pf", np.sin(ph), odd[row])
    np.testing.assert_allclose(so, ref_o, rtol=1e-12, atol=1e-14 * np.abs(ref_o).max())
    big = np.abs(kv).max(axis=1) > 1e-3
    np.testing.assert_allclose(se[big], ref_e[big], rtol=1e-12, atol=1e-12)
    # at |k| ~ 1e-7, 1 − cos has lost every digit; the sums must still be φ²/2-accurate
    series = np.einsum("pm,pmf->pf", ph**2 / 2 - ph**4 / 24, even[row])
    np.testing.assert_allclose(se[~big], series[~big], rtol=1e-10)


@pytest.mark.parametrize("lattice", ["square", "hexagonal", "fcc"])
@pytest.mark.parametrize("model", ["full", "paper"])
def test_points_agree_with_the_grid_lattice_sums(lattice, model):
    """Sampler.points (one wavevector per point, compiled sums) against Sampler.grid
    (lattice_sums over a shared grid), also at the k → 0 level."""
    s = Sampler(Physics(), lattice, model, h_over_dp=np.array([1.0, 1.35, 1.6]),
                rho_ratio=np.array([0.9, 0.98]))
    kv = ZoneGrid.build(s.lattice, k_points=6, n_directions=3).kvec
    D0g, D1g = s.grid(kv)                             # (P, K, d, d)
    rng = np.random.default_rng(0)
    p = rng.integers(0, s.P, kv.shape[0])
    D0, D1 = s.points(kv, p)
    K = np.arange(kv.shape[0])
    for A, B in ((D0, D0g[p, K]), (D1, D1g[p, K])):
        scale = np.abs(B).max(axis=(-2, -1), keepdims=True)
        assert np.all(np.abs(A - B) <= 1e-12 * scale)


@pytest.mark.parametrize("start", [True, False])
def test_edge_reach_equals_the_array_expression(start):
    rng = np.random.default_rng(5)
    P, K, nc, ncol = 4, 50, 6, 3
    lo = np.sort(rng.uniform(0, 1, (P, K, nc)), axis=-1)
    lo[rng.uniform(size=lo.shape) < 0.2] = np.inf                   # unused slots
    hi = np.concatenate([lo[..., 1:], np.full((P, K, 1), np.inf)], axis=-1)
    stable = rng.uniform(size=(P, K, nc, ncol)) < 0.5
    pe = rng.integers(0, P, 30)
    E = rng.uniform(0, 1, 30)
    for b in range(ncol):
        u = ~stable[..., b] & np.isfinite(lo)
        if start:
            ref = np.where(u[pe] & (hi[pe] <= E[:, None, None] * (1 + 1e-9) + 1e-15),
                           hi[pe], -np.inf).max(-1)
        else:
            ref = np.where(u[pe] & (lo[pe] >= E[:, None, None] * (1 - 1e-9) - 1e-15),
                           lo[pe], np.inf).min(-1)
        got = compiled.edge_reach(stable, lo, hi, b, pe, E, start=start)
        assert np.array_equal(got, ref)
