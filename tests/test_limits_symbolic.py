"""Closed forms of section 3 against the exact symbolic and numeric lattice sums."""
import numpy as np
import pytest
import sympy as sp

import dispersion as disp
from dispersion import limits, symbolic
from dispersion.symbolic import SYMBOLS as S

A2 = 2 - sp.sqrt(2)


def _canon(expr):
    """Write (20 − 14√2)^x, which sympy produces from f^n, as (2 − √2)^{3x}."""
    cube = sp.expand(A2**3)
    return expr.replace(lambda e: e.is_Pow and sp.simplify(e.base - cube) == 0,
                        lambda e: A2 ** (3 * e.exp))


def test_symbolic_2d_short_wavelength_is_eq_3_16_exactly():
    """2D cubic spline, h = Δp, k = π/Δp along x: the lattice sum is (3.16) exactly."""
    got = symbolic.omega2_symbolic(sp.pi, kernel="cubic_spline", lattice="square",
                                   h_over_dp=1, direction=0, model="paper")
    ref = limits.short_wavelength_2d_symbolic(n=S["n"], Pbar=S["Pbar"], rhobar=S["rhobar"],
                                              R=S["R"], dp=S["dp"])
    diff = sp.simplify(sp.expand(sp.powsimp(sp.expand(_canon(got - ref)), force=True)))
    assert diff == 0
    # the printed 5.71 is the exact coefficient 5.7157... truncated (it rounds to 5.72)
    assert 5.71 <= float(limits.pressure_coefficient_2d()) < 5.72


def test_symbolic_1d_short_wavelength_is_eq_3_18_3_19():
    """1D chain, h = Δp, k = π: marginal R = 4|P̄|/((3n+2)ρ̄²) and ε = 2/(3n+2)."""
    w2 = symbolic.omega2_symbolic(sp.pi, lattice="chain", h_over_dp=1, model="paper")
    P = sp.Symbol("P", positive=True)
    R_marg = sp.solve(sp.Eq(w2.subs(S["Pbar"], -P), 0), S["R"])
    assert len(R_marg) == 1
    assert sp.simplify(R_marg[0] - 4 / (3 * S["n"] + 2) * P / S["rhobar"] ** 2) == 0
    eps = sp.simplify(R_marg[0] / (2 * P / S["rhobar"] ** 2))       # R = 2ε|P̄|/ρ̄² (2.7)
    assert sp.simplify(eps - 2 / (3 * S["n"] + 2)) == 0
    assert round(float(eps.subs(S["n"], 4)), 2) == 0.14


@pytest.mark.parametrize("lattice,direction,h,k,model", [
    ("square", sp.pi / 6, sp.Rational(13, 10), sp.pi / 2, "paper"),
    ("square", sp.pi / 4, sp.Rational(3, 2), sp.Rational(5, 2), "longitudinal"),
    ("hexagonal", sp.pi / 9, sp.Rational(6, 5), sp.Rational(7, 3), "paper"),
    ("chain", 0, sp.Rational(13, 10), sp.Rational(3, 1), "longitudinal"),
])
def test_symbolic_equals_numeric_engine(lattice, direction, h, k, model):
    """Two independent code paths (exact offsets + sympy derivatives vs vectorised tables)."""
    rho, gam, eps, n = 0.95, 7.0, 0.2, 4
    eos = disp.get_eos("tait")
    P, B = eos.pressure(rho, gamma=gam).item(), eos.B(rho, gamma=gam).item()
    R, _ = disp.linearised_R(P, rho, B, eps)
    e = symbolic.omega2_symbolic(k, lattice=lattice, h_over_dp=h, n=n, direction=direction,
                                 model=model, simplify=False)
    vals = {S["Pbar"]: sp.nsimplify(P), S["rhobar"]: sp.nsimplify(rho),
            S["R"]: sp.nsimplify(float(R)), S["B"]: sp.nsimplify(B), S["dp"]: 1}
    sym = float(e.subs(vals).evalf(30))
    num = disp.omega2(float(k), lattice=lattice, h_over_dp=float(h), n=n, eps=eps,
                      rho_ratio=rho, direction=float(direction), model=model).item()
    assert num == pytest.approx(sym, rel=1e-12, abs=1e-14)


def test_symbolic_full_matrix_equals_numeric_with_local_R():
    rho, eps, n = 0.95, 0.2, 4
    eos = disp.get_eos("tait")
    P, B = eos.pressure(rho).item(), eos.B(rho).item()
    R, kap = disp.linearised_R(P, rho, B, eps)
    D = symbolic.dynamical_matrix_symbolic(sp.Rational(9, 5), lattice="square",
                                           h_over_dp=sp.Rational(13, 10), n=n,
                                           direction=sp.pi / 7, local_R=True, simplify=False)
    vals = {S["Pbar"]: sp.nsimplify(P), S["rhobar"]: sp.nsimplify(rho),
            S["R"]: sp.nsimplify(float(R)), S["B"]: sp.nsimplify(B),
            S["kappa"]: sp.nsimplify(float(kap)), S["dp"]: 1}
    Dn = np.array(D.subs(vals).evalf(30), dtype=float)
    num = disp.dynamical_matrix(1.8, lattice="square", h_over_dp=1.3, n=n, eps=eps,
                                rho_ratio=rho, direction=float(sp.pi / 7), local_R=True)
    np.testing.assert_allclose(num.values, Dn, rtol=1e-12, atol=1e-14)
    assert abs(Dn[0, 1] - Dn[1, 0]) > 1e-6          # local R makes D non-symmetric


def test_numeric_zone_edge_marginal_eps_matches_closed_forms():
    """ε at which the lattice-sum ω²(π) of the paper model vanishes, 2D h = Δp and 1D."""
    for lattice, closed in (("square", limits.eps_short_2d), ("chain", limits.eps_1d)):
        for n in (2.0, 4.0, 6.0):
            w = disp.omega2(np.pi, lattice=lattice, h_over_dp=1.0, n=n, eps=[0.0, 1.0],
                            rho_ratio=0.95, model="paper")
            A, C = w.sel(eps=0.0).item(), (w.sel(eps=1.0) - w.sel(eps=0.0)).item()
            assert -A / C == pytest.approx(float(closed(n)), rel=1e-12)


def test_paper_rounded_short_wavelength_eps():
    # (3.17) with 1+3n and 5.71: ε = 0.2196 ≈ 0.22 at n = 4 as stated; the exact factor gives 0.2194
    assert round(float(limits.eps_short_2d(4, approximate=True, rounded=True)), 2) == 0.22
    assert float(limits.eps_short_2d(4)) == pytest.approx(0.2194, abs=5e-4)


def test_G_of_n_against_the_papers_statements():
    """Section 3: argmin n ≈ 2.3 (h=Δp), ≈ 3.9 (h=1.25Δp); G_min ≈ 0.015 at n = 6,
    G(4) ≈ 0.018 and G < 0.024 on 3 < n < 7 at h = 1.5Δp."""
    assert limits.G_minimiser(1.0)[0] == pytest.approx(2.3, abs=0.05)
    assert limits.G_minimiser(1.25)[0] == pytest.approx(3.9, abs=0.05)
    n15, g15 = limits.G_minimiser(1.5)
    assert n15 == pytest.approx(6.0, abs=0.05) and g15 == pytest.approx(0.015, abs=0.0006)
    assert float(limits.G(4, 1.5)) == pytest.approx(0.018, abs=0.0005)
    nn = np.linspace(3, 7, 401)
    assert float(limits.G(nn, 1.5).max()) < 0.024
    # the minimiser solves dlnG/dn = 0: Δp²/h² = 3/(1+3n) + 2/(n+1)
    for h in (1.0, 1.25, 1.5):
        n0 = limits.G_minimiser(h)[0]
        assert 3 / (1 + 3 * n0) + 2 / (n0 + 1) == pytest.approx(1 / h**2, rel=1e-6)


def test_long_wavelength_gaussian_limit_is_approached_as_h_grows():
    """The artificial-pressure part of ω²/k² from the lattice sum tends to (3.25)'s
    Rρ̄ e^{n/h²}/(n+1)² as h/Δp grows (the continuum replaces the sum)."""
    k, rho, n, eps = 1e-3, 0.95, 4, 0.2
    g = disp.gaussian(4)
    P = disp.get_eos("tait").pressure(rho).item()
    R = 2 * eps * abs(P) / rho**2
    errs = []
    for h in (1.5, 2.0, 3.0):
        w = disp.omega2(k, kernel=g, h_over_dp=h, n=n, eps=[0.0, eps], rho_ratio=rho,
                        model="paper")
        ap = (w.sel(eps=eps) - w.sel(eps=0.0)).item() / k**2
        errs.append(abs(ap / (R * rho * limits.Q_gaussian(0, h_over_dp=h, n=n)) - 1))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-3
    # and the ε = 0 part is c_s² ((3.25) with R = 0) to the lattice-sum error
    w0 = disp.omega2(k, kernel=g, h_over_dp=3.0, n=n, eps=0.0, rho_ratio=rho, model="paper")
    assert w0.item() / k**2 == pytest.approx(rho**6, rel=1e-5)


def test_paper_3_27_coefficient():
    """(3.27) prints 0.04 for the long-wavelength correction at h = 1.5, n = 4, ε = 0.2.
    With R = R_a + R_b (2.7) the linearised coefficient is 2ε e^{n/h²}/(n+1)² = 0.095;
    with one particle's R_a = ε|P̄|/ρ̄² it is 0.047. Neither rounds to 0.04."""
    coeff_pair = 2 * 0.2 * np.exp(4 / 1.5**2) / 25
    assert coeff_pair == pytest.approx(0.0947, abs=1e-4)
    drho = 1e-4                                   # linear regime: |P|/ρ ≈ c_s² |Δρ|/ρ
    e = limits.long_wavelength_cs_error(h_over_dp=1.5, n=4, eps=0.2, rho_ratio=1 - drho)
    assert float(e) / (drho / (1 - drho)) == pytest.approx(coeff_pair, rel=1e-3)
