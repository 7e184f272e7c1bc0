"""Bravais lattices of SPH particles: chain, square, hexagonal, simple cubic, BCC, FCC.

Every lattice is scaled so that the nearest-neighbour distance is Δp = 1, the
spacing that enters the artificial-pressure ratio f = W(r)/W(Δp) (Monaghan 2000
eq. 2.3).  The particle volume V (the area per particle in 2D) then follows:
1 for chain, square and simple cubic, √3/2 for hexagonal, 4/(3√3) for BCC and
1/√2 for FCC.  Each lattice also knows its irreducible wedge of propagation
directions, used by the critical-ε scans.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

__all__ = ["Lattice", "get_lattice", "LATTICES", "direction_vector"]


@dataclass(frozen=True, eq=False)
class Lattice:
    """A Bravais lattice with one particle per primitive cell.

    Parameters
    ----------
    name : str
    basis : sympy.Matrix
        Primitive vectors as rows, exact, with nearest-neighbour distance 1.
    wedge : tuple
        2D: ``(theta_min, theta_max)`` in radians of the irreducible wedge;
        3D: the three corner directions of the irreducible spherical triangle;
        1D: ``()``.

    Examples
    --------
    >>> lat = get_lattice("hexagonal")
    >>> round(lat.volume, 6)
    0.866025
    >>> len(lat.offsets(1.01))            # six nearest neighbours
    6
    """

    name: str
    basis: sp.Matrix
    wedge: tuple

    @property
    def dim(self) -> int:
        return self.basis.shape[0]

    @functools.cached_property
    def vectors(self) -> np.ndarray:
        """Primitive vectors (rows) as a float array."""
        return np.array(self.basis.evalf(17).tolist(), dtype=float)

    @functools.cached_property
    def volume(self) -> float:
        """Volume (area, length) per particle in units of Δp^d."""
        return float(abs(self.basis.det()))

    @functools.cached_property
    def reciprocal(self) -> np.ndarray:
        """Reciprocal primitive vectors b_i (rows) with a_i · b_j = 2π δ_ij."""
        return 2 * np.pi * np.linalg.inv(self.vectors).T

    def _integer_points(self, radius):
        inv = np.linalg.inv(self.vectors)
        nmax = int(np.ceil(radius * np.max(np.linalg.norm(inv, axis=0)))) + 1
        rng = np.arange(-nmax, nmax + 1)
        grids = np.meshgrid(*([rng] * self.dim), indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=-1)

    def offsets(self, radius: float) -> np.ndarray:
        """Lattice vectors r_b with 0 < |r_b| < radius, shape (M, dim).

        Points exactly on the sphere |r| = radius are excluded (every kernel
        here vanishes there; the truncated Gaussian is defined as zero there).
        """
        if not np.isfinite(radius) or radius <= 0:
            raise ValueError(f"offset radius must be positive and finite, got {radius!r}")
        ints = self._integer_points(radius)
        pts = ints @ self.vectors
        r = np.linalg.norm(pts, axis=1)
        keep = (r > 1e-12) & (r < radius * (1 - 1e-12))
        return pts[keep]

    def exact_offsets(self, radius) -> list:
        """Exact sympy lattice vectors with 0 < |r| < radius (radius may be symbolic-rational)."""
        radius = sp.nsimplify(radius)
        ints = self._integer_points(float(radius))
        out = []
        for c in ints:
            v = sp.Matrix([list(c)]) * self.basis
            r2 = sp.nsimplify(sum(x**2 for x in v))
            if r2 != 0 and sp.simplify(r2 - radius**2) < 0:
                out.append(v)
        return out


def _wedge_3d_cubic():
    return (np.array([1.0, 0, 0]), np.array([1.0, 1, 0]) / np.sqrt(2),
            np.array([1.0, 1, 1]) / np.sqrt(3))


s3 = sp.sqrt(3)
LATTICES = {
    "chain": Lattice("chain", sp.Matrix([[1]]), ()),
    "square": Lattice("square", sp.Matrix([[1, 0], [0, 1]]), (0.0, np.pi / 4)),
    "hexagonal": Lattice("hexagonal", sp.Matrix([[1, 0], [sp.Rational(1, 2), s3 / 2]]),
                         (0.0, np.pi / 6)),
    "cubic": Lattice("cubic", sp.eye(3), _wedge_3d_cubic()),
    # BCC: conventional cube a = 2/√3 so that the nearest neighbour (a√3/2) is 1.
    "bcc": Lattice("bcc", (1 / s3) * sp.Matrix([[1, 1, -1], [-1, 1, 1], [1, -1, 1]]),
                   _wedge_3d_cubic()),
    # FCC: a = √2 so that the nearest neighbour (a/√2) is 1.
    "fcc": Lattice("fcc", (1 / sp.sqrt(2)) * sp.Matrix([[0, 1, 1], [1, 0, 1], [1, 1, 0]]),
                   _wedge_3d_cubic()),
}


def get_lattice(lattice) -> Lattice:
    """Return a :class:`Lattice` by name (or pass one through).

    Examples
    --------
    >>> get_lattice("fcc").dim
    3
    """
    if isinstance(lattice, Lattice):
        return lattice
    if isinstance(lattice, str) and lattice in LATTICES:
        return LATTICES[lattice]
    raise ValueError(f"unknown lattice {lattice!r}; choose one of {sorted(LATTICES)}")


def direction_vector(direction, dim: int) -> np.ndarray:
    """Unit propagation vector(s) from an angle (2D, radians) or a vector (3D).

    Returns an array of shape (ndir, dim) and whether the input was a single direction.
    In 1D the direction is 0 (along +x) or π (along −x).

    Examples
    --------
    >>> direction_vector(np.pi / 2, 2)[0].round(12).tolist()
    [[0.0, 1.0]]
    """
    d = np.asarray(direction, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError(f"direction must be finite, got {direction!r}")
    if dim == 1:
        if d.ndim > 1 or (d.ndim == 1 and d.size == 0):
            raise ValueError(f"a 1D direction is an angle 0 or pi, got {direction!r}")
        ang = np.atleast_1d(d)
        c = np.cos(ang)
        if not np.allclose(np.abs(c), 1.0, atol=1e-12):
            raise ValueError(f"a 1D direction must be 0 or pi (along the chain), got {direction!r}")
        return np.sign(c)[:, None], d.ndim == 0
    if dim == 2:
        if d.ndim > 1 or (d.ndim == 1 and d.size == 0):
            raise ValueError(f"a 2D direction is an angle in radians (scalar or 1-D array), "
                             f"got shape {d.shape}")
        ang = np.atleast_1d(d)
        return np.stack([np.cos(ang), np.sin(ang)], axis=-1), d.ndim == 0
    if d.ndim == 0 or d.shape[-1] != 3 or d.ndim > 2:
        raise ValueError(f"a 3D direction is a 3-vector or an (N, 3) array, got {direction!r}")
    v = np.atleast_2d(d)
    norm = np.linalg.norm(v, axis=1)
    if np.any(norm == 0):
        raise ValueError(f"a 3D direction vector must be non-zero, got {direction!r}")
    return v / norm[:, None], d.ndim == 1
