"""Symbolic mode: the lattice sums and D(k) of the fluid and of the solid as exact sympy expressions.

For a rational h/Δp and a chosen k the lattice has finitely many offsets inside the
support, so ω² (or the whole matrix D) is a finite sum that sympy can write out
exactly, with P̄, ρ̄, R, B, κ, n and Δp left as symbols.  This is how the closed
forms of the paper (3.16, 3.18–3.19) are checked.

``B`` is the paper's symbol of (3.8)–(3.9): B = d(P/ρ²)/dρ at ρ̄, the coefficient of δρ in
P/ρ² (:meth:`dispersion.eos.EOS.B`) — *not* the stiffness B = ρ₀c₀²/γ that the Tait
equation (2.2) is often written with.  ``kappa`` is κ = ∂R/∂ρ of the local-R rule.  Not a hot path: the sum is a
plain loop over the few offsets.

**Solids.**  The elastic D(k) of :mod:`dispersion.elastic` likewise
(:func:`elastic_dynamical_matrix_symbolic`), with ε (and optionally μ) left as symbols.
Its assembly is written independently of the vectorised one: the δS term uses the
hand-contracted closed form

    −(m/ρ̄²) 𝕊·t = m²/(2ρ̄³) {2μ[|t|² I + (1 − 2t_f) t tᵀ] + (tᵀS̄t) I − t tᵀS̄ − |t|² S̄
                              + S̄ t tᵀ}

(docs/elastic_dispersion.md) instead of the 3-index tensor, and the principal-axis
derivative uses sympy's exact eigenvectors.
"""
from __future__ import annotations

import sympy as sp

from .artificial_stress import STRESS_RULES
from .checks import check_choice
from .eos import c0, get_eos, rho0
from .eos import gamma as gsym
from .eos import rho as rsym
from .kernels import get_kernel, q
from .lattices import get_lattice

__all__ = ["SYMBOLS", "omega2_symbolic", "dynamical_matrix_symbolic", "EPS",
           "elastic_sums_symbolic", "elastic_dynamical_matrix_symbolic"]

#: The symbols used in symbolic results.
SYMBOLS = {
    "Pbar": sp.Symbol("Pbar", real=True),
    "rhobar": sp.Symbol("rhobar", positive=True),
    "R": sp.Symbol("R", real=True),
    "B": sp.Symbol("B", real=True),          # d(P/rho^2)/drho at rhobar (3.8), not Tait's B
    "kappa": sp.Symbol("kappa", real=True),
    "dp": sp.Symbol("dp", positive=True),
    "n": sp.Symbol("n", nonnegative=True),
}


def _khat(direction, dim):
    if dim == 1:
        return sp.Matrix([[sp.cos(sp.nsimplify(direction))]])
    if dim == 2:
        a = sp.nsimplify(direction)
        return sp.Matrix([[sp.cos(a), sp.sin(a)]])
    v = sp.Matrix([[sp.nsimplify(x) for x in direction]])
    if v.shape != (1, 3):
        raise ValueError(f"a 3D direction is a 3-vector, got {direction!r}")
    return v / sp.sqrt(sum(x**2 for x in v))


def _sums(k, kernel, lattice, h_over_dp, n, direction):
    ker = get_kernel(kernel)
    lat = get_lattice(lattice)
    d = lat.dim
    if d not in ker.dims:
        raise ValueError(f"kernel {ker.name!r} has no {d}D form")
    hr = sp.nsimplify(h_over_dp)
    if not (hr.is_Rational and hr > 0):
        raise ValueError(f"symbolic mode needs a positive rational h_over_dp, got {h_over_dp!r}")
    if hr * ker.support <= 1:
        raise ValueError(f"h_over_dp={h_over_dp!r} is too small: W(Δp) = 0")
    dp = SYMBOLS["dp"]
    n = SYMBOLS["n"] if n is None else sp.nsimplify(n)
    h = hr * dp
    sig = ker.sigma(d)
    w0 = ker.shapes[d]
    w1, w2 = sp.diff(w0, q), sp.diff(w0, q, 2)

    def radial(rr):                           # rr: exact |r_b| / Δp
        qq = rr / hr
        vals = [sp.radsimp(sp.expand(sig * e.subs(q, qq))) for e in (w0, w1, w2)]
        return (vals[0] / h**d, vals[1] / h**(d + 1), vals[2] / h**(d + 2))

    Wdp = radial(sp.Integer(1))[0]
    khat = _khat(direction, d)
    kv = sp.nsimplify(k) * khat / dp
    eye = sp.eye(d)
    GW, GR = sp.zeros(d, d), sp.zeros(d, d)
    t, tf = sp.zeros(1, d), sp.zeros(1, d)
    for s in lat.exact_offsets(hr * ker.support):
        rr = sp.sqrt(sp.nsimplify(sum(x**2 for x in s)))
        W, W1, W2 = radial(rr)
        f = sp.radsimp(sp.expand(W / Wdp))
        fn = f**n
        psi1 = fn * W1
        psi2 = n * f ** (n - 1) * W1**2 / Wdp + fn * W2
        rhat = s / rr
        outer = rhat.T * rhat
        r = rr * dp
        phase = sp.expand((kv * (s * dp).T)[0, 0])
        omc, sn = 1 - sp.cos(phase), sp.sin(phase)
        if omc != 0:
            GW += omc * ((W2 - W1 / r) * outer + (W1 / r) * eye)
            GR += omc * ((psi2 - psi1 / r) * outer + (psi1 / r) * eye)
        if sn != 0:
            t += sn * W1 * rhat
            tf += sn * psi1 * rhat
    m = SYMBOLS["rhobar"] * sp.nsimplify(abs(lat.basis.det())) * dp**d
    return dict(GW=GW, GR=GR, t=t, tf=tf, m=m, khat=khat)


def dynamical_matrix_symbolic(k, *, kernel="cubic_spline", lattice="square", h_over_dp=1,
                              n=None, direction=0, local_R=False,
                              simplify=True) -> sp.Matrix:
    """D(k) as an exact sympy Matrix in P̄, ρ̄, R, B (and κ if ``local_R``), n, Δp.

    Examples
    --------
    >>> D = dynamical_matrix_symbolic(sp.pi, lattice="chain", h_over_dp=1, n=4)
    >>> D.shape
    (1, 1)
    """
    s = _sums(k, kernel, lattice, h_over_dp, n, direction)
    S = SYMBOLS
    A = S["Pbar"] / S["rhobar"] ** 2
    D = s["m"] * (2 * A * s["GW"] + S["R"] * s["GR"])
    u = s["m"] ** 2 * (S["B"] * s["t"] + (S["kappa"] * s["tf"] if local_R else 0 * s["tf"]))
    D = D + u.T * s["t"]
    return sp.simplify(D) if simplify else D


def omega2_symbolic(k, *, kernel="cubic_spline", lattice="square", h_over_dp=1, n=None,
                    direction=0, model="paper", simplify=True) -> sp.Expr:
    """ω² for ``model`` = ``paper`` ((3.12) as printed) or ``longitudinal`` (k̂·D·k̂),
    R frozen, as an exact sympy expression.

    Parameters
    ----------
    k : sympy number
        Wavenumber in units of 1/Δp (e.g. ``sympy.pi``).
    h_over_dp : rational
        e.g. 1, ``sympy.Rational(13, 10)``.
    n : number or None
        None keeps n as the symbol ``n``.
    direction : sympy angle (2D) or 3-vector (3D)
    simplify : bool
        Run :func:`sympy.simplify` on the result (slow for many offsets).

    Examples
    --------
    >>> e = omega2_symbolic(sp.pi, lattice="chain", h_over_dp=1)
    >>> sp.solve(e.subs(SYMBOLS["Pbar"], -1).subs(SYMBOLS["rhobar"], 1), SYMBOLS["R"])
    [4/(3*n + 2)]
    """
    if model not in ("paper", "longitudinal"):
        raise ValueError(f"symbolic omega2 supports models 'paper' and 'longitudinal', got "
                         f"{model!r}; use dynamical_matrix_symbolic for the full matrix")
    s = _sums(k, kernel, lattice, h_over_dp, n, direction)
    S = SYMBOLS
    A = S["Pbar"] / S["rhobar"] ** 2
    kh = s["khat"]
    if model == "paper":
        gw, gr = s["GW"].trace(), s["GR"].trace()
    else:
        gw, gr = (kh * s["GW"] * kh.T)[0, 0], (kh * s["GR"] * kh.T)[0, 0]
    tl = (s["t"] * kh.T)[0, 0]
    w2 = s["m"] * (2 * A * gw + S["R"] * gr) + s["m"] ** 2 * S["B"] * tl**2
    return sp.simplify(w2) if simplify else w2


# ------------------------------------------------------------------------------------ solids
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

    check_choice("stress_rule", rule, STRESS_RULES)
    if rule == "component":
        Rbar = sp.Matrix(d, d, lambda i, j: -sig[i, j] * H(sig[i, j]) / rho**2
                         if sig[i, j] != 0 else 0)
        return Rbar, lambda ds: sp.Matrix(d, d, lambda i, j: -H(sig[i, j]) * ds[i, j] / rho**2)
    if rule != "principal":
        raise ValueError(f"stress_rule={rule!r} has no symbolic form (component, principal)")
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
