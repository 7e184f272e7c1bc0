"""One description of the physics (:class:`dispersion.Physics`): the keyword and the Physics
forms of every entry point give the same ω² bit for bit, a conflicting keyword is an error,
and a new option is its declaration and its physics only (a stress rule registered here,
used through omega2 with no other edit)."""
import dataclasses

import numpy as np
import pytest
import scipy.linalg

import dispersion
from dispersion import Physics
from dispersion.artificial_stress import STRESS_RULES, StressRule

S_BAR = np.array([[0.01, 0.004], [0.004, -0.01]])
SOLID = dict(mu=0.22, stress=S_BAR, eos="linear", eps=0.3)

# (physics keywords, state keywords) of each case
CASES = [
    (dict(), dict()),
    (dict(eps=[0.0, 0.2], n=[2, 4], gamma=[7.0, 3.0]), dict(rho_ratio=[0.9, 1.05])),
    (dict(xsph=0.4, local_R=False, eos="linear", positive_term=False), dict()),
    (dict(h_mode="variable", eos="linear"), dict(lattice="chain", rho_ratio=0.5,
                                                 h_over_dp=1.5, direction=0.0)),
    (dict(h_mode="grad_h", dp_follows_h=False, dp_f=1.1), dict(rho_ratio=1.02)),
    (dict(SOLID, stress_rule="principal", switch_slope=0.5, trace_factor=0.5, xsph=0.5),
     dict(rho_ratio=1.0, h_over_dp=1.5, direction=[0.0, 0.4])),
]


@pytest.mark.parametrize("phys_kw,state", CASES, ids=[str(c[0]) for c in CASES])
def test_keyword_and_physics_forms_are_bit_identical(phys_kw, state):
    k = [0.4, 1.5, 3.0]
    phys = Physics(**phys_kw)
    a = dispersion.omega2(k, **phys_kw, **state)
    b = dispersion.omega2(k, physics=phys, **state)
    assert np.array_equal(a.values, b.values) and a.dims == b.dims and a.attrs == b.attrs
    for fn in (dispersion.dynamical_matrix, dispersion.polarised_omega2):
        x, y = fn(1.2, **phys_kw, **state), fn(1.2, physics=phys, **state)
        assert np.array_equal(x.values, y.values)
    m1, m2 = dispersion.modes(1.2, **phys_kw, **state), dispersion.modes(1.2, physics=phys,
                                                                          **state)
    assert np.array_equal(m1.omega2.values, m2.omega2.values)
    assert np.array_equal(m1.polarisation.values, m2.polarisation.values)


def test_critical_eps_keyword_and_physics_forms_are_bit_identical():
    kw = dict(k_points=8, n_directions=3, refine_iters=3, rho_ratio=[0.9, 0.95])
    a = dispersion.critical_eps(eps=[0.1, 0.3], local_R=False, **kw)
    b = dispersion.critical_eps(physics=Physics(eps=[0.1, 0.3], local_R=False), **kw)
    for v in ("eps_crit", "eps_max", "growth_max", "k_crit"):
        assert np.array_equal(a[v].values, b[v].values, equal_nan=True)
    assert a.attrs == b.attrs


def test_keyword_conflicting_with_the_physics_is_an_error():
    p = Physics(eps=0.3, mu=0.22, eos="linear")
    with pytest.raises(ValueError, match=r"eps=0.1 conflicts with physics.eps=0.3"):
        dispersion.omega2(1.0, physics=p, eps=0.1)
    with pytest.raises(ValueError, match=r"h_mode='variable' conflicts"):
        dispersion.critical_eps(physics=p, h_mode="variable", k_points=4)
    # the same value, or a keyword left at its default, is no conflict
    a = dispersion.omega2(1.0, physics=p, eps=0.3, rho_ratio=1.0)
    b = dispersion.omega2(1.0, physics=p, rho_ratio=1.0)
    assert np.array_equal(a.values, b.values)
    with pytest.raises(ValueError, match="physics must be a dispersion.Physics"):
        dispersion.omega2(1.0, physics={"eps": 0.3})


@pytest.mark.parametrize("kw,match", [
    (dict(h_mode="grad_h", density="continuity"), "grad_h"),
    (dict(mu=0.2, h_mode="variable"), "fluids only"),
    (dict(stress_rule="principle"), "unknown stress_rule 'principle'"),
    (dict(mu=0.2, positive_term=True), "positive-pressure"),
    (dict(eps=[0.1, -0.1]), "eps must be >= 0"),
    (dict(h_mode=True), "unknown h_mode True"),
    (dict(eos="ideal"), "unknown equation of state 'ideal'"),
    (dict(kernel="spline"), "unknown kernel 'spline'"),
])
def test_each_rule_is_checked_when_the_physics_is_made(kw, match):
    with pytest.raises(ValueError, match=match):
        Physics(**kw)


def test_physics_is_frozen_and_hashable():
    p = Physics(eps=[0.1, 0.2], stress=S_BAR, mu=0.1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.eps = 0.5
    assert hash(p) == hash(Physics(eps=(0.1, 0.2), stress=S_BAR.tolist(), mu=0.1))


# ------------------------------------------------------------------ a new option: a rule
def _principal_by_sqrtm(sigma):
    """ℛ(σ) = σ⁺ = (σ + |σ|)/2 with |σ| = (σ²)^{1/2} (scipy's matrix square root): the
    principal-axis rule written without an eigen-decomposition."""
    s = np.asarray(sigma, float)
    flat = s.reshape(-1, *s.shape[-2:])
    out = np.array([0.5 * (a + np.real(scipy.linalg.sqrtm(a @ a))) for a in flat])
    return out.reshape(s.shape)


def _fd_linearised(part, h=1e-6):
    """(R̄, 𝓛) of any rule from its ℛ by central differences along symmetric directions."""
    def lin(sigma_bar, scale, switch_slope, inv_r2):
        d = sigma_bar.shape[-1]
        L = np.zeros(sigma_bar.shape + (d, d))
        for p in range(d):
            for q in range(p, d):
                E = np.zeros((d, d))
                E[p, q] = E[q, p] = 1.0
                dR = (part(sigma_bar + h * E) - part(sigma_bar - h * E)) / (2 * h)
                if p == q:
                    L[..., p, p] = -dR * inv_r2
                else:
                    L[..., p, q] = L[..., q, p] = -0.5 * dR * inv_r2
        return -part(sigma_bar) * inv_r2, L
    return lin


def test_a_new_stress_rule_is_its_declaration_and_its_physics_only(monkeypatch):
    """Registered here (one entry of STRESS_RULES, nothing else edited), the principal rule
    written another way — σ⁺ by a matrix square root, linearised by finite differences —
    gives the engine's ω² of the principal rule (the Daleckii–Krein linearisation) to the
    finite-difference error, R local and frozen, at every k and direction; and a rule with
    ℛ = 0 gives the ω² of ε = 0."""
    monkeypatch.setitem(STRESS_RULES, "principal_sqrtm",
                        StressRule("principal_sqrtm", _principal_by_sqrtm,
                                   _fd_linearised(_principal_by_sqrtm)))
    zero = lambda s: np.zeros_like(np.asarray(s, float))      # noqa: E731
    monkeypatch.setitem(STRESS_RULES, "none", StressRule("none", zero, _fd_linearised(zero)))
    state = dict(rho_ratio=0.99, h_over_dp=1.5, direction=[0.0, 0.5, 1.2])
    k = [0.3, 1.5, 3.0]
    for local_R in (True, False):
        ref = dispersion.omega2(k, **SOLID, stress_rule="principal", local_R=local_R, **state)
        toy = dispersion.omega2(k, physics=Physics(**SOLID, stress_rule="principal_sqrtm",
                                                   local_R=local_R), **state)
        scale = float(np.max(np.abs(ref.values)))
        assert np.max(np.abs(toy.values - ref.values)) < 1e-8 * scale
        # the rule matters: the component rule differs by far more than that
        comp = dispersion.omega2(k, **SOLID, stress_rule="component", local_R=local_R, **state)
        assert np.max(np.abs(comp.values - ref.values)) > 1e-4 * scale
    none = dispersion.omega2(k, **SOLID, stress_rule="none", **state)
    eps0 = dispersion.omega2(k, **{**SOLID, "eps": 0.0}, stress_rule="principal", **state)
    np.testing.assert_allclose(none.values, eps0.values, rtol=0, atol=1e-14)


# ------------------------------------------------------------------ checked once per call
@pytest.mark.parametrize("scene,kw", [
    ("lattice_mode", dict(cells=6, mode="1", periods=0.05, steps_per_period=10)),
    ("expansion_1d", dict(half_length=1.0, t_end=0.02)),
    ("elastic_lattice_mode", dict(cells=10, periods=0.05, steps_per_period=20))])
def test_a_run_checks_its_parameters_once(scene, kw, monkeypatch):
    """simulate.run → make_params → the scene's validate → build: the shared-field checks
    and the physics rules run once each (a Physics is made once)."""
    import simulate
    import simulate.scenes as scenes
    calls = {"types": 0, "physics": 0}
    types, made = scenes.check_types, scenes.Physics

    def count_types(p):
        calls["types"] += 1
        return types(p)

    def count_physics(**k):
        calls["physics"] += 1
        return made(**k)
    monkeypatch.setattr(scenes, "check_types", count_types)
    monkeypatch.setattr(scenes, "Physics", count_physics)
    simulate.run(scene, progress=False, **kw)
    assert calls == {"types": 1, "physics": 1}


def test_critical_eps_checks_its_arguments_once(monkeypatch):
    import dispersion.critical.api as capi
    calls = []
    real = capi.check_critical_args
    monkeypatch.setattr(capi, "check_critical_args",
                        lambda **k: calls.append(1) or real(**k))
    dispersion.critical_eps(kernel=["cubic_spline", "quintic"], lattice=["square", "chain"],
                            k_points=4, refine_iters=0, n_directions=2)
    assert len(calls) == 1


def test_the_main_job_checks_its_options_once(monkeypatch, tmp_path, capsys):
    """python -m studies.critical_eps checks the map's options once (before, the command
    line and compute each did), and a bad --chunk is a one-line error (exit 2)."""
    import studies.critical_eps as ce
    calls = []
    real = ce.check_critical_args
    monkeypatch.setattr(ce, "check_critical_args", lambda **k: calls.append(1) or real(**k))
    ce.main(ce.SMOKE + ["--out", str(tmp_path)])
    assert calls == [1]
    with pytest.raises(SystemExit) as exc:
        ce.main(ce.SMOKE + ["--chunk", "0", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "chunk must be an integer >= 1" in capsys.readouterr().err


def test_a_scene_takes_a_physics_as_its_keywords():
    """simulate.run(scene, physics=Physics(...)) is the run of the same keywords, bit for
    bit; a keyword that contradicts it, or a field the scene lacks, is refused naming it."""
    import simulate
    solid = dispersion.Physics(mu=0.22, eos="linear", eps=0.2, stress_rule="principal",
                               stress=[[0.01, 0.005], [0.005, -0.01]], xsph=0.5)
    run = dict(cells=10, mode="1,1", periods=0.1, steps_per_period=30, rho_ratio=1.0,
               h_over_dp=1.5, progress=False)
    a = simulate.run("lattice_mode", physics=solid, **run)
    b = simulate.run("lattice_mode", mu=0.22, eos="linear", eps=0.2, stress_rule="principal",
                     stress="0.01,0.005,-0.01", xsph=0.5, **run)
    np.testing.assert_array_equal(a.x.values, b.x.values)
    assert a.attrs["solid"] == 1 and a.attrs["omega2_measured"] == b.attrs["omega2_measured"]
    with pytest.raises(ValueError, match="eps=0.1 conflicts with physics.eps=0.2"):
        simulate.run("lattice_mode", physics=solid, eps=0.1, **run)
    with pytest.raises(ValueError, match=r"scene .disk. has no field\(s\) eos, stress_rule, mu, stress:"):
        simulate.run("disk", physics=solid, progress=False)
