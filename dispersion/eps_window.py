"""The ε axis of D(k; ε) = D₀(k) + εD₁(k), classified exactly: ε-polynomials and stable windows.

D is affine in ε (R̄ and κ are linear in ε, also with R from the local pressure), so at
every wavevector

* the eigenvalues of D(ε) cross zero only at the roots of det(D₀ + εD₁), a polynomial of
  degree d in ε; for a non-symmetric D (local R) they turn complex only at the roots of
  the discriminant of the characteristic polynomial (degree d(d−1));
* between consecutive roots nothing changes, so one eigenvalue evaluation per interval
  (at its midpoint) classifies the whole ε axis (:func:`eps_intervals`); one branch
  (``paper``, ``longitudinal``) is the d = 1 case, ω² = A + εC;
* the ε that are stable at every wavevector of a set is the intersection of those
  interval sets (:func:`stable_window`).

Polynomials are coefficient arrays in ε, ascending on the last axis, vectorised over
the leading axes.  Stable means real ω² ≥ −τ·max|D| and |Im ω²| ≤ τ·max|D| with
τ = :data:`STABLE_TOL`.
"""
from __future__ import annotations

import itertools

import numpy as np

from . import operator as op

__all__ = ["eps_intervals", "stable_window", "next_stable", "run_end", "EPS_CAP", "STABLE_TOL"]

#: ε beyond this is treated as "never" (roots larger than this are discarded).
EPS_CAP = 1e6
#: Relative tolerance τ of "stable": Re ω² ≥ −τ max|D| and |Im ω²| ≤ τ max|D|.
STABLE_TOL = 1e-10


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


def _unstable(lam, D, tol=STABLE_TOL):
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
    lam = op.eigvals(D, symmetric)                                   # (..., nc, d)
    ok = ~_unstable(lam, D)
    ok = np.concatenate([ok, ok.all(axis=-1, keepdims=True)], axis=-1)
    ok = (ok | point[..., None]) & np.isfinite(c)[..., None]
    return c, right, ok, c.shape[-1]


def next_stable(c, right, ok, e):
    """Smallest stable ε ≥ e per wavevector: (..., nc), (..., nc, nb) and e (..., nb)."""
    e = e[..., None, :]
    cc, rr = c[..., None], right[..., None]
    inside = ok & (cc <= e) & (e <= rr)
    ahead = ok & (cc > e)
    return np.where(inside, e, np.where(ahead, cc, np.inf)).min(axis=-2)


def run_end(c, right, ok, e):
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
        s = next_stable(c, right, ok, e[..., None, :])                # (..., K, nb)
        new = s.max(axis=-2)
        if np.array_equal(new, e):
            break
        prev = np.where(new != e, e, prev)
        e = new
    s = next_stable(c, right, ok, prev[..., None, :])
    i_crit = np.argmax(s, axis=-2)
    run = run_end(c, right, ok, np.broadcast_to(e[..., None, :], s.shape))
    i_max = np.argmin(run, axis=-2)
    emax = np.where(np.isfinite(e), run.min(axis=-2), np.inf)
    return {"eps_crit": e, "eps_max": emax, "eps_prev": prev, "i_crit": i_crit,
            "i_max": i_max, "n_eval": n_eval}
