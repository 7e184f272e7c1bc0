"""Symbolic mode: the lattice sums of :mod:`dispersion.lattice_sums` as exact sympy expressions.

For a rational h/Δp and a chosen k the lattice has finitely many offsets inside the
support, so ω² (or the whole matrix D) is a finite sum that sympy can write out
exactly, with P̄, ρ̄, R, B, κ, n and Δp left as symbols.  This is how the closed
forms of the paper (3.16, 3.18–3.19) are checked.

``B`` is the paper's symbol of (3.8)–(3.9): B = d(P/ρ²)/dρ at ρ̄, the coefficient of δρ in
P/ρ² (:meth:`dispersion.eos.EOS.B`) — *not* the stiffness B = ρ₀c₀²/γ that the Tait
equation (2.2) is often written with.  ``kappa`` is κ = ∂R/∂ρ of the local-R rule.  Not a hot path: the sum is a
plain loop over the few offsets.
"""
from __future__ import annotations

import sympy as sp

from .kernels import get_kernel, q
from .lattices import get_lattice

__all__ = ["SYMBOLS", "omega2_symbolic", "dynamical_matrix_symbolic"]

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
