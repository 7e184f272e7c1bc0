"""The whole-zone critical-ε search: every stable ε of every polarisation, over the whole zone.

For a set of wavevectors the stable ε are the complement of the union of the unstable
ε-intervals of :func:`dispersion.critical.eps_window.classify` (exact at each wavevector).  Over
the continuum of the irreducible zone the search makes that union complete in four steps
(:func:`search`):

1. **grid** — every wavevector of a :class:`~dispersion.critical.zone.ZoneGrid` (|k| and
   direction over the irreducible wedge, the k → 0 limit included);
2. **degeneracy curves** (2D, R from the local pressure) — a complex-ω² band is thin in k
   where the symmetric part of D is degenerate and the small non-symmetric part splits
   the pair: for each ε the unstable patch is a sliver that moves with ε, so grid points
   fall between the slivers.  Where the symmetric part (D + Dᵀ)/2 is degenerate,
   v(ε) = (S_xx − S_yy, 2S_xy)(ε) = v₀ + εv₁ vanishes, so the sign of v₀ × v₁ changes
   across the curve: every grid edge with a sign change is bisected to a curve point,
   points of one cell are chained, chains are continued to the mirror lines where they
   pinch, and each chain's complex band is the hull [min lower root, max upper root]
   of its points' bands (the band varies continuously along the curve);
3. **bubbles** — grid-local minima of min_ε det(D₀ + εD₁)/‖coefficients‖ that stay
   positive on the grid are minimised in k: an unstable patch between grid points;
4. **edges** — every end of every stable interval is moved to the extremum of the
   unstable-interval end that binds it: the grid's discrete local extrema near the edge
   are refined in |k| and direction (golden section, :func:`dispersion.critical.zone.refine`), the
   refined wavevectors are added to the samples and the union recomputed (twice).

The result is exact at every sampled wavevector (so it is never more unstable than the
truth) and converges to the truth as the samples reach the extremisers.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bands import (
    N_EDGE,
    _bubble_indicator,
    _classify_points,
    _complex_runs,
    _curves,
    _local_extrema,
    _sheets,
    _top,
)
from .compiled import edge_reach, running_max
from .eps_window import EPS_TOL, classify, stable_set
from .lines import Lines, refine_lines
from .zone import refine

__all__ = ["search", "SearchResult"]

#: Candidates refined per parameter point for bubbles (per edge: ``bands.N_EDGE``).
N_BUBBLE = 2


@dataclass
class _Pool:
    """Unstable ε-intervals found so far: (param, column, lo, hi) with the sample that
    binds each end (ids into ``kv``/``kp``)."""

    P: int
    ncol: int
    p: list = field(default_factory=list)
    col: list = field(default_factory=list)
    lo: list = field(default_factory=list)
    hi: list = field(default_factory=list)
    id_lo: list = field(default_factory=list)
    id_hi: list = field(default_factory=list)
    kv: list = field(default_factory=list)        # sample wavevectors
    kp: list = field(default_factory=list)        # their parameter points
    n_samples: int = 0
    # hulls (bands made whole between two samples a, b): param, lo, hi, sample ids a, b
    hull: list = field(default_factory=list)

    def add_samples(self, kvec, p):
        ids = self.n_samples + np.arange(len(p))
        self.kv.append(np.asarray(kvec, float))
        self.kp.append(np.asarray(p, int))
        self.n_samples += len(p)
        return ids

    def add_intervals(self, iv, ids, p):
        """Every unstable interval (per column) of classified samples ``iv`` (M, nc);
        consecutive unstable intervals of a sample (each ends where the next starts) as
        one, their union — fewer entries for :meth:`compact` to sort."""
        bad = (~iv.stable & np.isfinite(iv.start)[..., None]).transpose(0, 2, 1)
        edge = np.zeros(bad.shape[:2] + (1,), bool)                     # (M, ncol, nc)
        first = bad & ~np.concatenate([edge, bad[..., :-1]], axis=-1)
        last = bad & ~np.concatenate([bad[..., 1:], edge], axis=-1)
        m, b, i = np.nonzero(first)                 # runs in the same order in both
        j = np.nonzero(last)[2]
        self._add(p[m], b, iv.start[m, i], iv.end[m, j], ids[m], ids[m])

    def _add(self, p, col, lo, hi, id_lo, id_hi):
        for name, v in (("p", p), ("col", col), ("lo", lo), ("hi", hi), ("id_lo", id_lo),
                        ("id_hi", id_hi)):
            getattr(self, name).append(np.asarray(v).ravel())

    def add_bands(self, p, lo, hi, id_lo, id_hi, id_a=None, id_b=None):
        """Intervals unstable for every column (complex bands); with ``id_a``, ``id_b``
        a hull between those two samples (the band is unstable at some wavevector
        between them for every ε of [lo, hi]: :mod:`dispersion.critical.witness`)."""
        n = len(p)
        for b in range(self.ncol):
            self._add(p, np.full(n, b), lo, hi, id_lo, id_hi)
        if id_a is not None and n:
            self.hull.append(np.stack([np.asarray(v, float).ravel() for v in
                                       (p, lo, hi, id_a, id_b)], -1))

    def hulls(self):
        """(H, 5) array: param, lo, hi, sample a, sample b of every hull."""
        return np.concatenate(self.hull) if self.hull else np.zeros((0, 5))

    def samples(self):
        return np.concatenate(self.kv), np.concatenate(self.kp)

    def compact(self):
        """Replace the intervals by their union per (param, column) (with the samples
        that bind each end), so that later merges are cheap."""
        p, col = np.concatenate(self.p), np.concatenate(self.col)
        lo, hi = np.concatenate(self.lo), np.concatenate(self.hi)
        idl, idh = np.concatenate(self.id_lo), np.concatenate(self.id_hi)
        key = p * self.ncol + col
        order = np.lexsort((lo, key))
        key, lo, hi, idl, idh = key[order], lo[order], hi[order], idl[order], idh[order]
        new_key = np.r_[True, key[1:] != key[:-1]]
        cm = running_max(hi, new_key)                     # per (param, column)
        prev = np.r_[-np.inf, cm[:-1]]
        start = new_key | (lo > prev)
        run = np.cumsum(start) - 1
        nrun = run[-1] + 1 if run.size else 0
        r_lo = lo[start]
        r_idl = idl[start]
        # the runs are contiguous in this order: each run's largest upper end
        r_hi = np.maximum.reduceat(hi, np.flatnonzero(start)) if nrun else np.zeros(0)
        at = hi == r_hi[run]
        r_idh = np.full(nrun, -1)
        r_idh[run[at]] = idh[at]
        r_key = key[start]
        self.p, self.col = [r_key // self.ncol], [r_key % self.ncol]
        self.lo, self.hi, self.id_lo, self.id_hi = [r_lo], [r_hi], [r_idl], [r_idh]

    def stable(self, max_intervals=None):
        """The stable set per (param, column) and the wavevectors that bind its ends
        (``max_intervals`` None: every stable interval — at most one more than the
        unstable intervals of a key —, the interval axis as long as the largest count)."""
        p, col = np.concatenate(self.p), np.concatenate(self.col)
        lo, hi = np.concatenate(self.lo), np.concatenate(self.hi)
        idl, idh = np.concatenate(self.id_lo), np.concatenate(self.id_hi)
        key = p * self.ncol + col
        nkey = self.P * self.ncol
        order = np.argsort(key, kind="stable")
        counts = np.bincount(key, minlength=nkey)
        width = max(int(counts.max()) if counts.size else 0, 1)
        rank = np.arange(key.size) - np.repeat(np.cumsum(counts) - counts, counts)
        LO = np.full((nkey, width), np.nan)
        HI = np.full((nkey, width), np.nan)
        IDL = np.full((nkey, width), -1)
        IDH = np.full((nkey, width), -1)
        ks = key[order]
        LO[ks, rank] = lo[order]
        HI[ks, rank] = hi[order]
        IDL[ks, rank] = idl[order]
        IDH[ks, rank] = idh[order]
        cap = width + 1 if max_intervals is None else max_intervals
        r = stable_set(LO, HI, max_intervals=cap, min_width=EPS_TOL)
        if max_intervals is None:
            n_i = max(int(r["count"].max()) if r["count"].size else 0, 1)
            r = {k: (v[..., :n_i] if v.ndim == 2 else v) for k, v in r.items()}
        rows = np.arange(nkey)[:, None]
        r["id_start"] = np.where(r["i_start"] >= 0, IDH[rows, np.maximum(r["i_start"], 0)], -1)
        r["id_end"] = np.where(r["i_end"] >= 0, IDL[rows, np.maximum(r["i_end"], 0)], -1)
        return {k: v.reshape((self.P, self.ncol) + v.shape[1:]) for k, v in r.items()}


@dataclass
class SearchResult:
    """Stable sets per parameter point and column (polarisations, then all branches).

    ``start``, ``end`` (P, ncol, I); ``count`` (P, ncol); ``kv_start``, ``kv_end``
    (P, ncol, I, d): the wavevector binding each end (NaN for ε = 0 and inf); ``samples``
    (kvec (S, d), param (S,)) every wavevector sampled; ``chains``: the degeneracy-curve
    points (kvec, param, lo, hi) of complex bands; ``stats``: counts of the search.
    """

    start: np.ndarray
    end: np.ndarray
    count: np.ndarray
    kv_start: np.ndarray
    kv_end: np.ndarray
    samples: tuple
    chains: tuple
    stats: dict
    D: tuple = ()               # (D0, D1) on the grid, (P, K, d, d)
    iv: object = None           # the grid's Intervals (P, K, ...)
    n_grid: int = 0             # the first n_grid samples are the grid (P·K)
    hulls: np.ndarray = None    # (H, 5): param, lo, hi, sample a, sample b (``_Pool.hulls``)


def _pair_hulls(iv_a, iv_b, p, id_a, id_b, pool):
    """Hulls of the bounded complex runs of pairs of samples (a, b) that carry the same
    number of them (see :func:`_line_hulls`); returns how many were added."""
    lo_a, hi_a, n_a = _complex_runs(iv_a)
    lo_b, hi_b, n_b = _complex_runs(iv_b)
    L, H = np.fmin(lo_a, lo_b), np.fmax(hi_a, hi_b)
    ok = ((n_a == n_b) & (n_a > 0))[:, None] & np.isfinite(L) & np.isfinite(hi_a) \
        & np.isfinite(hi_b) & ((lo_a > 0) == (lo_b > 0))
    A, B = np.broadcast_to(id_a[:, None], L.shape), np.broadcast_to(id_b[:, None], L.shape)
    id_lo = np.where(lo_a <= lo_b, A, B)
    id_hi = np.where(hi_a >= hi_b, A, B)
    prow = np.broadcast_to(p[:, None], L.shape)
    pool.add_bands(prow[ok], L[ok], H[ok], id_lo[ok], id_hi[ok], A[ok], B[ok])
    return int(ok.sum())


def _line_hulls(ivl, lines, ids, pool):
    """Complex bands along each line made whole between consecutive samples: a band that
    is thin in ε at each wavevector but sweeps through ε along the line (a band closing
    onto a mirror line is one) is unstable, somewhere between two samples that carry the
    same number of bounded complex runs, for every ε between the runs' hull.  Returns the
    number of hulls added."""
    P, N = ids.shape
    nb = lines.neighbours[:, 1]
    a = np.nonzero(nb >= 0)[0]
    b = nb[a]
    pp = np.repeat(np.arange(P), a.size)
    ja, jb = np.tile(a, P), np.tile(b, P)
    iv_a = type(ivl)(*(x[pp, ja] for x in ivl))
    iv_b = type(ivl)(*(x[pp, jb] for x in ivl))
    return _pair_hulls(iv_a, iv_b, pp, ids[pp, ja], ids[pp, jb], pool)


def _edge_candidates(r, iv, neighbours, ncol):
    """Samples to refine for every end of every stable interval of ``r``: per column, the
    discrete local extrema (over ``neighbours``) of the unstable end nearest the edge on
    the unstable side, within 0.3·ε + 1e-3 of it; one per (parameter point, sample,
    direction of the move).  ``iv``: the samples' Intervals (P, K, ...)."""
    lo_g, hi_g = iv.start, iv.end                                     # (P, K, nc)
    cands = []
    for b in range(ncol):
        st, en = r["start"][:, b], r["end"][:, b]                     # (P, I)
        mid = np.where(np.isfinite(en), 0.5 * (st + en), 2 * st + 1)
        for which in ("start", "end"):
            edge = st if which == "start" else en
            valid = np.isfinite(edge) & ((edge > 0) if which == "start" else True)
            pe, ie = np.nonzero(valid)
            if pe.size == 0:
                continue
            E = edge[pe, ie]
            ref = mid[pe, ie]
            # start: the largest unstable upper end below the edge; end: the smallest
            # unstable lower end above it
            g = edge_reach(iv.stable, lo_g, hi_g, b, pe, E, start=which == "start")
            if which == "start":
                near = g >= E[:, None] - (0.3 * E[:, None] + 1e-3)
                score = g
            else:
                near = g <= E[:, None] + (0.3 * E[:, None] + 1e-3)
                score = -g
            ext = _local_extrema(g, neighbours, maximum=which == "start")
            rr, cc = _top(ext & near, score, N_EDGE)
            if rr.size:
                cands.append((pe[rr], np.full(rr.size, b), cc, ref[rr],
                              np.full(rr.size, which == "start")))
    if not cands:
        return None
    cp, cb, cj, cref, cup = (np.concatenate(x) for x in zip(*cands))
    # one refinement per (parameter point, sample, direction of the move): the refined
    # wavevector is then classified exactly for every column
    _, first = np.unique(np.stack([cp, cj, cup]), axis=1, return_index=True)
    return cp[first], cb[first], cj[first], cref[first], cup[first]


def _edge_objective(sampler, cp, cb, cref, cup):
    """f(kvec): how far instability of column ``cb`` reaches up from below ``cref`` (the
    middle of the stable interval; ``cup``) or down from above it (negated)."""
    def f_e(kv):
        iv = _classify_points(sampler, kv, cp)
        bad = ~iv.stable[np.arange(cp.size), :, cb] & np.isfinite(iv.start)
        # an interval across the middle counts too
        up = np.where(bad & (iv.start < cref[:, None]), iv.end, -np.inf).max(-1)
        dn = np.where(bad & (iv.end > cref[:, None]), iv.start, np.inf).min(-1)
        up, dn = np.minimum(up, 2 * cref + 1), np.maximum(dn, 0.0)
        return np.where(cup, up, -dn)
    return f_e


# --------------------------------------------------------------------------------------
# --------------------------------------------------------------------------------------
# the search
# --------------------------------------------------------------------------------------
def search(sampler, grid, *, refine_iters=20, max_intervals=None, rounds=2) -> SearchResult:
    """Stable ε sets of every polarisation at every parameter point of ``sampler`` over
    the wavevectors of ``grid`` and everything the four steps add (module docstring)."""
    P, K = sampler.P, grid.K
    kvg = grid.kvec
    D0, D1 = sampler.grid(kvg)                                      # (P, K, d, d)
    kh = kvg / np.maximum(np.linalg.norm(kvg, axis=1), 1e-300)[:, None]
    ivg = classify(D0, D1, kh, symmetric=sampler.symmetric)          # (P, K, nc[, ncol])
    ncol = ivg.stable.shape[-1]
    pool = _Pool(P, ncol)
    pp = np.repeat(np.arange(P), K)
    ids = pool.add_samples(np.tile(kvg, (P, 1)), pp)
    flat = type(ivg)(*(a.reshape((P * K,) + a.shape[2:]) for a in ivg))
    pool.add_intervals(flat, ids, pp)
    pool.compact()
    stats = {"grid_points": int(K), "parameter_points": int(P)}
    chains = (np.zeros((0, grid.u.shape[1])), np.zeros(0, int), np.zeros(0), np.zeros(0))
    if not sampler.symmetric and sampler.model == "full":
        stats.update(_sheets(sampler, grid, ivg, pool, refine_iters))
        if sampler.dim == 2:
            chains, st = _curves(sampler, grid, D0, D1, pool, refine_iters)
            stats.update(st)
    # bubbles
    w = _bubble_indicator(D0, D1, sampler.symmetric)                 # (P, K)
    cand = _local_extrema(w, grid.neighbours, maximum=False) & (w > 0)
    rows, cols = _top(cand, -w, N_BUBBLE)
    if rows.size:
        def f_b(kv, rows=rows):
            return -_bubble_indicator(*sampler.points(kv, rows), sampler.symmetric)
        kv_b, _ = refine(grid, f_b, grid.kvec[cols], iters=refine_iters)
        iv = _classify_points(sampler, kv_b, rows)
        pool.add_intervals(iv, pool.add_samples(kv_b, rows), rows)
    stats["bubbles"] = int(rows.size)
    # the wedge's boundary lines, just inside (complex bands that close onto them)
    lines = Lines.build(grid) if sampler.dim > 1 else None
    ivl = None
    if lines is not None:
        kvl = lines.kvec
        ivl = classify(*sampler.grid(kvl), kvl / np.linalg.norm(kvl, axis=1)[:, None],
                       symmetric=sampler.symmetric)                   # (P, N, ...)
        pl = np.repeat(np.arange(P), lines.N)
        flat = type(ivl)(*(a.reshape((P * lines.N,) + a.shape[2:]) for a in ivl))
        ids_l = pool.add_samples(np.tile(kvl, (P, 1)), pl)
        pool.add_intervals(flat, ids_l, pl)
        stats["line_hulls"] = _line_hulls(ivl, lines, ids_l.reshape(P, lines.N), pool)
        pool.compact()
        stats["line_points"] = int(lines.N)
    # edges
    n_edge = 0
    for _ in range(rounds):
        r = pool.stable(max_intervals)
        found = False
        for iv_s, nbrs, where in ((ivg, grid.neighbours, "grid"),
                                  (ivl, None if lines is None else lines.neighbours, "lines")):
            if iv_s is None:
                continue
            cands = _edge_candidates(r, iv_s, nbrs, ncol)
            if cands is None:
                continue
            found = True
            cp, cb, cj, cref, cup = cands
            n_edge += cp.size
            f_e = _edge_objective(sampler, cp, cb, cref, cup)
            if where == "grid":
                kv_e, _ = refine(grid, f_e, grid.kvec[cj], iters=refine_iters,
                                 sweeps=(1.0, 0.5, 0.25) if grid.scan else (1.0,))
            else:
                kv_e, _ = refine_lines(lines, f_e, lines.line[cj], lines.x.ravel()[cj],
                                       iters=refine_iters)
            iv = _classify_points(sampler, kv_e, cp)
            ids_e = pool.add_samples(kv_e, cp)
            pool.add_intervals(iv, ids_e, cp)
            if where == "lines":        # the band swept between the seed and its end
                seed = type(ivl)(*(a[cp, cj] for a in ivl))
                stats["line_hulls"] += _pair_hulls(seed, iv, cp, ids_l.reshape(P, -1)[cp, cj],
                                                   ids_e, pool)
        if not found:
            break
    stats["edge_refinements"] = int(n_edge)
    r = pool.stable(max_intervals)
    kv_all, _ = pool.samples()

    def kv_of(ids):
        out = np.full(ids.shape + (kv_all.shape[1],), np.nan)
        ok = ids >= 0
        out[ok] = kv_all[ids[ok]]
        return out
    stats["samples"] = int(pool.n_samples)
    return SearchResult(r["start"], r["end"], r["count"], kv_of(r["id_start"]),
                        kv_of(r["id_end"]), pool.samples(), chains, stats, (D0, D1), ivg,
                        P * K, pool.hulls())
