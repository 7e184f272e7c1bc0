"""The model's pair pass: every pair force and every Σ_b m_b (…)·∇_a W_ab in one loop.

After the ``pair`` stage the model makes one compiled pass over the pairs (cut into one
chunk per thread, each with its own buffer) that computes

* the acceleration from the scalar channel (a per-pair coefficient array, and the fluid
  *sources* evaluated in the loop: pressure + artificial pressure (2.1)–(2.9) and
  Monaghan's viscosity Π_ab) and from the tensor channel (a per-pair array, and the
  *tensor source*: per-particle σ/ρ² and artificial stress R^ij with f^n, (4.11));
* the continuity rate (3.2), the XSPH velocity (4.14) and the SPH velocity gradient
  (4.10), if terms asked for them;
* the rates of work of the declared scalar-channel pair forces and of the sources, the
  artificial-pressure potential and max |μ_ab| (CFL), as sums;
* with ``geometry``, W and dW/dr themselves (the geometry loop fused in, by the same
  inlined per-pair function :func:`simulate.kernel_eval.pair_wf`) and min r.

Evaluating the fluid sources in the loop instead of storing their coefficients saves two
passes over the pairs and their arrays (1.6x on the disk); the terms
(:class:`~simulate.terms.fluid.Momentum`, :class:`~simulate.terms.fluid.Viscosity`) only
hand over their per-particle data.  Each source may be restricted to kind pairs (a K×K
mask).  Flags, counts, the dimension and the periodic axes are compile-time constants of
the loop (one compiled variant per combination that is used, cached on disk).
"""
from __future__ import annotations

import functools

import numba
import numpy as np

from dispersion.artificial_pressure import POSITIVE_COEFF, pair_rule

from ..kernel_eval import pair_wf, uniform_h_powers
from ..parallel import chunk_bounds, chunks, jit, pair_loop, sum_chunks
from .pairsums import ipow, min_image_dx

__all__ = ["pair_pass", "PressureSource", "ViscositySource", "TensorSource"]

_rule = jit(inline="always")(pair_rule)           # (2.7)/(2.9), compiled from dispersion
assert POSITIVE_COEFF > 0                           # (the rule's constant comes with it)


class PressureSource:
    """Pressure + artificial pressure of (2.1), (2.4) as a pair-pass source.

    ``pdata`` (N, 4): P_a/ρ_a², R_a (2.8) of the R-source pressures, their P/ρ² and
    (P > 0) as 1.0/0.0; ``W_dp`` W(Δp) (1 or npair values); ``n`` the exponent of f;
    ``mask`` a K×K kind-pair mask or None.
    """

    __slots__ = ("pdata", "W_dp", "n", "positive_term", "with_ap", "mask")

    def __init__(self, pdata, W_dp, n, positive_term, with_ap, mask=None):
        self.pdata, self.W_dp, self.n = pdata, np.atleast_1d(np.asarray(W_dp, float)), float(n)
        self.positive_term, self.with_ap, self.mask = bool(positive_term), bool(with_ap), mask


class ViscositySource:
    """Monaghan's viscosity Π_ab as a pair-pass source: ``vdata`` (N, 3) = c, ρ, h per
    particle; h_ab = h[0] if ``uniform`` else (h_a + h_b)/2."""

    __slots__ = ("vdata", "uniform", "alpha", "beta", "always_on", "mask")

    def __init__(self, vdata, uniform, alpha, beta, always_on, mask=None):
        self.vdata, self.uniform = vdata, bool(uniform)
        self.alpha, self.beta, self.always_on, self.mask = (float(alpha), float(beta),
                                                            bool(always_on), mask)


class TensorSource:
    """Per-particle tensors summed per pair as a pair-pass source of the tensor channel:
    T_ab = A_a + A_b + w_ab (B_a + B_b), w_ab = (W_ab/W(Δp))^n — the stress form of (4.11)
    with A = σ/ρ² (σ = −P I + S), B = R^ij the artificial stress (4.12)–(4.13) and
    w = f_ab^n (2.3); A, B (N, d, d); B None for no artificial stress.  The pass returns
    the rate of work of the whole source (``P_stress``) and of its B part (``P_as``)."""

    __slots__ = ("A", "B", "W_dp", "n", "mask")

    def __init__(self, A, B=None, W_dp=1.0, n=4.0, mask=None):
        self.A = np.ascontiguousarray(A, dtype=float)
        self.B = None if B is None else np.ascontiguousarray(B, dtype=float)
        self.W_dp, self.n, self.mask = np.atleast_1d(np.asarray(W_dp, float)), float(n), mask


@functools.cache
def _pass_kernel(d, per, has_coef, has_T, has_div, n_work, pres, visc, tens, has_x,
                 div_m=False, x_m=False, geo=None, has_gv=False, gv_m=False):
    """pres: None or (n_int, with_ap, wdp_per_pair, masked); visc: None or (uniform,
    always_on, masked); tens: None or (with_B, n_int, wdp_per_pair, masked); has_gv: the
    velocity gradient (4.10); div_m, x_m, gv_m: the continuity rate / XSPH / ∇v restricted
    by a kind-pair mask; geo: None or the kernel's
    piece table (breaks, uppers, C, dC), then the loop computes W and F itself (written
    to the W, F arguments) and min r — compile-time constants (closures of plain values
    only)."""
    w = d + 1 if has_div else d
    xo = w                                    # XSPH sums in columns xo … xo + d − 1
    w = w + d if has_x else w
    go = w                                    # ∇v sums in columns go … go + d² − 1
    w = w + d * d if has_gv else w
    need_vr = has_div or n_work > 0 or visc is not None or pres is not None
    has_p = pres is not None
    has_v = visc is not None
    has_t = tens is not None
    need_vr = need_vr or has_t
    p_int, p_ap, p_wpp, p_mask = pres if has_p else (0, False, False, False)
    v_uni, v_on, v_mask = visc if has_v else (True, False, False)
    t_B, t_int, t_wpp, t_mask = tens if has_t else (False, 0, False, False)
    has_geo = geo is not None
    breaks, uppers, C, dC = geo if has_geo else ((0.0,), (0.0, 0.0), ((0.0,), (0.0,)),
                                                 ((0.0,), (0.0,)))

    @pair_loop("pass", d, per, has_coef, has_T, has_div, n_work, pres, visc, tens, has_x,
               div_m, x_m, geo, has_gv, gv_m, module=__name__)
    def run(m, x, v, box, i, j, W, F, coef, T, works, kind, pdata, wdp, n_exp, pos_term,
            pmask, vdata, alpha, beta, vmask, tA, tB, twdp, tn_exp, tmask, rho, eps_x,
            dmask, xmask, V, gvmask, h, uniform, nchunk):
        n = x.shape[0]
        npair = i.size
        buf = np.zeros((nchunk, n, w))
        # E_ap, P_ap, P_visc, mu_max, P_stress, P_as, works
        sums = np.zeros((nchunk, 6 + n_work))
        rmin = np.full(nchunk, np.inf)
        if has_geo:
            hinv0, hd0, hd10 = uniform_h_powers(h, d)
        else:
            hinv0, hd0, hd10 = 1.0, 1.0, 1.0
        for c in numba.prange(nchunk):
            lo, hi = chunk_bounds(c, npair, nchunk)
            g = np.empty(d)
            dx = np.empty(d)
            rm = np.inf
            e_ap = 0.0
            w_ap = 0.0
            w_visc = 0.0
            mu_max = 0.0
            w_st = 0.0
            w_as = 0.0
            wk = np.zeros(max(n_work, 1))
            for p in range(lo, hi):
                a, b = i[p], j[p]
                if has_geo:
                    # the geometry loop's W, F (simulate.kernel_eval.pair_wf), here
                    rr, wp, f = pair_wf(x, box, a, b, per, h, uniform, hinv0, hd0, hd10,
                                        breaks, uppers, C, dC, dx)
                    rm = min(rm, rr)
                    W[p] = wp
                    F[p] = f
                else:
                    f = F[p]
                    wp = W[p]
                if has_x and wp != 0.0 and (not x_m or xmask[kind[a], kind[b]]):
                    # XSPH (4.14): W > 0 even at r = 0
                    ma, mb = m[a], m[b]
                    sx = eps_x * wp / (0.5 * (rho[a] + rho[b]))
                    for k in range(d):
                        dvx = sx * (v[b, k] - v[a, k])
                        buf[c, a, xo + k] += mb * dvx
                        buf[c, b, xo + k] -= ma * dvx
                if f == 0.0:
                    continue
                ma, mb = m[a], m[b]
                vr = 0.0
                r2 = 0.0
                for k in range(d):
                    dxk = dx[k] if has_geo else min_image_dx(x, box, a, b, k, per[k])
                    g[k] = dxk * f
                    if need_vr:
                        vr += (v[a, k] - v[b, k]) * dxk
                    r2 += dxk * dxk
                vg = vr * f
                cf = coef[p] if has_coef else 0.0
                if has_p and (not p_mask or pmask[kind[a], kind[b]]):
                    pc = pdata[a, 0] + pdata[b, 0]
                    if p_ap:
                        R = _rule(pdata[a, 1], pdata[b, 1],
                                  pdata[a, 3] > 0.0 and pdata[b, 3] > 0.0,
                                  pdata[a, 2] + pdata[b, 2], pos_term)
                        fw = wp / (wdp[p] if p_wpp else wdp[0])
                        rf = R * (ipow(fw, p_int) if p_int >= 0 else fw**n_exp)
                        pc = pc + rf
                        e_ap += ma * mb * rf * wp
                        w_ap += ma * mb * rf * vg
                    cf += pc
                if has_v and (not v_mask or vmask[kind[a], kind[b]]):
                    if v_on or vr < 0:
                        hp = vdata[0, 2] if v_uni else 0.5 * (vdata[a, 2] + vdata[b, 2])
                        mu = hp * vr / (r2 + 0.01 * hp**2)
                        cbar = 0.5 * (vdata[a, 0] + vdata[b, 0])
                        rbar = 0.5 * (vdata[a, 1] + vdata[b, 1])
                        pi = (-alpha * cbar * mu + beta * mu**2) / rbar
                        cf += pi
                        mu_max = max(mu_max, abs(mu))
                        w_visc += ma * mb * pi * vg
                if has_coef or has_p or has_v:
                    for k in range(d):
                        buf[c, a, k] -= mb * cf * g[k]
                        buf[c, b, k] += ma * cf * g[k]
                if has_T:
                    for k in range(d):
                        tg = 0.0
                        for q in range(d):
                            tg += T[k, q, p] * g[q]
                        buf[c, a, k] += mb * tg
                        buf[c, b, k] -= ma * tg
                if has_t and (not t_mask or tmask[kind[a], kind[b]]):
                    wt = 0.0
                    if t_B:
                        fw = wp / (twdp[p] if t_wpp else twdp[0])
                        wt = ipow(fw, t_int) if t_int >= 0 else fw**tn_exp
                    for k in range(d):
                        tg = 0.0
                        bg = 0.0
                        for q in range(d):
                            tg += (tA[a, k, q] + tA[b, k, q]) * g[q]
                            if t_B:
                                bg += (tB[a, k, q] + tB[b, k, q]) * g[q]
                        tg += wt * bg
                        buf[c, a, k] += mb * tg
                        buf[c, b, k] -= ma * tg
                        dv = v[a, k] - v[b, k]
                        w_st += ma * mb * dv * tg
                        w_as += ma * mb * dv * wt * bg
                if has_div and (not div_m or dmask[kind[a], kind[b]]):
                    buf[c, a, d] += mb * vg
                    buf[c, b, d] += ma * vg
                if has_gv and (not gv_m or gvmask[kind[a], kind[b]]):
                    # (4.10): L_a += V_b (v_b − v_a) ⊗ ∇_a W_ab, and the same for b
                    Va, Vb = V[a], V[b]
                    for k in range(d):
                        dv = v[b, k] - v[a, k]
                        for q in range(d):
                            o = dv * g[q]
                            buf[c, a, go + k * d + q] += Vb * o
                            buf[c, b, go + k * d + q] += Va * o
                for q in range(n_work):
                    wk[q] += ma * mb * works[q, p] * vg
            rmin[c] = rm
            sums[c, 0] = e_ap
            sums[c, 1] = -w_ap
            sums[c, 2] = -w_visc
            sums[c, 3] = mu_max
            sums[c, 4] = w_st
            sums[c, 5] = w_as
            for q in range(n_work):
                sums[c, 6 + q] = -wk[q]
        tot = np.zeros(6 + n_work)
        for q in range(6 + n_work):
            for c in range(nchunk):
                if q == 3:
                    tot[q] = max(tot[q], sums[c, q])
                else:
                    tot[q] += sums[c, q]
        # acc, the continuity rate and the XSPH sum as contiguous arrays of their own
        s = sum_chunks(buf, nchunk)
        acc = np.empty((n, d))
        drho = np.empty(n if has_div else 0)
        xs = np.empty((n if has_x else 0, d))
        gv = np.empty((n if has_gv else 0, d * d))
        for a in range(n):
            for k in range(d):
                acc[a, k] = s[a, k]
            if has_div:
                drho[a] = s[a, d]
            if has_x:
                for k in range(d):
                    xs[a, k] = v[a, k] + s[a, xo + k]
            if has_gv:
                for k in range(d * d):
                    gv[a, k] = s[a, go + k]
        return acc, drho, xs, gv, tot, rmin.min()

    return run


_E1 = np.zeros(0)
_E2 = np.zeros((0, 0))
_E3 = np.zeros((0, 0, 0))
_EB = np.zeros((0, 0), np.bool_)
_E3B = np.zeros((0, 0, 0))
_EK = np.zeros(0, np.int8)


def pair_pass(m, x, v, box, i, j, W, F, *, coef=None, T=None, div=False, works=None,
              kind=None, pressure=None, viscosity=None, tensor=None, xsph=None, rho=None,
              div_mask=None, xsph_mask=None, grad_v=False, grad_v_mask=None, geometry=None):
    """One loop over the pairs (see the module docstring).

    Parameters
    ----------
    m, x, v, box, i, j, W, F
        Masses, positions, velocities, periodic box (0: open axis), pairs, W_ij and
        (dW/dr)/r per pair.
    coef : (npair,) array, optional
        Scalar channel: dv_a/dt −= Σ_b m_b coef_ab ∇_a W_ab.
    T : (d, d, npair) array, optional
        Tensor channel (symmetric in the pair): dv_a/dt += Σ_b m_b T_ab·∇_a W_ab.
    div : bool
        Also the continuity rate Σ_b m_b (v_a − v_b)·∇_a W_ab (3.2).
    works : (k, npair) array, optional
        Coefficients whose rates of work −Σ_pairs m_a m_b w_ab (v_a − v_b)·∇_a W_ab are
        wanted.
    kind : (N,) int array, optional
        Particle kinds (for the sources' kind-pair masks).
    pressure : PressureSource, optional
    viscosity : ViscositySource, optional
    tensor : TensorSource, optional
    xsph, rho : float, (N,) array, optional
        ε_X and the density: also the XSPH velocity (4.14),
        v_a + ε_X Σ_b m_b/ρ̄_ab (v_b − v_a) W_ab, ρ̄_ab = (ρ_a + ρ_b)/2.
    grad_v : bool
        Also the SPH velocity gradient (4.10), L_a = Σ_b (m_b/ρ_b)(v_b − v_a) ⊗ ∇_a W_ab
        (needs ``rho``).
    div_mask, xsph_mask, grad_v_mask : (K, K) bool arrays, optional
        Restrict the continuity sum / the XSPH sum / the ∇v sum to the kind pairs marked
        True (e.g. fluid–fluid only, so that wall particles neither change a fluid density
        nor drag its velocity); None: every pair.
    geometry : (PairKernel, h, uniform), optional
        Compute W and F in this loop (the geometry loop fused in: one pass over the pairs
        instead of two) with the kernel's piece table, h_ij = h[0] if ``uniform`` else
        (h_i + h_j)/2 — the same values as :func:`simulate.kernel_eval.pair_geometry`;
        ``W``, ``F`` are then the arrays to write them to (None: new ones) and the result
        has ``W``, ``F`` and ``r_min`` too.

    Returns
    -------
    dict with ``acc`` (N, d), ``drho`` (N,) or None, ``works`` (k,), and per source
    ``E_ap``, ``P_ap`` (pressure), ``P_visc``, ``mu_max`` (viscosity) and ``P_stress``,
    ``P_as`` (tensor), ``xsph`` (N, d), ``grad_v`` (N, d, d), [a, k, l] = (∂v^k/∂x^l)_a.

    Examples
    --------
    Two unit masses a distance 1 apart, ∇_0 W_01 = F (x_0 − x_1) = (0.5, 0), a repulsive
    coefficient 2 and particle 0 approaching at v = (1, 0): a_0 = −m coef ∇W = (−1, 0),
    dρ/dt = m v_01·∇W = 0.5 for both, and the force does work −m² coef v_01·∇W = −1.

    >>> x, box, F = np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros(2), np.array([-0.5])
    >>> i, j = np.array([0]), np.array([1])
    >>> out = pair_pass(np.ones(2), x, np.array([[1.0, 0], [0, 0]]), box, i, j,
    ...                 np.array([0.1]), F, coef=np.array([2.0]), div=True,
    ...                 works=np.array([[2.0]]))
    >>> out["acc"].tolist(), out["drho"].tolist(), out["works"].tolist()
    ([[-1.0, 0.0], [1.0, 0.0]], [0.5, 0.5], [-1.0])
    """
    n, d = x.shape
    k = 0 if works is None else len(works)
    out = {"acc": np.zeros((n, d)), "drho": None, "works": np.zeros(k)}
    geo = None
    if geometry is not None:
        pk, h, uniform = geometry
        W = np.empty(i.size) if W is None else W
        F = np.empty(i.size) if F is None else F
        geo = pk.table_tuples
        h = np.ascontiguousarray(h, dtype=float)
    if coef is None and T is None and not div and k == 0 and pressure is None \
            and viscosity is None and tensor is None and xsph is None and not grad_v:
        if geo is not None:
            from ..kernel_eval import pair_geometry
            out["W"], out["F"], out["r_min"] = pair_geometry(pk, x, box, i, j, h, uniform,
                                                             out=(W, F))
        return out
    per = tuple(b > 0 for b in box.tolist())
    ps, vs = pressure, viscosity
    pres = None if ps is None else (
        int(ps.n) if float(ps.n).is_integer() and 0 <= ps.n <= 16 else -1, ps.with_ap,
        ps.W_dp.size > 1, ps.mask is not None)
    visc = None if vs is None else (vs.uniform, vs.always_on, vs.mask is not None)
    ts = tensor
    tens = None if ts is None else (
        ts.B is not None, int(ts.n) if float(ts.n).is_integer() and 0 <= ts.n <= 16 else -1,
        ts.W_dp.size > 1, ts.mask is not None)
    div_m, x_m = bool(div) and div_mask is not None, xsph is not None and xsph_mask is not None
    gv_m = bool(grad_v) and grad_v_mask is not None
    if kind is None and (div_m or x_m or gv_m):
        kind = np.zeros(n, np.intp)                  # every particle of kind 0
    if (xsph is not None or grad_v) and rho is None:
        raise ValueError("pair_pass: xsph and grad_v need rho")
    kern = _pass_kernel(d, per, coef is not None, T is not None, bool(div), k, pres, visc,
                        tens, xsph is not None, div_m, x_m, geo, bool(grad_v), gv_m)
    acc, drho, xs, gv, tot, rmin = kern(
        m, x, v, box, i, j, W, F, _E1 if coef is None else coef,
        _E3 if T is None else np.ascontiguousarray(T, dtype=float),
        _E2 if k == 0 else np.ascontiguousarray(works, dtype=float),
        _EK if kind is None else kind,
        _E2 if ps is None else ps.pdata, _E1 if ps is None else ps.W_dp,
        1.0 if ps is None else ps.n, True if ps is None else ps.positive_term,
        _EB if ps is None or ps.mask is None else ps.mask,
        _E2 if vs is None else vs.vdata, 0.0 if vs is None else vs.alpha,
        0.0 if vs is None else vs.beta, _EB if vs is None or vs.mask is None else vs.mask,
        _E3B if ts is None else ts.A, _E3B if ts is None or ts.B is None else ts.B,
        _E1 if ts is None else ts.W_dp, 1.0 if ts is None else ts.n,
        _EB if ts is None or ts.mask is None else ts.mask, _E1 if xsph is None else rho,
        0.0 if xsph is None else float(xsph), div_mask if div_m else _EB,
        xsph_mask if x_m else _EB, m / rho if grad_v else _E1,
        grad_v_mask if gv_m else _EB, _E1 if geo is None else h,
        True if geo is None else bool(uniform), chunks(i.size))
    out["acc"] = acc
    if div:
        out["drho"] = drho
    if xsph is not None:
        out["xsph"] = xs
    if grad_v:
        out["grad_v"] = gv.reshape(n, d, d)
    out["works"] = tot[6:]
    if geo is not None:
        out["W"], out["F"], out["r_min"] = W, F, float(rmin)
    if ps is not None:
        out["E_ap"] = float(tot[0]) / (ps.n + 1)
        out["P_ap"] = float(tot[1])
    if vs is not None:
        out["P_visc"], out["mu_max"] = float(tot[2]), float(tot[3])
    if ts is not None:
        out["P_stress"], out["P_as"] = float(tot[4]), float(tot[5])
    return out
