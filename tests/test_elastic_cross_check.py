"""The elastic time-domain cross-check: the measured ω² of a seeded
eigenmode of a prestressed periodic elastic lattice equals the elastic D(k) of the public
engine (``dispersion.modes`` with mu, stress, stress_rule, trace_factor, local_R, xsph)
within the fluid cross-check's 1 % — and the engine with the wrong trace factor, rule or
R treatment does not (negative controls, so the check can fail)."""
import dataclasses

import numpy as np
import pytest

import simulate
from simulate.model import Model
from simulate.scenes import elastic_lattice_mode as scene
from simulate.state import State
from simulate.terms import ContinuityDensity, EquationOfState, VelocityGradient
from simulate.terms.elastic import ElasticMomentum, StressRate
from studies.cross_check import elastic as ecc


@pytest.fixture(scope="module")
def quick():
    return ecc.compute(ecc.quick_cases(), scheduler="sync", progress=False)


def test_quick_set_within_one_percent(quick):
    ds = quick
    assert (ds.status.values == "ok").all()
    assert ds.match.values.all(), ds.rel_err.values
    # stable and growing modes, every state, both rules, R frozen and local, both lattices
    assert (ds.omega2_measured.values < 0).sum() >= 2 and (ds.omega2_measured.values > 0).sum() >= 3
    assert set(ds.state.values) == set(ecc.STATES)
    assert set(ds.stress_rule.values) == {"component", "principal"}
    assert set(ds.local_R.values) == {0.0, 1.0} and set(ds.lattice.values) == {"square",
                                                                              "hexagonal"}
    assert np.max(np.abs(ds.rel_err.values)) < 0.01


@pytest.mark.parametrize("control", ecc.CONTROLS)
def test_negative_controls_fail_the_check(quick, control):
    """Where the other trace factor / rule / R treatment predicts a different ω² (by more
    than twice the tolerance) the measurement rejects it; each control is tested on at
    least two cases."""
    dist = quick[f"distinct_{control}"].values.astype(bool)
    assert dist.sum() >= 2, control
    assert not quick[f"match_{control}"].values[dist].any()
    assert np.all(np.abs(quick[f"rel_err_{control}"].values[dist]) > 0.01)


def test_remaining_error_is_the_integrators_and_vanishes_as_dt_squared():
    """The 0.1 % left at 100 steps a period is the time integration's: the error falls as
    dt² (fitted order from 50, 100, 200 steps a period) and its Richardson extrapolation
    to dt → 0 leaves the engine and the solver equal to 1e-4."""
    case = ecc.quick_cases()[0]
    steps = np.array([50, 100, 200])
    rows = [ecc.measure(case, steps_per_period=int(s), periods=1.0) for s in steps]
    pred = rows[0]["omega2_predicted"]
    err = np.array([r["omega2_measured"] / pred - 1 for r in rows])
    order = -np.polyfit(np.log(steps), np.log(np.abs(err)), 1)[0]
    assert abs(order - 2) < 0.1, (order, err)
    assert abs(err[-1] - (err[-2] - err[-1]) / 3) < 1e-4


def test_xsph_growth_error_is_first_order_in_dt_and_extrapolates_to_the_engine():
    """With XSPH a growing mode's error is first order in dt (the (A4) predictor advances
    r by ½Δt² v̇, while with XSPH r̈ = χ v̇ for the mode): 0.64 % at 100 steps an
    e-folding, halving with dt; the first-order extrapolation 2 e(dt/2) − e(dt) leaves the
    engine and the solver equal to 1e-3.  (Pure shear, component rule, R local, square,
    zone-edge mode (4, 2), ε_X = 0.5.)"""
    case = ecc._case("pure_shear", "component", True, "square", 0.5, "4,2", "0", "edge low")
    steps = np.array([100, 200])
    rows = [ecc.measure(case, steps_per_period=int(s), periods=1.5) for s in steps]
    pred = rows[0]["omega2_predicted"]
    assert pred < 0
    err = np.array([r["omega2_measured"] / pred - 1 for r in rows])
    assert 0.4 < err[1] / err[0] < 0.6, err              # first order: halves with dt
    assert abs(2 * err[1] - err[0]) < 1e-3, err


def test_switch_point_needs_the_first_harmonic_slope():
    """Uniaxial tension with the principal rule and R local sits on the rule's switch
    point (σ'_2 = 0): the solver follows the engine with switch_slope 1/2, not 0 or 1.
    (Longitudinal mid-zone mode on the hexagonal lattice, where the three differ most.)"""
    case = ecc._case("uniaxial_tension", "principal", True, "hexagonal", 0.0, "1,2",
                     "transverse", "mid T")
    p = ecc._params(case, periods=1.0, steps_per_period=100, amplitude=1e-5)
    ds = simulate.run("elastic_lattice_mode", progress=False, **dataclasses.asdict(p))
    meas = ds.attrs["omega2_measured"]
    pl = scene.plan(p)
    w = {s: ecc._same_branch(dataclasses.replace(p, switch_slope=s), pl["kvec"],
                             pl["polarisation"]).real for s in (0.0, 0.5, 1.0)}
    assert abs(w[0.5] / meas - 1) < 0.003
    for s in (0.0, 1.0):
        assert abs(w[s] / meas - 1) > 0.01, (s, w, meas)


def _elastic_model(mom):
    return Model(kernel="cubic_spline", dim=2, skin=0.05, terms=(
        ContinuityDensity(), EquationOfState(eos="linear", rho0=1.0, c0=1.0),
        VelocityGradient(), StressRate(mu=0.22), mom))


def test_frozen_R_equals_local_R_at_its_reference_state_and_not_elsewhere():
    """ElasticMomentum(R_from="frozen") with (P_R, rho_R, S_R) = the current state gives the local-R
    accelerations to round-off; with the reference at the unperturbed prestress it
    differs (by the δR forces, O(ε × perturbation))."""
    rng = np.random.default_rng(3)
    r0, box = scene.lattice_positions("square", 8)
    n = r0.shape[0]
    S = np.array([[0.01, 0.006], [0.006, -0.004]]) + 0.002 * rng.standard_normal((n, 2, 2))
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    rho = 0.99 + 0.002 * rng.standard_normal(n)
    fields = {"x": r0 + 0.01 * rng.standard_normal(r0.shape), "v": np.zeros_like(r0),
              "rho": rho, "m": np.full(n, 0.99), "h": np.full(n, 1.5), "S": S}
    local = _elastic_model(ElasticMomentum(eps=0.2, h_over_dp=1.5, stress_rule="principal"))
    a_loc = local.rates(State(fields, box=box)).rates["v"]
    frozen = _elastic_model(ElasticMomentum(eps=0.2, h_over_dp=1.5, stress_rule="principal",
                                            R_from="frozen"))
    same = State({**fields, "P_R": rho - 1.0, "rho_R": rho.copy(), "S_R": S.copy()}, box=box)
    a_same = frozen.rates(same).rates["v"]
    assert np.max(np.abs(a_same - a_loc)) <= 1e-13 * np.max(np.abs(a_loc))
    ref = State({**fields, "P_R": np.full(n, -0.01), "rho_R": np.full(n, 0.99),
                 "S_R": np.broadcast_to(S.mean(0), S.shape).copy()}, box=box)
    assert np.max(np.abs(frozen.rates(ref).rates["v"] - a_loc)) > 1e-6


@pytest.mark.parametrize("bad, msg", [(dict(local_R="yes"), "local_R"),
                                      (dict(switch_slope=1.5), "switch_slope"),
                                      (dict(max_efold=0.0), "max_efold")])
def test_scene_rejects_bad_options(bad, msg):
    with pytest.raises(ValueError, match=msg):
        scene.validate(scene.Params(**bad))


@pytest.mark.slow
def test_full_set_within_one_percent():
    """Every case of the full set (384: 6 states × 2 rules × R frozen/local × square/
    hexagonal × XSPH 0/0.5 × 4 modes) that runs matches within 1 %; the controls fail
    wherever they differ from the prediction."""
    ds = ecc.compute(ecc.case_list("full"), scheduler="sync", progress=False)
    ok = ds.status.values == "ok"
    assert ok.sum() >= 280                 # 282: 98 near-null and 4 fluttering cases not run
    assert ds.match.values[ok].all(), ds.rel_err.values[ok & (ds.match.values == 0)]
    for c in ecc.CONTROLS:
        dist = ds[f"distinct_{c}"].values.astype(bool)
        assert dist.sum() >= 10 and not ds[f"match_{c}"].values[dist].any(), c
