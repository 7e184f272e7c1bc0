"""The particle operator D of a prestressed elastic solid is the solver's linearisation.

The solid's D acts on ξ̃ = ∫δv dt (the linear system started from rest: positions follow
the XSPH velocity, ρ and S the velocity itself; docs/elastic_dispersion.md section 2).

* perfect lattice supercells (square, hexagonal) with a prestress S̄ whose total stress
  has components and principal stresses of both signs (so that the two artificial-stress
  rules differ), both rules, R local and frozen, with and without XSPH, continuity and
  summation density: the dN eigenvalues of the particle D equal, as multisets (optimal
  one-to-one matching), the d eigenvalues of the engine's elastic D(k)
  (``dispersion.dynamical_matrix`` with ``mu``, ``stress``, ``stress_rule`` …) at each of
  the N commensurate k of the box, to 1e-12 relative;
* a disordered solid (positions jittered by 0.15 Δp, masses ±10 %, per-particle random
  S and ρ on both sides of ρ₀): D ξ̃ equals the central finite-difference Jacobian of the
  solver's own acceleration (``simulate.model.Model`` with the elastic scene terms) under
  the linear-from-rest seeding of the lattice-mode scene (``seed_mode``: x, ρ and S of the
  linear system from the solver's own XSPH, continuity and velocity-gradient sums), and
  that of the independent naive elastic SPH of ``tests/sph_reference_elastic.py`` seeded
  from its own rates, to 1e-6 relative to max|D|;
* the sparse (Arnoldi) solve finds the same fastest modes as the dense solve;
* the fastest mode of a disordered solid, seeded into the solver with the background held,
  grows at the predicted rate within 2 %.
"""
import numpy as np
import pytest
from mode_checks import assert_sparse_matches_dense
from scipy.optimize import linear_sum_assignment

import dispersion
from dispersion.lattices import get_lattice
from dispersion.particle_modes import particle_modes
from dispersion.particles import configuration, particle_dynamical_matrix, particle_physics

H, EPS, MU = 1.3, 0.3, 0.22
#: a prestress whose total stress at ρ̄ = 0.98 (P̄ = −0.02, linear EOS) has σ_xx, σ_xy > 0 >
#: σ_yy and principal stresses of both signs: the two rules give different R̄ and 𝓛
S_BAR = np.array([[0.05, 0.02], [0.02, -0.06]])
RHO_BAR = 0.98
DELTA = 1e-6
FD_TOL = 1e-6


def _D(x, box, *, mass, h=H, rho=None, stress=None, **phys):
    ph = particle_physics(eos="linear", mu=MU, eps=EPS, **phys)
    cf = configuration(x, mass=mass, h=h, dp=1.0, box=box, rho=rho, kernel=ph.kernel,
                       density=ph.density_rule, solid=ph.solid, stress=stress)
    return particle_dynamical_matrix(cf, ph)[0].toarray()


def _match(a, b):
    """Largest distance of the optimal one-to-one matching of two multisets."""
    c = np.abs(a[:, None] - b[None, :])
    r, k = linear_sum_assignment(c)
    return float(c[r, k].max())


def _bloch(lattice, cells, box, **kw):
    """The d eigenvalues of the engine's elastic D(k) at each of the N box harmonics."""
    out = []
    for a in range(cells):
        for b in range(cells):
            kv = 2 * np.pi * np.array([a / box[0], b / box[1]])
            Dk = dispersion.dynamical_matrix(
                float(np.linalg.norm(kv)), direction=float(np.arctan2(kv[1], kv[0])),
                lattice=lattice, h_over_dp=H, eps=EPS, eos="linear", mu=MU, **kw).values
            out.extend(np.linalg.eigvals(np.squeeze(Dk)))
    return np.array(out)


SUPERCELLS = [
    # lattice, stress_rule, local_R, xsph, density
    ("square", "component", True, 0.0, "continuity"),
    ("square", "component", False, 0.0, "continuity"),
    ("square", "principal", True, 0.0, "continuity"),
    ("square", "principal", False, 0.0, "continuity"),
    ("square", "component", True, 0.3, "continuity"),
    ("square", "principal", False, 0.3, "continuity"),
    ("square", "principal", True, 0.3, "summation"),
    ("hexagonal", "component", True, 0.0, "continuity"),
    ("hexagonal", "component", False, 0.0, "continuity"),
    ("hexagonal", "principal", True, 0.0, "continuity"),
    ("hexagonal", "principal", False, 0.3, "continuity"),
    ("hexagonal", "principal", True, 0.3, "continuity"),
]


def _supercell(lattice, density, cells=8):
    lat = get_lattice(lattice)
    x, box = lat.supercell(cells)
    if density == "summation":                 # the engine's m that makes ΣmW = ρ̄
        mass = dispersion.summation_mass(lattice=lattice, h_over_dp=H, rho_ratio=RHO_BAR)
        return x, box, mass, None, mass
    return x, box, RHO_BAR * lat.volume, np.full(len(x), RHO_BAR), None


def supercell_error(lattice, rule, local_R, xsph, density, cells=8):
    """Largest distance of the optimal matching of the particle D's eigenvalues to the
    engine's at the commensurate k, relative to max|λ|, and max|λ| (also recorded by
    ``benchmarks/particle_modes_errors.py``)."""
    x, box, mass, rho, engine_mass = _supercell(lattice, density, cells)
    kw = dict(stress_rule=rule, local_R=local_R, xsph=xsph, density=density)
    lam = np.linalg.eigvals(_D(x, box, mass=mass, rho=rho, stress=S_BAR, **kw))
    bloch = _bloch(lattice, cells, box, rho_ratio=RHO_BAR, mass=engine_mass, stress=S_BAR, **kw)
    assert lam.size == bloch.size == 2 * len(x)
    scale = float(np.max(np.abs(bloch)))
    return _match(lam, bloch) / scale, scale


@pytest.mark.parametrize("lattice,rule,local_R,xsph,density", SUPERCELLS)
def test_solid_supercell_equals_engine_at_every_commensurate_k(lattice, rule, local_R, xsph,
                                                               density):
    err, scale = supercell_error(lattice, rule, local_R, xsph, density)
    assert scale > 0.1                          # the comparison is not one of zeros
    assert err < 1e-12, err


def test_solid_supercell_detects_a_wrong_rule_or_trace_factor():
    """Negative controls: the other rule, the strictly 2D trace factor and a missing
    prestress are each visibly different operators (the test can fail)."""
    x, box, mass, rho, _ = _supercell("square", "continuity")
    lam = np.linalg.eigvals(_D(x, box, mass=mass, rho=rho, stress=S_BAR,
                               stress_rule="principal"))
    scale = np.max(np.abs(lam))
    for wrong in (dict(stress_rule="component", stress=S_BAR),
                  dict(stress_rule="principal", stress=S_BAR, trace_factor=0.5),
                  dict(stress_rule="principal")):
        bloch = _bloch("square", 8, box, rho_ratio=RHO_BAR, **wrong)
        assert _match(lam, bloch) > 1e-5 * scale, wrong


def test_per_particle_stress_equals_one_stress_for_all():
    """The (N, d, d) form of ``stress`` with every S_a = S̄ is the (d, d) form bit for bit,
    and a per-particle prestress alone makes the physics a solid."""
    x, box, mass, rho, _ = _supercell("hexagonal", "continuity", 8)
    one = particle_modes(x, mass=mass, h=H, dp=1.0, box=box, rho=rho, eos="linear", mu=MU,
                         stress=S_BAR, n_modes=None)
    each = particle_modes(x, mass=mass, h=H, dp=1.0, box=box, rho=rho, eos="linear", mu=MU,
                          stress=np.broadcast_to(S_BAR, (len(x), 2, 2)), n_modes=None)
    np.testing.assert_array_equal(one.omega2.values, each.omega2.values)
    assert one.attrs["param_solid"] == 1 and one.attrs["param_mu"] == MU
    alone = particle_modes(x, mass=mass, h=H, dp=1.0, box=box, rho=rho, eos="linear",
                           stress=np.broadcast_to(S_BAR, (len(x), 2, 2)), n_modes=4)
    assert alone.attrs["param_solid"] == 1 and alone.attrs["param_stress_rule"] == "component"


# ------------------------------------------------------------------ disordered configuration
def _disordered_solid(seed=0, cells=8):
    rng = np.random.default_rng(seed)
    x, box = get_lattice("square").supercell(cells)
    N = len(x)
    x = np.mod(x + 0.15 * rng.standard_normal(x.shape), box)
    m = 1.0 + 0.1 * (2 * rng.random(N) - 1)
    rho = 1.0 + 0.04 * (2 * rng.random(N) - 1)
    a = 0.06 * (2 * rng.random((N, 2, 2)) - 1)
    S = 0.5 * (a + np.swapaxes(a, 1, 2))
    return x, box, m, rho, S


def _solver(rule, local_R, xsph, density):
    from simulate.model import Model
    from simulate.terms import (
        XSPH,
        ContinuityDensity,
        EquationOfState,
        SummationDensity,
        VelocityGradient,
    )
    from simulate.terms.elastic import ElasticMomentum, StressRate
    terms = [SummationDensity() if density == "summation" else ContinuityDensity(),
             EquationOfState(eos="linear"), VelocityGradient(),
             StressRate(mu=MU, trace_factor=1 / 3),
             ElasticMomentum(eps=EPS, n=4.0, h_over_dp=H, stress_rule=rule,
                             R_from="local" if local_R else "frozen")]
    if xsph:
        terms.append(XSPH(eps_x=xsph))
    return Model(kernel="cubic_spline", dim=2, terms=tuple(terms))


DISORDERED = [
    # stress_rule, local_R, xsph, density
    ("component", True, 0.0, "continuity"), ("principal", True, 0.0, "continuity"),
    ("component", False, 0.0, "continuity"), ("principal", True, 0.3, "continuity"),
    ("component", True, 0.3, "summation"), ("principal", False, 0.3, "continuity"),
]


def solver_jacobian_errors(rule, local_R, xsph, density):
    """max|D − D_FD|/max|D| of the disordered solid against the solver, that of the other
    rule's D (a negative control) and max|D − Dᵀ|/max|D|; also used by
    ``benchmarks/particle_modes_errors.py`` to record the measured values."""
    from simulate.scenes.lattice_mode import seed_mode
    from simulate.state import State
    x, box, m, rho_s, S = _disordered_solid()
    N, d = x.shape
    model = _solver(rule, local_R, xsph, density)
    fields = {"x": x, "v": np.zeros_like(x), "rho": rho_s, "m": m, "h": np.full(N, H), "S": S}
    ctx0 = _solver(rule, True, xsph, density).rates(State(fields, box=box))   # ρ and P
    rho = np.array(ctx0.rho)
    # summation: the state's ρ field is the summed one (seed_mode weights its velocity
    # gradient with the field, the solver with the summed ρ; they agree only then)
    fields["rho"] = rho
    if not local_R:                            # R frozen at the configuration's own state
        fields.update(P_R=ctx0.aux["P"], rho_R=rho.copy(), S_R=S.copy())
    st = State(fields, box=box)
    sig = S - (rho - 1.0)[:, None, None] * np.eye(d)       # linear EOS: P = ρ − 1
    # every branch of the rule, none within reach of a switch (δ moves σ by ~1e-6)
    probe = np.linalg.eigvalsh(sig) if rule == "principal" else sig.reshape(N, -1)
    assert (probe > 0).any() and (probe < 0).any() and np.min(np.abs(probe)) > 1e-5

    def acc(xi):
        xx, rr, SS = seed_mode(model, st, xi, xsph=xsph, mu=MU, trace_factor=1 / 3,
                               S_bar=S)
        return model.rates(st.replace(x=np.mod(xx, box), rho=rr, S=SS)).rates["v"]

    D_fd = np.empty((N * d, N * d))
    for c in range(N * d):                    # test code: dN columns of a small system
        e = np.zeros(N * d)
        e[c] = DELTA
        D_fd[:, c] = -((acc(e.reshape(N, d)) - acc(-e.reshape(N, d))) / (2 * DELTA)).ravel()
    kw = dict(stress_rule=rule, local_R=local_R, xsph=xsph, density=density)
    state_rho = None if density == "summation" else rho_s
    D = _D(x, box, mass=m, rho=state_rho, stress=S, **kw)
    other = _D(x, box, mass=m, rho=state_rho, stress=S,
               **dict(kw, stress_rule="principal" if rule == "component" else "component"))
    scale = np.max(np.abs(D))
    return (float(np.max(np.abs(D - D_fd)) / scale),
            float(np.max(np.abs(other - D_fd)) / scale),
            float(np.max(np.abs(D - D.T)) / scale))


@pytest.mark.parametrize("rule,local_R,xsph,density", DISORDERED)
def test_disordered_solid_D_equals_solver_jacobian(rule, local_R, xsph, density):
    err, other, asym = solver_jacobian_errors(rule, local_R, xsph, density)
    assert err < FD_TOL, err
    # negative control: the other rule is another operator by far more than the tolerance
    assert other > 100 * FD_TOL, other
    assert asym > 1e-3                          # D far from symmetric: the test sees it


REFERENCE = [("component", True, 0.3), ("principal", True, 0.0), ("principal", False, 0.3)]


def reference_jacobian_error(rule, local_R, xsph):
    """max|D − D_FD|/max|D| against the independent reference SPH (the test below; also
    recorded by ``benchmarks/particle_modes_errors.py``)."""
    import sph_reference_elastic as refel
    x, box, m, rho, S = _disordered_solid(seed=9)
    N, d = x.shape
    sigma = S - (rho - 1.0)[:, None, None] * np.eye(d)
    p = refel.ElasticParams(h=H, dp=1.0, mu=MU, trace_factor=1 / 3, eps=EPS, n=4.0,
                            stress_rule=rule, R_frozen=not local_R, sigma_R=sigma, rho_R=rho,
                            xsph=xsph, eos="linear")

    def acc(xi):
        lin = refel.rates(x, xi, rho, S, m, p, box=box)        # rates at v = ξ̃, linear in ξ̃
        return refel.rates(np.mod(x + lin["x"], box), np.zeros_like(x), rho + lin["rho"],
                           S + lin["S"], m, p, box=box)["v"]

    D_fd = np.empty((N * d, N * d))
    for c in range(N * d):                    # test code: dN columns of a small system
        e = np.zeros(N * d)
        e[c] = DELTA
        D_fd[:, c] = -((acc(e.reshape(N, d)) - acc(-e.reshape(N, d))) / (2 * DELTA)).ravel()
    D = _D(x, box, mass=m, rho=rho, stress=S, stress_rule=rule, local_R=local_R, xsph=xsph)
    return float(np.max(np.abs(D - D_fd)) / np.max(np.abs(D)))


@pytest.mark.parametrize("rule,local_R,xsph", REFERENCE)
def test_disordered_solid_D_equals_reference_sph_jacobian(rule, local_R, xsph):
    """The independent naive elastic SPH of ``tests/sph_reference_elastic.py`` (dense pair
    arrays, its own kernel, EOS, rules, stress rate and XSPH; uniform h): the linear
    system from rest seeded from its own rates at v = ξ̃ (x-rate, ρ-rate and S-rate are
    linear in v), its acceleration differentiated by central differences in ξ̃, equals D
    to 1e-6 relative."""
    err = reference_jacobian_error(rule, local_R, xsph)
    assert err < FD_TOL, err


def test_solid_sparse_and_dense_solves_agree():
    """A 12×12 disordered solid in tension (ρ < ρ₀, random S): the sparse solve's fastest
    20 modes are the dense solve's (non-symmetric D; the state has an unstable complex
    pair of positive real part, which the smallest-real-part Arnoldi solve alone misses)."""
    x, box, m, rho, S = _disordered_solid(seed=4, cells=12)
    rho = rho - 0.03
    kw = dict(mass=m, h=H, dp=1.0, box=box, rho=rho, stress=S, eos="linear", mu=MU, eps=0.2,
              stress_rule="principal")
    dense = particle_modes(x, n_modes=None, **kw)
    sparse = particle_modes(x, n_modes=20, **kw)
    assert float(dense.growth[0]) > 0.05                  # an unstable state
    # a flutter pair (Re λ > 0, growing) among the fastest 20: beyond the smallest-real-
    # part Arnoldi set, found by the first-order system's rightmost eigenvalues
    w = dense.omega2.values[:20]
    assert np.any((w.real > 0) & (np.abs(w.imag) > 1e-3))
    assert_sparse_matches_dense(sparse, dense)   # growth, ω², the same displacements


def seeded_growth():
    """(measured, predicted) growth of the fastest mode of the sparse-dense test's
    disordered solid (12×12, ρ_a ≈ 0.97ρ₀, random S, principal rule, R local), seeded at
    1e-8 Δp as the linear system from rest (``seed_mode``: x, ρ and S from the solver's own
    sums) into the solver with the state's background acceleration held
    (``HeldForce``: the frozen state made an exact equilibrium, D unchanged); leapfrog at
    dt = 0.05, the rate fitted to ln‖x − x₀‖ from e⁴ to e¹⁰.  Also recorded by
    ``benchmarks/particle_modes_errors.py``."""
    from simulate.model import Model
    from simulate.scenes.lattice_mode import seed_mode
    from simulate.solver import integrate
    from simulate.state import State
    from simulate.terms import ContinuityDensity, EquationOfState, HeldForce, VelocityGradient
    from simulate.terms.elastic import ElasticMomentum, StressRate
    x, box, m, rho, S = _disordered_solid(seed=4, cells=12)
    rho = rho - 0.03
    N = len(x)
    ds = particle_modes(x, mass=m, h=H, dp=1.0, box=box, rho=rho, stress=S, eos="linear",
                        mu=MU, eps=0.2, stress_rule="principal", n_modes=4)
    sigma = float(ds.growth[0])
    assert abs(float(ds.omega2[0].imag)) == 0 and sigma > 0.2
    model = Model(kernel="cubic_spline", dim=2, terms=(
        ContinuityDensity(), EquationOfState(eos="linear"), VelocityGradient(),
        StressRate(mu=MU, trace_factor=1 / 3),
        ElasticMomentum(eps=0.2, n=4.0, h_over_dp=H, stress_rule="principal"), HeldForce()))
    st = State({"x": x, "v": np.zeros_like(x), "rho": rho, "m": m, "h": np.full(N, H),
                "S": S, "a_held": np.zeros_like(x)}, box=box)
    st = st.replace(a_held=-model.rates(st).rates["v"])
    assert np.max(np.abs(model.rates(st).rates["v"])) < 1e-14         # an equilibrium
    xx, rr, SS = seed_mode(model, st, 1e-8 * ds.displacement[0].values, mu=MU,
                           trace_factor=1 / 3, S_bar=S)
    T = 10 / sigma
    run = integrate(model, st.replace(x=np.mod(xx, box), rho=rr, S=SS), dt=0.05, t_end=T,
                    snapshot_times=np.linspace(0, T, 41), progress=False)
    dx = run.x.values - x[None]
    dx -= box * np.round(dx / box)
    amp = np.sqrt(np.sum(dx**2, axis=(1, 2)))
    t = run.time.values
    sel = t * sigma >= 4
    return float(np.polyfit(t[sel], np.log(amp[sel]), 1)[0]), sigma


def test_seeded_fastest_solid_mode_grows_at_the_predicted_rate():
    """The disordered solid's fastest mode grows in the solver at the predicted Im √ω²
    within 2 % (frozen state held; ``seeded_growth``)."""
    rate, sigma = seeded_growth()
    assert abs(rate / sigma - 1) < 0.02, (rate, sigma)


@pytest.mark.parametrize("bad,match", [
    (dict(stress=np.zeros((5, 2, 2))), "stress has shape"),
    (dict(stress=np.array([[0.0, 1.0], [0.5, 0.0]])), "symmetric"),
    (dict(stress_nan=True), r"stress\[3\].*not finite"),
    (dict(rho=None), "needs rho"),
    (dict(stress_twice=True), "stress is given twice"),
])
def test_solid_bad_input_is_one_line(bad, match):
    x, box, mass, rho, _ = _supercell("square", "continuity", 6)
    kw = dict(mass=mass, h=H, dp=1.0, box=box, rho=rho, mu=MU, n_modes=4)
    if bad.pop("stress_nan", False):
        S = np.zeros((len(x), 2, 2))
        S[3, 0, 0] = np.nan
        bad["stress"] = S
    if bad.pop("stress_twice", False):
        bad = dict(physics=dispersion.Physics(mu=MU, stress=S_BAR),
                   stress=np.broadcast_to(S_BAR, (len(x), 2, 2)))
        kw.pop("mu")
    kw.update(bad)
    with pytest.raises(ValueError, match=match) as e:
        particle_modes(x, **kw)
    assert "\n" not in str(e.value)
