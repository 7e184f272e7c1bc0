"""A witness for every end: the wavevector where the lattice is unstable just outside it.

For each end E of each stable interval (every branch together and per polarisation) the
witness is a wavevector k_w at which the column is unstable at ε_w = E − τ_E (a start) or
E + τ_E (an end), τ_E = :data:`~dispersion.critical.eps_window.EPS_TOL`·max(1, E), with its
growth rate there — anyone can evaluate :func:`dispersion.omega2` at (k_w, ε_w) and see
the instability.  It is found, in this order, at

1. the sample that binds the end (its unstable interval reaches ε_w);
2. a refinement from the binding sample (|k| and direction) toward where the column's
   unstable set comes nearest ε_w, then (2D, non-symmetric D) toward where the
   discriminant of D₀ + ε_wD₁ is most negative (a complex pair; the discriminant is smooth
   in k, so a band thin in k — closing onto a mirror line — is reached from outside it);
3. the hulls of complex bands (a band thin in ε that sweeps through ε between two
   samples a, b): bisection along the chord a–b for the point whose band contains ε_w;
4. every other sample of the search at that parameter point (eigenvalues at ε_w).

An end with no witness is flagged (``witnessed`` False), not reported as exact.  Ends at
ε = 0 and ε = ∞ need none.  The growth is evaluated independently of the search's
bookkeeping: D₀ + ε_wD₁ at k_w, classified and labelled afresh.
"""
from __future__ import annotations

import numpy as np

from .. import operator as op
from .bands import _classify_points, _complex_runs
from .eps_window import EPS_TOL, classify
from .modes import _growth_of, _label_growth
from .zone import refine

__all__ = ["witnesses", "column_growth"]

#: Bisection steps along a hull's chord.
N_BISECT = 48
#: Samples with the largest all-branch growth tried per end (labels evaluated there).
N_TRY = 16


def column_growth(sampler, kv, p, eps, col):
    """Growth rate (c₀/Δp) of column ``col`` (a polarisation, or nb = every branch) at
    wavevectors ``kv`` (M, d), parameter points ``p`` and ε (M,); 0 where that column is
    stable as :func:`dispersion.critical.eps_window.classify` counts it."""
    kv = np.atleast_2d(np.asarray(kv, float))
    p = np.asarray(p, int)
    eps = np.asarray(eps, float)
    col = np.asarray(col, int)
    if p.size == 0:
        return np.zeros(0)
    D0, D1 = sampler.points(kv, p)
    kh = kv / np.maximum(np.linalg.norm(kv, axis=1), 1e-300)[:, None]
    iv = classify(D0, D1, kh, symmetric=sampler.symmetric)
    i = iv.at(eps)
    rows = np.arange(p.size)
    bad = ~iv.stable[rows, i, col]
    g = _label_growth(D0, D1, kh, eps, sampler.symmetric, iv=iv, shift=sampler.shift)
    nb = g.shape[-1]
    own = g[rows, np.minimum(col, nb - 1)]
    gmax = g.max(-1)
    # every branch, or a mixed pair counted as transverse-like: the pair's growth
    gc = np.where((col >= nb) | (own <= 0), gmax, own)
    return np.where(bad, gc, 0.0)


def _eps_outside(E, start):
    tol = EPS_TOL * np.maximum(1.0, E)
    w = np.where(start, E - tol, E + tol)
    return np.where(start & (w < 0), 0.5 * E, w)


def witnesses(sampler, res, hulls, grid=None):
    """Witnesses of every end of ``res`` (a :class:`~dispersion.critical.search.SearchResult`).

    Returns a dict of arrays over (P, ncol, I, 2) (last axis: start, end): ``kvec``
    (…, d; NaN where none), ``growth``, ``eps`` (ε_w), ``witnessed`` (bool; True for the
    ends that need none: ε = 0, ∞ and unused slots)."""
    P, ncol, n_int = res.start.shape
    d = sampler.dim
    E = np.stack([res.start, res.end], -1)                           # (P, ncol, I, 2)
    used = np.arange(n_int)[None, None, :, None] < res.count[..., None, None]
    is_start = np.broadcast_to(np.array([True, False]), E.shape)
    need = used & np.isfinite(E) & ~(is_start & (E <= 0))
    kv_out = np.full(E.shape + (d,), np.nan)
    g_out = np.zeros(E.shape)
    ew = np.where(need, _eps_outside(np.where(np.isfinite(E), E, 0.0), is_start), np.nan)
    pp, cc, ii, ss = np.nonzero(need)
    if pp.size == 0:
        return {"kvec": kv_out, "growth": g_out, "eps": ew, "witnessed": ~need | (g_out > 0),
                "stats": {}}
    eps_w = ew[pp, cc, ii, ss]
    # 1. the binding sample
    kb = np.where(ss[:, None] == 0, res.kv_start[pp, cc, ii], res.kv_end[pp, cc, ii])
    have = np.isfinite(kb[:, 0])
    g = np.zeros(pp.size)
    kw = np.full((pp.size, d), np.nan)
    if have.any():
        g[have] = column_growth(sampler, kb[have], pp[have], eps_w[have], cc[have])
        kw[have] = kb[have]
    stats = {"ends": int(pp.size), "binding": int((g > 0).sum()), "refined": 0,
             "discriminant": 0, "hulls": 0}
    # 2. from the binding sample, move to where the column's unstable set comes nearest ε_w
    miss = np.nonzero((g <= 0) & have)[0]
    if miss.size and grid is not None:
        pm, cm, em = pp[miss], cc[miss], eps_w[miss]

        def f(k):
            iv = _classify_points(sampler, k, pm, exact=False)
            bad = ~iv.stable[np.arange(pm.size), :, cm] & np.isfinite(iv.start)
            dist = np.maximum(np.maximum(iv.start - em[:, None], em[:, None] - iv.end), 0.0)
            return -np.where(bad, dist, np.inf).min(-1)
        kr, _ = refine(grid, f, kb[miss], iters=24, sweeps=(1.0, 0.5, 0.25))
        gt = column_growth(sampler, kr, pm, em, cm)
        better = gt > 0
        stats["refined"] = int(better.sum())
        g[miss[better]], kw[miss[better]] = gt[better], kr[better]
    # 2b. a complex pair next to the binding sample (2D): where the discriminant of
    #     D₀ + ε_wD₁ is most negative — smooth in k, so the refinement climbs into a band
    #     thin in k (one closing onto a mirror line) that the distance above cannot see
    miss = np.nonzero((g <= 0) & have)[0]
    if miss.size and grid is not None and d == 2 and not sampler.symmetric:
        pm, cm, em = pp[miss], cc[miss], eps_w[miss]
        kr, _ = refine(grid, lambda k: -_discriminant(sampler, k, pm, em), kb[miss],
                       iters=24, sweeps=(1.0, 0.5, 0.25))
        gt = column_growth(sampler, kr, pm, em, cm)
        better = gt > 0
        stats["discriminant"] = int(better.sum())
        g[miss[better]], kw[miss[better]] = gt[better], kr[better]
    # 3. bisection along the hulls' chords
    n0 = int((g > 0).sum())
    miss = np.nonzero(g <= 0)[0]
    if miss.size and hulls.shape[0]:
        ks, _ = res.samples
        hp = hulls[:, 0].astype(int)
        for m in miss:
            sel = np.nonzero((hp == pp[m]) & (hulls[:, 1] <= eps_w[m])
                             & (hulls[:, 2] >= eps_w[m]))[0][:8]
            if sel.size == 0:
                continue
            ka = ks[hulls[sel, 3].astype(int)]
            kb_ = ks[hulls[sel, 4].astype(int)]
            kx, ok = _bisect_chords(sampler, ka, kb_, pp[m], eps_w[m])
            if ok.any():
                kx = kx[ok]
                gt = column_growth(sampler, kx, np.full(len(kx), pp[m]),
                                   np.full(len(kx), eps_w[m]), np.full(len(kx), cc[m]))
                j = int(np.argmax(gt))
                if gt[j] > 0:
                    g[m], kw[m] = gt[j], kx[j]
    stats["hulls"] = int((g > 0).sum()) - n0
    # 4. every sample of the parameter point (all-branch eigenvalues first — D on the
    #    grid as the search computed it —, labels at the N_TRY fastest-growing)
    miss = np.nonzero(g <= 0)[0]
    stats["samples"] = 0
    if miss.size:
        ks, ps = res.samples
        D0g, D1g = res.D
        K = D0g.shape[1]
        extra = np.arange(res.n_grid, ps.size)
        for m in miss:
            p_m = pp[m]
            ex = extra[ps[extra] == p_m]
            ga = np.concatenate([_growth_all(D0g[p_m], D1g[p_m], eps_w[m], sampler.shift),
                                 column_growth_all(sampler, ks[ex], p_m, eps_w[m])])
            sel = np.concatenate([p_m * K + np.arange(K), ex])
            o = np.argsort(-ga)[:N_TRY]
            top = sel[o][ga[o] > 0]
            if top.size == 0:
                continue
            gt = column_growth(sampler, ks[top], np.full(top.size, p_m),
                               np.full(top.size, eps_w[m]), np.full(top.size, cc[m]))
            j = int(np.argmax(gt))
            if gt[j] > 0:
                g[m], kw[m] = gt[j], ks[top[j]]
                stats["samples"] += 1
    kw = np.where((g > 0)[:, None], kw, np.nan)
    kv_out[pp, cc, ii, ss] = kw
    g_out[pp, cc, ii, ss] = g
    stats["missing"] = int((g <= 0).sum())
    return {"kvec": kv_out, "growth": g_out, "eps": ew, "witnessed": ~need | (g_out > 0),
            "stats": stats}


def _discriminant(sampler, kv, p, eps):
    """((D₁₁ − D₂₂)/2)² + D₁₂D₂₁ of D₀ + εD₁ (2×2) over max|D|: negative where the two
    eigenvalues are a complex pair."""
    D0, D1 = sampler.points(kv, p)
    D = D0 + np.asarray(eps, float)[:, None, None] * D1
    disc = (0.5 * (D[:, 0, 0] - D[:, 1, 1])) ** 2 + D[:, 0, 1] * D[:, 1, 0]
    return disc / np.maximum(np.abs(D).max(axis=(1, 2)), 1e-300)


def _growth_all(D0, D1, eps, shift):
    D = D0 + eps * D1
    return _growth_of(np.asarray(op.eigvals(D, False), complex), D, shift).max(-1)


def column_growth_all(sampler, kv, p, eps):
    """Largest growth rate over the branches at one parameter point p and one ε (no
    labels: every eigenvalue of D₀ + εD₁), at wavevectors kv (M, d)."""
    M = kv.shape[0]
    D0, D1 = sampler.points(kv, np.full(M, p))
    D = D0 + eps * D1
    w = np.asarray(op.eigvals(D, sampler.symmetric), complex)
    return _growth_of(w, D, sampler.shift).max(-1)


def _bisect_chords(sampler, ka, kb, p, eps):
    """Along each chord k(λ) = (1 − λ)k_a + λk_b find a λ whose complex band contains ε:
    bisection on the side of ε of the band nearest to it (the band sweeps through ε
    between a and b).  Returns the wavevectors and whether ε is inside their band."""
    n = ka.shape[0]
    pa = np.full(n, p)

    def side(k):
        iv = _classify_points(sampler, k, pa, exact=False)
        lo, hi, cnt = _complex_runs(iv)
        inside = ((lo <= eps) & (eps <= hi)).any(-1)
        centre = 0.5 * (lo + hi)
        dist = np.where(np.isfinite(centre), np.abs(centre - eps), np.inf)
        j = np.argmin(dist, -1)
        c = np.take_along_axis(centre, j[:, None], -1)[:, 0]
        return inside, np.sign(c - eps), cnt > 0

    in_a, s_a, _ = side(ka)
    a, b = np.zeros(n), np.ones(n)
    found = in_a.copy()
    lam = np.zeros(n)
    for _ in range(N_BISECT):
        m = 0.5 * (a + b)
        k = (1 - m)[:, None] * ka + m[:, None] * kb
        inside, s, any_band = side(k)
        hit = inside & ~found
        lam = np.where(hit, m, lam)
        found |= inside
        same = s == s_a
        a, b = np.where(same, m, a), np.where(same, b, m)
        if found.all():
            break
    return (1 - lam)[:, None] * ka + lam[:, None] * kb, found
