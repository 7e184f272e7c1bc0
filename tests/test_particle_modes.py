"""The particle operator D of any configuration is the solver's linearisation.

* perfect lattice supercells (square, hexagonal; tension and compression; R local and
  frozen; summation and continuity density; XSPH): the dN eigenvalues of the particle D
  equal, as multisets (optimal one-to-one matching), the d eigenvalues of the engine's
  D(k) at each of the N commensurate k of the box, to 1e-12 relative;
* a disordered configuration (positions jittered by 0.15 Δp, masses and h varying by
  ±10 %, densities on both sides of ρ₀ so that every branch of the R rule occurs): D
  equals the central finite-difference Jacobian −∂a/∂ξ of the solver's own acceleration
  (``simulate.model.Model`` with the scene terms; XSPH and the continuity density through
  the solver's own x and ρ rates, which are linear in v) to 1e-6 relative to max|D|, and
  of the independent reference SPH (``tests/sph_reference_hmodes.py``);
* the sparse (Arnoldi) solve finds the same fastest 20 modes as the dense solve.
"""
import numpy as np
import pytest
import sph_reference_hmodes as ref
from mode_checks import assert_sparse_matches_dense
from scipy.optimize import linear_sum_assignment

import dispersion
from dispersion.lattices import get_lattice
from dispersion.particle_modes import particle_modes
from dispersion.particles import configuration, particle_dynamical_matrix, particle_physics

H, EPS, GAMMA = 1.3, 0.3, 7.0
DELTA = 1e-6
FD_TOL = 1e-6


def _D(x, box, *, mass, h, rho=None, **phys):
    ph = particle_physics(gamma=GAMMA, **phys)
    cf = configuration(x, mass=mass, h=h, dp=1.0, box=box, rho=rho, kernel=ph.kernel,
                       density=ph.density_rule)
    return particle_dynamical_matrix(cf, ph)[0].toarray()


def _match(a, b):
    """Largest distance of the optimal one-to-one matching of two multisets."""
    c = np.abs(a[:, None] - b[None, :])
    r, k = linear_sum_assignment(c)
    return float(c[r, k].max())


def _bloch(lattice, cells, box, **kw):
    """The d eigenvalues of the engine's D(k) at each of the N box harmonics (distinct
    modulo the lattice's reciprocal lattice for these supercells)."""
    out = []
    for a in range(cells):
        for b in range(cells):
            kv = 2 * np.pi * np.array([a / box[0], b / box[1]])
            Dk = dispersion.dynamical_matrix(
                float(np.linalg.norm(kv)), direction=float(np.arctan2(kv[1], kv[0])),
                lattice=lattice, h_over_dp=H, eps=EPS, gamma=GAMMA, **kw).values
            out.extend(np.linalg.eigvals(np.squeeze(Dk)))
    return np.array(out)


SUPERCELLS = [
    # lattice, ρ̄, local_R, density, xsph
    ("square", 0.95, True, "summation", 0.0), ("square", 0.95, False, "summation", 0.0),
    ("square", 1.02, True, "summation", 0.0), ("square", 0.95, True, "summation", 0.3),
    ("square", 0.95, True, "continuity", 0.3),
    ("hexagonal", 0.95, True, "summation", 0.0), ("hexagonal", 0.95, False, "summation", 0.0),
    ("hexagonal", 1.02, True, "summation", 0.0), ("hexagonal", 0.95, True, "continuity", 0.0),
]


@pytest.mark.parametrize("lattice,rho_ratio,local_R,density,xsph", SUPERCELLS)
def test_supercell_equals_engine_at_every_commensurate_k(lattice, rho_ratio, local_R, density,
                                                         xsph):
    cells = 8
    lat = get_lattice(lattice)
    x, box = lat.supercell(cells)
    if density == "summation":                 # the engine's m that makes ΣmW = ρ̄
        mass = dispersion.summation_mass(lattice=lattice, h_over_dp=H, rho_ratio=rho_ratio)
        rho, engine_mass = None, mass
    else:                                      # the engine's default m = ρ̄V, ρ the state
        mass, rho, engine_mass = rho_ratio * lat.volume, np.full(len(x), rho_ratio), None
    D = _D(x, box, mass=mass, h=H, rho=rho, eps=EPS, local_R=local_R, density=density,
           xsph=xsph)
    lam = np.linalg.eigvals(D)
    bloch = _bloch(lattice, cells, box, local_R=local_R, rho_ratio=rho_ratio,
                   mass=engine_mass, density=density, xsph=xsph)
    assert lam.size == bloch.size == 2 * len(x)
    assert _match(lam, bloch) < 1e-12 * np.max(np.abs(bloch))
    assert np.max(np.abs(lam)) > 0.1           # the comparison is not one of zeros
    if lattice == "square" and rho_ratio < 1:  # the square lattice in tension: unstable
        assert np.min(lam.real) < -1e-3


def test_supercell_detects_a_wrong_mass():
    """Negative control: the engine's default m = ρ̄V with summation density disagrees."""
    x, box = get_lattice("square").supercell(8)
    mass = dispersion.summation_mass(lattice="square", h_over_dp=H, rho_ratio=0.95)
    lam = np.linalg.eigvals(_D(x, box, mass=mass, h=H, eps=EPS))
    wrong = _bloch("square", 8, box, local_R=True, rho_ratio=0.95)
    assert _match(lam, wrong) > 1e-4 * np.max(np.abs(wrong))


# ------------------------------------------------------------------ disordered configuration
def _disordered(rho_target, seed=0, cells=8, vary=True):
    rng = np.random.default_rng(seed)
    x, box = get_lattice("square").supercell(cells)
    N = len(x)
    x = np.mod(x + 0.15 * rng.standard_normal(x.shape), box)
    m = rho_target * (1 + (0.1 * (2 * rng.random(N) - 1) if vary else 0.0))
    h = H * (1 + (0.1 * (2 * rng.random(N) - 1) if vary else 0.0))
    rho = rho_target * (1 + 0.04 * (2 * rng.random(N) - 1))
    return x, box, m, h, rho


def _solver(density, xsph):
    from simulate.model import Model
    from simulate.terms import XSPH, ContinuityDensity, EquationOfState, Momentum, SummationDensity
    terms = [SummationDensity() if density == "summation" else ContinuityDensity(),
             EquationOfState(eos="tait", gamma=GAMMA),
             Momentum(eps=EPS, n=4.0, dp_follows_h=False, dp=1.0, R_from="local")]
    if xsph:
        terms.append(XSPH(eps_x=xsph))
    return Model(kernel="cubic_spline", dim=2, terms=tuple(terms))


def _fd_columns(fun, x0, delta=DELTA):
    """Central differences of fun (→ (N, d)) in each coordinate of x0 (N, d): (dN, dN)."""
    N, d = x0.shape
    J = np.empty((N * d, N * d))
    for c in range(N * d):                    # test code: dN columns of a small system
        e = np.zeros(N * d)
        e[c] = delta
        J[:, c] = ((fun(x0 + e.reshape(N, d)) - fun(x0 - e.reshape(N, d))) / (2 * delta)).ravel()
    return J


def _fd_rho_columns(model, st, rho_s):
    """∂a/∂ρ_b of the solver by central differences (step DELTA), (N·d, N)."""
    N = rho_s.size
    cols = []
    for b in range(N):
        e = np.zeros(N)
        e[b] = DELTA
        cols.append(((model.rates(st.replace(rho=rho_s + e)).rates["v"]
                      - model.rates(st.replace(rho=rho_s - e)).rates["v"]) / (2 * DELTA)).ravel())
    return np.stack(cols, axis=1)


def _linear_columns(fun, N, d):
    """Columns of a map linear in v (N, d), e.g. the solver's ρ and x rates."""
    out = []
    for c in range(N * d):
        v = np.zeros(N * d)
        v[c] = 1.0
        out.append(np.ravel(fun(v.reshape(N, d))))
    return np.array(out).T


@pytest.mark.parametrize("density,xsph", [("summation", 0.0), ("summation", 0.3),
                                          ("continuity", 0.0), ("continuity", 0.3)])
def test_disordered_D_equals_solver_jacobian(density, xsph):
    from simulate.state import State
    x, box, m, h, rho_s = _disordered(1.0)
    N, d = x.shape
    model = _solver(density, xsph)
    st = State({"x": x, "v": np.zeros_like(x), "rho": rho_s, "m": m, "h": h}, box=box)
    rates = model.rates(st)
    P = rates.aux["P"]
    # every branch of the R rule, none within reach of a sign change (δ moves P by ~1e-6)
    assert (P > 0).any() and (P < 0).any() and np.min(np.abs(P)) > 1e-5
    acc = lambda xx: model.rates(st.replace(x=np.mod(xx, box))).rates["v"]   # noqa: E731
    Jx = _fd_columns(acc, x)
    Mx = _linear_columns(lambda v: model.rates(st.replace(v=v)).rates["x"], N, d)
    if density == "summation":
        D_fd = -Jx @ Mx
        D = _D(x, box, mass=m, h=h, eps=EPS, density="summation", xsph=xsph)
    else:
        C = _linear_columns(lambda v: model.rates(st.replace(v=v)).rates["rho"], N, d)
        Jr = _fd_rho_columns(model, st, rho_s)
        D_fd = -(Jx @ Mx + Jr @ C)
        D = _D(x, box, mass=m, h=h, rho=rho_s, eps=EPS, density="continuity", xsph=xsph)
    scale = np.max(np.abs(D))
    assert np.max(np.abs(D - D_fd)) / scale < FD_TOL
    # negative control: R frozen is a different operator, by far more than the tolerance
    D_frozen = _D(x, box, mass=m, h=h, rho=None if density == "summation" else rho_s,
                  eps=EPS, density=density, xsph=xsph, local_R=False)
    assert np.max(np.abs(D_frozen - D_fd)) / scale > 100 * FD_TOL


@pytest.mark.parametrize("density", ["summation", "continuity"])
def test_disordered_D_equals_reference_sph_jacobian(density):
    """The independent reference SPH (dense pair arrays, its own kernel, EOS and R rule;
    uniform m and h, as it is written)."""
    x, box, _, _, rho_s = _disordered(0.97, seed=3, vary=False)
    N, d = x.shape
    m = 0.97
    kw = dict(m=m, box=box, h_mode="fixed", h_fixed=H, density=density, dp_follows_h=False,
              dp_f=1.0, eps=EPS, n=4.0, eos="tait", gamma=GAMMA, positive_term=True)
    if density == "summation":
        D_fd = -_fd_columns(lambda xx: ref.rates(xx, rho_s, **kw)[0], x)
        D = _D(x, box, mass=m, h=H, eps=EPS)
    else:
        # δρ of (3.2) about the state at rest, from the reference's own continuity rate
        hh = np.full(N, H)
        C = _linear_columns(lambda v: ref.continuity_rate(x, v, hh, m=m, box=box), N, d)
        Jx = _fd_columns(lambda xx: ref.rates(xx, rho_s, **kw)[0], x)
        Jr = np.empty((N * d, N))
        for b in range(N):
            e = np.zeros(N)
            e[b] = DELTA
            Jr[:, b] = ((ref.rates(x, rho_s + e, **kw)[0] - ref.rates(x, rho_s - e, **kw)[0])
                        / (2 * DELTA)).ravel()
        D_fd = -(Jx + Jr @ C)
        D = _D(x, box, mass=m, h=H, rho=rho_s, eps=EPS, density="continuity")
    assert np.max(np.abs(D - D_fd)) / np.max(np.abs(D)) < FD_TOL


def test_sparse_and_dense_solves_agree_on_the_fastest_20():
    x, box, m, h, _ = _disordered(0.95, seed=5, cells=12)
    kw = dict(mass=m, h=h, dp=1.0, box=box, eps=0.2)
    dense = particle_modes(x, n_modes=None, **kw)
    sparse = particle_modes(x, n_modes=20, **kw)
    assert float(dense.growth[0]) > 0.05                  # an unstable state
    assert_sparse_matches_dense(sparse, dense)   # growth, ω², the same displacements


def test_mode_measures_of_a_plane_wave():
    """On the square supercell the fastest mode is a Bloch wave: participation 1/2 … 1
    (a standing wave cos² averages to 1/2), its wavelength a box harmonic."""
    x, box = get_lattice("square").supercell(12)
    mass = dispersion.summation_mass(lattice="square", h_over_dp=H, rho_ratio=0.95)
    ds = particle_modes(x, mass=mass, h=H, dp=1.0, box=box, eps=0.0, n_modes=4)
    p = float(ds.participation[0])
    assert 0.45 < p <= 1.0 + 1e-12
    harmonics = 12 / np.sqrt(np.add.outer(np.arange(7) ** 2, np.arange(7) ** 2)[1:].ravel())
    assert np.min(np.abs(harmonics - float(ds.wavelength[0]))) < 1e-9


@pytest.mark.parametrize("bad,match", [
    (dict(mass=np.ones(3)), "mass has shape"),
    (dict(h=0.0), "h.* must be > 0"),
    (dict(box=[4.0, 4.0]), "box=.*twice the kernel support"),
    (dict(x_nan=True), "not finite"),
    (dict(overlap=True), "overlap"),
    (dict(density="continuity"), "needs rho"),
    (dict(positive_term="no"), "positive_term must be True or False"),
    (dict(mu=0.2), "needs rho"),             # a solid: continuity density, ρ the state
])
def test_bad_input_is_one_line(bad, match):
    x, box = get_lattice("square").supercell(6)
    kw = dict(mass=1.0, h=H, dp=1.0, box=box)
    if bad.pop("x_nan", False):
        x = x.copy()
        x[3, 1] = np.nan
    if bad.pop("overlap", False):
        x = x.copy()
        x[5] = x[4]
    kw.update(bad)
    with pytest.raises(ValueError, match=match) as e:
        particle_modes(x, **kw)
    assert "\n" not in str(e.value)


@pytest.mark.slow
def test_seeded_fastest_mode_grows_at_the_predicted_rate():
    """A disordered tension state (square lattice jittered by 0.15 Δp, ρ̄ = 0.95ρ₀,
    summation density, ε = 0.2) made an exact equilibrium by holding its own background
    acceleration (HeldForce, a_held = −a(x₀): the frozen state, D unchanged): the fastest
    mode seeded at 1e-8 Δp grows in the solver at Im√ω² within 2 % (fitted from e^4 to
    e^10 of growth; leapfrog at dt = 0.05 h/c₀).  Without the held force the background
    acceleration (max 0.09 c₀²/Δp) moves the state during the growth and the frozen-state
    rate no longer holds (docs/particle_modes.md)."""
    from simulate.model import Model
    from simulate.solver import integrate
    from simulate.state import State
    from simulate.terms import EquationOfState, HeldForce, Momentum, SummationDensity
    rng = np.random.default_rng(2)
    x, box = get_lattice("square").supercell(12)
    N = len(x)
    x = np.mod(x + 0.15 * rng.standard_normal(x.shape), box)
    m = dispersion.summation_mass(lattice="square", h_over_dp=H, rho_ratio=0.95)
    ds = particle_modes(x, mass=m, h=H, dp=1.0, box=box, eps=0.2, n_modes=4)
    assert abs(float(ds.omega2[0].imag)) == 0 and float(ds.growth[0]) > 0.3
    sigma = float(ds.growth[0])
    model = Model(kernel="cubic_spline", dim=2, terms=(
        SummationDensity(), EquationOfState(eos="tait", gamma=GAMMA),
        Momentum(eps=0.2, n=4.0, dp_follows_h=False, dp=1.0), HeldForce()))
    st = State({"x": x, "v": np.zeros_like(x), "rho": np.full(N, 0.95), "m": np.full(N, m),
                "h": np.full(N, H), "a_held": np.zeros_like(x)}, box=box)
    st = st.replace(a_held=-model.rates(st).rates["v"])
    assert np.max(np.abs(model.rates(st).rates["v"])) < 1e-14        # an equilibrium
    T = 10 / sigma
    times = np.linspace(0, T, 41)
    run = integrate(model, st.replace(x=np.mod(x + 1e-8 * ds.displacement[0].values, box)),
                    dt=0.05, t_end=T, snapshot_times=times, progress=False)
    dx = run.x.values - x[None]
    dx -= box * np.round(dx / box)
    amp = np.sqrt(np.sum(dx**2, axis=(1, 2)))
    t = run.time.values
    sel = t * sigma >= 4
    rate = np.polyfit(t[sel], np.log(amp[sel]), 1)[0]
    assert abs(rate / sigma - 1) < 0.02, (rate, sigma)


def test_physics_object_and_keywords_give_the_same_modes():
    """particle_modes takes the one physics description (dispersion.Physics) like omega2:
    the Physics form equals the keyword form bit for bit, and a keyword that contradicts
    the Physics is refused by name."""
    from dispersion.lattices import get_lattice

    xs, box = get_lattice("hexagonal").supercell(8)
    kw = dict(mass=0.9, h=1.3, dp=1.0, box=box, n_modes=None)
    by_kw = dispersion.particle_modes(xs, kernel="wendland_c2", eps=0.3, n=2, xsph=0.2, **kw)
    p = dispersion.Physics(kernel="wendland_c2", eps=0.3, n=2, xsph=0.2)
    by_obj = dispersion.particle_modes(xs, physics=p, **kw)
    np.testing.assert_array_equal(by_kw.omega2.values, by_obj.omega2.values)
    assert by_kw.attrs["param_kernel"] == "wendland_c2"
    with pytest.raises(ValueError, match="eps=0.1 conflicts with physics.eps=0.3"):
        dispersion.particle_modes(xs, physics=p, eps=0.1, **kw)
    with pytest.raises(ValueError, match="h_mode='grad_h'"):
        dispersion.particle_modes(xs, physics=dispersion.Physics(h_mode="grad_h"), **kw)


# ------------------------------------------------------------------ h following the density
VARIABLE = [
    # lattice, ρ̄, local_R, xsph, dp_follows_h, eos
    ("square", 0.9, True, 0.0, True, "tait"), ("square", 0.9, False, 0.0, True, "tait"),
    ("square", 0.95, True, 0.3, True, "tait"), ("square", 0.9, True, 0.0, False, "tait"),
    ("hexagonal", 0.9, True, 0.0, True, "tait"), ("hexagonal", 1.02, True, 0.0, True, "linear"),
]


def variable_supercell_error(lattice, rho_ratio, local_R, xsph, follows, eos, cells=8):
    """(matching error, the fixed-h operator's, max|λ|), errors relative to max|λ|; also
    recorded by ``benchmarks/particle_modes_errors.py``."""
    lat = get_lattice(lattice)
    x, box = lat.supercell(cells)
    kw = dict(h_mode="variable", density="continuity", local_R=local_R, xsph=xsph,
              dp_follows_h=follows, eos=eos)
    rho = np.full(len(x), rho_ratio)
    lam = np.linalg.eigvals(_D(x, box, mass=rho_ratio * lat.volume, h=H, rho=rho, eps=EPS,
                               **kw))
    bloch = _bloch(lattice, cells, box, rho_ratio=rho_ratio, **kw)
    scale = float(np.max(np.abs(bloch)))
    fixed = np.linalg.eigvals(_D(x, box, mass=rho_ratio * lat.volume, h=H, rho=rho, eps=EPS,
                                 **dict(kw, h_mode="fixed")))
    return _match(lam, bloch) / scale, _match(fixed, bloch) / scale, scale


@pytest.mark.parametrize("lattice,rho_ratio,local_R,xsph,follows,eos", VARIABLE)
def test_variable_h_supercell_equals_engine(lattice, rho_ratio, local_R, xsph, follows, eos):
    """h_a = η(m/ρ_a)^{1/d} with continuity density: the supercell's eigenvalues are the
    engine's ``h_mode="variable"`` D(k) at every commensurate k (m = ρ̄V, ρ the state), to
    1e-12 relative; the fixed-h operator misses them by > 1e-3 (the δh term matters)."""
    err, fixed, scale = variable_supercell_error(lattice, rho_ratio, local_R, xsph, follows,
                                                 eos)
    assert scale > 0.1 and err < 1e-12 and fixed > 1e-3, (err, fixed)


def variable_solver_errors(follows):
    """max|D − D_FD|/max|D| of a disordered variable-h state against the solver, and that
    of the fixed-h operator (negative control); also recorded by
    ``benchmarks/particle_modes_errors.py``."""
    from simulate.model import Model
    from simulate.smoothing import VariableH
    from simulate.state import State
    from simulate.terms import ContinuityDensity, EquationOfState, Momentum
    x, box, m, _, rho_s = _disordered(1.0, seed=7)
    N, d = x.shape
    if follows:
        m = rho_s.copy()                         # m/ρ = 1: h_a = η for every particle
    eta = H
    h = eta * (m / rho_s) ** (1 / d)
    mom = Momentum(eps=EPS, n=4.0, dp_follows_h=True, h_over_dp=H) if follows else \
        Momentum(eps=EPS, n=4.0, dp_follows_h=False, dp=1.0)
    model = Model(kernel="cubic_spline", dim=2, smoothing=VariableH(eta),
                  terms=(ContinuityDensity(), EquationOfState(eos="tait", gamma=GAMMA), mom))
    st = State({"x": x, "v": np.zeros_like(x), "rho": rho_s, "m": m, "h": h}, box=box)
    P = model.rates(st).aux["P"]
    assert (P > 0).any() and (P < 0).any() and np.min(np.abs(P)) > 1e-5
    Jx = _fd_columns(lambda xx: model.rates(st.replace(x=np.mod(xx, box))).rates["v"], x)
    C = _linear_columns(lambda v: model.rates(st.replace(v=v)).rates["rho"], N, d)
    Jr = _fd_rho_columns(model, st, rho_s)
    D_fd = -(Jx + Jr @ C)
    kw = dict(mass=m, h=h, rho=rho_s, eps=EPS, density="continuity", dp_follows_h=follows)
    D = _D(x, box, h_mode="variable", **kw)
    D_fixed = _D(x, box, h_mode="fixed", **kw)
    scale = np.max(np.abs(D))
    return (float(np.max(np.abs(D - D_fd)) / scale),
            float(np.max(np.abs(D_fixed - D_fd)) / scale))


@pytest.mark.parametrize("follows", [False, True])
def test_variable_h_disordered_D_equals_solver_jacobian(follows):
    """A jittered state with ρ_a on both sides of ρ₀ and h_a = η(m_a/ρ_a)^{1/d}: D equals
    the FD Jacobian of the solver with :class:`simulate.smoothing.VariableH` (continuity,
    h from the state's ρ in every evaluation) to 1e-6 relative.  Δp of f fixed: masses
    ±10 %, so h varies per particle; Δp following h: m_a ∝ ρ_a so that every h_a is equal
    (the solver's Δp_ab = h_ab/h_over_dp is then the operator's ``dp``)."""
    err, fixed = variable_solver_errors(follows)
    assert err < FD_TOL, err
    assert fixed > 100 * FD_TOL, fixed                   # negative control: h held fixed
