"""The wavevector side of the critical-ε search: D₀, D₁ anywhere, grids over the zone, refinement.

* :class:`Sampler` — D(k; ε) = D₀(k) + εD₁(k) of one model for one (kernel, lattice) on a
  flat list of parameter points (h/Δp, n, ρ̄, γ): on a grid of wavevectors shared by all
  points, or at one wavevector per point (the refinements);
* :class:`ZoneGrid` — a grid over the irreducible Brillouin zone (the wedge of directions
  times |k| = s·k_BZ(k̂), s ∈ {S0, 1/N, …, 1}; an area in 2D, a volume in 3D) or along
  given directions, with its neighbours, edges and cells;
* :func:`golden` — lock-step bounded golden-section maximisation, and :func:`refine`,
  which moves candidate wavevectors in |k| and in direction.

Units: k in 1/Δp, D in (c₀/Δp)².
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import api
from .. import operator as op
from ..lattice_sums import LatticeSums, lattice_sums
from ..lattices import get_lattice
from .compiled import phase_sums

__all__ = ["Sampler", "ZoneGrid", "golden", "refine", "S0"]

#: The smallest |k|/k_BZ of the grids: the long-wavelength limit.  D = O(k²) there and
#: D/k² = C + O(k²), so its roots in ε are those of k → 0 to O(S0²) ≈ 1e-12; the lattice
#: sums are Taylor-safe (1 − cos(k·r) is evaluated as 2 sin²(k·r/2), sin(k·r) directly),
#: so D/k² keeps full relative precision at this |k| (checked against a Richardson
#: extrapolation of D/k² in tests/test_critical_witness.py).
S0 = 1e-6
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


class Sampler:
    """D₀(k) and D₁(k) of one model, kernel and lattice at P parameter points.

    The parameter points are the flattened (h/Δp, n, ρ̄, γ) grid (in that order) of the
    state arrays ``h_over_dp``, ``rho_ratio`` and the ``physics``' ``n`` and ``gamma``,
    ``P = nh·nn·nr·ng``.  The operator model of :mod:`dispersion.models` is assembled
    from the :class:`dispersion.Physics` the same way as by :func:`dispersion.omega2`
    (its ``eps`` is replaced by the two points 0 and 1).  ``growth_tol`` γ shifts D₀ by
    γ²I, so that a real ω² ≥ −γ² counts as stable (D + γ²I = (D₀ + γ²I) + εD₁ is still
    affine in ε); :attr:`shift` = γ² is what the growth rates subtract again.

    Examples
    --------
    >>> from dispersion import Physics
    >>> s = Sampler(Physics(), "square", "full", h_over_dp=[1.3], rho_ratio=[0.95])
    >>> D0, D1 = s.grid(np.array([[np.pi, 0.0]]))
    >>> D0.shape, bool(np.allclose(s.points(np.array([[np.pi, 0.0]]), np.array([0]))[0], D0[0]))
    ((1, 1, 2, 2), True)
    """

    def __init__(self, physics, lattice, model, *, h_over_dp, rho_ratio, growth_tol=0.0):
        st = api.setup(1.0, dataclasses.replace(physics, eps=(0.0, 1.0)), lattice=lattice,
                       h_over_dp=h_over_dp, rho_ratio=rho_ratio,
                       direction=0.0 if get_lattice(lattice).dim < 3 else [1.0, 0, 0])
        local_R = physics.local_R
        self.setup = st
        self.model = model
        self.op = st.model
        self.local_R = bool(local_R) and model == "full"
        self.symmetric = self.op.symmetric(self.local_R) if model == "full" else True
        self.lattice, self.kernel = st.lattice, st.kernel
        self.dim = st.lattice.dim
        self.nb = self.dim if model == "full" else 1
        p = st.params
        self.pshape = (p["h_over_dp"].size, p["n"].size, p["rho_ratio"].size, p["gamma"].size)
        self.P = int(np.prod(self.pshape))
        self.offsets = st.offsets
        self.tables = st.tables
        self.coef = api.coefficients(st, self.local_R)
        self.terms = self.op.terms(self.local_R)
        ih, in_, ir, ig = np.unravel_index(np.arange(self.P), self.pshape)
        self.ihn = ih * self.pshape[1] + in_
        self.ih = ih
        self.irg = (ir, ig)
        self.cs2 = self.op.cs2_ref(self.coef)[ir, ig]          # per point
        self.shift = float(growth_tol) ** 2
        self._cache = {}
        self.h = p["h_over_dp"][ih]                        # per point

    def _shifted(self, D0):
        if self.shift:
            D0 = D0 + self.shift * np.eye(self.dim)
        return D0

    def _projected(self, s, coef, kvec, layout=None):
        kh = kvec / np.maximum(np.linalg.norm(kvec, axis=1), 1e-300)[:, None]
        D = op.projected_omega2(s, coef, kh, self.model, layout)[..., None, None]
        chi = self.op.chi(s, coef, layout)
        return D if chi is None else D * np.asarray(chi)[..., None, None]

    def grid(self, kvec):
        """D₀, D₁ at wavevectors ``kvec`` (K, d) for every parameter point: (P, K, d, d)."""
        kvec = np.atleast_2d(np.asarray(kvec, dtype=float))
        K = kvec.shape[0]
        nh, nn, nr, ng = self.pshape
        s = lattice_sums(kvec, self.offsets, self.tables, self.op.spec)
        s = s.map(lambda a: a.reshape((K, 1, nh, nn) + a.shape[2:]))
        if self.model == "full":
            D = self.op.matrix(s, self.coef, self.local_R)      # (K, 1, nh, nn, 2, nr, ng, d, d)
        else:
            D = self._projected(s, self.coef, kvec)
        D = D[:, 0].transpose(1, 2, 4, 5, 3, 0, 6, 7)          # (nh, nn, nr, ng, 2, K, d, d)
        D = D.reshape((self.P, 2, K) + D.shape[-2:])
        return self._shifted(D[:, 0]), D[:, 1] - D[:, 0]

    def _tables_at(self, p):
        """The row of each parameter point of p in the radial tables stacked by parity
        (``_even``, ``_odd``: (rows, Mo, F)) and the points' coefficients, cached for the
        last few p arrays (refinements reuse them)."""
        key = (id(p), p.size)
        hit = self._cache.get(key)
        if hit is not None and hit[0] is p:
            return hit[1:]
        if not hasattr(self, "_even"):
            Np, Mo = self.tables["W"].shape
            # the sums of the spec by parity, in its order; (name, width, trailing shape)
            self._layout = {"even": [], "odd": []}
            parts = {"even": [], "odd": []}
            for name, (table, kind) in self.op.spec.items():
                tab = self.tables[table]
                parts[kind].append(tab.reshape(Np, Mo, -1))
                self._layout[kind].append((name, parts[kind][-1].shape[-1], tab.shape[2:]))
            self._even = np.concatenate(parts["even"], axis=-1)
            self._odd = np.concatenate(parts["odd"], axis=-1)
        val = (self.ihn[p],
               self.op.take(self.coef, self.ih[p], self.irg[0][p], self.irg[1][p]))
        if len(self._cache) > 8:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = (p,) + val
        return val

    def points(self, kvec, p):
        """D₀, D₁ at one wavevector ``kvec[m]`` (M, d) for parameter point ``p[m]``: (M, d, d)."""
        kvec = np.atleast_2d(np.asarray(kvec, dtype=float))
        p = np.asarray(p, dtype=int)
        row, coef = self._tables_at(p)
        # summed in the offsets' order (offsets beyond a point's support are zeros at the
        # end), so a point's sums do not depend on which other points share the call
        se, so = phase_sums(kvec, self.offsets, self._even, self._odd, row)
        M = kvec.shape[0]
        out = {}
        for kind, arr in (("even", se), ("odd", so)):
            i = 0
            for name, width, trail in self._layout[kind]:
                out[name] = arr[:, i:i + width].reshape((M,) + trail)
                i += width
        base = {f: out.pop(f) for f in ("GW", "GR", "t", "tf", "SW")}
        s = LatticeSums(**base, extra=out)
        if self.model == "full":
            D = self.op.matrix(s, coef, self.local_R, op.POINTS)     # (M, 2, d, d)
        else:
            D = self._projected(s, coef, kvec, op.POINTS)
        return self._shifted(D[:, 0]), D[:, 1] - D[:, 0]


@dataclass
class ZoneGrid:
    """Wavevectors over the irreducible zone (``scan``) or along given directions.

    Points are indexed ``j = i·ns + l``: direction i, radial level l (s = ``s[l]``).
    ``neighbours`` (K, nnb): grid neighbours (−1: none); ``edges`` (E, 2): pairs of
    adjacent points (radial, and in 2D scans angular); ``edge_cells`` (E, 2): the one or
    two cells (2D scans) each edge borders (−1: none); ``boundary`` (K,) bool: on a
    mirror line of the wedge (2D scans).
    """

    lattice: object
    scan: bool
    dirs: np.ndarray            # angles (1D/2D) or unit vectors (3D), one per direction
    u: np.ndarray               # (ndir, d) unit vectors
    s: np.ndarray               # (ns,) radial levels
    kbz: np.ndarray             # (ndir,) zone boundary along each direction
    neighbours: np.ndarray
    edges: np.ndarray
    edge_cells: np.ndarray
    dtheta: float               # angular spacing (2D scans, rad), 3D: mean spacing
    tangents: np.ndarray        # (ndir, 2, d) two unit tangents per direction (3D)

    @property
    def ndir(self):
        return self.u.shape[0]

    @property
    def ns(self):
        return self.s.size

    @property
    def K(self):
        return self.ndir * self.ns

    @property
    def kvec(self):
        """(K, d) wavevectors."""
        k = self.kbz[:, None] * self.s[None, :]
        return (self.u[:, None, :] * k[..., None]).reshape(-1, self.u.shape[1])

    @property
    def idir(self):
        return np.repeat(np.arange(self.ndir), self.ns)

    @property
    def il(self):
        return np.tile(np.arange(self.ns), self.ndir)

    @property
    def boundary(self):
        if not (self.scan and self.u.shape[1] == 2):
            return np.zeros(self.K, bool)
        i = self.idir
        return (i == 0) | (i == self.ndir - 1)

    @classmethod
    def build(cls, lattice, *, k_points, n_directions=None, direction=None, whole=False):
        """The grid: ``k_points`` radial levels (plus the k → 0 level S0) and, when
        ``direction`` is None, ``n_directions`` over the wedge (2D: angles; 3D: points per
        edge of the spherical triangle); default such that the angular spacing at the zone
        boundary matches the radial one.  ``whole``: every direction modulo inversion
        instead of the irreducible wedge (:meth:`Lattice.zone_directions`), for operators
        without the lattice's point symmetry (a prestressed solid)."""
        lat = get_lattice(lattice)
        dim = lat.dim
        scan = direction is None
        if scan:
            if n_directions is None:
                n_directions = _auto_directions(lat, k_points, whole)
            dirs = lat.zone_directions(n_directions, whole=whole)
        else:
            dirs = np.asarray(direction, dtype=float)
            dirs = np.atleast_2d(dirs) if dim == 3 else np.atleast_1d(dirs)
        u = lat.unit_vectors(dirs)
        s = np.concatenate([[S0], np.arange(1, k_points + 1) / k_points])
        ns, nd = s.size, u.shape[0]
        kbz = lat.brillouin_kmax(u)
        j = np.arange(nd * ns).reshape(nd, ns)
        nbrs, edges, ecells = [], [], []
        # radial neighbours
        nbrs.append(np.pad(j[:, :-1], ((0, 0), (1, 0)), constant_values=-1))
        nbrs.append(np.pad(j[:, 1:], ((0, 0), (0, 1)), constant_values=-1))
        er = np.stack([j[:, :-1].ravel(), j[:, 1:].ravel()], -1)
        tangents = np.zeros((nd, 2, dim))
        dtheta = 0.0
        if scan and dim == 2 and nd > 1:
            dtheta = float(dirs[1] - dirs[0])
            for di in (-1, 1):
                for dl in (-1, 0, 1):
                    nb = np.full((nd, ns), -1)
                    i0, i1 = max(0, -di), nd - max(0, di)
                    l0, l1 = max(0, -dl), ns - max(0, dl)
                    nb[i0:i1, l0:l1] = j[i0 + di:i1 + di, l0 + dl:l1 + dl]
                    nbrs.append(nb)
            ea = np.stack([j[:-1, :].ravel(), j[1:, :].ravel()], -1)
            cell = np.arange((nd - 1) * (ns - 1)).reshape(nd - 1, ns - 1)
            # radial edge (i, l)-(i, l+1) borders cells (i-1, l) and (i, l)
            c_r = np.full((nd, ns - 1, 2), -1)
            c_r[1:, :, 0] = cell
            c_r[:-1, :, 1] = cell
            # angular edge (i, l)-(i+1, l) borders cells (i, l-1) and (i, l)
            c_a = np.full((nd - 1, ns, 2), -1)
            c_a[:, 1:, 0] = cell
            c_a[:, :-1, 1] = cell
            edges = [er, ea]
            ecells = [c_r.reshape(-1, 2), c_a.reshape(-1, 2)]
        else:
            edges = [er]
            ecells = [np.full((er.shape[0], 2), -1)]
            if scan and dim == 3:
                adj = _triangle_adjacency(lat, n_directions, u)
                if adj.shape[0] < nd:                # the whole sphere: rotated triangles
                    n_tri = adj.shape[0]
                    adj = np.concatenate([np.where(adj >= 0, adj + b * n_tri, -1)
                                          for b in range(nd // n_tri)])
                for col in range(adj.shape[1]):
                    for dl in (-1, 0, 1):
                        nb = np.full((nd, ns), -1)
                        ok = adj[:, col] >= 0
                        src = adj[ok, col]
                        l0, l1 = max(0, -dl), ns - max(0, dl)
                        nb[ok, l0:l1] = j[src][:, l0 + dl:l1 + dl]
                        nbrs.append(nb)
                dtheta = _mean_spacing(u, adj)
                tangents = _tangents(u)
        neighbours = np.stack([n.ravel() for n in nbrs], axis=-1)
        return cls(lat, scan, dirs, u, s, kbz, neighbours, np.concatenate(edges),
                   np.concatenate(ecells), dtheta, tangents)

    # ---------------------------------------------------------------------------------
    def kvec_at(self, s, theta=None, *, u=None):
        """Wavevectors at radial coordinate s (fraction of the zone boundary) and angle θ
        (2D) or unit vector u."""
        if u is None:
            if self.u.shape[1] == 1:
                u = np.broadcast_to(self.u[:1], (np.size(s), 1))
            else:
                u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        return u * (np.asarray(s) * self.lattice.brillouin_kmax(u))[:, None]


def _auto_directions(lat, k_points, whole=False):
    if lat.dim == 2:
        width = np.pi if whole else float(lat.wedge[1] - lat.wedge[0])
        return max(7, int(np.ceil(k_points * width)) + 1)
    return max(5, int(np.ceil(k_points * 0.35)) + 1)


def _triangle_adjacency(lat, n, u):
    """Neighbours in the triangular grid of :meth:`Lattice.wedge_directions` (3D)."""
    m = max(n - 1, 0)
    if m == 0:
        return np.full((1, 6), -1)
    ij = [(i, j) for i in range(m + 1) for j in range(m + 1 - i)]
    index = {p: a for a, p in enumerate(ij)}
    adj = np.full((len(ij), 6), -1)
    for a, (i, j) in enumerate(ij):
        for c, (di, dj) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1))):
            b = index.get((i + di, j + dj))
            if b is not None:
                adj[a, c] = b
    return adj


def _mean_spacing(u, adj):
    ok = adj >= 0
    a = np.nonzero(ok)
    cos = np.clip(np.sum(u[a[0]] * u[adj[ok]], axis=-1), -1, 1)
    return float(np.mean(np.arccos(cos))) if cos.size else 0.1


def _tangents(u):
    ref = np.where(np.abs(u[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    e1 = np.cross(u, ref)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(u, e1)
    return np.stack([e1, e2], axis=1)


# --------------------------------------------------------------------------------------
# lock-step refinement
# --------------------------------------------------------------------------------------
def golden(f, lo, hi, iters):
    """Lock-step bounded golden-section maximisation of f over [lo, hi] (arrays).

    The bracket ends are evaluated too, so a maximum on the boundary is found.  Returns
    the best abscissa and value per entry.

    Examples
    --------
    >>> x, v = golden(lambda x: -(x - 0.3) ** 2, np.array([0.0]), np.array([1.0]), 40)
    >>> round(float(x[0]), 6), float(v[0]) <= 0
    (0.3, True)
    """
    a, b = np.asarray(lo, float), np.asarray(hi, float)
    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        left = f1 >= f2                       # the maximum is in [a, x2]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
        xn = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
        fn = f(xn)
        x1, f1, x2, f2 = (np.where(left, xn, x2), np.where(left, fn, f2),
                          np.where(left, x1, xn), np.where(left, f1, fn))
    cands = np.stack([x1, x2, np.asarray(lo, float), np.asarray(hi, float)])
    vals = np.stack([f1, f2, f(cands[2]), f(cands[3])])
    i = np.argmax(np.where(np.isnan(vals), -np.inf, vals), axis=0)
    return np.take_along_axis(cands, i[None], 0)[0], np.take_along_axis(vals, i[None], 0)[0]


def _valid_bracket(g, lo, x0, hi, iters=12):
    """Shrink [lo, hi] to the interval around x0 where g > 0 (g(x0) > 0 assumed; one
    sign change on each side, located by bisection, both sides in one evaluation)."""
    n = x0.size
    end = np.concatenate([lo, hi])
    x00 = np.concatenate([x0, x0])
    bad = ~(g(end) > 0)
    a, b = end.copy(), x00.copy()                      # a: outside, b: inside
    for _ in range(iters):
        m = 0.5 * (a + b)
        inside = g(m) > 0
        a, b = np.where(inside, a, m), np.where(inside, m, b)
    out = np.where(bad, b, end)
    return out[:n], out[n:]


def refine(grid, f, kv0, *, iters, value=None, scale=1.0, scale_k=None, valid=None,
           sweeps=(1.0, 0.5, 0.25)):
    """Move the wavevectors ``kv0`` (M, d) to where f (kvec (M, d) → (M,)) is largest.

    Coordinate sweeps of :func:`golden`: |k|/k_BZ within ±``scale_k`` (default ``scale``)
    radial grid steps, then the direction within ±``scale`` angular grid steps (2D scans:
    the angle; 3D: two tangents), repeated with the brackets scaled by ``sweeps``.  Every
    sweep keeps the best point so far (the start included), so the result is never worse
    than the start.  With ``valid`` (kvec → array, > 0 where f is defined; the start
    must be valid; it may be called with the M points repeated, kvec (r·M, d)) each line
    search is confined to the valid interval around the current point first.  Returns
    the wavevectors (M, d) and f there.
    """
    kv0 = np.atleast_2d(np.asarray(kv0, dtype=float))
    best = f(kv0) if value is None else np.asarray(value, float)
    if kv0.shape[0] == 0 or iters == 0:
        return kv0, best
    dim = grid.u.shape[1]
    kk = np.linalg.norm(kv0, axis=1)
    u = kv0 / np.maximum(kk, 1e-300)[:, None]
    s = kk / grid.lattice.brillouin_kmax(u)
    ds = (scale if scale_k is None else scale_k) / (grid.ns - 1)
    angular = grid.scan and dim >= 2 and grid.ndir > 1
    th = np.arctan2(kv0[:, 1], kv0[:, 0]) if dim == 2 else None
    kv = kv0.copy()

    def take(new_kv, v):
        nonlocal kv, best
        better = v > best
        kv = np.where(better[:, None], new_kv, kv)
        best = np.where(better, v, best)
        return better

    def line(kv_of, lo, x0, hi):
        if valid is not None:
            n = x0.size

            def g2(x2):                     # both ends in one call: the points repeated
                return valid(np.concatenate([kv_of(x2[:n]), kv_of(x2[n:])]))
            lo, hi = _valid_bracket(g2, lo, x0, hi)
        xb, vb = golden(lambda x: f(kv_of(x)), lo, hi, iters)
        return xb, vb, take(kv_of(xb), vb)

    for frac in sweeps:
        th_f, u_f = th, u

        def kv_s(x, th_f=th_f, u_f=u_f):
            return grid.kvec_at(x, th_f) if dim == 2 else grid.kvec_at(x, u=u_f)
        xb, _, better = line(kv_s, np.maximum(s - frac * ds, S0), s,
                             np.minimum(s + frac * ds, 1.0))
        s = np.where(better, xb, s)
        if not angular:
            continue
        dt = frac * scale * grid.dtheta
        s_f = s
        if dim == 2:
            k_f = np.linalg.norm(kv, axis=1)

            def kv_t(t, k_f=k_f):           # the angle at fixed |k| (inside the zone)
                w = np.stack([np.cos(t), np.sin(t)], -1)
                return w * np.minimum(k_f, grid.lattice.brillouin_kmax(w))[:, None]
            tb, _, better = line(kv_t, np.maximum(th - dt, float(grid.dirs[0])), th,
                                 np.minimum(th + dt, float(grid.dirs[-1])))
            th = np.where(better, tb, th)
            u = np.stack([np.cos(th), np.sin(th)], axis=-1)
            kk = np.linalg.norm(kv, axis=1)
            s = kk / grid.lattice.brillouin_kmax(u)
        else:
            tang = _tangents(u)
            for a in range(2):
                def u_of(x, u_f=u, e=tang[:, a]):
                    w = u_f + np.tan(x)[:, None] * e
                    return w / np.linalg.norm(w, axis=1)[:, None]

                def kv_a(x, s_f=s_f, u_of=u_of):
                    return grid.kvec_at(s_f, u=u_of(x))
                zero = np.zeros_like(s)
                xb, _, better = line(kv_a, zero - dt, zero, zero + dt)
                u = np.where(better[:, None], u_of(xb), u)
    return kv, best
