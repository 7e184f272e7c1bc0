"""The ε axis of a 1×1 or 2×2 D₀ + εD₁ classified in compiled loops (numba).

The same classification as the array code of :func:`dispersion.critical.eps_window.classify`
(which calls this for d ≤ 2 and keeps the array code for d = 3): the breakpoints are the
non-negative real roots of det(D₀ + εD₁), of the discriminant (non-symmetric D), of the
label-swap line k̂ᵀDk̂ − k̂⊥ᵀDk̂⊥ and (``exact_labels``) of the margin quartic; one
closed-form eigen-solve at each interval's midpoint classifies it.  One wavevector at a
time, so the search's many small calls (golden sections over a few hundred wavevectors)
cost microseconds each instead of a hundred array operations.

Roots: degree 1 and 2 in closed form with the Newton polish of the array code; the
quartic by isolation instead of a companion matrix — its critical points (the roots of the
cubic derivative, found between the roots of the quadratic second derivative) split
[−1e-12, EPS_CAP] into monotone pieces, and each piece with a sign change holds exactly
one root, found by safeguarded Newton steps.  A root of even multiplicity (a touch, not a
crossing) is not a breakpoint there: nothing changes across it.

The first call in a fresh checkout compiles (cached on disk in ``__pycache__``).
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["classify_small", "edge_reach", "local_extrema", "phase_sums", "running_max"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

_TINY_LEAD = 1e-13


@_jit
def _horner(p, n, x):
    out = 0.0
    for i in range(n, -1, -1):
        out = out * x + p[i]
    return out


@_jit
def _polish(p, n, x, eps_cap):
    """The array code's Newton polish and range filter of one real root x (NaN: none)."""
    if np.isnan(x):
        return x
    for _ in range(2):
        f = _horner(p, n, x)
        g = 0.0
        for i in range(n, 0, -1):
            g = g * x + i * p[i]
        if g != 0.0:
            step = f / g
            if np.isfinite(step) and abs(step) < 1e-3 * (1.0 + abs(x)):
                x = x - step
    if x < 0.0:
        x = 0.0 if x > -1e-12 else np.nan
    if not x < eps_cap:
        x = np.nan
    return x


@_jit
def _roots12(p, n, out, o, eps_cap):
    """Non-negative real roots (< eps_cap) of p (degree n = 1 or 2) into out[o:o + n]
    (NaN padded), as the array code computes them."""
    scale = 0.0
    for i in range(n + 1):
        scale = max(scale, abs(p[i]))
    if scale == 0.0:
        for i in range(n):
            out[o + i] = np.nan
        return
    lead = p[n] / scale
    if abs(lead) < _TINY_LEAD:
        lead = -_TINY_LEAD if lead < 0 else _TINY_LEAD
    if n == 1:
        out[o] = _polish(p, 1, -(p[0] / scale) / lead, eps_cap)
        return
    a, b, c = lead, p[1] / scale, p[0] / scale
    disc = b * b - 4 * a * c
    if disc < 0 and disc > -1e-12 * max(b * b, abs(4 * a * c)):
        disc = 0.0
    sgn = 1.0 if b >= 0 else -1.0
    if disc >= 0:
        qq = -0.5 * (b + sgn * np.sqrt(disc))
        r1 = qq / a
        r2 = 0.0 if qq == 0 else c / qq
        out[o] = _polish(p, 2, r1, eps_cap)
        out[o + 1] = _polish(p, 2, r2, eps_cap)
        return
    # a complex pair: real only if the imaginary part is negligible (as the array code)
    sq = np.sqrt(-disc)
    qr, qi = -0.5 * b, -0.5 * sgn * sq                # qq = qr + i qi
    r1r, r1i = qr / a, qi / a
    den = qr * qr + qi * qi
    r2r, r2i = c * qr / den, -c * qi / den
    out[o] = _polish(p, 2, r1r, eps_cap) if abs(r1i) <= 1e-7 * max(1.0, abs(r1r)) \
        else np.nan
    out[o + 1] = _polish(p, 2, r2r, eps_cap) if abs(r2i) <= 1e-7 * max(1.0, abs(r2r)) \
        else np.nan


@_jit
def _root_in(p, n, u, v, fu, fv):
    """The root of p (degree n) in [u, v] where p changes sign (fu = p(u), fv = p(v)):
    Newton steps from the false-position point, kept inside the shrinking bracket
    (bisection when a step leaves it)."""
    a, b = u, v
    x = u - fu * (v - u) / (fv - fu)
    if not (x > a and x < b):
        x = 0.5 * (a + b)
    for _ in range(200):
        f = _horner(p, n, x)
        if f == 0.0:
            return x
        if (f < 0) == (fu < 0):
            a = x
        else:
            b = x
        g = 0.0
        for i in range(n, 0, -1):
            g = g * x + i * p[i]
        xn = x - f / g if g != 0.0 else 0.5 * (a + b)
        if not (xn > a and xn < b):
            xn = 0.5 * (a + b)
        if abs(xn - x) <= 4e-16 * max(1.0, abs(x)) or b - a <= 4e-16 * max(1.0, abs(x)):
            return xn
        x = xn
    return x


@_jit
def _isolate(p, n, lo, hi, crit, nc, out):
    """Roots of p (degree n) in [lo, hi] between the sorted points crit[:nc] (where p is
    monotone in between); returns their number, written to out."""
    m = 0
    u = lo
    fu = _horner(p, n, u)
    for j in range(nc + 1):
        v = crit[j] if j < nc else hi
        if v <= u:
            continue
        fv = _horner(p, n, v)
        if fu == 0.0:
            out[m] = u
            m += 1
        elif fv != 0.0 and (fu < 0) != (fv < 0):
            out[m] = _root_in(p, n, u, v, fu, fv)
            m += 1
        u, fu = v, fv
    if fu == 0.0 and (m == 0 or out[m - 1] != u):
        out[m] = u
        m += 1
    return m


@_jit
def _roots4(p, out, o, eps_cap, w):
    """Non-negative real roots (< eps_cap) of the quartic p into out[o:o + 4] (sorted,
    NaN padded), by isolation; w: a work array of 21 floats."""
    for i in range(4):
        out[o + i] = np.nan
    scale = 0.0
    for i in range(5):
        scale = max(scale, abs(p[i]))
    if scale == 0.0:
        return
    q, d1, d2, c2, c1, r = w[0:5], w[5:9], w[9:12], w[12:14], w[14:17], w[17:21]
    for i in range(5):
        q[i] = p[i] / scale
    lo = -1e-12
    # Descartes: no sign change among the coefficients and none on [lo, 0] — no root
    changes = 0
    last = 0.0
    for i in range(5):
        if q[i] != 0.0:
            if last != 0.0 and (q[i] < 0) != (last < 0):
                changes += 1
            last = q[i]
    if changes == 0:
        f_lo = _horner(q, 4, lo)
        if q[0] != 0.0 and f_lo != 0.0 and (f_lo < 0) == (q[0] < 0):
            return
    # every root is within the Cauchy bound 1 + max|q_i / q_4|
    hi = eps_cap
    if q[4] != 0.0:
        bound = 0.0
        for i in range(4):
            bound = max(bound, abs(q[i] / q[4]))
        hi = min(hi, 1.0 + bound)
    for i in range(4):
        d1[i] = (i + 1) * q[i + 1]
    for i in range(3):
        d2[i] = (i + 1) * d1[i + 1]
    # critical points of p': roots of p'' (a quadratic) in [lo, hi]
    n2 = 0
    a, b, c = d2[2], d2[1], d2[0]
    if a != 0.0:
        disc = b * b - 4 * a * c
        if disc >= 0:
            sgn = 1.0 if b >= 0 else -1.0
            qq = -0.5 * (b + sgn * np.sqrt(disc))
            r1 = qq / a
            r2 = c / qq if qq != 0 else 0.0
            if r1 > r2:
                r1, r2 = r2, r1
            if r1 > lo and r1 < hi:
                c2[n2] = r1
                n2 += 1
            if r2 > lo and r2 < hi:
                c2[n2] = r2
                n2 += 1
    elif b != 0.0:
        r1 = -c / b
        if r1 > lo and r1 < hi:
            c2[0] = r1
            n2 = 1
    n1 = _isolate(d1, 3, lo, hi, c2, n2, c1)       # critical points of p
    n0 = _isolate(q, 4, lo, hi, c1, n1, r)
    m = 0
    for i in range(n0):
        x = _polish(p, 4, r[i], eps_cap)
        if not np.isnan(x) and m < 4:
            out[o + m] = x
            m += 1


@_jit
def _kernel(D0, D1, kh, symmetric, exact, nc, eps_cap, stable_tol, margin):
    M = D0.shape[0]
    d = D0.shape[1]
    c_out = np.empty((M, nc))
    right_out = np.empty((M, nc))
    ok_out = np.empty((M, nc, d + 1), np.bool_)
    kind_out = np.empty((M, nc), np.int64)
    cplx_out = np.empty((M, nc), np.bool_)
    pos_out = np.empty((M, nc, d), np.int64)
    work = np.empty(21)
    A2 = np.empty(3)
    QR = np.empty(3)
    W = np.empty(3)
    S = np.empty(3)
    c = np.empty(nc)
    kind = np.empty(nc, np.int64)
    p = np.empty(5)
    pp0 = qq0 = rr0 = ss0 = pp1 = qq1 = rr1 = ss1 = 0.0
    for m in range(M):
        # ---- breakpoints
        c[0] = 0.0
        kind[0] = 0
        if d == 1:
            p[0], p[1] = D0[m, 0, 0], D1[m, 0, 0]
            _roots12(p, 1, c, 1, eps_cap)
            kind[1] = 1
        else:
            a0, b0, c0, e0 = D0[m, 0, 0], D0[m, 0, 1], D0[m, 1, 0], D0[m, 1, 1]
            a1, b1, c1, e1 = D1[m, 0, 0], D1[m, 0, 1], D1[m, 1, 0], D1[m, 1, 1]
            det0 = a0 * e0 - b0 * c0
            det1 = (a0 * e1 + a1 * e0) - (b0 * c1 + b1 * c0)
            det2 = a1 * e1 - b1 * c1
            p[0], p[1], p[2] = det0, det1, det2
            _roots12(p, 2, c, 1, eps_cap)
            kind[1] = kind[2] = 1
            j = 3
            if not symmetric:
                t0, t1 = a0 + e0, a1 + e1
                p[0] = t0 * t0 - 4 * det0
                p[1] = (t0 * t1 + t1 * t0) - 4 * det1
                p[2] = t1 * t1 - 4 * det2
                _roots12(p, 2, c, 3, eps_cap)
                kind[3] = kind[4] = 2
                j = 5
            kx, ky = kh[m, 0], kh[m, 1]
            # D in the (k̂, k̂⊥) basis, k̂⊥ = (−ky, kx): [[pp, qq], [rr, ss]], per ε power
            pp0 = kx * (a0 * kx + b0 * ky) + ky * (c0 * kx + e0 * ky)
            qq0 = kx * (-a0 * ky + b0 * kx) + ky * (-c0 * ky + e0 * kx)
            rr0 = -ky * (a0 * kx + b0 * ky) + kx * (c0 * kx + e0 * ky)
            ss0 = -ky * (-a0 * ky + b0 * kx) + kx * (-c0 * ky + e0 * kx)
            pp1 = kx * (a1 * kx + b1 * ky) + ky * (c1 * kx + e1 * ky)
            qq1 = kx * (-a1 * ky + b1 * kx) + ky * (-c1 * ky + e1 * kx)
            rr1 = -ky * (a1 * kx + b1 * ky) + kx * (c1 * kx + e1 * ky)
            ss1 = -ky * (-a1 * ky + b1 * kx) + kx * (-c1 * ky + e1 * kx)
            p[0], p[1] = pp0 - ss0, pp1 - ss1
            _roots12(p, 1, c, j, eps_cap)
            kind[j] = 3
            j += 1
            if exact:
                # 16a²(a² + qr) − m²((q + r)² + 4a²)², a = (s − p)/2 (eps_window._mixed_poly)
                al0, al1 = 0.5 * (ss0 - pp0), 0.5 * (ss1 - pp1)
                A2[0], A2[1], A2[2] = al0 * al0, 2 * al0 * al1, al1 * al1
                QR[0], QR[1], QR[2] = qq0 * rr0, qq0 * rr1 + qq1 * rr0, qq1 * rr1
                w0, w1 = qq0 + rr0, qq1 + rr1
                W[0] = w0 * w0 + 4 * A2[0]
                W[1] = 2 * w0 * w1 + 4 * A2[1]
                W[2] = w1 * w1 + 4 * A2[2]
                for i in range(3):
                    S[i] = A2[i] + QR[i]
                for i in range(5):
                    p[i] = 0.0
                for i in range(3):
                    for k in range(3):
                        p[i + k] += 16 * A2[i] * S[k] - margin * margin * W[i] * W[k]
                _roots4(p, c, j, eps_cap, work)
                for i in range(4):
                    kind[j + i] = 4
        # ---- sort (stable), NaN → inf
        for i in range(nc):
            if np.isnan(c[i]):
                c[i] = np.inf
        for i in range(1, nc):
            x, kx_ = c[i], kind[i]
            k = i - 1
            while k >= 0 and c[k] > x:
                c[k + 1] = c[k]
                kind[k + 1] = kind[k]
                k -= 1
            c[k + 1] = x
            kind[k + 1] = kx_
        # ---- one eigen-solve per interval
        for i in range(nc):
            ci = c[i]
            ri = c[i + 1] if i + 1 < nc else np.inf
            fin = np.isfinite(ci)
            point = fin and not (ri - ci > 1e-12 * (1 + abs(ci)))
            if not fin:
                t = 0.0
            elif np.isfinite(ri):
                t = 0.5 * (ci + ri)
            else:
                t = 2 * ci + 1
            c_out[m, i] = ci
            right_out[m, i] = ri
            kind_out[m, i] = kind[i]
            if d == 1:
                lam = D0[m, 0, 0] + t * D1[m, 0, 0]
                scale = abs(lam)
                u = lam < -stable_tol * scale
                okT = not u
                ok_out[m, i, 0] = (okT or point) and fin
                ok_out[m, i, 1] = (okT or point) and fin
                cplx_out[m, i] = False
                pos_out[m, i, 0] = 0
                continue
            a, b = D0[m, 0, 0] + t * D1[m, 0, 0], D0[m, 0, 1] + t * D1[m, 0, 1]
            cc, e = D0[m, 1, 0] + t * D1[m, 1, 0], D0[m, 1, 1] + t * D1[m, 1, 1]
            scale = max(max(abs(a), abs(b)), max(abs(cc), abs(e)))
            ht = 0.5 * (a + e)
            disc = (0.5 * (a - e)) ** 2 + b * cc
            if symmetric or disc >= 0:
                rt = np.sqrt(max(disc, 0.0))
                l0r, l1r, l0i, l1i = ht - rt, ht + rt, 0.0, 0.0
            else:
                rt = np.sqrt(-disc)
                l0r, l1r, l0i, l1i = ht, ht, -rt, rt
            tol = stable_tol * scale
            u0 = (l0r < -tol) or (abs(l0i) > tol)
            u1 = (l1r < -tol) or (abs(l1i) > tol)
            cx = max(abs(l0i), abs(l1i)) > tol
            # overlaps |X·k̂|²/|X|² of the two eigenvectors (eps_window._sorted_overlaps)
            pp, qq = pp0 + t * pp1, qq0 + t * qq1
            rr, ss = rr0 + t * rr1, ss0 + t * ss1
            ov0 = 0.0
            ov1 = 0.0
            for b_ in range(2):
                lr, li = (l0r, l0i) if b_ == 0 else (l1r, l1i)
                n1 = qq * qq + (lr - pp) ** 2 + li * li
                n2 = (lr - ss) ** 2 + li * li + rr * rr
                if n1 >= n2:
                    v = qq * qq
                else:
                    v = (lr - ss) ** 2 + li * li
                o_ = v / max(max(n1, n2), 1e-300)
                if b_ == 0:
                    ov0 = o_
                else:
                    ov1 = o_
            mixed = abs(ov1 - ov0) < margin
            iL = 1 if ov1 > ov0 else 0
            iT = 1 - iL
            pos_out[m, i, 0] = iT
            pos_out[m, i, 1] = iL
            uT = u1 if iT == 1 else u0
            uL = u1 if iL == 1 else u0
            if mixed and not cx:
                uT = uT or uL
                uL = False
            okT = (not uT) or point
            okL = (not uL) or point
            ok_out[m, i, 0] = okT and fin
            ok_out[m, i, 1] = okL and fin
            ok_out[m, i, 2] = okT and okL and fin
            cplx_out[m, i] = cx and not point and fin
    return c_out, right_out, ok_out, kind_out, cplx_out, pos_out


def classify_small(D0, D1, khat, *, symmetric, exact_labels, eps_cap, stable_tol, margin):
    """The arrays of :class:`dispersion.critical.eps_window.Intervals` for d ≤ 2 (D0, D1
    (..., d, d) float; khat broadcast to (..., d) for d = 2, ignored for d = 1)."""
    d = D0.shape[-1]
    lead = D0.shape[:-2]
    M = int(np.prod(lead))
    D0f = np.ascontiguousarray(np.broadcast_to(D0, lead + (d, d)).reshape(M, d, d))
    D1f = np.ascontiguousarray(np.broadcast_to(D1, lead + (d, d)).reshape(M, d, d))
    if d == 2:
        kh = np.ascontiguousarray(np.broadcast_to(khat, lead + (2,)).reshape(M, 2),
                                  dtype=float)
        nc = 1 + 2 + (0 if symmetric else 2) + 1 + (4 if exact_labels else 0)
    else:
        kh = np.zeros((M, 2))
        nc = 2
    c, right, ok, kind, cplx, pos = _kernel(D0f, D1f, kh, bool(symmetric), bool(exact_labels),
                                            nc, float(eps_cap), float(stable_tol),
                                            float(margin))
    nb = d
    shp = lead + (nc,)
    return (c.reshape(shp), right.reshape(shp), ok.reshape(shp + (nb + 1,)),
            kind.reshape(shp), cplx.reshape(shp), pos.reshape(shp + (nb,)))


@_jit
def _extrema(g, nb, sign, out):
    R, K = g.shape
    for r in range(R):
        for j in range(K):
            v = sign * g[r, j]
            ok = np.isfinite(v)
            if ok:
                for c in range(nb.shape[1]):
                    n = nb[j, c]
                    if n >= 0 and not v >= sign * g[r, n]:
                        ok = False
                        break
            out[r, j] = ok


def local_extrema(g, neighbours, *, maximum):
    """Discrete local maxima (or minima) of g (..., K) over the grid neighbours (K, nnb;
    −1: none): finite and not exceeded by any neighbour."""
    g = np.asarray(g, dtype=float)
    gf = np.ascontiguousarray(g.reshape(-1, g.shape[-1]))
    out = np.empty(gf.shape, np.bool_)
    _extrema(gf, np.ascontiguousarray(neighbours, dtype=np.int64), 1.0 if maximum else -1.0,
             out)
    return out.reshape(g.shape)


@_jit
def _running_max(x, new, out):
    m = -np.inf
    for i in range(x.size):
        if new[i] or x[i] > m or np.isnan(x[i]):
            m = x[i]
        out[i] = m


def running_max(x, new):
    """Running maximum of x restarted wherever ``new`` is True (segments of a sorted key),
    as np.maximum.accumulate per segment."""
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty_like(x)
    _running_max(x, np.ascontiguousarray(new, dtype=np.bool_), out)
    return out


@_jit
def _phase_sums(kvec, offsets, even, odd, row, se, so):
    M, d = kvec.shape
    Mo = offsets.shape[0]
    Fe, Fo = even.shape[2], odd.shape[2]
    for m in range(M):
        r = row[m]
        for f in range(Fe):
            se[m, f] = 0.0
        for f in range(Fo):
            so[m, f] = 0.0
        for j in range(Mo):                   # in the offsets' order, as einsum sums
            ph = 0.0
            for a in range(d):
                ph += kvec[m, a] * offsets[j, a]
            sh, ch = np.sin(0.5 * ph), np.cos(0.5 * ph)
            we = 2.0 * sh * sh                # 1 − cos(k·r), exact at small k
            wo = 2.0 * sh * ch                # sin(k·r)
            for f in range(Fe):
                se[m, f] += we * even[r, j, f]
            for f in range(Fo):
                so[m, f] += wo * odd[r, j, f]


def phase_sums(kvec, offsets, even, odd, row):
    """The lattice sums of one wavevector per point: ``Σ_j (1 − cos k_m·r_j) even[row_m,
    j, :]`` and ``Σ_j sin(k_m·r_j) odd[row_m, j, :]`` (kvec (M, d), offsets (Mo, d),
    tables (rows, Mo, F)), summed in the offsets' order so that a point's sums do not
    depend on the other points of the call; 1 − cos is 2 sin²(k·r/2) (exact as k → 0)."""
    M = kvec.shape[0]
    se = np.empty((M, even.shape[2]))
    so = np.empty((M, odd.shape[2]))
    _phase_sums(np.ascontiguousarray(kvec, dtype=float),
                np.ascontiguousarray(offsets, dtype=float), even, odd,
                np.ascontiguousarray(row, dtype=np.int64), se, so)
    return se, so


@_jit
def _edge_reach(stable, lo, hi, b, pe, E, start, out):
    K, nc = lo.shape[1], lo.shape[2]
    for i in range(pe.size):
        p = pe[i]
        if start:
            thr = E[i] * (1 + 1e-9) + 1e-15
        else:
            thr = E[i] * (1 - 1e-9) - 1e-15
        for k in range(K):
            best = -np.inf if start else np.inf
            for c in range(nc):
                if stable[p, k, c, b] or not np.isfinite(lo[p, k, c]):
                    continue
                if start:
                    v = hi[p, k, c]
                    if v <= thr and v > best:
                        best = v
                else:
                    v = lo[p, k, c]
                    if v >= thr and v < best:
                        best = v
            out[i, k] = best


def edge_reach(stable, lo, hi, b, pe, E, *, start):
    """For each edge ``E[i]`` of a stable interval of parameter point ``pe[i]``, at every
    sample k of the Intervals (``stable`` (P, K, nc, ncol), ``lo``/``hi`` (P, K, nc)):
    the largest upper end of an interval unstable for column b that ends at or below the
    edge (``start``), or the smallest lower end at or above it; −inf/inf where none
    (exactly ``np.where(unstable & below, hi, -inf).max(-1)``, without the (len(pe), K, nc)
    temporaries)."""
    out = np.empty((pe.size, lo.shape[1]))
    _edge_reach(stable, np.ascontiguousarray(lo), np.ascontiguousarray(hi), int(b),
                np.ascontiguousarray(pe, dtype=np.int64),
                np.ascontiguousarray(E, dtype=float), bool(start), out)
    return out
