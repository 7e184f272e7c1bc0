"""The boundary of the irreducible wedge, searched explicitly: mirror lines and the zone edge.

On a mirror line of the wedge (and on the zone edge) D is diagonal in the line's frame,
so with R from the local pressure two eigenvalues there only *cross*; a distance t off
the line the coupling is O(t) and the crossing at ε_s(k) opens into a complex band
[ε_s − c·t, ε_s + c·t].  Such a band *closes onto the line*: its end over the zone is the
limit t → 0 (ε_s at the line), which no grid of directions reaches — the grid's nearest
direction (t = one angular step) sees a band whose end differs by O(t²) and whose
extent in k is a sliver between radial levels.

Here every boundary line is sampled **just inside** the wedge, at an offset
:data:`DELTA` (rad off a mirror line; a fraction of k_BZ inside the zone edge): the
band's end is then reached to O(c·DELTA) ≈ 1e-10, far inside the search's tolerance,
and its extent in k along the line is wide (the band exists wherever the coupling has
the right sign), so the line's samples see it.  Every end of every stable interval is
then moved along each line (1D golden section, :func:`refine_lines`) to the extremum of
the unstable end that binds it.

2D scans: the two mirror lines θ = θ_min + DELTA, θ_max − DELTA (radial, at the grid's
levels) and the zone edge at |k| = (1 − DELTA) k_BZ(θ) (at the grid's angles).  3D
scans: the radial lines along every direction of the irreducible triangle's edges,
moved DELTA toward the triangle's centre.  Grids over the whole zone (a prestress
breaks the point symmetry) or along given directions have no mirror lines here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .zone import S0, golden

__all__ = ["Lines", "DELTA", "refine_lines"]

#: Offset of the line samples inside the wedge (rad, or a fraction of k_BZ).
DELTA = 1e-3


@dataclass
class Lines:
    """Points along the wedge's boundary lines, ``j = l·n + i`` (line l, position i).

    ``radial`` (L,) bool: the line runs in |k| along the fixed unit vector ``u[l]``
    (position x = |k|/k_BZ); otherwise it is the 2D zone edge (x = the angle θ, at
    |k| = (1 − DELTA)·k_BZ(θ)).  ``x`` (L, n) the sampled positions, ``xlo``/``xhi`` (L,)
    their range and ``step`` (L,) the sampling step.
    """

    lattice: object
    radial: np.ndarray
    u: np.ndarray
    x: np.ndarray
    xlo: np.ndarray
    xhi: np.ndarray
    step: np.ndarray

    @property
    def n(self):
        return self.x.shape[1]

    @property
    def N(self):
        return self.x.size

    @property
    def line(self):
        return np.repeat(np.arange(self.radial.size), self.n)

    def kvec_at(self, line, x):
        """Wavevectors (M, d) at positions x (M,) of lines ``line`` (M,)."""
        line = np.asarray(line, int)
        x = np.asarray(x, float)
        rad = self.radial[line]
        u = self.u[line].copy()
        if self.u.shape[1] == 2:
            th = np.where(rad, 0.0, x)
            u = np.where(rad[:, None], u, np.stack([np.cos(th), np.sin(th)], -1))
        s = np.where(rad, x, 1.0 - DELTA)
        return u * (s * self.lattice.brillouin_kmax(u))[:, None]

    @property
    def kvec(self):
        return self.kvec_at(self.line, self.x.ravel())

    @property
    def neighbours(self):
        """(N, 2): the previous and next point on the same line (−1: none)."""
        j = np.arange(self.N).reshape(self.x.shape)
        prev = np.pad(j[:, :-1], ((0, 0), (1, 0)), constant_values=-1)
        nxt = np.pad(j[:, 1:], ((0, 0), (0, 1)), constant_values=-1)
        return np.stack([prev.ravel(), nxt.ravel()], -1)

    @classmethod
    def build(cls, grid):
        """The boundary lines of a :class:`~dispersion.critical.zone.ZoneGrid` scan over
        the irreducible wedge (None for other grids: no mirror lines to search)."""
        lat = grid.lattice
        dim = lat.dim
        if not grid.scan or dim == 1:
            return None
        ns = grid.ns
        xs = np.concatenate([[S0], grid.s[1:]])
        if dim == 2:
            th0, th1 = float(grid.dirs[0]), float(grid.dirs[-1])
            w0, w1 = (float(w) for w in lat.wedge)
            if not (np.isclose(th0, w0) and np.isclose(th1, w1)) or grid.ndir < 2:
                return None                          # the whole zone: no mirror lines
            ths = np.array([th0 + DELTA, th1 - DELTA])
            u = np.stack([np.cos(ths), np.sin(ths)], -1)
            n = max(ns, grid.ndir)
            xr = np.interp(np.linspace(0, ns - 1, n), np.arange(ns), xs)
            xa = np.linspace(th0, th1, n)
            x = np.stack([xr, xr, xa])
            u = np.concatenate([u, np.zeros((1, 2))])
            radial = np.array([True, True, False])
            xlo = np.array([S0, S0, th0])
            xhi = np.array([1.0, 1.0, th1])
            step = np.array([1.0 / (ns - 1), 1.0 / (ns - 1), grid.dtheta])
            return cls(lat, radial, u, x, xlo, xhi, step)
        # 3D: the edges of the irreducible triangle (its grid's boundary directions)
        a, b, c = (np.asarray(v, float) for v in lat.wedge)
        m = int(round((np.sqrt(8 * grid.ndir + 1) - 3) / 2))        # ndir = (m+1)(m+2)/2
        if (m + 1) * (m + 2) // 2 != grid.ndir or m < 1:
            return None                              # the whole zone (rotated triangles)
        ij = [(i, j) for i in range(m + 1) for j in range(m + 1 - i)]
        edge = np.array([i == 0 or j == 0 or i + j == m for i, j in ij])
        centre = (a / np.linalg.norm(a) + b / np.linalg.norm(b) + c / np.linalg.norm(c))
        centre /= np.linalg.norm(centre)
        u = grid.u[edge]
        toward = centre - np.sum(centre * u, -1)[:, None] * u
        nt = np.linalg.norm(toward, axis=-1)[:, None]
        u = u + DELTA * np.where(nt > 1e-12, toward / np.maximum(nt, 1e-300), 0.0)
        u /= np.linalg.norm(u, axis=-1)[:, None]
        L = u.shape[0]
        x = np.broadcast_to(xs, (L, ns)).copy()
        return cls(lat, np.ones(L, bool), u, x, np.full(L, S0), np.ones(L),
                   np.full(L, 1.0 / (ns - 1)))


def refine_lines(lines, f, line, x0, *, iters, sweeps=(1.0, 0.5, 0.25)):
    """Move positions ``x0`` on lines ``line`` to where f (kvec (M, d) → (M,)) is largest:
    golden section within ±frac·step of the current position for each frac of ``sweeps``
    (the best point so far kept, so never worse than the start).  Returns (kvec, f)."""
    line = np.asarray(line, int)
    x = np.asarray(x0, float).copy()
    best = f(lines.kvec_at(line, x))
    if x.size == 0 or iters == 0:
        return lines.kvec_at(line, x), best
    for frac in sweeps:
        d = frac * lines.step[line]
        lo = np.maximum(x - d, lines.xlo[line])
        hi = np.minimum(x + d, lines.xhi[line])
        xb, vb = golden(lambda xx: f(lines.kvec_at(line, xx)), lo, hi, iters)
        better = vb > best
        x = np.where(better, xb, x)
        best = np.where(better, vb, best)
    return lines.kvec_at(line, x), best
