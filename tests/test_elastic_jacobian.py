"""The elastic D(k) equals the finite-difference Jacobian of an independent elastic SPH.

The oracle is ``tests/sph_reference_elastic.py``: naive all-pairs rates of (x, v, ρ, S)
written from the equations, importing nothing from ``simulate`` or from
``dispersion.elastic``.  Its Bloch-reduced Jacobian at a uniform prestressed lattice
(ρ̄, S̄, v = 0), reduced to the ξ̃ = ∫δv dt system (X = C ξ̃ through XSPH, δρ and δS from
the velocity), must equal the engine's solid D(k) (``dispersion.dynamical_matrix`` with
``mu``, ``stress``, ``stress_rule``, …) to 1e-6 relative to max|D|, on
chain, square, hexagonal (and cubic) lattices, for tension / compression / biaxial /
shear states, both artificial-stress rules, R frozen and local, with and without XSPH.
The full first-order Jacobian's eigenvalues λ (λ² = −ω²) are checked too, and negative
controls show that the comparison detects the usual mistakes.

Measured (δ = 1e-5, Richardson): errors 5e-11 – 5e-10 of max|D|.
"""
import numpy as np
import pytest
import sph_reference_elastic as ref

import dispersion

H, NEXP, MU, EPS = 1.5, 4.0, 0.22, 0.3
TOL = 1e-6


def engine_D(kvec, *, lattice, eps, **kw):
    """The public solid D(k) at one wavevector ``kvec`` (d,)."""
    kvec = np.asarray(kvec, float)
    k = float(np.linalg.norm(kvec))
    d = kvec.size
    direction = (0.0 if kvec[0] >= 0 else np.pi) if d == 1 else (
        float(np.arctan2(kvec[1], kvec[0])) if d == 2 else kvec / k)
    return dispersion.dynamical_matrix(k, direction=direction, lattice=lattice, eps=eps,
                                       **kw).values


def _rot(S, ang):
    c, s = np.cos(ang), np.sin(ang)
    Q = np.array([[c, -s], [s, c]])
    return Q @ np.asarray(S, float) @ Q.T


#: 2D states (ρ̄/ρ₀, S̄) with the linear EOS: σ̄ = −(ρ̄ − 1) I + S̄.  No exact switch point
#: (every σ̄^ij and σ'_k non-zero) except ``biaxial_exact``, whose σ̄^xy = 0 is a switch of
#: the component rule (tested there with switch_slope = 0.5, the central difference's value).
STATES_2D = {
    "tension_30deg": (0.98, _rot(np.diag([0.03, -0.01]), np.pi / 6)),     # σ' = 0.05, 0.01
    "compression": (1.02, _rot(np.diag([-0.03, 0.012]), 0.3)),            # σ' = −0.05, −0.008
    "biaxial_exact": (0.97, np.diag([0.004, 0.004])),                     # σ' = σ'' (degenerate)
    "biaxial": (0.97, np.array([[0.006, 0.002], [0.002, 0.002]])),
    "shear_pos": (0.995, np.array([[0.0, 0.03], [0.03, 0.0]])),          # σ' = 0.035, −0.025
    "shear_neg": (0.995, np.array([[0.0, -0.03], [-0.03, 0.0]])),
    "mixed_40deg": (1.0 - 0.004, _rot(np.diag([0.036, -0.024]), 0.7)),
}


def _case(lattice, cells, mode, rho_b, S_b, rule, local, xsph, *, eps=EPS, tf=1 / 3,
          density="continuity", switch_slope=0.0, eos="linear"):
    """(D_reference, D_engine, J, labels) for one lattice mode."""
    x0, box, V = ref.lattice(lattice, cells)
    N, d = x0.shape
    S_b = np.asarray(S_b, float).reshape(d, d)
    p_ref = ref.ElasticParams(h=H, eos=eos)
    P_b = float(ref.pressure(np.array([rho_b]), p_ref)[0][0])
    sigma_b = -P_b * np.eye(d) + S_b
    if density == "summation":
        W0, _ = ref.cubic_spline(0.0, H, d)
        _, _, W, _ = ref.pairs(x0, box, H)
        mass = rho_b / (W0 + W[0].sum())
    else:
        mass = rho_b * V
    m = np.full(N, mass)
    p = ref.ElasticParams(h=H, mu=MU, trace_factor=tf, eps=eps, n=NEXP, stress_rule=rule,
                          R_frozen=not local, sigma_R=np.broadcast_to(sigma_b, (N, d, d)),
                          rho_R=np.full(N, rho_b), xsph=xsph, eos=eos, density=density)

    def fn(x, v, rho, S):
        return ref.rates(x, v, rho, S, m, p, box)

    S0 = np.broadcast_to(S_b, (N, d, d)).copy()
    # the uniform state is an equilibrium
    out = fn(x0, np.zeros_like(x0), np.full(N, rho_b), S0)
    assert np.max(np.abs(out["v"])) < 1e-13
    kvec = 2 * np.pi * np.asarray(mode, float) / box
    J, labels = ref.bloch_jacobian(fn, x0, np.full(N, rho_b), S0, kvec)
    D_ref, zero = ref.reduce_to_xi(J, d)
    assert zero < 1e-9                  # only v̇ depends on (x, ρ, S), only (ẋ, ρ̇, Ṡ) on v
    D = engine_D(kvec, lattice=lattice, h_over_dp=H, n=NEXP, rho_ratio=rho_b, stress=S_b,
                 mu=MU, stress_rule=rule, trace_factor=tf, local_R=local, xsph=xsph, eos=eos,
                 mass=mass, density=density, switch_slope=switch_slope, eps=eps)
    return D_ref, D, J, labels


def _err(D_ref, D):
    return np.max(np.abs(D_ref - D)) / np.max(np.abs(D))


CASES_2D = [(lat, cells, mode, name, rule, local)
            for lat, cells, modes in (("square", 8, [(2, 1), (1, 3), (4, 0)]),
                                      ("hexagonal", 8, [(2, 1), (3, -2), (0, 4)]))
            for name in STATES_2D
            for rule in ("component", "principal")
            for local in (False, True)
            for mode in modes[(len(name) + (rule == "principal") + local) % 3:][:1]]


# default run: every square case and the hexagonal ones with R local; the rest slow
CASES_2D = [c if c[0] == "square" or c[5] else pytest.param(*c, marks=pytest.mark.slow)
            for c in CASES_2D]


@pytest.mark.parametrize("lattice,cells,mode,state,rule,local", CASES_2D)
def test_elastic_D_equals_reference_jacobian_2d(lattice, cells, mode, state, rule, local):
    rho_b, S_b = STATES_2D[state]
    xsph = 0.5 if (len(state) + local) % 2 else 0.0      # half the cases with XSPH
    D_ref, D, _, _ = _case(lattice, cells, mode, rho_b, S_b, rule, local, xsph,
                           switch_slope=0.5 if state == "biaxial_exact" else 0.0)
    assert np.max(np.abs(D_ref.imag)) < 1e-9 * np.max(np.abs(D))       # D is real
    assert _err(D_ref, D) < TOL, (_err(D_ref, D), D_ref.real, D)


@pytest.mark.parametrize("xsph", [0.0, 0.5])
@pytest.mark.parametrize("rule", ["component", "principal"])
@pytest.mark.parametrize("local", [False, True])
@pytest.mark.parametrize("rho_b,S_b,mode", [(0.98, 0.012, (3,)), (1.02, -0.01, (2,)),
                                            (0.99, -0.02, (1,))])
def test_elastic_D_equals_reference_jacobian_chain(rho_b, S_b, mode, rule, local, xsph):
    D_ref, D, _, _ = _case("chain", 10, mode, rho_b, [[S_b]], rule, local, xsph)
    assert _err(D_ref, D) < TOL


@pytest.mark.slow
@pytest.mark.parametrize("rule,local,xsph,mode", [
    ("principal", True, 0.5, (2, 1, 1)),
    pytest.param("component", True, 0.0, (1, 2, 0), marks=pytest.mark.slow),
    pytest.param("principal", False, 0.5, (3, 3, 1), marks=pytest.mark.slow)])
def test_elastic_D_equals_reference_jacobian_cubic(rule, local, xsph, mode):
    S_b = np.array([[0.02, 0.01, -0.005], [0.01, -0.01, 0.004], [-0.005, 0.004, 0.006]])
    D_ref, D, _, _ = _case("cubic", 6, mode, 0.985, S_b, rule, local, xsph)
    assert _err(D_ref, D) < TOL


@pytest.mark.parametrize("tf", [1 / 3, 1 / 2])
@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_trace_factor_density_and_tait(tf, density):
    """Both trace conventions and both density formulations (XSPH on), Tait EOS."""
    rho_b, S_b = STATES_2D["mixed_40deg"]
    D_ref, D, _, _ = _case("square", 8, (2, 1), rho_b, S_b, "principal", True, 0.5, tf=tf,
                           density=density, eos="tait")
    assert _err(D_ref, D) < TOL


@pytest.mark.parametrize("lattice,mode,state", [("square", (2, 1), "tension_30deg"),
                                                ("hexagonal", (3, -2), "shear_neg")])
def test_first_order_eigenvalues(lattice, mode, state):
    """Eigenvalues λ of the full first-order Bloch Jacobian (x, v, ρ, S): 2d of them are
    ±i√ω² of the engine's D, the other 1 + d(d+1)/2 are zero (the constants of motion
    δρ − E_ρ X/χ, δS − E_S X/χ)."""
    rho_b, S_b = STATES_2D[state]
    _, D, J, _ = _case(lattice, 8, mode, rho_b, S_b, "principal", True, 0.5)
    d = D.shape[0]
    lam2 = np.linalg.eigvals(J) ** 2
    order = np.argsort(-np.abs(lam2))
    big, small = lam2[order[:2 * d]], lam2[order[2 * d:]]
    w2 = np.linalg.eigvals(D)
    assert np.max(np.abs(small)) < 1e-8 * np.max(np.abs(w2))
    got = np.sort_complex(-big)[::2]                                    # pairs ±λ
    np.testing.assert_allclose(got, np.sort_complex(w2.astype(complex)),
                               rtol=0, atol=1e-6 * np.max(np.abs(w2)))


@pytest.mark.parametrize("rule,rho_b,S_b", [
    ("component", 0.98, np.diag([0.03, -0.02])),       # σ̄ = diag(0.05, 0): σ̄^yy = σ̄^xy = 0
    ("principal", 0.98, np.diag([0.03, -0.02])),       # σ'_2 = 0
    ("component", 0.97, np.diag([0.004, 0.004]))])     # biaxial: σ̄^xy = 0
def test_switch_point_central_difference(rule, rho_b, S_b):
    """At a switch point the rule is only piecewise linear; the central difference is
    exactly the half slope (the first harmonic of max(cos φ, 0)), so the reference equals
    the engine with switch_slope = 0.5 and not with 0 or 1."""
    errs = {}
    for sl in (0.0, 0.5, 1.0):
        D_ref, D, _, _ = _case("square", 8, (2, 1), rho_b, S_b, rule, True, 0.0,
                               switch_slope=sl)
        errs[sl] = _err(D_ref, D)
    assert errs[0.5] < TOL
    assert errs[0.0] > 1e-3 and errs[1.0] > 1e-3


def test_negative_controls():
    """The comparison is sensitive: the fluid engine's XSPH assumption (χ multiplying the
    whole D, right for summation density), the other trace factor or the other rule for a
    shear state all disagree with the reference by far more than the tolerance."""
    rho_b, S_b = STATES_2D["shear_pos"]
    x0, box, V = ref.lattice("square", 8)
    D_ref, D, _, _ = _case("square", 8, (2, 1), rho_b, S_b, "component", True, 0.5)
    assert _err(D_ref, D) < TOL
    kvec = 2 * np.pi * np.array([2.0, 1.0]) / box
    common = dict(lattice="square", h_over_dp=H, n=NEXP, rho_ratio=rho_b, stress=S_b, mu=MU,
                  local_R=True, eps=EPS)
    D0 = engine_D(kvec, stress_rule="component", xsph=0.0, **common)
    SW = dispersion.prepare(float(np.linalg.norm(kvec)), lattice="square", h_over_dp=H,
                            direction=float(np.arctan2(kvec[1], kvec[0]))).sums.SW.ravel()[0]
    chi = 1 - 0.5 * V * SW
    assert _err(D_ref, chi * D0) > 1e-3
    for kw in (dict(stress_rule="component", xsph=0.5, trace_factor=0.5),
               dict(stress_rule="principal", xsph=0.5)):
        assert _err(D_ref, engine_D(kvec, **common, **kw)) > 1e-3, kw


def test_bloch_check_rejects_incommensurate_k():
    """The oracle's Bloch-wave check fails for a wavevector that the box does not allow."""
    x0, box, V = ref.lattice("square", 8)
    m = np.full(len(x0), V)
    p = ref.ElasticParams(eps=0.2)

    def fn(x, v, rho, S):
        return ref.rates(x, v, rho, S, m, p, box)

    S0 = np.zeros((len(x0), 2, 2))
    with pytest.raises(ValueError, match="not a Bloch wave"):
        ref.bloch_jacobian(fn, x0, np.full(len(x0), 0.98), S0, np.array([1.1, 0.3]))


if __name__ == "__main__":           # python tests/test_elastic_jacobian.py: the error table
    rows = []
    for lat, cells, mode, state, rule, local in [c.values if hasattr(c, "marks") else c
                                                 for c in CASES_2D]:
        for xsph in (0.0, 0.5):
            D_ref, D, _, _ = _case(lat, cells, mode, *STATES_2D[state], rule, local, xsph,
                                   switch_slope=0.5 if state == "biaxial_exact" else 0.0)
            rows.append((lat, _err(D_ref, D)))
    for rho_b, S_b, mode in [(0.98, 0.012, (3,)), (1.02, -0.01, (2,)), (0.99, -0.02, (1,))]:
        for rule in ("component", "principal"):
            for local in (False, True):
                D_ref, D, _, _ = _case("chain", 10, mode, rho_b, [[S_b]], rule, local, 0.5)
                rows.append(("chain", _err(D_ref, D)))
    S3 = np.array([[0.02, 0.01, -0.005], [0.01, -0.01, 0.004], [-0.005, 0.004, 0.006]])
    D_ref, D, _, _ = _case("cubic", 6, (2, 1, 1), 0.985, S3, "principal", True, 0.5)
    rows.append(("cubic", _err(D_ref, D)))
    for lat in ("chain", "square", "hexagonal", "cubic"):
        e = [r[1] for r in rows if r[0] == lat]
        print(f"{lat:10s} cases {len(e):3d}  max |D_ref − D|/max|D| = {max(e):.2e}  "
              f"median {np.median(e):.2e}")
