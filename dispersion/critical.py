"""Exact critical artificial-pressure coefficient ε_c of a perfect SPH lattice, per branch.

D(k; ε) = D₀(k) + ε D₁(k) exactly (R̄ and κ are linear in ε, also with R from the local
pressure; DESIGN.md), so for every wavevector the ε at which each branch turns stable is
found in closed form, with no bisection in ε:

* the eigenvalues of D(ε) cross zero only at the roots of det(D₀ + εD₁), a polynomial of
  degree d in ε; for a non-symmetric D (local R) they turn complex only at the roots of
  the discriminant of the characteristic polynomial (degree d(d−1));
* between consecutive roots nothing changes, so one eigenvalue evaluation per interval
  (at its midpoint) classifies the whole ε axis.  One branch (``paper``, ``longitudinal``)
  is the d = 1 case: ω² = A(k) + εC(k), ε_c(k) = −A/C.

ε_c(k) of a branch is the end of its last unstable ε interval (inf if it is unstable for
every large ε): the branch is stable at k for every ε ≥ ε_c(k).  ε_c = max over k of
ε_c(k), taken on a k grid up to the Brillouin-zone boundary of each direction, then
refined in k (and in angle for 2D wedge scans) by a bounded golden-section search run in
lock-step over all parameter points.  Branches are the eigenvalues of D ordered by
increasing real part (``full``); the one-branch models have a single branch 0.

Units: Δp = ρ₀ = c₀ = 1, k in 1/Δp, growth rates in c₀/Δp.
"""
from __future__ import annotations

import dataclasses
import itertools
from numbers import Integral

import numpy as np
import xarray as xr

from . import api
from .kernels import get_kernel
from .lattice_sums import LatticeSums, radial_tables
from .lattices import get_lattice

__all__ = ["critical_eps", "eps_intervals", "stable_window", "brillouin_kmax",
           "wedge_directions"]

#: ε beyond this is treated as "never" (roots larger than this are discarded).
EPS_CAP = 1e6
#: Wavenumber of the long-wavelength sound-speed check (1/Δp).
K_LONG = 0.01
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


# --------------------------------------------------------------------------------------
# polynomials in ε, vectorised over leading axes (coefficients ascending on the last axis)
# --------------------------------------------------------------------------------------
def _pmul(p, q):
    out = np.zeros(np.broadcast_shapes(p.shape[:-1], q.shape[:-1])
                   + (p.shape[-1] + q.shape[-1] - 1,))
    for i in range(p.shape[-1]):                    # loop over polynomial degree only
        out[..., i:i + q.shape[-1]] += p[..., i:i + 1] * q
    return out


def _padd(*ps, signs=None):
    n = max(p.shape[-1] for p in ps)
    shape = np.broadcast_shapes(*(p.shape[:-1] for p in ps))
    out = np.zeros(shape + (n,))
    for p, s in zip(ps, signs or [1] * len(ps)):
        out[..., :p.shape[-1]] += s * p
    return out


def _minor_poly(E, idx):
    """det of the principal sub-matrix ``idx`` of the polynomial matrix E (Leibniz)."""
    terms, signs = [], []
    for perm in itertools.permutations(range(len(idx))):
        inv = sum(1 for a in range(len(perm)) for b in range(a + 1, len(perm))
                  if perm[a] > perm[b])
        t = E[idx[0]][idx[perm[0]]]
        for a in range(1, len(idx)):
            t = _pmul(t, E[idx[a]][idx[perm[a]]])
        terms.append(t)
        signs.append(-1 if inv % 2 else 1)
    return _padd(*terms, signs=signs)


def _polys(D0, D1, symmetric):
    """det(D₀ + εD₁) and (non-symmetric, d ≥ 2) the discriminant of its characteristic
    polynomial, as coefficient arrays in ε."""
    d = D0.shape[-1]
    E = [[np.stack([D0[..., i, j], D1[..., i, j]], axis=-1) for j in range(d)]
         for i in range(d)]
    det = _minor_poly(E, tuple(range(d)))
    if symmetric or d == 1:
        return [det]
    e1 = _padd(*[E[i][i] for i in range(d)])
    if d == 2:
        return [det, _padd(_pmul(e1, e1), det, signs=[1, -4])]
    if d != 3:
        raise ValueError(f"critical ε is implemented for d ≤ 3, got d = {d}")
    e2 = _padd(*[_minor_poly(E, c) for c in itertools.combinations(range(3), 2)])
    a, b, c = -e1, e2, -det                     # λ³ + aλ² + bλ + c
    ab = _pmul(a, b)
    disc = _padd(18 * _pmul(ab, c), 4 * _pmul(_pmul(_pmul(a, a), a), c), _pmul(ab, ab),
                 4 * _pmul(_pmul(b, b), b), 27 * _pmul(c, c), signs=[1, -1, 1, -1, -1])
    return [det, disc]


def _polyval(p, x):
    out = np.zeros(np.broadcast_shapes(p.shape[:-1], x.shape))
    for i in range(p.shape[-1] - 1, -1, -1):
        out = out * x + p[..., i]
    return out


def _nonneg_real_roots(p):
    """Real roots 0 ≤ r < EPS_CAP of each polynomial (NaN where absent), shape (..., deg)."""
    deg = p.shape[-1] - 1
    scale = np.max(np.abs(p), axis=-1, keepdims=True)
    zero = scale[..., 0] == 0
    pn = p / np.where(scale == 0, 1.0, scale)
    lead = pn[..., -1]
    tiny = 1e-13
    lead = np.where(np.abs(lead) < tiny, np.where(lead < 0, -tiny, tiny), lead)
    if deg == 1:
        r = (-pn[..., 0] / lead)[..., None].astype(complex)
    elif deg == 2:
        a, b, c = lead, pn[..., 1], pn[..., 0]
        disc = b * b - 4 * a * c
        disc = np.where((disc < 0) & (disc > -1e-12 * np.maximum(b * b, np.abs(4 * a * c))),
                        0.0, disc)
        sq = np.sqrt(disc.astype(complex))
        qq = -0.5 * (b + np.where(b >= 0, 1.0, -1.0) * sq)
        qs = np.where(qq == 0, 1.0, qq)
        r = np.stack([qq / a, np.where(qq == 0, 0.0, c / qs)], axis=-1)
    else:
        C = np.zeros(pn.shape[:-1] + (deg, deg))
        C[..., np.arange(1, deg), np.arange(deg - 1)] = 1.0
        C[..., :, -1] = -pn[..., :deg] / lead[..., None]
        r = np.linalg.eigvals(C)
    real = np.abs(r.imag) <= 1e-7 * np.maximum(1.0, np.abs(r.real))
    x = np.where(real, r.real, np.nan)
    dp = p[..., 1:] * np.arange(1, deg + 1)
    for _ in range(2):                           # Newton polish of the real roots
        f, g = _polyval(p[..., None, :], x), _polyval(dp[..., None, :], x)
        step = np.where(np.abs(g) > 0, f / np.where(g == 0, 1.0, g), 0.0)
        ok = np.isfinite(step) & (np.abs(step) < 1e-3 * (1 + np.abs(x)))
        x = np.where(ok, x - step, x)
    x = np.where(x < 0, np.where(x > -1e-12, 0.0, np.nan), x)
    x = np.where(x < EPS_CAP, x, np.nan)
    return np.where(zero[..., None], np.nan, x)


def _unstable(lam, D, tol=1e-10):
    """Branch-wise instability of eigenvalues ``lam`` (..., branch) of D (..., d, d)."""
    scale = np.max(np.abs(D), axis=(-2, -1))[..., None]
    lam = np.asarray(lam)
    return (lam.real < -tol * scale) | (np.abs(lam.imag) > tol * scale)


def eps_intervals(D0, D1, *, symmetric):
    """Exact classification of the ε ≥ 0 axis for each branch of D₀ + εD₁.

    Parameters
    ----------
    D0, D1 : array (..., d, d)
        D at ε = 0 and dD/dε (d ≤ 3); a one-branch model is the d = 1 case.
    symmetric : bool
        D symmetric (R frozen): eigenvalues always real.

    Returns
    -------
    start, end : arrays (..., nc)
        The ε intervals between consecutive roots (0 first, the last ends at inf;
        unused slots start at inf).
    stable : bool array (..., nc, d + 1)
        Per interval, whether each branch (eigenvalues ordered by increasing real part;
        the last column: all branches together) has real ω² ≥ 0 there.
    n_eval : int
        Eigenvalue evaluations per wavevector it cost (one per interval).

    Examples
    --------
    >>> s, e, ok, n = eps_intervals(np.array([[-2.0]]), np.array([[4.0]]), symmetric=True)
    >>> s.tolist(), e.tolist(), ok[..., 0].tolist()                 # ω² = −2 + 4ε
    ([0.0, 0.5], [0.5, inf], [False, True])
    """
    D0 = np.asarray(D0, dtype=float)
    D1 = np.asarray(D1, dtype=float)
    roots = [_nonneg_real_roots(p) for p in _polys(D0, D1, symmetric)]
    c = np.concatenate([np.zeros(D0.shape[:-2] + (1,))] + roots, axis=-1)
    c = np.sort(np.where(np.isnan(c), np.inf, c), axis=-1)
    right = np.concatenate([c[..., 1:], np.full(c.shape[:-1] + (1,), np.inf)], axis=-1)
    with np.errstate(invalid="ignore"):
        point = np.isfinite(c) & ~(right - c > 1e-12 * (1 + np.abs(c)))
    test = np.where(np.isfinite(right), 0.5 * (c + right), 2 * c + 1)
    test = np.where(np.isfinite(c), test, 0.0)
    D = D0[..., None, :, :] + test[..., None, None] * D1[..., None, :, :]
    lam = api._eigvals(D, symmetric)                                   # (..., nc, d)
    ok = ~_unstable(lam, D)
    ok = np.concatenate([ok, ok.all(axis=-1, keepdims=True)], axis=-1)
    ok = (ok | point[..., None]) & np.isfinite(c)[..., None]
    return c, right, ok, c.shape[-1]


def _next_stable(c, right, ok, e):
    """Smallest stable ε ≥ e per wavevector: (..., nc), (..., nc, nb) and e (..., nb)."""
    e = e[..., None, :]
    cc, rr = c[..., None], right[..., None]
    inside = ok & (cc <= e) & (e <= rr)
    ahead = ok & (cc > e)
    return np.where(inside, e, np.where(ahead, cc, np.inf)).min(axis=-2)


def _run_end(c, right, ok, e):
    """End of the stable run of intervals that contains e (e itself if e is unstable)."""
    nc = c.shape[-1]
    run = np.empty(ok.shape)
    run[..., nc - 1, :] = np.where(ok[..., nc - 1, :], right[..., nc - 1, None], -np.inf)
    for i in range(nc - 2, -1, -1):                 # loop over ≤ 7 intervals, not over k
        run[..., i, :] = np.where(ok[..., i, :], np.where(ok[..., i + 1, :], run[..., i + 1, :],
                                                            right[..., i, None]), -np.inf)
    ee = e[..., None, :]
    inside = ok & (c[..., None] <= ee) & (ee <= right[..., None])
    end = np.where(inside, run, -np.inf).max(axis=-2)
    return np.where(np.isfinite(e) & (end >= e), end, e)


def stable_window(D0, D1, *, symmetric, max_iter=100):
    """Exact stable ε window of each branch over a set of wavevectors (axis −3 of D).

    The set of ε ≥ 0 where the branch is stable at every wavevector is the intersection of
    the per-k interval sets of :func:`eps_intervals`; its infimum ε_c is the fixed point of
    ε ← max_k (smallest stable ε ≥ ε at k), and ε_max is the end of the stable run that
    contains ε_c (the smallest over k).

    Returns
    -------
    dict of arrays (..., d + 1): ``eps_crit`` (inf: no ε ≥ 0 stabilises), ``eps_max``,
    ``eps_prev`` (the iterate before ε_c), ``i_crit`` and ``i_max`` (the binding
    wavevector index); and ``n_eval``.

    Examples
    --------
    >>> D0 = np.array([[[-2.0]], [[1.0]]]); D1 = np.array([[[4.0]], [[-1.0]]])
    >>> w = stable_window(D0, D1, symmetric=True)   # ω² = −2 + 4ε and 1 − ε
    >>> float(w["eps_crit"][0]), float(w["eps_max"][0])
    (0.5, 1.0)
    """
    c, right, ok, n_eval = eps_intervals(D0, D1, symmetric=symmetric)
    c, right, ok = c[..., :, :], right, ok
    e = np.zeros(ok.shape[:-3] + ok.shape[-1:])
    prev = e.copy()
    for _ in range(max_iter):
        s = _next_stable(c, right, ok, e[..., None, :])                # (..., K, nb)
        new = s.max(axis=-2)
        if np.array_equal(new, e):
            break
        prev = np.where(new != e, e, prev)
        e = new
    s = _next_stable(c, right, ok, prev[..., None, :])
    i_crit = np.argmax(s, axis=-2)
    run = _run_end(c, right, ok, np.broadcast_to(e[..., None, :], s.shape))
    i_max = np.argmin(run, axis=-2)
    emax = np.where(np.isfinite(e), run.min(axis=-2), np.inf)
    return {"eps_crit": e, "eps_max": emax, "eps_prev": prev, "i_crit": i_crit,
            "i_max": i_max, "n_eval": n_eval}


# --------------------------------------------------------------------------------------
# directions, Brillouin zone, lattice sums on arbitrary wavevectors
# --------------------------------------------------------------------------------------
def brillouin_kmax(lattice, khat):
    """Distance from k = 0 to the first Brillouin-zone boundary along each unit vector.

    Examples
    --------
    >>> round(float(brillouin_kmax("square", np.array([[1.0, 1.0]]) / np.sqrt(2))[0]), 6)
    4.442883
    """
    lat = get_lattice(lattice)
    khat = np.atleast_2d(np.asarray(khat, dtype=float))
    ints = np.stack(np.meshgrid(*([np.arange(-2, 3)] * lat.dim), indexing="ij"),
                    axis=-1).reshape(-1, lat.dim)
    G = ints[np.any(ints != 0, axis=1)] @ lat.reciprocal
    proj = khat @ G.T
    dist = np.where(proj > 1e-12, (G**2).sum(axis=1) / (2 * np.where(proj > 1e-12, proj, 1)),
                    np.inf)
    return dist.min(axis=1)


def wedge_directions(lattice, n_directions):
    """Directions scanning the irreducible wedge: angles (2D) or unit vectors (3D).

    2D: ``n_directions`` equally spaced angles over the wedge; 3D: a triangular grid
    with ``n_directions`` points per edge of the irreducible spherical triangle; 1D: 0.

    Examples
    --------
    >>> np.degrees(wedge_directions("square", 4)).round(6).tolist()
    [0.0, 15.0, 30.0, 45.0]
    >>> wedge_directions("cubic", 3).shape
    (6, 3)
    """
    lat = get_lattice(lattice)
    if lat.dim == 1:
        return np.array([0.0])
    if lat.dim == 2:
        if n_directions == 1:
            return np.array([float(lat.wedge[0])])
        return np.linspace(lat.wedge[0], lat.wedge[1], n_directions)
    a, b, c = (np.asarray(v, dtype=float) for v in lat.wedge)
    m = max(n_directions - 1, 0)
    pts = [a] if m == 0 else [(i * a + j * b + (m - i - j) * c) / m
                              for i in range(m + 1) for j in range(m + 1 - i)]
    v = np.array(pts)
    return v / np.linalg.norm(v, axis=1)[:, None]


def _khat(direction, dim):
    if dim == 1:
        return np.ones((np.size(direction), 1)) * np.sign(np.cos(np.atleast_1d(direction)))[:, None]
    if dim == 2:
        ang = np.atleast_1d(direction)
        return np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    v = np.atleast_2d(direction)
    return v / np.linalg.norm(v, axis=1)[:, None]


class _Engine:
    """Lattice sums and D₀, D₁ for one (kernel, lattice) on the (h, n, ρ̄, γ) grid."""

    def __init__(self, st, model, local_R):
        self.st, self.model, self.local_R = st, model, local_R
        self.symmetric = model != "full" or not local_R
        lat, ker = st.lattice, st.kernel
        hh, nn = np.meshgrid(st.params["h_over_dp"], st.params["n"], indexing="ij")
        self.offsets = lat.offsets(ker.radius * st.params["h_over_dp"].max())
        self.tables = radial_tables(ker, lat.dim, self.offsets, hh.ravel(), nn.ravel())
        self.nh, self.nn = hh.shape

    def _st(self, sums, khat, shape):
        sums = LatticeSums(**{f: getattr(sums, f).reshape(shape + getattr(sums, f).shape[2:])
                              for f in ("GW", "GR", "t", "tf", "SW")})
        if self.st.dim == 2:
            direction = np.arctan2(khat[:, 1], khat[:, 0])
        elif self.st.dim == 1:
            direction = np.where(khat[:, 0] > 0, 0.0, np.pi)
        else:
            direction = khat
        scalar = {k: False for k in self.st.scalar}
        return dataclasses.replace(self.st, k=np.arange(shape[1], dtype=float), khat=khat,
                                   direction=direction, sums=sums, scalar=scalar)

    def _D01(self, st):
        if self.model == "full":
            D = api._matrix(st, self.local_R)            # (..., ne=2, nr, ng, d, d)
            D0, D1 = D[..., 0, :, :, :, :], D[..., 1, :, :, :, :] - D[..., 0, :, :, :, :]
            return D0, D1
        w = api._omega2(st, self.model, False).transpose(*api._DIMS7).values
        A = w[..., 0, :, :]
        return A[..., None, None], (w[..., 1, :, :] - A)[..., None, None]

    def grid(self, khat, kmag):
        """D₀, D₁ at kvec = khat[i] kmag[i, j] for every (h, n, ρ̄, γ):
        (ndir, nk, nh, nn, nr, ng, d, d)."""
        kv = (khat[:, None, :] * kmag[..., None]).reshape(-1, self.st.dim)
        from .lattice_sums import lattice_sums
        s = lattice_sums(kv, self.offsets, self.tables)
        return self._D01(self._st(s, khat, (khat.shape[0], kmag.shape[1], self.nh, self.nn)))

    def points(self, kvec, ih, in_, ir, ig):
        """D₀, D₁ at one wavevector per parameter point: (P, d, d)."""
        phase = kvec @ self.offsets.T                             # (P, M)
        omc, sn = 1.0 - np.cos(phase), np.sin(phase)
        p = ih * self.nn + in_
        tab = self.tables

        def contract(trig, name):
            t = np.take(tab[name], p, axis=0)                     # (P, M, ...)
            return np.einsum("pm,pm...->p...", trig, t)
        s = LatticeSums(GW=contract(omc, "HW")[:, None], GR=contract(omc, "HR")[:, None],
                        t=contract(sn, "gW")[:, None], tf=contract(sn, "gWf")[:, None],
                        SW=contract(omc, "W")[:, None])
        khat = kvec / np.linalg.norm(kvec, axis=1)[:, None]
        st = self._st(s, khat, (kvec.shape[0], 1, 1, 1))
        st = dataclasses.replace(st, params={**st.params, "h_over_dp": np.array([np.nan]),
                                             "n": np.array([np.nan])})
        D0, D1 = self._D01(st)                                    # (P,1,1,1,nr,ng,d,d)
        P = np.arange(kvec.shape[0])
        return D0[P, 0, 0, 0, ir, ig], D1[P, 0, 0, 0, ir, ig]


# --------------------------------------------------------------------------------------
# the search
# --------------------------------------------------------------------------------------
def _golden_max(f, lo, hi, iters):
    """Lock-step bounded golden-section maximisation of f over [lo, hi] (arrays); the
    bracket ends are evaluated too, so a maximum on the boundary is found."""
    a, b = lo.astype(float), hi.astype(float)
    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        left = f1 >= f2                       # the maximum is in [a, x2]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
        xn = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
        fn = f(xn)
        x1, f1, x2, f2 = (np.where(left, xn, x2), np.where(left, fn, f2),
                          np.where(left, x1, xn), np.where(left, f1, fn))
    cands = np.stack([x1, x2, lo, hi])
    vals = np.stack([f1, f2, f(lo), f(hi)])
    i = np.argmax(vals, axis=0)
    return np.take_along_axis(cands, i[None], 0)[0], np.take_along_axis(vals, i[None], 0)[0]


def _eig_sorted(D, symmetric):
    if symmetric:
        w, v = np.linalg.eigh(0.5 * (D + np.swapaxes(D, -1, -2)))
        return w.astype(complex), v.astype(complex)
    w, v = np.linalg.eig(D)
    order = np.lexsort((w.imag, w.real), axis=-1)
    return np.take_along_axis(w, order, -1), np.take_along_axis(v, order[..., None, :], -1)


def _pad3(v):
    out = np.zeros(v.shape[:-1] + (3,), dtype=v.dtype)
    out[..., :v.shape[-1]] = v
    return out


def _block(kernel, lattice, model, *, h_over_dp, n, rho_ratio, gamma, eps, direction,
           local_R, eos, positive_term, k_points, n_directions, refine_iters):
    """All outputs for one (kernel, lattice, model) over the parameter arrays."""
    lat = get_lattice(lattice)
    dim = lat.dim
    scan = direction is None
    if scan:
        dirs = wedge_directions(lat, n_directions)
    else:
        dirs = np.asarray(direction, dtype=float)
        dirs = np.atleast_2d(dirs) if dim == 3 else np.atleast_1d(dirs)
    st = api.prepare(1.0, kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                     eps=[0.0, 1.0], rho_ratio=rho_ratio,
                     direction=dirs[0] if dim == 3 else float(dirs[0]),
                     gamma=gamma, eos=eos, positive_term=positive_term)
    eng = _Engine(st, model, local_R)
    khat = _khat(dirs, dim)
    ndir = khat.shape[0]
    kmax = brillouin_kmax(lat, khat)
    sgrid = np.arange(1, k_points + 1) / k_points
    kmag = kmax[:, None] * sgrid[None, :]
    kv = khat[:, None, :] * kmag[..., None]                            # (ndir, nk, d)
    D0, D1 = eng.grid(khat, kmag)                      # (ndir, nk, nh, nn, nr, ng, d, d)
    D0 = np.moveaxis(D0, (0, 1), (4, 5))               # (nh, nn, nr, ng, ndir, nk, d, d)
    D1 = np.moveaxis(D1, (0, 1), (4, 5))
    pshape = D0.shape[:4]
    if scan:                                           # K = every (direction, k)
        D0 = D0.reshape(pshape + (ndir * k_points,) + D0.shape[-2:])
        D1 = D1.reshape(pshape + (ndir * k_points,) + D1.shape[-2:])
    win = stable_window(D0, D1, symmetric=eng.symmetric)
    e_c, e_m, e_prev = win["eps_crit"], win["eps_max"], win["eps_prev"]     # (*lead, nbb)
    nbb = e_c.shape[-1]
    nb = nbb - 1

    def dir_k(i, pidx):
        """(direction index, k index) of flat K index i for point indices pidx."""
        if scan:
            return i // k_points, i % k_points
        return pidx[4], i

    def objective(kind, e_ref, pidx, ib):
        ih, in_, ir, ig = pidx[:4]

        def f(kvec):
            a, b = eng.points(kvec, ih, in_, ir, ig)
            c, r, ok, _ = eps_intervals(a, b, symmetric=eng.symmetric)
            er = np.repeat(e_ref[:, None], nbb, axis=1)
            if kind == "lo":
                v = _next_stable(c, r, ok, er)
            else:
                v = -_run_end(c, r, ok, er)
            return v[np.arange(kvec.shape[0]), ib]
        return f

    def refine(kind, mask, i_bind, e_ref, value):
        """Golden-section refinement of the binding wavevector (k, then angle in 2D)."""
        pidx = np.nonzero(mask)
        *pp, ib = pidx
        ib = np.asarray(ib)
        idr, ik = dir_k(i_bind[pidx], pp)
        kvec = kv[idr, ik]
        best = value[pidx].copy()
        if ib.size == 0 or refine_iters == 0:
            return pidx, kvec, best
        f = objective(kind, e_ref[pidx], pp, ib)
        sign = 1.0 if kind == "lo" else -1.0
        # grid point i is s = (i + 1)/k_points: bracket [s_{i-1}, s_{i+1}] within (0, 1]
        lo = np.where(ik == 0, 0.5, ik.astype(float)) / k_points
        hi = np.minimum(ik + 2.0, k_points) / k_points
        u = khat[idr]
        s_b, v_b = _golden_max(lambda sv: f(u * (sv * kmax[idr])[:, None]), lo, hi,
                               refine_iters)
        better = sign * v_b > sign * best
        best = np.where(better, sign * v_b, best)
        kvec = np.where(better[:, None], u * (s_b * kmax[idr])[:, None], kvec)
        if scan and dim == 2 and ndir > 1:
            th = dirs
            lo_t, hi_t = th[np.maximum(idr - 1, 0)], th[np.minimum(idr + 1, ndir - 1)]
            kk = np.linalg.norm(kvec, axis=1)

            def kv_t(t):
                w = np.stack([np.cos(t), np.sin(t)], -1)
                return w * np.minimum(kk, brillouin_kmax(lat, w))[:, None]
            t_b, v_b = _golden_max(lambda t: f(kv_t(t)), lo_t, hi_t, refine_iters)
            better = sign * v_b > sign * best
            best = np.where(better, sign * v_b, best)
            kvec = np.where(better[:, None], kv_t(t_b), kvec)
            # and k once more along the refined direction
            kk = np.linalg.norm(kvec, axis=1)
            u = kvec / kk[:, None]
            kb = brillouin_kmax(lat, u)
            lo_k = np.maximum(kk - kb / k_points, 0.5 * kb / k_points)
            hi_k = np.minimum(kk + kb / k_points, kb)
            k_b, v_b = _golden_max(lambda x: f(u * x[:, None]), lo_k, hi_k, refine_iters)
            better = sign * v_b > sign * best
            best = np.where(better, sign * v_b, best)
            kvec = np.where(better[:, None], u * k_b[:, None], kvec)
        return pidx, kvec, best

    kvec_c = np.full(e_c.shape + (dim,), np.nan)
    kvec_m = np.full(e_c.shape + (dim,), np.nan)
    m = np.isfinite(e_c) & (e_c > 0)
    pidx, kq, best = refine("lo", m, win["i_crit"], e_prev, e_c)
    e_c[pidx] = best
    kvec_c[pidx] = kq
    m = np.isfinite(e_c) & np.isfinite(e_m)
    pidx, kq, best = refine("hi", m, win["i_max"], e_c, e_m)
    e_m[pidx] = best
    kvec_m[pidx] = kq
    closed = e_c > e_m                                  # refinement closed the window
    e_c = np.where(closed, np.inf, e_c)
    e_m = np.where(np.isfinite(e_c), e_m, np.nan)
    kvec_c[~(np.isfinite(e_c) & (e_c > 0))] = np.nan
    kvec_m[~np.isfinite(e_m)] = np.nan

    # --- which branch sets the overall ε_c, and the polarisations -----------------------
    eb = e_c[..., :nb]
    overall_inf = ~np.isfinite(e_c[..., nb])
    any_inf = ~np.isfinite(eb).all(-1)
    b_crit = np.where(overall_inf, np.where(any_inf, np.argmax(~np.isfinite(eb), -1), -1),
                      np.argmax(np.where(np.isfinite(eb), eb, -1), -1))
    col_branch = np.concatenate([np.broadcast_to(np.arange(nb), b_crit.shape + (nb,)),
                                 b_crit[..., None]], axis=-1)
    pol = np.full(e_c.shape + (dim,), np.nan)
    have = np.isfinite(kvec_c[..., 0]) & (col_branch >= 0)
    pidx = np.nonzero(have)
    if pidx[0].size:
        ih, in_, ir, ig = pidx[:4]
        kq = kvec_c[pidx]
        if model == "full":
            a, b = eng.points(kq, ih, in_, ir, ig)
            _, v = _eig_sorted(a + e_c[pidx][:, None, None] * b, eng.symmetric)
            pv = v[np.arange(kq.shape[0]), :, col_branch[pidx]].real
        else:
            pv = kq.copy()
        pv = pv / np.linalg.norm(pv, axis=-1, keepdims=True)
        big = np.take_along_axis(pv, np.argmax(np.abs(pv), -1)[:, None], -1)
        pol[pidx] = pv * np.where(big < 0, -1.0, 1.0)
    khc = kvec_c / np.linalg.norm(kvec_c, axis=-1, keepdims=True)
    long_frac = np.einsum("...i,...i->...", pol, khc) ** 2

    # --- growth rates at ε = 0 and at the user's ε; the most unstable mode -------------
    eps_user = np.atleast_1d(np.asarray(eps, dtype=float))
    g0 = api.growth_rate(api._eigvals(D0, eng.symmetric)).values.max(axis=-2)  # (*lead, nb)
    Du = D0[..., None, :, :, :] + eps_user[:, None, None, None] * D1[..., None, :, :, :]
    gu = api.growth_rate(api._eigvals(Du, eng.symmetric)).values      # (*lead, ne, K, nb)
    iu = np.argmax(gu, axis=-2)
    g_u = np.take_along_axis(gu, iu[..., None, :], -2)[..., 0, :]       # (*lead, ne, nb)
    if scan:
        kv_u = kv.reshape(-1, dim)[iu]
    else:
        kv_u = kv[np.arange(ndir)[:, None, None], iu]     # lead ends with direction
        kv_u = kv[np.arange(ndir).reshape((1,) * 4 + (ndir, 1, 1)), iu]
    kv_u = np.where((g_u > 0)[..., None], kv_u, np.nan)

    # --- long-wavelength sound-speed error at the user's ε (through the public ω²) -----
    d0 = 0.0 if dim != 3 else np.array([1.0, 0.0, 0.0])
    w = api.omega2(K_LONG, kernel=kernel, lattice=lattice, h_over_dp=st.params["h_over_dp"],
                   n=st.params["n"], eps=np.concatenate([[0.0], eps_user]),
                   rho_ratio=st.params["rho_ratio"], direction=d0, model=model,
                   local_R=local_R, gamma=st.params["gamma"], eos=eos,
                   positive_term=positive_term)
    w = w.real if model != "full" else w.real.max("branch")
    w = w.transpose("h_over_dp", "n", "rho_ratio", "gamma", "eps")
    cs2 = (w.c_s.transpose("rho_ratio", "gamma").values ** 2)[None, None, :, :, None]
    wv = w.values
    cs2_err = wv[..., 1:] / (K_LONG**2 * cs2) - 1
    cs2_ap = (wv[..., 1:] - wv[..., :1]) / (K_LONG**2 * cs2)

    # --- assemble --------------------------------------------------------------------
    pdims = ("h_over_dp", "n", "rho_ratio", "gamma")
    ld = pdims if scan else pdims + ("direction",)
    coords = {p: st.params[p] for p in pdims}
    coords["eps"] = eps_user
    coords["branch"] = np.arange(nb)
    coords["xyz"] = np.array(["x", "y", "z"])
    if not scan:
        coords["direction"] = np.arange(ndir) if dim == 3 else dirs
    if not scan:
        cs2_err = np.broadcast_to(cs2_err[..., None, :], cs2_err.shape[:4] + (ndir,)
                                  + cs2_err.shape[4:])
        cs2_ap = np.broadcast_to(cs2_ap[..., None, :], cs2_ap.shape[:4] + (ndir,)
                                 + cs2_ap.shape[4:])

    def azim(v):
        if dim == 1:
            return np.where(np.isnan(v[..., 0]), np.nan, np.where(v[..., 0] > 0, 0.0, np.pi))
        return np.arctan2(v[..., 1], v[..., 0])

    def kabs(v):
        return np.linalg.norm(v, axis=-1)

    bd, ebd = ld + ("branch",), ld + ("eps", "branch")
    B = slice(0, nb)
    ds = xr.Dataset(
        {
            "eps_crit_branch": (bd, e_c[..., B], {
                "long_name": "critical ε per branch",
                "comment": "smallest ε ≥ 0 with the branch stable at every k; inf: none"}),
            "eps_max_branch": (bd, e_m[..., B], {
                "long_name": "upper end of the stable ε window starting at eps_crit"}),
            "k_crit_branch": (bd, kabs(kvec_c[..., B, :]), {"units": "1/Δp"}),
            "direction_crit_branch": (bd, azim(kvec_c[..., B, :]), {
                "units": "rad", "long_name": "azimuth of k* from the x axis"}),
            "kvec_crit_branch": (bd + ("xyz",), _pad3(kvec_c[..., B, :]), {"units": "1/Δp"}),
            "k_max_branch": (bd, kabs(kvec_m[..., B, :]), {
                "units": "1/Δp", "long_name": "wavenumber that ends the stable window"}),
            "polarisation_branch": (bd + ("xyz",), _pad3(pol[..., B, :]), {
                "long_name": "eigenvector of D(k*; ε_c) (real part)"}),
            "longitudinal_fraction_branch": (bd, long_frac[..., B], {
                "long_name": "|polarisation · k̂*|²"}),
            "growth_max_eps0_branch": (bd, g0, {"units": "c0/Δp"}),
            "growth_max_branch": (ebd, g_u, {"units": "c0/Δp",
                                             "long_name": "max growth rate at the given ε"}),
            "kvec_unstable_branch": (ebd + ("xyz",), _pad3(kv_u), {
                "units": "1/Δp", "long_name": "most unstable wavevector at the given ε"}),
            "direction_unstable_branch": (ebd, azim(kv_u), {"units": "rad"}),
            "eps_crit": (ld, e_c[..., nb], {
                "long_name": "critical ε (all branches)",
                "comment": "smallest ε ≥ 0 with every branch stable at every k; inf: none"}),
            "eps_max": (ld, e_m[..., nb], {
                "long_name": "upper end of the stable ε window (all branches)"}),
            "branch_crit": (ld, b_crit.astype(np.int64), {
                "long_name": "branch that sets eps_crit (−1: no single branch)"}),
            "k_crit": (ld, kabs(kvec_c[..., nb, :]), {"units": "1/Δp"}),
            "direction_crit": (ld, azim(kvec_c[..., nb, :]), {"units": "rad"}),
            "kvec_crit": (ld + ("xyz",), _pad3(kvec_c[..., nb, :]), {"units": "1/Δp"}),
            "polarisation": (ld + ("xyz",), _pad3(pol[..., nb, :]), {}),
            "growth_max_eps0": (ld, g0.max(-1), {"units": "c0/Δp"}),
            "growth_max": (ld + ("eps",), g_u.max(-1), {"units": "c0/Δp"}),
            "stable": (ld + ("eps",), (g_u.max(-1) == 0).astype(np.int8), {
                "long_name": "stable at the given ε (1) or not (0)"}),
            "cs2_error": (ld + ("eps",), cs2_err, {
                "long_name": "ω²/(k²c_s²) − 1 of the stiffest branch at k = K_LONG along x"}),
            "cs2_error_ap": (ld + ("eps",), cs2_ap, {
                "long_name": "artificial-pressure part: (ω²(ε) − ω²(0))/(k²c_s²)"}),
        },
        coords=coords,
    )
    ds.attrs["evals_per_k"] = int(win["n_eval"] + 2)
    return ds


def _check_names(name, value, valid):
    vals = [value] if isinstance(value, str) else list(value) if isinstance(
        value, (list, tuple, np.ndarray)) else None
    if vals is None or len(vals) == 0:
        raise ValueError(f"{name} must be a name or a non-empty list of names, got {value!r}")
    for v in vals:
        if not isinstance(v, str):
            raise ValueError(f"{name} entries must be names (str), got {v!r}")
        if v not in valid:
            raise ValueError(f"unknown {name} {v!r}; choose one of {sorted(valid)}")
    return vals, isinstance(value, str)


def check_critical_args(*, kernel, lattice, h_over_dp, n, rho_ratio, model, direction,
                        gamma, eps, eos, positive_term, k_points, n_directions, refine_iters):
    """Validate every input of :func:`critical_eps` (cheaply, before any work).

    Raises ValueError naming the offending value; returns the normalised lists/arrays.

    Examples
    --------
    >>> check_critical_args(kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4,
    ...     rho_ratio=0.95, model="nope", direction=None, gamma=7.0, eps=0.2, eos="tait",
    ...     positive_term=True, k_points=8, n_directions=2, refine_iters=0)
    Traceback (most recent call last):
    ...
    ValueError: unknown model 'nope'; choose one of ['full', 'longitudinal', 'paper']
    """
    from . import MODELS
    from .kernels import KERNELS
    from .lattices import LATTICES

    kernels, k_scalar = _check_names("kernel", kernel, KERNELS)
    lattices, l_scalar = _check_names("lattice", lattice, LATTICES)
    models, m_scalar = _check_names("model", model, MODELS)
    for name, v, lo in (("k_points", k_points, 2), ("n_directions", n_directions, 1),
                        ("refine_iters", refine_iters, 0)):
        if isinstance(v, bool) or not isinstance(v, Integral) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    arrays = {}
    for name, val in (("h_over_dp", h_over_dp), ("n", n), ("rho_ratio", rho_ratio),
                      ("gamma", gamma), ("eps", eps)):
        arr, scalar = api._param(name, val, low=0.0, strict=name not in ("n", "eps"))
        arrays[name] = (arr, scalar)
    if direction is not None:
        darr = np.asarray(direction, dtype=float)
        if darr.size == 0:
            raise ValueError(f"direction is empty: {direction!r}")
    # validate every (kernel, lattice) combination before any work (prepare checks it all)
    for ker in kernels:
        for lat in lattices:
            lt = get_lattice(lat)
            if direction is not None:
                api.direction_vector(direction, lt.dim)
            api.prepare(1.0, kernel=ker, lattice=lat, h_over_dp=arrays["h_over_dp"][0],
                        n=arrays["n"][0], eps=arrays["eps"][0],
                        rho_ratio=arrays["rho_ratio"][0], gamma=arrays["gamma"][0],
                        eos=eos, positive_term=positive_term,
                        direction=0.0 if lt.dim < 3 else [1.0, 0.0, 0.0])
            get_kernel(ker)
    return kernels, lattices, models, arrays, (k_scalar, l_scalar, m_scalar)


def critical_eps(*, kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4,
                 rho_ratio=0.95, model="full", direction=None, local_R=True, gamma=7.0,
                 eps=0.2, eos="tait", positive_term=True, k_points=64, n_directions=7,
                 refine_iters=20) -> xr.Dataset:
    """Exact critical artificial-pressure coefficient ε_c, per branch, over parameter maps.

    Parameters
    ----------
    kernel, lattice, model : str or list of str
        As in :func:`dispersion.omega2`; a list gives a dim of that name.
    h_over_dp, n, rho_ratio, gamma : float or 1-D array
        h/Δp, artificial-pressure exponent, ρ̄/ρ₀, Tait exponent; an array gives a dim.
    direction : None, float, 1-D array (2D angles in rad) or (N, 3) array (3D)
        ``None`` scans the irreducible wedge of the lattice (``n_directions`` angles in 2D,
        a triangular grid with ``n_directions`` points per edge in 3D) and reports the
        worst direction; otherwise ε_c along each given direction (an array gives a dim).
    local_R : bool
        ``full`` only: R from the local pressure (D non-symmetric, complex ω² possible).
    eps : float or 1-D array
        The ε ≥ 0 at which growth rates, the most unstable mode and the long-wavelength
        sound-speed error are reported (an array gives a dim ``eps``).
    eos : {"tait", "linear"}
    positive_term : bool
        Include the 0.01 positive-pressure term (2.9).
    k_points : int
        Wavenumbers per direction, k = k_BZ(k̂) j / k_points, j = 1 … k_points, with k_BZ
        the Brillouin-zone boundary along k̂.
    n_directions : int
        Directions of the wedge scan (see ``direction``).
    refine_iters : int
        Golden-section iterations of the bounded refinement in k (and in angle for 2D
        wedge scans) around the worst grid point; 0 keeps the grid maximum.

    Returns
    -------
    xarray.Dataset
        ``eps_crit`` (all branches), ``branch_crit``, ``k_crit``, ``direction_crit``
        (azimuth of k* in rad), per-branch ``*_branch`` variables (ε_c, k*, k-vector,
        polarisation, its longitudinal fraction, max growth rate at ε = 0 and at ``eps``,
        the most unstable mode at ``eps``), ``growth_max_eps0``, ``growth_max``,
        ``stable`` (int), ``cs2_error`` and ``cs2_error_ap`` (long-wavelength ω²/(k²c_s²)
        − 1 and its artificial-pressure part).  ε_c = inf: no ε ≥ 0 stabilises the
        branch; k* etc. are then NaN and ``kvec_unstable_branch`` with
        ``growth_max_branch`` describe the most unstable mode at ``eps``.

    Examples
    --------
    >>> ds = critical_eps(model="paper", direction=0.0, k_points=16, h_over_dp=1.3)
    >>> round(float(ds.eps_crit), 3), round(float(ds.k_crit), 3)   # paper: ≈ 0.19 at k = π
    (0.191, 3.142)
    """
    from . import __version__

    kernels, lattices, models, arrays, flags = check_critical_args(
        kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n, rho_ratio=rho_ratio,
        model=model, direction=direction, gamma=gamma, eps=eps, eos=eos,
        positive_term=positive_term, k_points=k_points, n_directions=n_directions,
        refine_iters=refine_iters)
    k_scalar, l_scalar, m_scalar = flags
    # --- work ----------------------------------------------------------------------------
    dir_scalar = direction is not None and np.ndim(direction) == (1 if any(
        get_lattice(lt).dim == 3 for lt in lattices) else 0)
    evals = {}
    out_k = []
    for ker in kernels:
        out_l = []
        for lat in lattices:
            out_m = []
            for mod in models:
                ds = _block(ker, lat, mod, h_over_dp=arrays["h_over_dp"][0],
                            n=arrays["n"][0], rho_ratio=arrays["rho_ratio"][0],
                            gamma=arrays["gamma"][0], eps=arrays["eps"][0],
                            direction=direction, local_R=local_R, eos=eos,
                            positive_term=positive_term, k_points=k_points,
                            n_directions=n_directions, refine_iters=refine_iters)
                evals[f"{ker}/{lat}/{mod}"] = ds.attrs.pop("evals_per_k")
                out_m.append(ds)
            out_l.append(xr.concat(out_m, dim=_pd_index("model", models), join="outer"))
        out_k.append(xr.concat(out_l, dim=_pd_index("lattice", lattices), join="outer"))
    ds = xr.concat(out_k, dim=_pd_index("kernel", kernels), join="outer")
    for name, sc in (("kernel", k_scalar), ("lattice", l_scalar), ("model", m_scalar)):
        if sc:
            ds = ds.squeeze(name)
    ds = ds.transpose(*[d for d in ("kernel", "lattice", "model") if d in ds.dims], ...)
    squeeze = [name for name, (_, sc) in arrays.items() if sc]
    if dir_scalar:
        squeeze.append("direction")
    ds = ds.squeeze([d for d in squeeze if d in ds.dims])
    ds = ds.drop_vars([c for c, sc in (("kernel", k_scalar), ("lattice", l_scalar),
                                       ("model", m_scalar)) if sc])
    ds.attrs = {
        "title": "critical artificial-pressure coefficient (Monaghan 2000, sec. 3)",
        "software": "tensile dispersion", "version": __version__,
        "kernel": ",".join(kernels), "lattice": ",".join(lattices), "model": ",".join(models),
        "local_R": int(bool(local_R)), "eos": str(eos), "positive_term": int(positive_term),
        "direction": "wedge scan" if direction is None else repr(np.asarray(direction).tolist()),
        "k_points": int(k_points), "n_directions": int(n_directions),
        "refine_iters": int(refine_iters), "k_long": K_LONG, "eps_cap": EPS_CAP,
        "evals_per_k": ", ".join(f"{k}: {v}" for k, v in evals.items()),
        "k_grid": "k = k_BZ(khat) * j / k_points, j = 1..k_points",
        "units": "k in 1/dp, growth rates in c0/dp, rho0 = c0 = dp = 1",
        "reference": "Monaghan 2000, J. Comput. Phys. 159, sec. 3; DESIGN.md",
    }
    for name, (arr, sc) in arrays.items():
        ds.attrs[name] = float(arr[0]) if sc else repr(arr.tolist())
    return ds


def _pd_index(name, values):
    """A named 1-D coordinate for xr.concat."""
    return xr.DataArray(list(values), dims=name, name=name)
