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
from typing import NamedTuple

import numpy as np

from .. import operator as op
from .compiled import classify_small

__all__ = ["eps_intervals", "stable_window", "next_stable", "run_end", "classify",
           "labelled_eigvals",
           "Intervals", "stable_set", "polarisation_labels", "EPS_CAP", "STABLE_TOL", "EPS_TOL",
           "LABEL_MARGIN",
           "BREAK_KINDS"]

#: ε beyond this is treated as "never" (roots larger than this are discarded).
EPS_CAP = 1e6
#: Relative tolerance τ of "stable": Re ω² ≥ −τ max|D| and |Im ω²| ≤ τ max|D|.
STABLE_TOL = 1e-10
#: Tolerance of the whole-zone search on every end of a stable ε interval, relative to
#: max(1, ε); stable windows narrower than this are not resolved and not reported.
EPS_TOL = 1e-4
#: Kinds of breakpoint on the ε axis (``Intervals.kind``).
BREAK_KINDS = ("start", "det", "disc", "swap", "mixed")
#: A pair of eigenvectors whose overlaps |X·k̂|² differ by less than this is "mixed":
#: neither is longitudinal-like, and its instability counts as transverse-like.
LABEL_MARGIN = 0.2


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
    if d == 2:                                  # closed form (the search's hot path)
        a0, b0, c0, e0 = D0[..., 0, 0], D0[..., 0, 1], D0[..., 1, 0], D0[..., 1, 1]
        a1, b1, c1, e1 = D1[..., 0, 0], D1[..., 0, 1], D1[..., 1, 0], D1[..., 1, 1]
        det = np.stack([a0 * e0 - b0 * c0, (a0 * e1 + a1 * e0) - (b0 * c1 + b1 * c0),
                        a1 * e1 - b1 * c1], axis=-1)
        if symmetric:
            return [det]
        t0, t1 = a0 + e0, a1 + e1
        return [det, np.stack([t0 * t0, 2 * t0 * t1, t1 * t1], axis=-1) - 4 * det]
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
    right, point, test = _between(c)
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


# --------------------------------------------------------------------------------------
# per polarisation: branches labelled by their eigenvectors, not by the order of Re ω²
# --------------------------------------------------------------------------------------
def polarisation_labels(n_branch):
    """Names of the branches, by polarisation: the longitudinal-like branch is the
    eigenvector with the largest overlap |X·k̂|²/|X|², the others are transverse-like
    (in 3D ordered by Re ω²).

    Examples
    --------
    >>> polarisation_labels(2)
    ('transverse', 'longitudinal')
    """
    return {1: ("longitudinal",), 2: ("transverse", "longitudinal"),
            3: ("transverse_1", "transverse_2", "longitudinal")}[n_branch]


class Intervals(NamedTuple):
    """The ε ≥ 0 axis of one or many wavevectors cut at every breakpoint.

    ``start``, ``end`` (..., nc): consecutive intervals (0 first, the last ends at inf;
    unused slots start at inf); ``stable`` (..., nc, ncol): per interval, whether each
    polarisation (:func:`polarisation_labels`, then "all branches") is stable there;
    ``kind`` (..., nc): index into :data:`BREAK_KINDS` of the breakpoint ``start``;
    ``complex`` (..., nc): a complex pair there (|Im ω²| > τ max|D|); ``pos``
    (..., nc, nb): the position, among the eigenvalues in ascending real part, of each
    polarisation's eigenvalue in that interval.
    """

    start: np.ndarray
    end: np.ndarray
    stable: np.ndarray
    kind: np.ndarray
    complex: np.ndarray
    pos: np.ndarray

    def at(self, eps):
        """Index of the interval that contains ε (array broadcast against the leading
        axes)."""
        e = np.asarray(eps, dtype=float)[..., None]
        inside = (self.start <= e) & (e < self.end)
        return np.argmax(inside, axis=-1)


def _sorted_overlaps(D, khat, symmetric):
    """Eigenvalues of D in ascending real part (..., d), their instability (..., d), the
    overlap |X·k̂|²/|X|² of their eigenvectors (..., d) and whether a pair is complex."""
    d = D.shape[-1]
    scale = np.max(np.abs(D), axis=(-2, -1))
    if d == 1:
        lam = op.eigvals(D, symmetric)
        return lam, _unstable(lam, D), np.ones(lam.shape), np.zeros(D.shape[:-2], bool)
    if d == 2:
        lam = op.eigvals(D, symmetric).astype(complex)       # ascending (real) part
        kp = np.stack([-khat[..., 1], khat[..., 0]], axis=-1)
        pp = np.einsum("...i,...ij,...j->...", khat, D, khat)
        qq = np.einsum("...i,...ij,...j->...", khat, D, kp)
        rr = np.einsum("...i,...ij,...j->...", kp, D, khat)
        ss = np.einsum("...i,...ij,...j->...", kp, D, kp)
        # eigenvectors in the (k̂, k̂⊥) basis: (q, λ − p) or (λ − s, r), the larger one
        v1 = np.stack([np.broadcast_to(qq[..., None], lam.shape), lam - pp[..., None]], -1)
        v2 = np.stack([lam - ss[..., None], np.broadcast_to(rr[..., None], lam.shape)], -1)
        n1, n2 = np.sum(np.abs(v1) ** 2, -1), np.sum(np.abs(v2) ** 2, -1)
        v0 = np.where(n1 >= n2, v1[..., 0], v2[..., 0])
        ov = np.abs(v0) ** 2 / np.maximum(np.maximum(n1, n2), 1e-300)
    else:
        lam, v = op.eig(D, symmetric)
        lam = np.asarray(lam, complex)
        ov = np.abs(np.einsum("...i,...ib->...b", khat.astype(complex), v)) ** 2
        ov = ov / np.maximum(np.sum(np.abs(v) ** 2, axis=-2), 1e-300)
    cplx = np.abs(lam.imag).max(-1) > STABLE_TOL * scale
    return lam, _unstable(lam, D), ov, cplx


def _labels(ov):
    """Position (in ascending order) of each polarisation's eigenvalue, (..., nb):
    transverse-like first (3D: by Re ω²), the longitudinal-like one — the largest overlap
    |X·k̂|² — last; and whether the pair is mixed (the two largest overlaps differ by
    less than :data:`LABEL_MARGIN`)."""
    d = ov.shape[-1]
    if d == 1:
        return np.zeros(ov.shape, int), np.zeros(ov.shape[:-1], bool)
    srt = np.sort(ov, axis=-1)
    mixed = srt[..., -1] - srt[..., -2] < LABEL_MARGIN
    iL = np.argmax(ov, axis=-1)
    rest = np.sort(np.where(np.arange(d) == iL[..., None], d, np.arange(d)),
                   axis=-1)[..., :d - 1]
    return np.concatenate([rest, iL[..., None]], axis=-1), mixed


def _mixed_poly(D0, D1, khat, m=None):
    """16a²(a² + qr) − m²((q + r)² + 4a²)² (degree 4 in ε; 2D): its roots are where the
    overlaps of the two eigenvectors differ by exactly m = :data:`LABEL_MARGIN`.

    In the (k̂, k̂⊥) basis D = [[p, q], [r, s]], a = (s − p)/2 and δ = √(a² + qr): the
    eigenvectors (q, λ − p) of λ = p + a ± δ have overlaps q²/(q² + (a ± δ)²), whose
    difference is 4|a|δ/((q + r)² + 4a²)."""
    m = LABEL_MARGIN if m is None else m
    kp = np.stack([-khat[..., 1], khat[..., 0]], axis=-1)

    def lin(u, v):
        return np.stack([np.einsum("...i,...ij,...j->...", u, D, v) for D in (D0, D1)], -1)
    p, q, r, s_ = lin(khat, khat), lin(khat, kp), lin(kp, khat), lin(kp, kp)
    a = 0.5 * (s_ - p)
    a2 = _pmul(a, a)
    qr = _pmul(q, r)
    lhs = 16 * _pmul(a2, _padd(a2, qr))
    w = _padd(_pmul(_padd(q, r), _padd(q, r)), 4 * a2)
    return _padd(lhs, _pmul(w, w), signs=[1, -m * m])


def _swap_poly(D0, D1, khat):
    """k̂ᵀDk̂ − k̂⊥ᵀDk̂⊥ (linear in ε; 2D): the two eigenvectors have equal overlaps with
    k̂ exactly where it vanishes, so the labels can only exchange there."""
    kp = np.stack([-khat[..., 1], khat[..., 0]], axis=-1)
    out = []
    for D in (D0, D1):
        out.append(np.einsum("...i,...ij,...j->...", khat, D, khat)
                   - np.einsum("...i,...ij,...j->...", kp, D, kp))
    return np.stack(out, axis=-1)


def _between(c):
    """For sorted breakpoints ``c`` (…, nc; inf padded): the next breakpoint ``right``,
    whether ``[c, right)`` is a single point (a double root), and the ε at which each
    window is tested (its midpoint; ``2c + 1`` beyond the last breakpoint; 0 for padding)."""
    right = np.concatenate([c[..., 1:], np.full(c.shape[:-1] + (1,), np.inf)], axis=-1)
    with np.errstate(invalid="ignore"):
        point = np.isfinite(c) & ~(right - c > 1e-12 * (1 + np.abs(c)))
    test = np.where(np.isfinite(right), 0.5 * (c + right), 2 * c + 1)
    test = np.where(np.isfinite(c), test, 0.0)
    return right, point, test


def classify(D0, D1, khat, *, symmetric, exact_labels=True) -> Intervals:
    """Exact classification of the ε ≥ 0 axis per polarisation of D₀ + εD₁.

    The breakpoints are the roots of det(D₀ + εD₁) (an eigenvalue crosses zero), of the
    discriminant (two eigenvalues merge into a complex pair) and, in 2D, of
    k̂ᵀDk̂ − k̂⊥ᵀDk̂⊥ (linear in ε: the two eigenvectors have equal overlap with k̂ exactly
    there, so within an interval the longitudinal-like label stays on one eigenvalue) and
    of :func:`_mixed_poly` (the overlaps differ by exactly :data:`LABEL_MARGIN`); one
    evaluation at each interval's midpoint classifies it.  The longitudinal-like
    label goes to the eigenvector with the largest overlap |X·k̂|²/|X|² (in 3D it is read
    at the midpoint); a mixed pair (overlaps within :data:`LABEL_MARGIN`) counts as
    transverse-like, a complex pair is unstable for every label.

    Parameters
    ----------
    D0, D1 : arrays (..., d, d)
    khat : array (..., d)
        Unit propagation vectors (broadcast against D0's leading axes).
    symmetric : bool
    exact_labels : bool
        False: skip the roots of the margin quartic (the mixed rule is then read at each
        interval's midpoint) — cheaper, for the refinements' objective functions.

    Examples
    --------
    Along x, D = diag(L, T) with L = 1 − 2ε (unstable for ε > 0.5) and T = −1 + 4ε:

    >>> D0, D1 = np.diag([1.0, -1.0]), np.diag([-2.0, 4.0])
    >>> iv = classify(D0, D1, np.array([1.0, 0.0]), symmetric=True)
    >>> n = int(np.isfinite(iv.start).sum())                    # unused slots start at inf
    >>> iv.start[:n].round(6).tolist(), iv.stable[:n, 0].tolist(), iv.stable[:n, 1].tolist()
    ([0.0, 0.25, 0.333333, 0.5], [False, True, True, True], [True, True, True, False])
    """
    D0 = np.asarray(D0, dtype=float)
    D1 = np.asarray(D1, dtype=float)
    if D0.shape[-1] <= 2:
        return Intervals(*classify_small(
            D0, D1, khat, symmetric=symmetric, exact_labels=exact_labels, eps_cap=EPS_CAP,
            stable_tol=STABLE_TOL, margin=LABEL_MARGIN))
    return _classify_array(D0, D1, khat, symmetric=symmetric, exact_labels=exact_labels)


def _classify_array(D0, D1, khat, *, symmetric, exact_labels=True) -> Intervals:
    """:func:`classify` in array operations (any d ≤ 3; d ≤ 2 is compiled,
    :mod:`dispersion.critical.compiled`, and checked against this)."""
    D0 = np.asarray(D0, dtype=float)
    D1 = np.asarray(D1, dtype=float)
    d = D0.shape[-1]
    if d > 1:
        khat = np.broadcast_to(np.asarray(khat, dtype=float), D0.shape[:-1])
    polys = _polys(D0, D1, symmetric)
    roots = [_nonneg_real_roots(p) for p in polys]
    kinds = [np.full(r.shape, i + 1) for i, r in enumerate(roots)]
    if d == 2:
        extra = [(3, _swap_poly(D0, D1, khat))]
        if exact_labels:
            extra.append((4, _mixed_poly(D0, D1, khat)))
        for kind_i, poly in extra:
            r = _nonneg_real_roots(poly)
            roots.append(r)
            kinds.append(np.full(r.shape, kind_i))
    lead = D0.shape[:-2]
    c = np.concatenate([np.zeros(lead + (1,))] + roots, axis=-1)
    kind = np.concatenate([np.zeros(lead + (1,), dtype=int)] + kinds, axis=-1)
    c = np.where(np.isnan(c), np.inf, c)
    order = np.argsort(c, axis=-1, kind="stable")
    c = np.take_along_axis(c, order, -1)
    kind = np.take_along_axis(kind, order, -1)
    right, point, test = _between(c)
    D = D0[..., None, :, :] + test[..., None, None] * D1[..., None, :, :]
    lam, u, ov, cplx = _sorted_overlaps(D, None if d == 1 else khat[..., None, :], symmetric)
    pos, mixed = _labels(ov)                                         # (..., nc, nb)
    ul = np.take_along_axis(u, pos, -1)
    if d > 1:       # a mixed pair is counted as transverse-like
        amb = mixed & ~cplx
        ul[..., -2] |= amb & ul[..., -1]
        ul[..., -1] &= ~amb
    ok = ~ul
    ok = np.concatenate([ok, ok.all(axis=-1, keepdims=True)], axis=-1)
    ok = (ok | point[..., None]) & np.isfinite(c)[..., None]
    return Intervals(c, right, ok, kind, cplx & ~point & np.isfinite(c), pos)


# --------------------------------------------------------------------------------------
# the stable set of ε over many wavevectors: the complement of the union of unstable ones
# --------------------------------------------------------------------------------------
def stable_set(lo, hi, *, max_intervals=6, min_width=0.0):
    """The ε ≥ 0 not in any of the open intervals (lo, hi) (last axis; NaN = unused).

    Returns a dict of arrays over the leading axes: ``start``, ``end`` (..., I) of the
    first ``max_intervals`` stable intervals in increasing ε (NaN padded; ``end`` inf if
    unbounded), ``count`` (the number of stable intervals, which may exceed I),
    ``i_start``, ``i_end`` (the index on the last axis of the unstable interval that
    binds each end, −1 for ε = 0 and for inf).  Stable intervals narrower than
    ``min_width``·max(1, ε) (and than 1e-12: isolated points) are dropped.

    Examples
    --------
    >>> r = stable_set(np.array([0.0, 0.3, 0.35, 2.0]), np.array([0.1, 0.4, 0.5, np.inf]),
    ...                max_intervals=3)
    >>> r["start"].tolist(), r["end"].tolist(), int(r["count"])
    ([0.1, 0.5, nan], [0.3, 2.0, nan], 2)
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    unused = np.isnan(lo) | np.isnan(hi)
    lo = np.where(unused, np.inf, lo)
    hi = np.where(unused, -np.inf, hi)
    order = np.argsort(lo, axis=-1, kind="stable")
    lo_s = np.take_along_axis(lo, order, -1)
    hi_s = np.take_along_axis(hi, order, -1)
    cm = np.maximum.accumulate(hi_s, axis=-1)
    n = lo.shape[-1]
    idx = np.broadcast_to(np.arange(n), lo.shape)
    rec = np.maximum.accumulate(np.where(hi_s >= cm, idx, -1), axis=-1)
    lead = lo.shape[:-1]
    starts = np.concatenate([np.zeros(lead + (1,)), np.maximum(cm, 0.0)], axis=-1)
    ends = np.concatenate([lo_s, np.full(lead + (1,), np.inf)], axis=-1)
    i_s = np.concatenate([np.full(lead + (1,), -1), np.take_along_axis(
        order, np.maximum(rec, 0), -1)], axis=-1)
    i_s = np.where(np.concatenate([np.ones(lead + (1,), bool), rec < 0], -1)
                   | (starts == 0), -1, i_s)
    i_e = np.concatenate([order, np.full(lead + (1,), -1)], axis=-1)
    i_e = np.where(np.isfinite(ends), i_e, -1)
    used = (~unused).sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):
        valid = ((ends - starts > np.maximum(1e-12 * (1 + np.abs(starts)),
                                             min_width * np.maximum(1.0, starts)))
                 & (starts < EPS_CAP) & (np.arange(n + 1) <= used))
    ends = np.where(ends >= EPS_CAP, np.inf, ends)
    count = valid.sum(axis=-1)
    slot = np.where(valid, np.cumsum(valid, axis=-1) - 1, max_intervals)
    slot = np.minimum(slot, max_intervals)
    shape = lead + (max_intervals + 1,)
    out = {}
    for name, val, fill in (("start", starts, np.nan), ("end", ends, np.nan),
                            ("i_start", i_s, -1), ("i_end", i_e, -1)):
        arr = np.full(shape, fill, dtype=float if name in ("start", "end") else int)
        np.put_along_axis(arr, slot, val, -1)
        arr[..., max_intervals] = fill
        out[name] = arr[..., :max_intervals]
    out["count"] = count
    return out


def labelled_eigvals(D0, D1, khat, eps, *, symmetric, iv=None, exact_labels=True):
    """Eigenvalues of D₀ + εD₁ by polarisation (..., nb) (transverse-like first), with the
    labels of :func:`classify` (``iv``: that classification, if already known); ``eps``
    broadcasts against the leading axes.

    Examples
    --------
    >>> w = labelled_eigvals(np.diag([1.0, -1.0]), np.diag([-2.0, 4.0]), np.array([1.0, 0.0]),
    ...                      0.1, symmetric=True)
    >>> np.round(w.real, 6).tolist()                   # (T, L) = (−1 + 0.4, 1 − 0.2)
    [-0.6, 0.8]
    """
    eps = np.asarray(eps, dtype=float)
    D0 = np.asarray(D0, dtype=float)
    lead = np.broadcast_shapes(D0.shape[:-2], np.shape(D1)[:-2], eps.shape)
    D0 = np.broadcast_to(D0, lead + D0.shape[-2:])
    D1 = np.broadcast_to(np.asarray(D1, dtype=float), lead + D0.shape[-2:])
    if iv is None or np.broadcast_shapes(iv.start.shape[:-1], lead) != lead:
        iv = classify(D0, D1, khat, symmetric=symmetric, exact_labels=exact_labels)
    eps = np.broadcast_to(eps, lead)
    i = iv.at(eps)
    pos = np.take_along_axis(iv.pos, i[..., None, None], -2)[..., 0, :]    # (..., nb)
    D = D0 + eps[..., None, None] * D1
    lam = op.eigvals(D, symmetric).astype(complex)
    return np.take_along_axis(lam, pos, -1)

