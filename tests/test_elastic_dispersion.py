"""Elastic D(k) of the public engine: limits, closed forms, symbolic mode, the rules, inputs.

* ``mu=0`` and zero ``stress``: every result is the fluid's, bit for bit (omega2, D, modes,
  critical_eps); the solid operator itself (forced by a ``stress_rule``) at μ = 0, S̄ = 0
  equals the fluid engine with ``positive_term=False`` to round-off, R frozen and local,
  chain to cubic, in tension and compression (the artificial-stress rules have no (2.9)
  term: with it on the two differ in compression only); with XSPH through summation
  density (the fluid's multiplicative XSPH factor) and through continuity density (the
  position-driven terms only, for the fluid too).
* Long waves: D(k)/k² tends to the closed form derived in docs/elastic_dispersion.md,
  written here by hand in terms of four lattice moments (α, 𝒩_W, α_R, 𝒩_R computed here
  from the kernel), with the error falling as k² (fitted order); at h = 3Δp, where the
  moments are continuum-like, the speeds equal the continuum values
  c₀² + 2μ(1 − t_f)/ρ̄, μ/ρ̄ plus the prestress (Jaumann) corrections.
* Symbolic mode (exact sympy sums, hand-contracted δS term) equals the vectorised engine to
  1e-12 on the chain and the square lattice along x; D is exactly linear in ε.
* The rules' linearisation equals finite differences of the rules themselves; the
  principal rule is frame-covariant and the component rule is not.
"""
import numpy as np
import pytest
import sympy as sp

import dispersion
from dispersion.artificial_stress import linearised_R_stress, particle_R_stress
from dispersion.elastic import stress_state
from dispersion.kernels import get_kernel
from dispersion.lattices import get_lattice


def _rot(S, ang):
    c, s = np.cos(ang), np.sin(ang)
    Q = np.array([[c, -s], [s, c]])
    return Q @ np.asarray(S, float) @ Q.T


def _D(kvec, *, eps, **kw):
    """The public solid D at one wavevector (d,), the rings' defaults h = 1.5Δp, n = 4,
    linear EOS."""
    kvec = np.asarray(kvec, float)
    k = float(np.linalg.norm(kvec))
    d = kvec.size
    kw = {"h_over_dp": 1.5, "n": 4, "eos": "linear", **kw}
    direction = 0.0 if d == 1 else (float(np.arctan2(kvec[1], kvec[0])) if d == 2
                                    else kvec / k)
    return dispersion.dynamical_matrix(k, direction=direction, eps=eps, **kw).values


# ------------------------------------------------------------------------- fluid limit
def test_mu_zero_and_zero_stress_is_the_fluid_bit_for_bit():
    kw = dict(lattice="hexagonal", h_over_dp=[1.2, 1.5], eps=[0.0, 0.2], rho_ratio=[0.95, 1.02],
              direction=[0.0, 0.4], xsph=0.5)
    k = np.linspace(0.1, 3.0, 5)
    z = dict(mu=0.0, stress=np.zeros((2, 2)))
    for f in (dispersion.omega2, dispersion.dynamical_matrix, dispersion.polarised_omega2):
        assert np.array_equal(f(k, **kw, **z).values, f(k, **kw).values)
    a, b = dispersion.modes(k, **kw, **z), dispersion.modes(k, **kw)
    assert np.array_equal(a.polarisation.values, b.polarisation.values)
    c = dict(lattice="square", h_over_dp=1.3, rho_ratio=0.95, k_points=8, refine_iters=4)
    a, b = dispersion.critical_eps(**c, **z), dispersion.critical_eps(**c)
    for v in ("eps_crit_branch", "stable_start", "growth_max", "kvec_crit_branch"):
        assert np.array_equal(a[v].values, b[v].values, equal_nan=True), v


@pytest.mark.parametrize("lattice,direction", [("chain", 0.0), ("square", 0.3),
                                               ("hexagonal", 1.1), ("cubic", [1.0, 2.0, 0.5])])
@pytest.mark.parametrize("rho", [0.95, 1.03])
@pytest.mark.parametrize("local", [False, True])
def test_fluid_limit_equals_fluid_engine(lattice, direction, rho, local):
    """The solid operator (forced by a stress_rule) at μ = 0, S̄ = 0 is the fluid's without
    the positive-pressure term (2.9); in compression (ρ̄ = 1.03) that term is what differs."""
    k = np.array([0.3, 1.7, 3.0])
    for eos in ("tait", "linear"):
        kw = dict(direction=direction, eps=0.25, lattice=lattice, h_over_dp=1.3,
                  rho_ratio=rho, eos=eos, local_R=local)
        Df = dispersion.dynamical_matrix(k, positive_term=False, **kw).values
        for rule in ("component", "principal"):
            De = dispersion.dynamical_matrix(k, mu=0.0, stress_rule=rule, **kw).values
            np.testing.assert_allclose(De, Df, rtol=0, atol=1e-13 * np.abs(Df).max())
        Dp = dispersion.dynamical_matrix(k, **kw).values          # (2.9) on: default
        assert (np.abs(Dp - Df).max() > 1e-6 * np.abs(Df).max()) == (rho > 1)


@pytest.mark.parametrize("lattice", ["square", "hexagonal"])
def test_fluid_limit_with_xsph(lattice):
    """With summation density the XSPH factor multiplies every term (the fluid's default);
    with continuity density (the solids') it multiplies the geometric part only, for the
    fluid too, so the two densities differ there."""
    m = dispersion.summation_mass(lattice=lattice, h_over_dp=1.5, rho_ratio=0.96)
    kw = dict(direction=0.4, eps=0.2, lattice=lattice, h_over_dp=1.5, rho_ratio=0.96,
              eos="tait", local_R=True, xsph=0.5, mass=m)
    k = np.array([0.5, 2.0, 3.0])
    Df = dispersion.dynamical_matrix(k, positive_term=False, **kw).values
    Ds = dispersion.dynamical_matrix(k, stress_rule="component", density="summation",
                                     **kw).values
    Dc = dispersion.dynamical_matrix(k, stress_rule="component", density="continuity",
                                     **kw).values
    Dfc = dispersion.dynamical_matrix(k, positive_term=False, density="continuity", **kw).values
    np.testing.assert_allclose(Ds, Df, rtol=0, atol=1e-13 * np.abs(Df).max())
    np.testing.assert_allclose(Dc, Dfc, rtol=0, atol=1e-13 * np.abs(Df).max())
    assert np.abs(Dc - Df).max() > 1e-2 * np.abs(Df).max()


# ------------------------------------------------------------------------- long waves
def _moments(lattice, h, n):
    """α = t-moment, 𝒩_W(k) = V Σ (k·r)² Hess W, and the same for ψ = W^{n+1}/((n+1)W(Δp)^n)."""
    ker, lat = get_kernel("cubic_spline"), get_lattice(lattice)
    off = lat.offsets(ker.radius * h)
    r = np.linalg.norm(off, axis=1)
    W, W1, W2 = ker.all_derivatives(r, h, dim=lat.dim)
    Wdp = ker.W(1.0, h, dim=lat.dim)
    f = W / Wdp
    p1 = f**n * W1
    p2 = n * f ** (n - 1) * W1**2 / Wdp + f**n * W2
    V, d = lat.volume, lat.dim
    rh = off / r[:, None]

    def hess(a1, a2):
        return ((a2 - a1 / r)[:, None, None] * rh[:, :, None] * rh[:, None, :]
                + (a1 / r)[:, None, None] * np.eye(d))

    alpha = -V * np.sum(r * W1) / d
    alpha_R = -V * np.sum(r * p1) / d
    HW, HR = hess(W1, W2), hess(p1, p2)
    return (alpha, alpha_R, lambda k: V * np.einsum("m,mij->ij", (off @ k) ** 2, HW),
            lambda k: V * np.einsum("m,mij->ij", (off @ k) ** 2, HR))


def _rule_L_fd(sig, rho, eps, rule, h=1e-7):
    """∂R/∂σ by central differences of the rule itself (4-index), along the symmetric
    directions (E_pq + E_qp)/2, so that Σ_pq L[.., p, q] δσ_pq is the derivative along any
    symmetric δσ (the eigen-decomposition only sees symmetric matrices)."""
    d = sig.shape[0]
    L = np.zeros((d, d, d, d))
    for p in range(d):
        for q in range(d):
            E = np.zeros((d, d))
            E[p, q] += 0.5
            E[q, p] += 0.5
            L[:, :, p, q] = (particle_R_stress(sig + h * E, rho, eps, rule=rule)
                             - particle_R_stress(sig - h * E, rho, eps, rule=rule)) / (2 * h)
    return L


def _D_long_wave(k, *, lattice, h, n, rho, S, mu, tf, eps, rule, local, eos="linear"):
    """The hand-derived O(k²) closed form (docs/elastic_dispersion.md, "Long waves")."""
    alpha, alpha_R, NW, NR = _moments(lattice, h, n)
    d = k.size
    e = dispersion.get_eos(eos)
    P, cs2 = float(e.pressure(rho)), float(e.sound_speed2(rho))
    Id = np.eye(d)
    sig = -P * Id + S
    kk, k2 = np.outer(k, k), k @ k
    Rbar = particle_R_stress(sig, rho, eps, rule=rule)
    D = alpha**2 * cs2 * kk - sig @ (NW(k) - 2 * alpha**2 * kk) / rho
    D += alpha**2 / rho * (mu * (k2 * Id + (1 - 2 * tf) * kk)
                           + 0.5 * ((k @ S @ k) * Id - k2 * S - kk @ S + S @ kk))
    D -= rho * Rbar @ NR(k)
    if local:
        L = _rule_L_fd(sig, rho, eps, rule)
        cols = []
        for ell in range(d):
            xi = Id[:, ell]
            G = np.outer(xi, k)
            om = 0.5 * (G - G.T)
            Sc = 2 * mu * (0.5 * (G + G.T) - tf * np.trace(G) * Id) + S @ om.T + om @ S
            dsig = cs2 * rho * (k @ xi) * Id + Sc
            cols.append(rho * alpha * alpha_R * (np.einsum("ijpq,pq->ij", L, dsig) @ k
                                                 + 2 * Rbar @ k * (k @ xi)))
        D += np.stack(cols, axis=1)
    return D


LW_CASES = [
    ("chain", 0.985, [[0.012]], "component", False, 0.0),
    ("square", 0.98, _rot(np.diag([0.03, -0.01]), 0.5), "principal", True, 0.3),
    ("square", 1.01, _rot(np.diag([0.02, -0.03]), 0.2), "component", False, 0.0),
    ("hexagonal", 0.99, np.array([[0.01, 0.02], [0.02, -0.015]]), "principal", True, 0.2),
    ("hexagonal", 0.97, np.array([[0.01, 0.005], [0.005, 0.02]]), "component", True, 0.4),
    ("cubic", 0.985, np.array([[0.02, 0.01, 0.0], [0.01, -0.01, 0.005], [0.0, 0.005, 0.004]]),
     "principal", False, 0.3),
]


@pytest.mark.parametrize("tf", [1 / 3, 1 / 2])
@pytest.mark.parametrize("lattice,rho,S,rule,local,eps", LW_CASES)
def test_long_wave_closed_form_with_lattice_moments(lattice, rho, S, rule, local, eps, tf):
    S = np.asarray(S, float)
    d = S.shape[0]
    kw = dict(lattice=lattice, rho_ratio=rho, stress=S, mu=0.22, trace_factor=tf,
              stress_rule=rule, local_R=local)
    rng = np.random.default_rng(d)
    for khat in (np.eye(d)[0], rng.normal(size=d)):
        khat = khat / np.linalg.norm(khat)
        errs = []
        for kk in (0.04, 0.02, 0.01):
            D = _D(kk * khat, eps=eps, **kw) / kk**2
            Dlw = _D_long_wave(kk * khat, lattice=lattice, h=1.5, n=4, rho=rho, S=S, mu=0.22,
                               tf=tf, eps=eps, rule=rule, local=local) / kk**2
            errs.append(np.abs(D - Dlw).max() / np.abs(Dlw).max())
        order = np.log2(errs[0] / errs[1]), np.log2(errs[1] / errs[2])
        assert errs[-1] < 1e-3, errs
        assert all(1.8 < o < 2.2 for o in order), (errs, order)


@pytest.mark.parametrize("lattice", ["square", "hexagonal", "cubic"])
@pytest.mark.parametrize("tf", [1 / 3, 1 / 2])
def test_long_wave_continuum_speeds(lattice, tf):
    """At h = 3Δp the lattice moments are continuum-like (|α − 1| ≤ 1.1e-3, 𝒩_W = 2kkᵀ to
    0.8 %; measured in ``_moments``), and ω²/k² equals the continuum (Eulerian,
    Jaumann-prestressed) eigenvalues of
    c₀² k̂k̂ᵀ + (μ/ρ̄)[I + (1 − 2t_f)k̂k̂ᵀ] + (1/2ρ̄)[(k̂ᵀS̄k̂)I − S̄ − k̂k̂ᵀS̄ + S̄k̂k̂ᵀ]
    to 3e-3 (≈ 2|α² − 1| + the 𝒩 residual × |σ̄|); along x with S̄ diagonal: longitudinal
    c₀² + 2μ(1 − t_f)/ρ̄, transverse (μ + (S̄_xx − S̄_yy)/2)/ρ̄.  The prestress terms are
    ≈ 7 % of μ here, so the check sees them."""
    mu, rho = 0.22, 0.99
    d = get_lattice(lattice).dim
    S = np.diag([0.03, -0.02, 0.01][:d]) + 0.01 * (np.ones((d, d)) - np.eye(d))
    k = 0.01
    rng = np.random.default_rng(3)
    for khat in (np.eye(d)[0], rng.normal(size=d)):
        khat = khat / np.linalg.norm(khat)
        w2 = np.linalg.eigvals(_D(k * khat, eps=0.0, lattice=lattice, h_over_dp=3.0,
                                  rho_ratio=rho, stress=S, mu=mu, trace_factor=tf)) / k**2
        kk = np.outer(khat, khat)
        Id = np.eye(d)
        Dc = (kk + mu / rho * (Id + (1 - 2 * tf) * kk)
              + 0.5 / rho * ((khat @ S @ khat) * Id - S - kk @ S + S @ kk))
        wc = np.sort(np.linalg.eigvals(Dc).real)
        np.testing.assert_allclose(np.sort(w2.real), wc, rtol=3e-3)
        assert np.abs(w2.imag).max() < 1e-6
    w2 = dispersion.omega2(0.01, direction=0.0 if d == 2 else [1.0, 0, 0], eps=0.0,
                           lattice=lattice, h_over_dp=3.0, rho_ratio=rho, eos="linear",
                           stress=np.diag(np.diag(S)), mu=mu,
                           trace_factor=tf).values.real / k**2
    expect = [(mu + (S[0, 0] - S[i, i]) / 2) / rho for i in range(1, d)]
    expect += [1.0 + 2 * mu * (1 - tf) / rho]
    np.testing.assert_allclose(np.sort(w2), np.sort(expect), rtol=3e-3)


# ------------------------------------------------------------------------- symbolic mode
_R = sp.Rational
# σ̄ with rational principal axes (rotation by the 3-4-5 angle), so sympy's eigenvectors
# are exact and quick
_Q = sp.Matrix([[_R(3, 5), _R(-4, 5)], [_R(4, 5), _R(3, 5)]])
_S2 = _Q * sp.diag(_R(3, 100), _R(-2, 100)) * _Q.T


_SYM = [(lat, k, S, rule, local, xsph)
        for lat, k, S in (("chain", sp.pi, [[_R(3, 100)]]), ("chain", 2, [[_R(-1, 50)]]),
                          ("square", sp.pi, _S2.tolist()),
                          ("square", sp.pi / 3, _S2.tolist()))
        for rule in ("component", "principal")
        for local, xsph in ((False, 0), (True, _R(1, 2)))]
# k = π/3 on the square lattice: every stress term present (sin(π/3 r_x) ≠ 0), ≈ 1 s
# each in sympy; two by default, the other two slow
_SYM = [c if c[0] == "chain" or c[1] == sp.pi or (c[3], c[4]) in (("principal", True),
                                                                  ("component", False))
        else pytest.param(*c, marks=pytest.mark.slow) for c in _SYM]


@pytest.mark.parametrize("lattice,k,S,rule,local,xsph", _SYM)
def test_symbolic_equals_vectorised(lattice, k, S, rule, local, xsph):
    from dispersion.symbolic import EPS, elastic_dynamical_matrix_symbolic
    rho = _R(99, 100)
    D = elastic_dynamical_matrix_symbolic(k, lattice=lattice, rho_ratio=rho, stress=S,
                                          stress_rule=rule, local_R=local, xsph=xsph)
    D1 = D.diff(EPS)
    assert all(x == 0 for x in D1.diff(EPS))                     # exactly linear in ε
    Dn = np.array(D.subs(EPS, _R(3, 10)).evalf(30).tolist(), dtype=float)
    d = len(S)
    De = _D(float(k) * np.eye(d)[0], eps=0.3, lattice=lattice, rho_ratio=0.99,
            stress=np.array(S, dtype=float), mu=0.22, stress_rule=rule, local_R=local,
            xsph=float(xsph))
    np.testing.assert_allclose(De, Dn, rtol=0, atol=1e-12 * np.abs(Dn).max())


# ------------------------------------------------------------------------- the rules
STRESSES = [np.diag([0.03, -0.01]), _rot(np.diag([0.03, -0.01]), 0.4),
            np.diag([0.02, 0.02]), _rot(np.diag([-0.01, -0.03]), 1.0),
            np.array([[0.01, 0.02, 0.0], [0.02, -0.01, 0.005], [0.0, 0.005, 0.03]])]


@pytest.mark.parametrize("rule", ["component", "principal"])
@pytest.mark.parametrize("i", range(len(STRESSES)))
def test_rule_linearisation_equals_finite_differences(rule, i):
    sig = STRESSES[i]
    if rule == "component" and np.any(sig == 0):
        sig = sig + 1e-3 * (np.ones_like(sig) - np.eye(len(sig)))   # no exact switch
    rho, eps = 0.98, 0.3
    Rbar, L, dR = linearised_R_stress(sig, rho, rule=rule)
    np.testing.assert_allclose(eps * Rbar, particle_R_stress(sig, rho, eps, rule=rule),
                               atol=1e-15)
    Lfd = _rule_L_fd(sig, rho, eps, rule)
    rng = np.random.default_rng(i)
    for _ in range(3):                             # the action on symmetric perturbations
        A = rng.normal(size=sig.shape)
        A = A + A.T
        np.testing.assert_allclose(eps * np.einsum("ijpq,pq->ij", L, A),
                                   np.einsum("ijpq,pq->ij", Lfd, A), atol=1e-7)
    hd = 1e-7
    fd = (particle_R_stress(sig, rho + hd, eps, rule=rule)
          - particle_R_stress(sig, rho - hd, eps, rule=rule)) / (2 * hd)
    np.testing.assert_allclose(eps * dR, fd, atol=1e-8)


def test_principal_rule_is_frame_covariant_component_is_not():
    """R(QσQᵀ) = Q R(σ) Qᵀ for the principal-axis rule; the component rule (4.13) gives a
    different artificial stress for the same physical state seen in a rotated frame (pure
    shear: nothing in one frame, a tensile and a compressive part in another)."""
    sig = np.diag([0.03, -0.03])                       # pure shear, principal frame
    for ang in (0.3, np.pi / 4, 2.0):
        c, s = np.cos(ang), np.sin(ang)
        Q = np.array([[c, -s], [s, c]])
        for rule, covariant in (("principal", True), ("component", False)):
            a = particle_R_stress(Q @ sig @ Q.T, 1.0, 0.2, rule=rule)
            b = Q @ particle_R_stress(sig, 1.0, 0.2, rule=rule) @ Q.T
            assert np.allclose(a, b, atol=1e-15) == covariant, (rule, ang)
    Rc = particle_R_stress(_rot(sig, np.pi / 4), 1.0, 0.2, rule="component")
    assert np.linalg.eigvalsh(Rc)[-1] > 0                # an attractive (compressive-side) part


def test_stress_state_consistency():
    """σ̄ = −P(ρ̄)I + S̄ has the requested principal stresses and axis; the split is that
    of Hooke's law: tr S̄ = 2μ(1 − d t_f) tr ε with tr ε = 1 − ρ̄/ρ₀."""
    for tf in (1 / 3, 1 / 2):
        for eos in ("linear", "tait"):
            rho, S = stress_state([[0.05, -0.01], [0.02, 0.02]], [0.7, 0.0], mu=0.22,
                                  trace_factor=tf, eos=eos)
            P = dispersion.get_eos(eos).pressure(rho)
            sig = -P[:, None, None] * np.eye(2) + S
            np.testing.assert_allclose(np.linalg.eigvalsh(sig[0]), [-0.01, 0.05], atol=1e-14)
            lam, Q = np.linalg.eigh(sig[0])
            assert abs(abs(Q[0, 1] * np.cos(0.7) + Q[1, 1] * np.sin(0.7)) - 1) < 1e-12
            np.testing.assert_allclose(np.trace(S, axis1=1, axis2=2),
                                       2 * 0.22 * (1 - 2 * tf) * (1 - rho), atol=1e-14)


# ------------------------------------------------------------------------- input checks
@pytest.mark.parametrize("kw,msg", [
    (dict(stress=[[0.0, 0.1], [0.0, 0.0]]), "symmetric"),
    (dict(stress=[[0.1]]), "2x2"),
    (dict(stress="big"), "stress"),
    (dict(stress_rule="principle"), "stress_rule"),
    (dict(mu=True), "mu"),
    (dict(mu=-0.1), "mu"),
    (dict(trace_factor=2.0), "trace_factor"),
    (dict(local_R="yes"), "local_R"),
    (dict(xsph=-0.5), "xsph"),
    (dict(density="sph"), "density"),
    (dict(switch_slope=2.0), "switch_slope"),
    (dict(h_over_dp=0.4), "h_over_dp"),
    (dict(stress=np.zeros((3, 2, 2))), "2x2"),
    (dict(stress=[[True, False], [False, True]]), "bools"),
    (dict(positive_term=True), "positive-pressure"),
    (dict(positive_term="no"), "positive_term"),
    (dict(h_mode="variable"), "fluids only"),
    (dict(model="longitudinal"), "fixed-h fluid"),
    (dict(stress_rule=1), "stress_rule"),
])
def test_bad_input_is_rejected(kw, msg):
    kw = {"mu": 0.22, **kw}
    with pytest.raises(ValueError, match=msg):
        dispersion.omega2(1.0, **kw)
    if "model" not in kw:
        with pytest.raises(ValueError, match=msg):
            dispersion.critical_eps(**kw)


def test_bad_k_and_eps():
    with pytest.raises(ValueError, match="eps"):
        dispersion.omega2(1.0, eps="0.2", mu=0.22)
    with pytest.raises(ValueError, match="k"):
        dispersion.omega2([[1.0]], mu=0.22)
    with pytest.raises(ValueError, match="growth_tol"):
        dispersion.critical_eps(mu=0.22, growth_tol=-1e-3)
