"""What :func:`dispersion.critical_eps` reports about modes: growth, polarisation, sound speed.

* :func:`labelled_eig` — eigenvalues and eigenvectors of D by polarisation (the
  longitudinal-like one has the largest |X·k̂|²/|X|², as in
  :func:`dispersion.critical.eps_window.classify`);
* :func:`growth` — the largest growth rate |Im √ω²| over the zone at given ε, per
  polarisation: the grid maximum refined in |k| and direction, and every other sampled
  wavevector (refinements, complex-band points) taken into account;
* :func:`sound_speed_error` — ω²/(k²c_s²) − 1 of the longitudinal branch at k = K_LONG
  along x (the long-wavelength cost of the artificial pressure).

Units: growth rates in c₀/Δp, k in 1/Δp.
"""
from __future__ import annotations

import numpy as np

from .. import operator as op
from .eps_window import STABLE_TOL, classify, labelled_eigvals
from .zone import refine

__all__ = ["labelled_eig", "growth", "sound_speed_error", "critical_polarisation", "K_LONG"]

#: Wavenumber of the long-wavelength sound-speed check (1/Δp).
K_LONG = 0.01
#: Grid-local maxima of the growth rate refined per (parameter point, ε, polarisation).
N_GROWTH = 2


def labelled_eig(D0, D1, khat, eps, symmetric):
    """Eigenvalues (..., nb) and unit eigenvectors (..., nb, d) of D₀ + εD₁ by
    polarisation (transverse-like first, the longitudinal-like one last), with the labels
    of :func:`dispersion.critical.eps_window.classify`.

    Examples
    --------
    >>> w, v = labelled_eig(np.diag([1.0, 3.0]), np.zeros((2, 2)), np.array([0.0, 1.0]), 0.0,
    ...                     True)
    >>> w.real.tolist(), np.abs(v[1]).tolist()          # k̂ = y: the y-polarised one is L
    ([1.0, 3.0], [0.0, 1.0])
    """
    eps = np.asarray(eps, dtype=float)
    D0 = np.asarray(D0, dtype=float)
    lead = np.broadcast_shapes(D0.shape[:-2], np.shape(D1)[:-2], eps.shape)
    D0 = np.broadcast_to(D0, lead + D0.shape[-2:])
    D1 = np.broadcast_to(np.asarray(D1, dtype=float), lead + D0.shape[-2:])
    iv = classify(D0, D1, khat, symmetric=symmetric)
    eps = np.broadcast_to(eps, lead)
    i = iv.at(eps)
    pos = np.take_along_axis(iv.pos, i[..., None, None], -2)[..., 0, :]
    D = D0 + eps[..., None, None] * D1
    w, v = op.eig(D, symmetric)
    w, v = np.asarray(w, complex), np.swapaxes(np.asarray(v, complex), -1, -2)
    return np.take_along_axis(w, pos, -1), np.take_along_axis(v, pos[..., None], -2)


def _growth_of(w, D, shift=0.0):
    """|Im √ω²| (0 within the stable tolerance) of the eigenvalues w of D; with a growth
    floor D is D + γ²I (``shift`` = γ²): stable as the search classifies it, the growth
    rate that of ω² = w − γ²."""
    scale = np.max(np.abs(D), axis=(-2, -1))[..., None]
    g = np.abs(np.sqrt((w - shift).astype(complex)).imag)
    stable = (w.real >= -STABLE_TOL * scale) & (np.abs(w.imag) <= STABLE_TOL * scale)
    return np.where(stable, 0.0, g)


def _label_growth(D0, D1, khat, eps, symmetric, iv=None, exact=True, shift=0.0):
    """Growth rate of each polarisation (..., nb) at ε (``iv``: the classification of
    D₀, D₁, if already known)."""
    w = labelled_eigvals(D0, D1, khat, eps, symmetric=symmetric, iv=iv, exact_labels=exact)
    return _growth_of(w, np.asarray(D0) + np.asarray(eps)[..., None, None] * np.asarray(D1),
                      shift)


def growth(sampler, grid, D0, D1, eps, *, extra=None, iters=20, iv=None):
    """Largest growth rate per parameter point, ε and polarisation over the zone.

    Parameters
    ----------
    sampler, grid
        :class:`~dispersion.critical.zone.Sampler` and :class:`~dispersion.critical.zone.ZoneGrid`.
    D0, D1 : (P, K, d, d)
        D on the grid.
    eps : (P, E)
        The ε of each parameter point.
    extra : (kvec (S, d), param (S,)), optional
        Other wavevectors to include (the search's refinements, complex-band points).
    iv : Intervals (P, K, ...), optional
        The grid's classification (:func:`dispersion.critical.eps_window.classify` of D₀, D₁).

    Returns
    -------
    g : (P, E, nb) growth rates (c₀/Δp); kv : (P, E, nb, d) where (NaN if 0).
    """
    P, K = D0.shape[:2]
    E = eps.shape[1]
    kvg = grid.kvec
    kh = kvg / np.maximum(np.linalg.norm(kvg, axis=1), 1e-300)[:, None]
    sh = sampler.shift
    gg = np.stack([_label_growth(D0, D1, kh[None], eps[:, e, None], sampler.symmetric, iv=iv,
                                 shift=sh) for e in range(E)], axis=1)       # (P, E, K, nb)
    nb = gg.shape[-1]
    j = np.argmax(gg, axis=2)                                         # (P, E, nb)
    g = np.take_along_axis(gg, j[:, :, None, :], 2)[:, :, 0]
    kv = kvg[j]                                                       # (P, E, nb, d)
    # refine the largest few positive grid-local maxima in |k| and direction
    from .bands import _local_extrema, _top
    gk = np.moveaxis(gg, 2, -1).reshape(-1, K)                        # (P·E·nb, K)
    ext = _local_extrema(gk, grid.neighbours, maximum=True) & (gk > 0)
    rows, cols = _top(ext, gk, N_GROWTH)
    if rows.size and iters:
        pp, ee, bb = np.unravel_index(rows, (P, E, nb))

        def f(k, pp=pp, ee=ee, bb=bb, exact=False):
            a, b = sampler.points(k, pp)
            khk = k / np.maximum(np.linalg.norm(k, axis=1), 1e-300)[:, None]
            return _label_growth(a, b, khk, eps[pp, ee], sampler.symmetric, exact=exact,
                                 shift=sh)[np.arange(pp.size), bb]
        kr, _ = refine(grid, f, kvg[cols], iters=iters, value=gk[rows, cols],
                       sweeps=(1.0, 0.5, 0.25) if grid.scan else (1.0,))
        vr = f(kr, exact=True)                          # the labels exactly, at the end
        best = np.full(P * E * nb, -np.inf)
        np.maximum.at(best, rows, vr)
        win = vr == best[rows]
        better = win & (vr > g[pp, ee, bb])
        g[pp[better], ee[better], bb[better]] = vr[better]
        kv[pp[better], ee[better], bb[better]] = kr[better]
    if extra is not None and len(extra[1]):
        ks, ps = extra
        a, b = sampler.points(ks, ps)
        khs = ks / np.maximum(np.linalg.norm(ks, axis=1), 1e-300)[:, None]
        ivs = classify(a, b, khs, symmetric=sampler.symmetric)      # once, for every ε
        gs = _label_growth(a[:, None], b[:, None], khs[:, None], eps[ps],
                           sampler.symmetric, iv=type(ivs)(*(x[:, None] for x in ivs)),
                           shift=sh)                                     # (S, E, nb)
        for e in range(E):
            for b_ in range(nb):
                v = gs[:, e, b_]
                best = np.full(P, -np.inf)
                np.maximum.at(best, ps, v)
                better = best > g[:, e, b_]
                if better.any():
                    idx = np.full(P, -1)
                    hit = v == best[ps]
                    idx[ps[hit]] = np.nonzero(hit)[0]
                    rows = np.nonzero(better & (idx >= 0))[0]
                    g[rows, e, b_] = best[rows]
                    kv[rows, e, b_] = ks[idx[rows]]
    kv = np.where((g > 0)[..., None], kv, np.nan)
    return g, kv


def sound_speed_error(sampler, eps):
    """ω²_L/(k²c_s²) − 1 at k = K_LONG along x for ε (P, E), and its artificial-pressure
    part (ω²_L(ε) − ω²_L(0))/(k²c_s²): (P, E) each (for a solid c_s² is replaced by the
    continuum longitudinal c_s² + 2μ(1 − t_f)/ρ̄: ``sampler.cs2``)."""
    d = sampler.dim
    kx = np.zeros((1, d))
    kx[0, 0] = K_LONG
    D0, D1 = sampler.grid(kx)                                         # (P, 1, d, d)
    D0, D1 = D0[:, 0], D1[:, 0]
    kh = np.zeros(d)
    kh[0] = 1.0
    ee = np.concatenate([np.zeros((eps.shape[0], 1)), eps], axis=1)
    w = labelled_eigvals(D0[:, None], D1[:, None], kh, ee, symmetric=sampler.symmetric)
    wl = w[..., -1].real - sampler.shift                              # (P, E + 1)
    cs2 = sampler.cs2[:, None]
    return wl[:, 1:] / (K_LONG**2 * cs2) - 1, (wl[:, 1:] - wl[:, :1]) / (K_LONG**2 * cs2)


def sound_speed_change(cs2_error, cs2_error_ap):
    """c(ε)/c(0) − 1 of the long-wave longitudinal sound speed, from
    :func:`sound_speed_error`'s two parts: ω²(ε)/ω²(0) = (1 + e)/(1 + e − e_ap)."""
    e, ap = np.asarray(cs2_error, float), np.asarray(cs2_error_ap, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt((1 + e) / (1 + e - ap)) - 1


def critical_polarisation(sampler, kv, p, eps, label):
    """The real part (unit, largest component positive) of the eigenvector ``label`` of
    D(k; ε) at M wavevectors, and its longitudinal fraction |X·k̂|²."""
    a, b = sampler.points(kv, p)
    kh = kv / np.maximum(np.linalg.norm(kv, axis=1), 1e-300)[:, None]
    _, v = labelled_eig(a, b, kh, eps, sampler.symmetric)
    x = v[np.arange(p.size), label].real
    x = x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)
    big = np.take_along_axis(x, np.argmax(np.abs(x), -1)[:, None], -1)
    x = x * np.where(big < 0, -1.0, 1.0)
    return x, np.einsum("...i,...i->...", x, kh) ** 2
