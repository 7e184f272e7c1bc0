"""Neighbour search: i<j pair index arrays within a radius, open or periodic boxes.

Two interchangeable back-ends return the same pairs:

* ``kdtree`` — :class:`scipy.spatial.cKDTree` ``query_pairs`` (``boxsize`` for
  periodic boxes);
* ``cells`` — a vectorised numpy cell list (sort by cell, half stencil, pair
  blocks built with ``np.repeat``).

Measured with ``benchmarks/bench_simulate.py`` on this 2-core machine (load
≈ 2 from other jobs; 2D, radius 2.6, one particle per unit area): 2 000
particles, ~20 000 pairs: kdtree 1.5 ms (periodic 2.4 ms), cells 7.0 ms
(8.3 ms); 40 000 particles: kdtree 38 ms (47 ms), cells 138 ms (170 ms).
``kdtree`` is the default; with the Verlet skin the disk searches 40–84 times
in 1 000 steps.  :class:`VerletList` adds a skin so that the search
is repeated only when some particle has moved more than half the skin.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["find_pairs", "minimum_image", "VerletList", "BACKENDS"]

BACKENDS = ("kdtree", "cells")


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
    return np.where(swap, j, i), np.where(swap, i, j)


def _cells(x, radius, box):
    n, d = x.shape
    if box is not None:
        xw = np.mod(x, box)
        ncell = np.maximum((box // radius).astype(int), 1)
        size = box / ncell
        lo = np.zeros(d)
    else:
        lo = x.min(axis=0)
        ncell = np.maximum(((x.max(axis=0) - lo) // radius).astype(int) + 1, 1)
        size = np.full(d, radius)
        xw = x
    c = np.minimum(((xw - lo) // size).astype(np.intp), ncell - 1)
    strides = np.cumprod(np.r_[1, ncell[:-1]])
    flat = c @ strides
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=int(np.prod(ncell)))
    start = np.r_[0, np.cumsum(counts)[:-1]]
    ii, jj = [], []
    # full stencil (3^d neighbouring cells); keep i<j afterwards
    stencil = np.stack(np.meshgrid(*([np.arange(-1, 2)] * d), indexing="ij"), -1).reshape(-1, d)
    for off in stencil:                                # at most 27 vectorised passes
        cn = c + off
        if box is not None:
            cn = np.mod(cn, ncell)
            valid = np.ones(n, bool)
        else:
            valid = np.all((cn >= 0) & (cn < ncell), axis=1)
        cf = np.where(valid, np.clip(cn, 0, ncell - 1) @ strides, 0)
        cnt = np.where(valid, counts[cf], 0)
        a = np.repeat(np.arange(n), cnt)
        base = np.repeat(start[cf] - np.r_[0, np.cumsum(cnt)[:-1]], cnt)
        b = order[np.arange(cnt.sum()) + base]
        keep = a < b
        ii.append(a[keep])
        jj.append(b[keep])
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    if box is not None and np.any(ncell < 3):
        key = np.unique(i * n + j)                     # small boxes revisit cells
        i, j = key // n, key % n
    dx = minimum_image(x[i] - x[j], box)
    keep = np.einsum("ij,ij->i", dx, dx) < radius**2
    return i[keep], j[keep]


def find_pairs(x, radius, *, box=None, backend="kdtree"):
    """All pairs (i, j), i < j, with minimum-image distance below ``radius``.

    Parameters
    ----------
    x : (N, dim) array
        Positions.
    radius : float
        Search radius (same units as x).
    box : sequence of float, optional
        Periodic box lengths (the box starts at the origin); None for open space.
    backend : {"kdtree", "cells"}

    Returns
    -------
    i, j : integer arrays of equal length with i < j.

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


class VerletList:
    """Pair list with a skin: searches at ``radius + skin``, reuses it until some
    particle has moved more than ``skin / 2`` since the last search.

    Parameters
    ----------
    skin : float
        Extra search distance (units of x); 0 searches every call.
    backend : {"kdtree", "cells"}
    """

    def __init__(self, *, skin=0.0, backend="kdtree"):
        if not np.isfinite(skin) or skin < 0:
            raise ValueError(f"skin must be >= 0, got {skin!r}")
        if backend not in BACKENDS:
            raise ValueError(f"unknown neighbour backend {backend!r}; choose one of {BACKENDS}")
        self.skin = float(skin)
        self.backend = backend
        self._x0 = None
        self._pairs = None
        self._radius = None
        self.searches = 0

    @property
    def radius(self):
        """Radius of the last search (search radius + skin), None before the first."""
        return self._radius

    def pairs(self, x, radius, *, box=None):
        """Candidate pairs (i, j) containing every pair closer than ``radius``."""
        if self._x0 is not None and self._x0.shape == x.shape and radius <= self._radius:
            moved = minimum_image(x - self._x0, box)
            if np.max(np.einsum("ij,ij->i", moved, moved), initial=0.0) < (
                    0.5 * (self._radius - radius)) ** 2:
                return self._pairs
        r = radius + self.skin
        self._pairs = find_pairs(x, r, box=box, backend=self.backend)
        self._x0 = np.array(x, copy=True)
        self._radius = r
        self.searches += 1
        return self._pairs
