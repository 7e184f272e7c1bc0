"""Where the ``paper`` model ((3.12)–(3.15) as printed) and the ``full`` D(k) differ.

The paper's S1, S2 are Laplacian (trace) sums, Σ(1 − cos k·r) ∇²W; the linearised
equations give the longitudinal projection k̂·H·k̂ instead (docs/dispersion_models.md).  Along a lattice
axis D(k) is diagonal, so the paper's ω² is D_xx + D_yy: the longitudinal ω² plus the
non-B part of the transverse one.  Everything here is checked against a hand-written
sum over the few lattice offsets with the cubic spline typed in from the paper
(section 2), independent of ``dispersion.kernels`` and ``dispersion.lattice_sums``.

Run ``pytest tests/test_dispersion_models.py -s`` to print the numbers quoted in
``docs/dispersion_models.md``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dispersion import omega2

# The paper's parameters (section 3): h = 1.3Δp, n = 4, ε = 0.2, ρ̄ = 0.95ρ₀, γ = 7, square.
H, N, EPS, RHO, GAMMA = 1.3, 4, 0.2, 0.95, 7.0
PAPER = dict(lattice="square", h_over_dp=H, n=N, eps=EPS, rho_ratio=RHO, gamma=GAMMA)
K = np.linspace(math.pi / 400, math.pi, 400)          # k ∈ (0, π]


# ------------------------------------------------------------ hand-written sums -------

def _w(q):
    """Monaghan (2000) section 2 cubic spline, 2D, h = 1: value, first, second derivative."""
    s = 10 / (7 * math.pi)
    if q < 1:
        return s * (1 - 1.5 * q**2 + 0.75 * q**3), s * (-3 * q + 2.25 * q**2), s * (-3 + 4.5 * q)
    if q < 2:
        return s * (2 - q) ** 3 / 4, -s * 0.75 * (2 - q) ** 2, s * 1.5 * (2 - q)
    return 0.0, 0.0, 0.0


def _tait(rho, gamma):
    """P̄, B = d(P/ρ²)/dρ (3.9) and c_s² (3.10) with ρ₀ = c₀ = 1."""
    P = ((rho**gamma) - 1) / gamma
    cs2 = rho ** (gamma - 1)
    B = cs2 / rho**2 * (1 - 2 / gamma * (1 - rho**-gamma))
    return P, B, cs2


def hand_D(k, theta, *, h=H, n=N, eps=EPS, rho=RHO, gamma=GAMMA, local_R=False):
    """D(k) on the square lattice by an explicit loop over the offsets with |r| < 2h.

    Returns (D (nk, 2, 2), paper ω² (nk,)).  Paper: (2P̄/ρ̄) S1 + R̄ρ̄ S2 + Bρ̄² S3² with
    S1 = Σ(1−cos)∇²W, S2 = Σ(1−cos)∇²ψ (ψ' = fⁿW'), S3 = Σ sin k̂·∇W (3.12–3.15, Δp = 1).
    """
    k = np.atleast_1d(np.asarray(k, float))
    khat = np.array([math.cos(theta), math.sin(theta)])
    P, B, _ = _tait(rho, gamma)
    A = P / rho**2
    R = 2 * eps * abs(P) / rho**2                      # (2.7)-(2.8), P̄ < 0 here
    kappa = -eps * B
    m = rho                                            # ρ̄ Δp²
    Wdp = _w(1.0 / h)[0] / h**2
    D = np.zeros((k.size, 2, 2))
    S1 = np.zeros(k.size)
    S2 = np.zeros(k.size)
    t = np.zeros((k.size, 2))
    tf = np.zeros((k.size, 2))
    span = int(math.ceil(2 * h))
    for i in range(-span, span + 1):
        for j in range(-span, span + 1):
            r = math.hypot(i, j)
            if r == 0 or r >= 2 * h:
                continue
            w0, w1, w2 = _w(r / h)
            W, W1, W2 = w0 / h**2, w1 / h**3, w2 / h**4
            f = W / Wdp
            p1 = f**n * W1                                         # ψ'
            p2 = n * f ** (n - 1) * W1**2 / Wdp + f**n * W2        # ψ''
            e = np.array([i, j]) / r
            P_par = np.outer(e, e)
            HW = W2 * P_par + W1 / r * (np.eye(2) - P_par)
            HP = p2 * P_par + p1 / r * (np.eye(2) - P_par)
            phase = k * (khat @ np.array([i, j]))
            omc = 1 - np.cos(phase)
            D += m * omc[:, None, None] * (2 * A * HW + R * HP)
            S1 += omc * (W2 + W1 / r)
            S2 += omc * (p2 + p1 / r)
            t += np.sin(phase)[:, None] * (W1 * e)
            tf += np.sin(phase)[:, None] * (f**n * W1 * e)
    u = m**2 * B * t + (m**2 * kappa * tf if local_R else 0.0)
    D += u[:, :, None] * t[:, None, :]
    S3 = t @ khat
    paper = 2 * P / rho * S1 + R * rho * S2 + B * rho**2 * S3**2
    return D, paper


def _eig(D):
    w = np.linalg.eigvals(D)
    return np.sort_complex(w)


# -------------------------------------------------------------------- tests -----------

def test_hand_sum_reproduces_short_wavelength_limit_316():
    """Sanity of the hand sum itself: at h = Δp, k = π along x it equals (3.16): the exact R
    bracket, and for the P̄ term c = (2/3)[3 + 8(1.5(2−√2) − 0.75(2−√2)²/√2)] = 5.7157…,
    which the paper prints (truncated) as 5.71."""
    _, paper = hand_D(math.pi, 0.0, h=1.0)
    P, B, _ = _tait(RHO, GAMMA)
    R = 2 * EPS * abs(P) / RHO**2
    bracket = 1 + 3 * N + 2 * (2 - math.sqrt(2)) ** (3 * N + 1) * (3 * N + 3 - math.sqrt(2))
    A_part = paper[0] - 30 / (7 * math.pi) * R * RHO * bracket
    c = A_part / (30 / (7 * math.pi) * P / RHO)
    s2 = 2 - math.sqrt(2)
    exact = 2 / 3 * (3 + 8 * (1.5 * s2 - 0.75 * s2**2 / math.sqrt(2)))
    assert abs(c - exact) < 1e-12
    assert abs(c - 5.71) < 0.01


@pytest.mark.parametrize("deg", [0, 30, 45])
def test_engine_matches_hand_sum(deg):
    """paper and full (R frozen and linearised) ω² equal the hand-written sum to 1e-12."""
    th = math.radians(deg)
    for local_R in (False, True):
        D, paper = hand_D(K, th, local_R=local_R)
        full = omega2(K, direction=th, model="full", local_R=local_R, **PAPER).values
        ref = np.array([_eig(d) for d in D])
        np.testing.assert_allclose(full, ref, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(omega2(K, direction=th, model="paper", **PAPER).values, paper,
                               rtol=1e-11, atol=1e-14)


def test_paper_is_trace_of_D_along_x():
    """Along x, D is diagonal and the paper's trace sums give ω²_paper = D_xx + D_yy =
    ω²_L + ω²_T (frozen R): at k = π the transverse part is the whole difference."""
    D, paper = hand_D(K, 0.0)
    assert np.max(np.abs(D[:, 0, 1])) < 1e-15
    full = omega2(K, direction=0.0, model="full", local_R=False, **PAPER).values
    np.testing.assert_allclose(paper, full.sum(axis=-1), rtol=1e-11, atol=1e-14)
    # at k = π along x, sin(π i) = 0: no S3 term, both ω² are pure (1 − cos) sums
    Dpi, ppi = hand_D(math.pi, 0.0)
    assert abs(ppi[0] - (Dpi[0, 0, 0] + Dpi[0, 1, 1])) < 1e-13


def _differences(deg):
    th = math.radians(deg)
    paper = omega2(K, direction=th, model="paper", **PAPER).values
    out = {}
    for local_R in (False, True):
        full = omega2(K, direction=th, model="full", local_R=local_R, **PAPER).values
        L = full[:, 1].real
        T = full[:, 0].real
        rel = np.abs(paper - L) / np.abs(L)
        i = int(np.argmax(rel))
        out[local_R] = dict(max_rel=float(rel[i]), k_at=float(K[i]), T_min=float(T.min()),
                            k_Tmin=float(K[np.argmin(T)]), max_imag=float(np.abs(full.imag).max()))
    return out


# The recorded differences (k ∈ (0, π], 400 points), each checked against hand_D above.
# deg: (max |paper − L|/L frozen R, same with R linearised, transverse min ω² (frozen R))
RECORDED = {0: (0.834, 0.834, -0.0221), 30: (0.465, 0.642, 0.0), 45: (0.996, 1.634, 0.0)}


@pytest.mark.parametrize("deg", [0, 30, 45])
def test_paper_vs_full_recorded(deg):
    """The paper model and the full longitudinal branch differ by tens of per cent at short
    wavelength; along x the full transverse branch is unstable at the paper's parameters
    (ω²_T(π) < 0) while the paper's ω² stays positive."""
    d = _differences(deg)
    print(f"\n{deg}°: frozen R: max|paper−L|/L = {d[False]['max_rel']:.4f} at k = "
          f"{d[False]['k_at']:.3f}; linearised R: {d[True]['max_rel']:.4f} at k = "
          f"{d[True]['k_at']:.3f}; min ω²_T = {d[False]['T_min']:.5f} at k = "
          f"{d[False]['k_Tmin']:.3f} (linearised R: {d[True]['T_min']:.5f}); "
          f"max |Im ω²| = {d[True]['max_imag']:.2e}")
    rel_f, rel_l, tmin = RECORDED[deg]
    assert abs(d[False]["max_rel"] - rel_f) < 2e-3
    assert abs(d[True]["max_rel"] - rel_l) < 2e-3
    # the same statistic from the hand-written sum
    for local_R, rel in ((False, rel_f), (True, rel_l)):
        D, paper = hand_D(K, math.radians(deg), local_R=local_R)
        L = np.array([_eig(x)[-1].real for x in D])
        assert abs(np.max(np.abs(paper - L) / np.abs(L)) - rel) < 2e-3
    if tmin < 0:
        assert abs(d[False]["T_min"] - tmin) < 1e-4
        # along x the transverse branch is negative at every k, ∝ k² at long wavelength
        T = omega2(K, direction=0.0, model="full", **PAPER).values[:, 0].real
        assert np.all(T < 0)
        D0, _ = hand_D(1e-3, 0.0)
        assert abs(D0[0, 1, 1] / 1e-6 - T[0] / K[0] ** 2) < 1e-4
        # hand sum: at k = π along x the transverse ω² is D_yy = m Σ(1−cos)(2Ā ∂yyW + R̄ ∂yyψ)
        Dpi, _ = hand_D(math.pi, 0.0)
        assert abs(Dpi[0, 1, 1] - tmin) < 1e-4
        assert omega2(math.pi, direction=0.0, model="paper", **PAPER).item() > 0
    else:
        assert d[False]["T_min"] > -1e-12


@pytest.mark.parametrize("rho,eps,n,h", [(0.95, 0.2, 4, 1.3), (1.05, 0.0, 4, 1.3),
                                         (0.9, 0.3, 2.5, 1.7)])
def test_1d_models_agree(rho, eps, n, h):
    """On the chain, trace = projection: paper, longitudinal and full (R frozen) agree
    to 1e-12; R linearised adds only m²κ t_f t, whose sign is that of κ (−εB for P̄ < 0,
    +0.01B for P̄ > 0 under 2.9)."""
    k = np.linspace(0.01, math.pi, 50)
    kw = dict(lattice="chain", h_over_dp=h, n=n, eps=eps, rho_ratio=rho)
    p = omega2(k, model="paper", **kw).values
    lo = omega2(k, model="longitudinal", **kw).values
    f = omega2(k, model="full", local_R=False, **kw).values[:, 0]
    np.testing.assert_allclose(lo, p, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f, p, rtol=1e-12, atol=1e-15)
    fl = omega2(k, model="full", local_R=True, **kw).values[:, 0]
    assert np.all(np.abs(fl.imag) == 0)
    if rho < 1:
        # κ = −εB < 0 and t_f·t > 0 (same-sign sums): linearised R lowers ω²
        assert np.all(fl.real < p + 1e-15) and np.any(fl.real < p - 1e-6)
    else:
        assert np.all(fl.real > p - 1e-15) and np.any(fl.real > p + 1e-8)
