"""The lattice-mode scene measures ω² of the integrated equations against dispersion."""
import numpy as np
import pytest

import simulate


def _run(**kw):
    kw.setdefault("periods", 1.0)
    kw.setdefault("cells", 12)
    kw.setdefault("mode", "3")
    return simulate.run("lattice_mode", progress=False, **kw)


@pytest.mark.parametrize("kw", [
    dict(),                                              # square, longitudinal, stable
    dict(branch="transverse"),                           # square, transverse, unstable
    dict(lattice="hexagonal", mode="2,2"),
    dict(lattice="chain", cells=24, mode="5"),
    dict(lattice="cubic", cells=6, mode="1,1,0", steps_per_period=100),
])
def test_measured_omega2_matches_full_D(kw):
    """Measured ω² agrees with the full D(k) (local R) to 2e-3 relative at 200 steps
    per period (the leapfrog's O(dt²) error is ~1e-4 there)."""
    ds = _run(**kw)
    a = ds.attrs
    assert a["fit_residual"] < 1e-3
    pred = a["omega2_full_local"]
    assert abs(a["omega2_measured"] - pred) <= 2e-3 * abs(pred), (a["omega2_measured"], pred)


def test_paper_formula_differs_from_the_integrated_equations():
    """Square lattice, k = 2π·3/12 along x, ρ̄ = 0.95: the printed (3.12) (Laplacian
    sums) misses the measured longitudinal ω² by more than 1 %; the k̂·D·k̂ form
    does not."""
    a = _run().attrs
    assert abs(a["omega2_paper"] / a["omega2_measured"] - 1) > 0.01
    assert abs(a["omega2_longitudinal"] / a["omega2_measured"] - 1) < 2e-3


def test_omega2_error_is_second_order_in_dt():
    errs = []
    for spp in (25, 50):
        a = _run(steps_per_period=spp, periods=2.0).attrs
        errs.append(abs(a["omega2_measured"] - a["omega2_full_local"]))
    ratio = errs[0] / errs[1]
    assert 3.0 < ratio < 5.0, errs


def test_energy_budget_of_inviscid_mode_with_frozen_R():
    """With R frozen the pair forces derive from a potential: kinetic + internal
    (∫P/ρ² dρ) + artificial-pressure potential is conserved to 1e-3 of the mode's
    kinetic energy; linear momentum to round-off."""
    ds = _run(eps=0.3, local_R=False, branch="longitudinal", periods=2.0)
    assert ds.attrs["energy_drift_relative"] < 1e-3
    # round-off scale: N m |P̄/ρ̄²| max|∇W| t_end (the size of the cancelling pair forces)
    from dispersion import get_eos, get_kernel
    P = float(get_eos("tait").pressure(0.95))
    gmax = float(np.max(np.abs(get_kernel("cubic_spline").dW(np.linspace(0, 2.6, 200), 1.3,
                                                              dim=2))))
    p_scale = ds.sizes["particle"] * ds.attrs["mass"] * abs(P) / 0.95**2 * gmax * ds.attrs["t_end"]
    assert np.max(np.abs(ds.momentum.values)) < 1e-13 * p_scale


def test_local_R_feedback_is_what_the_algorithm_integrates():
    """ε = 0.3, longitudinal, ρ̄ = 0.95: R from the local pressure (the algorithm, 2.8)
    lowers ω² by ~17 % against R frozen; the solver follows the matching full D(k) in
    each case to 2e-3, and the two predictions differ by far more than that."""
    loc = _run(eps=0.3, local_R=True, periods=2.0).attrs
    fro = _run(eps=0.3, local_R=False, periods=2.0).attrs
    assert abs(loc["omega2_full_local"] / loc["omega2_full_frozen"] - 1) > 0.1
    assert abs(loc["omega2_measured"] / loc["omega2_full_local"] - 1) < 2e-3
    assert abs(fro["omega2_measured"] / fro["omega2_full_frozen"] - 1) < 2e-3


def test_energy_budget_with_local_R_closes_with_the_work_of_the_AP_forces():
    """With R from the local pressure the AP force has no potential (the frozen-R
    potential drifts by tens of % of the mode energy), but kinetic + internal − ∫(work
    rate of the AP forces) dt closes to 1e-3 of the mode's kinetic energy (O(dt²))."""
    a = _run(eps=0.3, local_R=True, periods=2.0).attrs
    assert a["energy_budget_relative"] < 1e-3
    assert a["energy_drift_relative"] > 0.05


def test_one_evaluation_leapfrog_is_the_leapfrog_when_rates_depend_on_positions_only():
    """Summation density, no viscosity: reusing the corrector-stage rates (leapfrog1)
    gives the same trajectory as re-evaluating them (leapfrog) to round-off."""
    a = _run(integrator="leapfrog")
    b = _run(integrator="leapfrog1")
    np.testing.assert_allclose(b.mode_amplitude.values, a.mode_amplitude.values, rtol=1e-9,
                               atol=1e-9 * float(np.max(np.abs(a.mode_amplitude.values))))
