"""Seeded fastest mode of a disordered tension state: predicted against integrated growth (≈ 2 min).

    python -m studies.seeded_growth [--eps 0 0.2] [--cells 12] [--out DIR]

The state: the square lattice jittered by 0.15 Δp (``--jitter``), ρ̄ = 0.95ρ₀ with the
summation mass, cubic spline h = 1.3Δp, Tait γ = 7, summation density, R local.  The
fastest mode of :func:`dispersion.particle_modes` is seeded at 1e-8 Δp and integrated by
the solver (leapfrog, dt = 0.05 h/c₀) to 10 e-foldings; the measured rate is the slope of
ln ‖x(t) − x_ref(t)‖ from e⁴ to e¹⁰, x_ref the unseeded run.  Two cases per ε:

* ``held`` — the background acceleration a(x₀) is cancelled by a fixed per-particle force
  (:class:`simulate.terms.HeldForce`), so x₀ is an equilibrium and D is unchanged: the
  frozen-state assumption holds exactly;
* ``free`` — the state moves under its own background forces while the mode grows: the
  frozen-state rate holds only while the background has not moved the particles by a
  fraction of the mode's length scale.
"""
from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

from studies._common import atomic_savefig, fail, output_dir, print_table, save

#: The tiny run of the studies' smoke test.
SMOKE = ["--eps", "0.2", "--cells", "8"]


def seeded(eps, *, cells=12, jitter=0.15, seed=2, held=True, delta=1e-8, dt=0.05):
    """(predicted growth, measured growth, max |a(x₀)|, max background drift, t, ‖Δx‖(t))
    for one state."""
    import dispersion
    from dispersion.lattices import get_lattice
    from simulate.model import Model
    from simulate.solver import integrate
    from simulate.state import State
    from simulate.terms import EquationOfState, HeldForce, Momentum, SummationDensity
    rng = np.random.default_rng(seed)
    x, box = get_lattice("square").supercell(cells)
    N = len(x)
    x = np.mod(x + jitter * rng.standard_normal(x.shape), box)
    m = dispersion.summation_mass(lattice="square", h_over_dp=1.3, rho_ratio=0.95)
    ds = dispersion.particle_modes(x, mass=m, h=1.3, dp=1.0, box=box, eps=eps, n_modes=4)
    sigma = float(ds.growth[0])
    terms = [SummationDensity(), EquationOfState(eos="tait", gamma=7.0),
             Momentum(eps=eps, n=4.0, dp_follows_h=False, dp=1.0)]
    fields = {"x": x, "v": np.zeros_like(x), "rho": np.full(N, 0.95), "m": np.full(N, m),
              "h": np.full(N, 1.3)}
    if held:
        terms.append(HeldForce())
        fields["a_held"] = np.zeros_like(x)
    model = Model(kernel="cubic_spline", dim=2, terms=tuple(terms))
    st = State(fields, box=box)
    a0 = model.rates(st).rates["v"]
    if held:
        st = st.replace(a_held=-a0)
    T = 10 / sigma
    times = np.linspace(0, T, 41)
    run = integrate(model, st.replace(x=np.mod(x + delta * ds.displacement[0].values, box)),
                    dt=dt, t_end=T, snapshot_times=times, progress=False)
    ref = integrate(model, st, dt=dt, t_end=T, snapshot_times=times, progress=False)
    dx = run.x.values - ref.x.values
    dx -= box * np.round(dx / box)
    amp = np.sqrt(np.sum(dx**2, axis=(1, 2)))
    t = run.time.values
    sel = t * sigma >= 4
    rate = float(np.polyfit(t[sel], np.log(amp[sel]), 1)[0])
    drift = ref.x.values[-1] - x
    drift -= box * np.round(drift / box)
    return sigma, rate, float(np.max(np.abs(a0))), float(np.max(np.abs(drift))), t, amp


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m studies.seeded_growth",
                                description=__doc__.splitlines()[0])
    p.add_argument("--eps", type=float, nargs="+", default=[0.0, 0.2],
                   help="artificial-pressure eps values (2.8)")
    p.add_argument("--cells", type=int, default=12, help="particles per side")
    p.add_argument("--jitter", type=float, default=0.15, help="disorder (units of dp)")
    p.add_argument("--out", default="out/seeded_growth", help="output folder (missing parent folders are created)")
    a = p.parse_args(argv)
    try:
        out = output_dir(a.out)
        if a.cells < 6:
            raise ValueError(f"--cells must be >= 6 (box > twice the support), got {a.cells}")
        if any(e < 0 for e in a.eps):
            raise ValueError(f"--eps must be >= 0, got {a.eps}")
    except ValueError as exc:
        fail(p, exc)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows, data = [], []
    for eps in a.eps:
        for held in (True, False):
            s, r, a0, drift, t, amp = seeded(eps, cells=a.cells, jitter=a.jitter, held=held)
            lab = f"eps = {eps:g}, {'held' if held else 'free'} background"
            line, = ax.plot(t * s, np.log(amp / amp[0]), label=lab)
            if held:
                ax.plot(t * s, t * s - np.log(2), ":", color=line.get_color(),
                        label=f"eps = {eps:g}: predicted e^(sigma t)/2")
            rows.append([eps, "held" if held else "free", f"{s:.5f}", f"{r:.5f}",
                         f"{100 * (r / s - 1):+.2f}", f"{a0:.3g}", f"{drift:.3g}"])
            data.append((eps, held, s, r, a0, drift))
    ax.set_xlabel("sigma t (predicted e-foldings)")
    ax.set_ylabel("ln(|x - x_ref| / seed)")
    ax.set_title(f"seeded fastest mode, {a.cells}x{a.cells} jittered square lattice, "
                 "rho = 0.95 rho0", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_savefig(fig, out / "seeded_growth.png")
    plt.close(fig)
    print_table(rows, ["eps", "background", "predicted", "measured", "error %",
                       "max|a(x0)|", "max drift"])
    d = np.array([(e, h, s, r, a0, dr) for e, h, s, r, a0, dr in data], float)
    ds = xr.Dataset({"predicted": ("case", d[:, 2], {"units": "c0/dp",
                                                     "long_name": "predicted growth"}),
                     "measured": ("case", d[:, 3], {"units": "c0/dp",
                                                    "long_name": "measured growth"}),
                     "a0_max": ("case", d[:, 4], {"units": "c0^2/dp",
                                                  "long_name": "max background acceleration"}),
                     "drift_max": ("case", d[:, 5], {"units": "dp",
                                                     "long_name": "max background drift"}),
                     "eps": ("case", d[:, 0], {"units": "1", "long_name": "epsilon"}),
                     "held": ("case", d[:, 1].astype(np.int8),
                              {"units": "1", "long_name": "background force held"})})
    save(ds, out / "seeded_growth.nc", title="seeded fastest mode: predicted vs integrated",
         source="python -m studies.seeded_growth", argv=argv,
         params={"cells": a.cells, "jitter": a.jitter, "rho_ratio": 0.95, "h_over_dp": 1.3})
    return ds


if __name__ == "__main__":
    main()
