"""Symbolic mode of the elastic D(k): exact sympy lattice sums and the closed-form assembly.

For a rational h/Δp the lattice has finitely many offsets inside the support, so the
elastic D(k) of :mod:`dispersion.elastic` is a finite sum that sympy writes out exactly,
with ε (and optionally μ) left as symbols.  The assembly here is written independently of
the vectorised one: the δS term uses the hand-contracted closed form

    −(m/ρ̄²) 𝕊·t = m²/(2ρ̄³) {2μ[|t|² I + (1 − 2t_f) t tᵀ] + (tᵀS̄t) I − t tᵀS̄ − |t|² S̄
                              + S̄ t tᵀ}

(docs/elastic_dispersion.md) instead of the 3-index tensor, and the principal-axis
derivative uses sympy's exact eigenvectors.  Not a hot path: loops over the few offsets.
"""
from __future__ import annotations

import sympy as sp

from .eos import c0, get_eos, rho0
from .eos import gamma as gsym
from .eos import rho as rsym
from .kernels import get_kernel, q
from .lattices import get_lattice

__all__ = ["EPS", "elastic_sums_symbolic", "elastic_dynamical_matrix_symbolic"]

#: The symbol for ε in symbolic results.
EPS = sp.Symbol("epsilon", nonnegative=True)
_H15, _MU, _THIRD = sp.Rational(3, 2), sp.Rational(11, 50), sp.Rational(1, 3)


def _rat(x):
    return sp.nsimplify(x, rational=False) if isinstance(x, sp.Basic) else sp.nsimplify(x)


def elastic_sums_symbolic(k, *, kernel="cubic_spline", lattice="square", h_over_dp=_H15,
                          n=4, direction=0):
    """Exact sums t, t_R, G_W, G_R, SW at wavevector k k̂ (Δp = 1), as sympy objects.

    Examples
    --------
    >>> s = elastic_sums_symbolic(sp.pi, lattice="chain", h_over_dp=1)
    >>> s["t"]                              # sin(π r) = 0 for every lattice point
    Matrix([[0]])
    """
    ker = get_kernel(kernel)
    lat = get_lattice(lattice)
    d = lat.dim
    hr = _rat(h_over_dp)
    if not (hr.is_Rational and hr > 0):
        raise ValueError(f"symbolic mode needs a positive rational h_over_dp, got {h_over_dp!r}")
    sig = ker.sigma(d)
    w0 = ker.shapes[d]
    w1, w2 = sp.diff(w0, q), sp.diff(w0, q, 2)

    def radial(rr):
        qq = rr / hr
        return tuple(sp.radsimp(sp.expand(sig * e.subs(q, qq))) / hr**(d + j)
                     for j, e in enumerate((w0, w1, w2)))

    Wdp = radial(sp.Integer(1))[0]
    nn = _rat(n)
    if d == 1:
        khat = sp.Matrix([sp.cos(_rat(direction))])
    elif d == 2:
        a = _rat(direction)
        khat = sp.Matrix([sp.cos(a), sp.sin(a)])
    else:
        v = sp.Matrix([_rat(x) for x in direction])
        khat = v / sp.sqrt(v.dot(v))
    kv = _rat(k) * khat
    eye = sp.eye(d)
    GW, GR = sp.zeros(d, d), sp.zeros(d, d)
    t, tR = sp.zeros(d, 1), sp.zeros(d, 1)
    SW = sp.Integer(0)
    for s in lat.exact_offsets(hr * ker.support):
        r = sp.sqrt(sp.nsimplify(sum(x**2 for x in s)))
        W, W1, W2 = radial(r)
        f = sp.radsimp(W / Wdp)
        psi1 = f**nn * W1
        psi2 = nn * f**(nn - 1) * W1**2 / Wdp + f**nn * W2
        rhat = s.T / r
        outer = rhat * rhat.T
        phase = (kv.T * s.T)[0, 0]
        omc, sn = 1 - sp.cos(phase), sp.sin(phase)
        GW += omc * ((W2 - W1 / r) * outer + (W1 / r) * eye)
        GR += omc * ((psi2 - psi1 / r) * outer + (psi1 / r) * eye)
        t += sn * W1 * rhat
        tR += sn * psi1 * rhat
        SW += omc * W
    return {"t": t, "tR": tR, "GW": GW, "GR": GR, "SW": SW,
            "V": sp.nsimplify(abs(lat.basis.det())), "d": d}


def _rule_derivative(sig, rho, rule, switch_slope):
    """R̄ (ε = 1) and the map δσ ↦ δR|_ρ (ε = 1) of the rule, exactly (sympy)."""
    d = sig.shape[0]
    sl = _rat(switch_slope)

    def H(x):
        return sl if x == 0 else (sp.Integer(1) if x > 0 else sp.Integer(0))

    if rule == "component":
        Rbar = sp.Matrix(d, d, lambda i, j: -sig[i, j] * H(sig[i, j]) / rho**2
                         if sig[i, j] != 0 else 0)
        return Rbar, lambda ds: sp.Matrix(d, d, lambda i, j: -H(sig[i, j]) * ds[i, j] / rho**2)
    if rule != "principal":
        raise ValueError(f"unknown stress_rule {rule!r}")
    vecs = []
    for lam, _mult, vs in sig.eigenvects():
        for v in sp.Matrix.hstack(*vs).QRdecomposition()[0].columnspace():
            vecs.append((sp.nsimplify(lam), v))
    lams = [lv[0] for lv in vecs]
    Q = sp.Matrix.hstack(*[lv[1] for lv in vecs])

    def g(x):
        return x if x > 0 else sp.Integer(0)

    def dd(a, b):
        if sp.simplify(a - b) == 0:
            return H(a)
        return (g(a) - g(b)) / (a - b)

    G = sp.Matrix(d, d, lambda i, j: dd(lams[i], lams[j]))
    Rbar = -Q * sp.diag(*[g(x) for x in lams]) * Q.T / rho**2
    return Rbar, lambda ds: -Q * (G.multiply_elementwise(Q.T * ds * Q)) * Q.T / rho**2


def elastic_dynamical_matrix_symbolic(k, *, kernel="cubic_spline", lattice="square",
                                      h_over_dp=_H15, n=4, direction=0,
                                      rho_ratio=1, stress=None, mu=_MU,
                                      eps=EPS, stress_rule="component",
                                      trace_factor=_THIRD, local_R=True, xsph=0,
                                      eos="linear", gamma=7, mass=None,
                                      density="continuity", switch_slope=0) -> sp.Matrix:
    """The elastic D(k) (ξ̃̈ = −D ξ̃) as an exact sympy Matrix.

    Numbers are made exact with :func:`sympy.nsimplify` (pass rationals); ``eps`` and
    ``mu`` may be symbols.  The stress values must be exact so that the rule's branches
    (signs of σ̄^ij or of the principal stresses) are decided exactly.

    Examples
    --------
    >>> D = elastic_dynamical_matrix_symbolic(sp.pi, lattice="chain", rho_ratio=sp.Rational(99, 100),
    ...                                       stress=[[sp.Rational(1, 100)]])
    >>> sp.diff(D[0, 0], EPS, 2)             # exactly linear in ε
    0
    """
    s = elastic_sums_symbolic(k, kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                              direction=direction)
    d = s["d"]
    rho = _rat(rho_ratio)
    S = sp.zeros(d, d) if stress is None else sp.Matrix(stress).applyfunc(_rat)
    eo = get_eos(eos)
    sub = {rho0: 1, c0: 1, gsym: _rat(gamma)}
    P = eo.expr.subs(sub).subs(rsym, rho)
    cs2 = sp.diff(eo.expr, rsym).subs(sub).subs(rsym, rho)
    B = sp.diff(eo.expr / rsym**2, rsym).subs(sub).subs(rsym, rho)
    m = rho * s["V"] if mass is None else _rat(mass)
    mu_, tf, xs = (x if isinstance(x, sp.Symbol) else _rat(x) for x in (mu, trace_factor, xsph))
    eye = sp.eye(d)
    sig = -P * eye + S
    t, tR, GW, GR = s["t"], s["tR"], s["GW"], s["GR"]
    chi = 1 - xs * (m / rho) * s["SW"]
    chi_r = chi if density == "summation" else 1
    ttT = t * t.T
    t2 = (t.T * t)[0, 0]
    tSt = (t.T * S * t)[0, 0]
    Rbar, dR = _rule_derivative(sig, rho, stress_rule, switch_slope)
    D = -chi * m * (2 / rho**2 * sig * GW + 2 * eps * Rbar * GR)
    D += chi_r * (m**2 * B * ttT + 2 * m**2 / rho**3 * S * ttT)
    D += m**2 / (2 * rho**3) * (2 * mu_ * (t2 * eye + (1 - 2 * tf) * ttT) + tSt * eye
                                - ttT * S - t2 * S + S * ttT)
    if local_R:
        cols = []
        for ell in range(d):
            xi = eye[:, ell]
            rho1 = chi_r * m * (t.T * xi)[0, 0]
            G = -(m / rho) * xi * t.T
            om = (G - G.T) / 2
            S1 = 2 * mu_ * ((G + G.T) / 2 - tf * G.trace() * eye) + S * om.T + om * S
            R1 = eps * dR(-cs2 * rho1 * eye + S1) - 2 * eps * Rbar * rho1 / rho
            cols.append(-m * R1 * tR)
        D += sp.Matrix.hstack(*cols)
    return D
