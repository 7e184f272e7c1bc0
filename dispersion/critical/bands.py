"""Complex bands and the small helpers of the whole-zone search (:mod:`dispersion.critical.search`).

With R from the local pressure a complex pair is often confined to a band that is thin in
ε and moves with k (a *sheet*: :func:`_sheets`) or thin in k, along a curve where the
symmetric part of D is degenerate (a *strip*: :func:`_curves`).  Both are made whole here:
sheets by the hull of matched complex runs along grid edges, strips by bisecting the sign
change of v₀ × v₁ along grid edges, chaining the curve points, continuing the chains to
the mirror lines and refining each band's ends inside the band (:func:`_refine_band`).
"""
from __future__ import annotations

import numpy as np

from .compiled import local_extrema
from .eps_window import EPS_CAP, EPS_TOL, _polys, _polyval, classify  # noqa: F401
from .zone import refine

#: Relative threshold below which v₀ × v₁ (normalised) counts as identically zero (a
#: mirror line, where the two polarisations may cross without coupling).
_TRIVIAL = 1e-9
#: ε range of the bubble indicator.
_E_IND = 10.0
#: Candidates refined per band end.
N_EDGE = 3
_CONT_STEPS = 10          # continuation of a degeneracy chain toward a mirror line
#: Relative size of the discriminant's own discriminant above which its two roots are
#: distinct (a band of complex ω² between them) rather than a double root (a crossing).
_BAND_TOL = 1e-13
#: Bracket scales of the band-end refinement (confined to the band, so wide brackets are
#: safe; a band's end is often in a corner of the zone, reached by several sweeps).
_BAND_SWEEPS = (1.0, 1.0, 0.5, 0.5, 0.25, 0.125)


def _classify_points(sampler, kvec, p, exact=True):
    D0, D1 = sampler.points(kvec, p)
    kh = kvec / np.maximum(np.linalg.norm(kvec, axis=1), 1e-300)[:, None]
    return classify(D0, D1, kh, symmetric=sampler.symmetric, exact_labels=exact)


def _bubble_indicator(D0, D1, symmetric):
    """min over 0 ≤ ε ≤ _E_IND of det(D₀ + εD₁) / ‖its coefficients‖ (smooth in k)."""
    det = _polys(D0, D1, symmetric)[0]
    norm = np.sqrt(np.sum(det**2, axis=-1))
    deg = det.shape[-1] - 1
    cands = [np.zeros(det.shape[:-1]), np.full(det.shape[:-1], _E_IND)]
    if deg >= 2:
        dp = det[..., 1:] * np.arange(1, deg + 1)
        if deg == 2:
            x = -dp[..., 0] / np.where(dp[..., 1] == 0, np.inf, dp[..., 1])
            cands.append(x)
        else:                                   # quadratic derivative of a cubic
            a, b, c = dp[..., 2], dp[..., 1], dp[..., 0]
            disc = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
            a2 = np.where(a == 0, np.inf, 2 * a)
            cands += [(-b + disc) / a2, (-b - disc) / a2]
    vals = []
    for x in cands:
        x = np.clip(np.nan_to_num(x, nan=0.0), 0.0, _E_IND)
        vals.append(_polyval(det, x))
    return np.min(vals, axis=0) / np.maximum(norm, 1e-300)


def _degeneracy(D0, D1):
    """Normalised v₀ × v₁ of the symmetric part and the ε where it is degenerate (2D)."""
    S0 = 0.5 * (D0 + np.swapaxes(D0, -1, -2))
    S1 = 0.5 * (D1 + np.swapaxes(D1, -1, -2))
    v0 = np.stack([S0[..., 0, 0] - S0[..., 1, 1], 2 * S0[..., 0, 1]], -1)
    v1 = np.stack([S1[..., 0, 0] - S1[..., 1, 1], 2 * S1[..., 0, 1]], -1)
    cross = v0[..., 0] * v1[..., 1] - v0[..., 1] * v1[..., 0]
    n0, n1 = np.linalg.norm(v0, axis=-1), np.linalg.norm(v1, axis=-1)
    c = cross / np.maximum(n0 * n1, 1e-300)
    e = -np.sum(v0 * v1, -1) / np.maximum(n1**2, 1e-300)
    return c, e


def _local_extrema(g, neighbours, *, maximum):
    """Discrete local maxima (or minima) of g (..., K) over the grid neighbours
    (:func:`dispersion.critical.compiled.local_extrema`)."""
    return local_extrema(g, neighbours, maximum=maximum)


def _top(mask, score, n):
    """Indices (row, col) of up to n True entries per row with the largest score."""
    sc = np.where(mask, score, -np.inf)
    k = min(n, sc.shape[-1])
    idx = np.argpartition(-sc, k - 1, axis=-1)[..., :k]
    ok = np.take_along_axis(sc, idx, -1) > -np.inf
    rows = np.broadcast_to(np.arange(sc.shape[0])[:, None], idx.shape)
    return rows[ok], idx[ok]


# --------------------------------------------------------------------------------------
# degeneracy curves (2D, non-symmetric D)
# --------------------------------------------------------------------------------------
def _nudge(sampler, grid, c, e):
    """On a mirror line (the wedge's edges, and the zone boundary where it is one) v₀ × v₁
    vanishes identically; there take its sign (and ε_deg) just inside the wedge, so that
    a curve running beside the line is still seen by the edges that touch it."""
    trivial = np.abs(c) <= _TRIVIAL                                   # (P, K)
    pp, j = np.nonzero(trivial)
    if pp.size == 0:
        return c, e
    s, th = _coords(grid, j)
    i, lev = grid.idir[j], grid.il[j]
    dth = 1e-3 * grid.dtheta
    th = np.where(i == 0, th + dth, np.where(i == grid.ndir - 1, th - dth, th))
    s = np.where(lev == grid.ns - 1, s - 1e-3 / (grid.ns - 1), s)
    cn, en = _degeneracy(*sampler.points(grid.kvec_at(s, th), pp))
    c, e = c.copy(), e.copy()
    c[pp, j], e[pp, j] = cn, en
    return c, e


def _coords(grid, j):
    kv = grid.kvec[j]
    return grid.s[grid.il[j]], np.arctan2(kv[..., 1], kv[..., 0])


def _bisect_c(sampler, grid, p, s_a, t_a, s_b, t_b, sign_a=None, iters=30):
    """The point on the segment (s, θ)_a → (s, θ)_b where v₀ × v₁ changes sign
    (``sign_a``: its sign at a, when a is on a mirror line)."""
    def c_at(t):
        kv = grid.kvec_at(s_a + t * (s_b - s_a), t_a + t * (t_b - t_a))
        return _degeneracy(*sampler.points(kv, p))[0]
    lo, hi = np.zeros(p.size), np.ones(p.size)
    c_lo = c_at(lo) if sign_a is None else sign_a
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        cm = c_at(mid)
        same = np.sign(cm) == np.sign(c_lo)
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
        c_lo = np.where(same, cm, c_lo)
    t = 0.5 * (lo + hi)
    return s_a + t * (s_b - s_a), t_a + t * (t_b - t_a)


def _band_piece(iv, e):
    """The run of consecutive complex intervals that contains ε = e (per wavevector): the
    complex band there; NaN where there is none."""
    bad = iv.complex & np.isfinite(iv.start)                             # (M, nc)
    inside = (iv.start <= e[:, None]) & (e[:, None] <= iv.end) & bad
    have = inside.any(-1)
    i0 = np.argmax(inside, axis=-1)
    rows = np.arange(e.size)
    nc = bad.shape[-1]
    a, b = i0.copy(), i0.copy()
    for _ in range(nc):                                 # grow the run (≤ nc intervals)
        grow = (a > 0) & bad[rows, np.maximum(a - 1, 0)]
        a = np.where(grow, a - 1, a)
        grow = (b < nc - 1) & bad[rows, np.minimum(b + 1, nc - 1)]
        b = np.where(grow, b + 1, b)
    return np.where(have, iv.start[rows, a], np.nan), np.where(have, iv.end[rows, b], np.nan)


def _complex_runs(iv, nrun=3):
    """Maximal runs of consecutive complex intervals per wavevector: starts, ends
    (M, nrun), NaN padded, and their number (M,)."""
    cx = iv.complex                                                  # (M, nc)
    M, nc = cx.shape
    prev = np.concatenate([np.zeros((M, 1), bool), cx[:, :-1]], axis=1)
    nxt = np.concatenate([cx[:, 1:], np.zeros((M, 1), bool)], axis=1)
    first, last = cx & ~prev, cx & ~nxt
    n = first.sum(-1)
    rank_f = np.cumsum(first, -1) - 1
    rank_l = np.cumsum(last, -1) - 1
    lo = np.full((M, nrun + 1), np.nan)
    hi = np.full((M, nrun + 1), np.nan)
    r, i = np.nonzero(first)
    lo[r, np.minimum(rank_f[r, i], nrun)] = iv.start[r, i]
    r, i = np.nonzero(last)
    hi[r, np.minimum(rank_l[r, i], nrun)] = iv.end[r, i]
    return lo[:, :nrun], hi[:, :nrun], n


def _sheets(sampler, grid, ivg, pool, iters):
    """Step 2a: complex bands that are wide in k but thin in ε (the ε-interval moves from
    one grid point to the next): along every grid edge whose two ends carry the same
    number of complex runs, the union of the matched runs is their hull; the runs' ends
    are then refined from the grid's local extrema (2D)."""
    P, K = ivg.start.shape[:2]
    flat = type(ivg)(*(a.reshape((P * K,) + a.shape[2:]) for a in ivg))
    lo, hi, n = _complex_runs(flat)
    lo, hi, n = lo.reshape(P, K, -1), hi.reshape(P, K, -1), n.reshape(P, K)
    a, b = grid.edges[:, 0], grid.edges[:, 1]
    match = (n[:, a] == n[:, b]) & (n[:, a] > 0)                        # (P, E)
    pe, ee = np.nonzero(match)
    stats = {"sheet_edges": int(pe.size)}
    if pe.size:
        la, lb = lo[pe, a[ee]], lo[pe, b[ee]]
        ha, hb = hi[pe, a[ee]], hi[pe, b[ee]]
        L, H = np.fmin(la, lb), np.fmax(ha, hb)
        # the same band at both ends: bounded (thin bands are; an unbounded run is wide
        # in ε and needs no hull) and starting above 0 at both or at neither
        ok = (np.isfinite(L) & np.isfinite(ha) & np.isfinite(hb)
              & ((la > 0) == (lb > 0)))
        ida = pe * K + a[ee]
        idb = pe * K + b[ee]
        id_lo = np.where(la <= lb, ida[:, None], idb[:, None])
        id_hi = np.where(ha >= hb, ida[:, None], idb[:, None])
        prow = np.broadcast_to(pe[:, None], L.shape)
        pool.add_bands(prow[ok], L[ok], H[ok], id_lo[ok], id_hi[ok],
                       np.broadcast_to(ida[:, None], L.shape)[ok],
                       np.broadcast_to(idb[:, None], L.shape)[ok])
    if sampler.dim != 2 or not (grid.scan or grid.ndir == 1):
        return stats
    # ends of the (first) complex run: local extrema among neighbours that carry one
    bounded = (n > 0) & np.isfinite(hi[..., 0]) & (lo[..., 0] > 0)
    first_lo = np.where(bounded, lo[..., 0], np.nan)
    first_hi = np.where(bounded, hi[..., 0], np.nan)
    cand = []
    for which, g in (("lower", first_lo), ("upper", first_hi)):
        gg = np.where(np.isfinite(g), g if which == "upper" else -g, -np.inf)
        ext = _local_extrema(gg, grid.neighbours, maximum=True) & np.isfinite(g)
        rr, cc = _top(ext, gg, N_EDGE)
        if rr.size:
            cand.append((rr, cc, which))
    for rr, _cc, which in cand:
        stats[f"sheet_{which}"] = int(rr.size)
    if cand:                # both ends in one lock-step refinement (each entry independent)
        rr = np.concatenate([x[0] for x in cand])
        cc = np.concatenate([x[1] for x in cand])
        up = np.concatenate([np.full(x[0].size, x[2] == "upper") for x in cand])
        ref = _refine_band(sampler, grid, pool, grid.kvec[cc], rr, iters, up)
        if ref["p"].size:
            seed_lo = lo[rr[ref["seed"]], cc[ref["seed"]], 0]
            seed_hi = hi[rr[ref["seed"]], cc[ref["seed"]], 0]
            L = np.fmin(seed_lo, ref["lo"])
            H = np.fmax(seed_hi, ref["hi"])
            sid = rr[ref["seed"]] * K + cc[ref["seed"]]
            pool.add_bands(ref["p"], L, H, np.where(ref["lo"] <= seed_lo, ref["ids"], sid),
                           np.where(ref["hi"] >= seed_hi, ref["ids"], sid), sid, ref["ids"])
    return stats


def _disc_ends(D0, D1):
    """Lower and upper root of the discriminant (2×2: quadratic in ε), continued where
    they are complex (Re + |Im| for the lower, Re − |Im| for the upper root), so that the
    ends of a complex band are smooth objectives that push back into the band."""
    q = _polys(D0, D1, False)[1]
    q0, q1, q2 = q[..., 0], q[..., 1], q[..., 2]
    ok = q2 > 0
    q2 = np.where(ok, q2, 1.0)
    re = -q1 / (2 * q2)
    dd = q1 * q1 - 4 * q0 * q2
    half = np.sqrt(np.abs(dd)) / (2 * q2)
    # a band of complex ω²: two distinct real roots (a double root is a crossing of the
    # polarisations, e.g. on a mirror line, not a band)
    real = dd > _BAND_TOL * (q1 * q1 + 4 * np.abs(q0 * q2))
    lower = np.where(real, re - half, re + half)
    upper = np.where(real, re + half, re - half)
    return np.where(ok, lower, np.inf), np.where(ok, upper, -np.inf), ok & real, re


def _curves(sampler, grid, D0, D1, pool, iters):
    """Step 2: complex bands along degeneracy curves of the symmetric part (2D scans)."""
    c, e = _degeneracy(D0, D1)                                       # (P, K)
    line = np.abs(c) <= _TRIVIAL
    c, e = _nudge(sampler, grid, c, e)
    a, b = grid.edges[:, 0], grid.edges[:, 1]
    ok = ((c[:, a] * c[:, b] < 0) & (np.abs(c[:, a]) > _TRIVIAL) & (np.abs(c[:, b]) > _TRIVIAL)
          & ~(line[:, a] & line[:, b])
          & (e[:, a] >= 0) & (e[:, b] >= 0) & (e[:, a] < EPS_CAP) & (e[:, b] < EPS_CAP))
    p, ed = np.nonzero(ok)
    stats = {"curve_edges": int(p.size)}
    if p.size == 0:
        return (np.zeros((0, 2)), np.zeros(0, int), np.zeros(0), np.zeros(0)), stats
    sa, ta = _coords(grid, a[ed])
    sb, tb = _coords(grid, b[ed])
    s_c, t_c = _bisect_c(sampler, grid, p, sa, ta, sb, tb, sign_a=np.sign(c[p, a[ed]]))
    kv = grid.kvec_at(s_c, t_c)
    e_c = _degeneracy(*sampler.points(kv, p))[1]
    iv = _classify_points(sampler, kv, p)
    ids = pool.add_samples(kv, p)
    pool.add_intervals(iv, ids, p)
    lo, hi = _band_piece(iv, e_c)
    # chains: curve points of one cell (exactly two in it) belong together
    cells = grid.edge_cells[ed]                                       # (N, 2)
    node = np.repeat(np.arange(p.size), 2)
    key = p[node] * (grid.edges.shape[0] + 1) + cells.ravel()
    valid = cells.ravel() >= 0
    node, key = node[valid], key[valid]
    order = np.argsort(key, kind="stable")
    node, key = node[order], key[order]
    uk, first, cnt = np.unique(key, return_index=True, return_counts=True)
    pair = cnt == 2
    n1, n2 = node[first[pair]], node[first[pair] + 1]
    piece = np.isfinite(lo)
    keep = piece[n1] | piece[n2]
    n1, n2 = n1[keep], n2[keep]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    N = p.size
    graph = coo_matrix((np.ones(n1.size), (n1, n2)), shape=(N, N))
    ncomp, comp = connected_components(graph, directed=False)
    # continuation of every chain end toward the mirror lines θ_min, θ_max
    th0, th1 = float(grid.dirs[0]), float(grid.dirs[-1])
    ext = _continue(sampler, grid, pool, p, s_c, t_c, comp, piece, th0, th1)
    P_all = np.concatenate([p, ext["p"]])
    comp_all = np.concatenate([comp, ext["comp"]])
    lo_all = np.concatenate([np.where(piece, lo, e_c), ext["lo"]])
    hi_all = np.concatenate([np.where(piece, hi, e_c), ext["hi"]])
    ids_all = np.concatenate([ids, ext["ids"]])
    pc_lo = np.concatenate([lo, ext["piece_lo"]])
    kv_seed = np.concatenate([kv, ext["kv"]]) if ext["p"].size else kv
    # the band's ends from every point that has one: the complex region is a strip about
    # the curve, and the lower/upper disc roots are extreme inside it (not on the curve)
    pc_hi = np.concatenate([hi, ext["piece_hi"]])
    seed, up = _extreme_seeds(comp_all, pc_lo, pc_hi)
    ref = _refine_band(sampler, grid, pool, kv_seed[seed], P_all[seed], iters, up)
    P_all = np.concatenate([P_all, ref["p"]])
    comp_all = np.concatenate([comp_all, comp_all[seed][ref["seed"]]])
    lo_all = np.concatenate([lo_all, ref["lo"]])
    hi_all = np.concatenate([hi_all, ref["hi"]])
    ids_all = np.concatenate([ids_all, ref["ids"]])
    has_piece = np.zeros(ncomp, bool)
    np.logical_or.at(has_piece, comp_all, np.concatenate([piece, np.isfinite(ext["piece_lo"]),
                                                          np.isfinite(ref["lo"])]))
    lo_c = np.full(ncomp, np.inf)
    hi_c = np.full(ncomp, -np.inf)
    np.minimum.at(lo_c, comp_all, lo_all)
    np.maximum.at(hi_c, comp_all, hi_all)
    # the sample that attains each end
    at_lo = lo_all == lo_c[comp_all]
    at_hi = hi_all == hi_c[comp_all]
    id_lo = np.full(ncomp, -1)
    id_hi = np.full(ncomp, -1)
    id_lo[comp_all[at_lo]] = ids_all[at_lo]
    id_hi[comp_all[at_hi]] = ids_all[at_hi]
    pc = np.zeros(ncomp, int)
    pc[comp_all] = P_all
    good = has_piece & (hi_c > lo_c)
    pool.add_bands(pc[good], lo_c[good], hi_c[good], id_lo[good], id_hi[good])
    stats.update(curve_points=int(N), chains=int(good.sum()), continued=int(ext["p"].size),
                 band_refinements=int(ref["p"].size))
    kv_all = np.concatenate([kv, ext["kv"]]) if ext["p"].size else kv
    chains = (kv_all, P_all, np.concatenate([lo, ext["piece_lo"]]),
              np.concatenate([hi, ext["piece_hi"]]))
    return chains, stats


def _refine_band(sampler, grid, pool, kv, p, iters, upper):
    """Minimise the lower (``upper`` False) or maximise the upper end of the complex band
    from each seed (|k| and angle within a grid step, several sweeps), staying where the
    discriminant has real roots; the refined wavevectors are added to the pool.  Returns
    the band [lo, hi] at each refined point (where it has one) and its seed."""
    p = np.asarray(p, dtype=int)
    upper = np.asarray(upper, dtype=bool)
    n = p.size
    p2 = np.tile(p, 2)

    def valid(k):                       # real disc roots: inside the complex region
        q = _polys(*sampler.points(k, p2 if k.shape[0] == 2 * n else p), False)[1]
        dd = q[..., 1] ** 2 - 4 * q[..., 0] * q[..., 2]
        rel = dd / (q[..., 1] ** 2 + 4 * np.abs(q[..., 0] * q[..., 2]) + 1e-300)
        return np.where(q[..., 2] > 0, rel - _BAND_TOL, -1.0)

    def f(k):
        lo, hi, _, _ = _disc_ends(*sampler.points(k, p))
        return np.where(upper, hi, -lo)
    kr, _ = refine(grid, f, kv, iters=min(iters, 16), scale=1.0, scale_k=1.0, valid=valid,
                   sweeps=_BAND_SWEEPS)
    lo, hi, real, _ = _disc_ends(*sampler.points(kr, p))
    iv = _classify_points(sampler, kr, p)
    ids = pool.add_samples(kr, p)
    pool.add_intervals(iv, ids, p)
    # the band between the real roots of the discriminant (complex there), however
    # narrow: at a pinch it is the limit the band's end tends to
    ok = real & (hi >= 0)
    out = {"p": p, "seed": np.arange(n), "lo": np.where(ok, np.maximum(lo, 0.0), np.nan),
           "hi": np.where(ok, hi, np.nan), "ids": ids}
    return {k: v[ok] for k, v in out.items()}


def _extreme_seeds(group, lo, hi, n_each=2):
    """Per group the n_each members with the lowest ``lo`` and with the highest ``hi``:
    indices and whether the upper end is to be refined."""
    idx, up = [], []
    for vals, is_up in ((lo, False), (-hi, True)):
        v = np.where(np.isfinite(vals), vals, np.inf)
        order = np.lexsort((v, group))
        g = group[order]
        first = np.r_[0, np.flatnonzero(np.diff(g)) + 1]
        rank = np.arange(g.size) - np.repeat(first, np.diff(np.r_[first, g.size]))
        pick = order[(rank < n_each) & np.isfinite(v[order])]
        idx.append(pick)
        up.append(np.full(pick.size, is_up))
    return np.concatenate(idx), np.concatenate(up)


def _continue(sampler, grid, pool, p, s_c, t_c, comp, piece, th0, th1):
    """Follow each chain from its point nearest a mirror line toward that line
    (θ_m = θ_b + (θ − θ_b)/2^m), locating the curve along |k| at each step."""
    out = {k: [] for k in ("p", "comp", "lo", "hi", "ids", "kv", "piece_lo", "piece_hi")}
    dth = grid.dtheta
    ds = 1.0 / (grid.ns - 1)
    starts = []
    for th_b in (th0, th1):
        near = np.abs(t_c - th_b) < 1.5 * dth
        if not near.any():
            continue
        # per component the point nearest the line
        idx = np.nonzero(near)[0]
        dist = np.abs(t_c[idx] - th_b)
        order = np.lexsort((dist, comp[idx]))
        idx = idx[order]
        first = np.unique(comp[idx], return_index=True)[1]
        starts.append((idx[first], th_b))
    for sel, th_b in starts:
        pp, cc = p[sel], comp[sel]
        s, t = s_c[sel].copy(), t_c[sel].copy()
        alive = np.ones(sel.size, bool)
        for _m in range(_CONT_STEPS):
            t_new = th_b + 0.5 * (t - th_b)
            lo_s, hi_s = np.maximum(s - ds, 0.0), np.minimum(s + ds, 1.0)
            ends = grid.kvec_at(np.concatenate([lo_s, hi_s]), np.concatenate([t_new, t_new]))
            c_ends = _degeneracy(*sampler.points(ends, np.concatenate([pp, pp])))[0]
            c_lo, c_hi = c_ends[:pp.size], c_ends[pp.size:]
            alive &= (c_lo * c_hi < 0)
            if not alive.any():
                break
            a = np.nonzero(alive)[0]
            s_n, t_n = _bisect_c(sampler, grid, pp[a], lo_s[a], t_new[a], hi_s[a], t_new[a],
                                 sign_a=np.sign(c_lo[a]), iters=25)
            kv = grid.kvec_at(s_n, t_n)
            e_c = _degeneracy(*sampler.points(kv, pp[a]))[1]
            iv = _classify_points(sampler, kv, pp[a])
            ids = pool.add_samples(kv, pp[a])
            pool.add_intervals(iv, ids, pp[a])
            lo, hi = _band_piece(iv, e_c)
            out["p"].append(pp[a])
            out["comp"].append(cc[a])
            out["lo"].append(np.where(np.isfinite(lo), lo, e_c))
            out["hi"].append(np.where(np.isfinite(hi), hi, e_c))
            out["ids"].append(ids)
            out["kv"].append(kv)
            out["piece_lo"].append(lo)
            out["piece_hi"].append(hi)
            s[a], t[a] = s_n, t_n
    d = 2
    return {k: (np.concatenate(v) if v else (np.zeros((0, d)) if k == "kv" else
                                              np.zeros(0, int if k in ("p", "comp", "ids")
                                                       else float)))
            for k, v in out.items()}
