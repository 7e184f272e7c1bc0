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

from dataclasses import dataclass
from numbers import Integral

import numpy as np
import xarray as xr

from . import api
from . import operator as op
from .checks import check_param
from .eps_window import EPS_CAP, eps_intervals, next_stable, run_end, stable_window
from .kernels import get_kernel
from .lattice_sums import LatticeSums, lattice_sums, radial_tables
from .lattices import direction_vector, get_lattice

__all__ = ["critical_eps", "eps_intervals", "stable_window", "brillouin_kmax",
           "wedge_directions", "check_critical_args", "EPS_CAP"]

#: Wavenumber of the long-wavelength sound-speed check (1/Δp).
K_LONG = 0.01
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


# --------------------------------------------------------------------------------------
# directions and Brillouin zone (the lattice objects own them)
# --------------------------------------------------------------------------------------
def brillouin_kmax(lattice, khat):
    """Distance from k = 0 to the first Brillouin-zone boundary along each unit vector
    (:meth:`dispersion.lattices.Lattice.brillouin_kmax`).

    Examples
    --------
    >>> round(float(brillouin_kmax("square", np.array([[1.0, 1.0]]) / np.sqrt(2))[0]), 6)
    4.442883
    """
    return get_lattice(lattice).brillouin_kmax(khat)


def wedge_directions(lattice, n_directions):
    """Directions scanning the irreducible wedge
    (:meth:`dispersion.lattices.Lattice.wedge_directions`).

    Examples
    --------
    >>> np.degrees(wedge_directions("square", 4)).round(6).tolist()
    [0.0, 15.0, 30.0, 45.0]
    >>> wedge_directions("cubic", 3).shape
    (6, 3)
    """
    return get_lattice(lattice).wedge_directions(n_directions)


# --------------------------------------------------------------------------------------
# D₀ and D₁ at arbitrary wavevectors
# --------------------------------------------------------------------------------------
class _Engine:
    """Lattice sums and D₀, D₁ (D = D₀ + εD₁) for one (kernel, lattice, model) on the
    (h, n, ρ̄, γ) grid of ``st`` (a :class:`dispersion.api.Setup` made with eps = [0, 1])."""

    def __init__(self, st, model, local_R):
        self.st, self.model, self.local_R = st, model, local_R
        self.symmetric = model != "full" or not local_R
        lat, ker = st.lattice, st.kernel
        hh, nn = np.meshgrid(st.params["h_over_dp"], st.params["n"], indexing="ij")
        self.offsets = lat.offsets(ker.radius * st.params["h_over_dp"].max())
        self.tables = radial_tables(ker, lat.dim, self.offsets, hh.ravel(), nn.ravel())
        self.nh, self.nn = hh.shape
        full = model == "full"
        self.coef = op.fluid_coefficients(st.params, st.eos, st.mass,
                                          positive_term=st.positive_term,
                                          local_R=full and local_R)
        self.terms = op.fluid_terms(full and local_R)

    def _D01(self, sums, khat):
        """(..., ne=2, nr, ng[, d, d]) -> D₀, D₁ (..., nr, ng, d, d)."""
        if self.model == "full":
            D = op.assemble(sums, self.coef, self.terms)      # (..., ne=2, nr, ng, d, d)
            D0, D1 = D[..., 0, :, :, :, :], D[..., 1, :, :, :, :] - D[..., 0, :, :, :, :]
            return D0, D1
        w = op.projected_omega2(sums, self.coef, khat, self.model)
        A = w[..., 0, :, :]
        return A[..., None, None], (w[..., 1, :, :] - A)[..., None, None]

    def grid(self, khat, kmag):
        """D₀, D₁ at kvec = khat[i] kmag[i, j] for every (h, n, ρ̄, γ):
        (ndir, nk, nh, nn, nr, ng, d, d)."""
        kv = (khat[:, None, :] * kmag[..., None]).reshape(-1, self.st.dim)
        s = lattice_sums(kv, self.offsets, self.tables)
        shape = (khat.shape[0], kmag.shape[1], self.nh, self.nn)
        return self._D01(s.map(lambda a: a.reshape(shape + a.shape[2:])), khat)

    def points(self, kvec, ih, in_, ir, ig):
        """D₀, D₁ at one wavevector per parameter point: (P, d, d)."""
        phase = kvec @ self.offsets.T                             # (P, M)
        omc, sn = 1.0 - np.cos(phase), np.sin(phase)
        p = ih * self.nn + in_
        tab = self.tables

        def contract(trig, name):
            t = np.take(tab[name], p, axis=0)                     # (P, M, ...)
            return np.einsum("pm,pm...->p...", trig, t)[:, None, None, None]
        s = LatticeSums(GW=contract(omc, "HW"), GR=contract(omc, "HR"),
                        t=contract(sn, "gW"), tf=contract(sn, "gWf"), SW=contract(omc, "W"))
        khat = kvec / np.linalg.norm(kvec, axis=1)[:, None]
        D0, D1 = self._D01(s, khat)                                # (P,1,1,1,nr,ng,d,d)
        P = np.arange(kvec.shape[0])
        return D0[P, 0, 0, 0, ir, ig], D1[P, 0, 0, 0, ir, ig]


# --------------------------------------------------------------------------------------
# the search, step by step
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


def _pad3(v):
    out = np.zeros(v.shape[:-1] + (3,), dtype=v.dtype)
    out[..., :v.shape[-1]] = v
    return out


@dataclass
class _Grid:
    """The wavevector grid of one search and D₀, D₁ on it.

    ``D0``, ``D1``: (nh, nn, nr, ng, K, d, d) with K = every (direction, k) of a wedge
    scan, or (nh, nn, nr, ng, ndir, k_points, d, d) for given directions.
    """

    eng: _Engine
    lattice: object
    scan: bool
    dirs: np.ndarray
    khat: np.ndarray
    kmax: np.ndarray
    kv: np.ndarray
    k_points: int
    D0: np.ndarray
    D1: np.ndarray

    @property
    def ndir(self):
        return self.khat.shape[0]

    def dir_k(self, i, pidx):
        """(direction index, k index) of flat K index i for point indices pidx."""
        if self.scan:
            return i // self.k_points, i % self.k_points
        return pidx[4], i


def _setup_grid(kernel, lattice, model, *, h_over_dp, n, rho_ratio, gamma, direction,
                local_R, eos, positive_term, k_points, n_directions) -> _Grid:
    """Step 1: the directions (the wedge scan or the given ones), k = k_BZ(k̂) j/k_points
    and D₀, D₁ on that grid."""
    lat = get_lattice(lattice)
    dim = lat.dim
    scan = direction is None
    if scan:
        dirs = lat.wedge_directions(n_directions)
    else:
        dirs = np.asarray(direction, dtype=float)
        dirs = np.atleast_2d(dirs) if dim == 3 else np.atleast_1d(dirs)
    st = api.prepare(1.0, kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                     eps=[0.0, 1.0], rho_ratio=rho_ratio,
                     direction=dirs[0] if dim == 3 else float(dirs[0]),
                     gamma=gamma, eos=eos, positive_term=positive_term)
    eng = _Engine(st, model, local_R)
    khat = lat.unit_vectors(dirs)
    kmax = lat.brillouin_kmax(khat)
    sgrid = np.arange(1, k_points + 1) / k_points
    kmag = kmax[:, None] * sgrid[None, :]
    kv = khat[:, None, :] * kmag[..., None]                            # (ndir, nk, d)
    D0, D1 = eng.grid(khat, kmag)                      # (ndir, nk, nh, nn, nr, ng, d, d)
    D0 = np.moveaxis(D0, (0, 1), (4, 5))               # (nh, nn, nr, ng, ndir, nk, d, d)
    D1 = np.moveaxis(D1, (0, 1), (4, 5))
    if scan:                                           # K = every (direction, k)
        pshape = D0.shape[:4]
        D0 = D0.reshape(pshape + (khat.shape[0] * k_points,) + D0.shape[-2:])
        D1 = D1.reshape(pshape + (khat.shape[0] * k_points,) + D1.shape[-2:])
    return _Grid(eng, lat, scan, dirs, khat, kmax, kv, k_points, D0, D1)


def _objective(g, kind, e_ref, pidx, ib, nbb):
    """The function of the wavevector that the refinement maximises: the smallest stable
    ε ≥ e_ref (``lo``) or minus the end of the stable run containing e_ref (``hi``)."""
    ih, in_, ir, ig = pidx[:4]

    def f(kvec):
        a, b = g.eng.points(kvec, ih, in_, ir, ig)
        c, r, ok, _ = eps_intervals(a, b, symmetric=g.eng.symmetric)
        er = np.repeat(e_ref[:, None], nbb, axis=1)
        if kind == "lo":
            v = next_stable(c, r, ok, er)
        else:
            v = -run_end(c, r, ok, er)
        return v[np.arange(kvec.shape[0]), ib]
    return f


def _refine(g, kind, mask, i_bind, e_ref, value, refine_iters, nbb):
    """Step 2: golden-section refinement of the binding wavevector (k, then angle in 2D)."""
    pidx = np.nonzero(mask)
    *pp, ib = pidx
    ib = np.asarray(ib)
    idr, ik = g.dir_k(i_bind[pidx], pp)
    kvec = g.kv[idr, ik]
    best = value[pidx].copy()
    if ib.size == 0 or refine_iters == 0:
        return pidx, kvec, best
    f = _objective(g, kind, e_ref[pidx], pp, ib, nbb)
    sign = 1.0 if kind == "lo" else -1.0
    k_points, kmax, lat = g.k_points, g.kmax, g.lattice
    # grid point i is s = (i + 1)/k_points: bracket [s_{i-1}, s_{i+1}] within (0, 1]
    lo = np.where(ik == 0, 0.5, ik.astype(float)) / k_points
    hi = np.minimum(ik + 2.0, k_points) / k_points
    u = g.khat[idr]
    s_b, v_b = _golden_max(lambda sv: f(u * (sv * kmax[idr])[:, None]), lo, hi,
                           refine_iters)
    better = sign * v_b > sign * best
    best = np.where(better, sign * v_b, best)
    kvec = np.where(better[:, None], u * (s_b * kmax[idr])[:, None], kvec)
    if g.scan and lat.dim == 2 and g.ndir > 1:
        th = g.dirs
        lo_t, hi_t = th[np.maximum(idr - 1, 0)], th[np.minimum(idr + 1, g.ndir - 1)]
        kk = np.linalg.norm(kvec, axis=1)

        def kv_t(t):
            w = np.stack([np.cos(t), np.sin(t)], -1)
            return w * np.minimum(kk, lat.brillouin_kmax(w))[:, None]
        t_b, v_b = _golden_max(lambda t: f(kv_t(t)), lo_t, hi_t, refine_iters)
        better = sign * v_b > sign * best
        best = np.where(better, sign * v_b, best)
        kvec = np.where(better[:, None], kv_t(t_b), kvec)
        # and k once more along the refined direction
        kk = np.linalg.norm(kvec, axis=1)
        u = kvec / kk[:, None]
        kb = lat.brillouin_kmax(u)
        lo_k = np.maximum(kk - kb / k_points, 0.5 * kb / k_points)
        hi_k = np.minimum(kk + kb / k_points, kb)
        k_b, v_b = _golden_max(lambda x: f(u * x[:, None]), lo_k, hi_k, refine_iters)
        better = sign * v_b > sign * best
        best = np.where(better, sign * v_b, best)
        kvec = np.where(better[:, None], u * k_b[:, None], kvec)
    return pidx, kvec, best


def _windows(g, refine_iters):
    """Steps 1–2: the stable window per branch on the grid, refined; returns ε_c, ε_max
    and their wavevectors, (*lead, nb + 1) and (*lead, nb + 1, d), and the grid window."""
    win = stable_window(g.D0, g.D1, symmetric=g.eng.symmetric)
    e_c, e_m, e_prev = win["eps_crit"], win["eps_max"], win["eps_prev"]     # (*lead, nbb)
    nbb = e_c.shape[-1]
    dim = g.lattice.dim
    kvec_c = np.full(e_c.shape + (dim,), np.nan)
    kvec_m = np.full(e_c.shape + (dim,), np.nan)
    m = np.isfinite(e_c) & (e_c > 0)
    pidx, kq, best = _refine(g, "lo", m, win["i_crit"], e_prev, e_c, refine_iters, nbb)
    e_c[pidx] = best
    kvec_c[pidx] = kq
    m = np.isfinite(e_c) & np.isfinite(e_m)
    pidx, kq, best = _refine(g, "hi", m, win["i_max"], e_c, e_m, refine_iters, nbb)
    e_m[pidx] = best
    kvec_m[pidx] = kq
    closed = e_c > e_m                                  # refinement closed the window
    e_c = np.where(closed, np.inf, e_c)
    e_m = np.where(np.isfinite(e_c), e_m, np.nan)
    kvec_c[~(np.isfinite(e_c) & (e_c > 0))] = np.nan
    kvec_m[~np.isfinite(e_m)] = np.nan
    return e_c, e_m, kvec_c, kvec_m, win


def _polarisations(g, model, e_c, kvec_c):
    """Step 3: which branch sets the overall ε_c, and each critical mode's polarisation
    (the real eigenvector of D(k*; ε_c)) with its longitudinal fraction |X·k̂*|²."""
    nb = e_c.shape[-1] - 1
    dim = g.lattice.dim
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
            a, b = g.eng.points(kq, ih, in_, ir, ig)
            _, v = op.eig(a + e_c[pidx][:, None, None] * b, g.eng.symmetric)
            pv = v[np.arange(kq.shape[0]), :, col_branch[pidx]].real
        else:
            pv = kq.copy()
        pv = pv / np.linalg.norm(pv, axis=-1, keepdims=True)
        big = np.take_along_axis(pv, np.argmax(np.abs(pv), -1)[:, None], -1)
        pol[pidx] = pv * np.where(big < 0, -1.0, 1.0)
    khc = kvec_c / np.linalg.norm(kvec_c, axis=-1, keepdims=True)
    long_frac = np.einsum("...i,...i->...", pol, khc) ** 2
    return b_crit, pol, long_frac


def _growth(g, eps_user):
    """Step 4: the largest growth rate |Im √ω²| over the grid at ε = 0 and at each user ε,
    and the wavevector of the most unstable mode."""
    sym = g.eng.symmetric
    D0, D1 = g.D0, g.D1
    g0 = api.growth_rate(op.eigvals(D0, sym)).values.max(axis=-2)          # (*lead, nb)
    Du = D0[..., None, :, :, :] + eps_user[:, None, None, None] * D1[..., None, :, :, :]
    gu = api.growth_rate(op.eigvals(Du, sym)).values                  # (*lead, ne, K, nb)
    iu = np.argmax(gu, axis=-2)
    g_u = np.take_along_axis(gu, iu[..., None, :], -2)[..., 0, :]       # (*lead, ne, nb)
    if g.scan:
        kv_u = g.kv.reshape(-1, g.lattice.dim)[iu]
    else:
        kv_u = g.kv[np.arange(g.ndir).reshape((1,) * 4 + (g.ndir, 1, 1)), iu]
    kv_u = np.where((g_u > 0)[..., None], kv_u, np.nan)
    return g0, g_u, kv_u


def _sound_speed(g, kernel, lattice, model, local_R, eos, positive_term, eps_user):
    """Step 5: long-wavelength ω²/(k²c_s²) − 1 at the user's ε and its artificial-pressure
    part, at k = K_LONG along x (through the public ω²)."""
    st = g.eng.st
    d0 = 0.0 if g.lattice.dim != 3 else np.array([1.0, 0.0, 0.0])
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
    if not g.scan:
        cs2_err = np.broadcast_to(cs2_err[..., None, :], cs2_err.shape[:4] + (g.ndir,)
                                  + cs2_err.shape[4:])
        cs2_ap = np.broadcast_to(cs2_ap[..., None, :], cs2_ap.shape[:4] + (g.ndir,)
                                 + cs2_ap.shape[4:])
    return cs2_err, cs2_ap


def _block(kernel, lattice, model, *, h_over_dp, n, rho_ratio, gamma, eps, direction,
           local_R, eos, positive_term, k_points, n_directions, refine_iters):
    """All outputs for one (kernel, lattice, model) over the parameter arrays."""
    g = _setup_grid(kernel, lattice, model, h_over_dp=h_over_dp, n=n, rho_ratio=rho_ratio,
                    gamma=gamma, direction=direction, local_R=local_R, eos=eos,
                    positive_term=positive_term, k_points=k_points,
                    n_directions=n_directions)
    e_c, e_m, kvec_c, kvec_m, win = _windows(g, refine_iters)
    b_crit, pol, long_frac = _polarisations(g, model, e_c, kvec_c)
    eps_user = np.atleast_1d(np.asarray(eps, dtype=float))
    g0, g_u, kv_u = _growth(g, eps_user)
    cs2_err, cs2_ap = _sound_speed(g, kernel, lattice, model, local_R, eos, positive_term,
                                   eps_user)
    ds = _dataset(g, e_c, e_m, kvec_c, kvec_m, b_crit, pol, long_frac, g0, g_u, kv_u,
                  cs2_err, cs2_ap, eps_user)
    ds.attrs["evals_per_k"] = int(win["n_eval"] + 2)
    return ds


def _dataset(g, e_c, e_m, kvec_c, kvec_m, b_crit, pol, long_frac, g0, g_u, kv_u, cs2_err,
             cs2_ap, eps_user):
    """Step 6: the Dataset of one (kernel, lattice, model)."""
    st, dim, scan, dirs = g.eng.st, g.lattice.dim, g.scan, g.dirs
    nb = e_c.shape[-1] - 1
    pdims = ("h_over_dp", "n", "rho_ratio", "gamma")
    ld = pdims if scan else pdims + ("direction",)
    coords = {p: st.params[p] for p in pdims}
    coords["eps"] = eps_user
    coords["branch"] = np.arange(nb)
    coords["xyz"] = np.array(["x", "y", "z"])
    if not scan:
        coords["direction"] = np.arange(g.ndir) if dim == 3 else dirs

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
        arr, scalar = check_param(name, val, low=0.0, strict=name not in ("n", "eps"))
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
                direction_vector(direction, lt.dim)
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
