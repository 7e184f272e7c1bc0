"""The XSPH sign check of the initial state, the solver's form of the engine's warning.

The engine (:func:`dispersion.omega2`) warns with :class:`dispersion.XsphSignWarning`
where the XSPH factor χ(k) = 1 − ε_X Σ_b (m_b/ρ_b)(1 − cos k·r_ab) W_ab of (4.14) is
negative: there the XSPH velocity overshoots the displacement it smooths and a stable mode
grows.  :func:`warn_xsph_sign` evaluates the same χ on the particles of a state (a sample
of at most ``SAMPLE`` of them) for wavevectors up to beyond the zone corner of the nearest
spacing, and warns the same way before a run starts.
"""
from __future__ import annotations

import warnings

import numpy as np

from .parallel import jit

__all__ = ["xsph_factor_min", "warn_xsph_sign", "SAMPLE"]

#: Most particles whose χ is evaluated (evenly spaced indices).
SAMPLE = 2000


#: |k| of the sample, in units of π/r_min: 0.1, 0.15, …, 1.5 (evenly spaced).
K_FIRST, K_STEP, K_COUNT = 0.1, 0.05, 29


def _directions(dim):
    """Directions over a half sphere: (D, dim)."""
    if dim == 1:
        dirs = np.ones((1, 1))
    elif dim == 2:
        th = np.linspace(0.0, np.pi, 24, endpoint=False)
        dirs = np.stack([np.cos(th), np.sin(th)], 1)
    else:
        n = 48                                      # Fibonacci points on the half sphere
        z = (np.arange(n) + 0.5) / n
        phi = np.arange(n) * np.pi * (3.0 - np.sqrt(5.0))
        s = np.sqrt(1.0 - z**2)
        dirs = np.stack([s * np.cos(phi), s * np.sin(phi), z], 1)
    return dirs


@jit
def _chi_sums(x, box, vol, i, j, W, stride, dirs, k0, dk, nk):
    """s[row, q·nk + m] = Σ_b V_b W_ab (1 − cos k·r_ab) of the sampled particles a
    (a % stride = 0, row a // stride), k = (k0 + m dk) dirs[q]: the cosines of the nk
    evenly spaced |k| of one direction by the angle-addition recurrence (two sin/cos per
    pair and direction)."""
    n, d = x.shape
    nd = dirs.shape[0]
    s = np.zeros(((n + stride - 1) // stride, nd * nk))
    r = np.empty(d)
    for p in range(i.size):
        a, b = i[p], j[p]
        ta, tb = a % stride == 0, b % stride == 0
        w = W[p]
        if not (ta or tb) or w <= 0.0:
            continue
        for k in range(d):
            rk = x[a, k] - x[b, k]
            if box[k] > 0:
                rk -= box[k] * np.round(rk / box[k])
            r[k] = rk
        wa, wb = vol[b] * w, vol[a] * w
        ra, rb = a // stride, b // stride
        for q in range(nd):
            proj = 0.0
            for k in range(d):
                proj += dirs[q, k] * r[k]
            c, sn = np.cos(k0 * proj), np.sin(k0 * proj)
            cd, sd = np.cos(dk * proj), np.sin(dk * proj)
            o = q * nk
            for m in range(nk):
                om = 1.0 - c
                if ta:
                    s[ra, o + m] += wa * om
                if tb:
                    s[rb, o + m] += wb * om
                c, sn = c * cd - sn * sd, sn * cd + c * sd
    return s


def xsph_factor_min(x, m, rho, i, j, W, eps_x, box=None, r_min=None):
    """The smallest χ(k) of (4.14) over the sampled particles and wavevectors.

    Parameters
    ----------
    x : (N, d) positions; m, rho : (N,) masses and densities.
    i, j, W : the pairs (each once) and their kernel values.
    eps_x : float, the XSPH coefficient.
    box : (d,) periodic lengths (0: not periodic), optional.
    r_min : float, the nearest pair distance (default: from the pairs).

    Examples
    --------
    >>> x = np.arange(20.0)[:, None]                       # a chain, Δp = 1, h = 1.3
    >>> from dispersion.kernels import get_kernel
    >>> i, j = np.triu_indices(20, 1)
    >>> W = get_kernel("cubic_spline").W(np.abs(x[i, 0] - x[j, 0]), 1.3, dim=1)
    >>> bool(xsph_factor_min(x, np.ones(20), np.ones(20), i, j, W, 0.5) > 0)
    True
    >>> bool(xsph_factor_min(x, np.ones(20), np.ones(20), i, j, W, 5.0) < 0)
    True
    """
    x = np.asarray(x, float)
    n, dim = x.shape
    i, j, W = np.asarray(i), np.asarray(j), np.asarray(W, float)
    keep = W > 0
    i, j, W = i[keep], j[keep], W[keep]
    if i.size == 0 or eps_x == 0:
        return 1.0
    stride = max(1, int(np.ceil(n / SAMPLE)))
    box = np.zeros(dim) if box is None else np.broadcast_to(np.asarray(box, float), (dim,))
    if r_min is None:
        r = x[i] - x[j]
        per = box > 0
        r[:, per] -= box[per] * np.round(r[:, per] / box[per])
        r_min = float(np.min(np.linalg.norm(r, axis=1)))
    unit = np.pi / r_min
    vol = np.asarray(m, float) / np.asarray(rho, float)
    s = _chi_sums(x, np.ascontiguousarray(box, dtype=float), vol, i.astype(np.intp),
                  j.astype(np.intp), W, stride, _directions(dim), K_FIRST * unit,
                  K_STEP * unit, K_COUNT)
    return float(np.min(1.0 - eps_x * s))


def warn_xsph_sign(model, ctx):
    """Warn (:class:`dispersion.XsphSignWarning`) if the model's XSPH coefficient makes χ
    negative on the state of ``ctx`` (its first evaluation), as the engine would."""
    from dispersion import XsphSignWarning

    eps_x = [float(t.eps_x) for t in model.terms if getattr(t, "name", "") == "xsph"]
    if not eps_x or max(eps_x) == 0:
        return
    s = ctx.state
    box = None if s.box is None else np.asarray(s.box, float)
    chi = xsph_factor_min(s.x, s.m, ctx.rho, ctx.i, ctx.j, ctx.W, max(eps_x), box=box)
    if chi < 0:
        warnings.warn(f"xsph={max(eps_x)!r}: the XSPH factor chi = 1 - eps_X sum (m/rho)"
                      f"(1 - cos k.r) W reaches {chi:.4g} < 0 on the initial state, so "
                      "omega2 changes sign there (the XSPH velocity overshoots the "
                      "displacement it smooths and the scheme is unstable) (4.14)",
                      XsphSignWarning, stacklevel=4)
