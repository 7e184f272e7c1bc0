"""The positive-pressure equations of state (polytropic / ideal gas, isothermal).

Asserted: the internal energy the solver integrates satisfies du/dρ = P/ρ² (the energy
budget of continuity + momentum) to finite-difference accuracy; the engine's long-wave
ω²/k² on a fine square lattice approaches the analytic sound speed dP/dρ
(c₀²(ρ/ρ₀)^(γ−1) polytropic, c₀² isothermal) and the pressure is positive.
"""
import numpy as np
import pytest

import dispersion
from simulate.terms.fluid import internal_energy


@pytest.mark.parametrize("eos,gamma", [("polytropic", 5 / 3), ("polytropic", 1.4),
                                       ("ideal_gas", 7.0), ("isothermal", 5 / 3)])
def test_energy_derivative_is_P_over_rho2(eos, gamma):
    rho = np.linspace(0.7, 1.4, 9)
    d = 1e-6
    du = (internal_energy(rho + d, eos=eos, rho0=1.0, c0=1.0, gamma=gamma)
          - internal_energy(rho - d, eos=eos, rho0=1.0, c0=1.0, gamma=gamma)) / (2 * d)
    P = dispersion.get_eos(eos).pressure(rho, gamma=gamma)
    assert np.all(P > 0)
    np.testing.assert_allclose(du, P / rho**2, rtol=1e-7)


@pytest.mark.parametrize("eos,gamma,rho", [("polytropic", 5 / 3, 1.1), ("polytropic", 1.4, 0.8),
                                           ("isothermal", 7.0, 1.2)])
def test_long_wave_speed_is_the_analytic_sound_speed(eos, gamma, rho):
    cs2 = rho ** (gamma - 1) if eos == "polytropic" else 1.0     # dP/dρ by hand
    k = 0.02
    w2 = dispersion.omega2(k, eos=eos, gamma=gamma, rho_ratio=rho, eps=0.0, lattice="square",
                           kernel="wendland_c4", h_over_dp=3.0, positive_term=False)
    speed2 = float(np.max(w2.values.real)) / k**2     # the longitudinal branch
    assert abs(speed2 / cs2 - 1) < 2e-3, (speed2, cs2)


def test_unknown_eos_names_the_choices():
    with pytest.raises(ValueError, match="'gas'.*isothermal"):
        dispersion.get_eos("gas")
