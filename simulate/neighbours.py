"""Neighbour search: i<j pair index arrays within a radius, open or periodic boxes.

Two interchangeable back-ends return the same pairs, sorted by i (then j for
``kdtree``), which keeps the compiled pair loops' memory access local:

* ``cells`` — a compiled cell list (numba): particles binned into cells of at least the
  search radius, each particle scanning the 3^d neighbouring cells for partners b > a
  (periodic axes with fewer than three cells are one cell wide, so no pair is found
  twice); two passes (count, fill), parallel over particles;
* ``kdtree`` — :class:`scipy.spatial.cKDTree` ``query_pairs`` (``boxsize`` for
  periodic boxes), then sorted.

Timings (``python -m benchmarks.bench_simulate``) are in the README's Speed section;
:class:`VerletList` adds a skin so that the search is repeated only when some particle
has moved more than half the skin.
"""
from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import cKDTree

from .parallel import Variants, chunks, jit

__all__ = ["find_pairs", "minimum_image", "cell_order", "VerletList", "BACKENDS",
           "DEFAULT_BACKEND"]

BACKENDS = ("cells", "kdtree")
DEFAULT_BACKEND = "cells"


def minimum_image(dx, box):
    """Wrap separation vectors ``dx`` (..., d) into the periodic box (None: open)."""
    if box is None:
        return dx
    box = np.asarray(box, dtype=float)
    return dx - box * np.round(dx / box)


def _check(x, radius, box):
    x = np.asarray(x, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"positions must be an (N, dim) array, got shape {x.shape}")
    if not np.isfinite(radius) or radius <= 0:
        raise ValueError(f"search radius must be positive and finite, got {radius!r}")
    if box is not None:
        box = np.asarray(box, dtype=float)
        if box.shape != (x.shape[1],) or np.any(box <= 0):
            raise ValueError(f"box must be {x.shape[1]} positive lengths, got {box!r}")
        if np.any(box < 2 * radius):
            raise ValueError(f"periodic box {box.tolist()} is smaller than twice the search "
                             f"radius {radius!r}: the minimum image would be ambiguous")
    return x, box


def _kdtree(x, radius, box):
    if box is not None:
        xw = np.mod(x, box)
        xw = np.where(xw >= box, 0.0, xw)             # mod can return box for tiny negatives
        tree = cKDTree(xw, boxsize=box)
    else:
        tree = cKDTree(x)
    p = tree.query_pairs(radius, output_type="ndarray")
    if p.size == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    i, j = p[:, 0].astype(np.intp), p[:, 1].astype(np.intp)
    swap = i > j
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    order = np.lexsort((j, i))
    return i[order], j[order]


@jit
def _bin(x, box, lo, size, ncell):
    """Cell of every particle (flat index), particles sorted by cell, cell starts."""
    n, d = x.shape
    flat = np.empty(n, np.int64)
    stride = 1
    cc = np.zeros(n, np.int64)
    for k in range(d):
        for a in range(n):
            xk = x[a, k]
            if box[k] > 0:
                xk = xk - box[k] * np.floor(xk / box[k])
            c = int((xk - lo[k]) // size[k])
            c = min(max(c, 0), ncell[k] - 1)
            cc[a] += c * stride
        stride *= ncell[k]
    flat[:] = cc
    counts = np.zeros(stride + 1, np.int64)
    for a in range(n):
        counts[flat[a] + 1] += 1
    for c in range(stride):
        counts[c + 1] += counts[c]
    order = np.empty(n, np.int64)
    fill = counts[:-1].copy()
    for a in range(n):
        order[fill[flat[a]]] = a
        fill[flat[a]] += 1
    return flat, order, counts


@jit
def _scan(a, x, box, radius2, ncell, flat, order, start, out_j, pos, count_only):
    """Partners b > a of particle a in the 3^d cells around it; returns their number
    (and writes them to out_j[pos:] unless ``count_only``)."""
    d = x.shape[1]
    rest = flat[a]
    c0 = rest % ncell[0]
    rest //= ncell[0]
    c1 = rest % ncell[1] if d > 1 else 0
    rest = rest // ncell[1] if d > 1 else rest
    c2 = rest % ncell[2] if d > 2 else 0
    found = 0
    for t in range(3**d):
        cell = 0
        stride = 1
        ok = True
        tt = t
        for k in range(d):
            off = tt % 3 - 1
            tt //= 3
            ck = (c0 if k == 0 else (c1 if k == 1 else c2)) + off
            if box[k] > 0 and ncell[k] >= 3:
                ck = ck % ncell[k]
            elif box[k] > 0:                        # periodic, one cell wide: offset 0 only
                if off != 0:
                    ok = False
                    break
            elif ck < 0 or ck >= ncell[k]:
                ok = False
                break
            cell += ck * stride
            stride *= ncell[k]
        if not ok:
            continue
        for q in range(start[cell], start[cell + 1]):
            b = order[q]
            if b <= a:
                continue
            r2 = 0.0
            for k in range(d):
                dxk = x[a, k] - x[b, k]
                if box[k] > 0:
                    dxk -= box[k] * np.round(dxk / box[k])
                r2 += dxk * dxk
            if r2 < radius2:
                if not count_only:
                    out_j[pos + found] = b
                found += 1
    return found


def _cell_pairs_body(x, box, radius, lo, size, ncell, nchunk):
    n = x.shape[0]
    flat, order, start = _bin(x, box, lo, size, ncell)
    r2 = radius * radius
    cnt = np.zeros(n + 1, np.int64)
    dummy = np.empty(0, np.int64)
    for a in numba.prange(n):
        cnt[a + 1] = _scan(a, x, box, r2, ncell, flat, order, start, dummy, 0, True)
    for a in range(n):
        cnt[a + 1] += cnt[a]
    i = np.empty(cnt[n], np.int64)
    j = np.empty(cnt[n], np.int64)
    for a in numba.prange(n):
        _scan(a, x, box, r2, ncell, flat, order, start, j, cnt[a], False)
        for p in range(cnt[a], cnt[a + 1]):
            i[p] = a
    return i, j


_cell_pairs = Variants(_cell_pairs_body, "cells")


def _cells(x, radius, box):
    n, d = x.shape
    if box is not None:
        ncell = np.maximum((box // radius).astype(np.int64), 1)
        ncell = np.where(ncell < 3, 1, ncell)           # < 3 cells: one cell, no double count
        size = box / ncell
        lo = np.zeros(d)
        boxa = np.asarray(box, float)
    else:
        lo = x.min(axis=0) if n else np.zeros(d)
        ncell = np.maximum(((x.max(axis=0) - lo) // radius).astype(np.int64) + 1, 1) if n \
            else np.ones(d, np.int64)
        size = np.full(d, float(radius))
        boxa = np.zeros(d)
    nchunk = chunks(8 * n)                          # threads of the prange over particles
    return _cell_pairs(np.ascontiguousarray(x, dtype=float), boxa, float(radius), lo,
                       size.astype(float), ncell, nchunk)


def cell_order(x, radius, *, box=None):
    """A permutation of the particles that sorts them by the cell list's cell (cells of
    at least ``radius``, row-major, x fastest; stable within a cell).

    Particles sorted this way keep the pair loops' memory access local (the partners of
    particle a are then near a in memory).  The scenes build their particles in lattice
    order, which is already local; a flow that mixes its particles, or a scene that
    builds them in another order, can apply it (``benchmarks/bench_simulate.py
    --profile`` measures what it recovers on a shuffled disk).

    Examples
    --------
    >>> cell_order(np.array([[0.9], [0.1], [0.5]]), 0.3).tolist()
    [1, 2, 0]
    """
    x, box = _check(x, radius, box)
    if x.shape[0] == 0:
        return np.zeros(0, np.intp)
    n, d = x.shape
    if box is not None:
        ncell = np.maximum((box // radius).astype(np.int64), 1)
        size, lo, boxa = box / ncell, np.zeros(d), np.asarray(box, float)
    else:
        lo = x.min(axis=0)
        ncell = ((x.max(axis=0) - lo) // radius).astype(np.int64) + 1
        size, boxa = np.full(d, float(radius)), np.zeros(d)
    flat, order, _ = _bin(np.ascontiguousarray(x), boxa, lo, size.astype(float), ncell)
    return order.astype(np.intp)


def find_pairs(x, radius, *, box=None, backend=DEFAULT_BACKEND):
    """All pairs (i, j), i < j, with minimum-image distance below ``radius``.

    Parameters
    ----------
    x : (N, dim) array
        Positions.
    radius : float
        Search radius (same units as x).
    box : sequence of float, optional
        Periodic box lengths (the box starts at the origin); None for open space.
    backend : {"cells", "kdtree"}

    Returns
    -------
    i, j : integer arrays of equal length with i < j, sorted by i.

    Examples
    --------
    >>> i, j = find_pairs(np.array([[0.1], [0.9], [0.5]]), 0.3, box=[1.0])
    >>> sorted(zip(i.tolist(), j.tolist()))
    [(0, 1)]
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown neighbour backend {backend!r}; choose one of {BACKENDS}")
    x, box = _check(x, radius, box)
    return (_kdtree if backend == "kdtree" else _cells)(x, radius, box)


@jit
def _max_moved2(x, x0, box):
    """max_a |x_a − x0_a|² (minimum image along box > 0), one pass."""
    n, d = x.shape
    out = 0.0
    for a in range(n):
        s = 0.0
        for k in range(d):
            dk = x[a, k] - x0[a, k]
            if box[k] > 0:
                dk -= box[k] * np.round(dk / box[k])
            s += dk * dk
        out = max(out, s)
    return out


class VerletList:
    """Pair list with a skin: searches at ``radius + skin``, reuses it until some
    particle has moved more than ``skin / 2`` since the last search.

    Parameters
    ----------
    skin : float
        Extra search distance (units of x); 0 searches every call.
    backend : {"cells", "kdtree"}
    search : callable, optional
        ``search(x, radius, box=, backend=) -> (i, j)``; default :func:`find_pairs`.
    """

    def __init__(self, *, skin=0.0, backend=DEFAULT_BACKEND, search=None):
        if not np.isfinite(skin) or skin < 0:
            raise ValueError(f"skin must be >= 0, got {skin!r}")
        if backend not in BACKENDS:
            raise ValueError(f"unknown neighbour backend {backend!r}; choose one of {BACKENDS}")
        self.skin = float(skin)
        self.backend = backend
        self._search = find_pairs if search is None else search
        self._x0 = None
        self._pairs = None
        self._radius = None
        self.searches = 0

    @property
    def n_pairs(self) -> int:
        """Pairs of the last search (within radius + skin; 0 before any)."""
        return 0 if self._pairs is None else int(self._pairs[0].size)

    @property
    def radius(self):
        """Radius of the last search (search radius + skin), None before the first."""
        return self._radius

    def pairs(self, x, radius, *, box=None):
        """Candidate pairs (i, j) containing every pair closer than ``radius``."""
        if self._x0 is not None and self._x0.shape == x.shape and radius <= self._radius:
            L = np.zeros(x.shape[1]) if box is None else np.asarray(box, float)
            if _max_moved2(x, self._x0, L) < (0.5 * (self._radius - radius)) ** 2:
                return self._pairs
        r = radius + self.skin
        self._pairs = self._search(x, r, box=box, backend=self.backend)
        self._x0 = np.array(x, copy=True)
        self._radius = r
        self.searches += 1
        return self._pairs
