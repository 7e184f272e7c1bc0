"""Compiled pair loops of the grad-h formulation (Springel & Hernquist 2002; Price 2012).

Each particle has its own smoothing length h_a, solved together with its summation
density, and every kernel is evaluated at one particle's own h (not the pair mean):

* :func:`gradh_density` — ρ_a(h_a) = Σ_{all b} m_b W(r_ab, h_a) and its derivative
  ∂ρ_a/∂h_a = Σ_{all b} m_b ∂_hW(r_ab, h_a), ∂_hW = −(dW + rW′)/h (the self term b = a
  included: m_a W(0, h_a), −d m_a W(0, h_a)/h_a).  One loop gives both: the Newton solve
  of :class:`simulate.smoothing.GradH` calls it once per iteration, and Ω_a =
  1 + (h_a/(dρ_a)) ∂ρ_a/∂h_a comes from its last call;
* :func:`gradh_momentum` — the pressure and artificial-pressure acceleration

      dv_a/dt = −Σ_b m_b [(A_a/Ω_a + ½R_ab f_a^n) ∇_aW(r_ab, h_a)
                          + (A_b/Ω_b + ½R_ab f_b^n) ∇_aW(r_ab, h_b)],

  A = P/ρ², f_a = W(r_ab, h_a)/W(Δp_a, h_a), R_ab by the pair rule (2.7)–(2.9), with the
  potential of the artificial pressure at frozen R, E_ap = Σ_pairs m_a m_b ½R_ab
  (f_a^n W(h_a) + f_b^n W(h_b))/(n + 1), and the rate of work of its forces ``P_ap``.

The kernel is evaluated in the loops from its piece table (compile-time constants, as in
:mod:`simulate.kernel_eval`).  Both loops follow the pattern of ``docs/solver_core.md``
(pair chunks, per-thread buffers); their numpy forms are in ``tests/sph_oracle.py``.
The derivation and the choice of the artificial-pressure form: ``docs/variable_h.md``.
"""
from __future__ import annotations

import functools

import numba
import numpy as np

from dispersion.artificial_pressure import pair_rule

from ..kernel_eval import table_wdw
from ..parallel import chunk_bounds, chunks, jit, pair_loop, sum_chunks
from .pairsums import ipow, min_image_dx

__all__ = ["gradh_density", "gradh_momentum"]

_rule = jit(inline="always")(pair_rule)


def _table(kernel):
    if kernel.table is None:
        raise ValueError(f"grad-h needs a piecewise-polynomial kernel (a piece table); "
                         f"{kernel.kernel.name!r} has none")
    return kernel.table_tuples


@functools.cache
def _density_kernel(d, per, breaks, uppers, C, dC):
    @pair_loop("gradh_density", d, per, breaks, uppers, C, dC, module=__name__)
    def run(m, x, box, i, j, h, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, 2))
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            for p in range(lo, hi):
                a, b = i[p], j[p]
                r2 = 0.0
                for k in range(d):
                    dxk = min_image_dx(x, box, a, b, k, per[k])
                    r2 += dxk * dxk
                r = np.sqrt(r2)
                ha, hb = h[a], h[b]
                w, dw = table_wdw(r / ha, breaks, uppers, C, dC)
                if w != 0.0 or dw != 0.0:
                    Wa = w / ha**d
                    buf[c, a, 0] += m[b] * Wa
                    buf[c, a, 1] -= m[b] * (d * Wa + r * dw / ha ** (d + 1)) / ha
                w, dw = table_wdw(r / hb, breaks, uppers, C, dC)
                if w != 0.0 or dw != 0.0:
                    Wb = w / hb**d
                    buf[c, b, 0] += m[a] * Wb
                    buf[c, b, 1] -= m[a] * (d * Wb + r * dw / hb ** (d + 1)) / hb
        out = sum_chunks(buf, nchunk)
        w0, _ = table_wdw(0.0, breaks, uppers, C, dC)
        res = np.empty((n, 2))
        for a in range(n):
            W0 = w0 / h[a] ** d
            res[a, 0] = out[a, 0] + m[a] * W0
            res[a, 1] = out[a, 1] - d * m[a] * W0 / h[a]
        return res

    return run


def gradh_density(kernel, m, x, box, i, j, h):
    """ρ_a = Σ_{all b} m_b W(r_ab, h_a) and ∂ρ_a/∂h_a, each particle at its own h.

    Parameters
    ----------
    kernel : simulate.kernel_eval.PairKernel
        A kernel with a piece table.
    m, x, box, i, j : arrays
        Masses, positions, periodic box (0: open axis), pairs i < j.
    h : (N,) array
        Smoothing length of each particle.

    Returns
    -------
    (ρ, ∂ρ/∂h) : two (N,) arrays (the self term included).

    Examples
    --------
    Two unit masses at distance 1, h = 1 (cubic spline, 1D: W(0) = 2/3, W(1) = 1/6):

    >>> from simulate.kernel_eval import PairKernel
    >>> rho, drho = gradh_density(PairKernel("cubic_spline", dim=1), np.ones(2),
    ...                           np.array([[0.0], [1.0]]), np.zeros(1), np.array([0]),
    ...                           np.array([1]), np.ones(2))
    >>> [round(v, 12) for v in rho.tolist()]
    [0.833333333333, 0.833333333333]
    """
    per = tuple(bool(b > 0) for b in np.asarray(box).tolist())
    run = _density_kernel(kernel.dim, per, *_table(kernel))
    out = run(m, x, np.asarray(box, float), i, j, np.ascontiguousarray(h, dtype=float),
              chunks(i.size))
    return out[:, 0].copy(), out[:, 1].copy()


@functools.cache
def _momentum_kernel(d, per, breaks, uppers, C, dC, p_int):
    @pair_loop("gradh_momentum", d, per, breaks, uppers, C, dC, p_int, module=__name__)
    def run(m, x, v, box, i, j, h, kind, pdata, omega, wdp, n_exp, pos_term, with_ap, masked,
            pmask, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, d))
        sums = np.zeros((nchunk, 2))                       # E_ap (n + 1), work of the AP
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            dx = np.empty(d)
            e_ap = 0.0
            w_ap = 0.0
            for p in range(lo, hi):
                a, b = i[p], j[p]
                if masked and not pmask[kind[a], kind[b]]:
                    continue
                r2 = 0.0
                vr = 0.0
                for k in range(d):
                    dxk = min_image_dx(x, box, a, b, k, per[k])
                    dx[k] = dxk
                    r2 += dxk * dxk
                    vr += (v[a, k] - v[b, k]) * dxk
                if r2 == 0.0:
                    continue
                r = np.sqrt(r2)
                ha, hb = h[a], h[b]
                wa, dwa = table_wdw(r / ha, breaks, uppers, C, dC)
                wb, dwb = table_wdw(r / hb, breaks, uppers, C, dC)
                Fa = dwa / ha ** (d + 1) / r               # (dW/dr)/r at h_a
                Fb = dwb / hb ** (d + 1) / r
                if Fa == 0.0 and Fb == 0.0:
                    continue
                ca = pdata[a, 0] / omega[a]
                cb = pdata[b, 0] / omega[b]
                if with_ap:
                    R = _rule(pdata[a, 1], pdata[b, 1], pdata[a, 3] > 0.0 and pdata[b, 3] > 0.0,
                              pdata[a, 2] + pdata[b, 2], pos_term)
                    Wa = wa / ha**d
                    Wb = wb / hb**d
                    fa = Wa / wdp[a]
                    fb = Wb / wdp[b]
                    ra = 0.5 * R * (ipow(fa, p_int) if p_int >= 0 else fa**n_exp)
                    rb = 0.5 * R * (ipow(fb, p_int) if p_int >= 0 else fb**n_exp)
                    ca += ra
                    cb += rb
                    e_ap += m[a] * m[b] * (ra * Wa + rb * Wb)
                    w_ap += m[a] * m[b] * (ra * Fa + rb * Fb) * vr
                s = ca * Fa + cb * Fb
                for k in range(d):
                    g = s * dx[k]
                    buf[c, a, k] -= m[b] * g
                    buf[c, b, k] += m[a] * g
            sums[c, 0] = e_ap
            sums[c, 1] = -w_ap
        tot = np.zeros(2)
        for c in range(nchunk):
            tot[0] += sums[c, 0]
            tot[1] += sums[c, 1]
        return sum_chunks(buf, nchunk), tot

    return run


_EK = np.zeros(0, np.intp)
_EB = np.zeros((0, 0), np.bool_)


def gradh_momentum(kernel, m, x, v, box, i, j, h, *, pdata, omega, wdp, n, positive_term,
                   with_ap, mask=None, kind=None):
    """Pressure + artificial-pressure acceleration of the grad-h momentum equation.

    Parameters
    ----------
    kernel : simulate.kernel_eval.PairKernel
    m, x, v, box, i, j, h : arrays
        Masses, positions, velocities, periodic box, pairs i < j, per-particle h.
    pdata : (N, 4) array
        P_a/ρ_a², R_a (2.8) of the R-source pressures, their P/ρ² and (P > 0) as 1.0/0.0
        (the layout of :class:`simulate.terms.pairpass.PressureSource`).
    omega : (N,) array
        Ω_a.
    wdp : (N,) array
        W(Δp_a, h_a), the denominator of f_a (2.3).
    n : float
        Exponent of f.
    positive_term, with_ap : bool
        The 0.01 term (2.9); whether there is an artificial pressure at all.
    mask, kind : K×K bool array and (N,) int array, optional
        Kind pairs the force acts on.

    Returns
    -------
    dict with ``acc`` (N, d), ``E_ap`` and ``P_ap``.

    Examples
    --------
    Uniform h and Ω = 1: the pressure part is (2.1), −m_b (A_a + A_b) ∇_aW.  Two unit
    masses 1 apart, h = 1 (1D cubic spline, W′(1) = −0.75·(2/3)), A = 1 each:

    >>> from simulate.kernel_eval import PairKernel
    >>> pd = np.array([[1.0, 0, 1.0, 1.0], [1.0, 0, 1.0, 1.0]])
    >>> out = gradh_momentum(PairKernel("cubic_spline", dim=1), np.ones(2),
    ...                      np.array([[0.0], [1.0]]), np.zeros((2, 1)), np.zeros(1),
    ...                      np.array([0]), np.array([1]), np.ones(2), pdata=pd,
    ...                      omega=np.ones(2), wdp=np.ones(2), n=4.0, positive_term=False,
    ...                      with_ap=False)
    >>> out["acc"].ravel().tolist()
    [-1.0, 1.0]
    """
    per = tuple(bool(b > 0) for b in np.asarray(box).tolist())
    nf = float(n)
    p_int = int(nf) if nf.is_integer() and 0 <= nf <= 16 else -1
    run = _momentum_kernel(kernel.dim, per, *_table(kernel), p_int)
    kd = _EK if kind is None else np.ascontiguousarray(kind, dtype=np.intp)
    if mask is not None and kind is None:
        kd = np.zeros(m.size, np.intp)
    acc, tot = run(m, x, v, np.asarray(box, float), i, j, np.ascontiguousarray(h, float), kd,
                   np.ascontiguousarray(pdata, float), np.ascontiguousarray(omega, float),
                   np.ascontiguousarray(wdp, float), nf, bool(positive_term), bool(with_ap),
                   mask is not None, _EB if mask is None else mask, chunks(i.size))
    return {"acc": acc, "E_ap": float(tot[0]) / (nf + 1.0), "P_ap": float(tot[1])}
