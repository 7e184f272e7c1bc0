"""Physics of the elastic terms (4.6)–(4.13) and of the ``rings`` scene.

* the compiled elastic rates equal the independent naive oracle
  ``tests/sph_reference_elastic.py`` (all pairs, numpy) at identical perturbed states,
  to 1e-12 of each rate's scale, for both artificial-stress rules, with viscosity and
  XSPH (and the compiled rule = ``dispersion.artificial_stress`` to round-off);
* objectivity of the Jaumann rate: a uniformly translating ring keeps S = 0 exactly; a
  rigidly rotating ring (prescribed motion) has no SPH strain rate where its kernel
  support is complete (to round-off over 200 steps) and there carries a prestress
  S̄ round as R(θ) S̄ Rᵀ(θ), θ = c ω t, c the lattice moment of the SPH gradient
  (computed here independently), to the integrator's O(dt²) (1e-4 relative);
* a block under a uniform velocity gradient (prescribed affine motion) reaches
  σ = −c₀²(ρ − ρ₀) I + 2μ(ε − t_f tr ε I): to 2e-3 relative with the lattice's
  moment c (O(ε) finite-strain terms, ε = 1e-3), to 1 % against the continuum (c − 1 =
  0.67 % at h = 1.5Δp);
* the rings conserve linear momentum to round-off; angular momentum is conserved to
  round-off by the fluid limit (μ = 0, ε = 0, no XSPH) only — the stress form (4.11) with an
  anisotropic σ gives non-central pair forces (stated, and measured);
* the energy budget (kinetic + internal + elastic work + viscous heat + artificial-stress
  work) closes at O(dt²): order fitted from three time steps;
* frame invariance: rotating the whole scene by 30° rotates the principal-axis run to
  round-off and not the component-rule run.
"""
import dataclasses

import numpy as np
import pytest
import sph_oracle
import sph_reference_elastic as ref

import simulate
from dispersion.artificial_stress import particle_R_stress
from simulate.model import Model
from simulate.scenes import rings
from simulate.solver import integrate
from simulate.state import State
from simulate.terms import ContinuityDensity, EquationOfState, VelocityGradient
from simulate.terms.elastic import ElasticMomentum, StressRate, particle_stress
from studies.rings import rotation_distance

MU = 0.22


def _built(**kw):
    return rings.build(simulate.make_params(rings, **kw))


def _perturbed(state, seed=0):
    """The rings state with jittered positions, random v, ρ and a random symmetric S."""
    rng = np.random.default_rng(seed)
    n, dp = state.n, float(state.h[0]) / 1.5
    S = 0.02 * rng.normal(size=(n, 2, 2))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    return state.replace(x=state.x + 0.1 * dp * rng.normal(size=(n, 2)),
                         v=state.v + 0.02 * rng.normal(size=(n, 2)),
                         rho=1.0 + 0.02 * rng.normal(size=n), S=S)


@pytest.mark.parametrize("rule,eps,xsph", [("component", 0.3, 0.5), ("principal", 0.3, 0.5),
                                           ("principal", 0.0, 0.0)])
def test_compiled_rates_equal_the_naive_elastic_oracle(rule, eps, xsph):
    b = _built(dp=0.4, eps=eps, stress_rule=rule, xsph=xsph, alpha=1.0, beta=1.0)
    s = _perturbed(b.state)
    ctx = b.model.rates(s)
    p = ref.ElasticParams(h=float(s.h[0]), dp=0.4, mu=MU, eps=eps, n=4.0, stress_rule=rule,
                          xsph=xsph, alpha=1.0, beta=1.0)
    want = ref.rates(s.x, s.v, s.rho, s.S, s.m, p)
    # scale of the acceleration sum's terms: Σ_b m_b |T_ab| |∇W_ab| (its round-off level)
    _, r, W, gW = ref.pairs(s.x, None, p.h)
    sig = s.S - (s.rho - 1.0)[:, None, None] * np.eye(2)
    A = np.linalg.norm(sig / s.rho[:, None, None] ** 2, axis=(1, 2))
    scale_v = float(np.max(np.einsum("b,ab,ab->a", s.m, A[:, None] + A[None, :] + 1.0,
                                     np.linalg.norm(gW, axis=-1))))
    for k in ("x", "v", "rho", "S"):
        scale = scale_v if k == "v" else float(np.max(np.abs(want[k])))
        err = float(np.max(np.abs(ctx.rates[k] - want[k])))
        assert err <= 1e-12 * scale, (k, err / scale)


@pytest.mark.parametrize("rule", ["component", "principal"])
def test_compiled_rule_equals_dispersion_rule(rule):
    rng = np.random.default_rng(3)
    n = 500
    S = rng.normal(size=(n, 2, 2))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    P, rho = rng.normal(size=n), 0.8 + 0.4 * rng.random(n)
    A, B = particle_stress(P, rho, S, 0.25, rule)
    sigma = S - P[:, None, None] * np.eye(2)
    want = particle_R_stress(sigma, rho, 0.25, rule=rule)
    assert np.max(np.abs(B - want)) <= 1e-14 * np.max(np.abs(want))
    assert np.max(np.abs(A - sigma / rho[:, None, None] ** 2)) <= 1e-15 * np.max(np.abs(A))


# ------------------------------------------------------------------------- objectivity
def _ring_model(eps=0.2):
    terms = (ContinuityDensity(), EquationOfState(eos="linear", rho0=1.0, c0=1.0),
             VelocityGradient(), StressRate(mu=MU), ElasticMomentum(eps=eps, h_over_dp=1.5))
    return Model(kernel="cubic_spline", dim=2, terms=terms, skin=0.1)


def _one_ring(dp=0.2):
    """One ring of 10 particles' width (r from 2 to 4 cm at Δp = 0.2 cm)."""
    x = rings.ring_positions(simulate.make_params(rings, dp=dp, r_inner=2.0))
    n = x.shape[0]
    return State({"x": x, "v": np.zeros_like(x), "rho": np.ones(n), "m": np.full(n, dp * dp),
                  "h": np.full(n, 1.5 * dp), "S": np.zeros((n, 2, 2))})


def test_uniform_translation_keeps_S_zero_exactly():
    s = _one_ring()
    s = s.replace(v=np.tile([0.059, -0.03], (s.n, 1)))
    ds = integrate(_ring_model(), s, dt=0.04, t_end=8.0, snapshot_times=[0.0, 8.0],
                   progress=False, integrator="leapfrog")
    assert int(ds.attrs["steps_done"]) == 200
    assert float(np.max(np.abs(ds.S.values))) == 0.0
    assert float(np.max(np.abs(ds.rho.values - 1.0))) == 0.0
    np.testing.assert_allclose(ds.x.values[-1], s.x + 8.0 * s.v, rtol=0, atol=1e-13)


def _lattice_moment(h_over_dp=1.5):
    """c of Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab = c I on the full square lattice (independent
    numpy sum with the oracle's kernel)."""
    o = np.array([(i, j) for i in range(-4, 5) for j in range(-4, 5) if (i, j) != (0, 0)],
                 float)
    r = np.linalg.norm(o, axis=1)
    _, dW = ref.cubic_spline(r, h_over_dp, 2)
    M = np.einsum("bi,bj->ij", o, dW[:, None] * (-o) / r[:, None])
    assert abs(M[0, 1]) < 1e-14 and abs(M[0, 0] - M[1, 1]) < 1e-14
    return float(M[0, 0])


def test_rigid_rotation_carries_the_stress_round():
    """Prescribed rigid rotation x = R(ωt)x₀, v = ω ẑ × x, S₀ = S̄: where the kernel
    support is complete (2.7 ≤ r ≤ 3.3) the SPH strain rate vanishes to round-off and
    S = R(cωt) S̄ R(cωt)ᵀ (Jaumann: the stress turns with the SPH spin cω); midpoint steps,
    relative error O(dt²) ≈ 3e-5 here."""
    s0 = _one_ring()
    model = _ring_model(eps=0.0)
    S_bar = np.array([[0.01, 0.004], [0.004, -0.006]])
    x0 = s0.x
    r0 = np.linalg.norm(x0, axis=1)
    inner = (r0 > 2.7) & (r0 < 3.3)
    omega, dt, steps = 0.02, 0.25, 200                   # 1 rad in all

    def state_at(t, S):
        c, sn = np.cos(omega * t), np.sin(omega * t)
        x = x0 @ np.array([[c, -sn], [sn, c]]).T
        return s0.replace(x=x, v=omega * np.stack([-x[:, 1], x[:, 0]], 1), S=S)

    def rate(t, S):
        ctx = model.rates(state_at(t, S))
        L = ctx.aux["grad_v"]
        sym = 0.5 * (L + np.swapaxes(L, 1, 2))
        return ctx.rates["S"], float(np.max(np.abs(sym[inner])))

    S = np.broadcast_to(S_bar, s0.S.shape).copy()
    worst = 0.0
    for k in range(steps):
        t = k * dt
        k1, e1 = rate(t, S)
        k2, e2 = rate(t + 0.5 * dt, S + 0.5 * dt * k1)
        S = S + dt * k2
        worst = max(worst, e1, e2)
    assert worst <= 1e-14 * omega, worst
    th = _lattice_moment() * omega * steps * dt
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    want = R @ S_bar @ R.T
    err = float(np.max(np.abs(S[inner] - want)))
    # midpoint: relative error ≈ (2ωdt)²/6 × 2ωT = 3e-5 (the rotation of S runs at 2cω)
    assert err <= 1e-4 * np.max(np.abs(S_bar)), err
    # the surface particles (incomplete support) do see a spurious strain rate
    assert float(np.max(np.abs(S[~inner] - want))) > 1e-5


# ------------------------------------------------------------------------- uniform strain
@pytest.mark.parametrize("tf", [1 / 3, 1 / 2])
def test_uniform_strain_gives_hooke_stress_and_the_eos_pressure(tf):
    """Prescribed affine motion x = (I + G t) x₀ of a 24×24 block for t ≤ 1 (strain
    |ε| ~ 1e-3, with rotation): the interior particles (≥ 4Δp from the edge) have
    σ = −c₀²(ρ − 1) I + 2μ c (ε − t_f tr ε I), ρ = 1 − c tr ε, within 2e-3 of |σ|
    (O(ε) finite strain and Jaumann terms; c = 1.0067 the lattice moment), and the
    continuum σ (c = 1) within 1 %."""
    n = 24
    g = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    x0 = g.astype(float)
    N = x0.shape[0]
    G = 1e-3 * np.array([[1.0, 0.6], [-0.2, -0.5]])
    s0 = State({"x": x0, "v": x0 @ G.T, "rho": np.ones(N), "m": np.ones(N),
                "h": np.full(N, 1.5), "S": np.zeros((N, 2, 2))})
    terms = (ContinuityDensity(), EquationOfState(eos="linear", rho0=1.0, c0=1.0),
             VelocityGradient(), StressRate(mu=MU, trace_factor=tf),
             ElasticMomentum(eps=0.0, h_over_dp=1.5))
    model = Model(kernel="cubic_spline", dim=2, terms=terms, skin=0.1)
    inner = np.all((x0 >= 4) & (x0 <= n - 5), axis=1)
    dt, steps = 0.05, 20

    def rates(t, rho, S):
        ctx = model.rates(s0.replace(x=x0 + t * (x0 @ G.T), rho=rho, S=S))
        return ctx.rates["rho"], ctx.rates["S"]

    rho, S = s0.rho.copy(), s0.S.copy()
    for k in range(steps):
        t = k * dt
        a1, b1 = rates(t, rho, S)
        a2, b2 = rates(t + 0.5 * dt, rho + 0.5 * dt * a1, S + 0.5 * dt * b1)
        rho, S = rho + dt * a2, S + dt * b2
    T = steps * dt
    F = np.eye(2) + G * T
    eps = 0.5 * (F + F.T) - np.eye(2)               # small strain, to O(|G T|²)
    sigma = S[inner] - (rho[inner] - 1.0)[:, None, None] * np.eye(2)
    size = float(np.max(np.abs(sigma)))
    for c, tol in ((_lattice_moment(), 2e-3), (1.0, 1e-2)):
        want = (2 * MU * c * (eps - tf * np.trace(eps) * np.eye(2))
                + c * np.trace(eps) * np.eye(2))     # −c₀²(ρ − 1) with ρ = 1 − c tr ε
        err = float(np.max(np.abs(sigma - want)))
        assert err <= tol * size, (c, err / size)
    assert np.max(np.abs(rho[inner] - rho[inner].mean())) < 1e-12     # uniform state


# ------------------------------------------------------------------------- conservation
@pytest.fixture(scope="module")
def short_collision():
    """Both rules, Δp = 0.4 cm, through the impact (t_end = 12)."""
    return {rule: simulate.run("rings", dp=0.4, t_end=12.0, snapshot_every=1.0, eps=0.2,
                               stress_rule=rule, progress=False)
            for rule in ("component", "principal")}


def test_linear_momentum_is_conserved_to_round_off(short_collision):
    for ds in short_collision.values():
        p = ds.momentum.values
        scale = float(np.sum(ds.m.values) * 0.059)              # |p| of one ring
        assert float(np.max(np.abs(p - p[0]))) <= 1e-13 * scale


def _offset_collision(**kw):
    """Δp = 0.4 cm rings with ring 1 shifted by 1.5 cm across the axis (an off-centre
    impact, L_z ≠ 0), through the impact."""
    b = _built(dp=0.4, t_end=12.0, snapshot_every=3.0, **kw)
    x = b.state.x.copy()
    x[b.state.ring == 1, 1] += 1.5
    return integrate(b.model, b.state.replace(x=x), diagnostics=b.diagnostics, progress=False,
                     **b.run)


def test_angular_momentum_exact_only_for_the_fluid_limit():
    """(4.11) with σ = −PI (μ = 0, ε = 0) has central pair forces: L_z to round-off.  With
    S ≠ 0 the pair force m_a m_b (σ_a/ρ_a² + σ_b/ρ_b²)·∇W is not along x_ab and L_z drifts
    (a property of the SPH stress form, which the oracle shares; the head-on collision keeps
    L_z = 0 by its mirror symmetry).  XSPH off: positions moved with the XSPH velocity
    change Σ m x × v too (measured 2e-6 relative here, the solid 2.4e-3)."""
    fluid = _offset_collision(eps=0.0, mu=0.0, xsph=0.0)
    L = fluid.angular_momentum.values
    scale = float(abs(L[0]))
    assert scale > 0.5
    assert float(np.max(np.abs(L - L[0]))) <= 1e-13 * scale
    solid = _offset_collision(eps=0.2, stress_rule="principal").angular_momentum.values
    assert float(np.max(np.abs(solid - solid[0]))) > 1e-6 * scale
    p = fluid.momentum.values
    assert float(np.max(np.abs(p - p[0]))) <= 1e-13 * scale


def test_energy_budget_closes_at_second_order_in_dt():
    """Largest |E_budget − E_budget(0)|/E_kin(0) over a run through the impact for three
    time steps: fitted order 2 ± 0.3."""
    drifts, dts = [], []
    for cfl in (0.3, 0.15, 0.075):
        ds = simulate.run("rings", dp=0.4, t_end=10.0, snapshot_every=5.0, cfl=cfl, eps=0.2,
                          stress_rule="principal", progress=False)
        dts.append(float(ds.attrs["dt"]))
        drifts.append(float(ds.attrs["energy_budget_drift"]))
    order = np.polyfit(np.log(dts), np.log(drifts), 1)[0]
    assert 1.7 <= order <= 2.3, (order, drifts)
    assert drifts[0] < 1e-2


# ------------------------------------------------------------------------- frame invariance
def test_principal_rule_frame_invariant_component_rule_not():
    """The whole scene rotated by 30°: mapped back, the principal-axis run equals the
    unrotated one to round-off (1e-10 Δp); the component rule's differs by > 1e-4 Δp."""
    out = {}
    for rule in ("component", "principal"):
        a, b = (simulate.run("rings", dp=0.4, t_end=10.0, snapshot_every=5.0, eps=0.2,
                             stress_rule=rule, rotate=rot, progress=False) for rot in (0.0, 30.0))
        _, dx, dS = rotation_distance(b, a)
        out[rule] = (float(dx[-1]), float(dS[-1]))
    assert out["principal"][0] < 1e-10 and out["principal"][1] < 1e-12, out
    assert out["component"][0] > 1e-4 and out["component"][1] > 1e-6, out


def test_sph_oracle_elastic_forms_are_the_dispersion_rule():
    """tests/sph_oracle.py's elastic forms (used by test_simulate_compiled) = the rules."""
    rng = np.random.default_rng(1)
    S = rng.normal(size=(50, 2, 2))
    S = S + np.swapaxes(S, 1, 2)
    P, rho = rng.normal(size=50), 1 + 0.1 * rng.random(50)
    for rule in ("component", "principal"):
        A, B = sph_oracle.particle_stress(P, rho, S, 0.2, rule)
        A2, B2 = particle_stress(P, rho, S, 0.2, rule)
        assert np.allclose(A, A2, rtol=1e-14, atol=0) and np.allclose(B, B2, rtol=1e-13,
                                                                       atol=1e-16)
    assert dataclasses.is_dataclass(ref.ElasticParams)


# ------------------------------------------------------------ a run that ends too early
def test_short_run_reports_no_rebound(short_collision):
    """Through the impact but not past it: the rings are still approaching or in contact
    (relative axial velocity ≤ 0), so the rebound diagnostics are NaN and flagged "not
    reached" — never t_end or a negative rebound speed — and the claim checks say so."""
    from studies.rings import NOT_REACHED, claims, stops_fracturing, summarise

    for rule, ds in short_collision.items():
        v = ds.com_v_axial.values
        assert v[-1, 1] - v[-1, 0] <= 0, rule              # physics: not separating yet
        a = ds.attrs
        assert a["rebound_reached"] == 0 and "not reached" in a["rebound_status"]
        assert np.isnan(a["restitution"]) and np.isnan(a["rebound_speed"]).all()
        if a["max_compression_reached"] == 0:
            assert np.isnan(a["t_max_compression"])
        else:
            assert a["t_max_compression"] < float(ds.step_time.values[-1])
        row = dict(summarise(ds), eps=0.2, stress_rule=rule, xsph=0.5, rotate=0.0,
                   wall_time=0.0)
        line = next(x for x in claims([row]) if "bounces without fracture" in x)
        assert line.endswith(NOT_REACHED) or line.endswith("NO (fractured)"), line
        # the fracture claims and the sweep's ε are undecided while a run is whole and the
        # rings have not separated, never "NO" (they may still break)
        whole = dict(row, fragments_max=1, fragments_end=1)
        rows = [dict(whole, eps=0.0), whole, dict(whole, xsph=0.0)]
        lines = claims(rows)
        assert next(x for x in lines if "eps=0 fractures" in x).endswith(NOT_REACHED)
        assert next(x for x in lines if "XSPH needed" in x).endswith(NOT_REACHED)
        assert np.isnan(stops_fracturing([whole], rule))
        sep = dict(whole, rebound_reached=1)
        assert claims([dict(sep, eps=0.0)])[0].endswith("-> NO")
        assert stops_fracturing([sep], rule) == 0.2


@pytest.mark.slow
def test_long_coarse_run_rebounds():
    """Past the rebound (t_end = 100 cm/c₀ at Δp = 0.4 cm): the rings move apart, the
    restitution is in (0, 1] (viscosity only removes energy) and the maximum compression
    lies inside the run."""
    ds = simulate.run("rings", dp=0.4, t_end=100.0, snapshot_every=10.0, eps=0.2,
                      stress_rule="principal", progress=False)
    a = ds.attrs
    assert a["rebound_reached"] == 1 and a["rebound_status"] == "reached"
    assert 0 < a["restitution"] <= 1 and (np.asarray(a["rebound_speed"]) > 0).all()
    assert a["t_impact"] < a["t_max_compression"] < 100.0


def test_resolution_case_set_and_its_table():
    """--cases resolution: ε 0.1, 0.15, 0.2 (principal, XSPH 0.5) at each Δp; the table
    says 'whole' only for a run that reached separation, and from which ε on it holds."""
    from studies.rings import jobs, main, resolution_lines
    js = jobs(cases="resolution", dp=[0.4, 0.2])
    assert [j["params"]["dp"] for j in js] == [0.4] * 3 + [0.2] * 3
    assert {j["params"]["eps"] for j in js} == {0.1, 0.15, 0.2}
    assert len({j["file"] for j in js}) == 6
    with pytest.raises(ValueError, match="resolution only"):
        jobs(cases="key", dp=[0.4, 0.2])
    row = dict(stress_rule="principal", xsph=0.5, rotate=0.0, n_particles=288,
               fragments_end=1, t_fracture_start=np.nan, t_fracture_end=np.nan,
               t_contact_end=60.0, restitution=0.4, rebound_reached=1)
    rows = [dict(row, dp=0.4, eps=0.1, fragments_max=3, t_fracture_start=40.0,
                 t_fracture_end=50.0),
            dict(row, dp=0.4, eps=0.15, fragments_max=1),
            dict(row, dp=0.4, eps=0.2, fragments_max=1),
            dict(row, dp=0.2, eps=0.1, fragments_max=1, rebound_reached=0)]
    text = "\n".join(resolution_lines(rows))
    assert "dp = 0.4 cm: whole from eps = 0.15" in text
    assert "not reached" in text and "fractures" in text
    with pytest.raises(SystemExit) as exc:
        main(["--cases", "resolution", "--dp", "0.1,-1", "--quiet"])
    assert exc.value.code == 2
    # --eps: other ε at each Δp (the resolution set), refused with the key set
    js = jobs(cases="resolution", dp=[0.2], eps=[0.3, 0.4])
    assert [j["params"]["eps"] for j in js] == [0.3, 0.4]
    assert [j["case"] for j in js] == ["eps0.3_principal_xsph0.5_dp0.2",
                                       "eps0.4_principal_xsph0.5_dp0.2"]
    for argv in (["--cases", "key", "--eps", "0.3"], ["--eps", "-0.1"], ["--eps", "x"]):
        with pytest.raises(SystemExit) as exc:
            main(argv + ["--quiet"])
        assert exc.value.code == 2, argv


def test_fragments_figure_names_each_resolution():
    """Runs at two Δp (the resolution set) are told apart in both panels; one Δp keeps the
    labels as they were."""
    from figures._examples import rings_example
    from figures.rings_figs import fragments_figure
    a = rings_example()
    b = a.copy()
    b.attrs = dict(a.attrs, param_dp=float(a.attrs["param_dp"]) / 2)
    labels = [t.get_text() for ax in fragments_figure([a, b]).axes
              for t in ax.get_legend().get_texts()]
    assert sum("Δp" in t for t in labels) == len(labels) == 4
    one = [t.get_text() for ax in fragments_figure([a]).axes
           for t in ax.get_legend().get_texts()]
    assert not any("Δp" in t for t in one)
