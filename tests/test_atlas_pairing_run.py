"""A pairing-unstable lattice seeded in the solver grows at the predicted rate; the same
lattice with a Wendland kernel does not.

The lattice-mode scene (periodic chain of 32 particles, h/Δp = 2.5, Tait γ = 7 at
ρ̄ = 1.05ρ₀, so P̄ ≈ 0.058ρ₀c₀² > 0; ε = 0 and no 0.01 term: no artificial pressure)
seeded with the mode k = 2π·13/32 ≈ 2.55/Δp, kh ≈ 6.4: just inside the negative lobe
2π < kh < 4π of the M5's transform sinc⁵(kh/2).  M5: the engine predicts ω² ≈ −1.0e-3
(c₀/Δp)², growth ≈ 0.032 c₀/Δp; the run's fitted ω² (cosh γt) must agree to 1 % and the
amplitude grow by e^{γt}.  Wendland C2 (W̃ > 0): ω² > 0, the run oscillates (cos ωt) at the
predicted ω² to 1 %, and the amplitude stays at the seed's.
"""
import numpy as np
import pytest

import simulate

RUN = dict(lattice="chain", h_over_dp=2.5, rho_ratio=1.05, eps=0.0, positive_term=False,
           cells=32, mode="13", periods=3.0, progress=False)


@pytest.mark.slow
def test_m5_chain_pairs_at_the_predicted_rate():
    ds = simulate.run("lattice_mode", kernel="quartic", **RUN)
    a = ds.attrs
    pred = a["omega2_full_local"]
    assert pred < 0 and a["fit_form"] == "cosh"
    assert abs(a["omega2_measured"] / pred - 1) < 1e-2, (a["omega2_measured"], pred)
    amp = ds.mode_amplitude.values
    t = ds.step_time.values
    growth = np.sqrt(-pred)
    # standing wave from rest: a(t) = A cosh(γt)
    assert abs(amp[-1] / (amp[0] * np.cosh(growth * t[-1])) - 1) < 2e-2


@pytest.mark.slow
def test_wendland_chain_does_not_pair():
    ds = simulate.run("lattice_mode", kernel="wendland_c2", **RUN)
    a = ds.attrs
    pred = a["omega2_full_local"]
    assert pred > 0 and a["fit_form"] == "cos"
    assert abs(a["omega2_measured"] / pred - 1) < 1e-2, (a["omega2_measured"], pred)
    amp = ds.mode_amplitude.values
    assert np.max(np.abs(amp)) <= 1.01 * abs(amp[0])
