"""Exact critical artificial-pressure coefficient of a perfect SPH lattice: every stable ε.

D(k; ε) = D₀(k) + εD₁(k) exactly (R̄ and κ are linear in ε, also with R from the local
pressure: :func:`dispersion.artificial_pressure.linearised_R`), so at every wavevector the ε axis is classified exactly, with no
bisection in ε (:func:`dispersion.critical.eps_window.classify`): the eigenvalues cross zero only
at the roots of det(D₀ + εD₁), turn complex only at the roots of the discriminant, and
(2D) exchange their polarisation labels only at the root of k̂ᵀDk̂ − k̂⊥ᵀDk̂⊥.

Over the whole irreducible Brillouin zone — the wedge of directions and |k| up to the zone
boundary, an area in 2D and a volume in 3D, the k → 0 limit included — the stable set in
ε of each polarisation is the complement of the union of the unstable ε of every
wavevector; :func:`dispersion.critical.search.search` makes that union complete (a grid, the
complex bands along degeneracy curves and sheets, bubbles between grid points, and every
end of every stable interval refined in |k| and direction).  Reported are all stable
intervals (``stable_start``/``stable_end``, a union when there are several), ε_c = the
smallest stable ε, and ε_max = the end of the interval that starts there.  Ends are
accurate to :data:`dispersion.critical.eps_window.EPS_TOL` × max(1, ε) (checked against a brute
force of the zone in ``tests/test_critical_zone.py``); "stable" means Re ω² ≥ −τ max|D|
and |Im ω²| ≤ τ max|D|, τ = :data:`dispersion.critical.eps_window.STABLE_TOL`.

Branches are identified by polarisation: the longitudinal-like branch is the eigenvector
with the largest overlap |X·k̂|², the others transverse-like; the one-branch models
(``paper``, ``longitudinal``) have the longitudinal branch only.

Units: Δp = ρ₀ = c₀ = 1, k in 1/Δp, growth rates in c₀/Δp.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import xarray as xr

from ..lattices import get_lattice
from ..physics import Physics
from .args import check_critical_args
from .eps_window import (
    EPS_CAP,
    EPS_TOL,
    STABLE_TOL,
    eps_intervals,
    polarisation_labels,
    stable_window,
)
from .modes import (
    K_LONG,
    critical_polarisation,
    growth,
    sound_speed_change,
    sound_speed_error,
)
from .search import search
from .witness import witnesses
from .zone import S0, Sampler, ZoneGrid

__all__ = ["critical_eps", "eps_intervals", "stable_window", "brillouin_kmax",
           "wedge_directions", "check_critical_args", "EPS_CAP", "K_LONG"]

_P = Physics()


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


def _pad3(v):
    out = np.zeros(v.shape[:-1] + (3,), dtype=v.dtype)
    out[..., :v.shape[-1]] = v
    out[..., v.shape[-1]:] = np.where(np.isnan(v[..., :1]), np.nan, 0.0)
    return out


# --------------------------------------------------------------------------------------
# one (kernel, lattice, model)
# --------------------------------------------------------------------------------------
def _search_one(sampler, grid, eps_user, refine_iters):
    """Search, critical modes, growth and sound speed for the P points of ``sampler``."""
    res = search(sampler, grid, refine_iters=refine_iters)
    P, ncol = res.count.shape
    nb = ncol - 1
    n_i = res.start.shape[-1]               # every stable interval: no cap
    start = np.where(res.count[..., None] > np.arange(n_i), res.start, np.nan)
    end = np.where(res.count[..., None] > np.arange(n_i), res.end, np.nan)
    wit = witnesses(sampler, res, res.hulls, grid)
    res.stats.update({f"witness_{k}": v for k, v in wit["stats"].items()})
    slot = (np.arange(n_i) < res.count[..., None])[..., None]         # used interval slots
    e_c = np.where(res.count > 0, start[..., 0], np.inf)                 # (P, ncol)
    e_m = np.where(res.count > 0, end[..., 0], np.nan)
    kv_c = np.where((e_c > 0)[..., None], res.kv_start[:, :, 0], np.nan)
    kv_m = res.kv_end[:, :, 0]
    # the branch that sets the all-branch ε_c (old convention: −1 if none does alone)
    eb = e_c[:, :nb]
    overall_inf = ~np.isfinite(e_c[:, nb])
    any_inf = ~np.isfinite(eb).all(-1)
    b_crit = np.where(overall_inf, np.where(any_inf, np.argmax(~np.isfinite(eb), -1), -1),
                      np.argmax(np.where(np.isfinite(eb), eb, -1), -1))
    col_label = np.concatenate([np.broadcast_to(np.arange(nb), (P, nb)), b_crit[:, None]], 1)
    pol = np.full((P, ncol, sampler.dim), np.nan)
    lf = np.full((P, ncol), np.nan)
    have = np.isfinite(kv_c[..., 0]) & (col_label >= 0) & np.isfinite(e_c)
    pp, cc = np.nonzero(have)
    if pp.size:
        x, f = critical_polarisation(sampler, kv_c[pp, cc], pp, e_c[pp, cc], col_label[pp, cc])
        pol[pp, cc], lf[pp, cc] = x, f
    # the recommended ε: the smallest that stabilises every branch, else the smallest that
    # stabilises the longitudinal (compressional) branch
    rec = np.where(np.isfinite(e_c[:, nb]), e_c[:, nb], e_c[:, nb - 1])
    rec_end = np.where(np.isfinite(e_c[:, nb]), e_m[:, nb], e_m[:, nb - 1])
    rec_ok = np.isfinite(rec)
    rec = np.where(rec_ok, rec, 0.0)
    # growth and cost are evaluated just inside the interval that starts at ε_rec (at ε_c
    # itself the binding mode is marginal)
    rec_in = np.where(rec_ok, np.minimum(rec + 2 * EPS_TOL * np.maximum(1.0, rec),
                                         0.5 * (rec + np.where(np.isfinite(rec_end),
                                                               rec_end, 2 * rec + 1))), 0.0)
    eps_all = np.concatenate([np.zeros((P, 1)), np.broadcast_to(eps_user, (P, eps_user.size)),
                              rec_in[:, None]], axis=1)
    D0, D1 = res.D
    ks, ps = res.samples
    extra = (ks[res.n_grid:], ps[res.n_grid:])            # the refinements, not the grid
    g, kv_g = growth(sampler, grid, D0, D1, eps_all, extra=extra, iters=refine_iters,
                     iv=res.iv)
    cs_err, cs_ap = sound_speed_error(sampler, eps_all[:, 1:])
    return {"start": start, "end": end, "count": res.count, "e_c": e_c, "e_m": e_m,
            "kv_start": res.kv_start, "kv_end": res.kv_end,
            "kv_c": kv_c, "kv_m": kv_m, "b_crit": b_crit, "pol": pol, "lf": lf,
            "rec": np.where(rec_ok, rec, np.nan), "g": g, "kv_g": kv_g, "cs_err": cs_err,
            "cs_ap": cs_ap, "stats": res.stats, "w_kvec": wit["kvec"],
            "w_growth": np.where(slot, wit["growth"], np.nan), "w_eps": wit["eps"],
            "w_ok": np.where(slot, wit["witnessed"].astype(float), np.nan)}


def _block(physics, lattice, model, *, h_over_dp, rho_ratio, direction, k_points,
           n_directions, refine_iters, growth_tol=0.0):
    """All outputs for one (physics' kernel, lattice, model) over the parameter arrays."""
    sampler = Sampler(physics, lattice, model, h_over_dp=h_over_dp, rho_ratio=rho_ratio,
                      growth_tol=growth_tol)
    eps = physics.eps
    eps_user = np.atleast_1d(np.asarray(eps, dtype=float))
    lat = sampler.lattice
    scan = direction is None
    # a prestress (or the component rule's frame) breaks the point symmetry: the whole zone
    whole = not sampler.op.invariant(lat, sampler.coef)
    if scan:
        grid = ZoneGrid.build(lat, k_points=k_points, n_directions=n_directions, whole=whole)
        outs = [_search_one(sampler, grid, eps_user, refine_iters)]
        dirs = None
    else:
        dirs = np.asarray(direction, dtype=float)
        dirs = np.atleast_2d(dirs) if lat.dim == 3 else np.atleast_1d(dirs)
        outs = [_search_one(sampler, ZoneGrid.build(lat, k_points=k_points, direction=d[None]
                                                    if lat.dim == 3 else np.array([d])),
                            eps_user, refine_iters) for d in dirs]
    ds = _dataset(sampler, outs, eps_user, dirs, model)
    ds.attrs["zone"] = "whole" if whole else "wedge"
    st = sampler.setup
    ds.attrs["physics"] = {**st.model.attrs(), "positive_term": int(st.positive_term),
                           "xsph": st.xsph, "operator": "solid" if st.phys.solid else "fluid"}
    ds.attrs["search_stats"] = "; ".join(
        f"{k}={sum(o['stats'].get(k, 0) for o in outs)}" for k in outs[0]["stats"])
    return ds


def _dataset(sampler, outs, eps_user, dirs, model):
    """The Dataset of one (kernel, lattice, model)."""
    st, dim = sampler.setup, sampler.dim
    nb = outs[0]["e_c"].shape[1] - 1
    n_int = max(o["start"].shape[2] for o in outs)
    for o in outs:                          # one interval axis for every direction
        for name, fill in (("start", np.nan), ("end", np.nan), ("kv_start", np.nan),
                           ("kv_end", np.nan), ("w_kvec", np.nan), ("w_growth", np.nan),
                           ("w_eps", np.nan), ("w_ok", np.nan)):
            a = o[name]
            pad = [(0, 0)] * a.ndim
            pad[2] = (0, n_int - a.shape[2])
            o[name] = np.pad(a, pad, constant_values=fill)
    labels = polarisation_labels(nb)
    E = eps_user.size
    pdims = ("h_over_dp", "n", "rho_ratio", "gamma")
    pshape = sampler.pshape
    scan = dirs is None
    ld = pdims if scan else pdims + ("direction",)

    def arr(name, sl=None):
        a = [o[name] if sl is None else o[name][sl] for o in outs]
        a = np.stack(a, axis=1)                                   # (P, ndir, ...)
        a = a.reshape(pshape + a.shape[1:])
        return a[:, :, :, :, 0] if scan else a

    coords = {p: st.params[p] for p in pdims}
    coords["eps"] = eps_user
    coords["branch"] = np.array(labels)
    coords["interval"] = ("interval", np.arange(n_int),
                          {"units": "1", "long_name": "index of a stable ε interval"})
    coords["xyz"] = np.array(["x", "y", "z"])
    if not scan:
        coords["direction"] = np.arange(dirs.shape[0]) if dim == 3 else dirs

    def azim(v):
        if dim == 1:
            return np.where(np.isnan(v[..., 0]), np.nan, np.where(v[..., 0] > 0, 0.0, np.pi))
        return np.arctan2(v[..., 1], v[..., 0])

    def kabs(v):
        return np.linalg.norm(v, axis=-1)

    B = slice(0, nb)
    e_c, e_m = arr("e_c"), arr("e_m")
    kv_c, kv_m = arr("kv_c"), arr("kv_m")
    pol, lf = arr("pol"), arr("lf")
    start, end, count = arr("start"), arr("end"), arr("count")
    kv_s, kv_e = arr("kv_start"), arr("kv_end")                 # (..., ncol, I, d)
    g, kv_g = arr("g"), arr("kv_g")                 # (..., E + 2, nb[, d])
    g0, gu, grec = g[..., 0, :], g[..., 1:E + 1, :], g[..., E + 1, :]
    kv_u, kv_rec = kv_g[..., 1:E + 1, :, :], kv_g[..., E + 1, :, :]
    rec = arr("rec")
    cs_err, cs_ap = arr("cs_err"), arr("cs_ap")
    h = np.asarray(st.params["h_over_dp"]).reshape((-1,) + (1,) * (rec.ndim - 1))
    g_rec = grec.max(-1)
    worst = np.argmax(grec, -1)
    kv_worst = np.take_along_axis(kv_rec, worst[..., None, None], -2)[..., 0, :]
    with np.errstate(divide="ignore"):
        efold = np.where(g_rec > 0, 1.0 / (np.where(g_rec > 0, g_rec, 1.0) * h), np.inf)
    efold = np.where(np.isfinite(rec), efold, np.nan)
    bd, ebd, ibd = ld + ("branch",), ld + ("eps", "branch"), ld + ("branch", "interval")
    w_kv, w_g, w_e, w_ok = arr("w_kvec"), arr("w_growth"), arr("w_eps"), arr("w_ok")
    ied, iedb = ld + ("interval", "side"), ld + ("branch", "interval", "side")
    coords["side"] = ("side", np.array(["start", "end"]),
                      {"long_name": "which end of the stable interval"})
    w_attrs = {
        "kvec": {"units": "1/Δp", "long_name": "witness: a wavevector where the lattice is "
                 "unstable at witness_eps, just outside the end (NaN: none needed or found)"},
        "growth": {"units": "c0/Δp", "long_name": "growth rate at the witness wavevector and "
                   "witness_eps (0: no witness or none needed; NaN: unused interval slot)"},
        "eps": {"units": "1", "long_name": "ε just outside the end: end − eps_tolerance "
                "max(1, end) for a start, end + eps_tolerance max(1, end) for an end"},
        "ok": {"units": "1", "long_name": "1: the end is witnessed (or needs none: ε = 0, "
               "inf); 0: no witness found — the end is not reported as exact; NaN: unused "
               "interval slot"}}
    witness_vars = {
        "witness_kvec": (ied + ("xyz",), _pad3(w_kv[..., nb, :, :, :]), w_attrs["kvec"]),
        "witness_growth": (ied, w_g[..., nb, :, :], w_attrs["growth"]),
        "witness_eps": (ied, w_e[..., nb, :, :], w_attrs["eps"]),
        "end_witnessed": (ied, w_ok[..., nb, :, :], w_attrs["ok"]),
        "witness_kvec_branch": (iedb + ("xyz",), _pad3(w_kv[..., B, :, :, :]), w_attrs["kvec"]),
        "witness_growth_branch": (iedb, w_g[..., B, :, :], w_attrs["growth"]),
        "witness_eps_branch": (iedb, w_e[..., B, :, :], w_attrs["eps"]),
        "end_witnessed_branch": (iedb, w_ok[..., B, :, :], w_attrs["ok"]),
    }
    no = "inf: no ε ≥ 0 stabilises it"
    ds = xr.Dataset(
        {
            "eps_crit_branch": (bd, e_c[..., B], {
                "long_name": "smallest ε that stabilises the branch at every k of the zone",
                "comment": no}),
            "eps_max_branch": (bd, e_m[..., B], {
                "long_name": "end of the stable ε interval that starts at eps_crit_branch"}),
            "stable_start_branch": (ibd, start[..., B, :], {
                "long_name": "starts of the stable ε intervals of the branch (NaN: unused)"}),
            "stable_end_branch": (ibd, end[..., B, :], {
                "long_name": "ends of the stable ε intervals of the branch (inf: unbounded)"}),
            "kvec_start_branch": (ibd + ("xyz",), _pad3(kv_s[..., B, :, :]), {
                "units": "1/Δp", "long_name": "wavevector binding each stable_start_branch"}),
            "kvec_end_branch": (ibd + ("xyz",), _pad3(kv_e[..., B, :, :]), {
                "units": "1/Δp", "long_name": "wavevector binding each stable_end_branch"}),
            "n_stable_intervals_branch": (bd, count[..., B].astype(np.int64), {
                "units": "1", "long_name": "number of stable ε intervals (> 1: a union)"}),
            "k_crit_branch": (bd, kabs(kv_c[..., B, :]), {"units": "1/Δp"}),
            "direction_crit_branch": (bd, azim(kv_c[..., B, :]), {
                "units": "rad", "long_name": "azimuth of k* from the x axis"}),
            "kvec_crit_branch": (bd + ("xyz",), _pad3(kv_c[..., B, :]), {"units": "1/Δp"}),
            "k_max_branch": (bd, kabs(kv_m[..., B, :]), {
                "units": "1/Δp", "long_name": "wavenumber that ends the stable window"}),
            "kvec_max_branch": (bd + ("xyz",), _pad3(kv_m[..., B, :]), {
                "units": "1/Δp", "long_name": "wavevector that ends the stable window"}),
            "kvec_max": (ld + ("xyz",), _pad3(kv_m[..., nb, :]), {
                "units": "1/Δp", "long_name": "wavevector that ends the stable window (all "
                "branches)"}),
            "polarisation_branch": (bd + ("xyz",), _pad3(pol[..., B, :]), {
                "long_name": "eigenvector of D(k*; ε_c) (real part)"}),
            "longitudinal_fraction_branch": (bd, lf[..., B], {
                "long_name": "|polarisation · k̂*|²"}),
            "growth_max_eps0_branch": (bd, g0, {"units": "c0/Δp"}),
            "growth_max_branch": (ebd, gu, {"units": "c0/Δp",
                                            "long_name": "max growth rate at the given ε"}),
            "kvec_unstable_branch": (ebd + ("xyz",), _pad3(kv_u), {
                "units": "1/Δp", "long_name": "most unstable wavevector at the given ε"}),
            "direction_unstable_branch": (ebd, azim(kv_u), {"units": "rad"}),
            "eps_crit": (ld, e_c[..., nb], {
                "long_name": "smallest ε that stabilises every branch at every k", "comment": no}),
            "eps_max": (ld, e_m[..., nb], {
                "long_name": "end of the stable ε interval (all branches) that starts there"}),
            "stable_start": (ld + ("interval",), start[..., nb, :], {
                "long_name": "starts of the ε intervals where every branch is stable"}),
            "stable_end": (ld + ("interval",), end[..., nb, :], {
                "long_name": "ends of the ε intervals where every branch is stable"}),
            "n_stable_intervals": (ld, count[..., nb].astype(np.int64), {
                "units": "1", "long_name": "number of ε intervals where every branch is "
                "stable (> 1: a union)"}),
            "branch_crit": (ld, arr("b_crit").astype(np.int64), {
                "long_name": "index of the branch that sets eps_crit (−1: no single branch)"}),
            "k_crit": (ld, kabs(kv_c[..., nb, :]), {"units": "1/Δp"}),
            "direction_crit": (ld, azim(kv_c[..., nb, :]), {"units": "rad"}),
            "kvec_crit": (ld + ("xyz",), _pad3(kv_c[..., nb, :]), {"units": "1/Δp"}),
            "polarisation": (ld + ("xyz",), _pad3(pol[..., nb, :]), {}),
            "growth_max_eps0": (ld, g0.max(-1), {"units": "c0/Δp"}),
            "growth_max": (ld + ("eps",), gu.max(-1), {"units": "c0/Δp"}),
            "stable": (ld + ("eps",), (gu.max(-1) == 0).astype(np.int8), {
                "long_name": "stable at the given ε (1) or not (0)"}),
            "cs2_error": (ld + ("eps",), cs_err[..., :E], {
                "long_name": "ω²/(k²c_s²) − 1 of the longitudinal branch at k = K_LONG along x"}),
            "cs2_error_ap": (ld + ("eps",), cs_ap[..., :E], {
                "long_name": "artificial-pressure part: (ω²(ε) − ω²(0))/(k²c_s²)"}),
            "sound_speed_change": (ld + ("eps",), sound_speed_change(cs_err, cs_ap)[..., :E], {
                "units": "1", "long_name": "c(ε)/c(0) − 1: the artificial pressure's change of "
                "the long-wave longitudinal sound speed (k = K_LONG along x)"}),
            "eps_recommended": (ld, rec, {
                "long_name": "recommended ε: eps_crit if finite, else the longitudinal "
                             "branch's eps_crit_branch (NaN: neither exists)"}),
            "growth_recommended": (ld, g_rec, {
                "units": "c0/Δp", "long_name": "max growth rate over the zone just above "
                "eps_recommended (ε_rec + 2 eps_tolerance max(1, ε_rec), inside its interval)"}),
            "branch_unstable_recommended": (ld, np.where(g_rec > 0, worst, -1).astype(np.int64), {
                "long_name": "branch of the fastest-growing mode at eps_recommended (−1: none)"}),
            "kvec_unstable_recommended": (ld + ("xyz",), _pad3(kv_worst), {
                "units": "1/Δp", "long_name": "wavevector of the fastest-growing mode at "
                "eps_recommended"}),
            "efold_time_recommended": (ld, efold, {
                "units": "h/c0", "long_name": "e-folding time of that mode (inf: stable)"}),
            "cs2_error_recommended": (ld, cs_err[..., E], {
                "long_name": "ω²/(k²c_s²) − 1 (longitudinal, k = K_LONG along x) at "
                             "eps_recommended"}),
            "cs2_error_ap_recommended": (ld, cs_ap[..., E], {
                "long_name": "its artificial-pressure part (ω²(ε) − ω²(0))/(k²c_s²)"}),
            **witness_vars,
            "sound_speed_change_recommended": (ld, sound_speed_change(cs_err, cs_ap)[..., E], {
                "units": "1", "long_name": "c(ε)/c(0) − 1 (long-wave longitudinal) at "
                "eps_recommended"}),
        },
        coords=coords,
    )
    return ds


def critical_eps(*, physics=None, kernel=_P.kernel, lattice="square", h_over_dp=1.3,
                 rho_ratio=0.95, model="full", direction=None, k_points=64, n_directions=None,
                 refine_iters=20, growth_tol=0.0, n=_P.n, gamma=_P.gamma, eps=_P.eps,
                 eos=_P.eos, positive_term=_P.positive_term, local_R=_P.local_R,
                 xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density,
                 dp_follows_h=_P.dp_follows_h, dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress,
                 stress_rule=_P.stress_rule, trace_factor=_P.trace_factor,
                 switch_slope=_P.switch_slope) -> xr.Dataset:
    """Every stable ε of every polarisation of a perfect SPH lattice, over parameter maps.

    Parameters
    ----------
    physics : Physics, optional
        The physics (:class:`dispersion.Physics`), or the keywords below build one (as for
        :func:`dispersion.omega2`; a keyword that differs from both its default and the
        Physics is an error).  Its ``eps``, ``n``, ``gamma`` may be 1-D arrays.
    kernel : name, Kernel or sympy expression, or a list of them
        As in :func:`dispersion.omega2` (``make_kernel(...)``, ``gaussian(5)``); a list
        gives a dim ``kernel`` (the kernels' names, which must differ; each replaces the
        Physics' kernel).
    lattice, model : str or list of str
        As in :func:`dispersion.omega2`; a list gives a dim of that name.
    h_over_dp, n, rho_ratio, gamma : float or 1-D array
        h/Δp, artificial-pressure exponent, ρ̄/ρ₀, Tait exponent; an array gives a dim.
    direction : None, float, 1-D array (2D angles in rad) or (N, 3) array (3D)
        ``None`` searches the whole irreducible Brillouin zone (2D: an area, 3D: a volume)
        — every direction modulo inversion when the operator lacks the lattice's point
        symmetry (a prestressed solid, attr ``zone`` = "whole"); otherwise each given
        direction separately (an array gives a dim).  2D angles are in **radians** and
        never a vector (:func:`dispersion.lattices.direction_vector`); the command line
        ``python -m studies.critical_eps --direction`` takes degrees, and ``zone`` (or
        ``wedge``) for None.
    local_R : bool
        ``full`` only: R from the local pressure (D non-symmetric, complex ω² possible).
    eps : float or 1-D array
        The ε ≥ 0 at which growth rates, the most unstable mode and the long-wavelength
        sound-speed error are reported (an array gives a dim ``eps``).
    eos : {"tait", "linear", "polytropic" (alias "ideal_gas"), "isothermal"}
    positive_term : None or bool
        Include the 0.01 positive-pressure term (2.9) (None: yes for a fluid; a solid has
        none).
    xsph : float
        XSPH coefficient (4.14) (:func:`dispersion.omega2`).
    growth_tol : float
        Growth-rate floor γ in c₀/Δp: a real ω² ≥ −γ² counts as stable (0: strict).
        D + γ²I = (D₀ + γ²I) + εD₁ is still affine in ε, so the search stays exact; growth
        rates below it are reported as 0.  A solid's zone boundary has modes whose
        ω² → 0⁻ for every ε; γ = 1e-3 (less than one e-folding in 850 Δp/c₀) keeps them
        from making ε_c infinite (docs/elastic_dispersion.md, sec. 6).
    h_mode, density, dp_follows_h, dp_f, mu, stress, stress_rule, trace_factor, switch_slope
        The physics options of :func:`dispersion.omega2`: variable h, grad-h, or a solid
        (shear modulus ``mu``, deviatoric prestress ``stress`` S̄ (d×d, ρ₀c₀²) with P̄ from
        ``rho_ratio``, artificial-stress rule).  Only ``model="full"`` for those.
    k_points : int
        Radial grid levels, |k| = k_BZ(k̂) j/k_points (j = 1 … k_points, plus the k → 0
        level :data:`dispersion.critical.zone.S0`).
    n_directions : int or None
        Directions of the zone grid: angles over the wedge (2D) or points per edge of the
        irreducible spherical triangle (3D); None: the angular spacing at the zone
        boundary matches the radial one.
    refine_iters : int
        Golden-section iterations of every refinement (0: the grid alone).

    Returns
    -------
    xarray.Dataset
        Dim ``branch`` = the polarisations (``transverse``, ``longitudinal``; 3D
        ``transverse_1``, ``transverse_2``, ``longitudinal``; one-branch models:
        ``longitudinal``).  ``stable_start(_branch)``/``stable_end(_branch)`` (dim
        ``interval``): every stable ε interval, all branches together (and per branch);
        ``eps_crit``, ``eps_max`` (and ``*_branch``): the smallest stable ε (inf: no ε ≥ 0
        stabilises) and the end of the interval starting there; ``k_crit``,
        ``kvec_crit``, ``direction_crit``, ``polarisation``, ``longitudinal_fraction``: the
        mode that sets ε_c; ``growth_max(_branch)``, ``stable``, ``kvec_unstable_branch``:
        the largest growth rate over the zone at ``eps`` and where; ``eps_recommended``
        (ε_c of every branch if finite, else of the longitudinal branch),
        ``growth_recommended``, ``efold_time_recommended`` (units h/c₀),
        ``cs2_error_recommended``; ``cs2_error(_ap)`` at ``eps``.  Attrs give the
        tolerances.

    Examples
    --------
    >>> ds = critical_eps(model="paper", direction=0.0, k_points=16, h_over_dp=1.3)
    >>> round(float(ds.eps_crit), 3), round(float(ds.k_crit), 3)   # paper: ≈ 0.19 at k = π
    (0.191, 3.142)
    """
    kernels, lattices, models, arrays, flags, phys = check_critical_args(**locals())
    from .. import __version__
    local_R = phys.local_R
    k_scalar, l_scalar, m_scalar = flags
    # --- work ----------------------------------------------------------------------------
    dir_scalar = direction is not None and np.ndim(direction) == (1 if any(
        get_lattice(lt).dim == 3 for lt in lattices) else 0)
    stats = {}
    zones, physics_attrs = set(), None
    blocks = []
    for ker in kernels:
        for lat in lattices:
            for mod in models:
                ds = _block(dataclasses.replace(phys, kernel=ker), lat, mod,
                            h_over_dp=arrays["h_over_dp"][0],
                            rho_ratio=arrays["rho_ratio"][0], direction=direction,
                            k_points=k_points, n_directions=n_directions,
                            refine_iters=refine_iters, growth_tol=growth_tol)
                stats[f"{ker.name}/{lat}/{mod}"] = ds.attrs.pop("search_stats")
                zones.add(ds.attrs.pop("zone"))
                if physics_attrs is None:
                    physics_attrs = ds.attrs.pop("physics")
                blocks.append(ds)
    labels = [b for b in _CANON if any(b in ds.branch.values for ds in blocks)]
    blocks = [ds.reindex(branch=labels) for ds in blocks]
    it = iter(blocks)
    out_k = []
    for _ker in kernels:
        out_l = []
        for _lat in lattices:
            out_m = [next(it) for _ in models]
            out_l.append(xr.concat(out_m, dim=_pd_index("model", models), join="outer"))
        out_k.append(xr.concat(out_l, dim=_pd_index("lattice", lattices), join="outer"))
    names = [k.name for k in kernels]
    ds = xr.concat(out_k, dim=_pd_index("kernel", names), join="outer")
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
        "kernel": ",".join(names), "lattice": ",".join(lattices), "model": ",".join(models),
        "local_R": int(bool(local_R)),
        "eos": phys.eos if isinstance(phys.eos, str) else phys.eos.name,
        "positive_term": int(physics_attrs.pop("positive_term")),
        "direction": (("whole Brillouin zone (every direction modulo inversion: the operator "
                       "lacks the lattice's point symmetry)" if "whole" in zones else
                       "whole irreducible Brillouin zone") if direction is None
                      else repr(np.asarray(direction).tolist())),
        "k_points": int(k_points),
        "n_directions": "auto" if n_directions is None else int(n_directions),
        "refine_iters": int(refine_iters), "k_long": K_LONG, "eps_cap": EPS_CAP,
        **physics_attrs, "growth_tol": float(growth_tol),
        "growth_tol_meaning": "a real omega2 >= -growth_tol^2 counts as stable; growth rates "
                              "below growth_tol are reported as 0",
        "eps_tolerance": EPS_TOL,
        "eps_tolerance_meaning": "every end of a stable interval is within eps_tolerance x "
                                 "max(1, eps); narrower stable windows are not reported",
        "stable_tolerance": STABLE_TOL,
        "stable_meaning": "Re omega2 >= -tau max|D| and |Im omega2| <= tau max|D|",
        "branches": "by polarisation: longitudinal = largest |X.khat|^2 (eigenvector X)",
        "search_stats": " | ".join(f"{k}: {v}" for k, v in stats.items()),
        "k_grid": "|k| = k_BZ(khat) * j / k_points, j = 1..k_points, plus |k|/k_BZ = "
                  f"{S0:g} (the k -> 0 limit to O({S0 ** 2:g}))",
        "units": "k in 1/dp, growth rates in c0/dp, efold_time in h/c0, rho0 = c0 = dp = 1",
        "reference": "Monaghan 2000, J. Comput. Phys. 159, sec. 3; docs/critical_eps.md",
    }
    for name, (arr, sc) in arrays.items():
        ds.attrs[name] = float(arr[0]) if sc else repr(arr.tolist())
    return ds


#: Branch labels in the order of the ``branch`` dim (the longitudinal one last).
_CANON = ("transverse", "transverse_1", "transverse_2", "longitudinal")


def _pd_index(name, values):
    """A named 1-D coordinate for xr.concat."""
    return xr.DataArray(list(values), dims=name, name=name)
