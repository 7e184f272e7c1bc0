"""Disk of fluid under tension (Figs 7–8): clumping without, none with artificial pressure."""
import numpy as np
import pytest

import simulate


def _small(eps, steps=500, integrator="leapfrog"):
    grid = 24
    dt = 1e-3 * (0.2 / grid) / 0.004          # the default 1000-step run's dt in units dp/c0
    return simulate.run("disk", eps=eps, grid=grid, dt=dt, steps=steps, integrator=integrator,
                        progress=False)


def test_small_disk_clumps_only_without_artificial_pressure():
    """24×24 grid, 500 steps (125 Δp/c₀): ε = 0 clumps (> 5 % of particles with a
    neighbour closer than Δp/2), ε = 0.2 does not (< 1 %)."""
    a = _small(0.0)
    b = _small(0.2)
    assert a.attrs["clumping_fraction"] > 0.05
    assert b.attrs["clumping_fraction"] < 0.01
    c = _small(0.0, integrator="leapfrog1")      # one evaluation per step: same verdict
    d = _small(0.2, integrator="leapfrog1")
    assert c.attrs["clumping_fraction"] > 0.05
    assert d.attrs["clumping_fraction"] < 0.01
    # linear momentum conserved to round-off (symmetric pair forces)
    for ds in (a, b):
        assert np.max(np.abs(ds.momentum.values)) < 1e-15


@pytest.mark.slow
def test_paper_disk_1000_steps():
    """The paper's 50×50 disk after 1000 steps: ε = 0 clumping > 15 %, ε = 0.2 < 1 %."""
    a = simulate.run("disk", eps=0.0, progress=False)
    b = simulate.run("disk", eps=0.2, progress=False)
    assert a.attrs["clumping_fraction"] > 0.15
    assert b.attrs["clumping_fraction"] < 0.01
