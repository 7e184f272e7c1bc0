"""The expansion's instability is the engine's: predicted against measured growth rates.

``studies.expansion_growth`` predicts, from the frozen instantaneous state of the running
``expansion_1d`` chain, the fastest growth rate of the public engine for the run's h mode
and ε, and measures the rate from the Fourier amplitude of the displacement from the
exact motion.  Asserted:

* the measurement recovers a known synthetic rate exactly, and the onset prediction is
  the linear-growth law (doctests of the study);
* (default, ≈ 3 s) the reported chain (L = 10, 200 particles, seed 1e-8, α = 0) to
  t = 2.6: variable h, ε = 0.2 grows as the variable-h engine predicts within 10 % for
  t ∈ [1.5, 2.5] (measured ≤ 4 %), while the fixed-h engine at the same state predicts
  no growth at all (the test can fail).  (On shorter chains the free ends' rarefaction
  reaches the Fourier window: L = 8 drifts to +9 % by t = 3, L = 6 to +64 %.)
* (slow) the reported chain: within 10 % over t ∈ [1.5, 4.5] for variable h at ε = 0.2
  (measured 2.0 %); with the 1e-6 seed and α = 0 the run at ε = 0.25 leaves (4.3) by
  more than 5 % before t = 5 and the run at ε = 0.3 does not (the study's measured ε),
  well below the engine's ε_c along the path (0.606): the instability needs ≈ 10
  e-foldings to reach 5 %, and above ε ≈ 0.3 it does not get them by t = 5.
"""
from dataclasses import asdict

import numpy as np
import pytest

import simulate
from studies import expansion_growth as eg


def _run(**kw):
    p = {"alpha": 0.0, "seed": 1e-8, "h_mode": "variable", "eps": 0.2, **kw}
    ds = simulate.run("expansion_1d", progress=False, threads=1, **p)
    return ds, asdict(simulate.make_params(simulate.get_scene("expansion_1d"), **p))


def _compare(ds, p, window):
    meas = eg.measured_rate(ds, p)[0]
    pred = eg.predicted_rate(ds, p)[0]
    t = ds.time.values
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    return meas[w], pred[w]


def test_short_chain_grows_at_the_variable_h_rate():
    ds, p = _run(t_end=2.6)
    meas, pred = _compare(ds, p, (1.5, 2.5))
    assert np.all(pred > 2.5)                                  # it does grow
    assert np.max(np.abs(meas / pred - 1)) < 0.10, meas / pred
    # negative control: the fixed-h engine at the same frozen state sees nothing growing
    fixed = eg.predicted_rate(ds.isel(time=slice(15, 26, 5)), {**p, "h_mode": "global"})[0]
    assert np.all(fixed < 1e-6), fixed


@pytest.mark.slow
def test_issue_chain_rate_and_the_eps_that_holds():
    ds, p = _run(t_end=4.6)
    meas, pred = _compare(ds, p, eg.T_RATE)
    assert np.max(np.abs(meas / pred - 1)) < 0.10, meas / pred
    worst = {}
    for eps in (0.25, 0.3):
        ds, p = _run(t_end=5.0, seed=1e-6, eps=eps)
        t = ds.step_time.values
        dev = np.abs(ds.rho_centre.values / ds.rho_centre_exact.values - 1)
        worst[eps] = float(np.max(dev[t <= 5.0]))
    assert worst[0.25] > 0.05 > worst[0.3], worst
