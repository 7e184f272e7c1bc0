"""Measures of the colliding rings computed from particle positions (used by the ``rings``
scene's ``finish`` and by ``studies.rings``): fragments, crack opening, diameters.

* **fragments** — connected components of the graph whose links join particles of the
  same ring closer than ``link`` × Δp; a component of at least ``min_size`` particles is a
  fragment, smaller ones are debris (counted in particles).  The intact square grid links
  at Δp (axis) and √2 Δp (diagonal): ``link`` = 1.5 keeps both (the diagonal bonds up to
  6 % stretch, the axis bonds up to 50 %), and a pair that has opened by more than
  0.5 Δp beyond the axis spacing is no longer linked; the largest hoop and bending strains
  the intact rings reach are a few per cent (measured: ``strain_max`` of the scene), so
  an intact ring is one component and a crack must open by about half a particle spacing
  to split it.
* **crack opening** — the largest stretch |x_a − x_b| − |x_a⁰ − x_b⁰| of the initial
  links (pairs of one ring closer than ``link`` × Δp at t = 0) among the particles of
  fragments (debris excluded): a Lagrangian measure, which also sees a crack that has
  opened and closed again as the stretch going up and down (it also sees particles
  sliding past each other, e.g. along the contact surface); **broken links** counts the
  initial links now longer than ``link`` × Δp (local damage, with or without a split).
* **diameters** — the extent of each ring's fragment particles along the collision axis
  (the paper's horizontal diameter) and across it (vertical), in the frame of the
  (possibly rotated) scene.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["ring_fragments", "initial_bonds", "crack_opening", "diameters", "nn_strain",
           "broken_links"]


def _components(x, radius):
    n = x.shape[0]
    if n == 0:
        return 0, np.zeros(0, np.intp)
    p = cKDTree(x).query_pairs(radius, output_type="ndarray")
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n)) if len(p) else \
        coo_matrix((n, n))
    return connected_components(g, directed=False)


def ring_fragments(x, ring, n_rings, link, dp, min_size):
    """Per ring: the number of fragments, the number of debris particles, and a boolean
    (N,) mask of the particles in fragments.

    Examples
    --------
    Two 3×3 blocks 2Δp apart and a lone particle: two fragments (min_size 5) and 1 debris.

    >>> g = np.stack(np.meshgrid(np.arange(3.0), np.arange(3.0)), -1).reshape(-1, 2)
    >>> x = np.vstack([g, g + [5.0, 0.0], [[20.0, 0.0]]])
    >>> f, deb, keep = ring_fragments(x, np.zeros(19, int), 1, 1.5, 1.0, 5)
    >>> f.tolist(), deb.tolist(), int(keep.sum())
    ([2], [1], 18)
    """
    frag = np.zeros(n_rings, np.int32)
    debris = np.zeros(n_rings, np.int32)
    keep = np.zeros(x.shape[0], bool)
    for r in range(n_rings):
        idx = np.flatnonzero(ring == r)
        nc, lab = _components(x[idx], link * dp)
        sizes = np.bincount(lab, minlength=nc)
        big = sizes >= min_size
        frag[r] = int(np.sum(big))
        debris[r] = int(np.sum(sizes[~big]))
        keep[idx] = big[lab]
    return frag, debris, keep


def initial_bonds(x0, ring, link, dp):
    """(i, j, length) of the initial links: pairs of one ring closer than link × Δp."""
    p = cKDTree(x0).query_pairs(link * dp, output_type="ndarray")
    p = p[ring[p[:, 0]] == ring[p[:, 1]]]
    i, j = p[:, 0], p[:, 1]
    return i, j, np.linalg.norm(x0[i] - x0[j], axis=1)


def crack_opening(x, bonds, ring, n_rings, keep):
    """Per ring: the largest stretch of an initial link between two fragment particles."""
    i, j, L0 = bonds
    ok = keep[i] & keep[j]
    stretch = np.linalg.norm(x[i] - x[j], axis=1) - L0
    out = np.zeros(n_rings)
    for r in range(n_rings):
        s = stretch[ok & (ring[i] == r)]
        out[r] = float(s.max()) if s.size else 0.0
    return out


def diameters(x, ring, n_rings, axis, keep):
    """Per ring: (extent along ``axis``, extent across it) of the fragment particles."""
    axis = np.asarray(axis, float)
    across = np.array([-axis[1], axis[0]])
    a, c = x @ axis, x @ across
    ax = np.zeros(n_rings)
    tr = np.zeros(n_rings)
    for r in range(n_rings):
        sel = keep & (ring == r)
        if np.any(sel):
            ax[r] = float(np.ptp(a[sel]))
            tr[r] = float(np.ptp(c[sel]))
    return ax, tr


def nn_strain(x, bonds, keep):
    """Largest |relative change| of the initial links' lengths among fragment particles
    (the strain an intact ring reaches, for the link threshold's margin)."""
    i, j, L0 = bonds
    ok = keep[i] & keep[j]
    if not np.any(ok):
        return 0.0
    return float(np.max(np.abs(np.linalg.norm(x[i[ok]] - x[j[ok]], axis=1) / L0[ok] - 1)))


def broken_links(x, bonds, ring, n_rings, length):
    """Per ring: the number of initial links now longer than ``length``."""
    i, j, _ = bonds
    br = np.linalg.norm(x[i] - x[j], axis=1) > length
    return np.bincount(ring[i][br], minlength=n_rings).astype(np.int32)
