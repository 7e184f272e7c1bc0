"""Bravais lattices of SPH particles: chain, square, hexagonal, simple cubic, BCC, FCC.

Every lattice is scaled so that the nearest-neighbour distance is Δp = 1, the
spacing that enters the artificial-pressure ratio f = W(r)/W(Δp) (Monaghan 2000
(2.3)).  The particle volume V (the area per particle in 2D) then follows:
1 for chain, square and simple cubic, √3/2 for hexagonal, 4/(3√3) for BCC and
1/√2 for FCC.  Each lattice also knows its reciprocal lattice and Brillouin zone
(:meth:`Lattice.brillouin_kmax`), its irreducible wedge of propagation directions
(:meth:`Lattice.wedge_directions`, used by the critical-ε search) and, where it has one,
a rectangular periodic supercell with its commensurate wavevectors
(:meth:`Lattice.supercell`, :meth:`Lattice.commensurate_kvectors`, used by the
``lattice_mode`` scene).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np
import sympy as sp

from .checks import check_memory, has_bool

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
    cell : tuple of sympy numbers, optional
        Side lengths of the smallest rectangular cell of ``cells`` = 1 along each axis
        (rows along the last axis); ``None``: no rectangular supercell is defined.
    stagger : tuple of sympy numbers, optional
        Shift of every odd row (odd index along the last axis), e.g. Δp/2 along x for the
        hexagonal lattice; ``None``: rows are not staggered.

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
    cell: tuple = None
    stagger: tuple = None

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

    def offset_count(self, radius: float) -> float:
        """About how many lattice points lie within ``radius`` (ball volume / cell volume),
        without building them."""
        ball = {1: 2.0, 2: np.pi, 3: 4.0 * np.pi / 3.0}[self.dim] * float(radius) ** self.dim
        return ball / self.volume

    @property
    def number_density(self) -> float:
        """Particles per unit volume (area, length), n = 1/V, in 1/Δp^d."""
        return 1.0 / self.volume

    def neighbour_number(self, H, *, count=False):
        """The neighbour number N_H: how many particles lie inside the support radius H
        (in Δp; H = support × h), the particle itself included.

        ``count=False`` gives the continuum formula N_H = c_d H^d n (c_d = 2, π, 4π/3 in
        1D, 2D, 3D; n the number density; (4π/3)H³n is the N_H of Dehnen & Aly 2012,
        sec. 2); ``count=True`` counts the lattice points with |r| < H (points on the
        sphere excluded, as the kernel vanishes there).  Both broadcast over an array H.

        Examples
        --------
        >>> fcc = get_lattice("fcc")
        >>> int(fcc.neighbour_number(1.01, count=True)), round(float(fcc.neighbour_number(1.01)), 3)
        (13, 6.103)
        """
        H = np.asarray(H, dtype=float)
        if np.any(~np.isfinite(H)) or np.any(H <= 0):
            raise ValueError(f"support radius H must be positive and finite (units dp), got {H!r}")
        if not count:
            return self.offset_count(1.0) * H ** self.dim
        r = np.sort(np.linalg.norm(self.offsets(float(H.max())), axis=1))
        return 1 + np.searchsorted(r, H * (1 - 1e-12), side="left")

    def support_for_neighbours(self, N_H):
        """The support radius H (in Δp) whose continuum neighbour number is N_H (the
        inverse of :meth:`neighbour_number`); h/Δp = H / kernel support.

        Examples
        --------
        >>> round(float(get_lattice("cubic").support_for_neighbours(4 * np.pi / 3 * 8)), 12)
        2.0
        """
        N_H = np.asarray(N_H, dtype=float)
        if np.any(~np.isfinite(N_H)) or np.any(N_H <= 0):
            raise ValueError(f"neighbour number N_H must be positive and finite, got {N_H!r}")
        return (N_H / self.offset_count(1.0)) ** (1.0 / self.dim)

    def _integer_points(self, radius):
        inv = np.linalg.inv(self.vectors)
        nmax = int(np.ceil(radius * np.max(np.linalg.norm(inv, axis=0)))) + 1
        check_memory(3.0 * 8 * self.dim * float(2 * nmax + 1) ** self.dim,
                     f"the {self.name} lattice points within r = {radius:.6g} dp",
                     "the radius is the kernel support x h/dp; lower h_over_dp or the support")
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


    # ---------------------------------------------------------------------------------
    # Brillouin zone and directions
    # ---------------------------------------------------------------------------------
    def brillouin_kmax(self, khat) -> np.ndarray:
        """Distance from k = 0 to the first Brillouin-zone boundary along each unit vector
        (rows of ``khat``), in 1/Δp.

        Examples
        --------
        >>> round(float(get_lattice("square").brillouin_kmax([[1.0, 0.0]])[0]), 6)
        3.141593
        """
        khat = np.ascontiguousarray(np.atleast_2d(np.asarray(khat, dtype=float)))
        G, G2 = self._zone_planes
        out = np.empty(khat.shape[0])
        _nearest_plane(khat, G, G2, out)
        return out

    @functools.cached_property
    def _zone_planes(self):
        """Reciprocal vectors G (shortest shells) and |G|²: the zone's bounding planes."""
        ints = np.stack(np.meshgrid(*([np.arange(-2, 3)] * self.dim), indexing="ij"),
                        axis=-1).reshape(-1, self.dim)
        G = np.ascontiguousarray(ints[np.any(ints != 0, axis=1)] @ self.reciprocal, float)
        return G, (G**2).sum(axis=1)

    def wedge_directions(self, n_directions) -> np.ndarray:
        """Directions scanning the irreducible wedge: angles (2D) or unit vectors (3D).

        2D: ``n_directions`` equally spaced angles over the wedge; 3D: a triangular grid
        with ``n_directions`` points per edge of the irreducible spherical triangle;
        1D: 0.

        Examples
        --------
        >>> np.degrees(get_lattice("hexagonal").wedge_directions(3)).round(6).tolist()
        [0.0, 15.0, 30.0]
        """
        if self.dim == 1:
            return np.array([0.0])
        if self.dim == 2:
            if n_directions == 1:
                return np.array([float(self.wedge[0])])
            return np.linspace(self.wedge[0], self.wedge[1], n_directions)
        a, b, c = (np.asarray(v, dtype=float) for v in self.wedge)
        m = max(n_directions - 1, 0)
        pts = [a] if m == 0 else [(i * a + j * b + (m - i - j) * c) / m
                                  for i in range(m + 1) for j in range(m + 1 - i)]
        v = np.array(pts)
        return v / np.linalg.norm(v, axis=1)[:, None]

    @functools.cached_property
    def _point_group(self):
        shell = self.offsets(1.0 + 1e-6)                     # the nearest neighbours
        if self.dim == 1:
            cands = [np.array([[1.0]]), np.array([[-1.0]])]
        elif self.dim == 2:
            cands = []
            for a in np.arange(12) * np.pi / 6:                # multiples of 30°
                c, s_ = np.cos(a), np.sin(a)
                R = np.array([[c, -s_], [s_, c]])
                cands += [R, R @ np.diag([1.0, -1.0])]
        else:
            import itertools
            cands = []
            for perm in itertools.permutations(range(3)):
                for signs in itertools.product((1.0, -1.0), repeat=3):
                    g = np.zeros((3, 3))
                    g[np.arange(3), perm] = signs
                    cands.append(g)
        keep = []
        for g in cands:
            img = shell @ g.T
            dist = np.linalg.norm(img[:, None, :] - shell[None, :, :], axis=-1)
            if np.all(dist.min(axis=1) < 1e-9):
                keep.append(g)
        return np.array(keep)

    def point_group(self) -> np.ndarray:
        """The lattice's point group: orthogonal (G, d, d) matrices that map the lattice onto
        itself (chain 2, square 8, hexagonal 12, cubic lattices 48).

        Examples
        --------
        >>> [len(get_lattice(n).point_group()) for n in ("chain", "square", "hexagonal", "fcc")]
        [2, 8, 12, 48]
        """
        return self._point_group

    def zone_directions(self, n_directions, *, whole=False) -> np.ndarray:
        """Directions over the irreducible wedge (:meth:`wedge_directions`) or, with
        ``whole``, over every direction modulo inversion (D(−k) = D(k)): 2D angles over
        [0, π]; 3D the irreducible triangle's grid rotated by each proper rotation of the
        point group ((24·n_tri, 3) unit vectors); 1D: 0.

        Examples
        --------
        >>> np.degrees(get_lattice("square").zone_directions(3, whole=True)).tolist()
        [0.0, 90.0, 180.0]
        >>> get_lattice("cubic").zone_directions(2, whole=True).shape
        (72, 3)
        """
        if not whole or self.dim == 1:
            return self.wedge_directions(n_directions)
        if self.dim == 2:
            return np.linspace(0.0, np.pi, max(int(n_directions), 2))
        tri = self.wedge_directions(n_directions)
        rot = [g for g in self.point_group() if np.linalg.det(g) > 0]
        return np.concatenate([tri @ g.T for g in rot])

    def unit_vectors(self, direction) -> np.ndarray:
        """Unit vectors (N, dim) of directions given as angles (1D: 0 or π; 2D: radians
        from x) or vectors (3D), without validation (see :func:`direction_vector`).

        Examples
        --------
        >>> get_lattice("square").unit_vectors([0.0, np.pi / 2]).round(12).tolist()
        [[1.0, 0.0], [0.0, 1.0]]
        """
        if self.dim == 1:
            return (np.ones((np.size(direction), 1))
                    * np.sign(np.cos(np.atleast_1d(direction)))[:, None])
        if self.dim == 2:
            ang = np.atleast_1d(direction)
            return np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        v = np.atleast_2d(direction)
        return v / np.linalg.norm(v, axis=1)[:, None]

    # ---------------------------------------------------------------------------------
    # rectangular periodic supercells
    # ---------------------------------------------------------------------------------
    @functools.cached_property
    def cell_sides(self) -> tuple:
        """Side lengths (floats) of the one-``cells`` rectangular cell (ValueError if none)."""
        if self.cell is None:
            raise ValueError(f"the {self.name} lattice has no rectangular supercell defined")
        return tuple(float(c) for c in self.cell)

    def supercell(self, cells) -> tuple:
        """Positions (N, dim) of a periodic rectangular box of ``cells`` rows per axis, and
        the box lengths.

        Row index i_j along axis j gives x_j = i_j · cell_j, plus ``stagger`` on every odd
        row of the last axis; staggered lattices need an even ``cells``.  Points are in
        ``meshgrid(..., indexing="ij")`` order.

        Examples
        --------
        >>> x, box = get_lattice("hexagonal").supercell(2)
        >>> x.round(6).tolist(), round(box[1], 6)
        ([[0.0, 0.0], [0.5, 0.866025], [1.0, 0.0], [1.5, 0.866025]], 1.732051)
        """
        sides = self.cell_sides
        if self.stagger is not None and cells % 2:
            raise ValueError(f"{self.name} cells must be even (rows pair up), got {cells!r}")
        idx = np.meshgrid(*[np.arange(cells)] * self.dim, indexing="ij")
        x = [i * s for i, s in zip(idx, sides)]
        if self.stagger is not None:
            odd = idx[-1] % 2
            x = [xj + float(sj) * odd if sj != 0 else xj for xj, sj in zip(x, self.stagger)]
        pos = np.stack([xj.ravel() for xj in x], -1).astype(float)
        return pos, tuple(cells * s for s in sides)

    def commensurate_kvectors(self, cells) -> np.ndarray:
        """Every distinct non-zero wavevector of the periodic :meth:`supercell`, (M, dim).

        k = 2π (i/L_x, j/L_y[, l/L_z]) with each index in a window of ``cells``
        consecutive integers centred on 0: one representative per class modulo the
        reciprocal lattice (for a staggered supercell too), so M = N − 1.

        Examples
        --------
        >>> get_lattice("square").commensurate_kvectors(4).shape
        (15, 2)
        """
        box = np.asarray(self.supercell(cells)[1], float)
        idx = np.arange(cells) - (cells - 1) // 2
        grid = np.stack(np.meshgrid(*[idx] * self.dim, indexing="ij"), -1).reshape(-1, self.dim)
        grid = grid[np.any(grid != 0, axis=1)]
        return 2 * np.pi * grid / box


def _wedge_3d_cubic():
    return (np.array([1.0, 0, 0]), np.array([1.0, 1, 0]) / np.sqrt(2),
            np.array([1.0, 1, 1]) / np.sqrt(3))


s3 = sp.sqrt(3)
_half = sp.Rational(1, 2)
LATTICES = {
    "chain": Lattice("chain", sp.Matrix([[1]]), (), cell=(1,)),
    "square": Lattice("square", sp.Matrix([[1, 0], [0, 1]]), (0.0, np.pi / 4), cell=(1, 1)),
    # rows along x, √3/2 apart, every odd row shifted by Δp/2
    "hexagonal": Lattice("hexagonal", sp.Matrix([[1, 0], [_half, s3 / 2]]),
                         (0.0, np.pi / 6), cell=(1, s3 / 2), stagger=(_half, 0)),
    "cubic": Lattice("cubic", sp.eye(3), _wedge_3d_cubic(), cell=(1, 1, 1)),
    # BCC: conventional cube a = 2/√3 so that the nearest neighbour (a√3/2) is 1; layers
    # along z, a/2 apart, every odd layer shifted by (a/2, a/2).
    "bcc": Lattice("bcc", (1 / s3) * sp.Matrix([[1, 1, -1], [-1, 1, 1], [1, -1, 1]]),
                   _wedge_3d_cubic(), cell=(2 / s3, 2 / s3, 1 / s3),
                   stagger=(1 / s3, 1 / s3, 0)),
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
    """Unit propagation vector(s) from an angle (1D, 2D: radians) or a vector (3D).

    The API convention (the command lines take degrees instead, and "zone"/"wedge" for the
    whole Brillouin zone where the search offers it):

    * 1D: 0 (along +x) or π (along −x);
    * 2D: one angle in **radians** from the x axis, or a 1-D array of distinct angles (a
      dim ``direction``).  A 2D direction is never a vector: ``[1, 0]`` or ``[1, 0, 0]``
      (integers in {−1, 0, 1}, the look of a Cartesian vector) are refused, as are
      repeated angles — use ``np.arctan2(y, x)``, or floats (``[0.0, 1.0]``) if you do
      mean angles;
    * 3D: a 3-vector or an (N, 3) array of non-zero vectors (normalised here).

    ``None`` (the whole zone) is :func:`dispersion.critical_eps`'s only.  Returns an array
    of shape (ndir, dim) and whether the input was a single direction.

    Examples
    --------
    >>> direction_vector(np.pi / 2, 2)[0].round(12).tolist()
    [[0.0, 1.0]]
    >>> direction_vector([1, 0, 0], 2)
    Traceback (most recent call last):
    ...
    ValueError: direction=[1, 0, 0] on a 2D lattice looks like a Cartesian vector; a 2D direction is an angle in radians (or a 1-D array of distinct angles): use np.arctan2(y, x), or floats such as [0.0, 1.0] if these are angles
    """
    if isinstance(direction, (str, bytes)) or has_bool(direction):
        raise ValueError(f"direction must be an angle in radians (1D, 2D) or a vector (3D), "
                         f"got {direction!r}")
    try:
        d = np.asarray(direction, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"direction must be an angle in radians (1D, 2D) or a vector (3D), "
                         f"got {direction!r}") from None
    if not np.all(np.isfinite(d)):
        raise ValueError(f"direction must be finite, got {direction!r}")
    if dim == 2 and d.ndim == 1 and d.size > 1:
        raw = np.asarray(direction)
        if raw.dtype.kind in "iu" and d.size in (2, 3) and np.all(np.isin(raw, (-1, 0, 1))):
            raise ValueError(
                f"direction={direction!r} on a 2D lattice looks like a Cartesian vector; a 2D "
                "direction is an angle in radians (or a 1-D array of distinct angles): use "
                "np.arctan2(y, x), or floats such as [0.0, 1.0] if these are angles")
        if np.unique(d).size != d.size:
            raise ValueError(f"direction={direction!r}: repeated angles (a 2D direction is "
                             "an angle in radians or a 1-D array of distinct angles, not a "
                             "vector)")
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


@numba.njit(cache=True, nogil=True)
def _nearest_plane(khat, G, G2, out):
    """Distance along each row of khat to the nearest plane G·k = |G|²/2 in front of it
    (inf if none); the refinements ask for a few hundred directions thousands of times."""
    for m in range(khat.shape[0]):
        best = np.inf
        for g in range(G.shape[0]):
            proj = 0.0
            for a in range(G.shape[1]):
                proj += khat[m, a] * G[g, a]
            if proj > 1e-12:
                best = min(best, G2[g] / (2.0 * proj))
        out[m] = best
