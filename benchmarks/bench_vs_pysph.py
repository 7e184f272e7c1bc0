"""The rubber rings against PySPH's own rings example: same physics, same resolution, one
thread each, to the same physical time.

``python -m benchmarks.bench_vs_pysph --pysph-python /path/to/venv/bin/python`` runs

* PySPH's ``pysph.examples.solid_mech.rings`` (Gray, Monaghan & Swift's scheme as PySPH
  writes it: ``ElasticSolidsScheme``, principal-axis artificial stress ε = 0.3, n = 4,
  XSPH 0.5, Monaghan viscosity α = β = 1, cubic spline, h = 1.5Δx, isothermal EOS
  P = c₀²(ρ − ρ₀), Jaumann-rate Hooke's law with the 1/3 trace, E = 10⁷, ν = 0.3975, so
  μ = 0.22 ρ₀c₀²; the rings at ±0.059 c₀, a gap of 2Δx at Δx = 0.1 cm), with Δx set to
  the rings scene's Δp and its own step (``--pysph-dt``, default the example's
  10⁻⁸ s = 0.004 cm/c₀) and the predictor–corrector (EPEC) integrator;
* Tensile's rings scene with the same ε, rule, XSPH, α, β and Δp, its own step
  (cfl 0.3 × h/c_L, leapfrog);

both to ``--t-end`` (cm/c₀), and prints particle-steps/s, wall time, dt and the measured
accuracy of each: the change of the mechanical energy E = E_kin + E_int + E_el (the same
functions, :func:`simulate.terms.fluid.internal_energy` and
:func:`simulate.terms.elastic.elastic_energy`, applied to both codes' snapshots; it falls
by the viscous heating, which neither counts in E) relative to E_kin(0), its largest
excursion, and the end of contact (first snapshot after the largest E_el with the rings
more than 3Δp = 2h apart; ``not reached`` when the run is shorter — it is at t ≈ 124
cm/c₀ for ε = 0.2).  Results go to ``benchmarks/results/vs_pysph.json`` (``--out``).

PySPH is never a dependency of this project: install it in its own environment
(docs/bench_vs_pysph.md).  Without ``--pysph-python`` (or ``$PYSPH_PYTHON``) and without
``pysph`` importable here, only the Tensile part runs.  PySPH compiles its generated code
into ``$HOME/.pysph`` on the first run (minutes); the benchmark runs it with HOME set to
``--pysph-home`` (default a folder in the system's temporary directory).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(HERE, "benchmarks", "results", "vs_pysph.json")
DRIVER = os.path.join(HERE, "benchmarks", "_pysph_rings.py")
CM = 0.01                      # m


def mechanical_energy(m, rho, v, S, *, mu, c0=1.0, rho0=1.0, trace_factor=1 / 3):
    """E_kin + E_int + E_el of one snapshot (units ρ₀c₀²cm², per unit depth)."""
    from simulate.terms.elastic import elastic_energy
    from simulate.terms.fluid import internal_energy
    ek = 0.5 * float(np.sum(m * np.einsum("ai,ai->a", v, v)))
    ei = float(np.sum(m * internal_energy(rho, eos="linear", rho0=rho0, c0=c0, gamma=7.0)))
    return ek, ek + ei + elastic_energy(m, rho, S, mu, trace_factor)


def contact_end(t, x, ring, E_el, dp):
    """First snapshot time after the largest E_el with the two rings > 3Δp apart (None if
    none)."""
    from scipy.spatial import cKDTree
    k0 = int(np.argmax(E_el))
    for k in range(k0 + 1, len(t)):
        a, b = x[k][ring == 0], x[k][ring == 1]
        d, _ = cKDTree(b).query(a, k=1)
        if d.min() > 3.0 * dp:
            return float(t[k])
    return None


def accuracy(t, m, rho, v, S, x, ring, *, mu, dp):
    """Energy change, its largest excursion (over E_kin(0)) and the end of contact."""
    from simulate.terms.elastic import elastic_energy
    ek0 = None
    E, Eel = [], []
    for k in range(len(t)):
        ek, e = mechanical_energy(m, rho[k], v[k], S[k], mu=mu)
        Eel.append(elastic_energy(m, rho[k], S[k], mu, 1 / 3))
        ek0 = ek if ek0 is None else ek0
        E.append(e)
    E = np.array(E)
    return {"energy_change_end": float((E[-1] - E[0]) / ek0),
            "energy_excursion_max": float(np.max(np.abs(E - E[0])) / ek0),
            "contact_end": contact_end(t, x, ring, np.array(Eel), dp),
            "snapshots": len(t)}


def run_tensile(args):
    import simulate
    kw = dict(eps=args.eps, stress_rule="principal", xsph=0.5, alpha=1.0, beta=1.0,
              dp=args.dp, t_end=args.t_end, snapshot_every=args.t_end / args.snapshots)
    simulate.run("rings", progress=False, threads=1, **{**kw, "t_end": 0.05})   # warm-up
    t0, c0 = time.perf_counter(), time.process_time()
    ds = simulate.run("rings", progress=False, threads=1, **kw)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n, steps = int(ds.sizes["particle"]), int(ds.attrs["steps_done"])
    m = ds.m.values if "m" in ds else np.full(n, args.dp ** 2)
    m = m[0] if m.ndim == 2 else m
    acc = accuracy(ds.time.values, m, ds.rho.values, ds.v.values, ds.S.values, ds.x.values,
                   ds.ring.values, mu=float(ds.attrs.get("param_mu", 0.22)), dp=args.dp)
    return {"code": "tensile", "N": n, "steps": steps, "dt": float(ds.attrs["dt"]),
            "wall": wall, "cpu": cpu, "particle_steps_per_s": n * steps / wall,
            "integrator": ds.attrs["integrator"], **acc,
            "energy_budget_drift_with_heat": float(ds.attrs["energy_drift"])}


def run_pysph(args, python):
    home = args.pysph_home or os.path.join(tempfile.gettempdir(), "pysph-home")
    os.makedirs(home, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "rings.npz")
        # PySPH's units are SI with rho0 = 1: c0 from its E and nu, lengths in m
        c0 = float(np.sqrt(1e7 / (3 * (1 - 2 * 0.3975))))
        dt = args.pysph_dt * CM / c0
        tf = args.t_end * CM / c0
        steps = int(round(tf / dt))
        pfreq = max(1, steps // args.snapshots)
        env = dict(os.environ, HOME=home, OMP_NUM_THREADS="1")
        proc = subprocess.run([python, DRIVER, out, repr(args.dp * CM), repr(dt), repr(tf),
                               str(pfreq), work], env=env, capture_output=True, text=True,
                              cwd=work)
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or ["(no message)"])[-1]
            return {"code": "pysph", "error": tail}
        f = np.load(out)
        c0 = float(f["c0"])
        t = f["t"] * c0 / CM
        x = np.stack([f["x"], f["y"]], axis=-1) / CM
        v = np.stack([f["u"], f["v"]], axis=-1) / c0
        S = np.stack([np.stack([f["s00"], f["s01"]], -1), np.stack([f["s01"], f["s11"]], -1)],
                     -2) / c0 ** 2
        n = int(f["n"])
        ring = (np.arange(n) >= n // 2).astype(int)        # the example builds ring 0 first
        m = f["m"][0] / CM ** 2
        mu = float(f["G"]) / c0 ** 2
        acc = accuracy(t, m, f["rho"], v, S, x, ring, mu=mu, dp=args.dp)
        wall, steps = float(f["wall"]), int(f["steps"])
        return {"code": "pysph", "N": n, "steps": steps, "dt": float(f["dt"]) * c0 / CM,
                "wall": wall, "cpu": float(f["cpu"]), "particle_steps_per_s": n * steps / wall,
                "integrator": "EPEC", "mu": mu, **acc}


def _python(args):
    if args.pysph_python:
        return args.pysph_python
    try:
        import pysph  # noqa: F401
    except ImportError:
        return None
    return sys.executable


def _args(argv):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_vs_pysph",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--pysph-python", default=os.environ.get("PYSPH_PYTHON"),
                   help="python of an environment with pysph (default $PYSPH_PYTHON, else "
                        "this python if it imports pysph)")
    p.add_argument("--pysph-home", help="HOME for the PySPH run (its compiled code)")
    p.add_argument("--t-end", type=float, default=8.0, help="end time (cm/c0; default 8)")
    p.add_argument("--dp", type=float, default=0.1, help="grid spacing (cm; default 0.1)")
    p.add_argument("--eps", type=float, default=0.3,
                   help="artificial-stress epsilon (default 0.3, PySPH's)")
    p.add_argument("--pysph-dt", type=float, default=0.00403,
                   help="PySPH's step (cm/c0; default its example's 1e-8 s = 0.00403)")
    p.add_argument("--snapshots", type=int, default=40, help="snapshots for the accuracy")
    p.add_argument("--out", default=RESULTS, help="results file (JSON)")
    a = p.parse_args(argv)
    for name in ("t_end", "dp", "pysph_dt"):
        v = getattr(a, name)
        if not (np.isfinite(v) and v > 0):
            p.error(f"--{name.replace('_', '-')} must be > 0, got {v!r}")
    if not 0 <= a.eps:
        p.error(f"--eps must be >= 0, got {a.eps!r}")
    if a.snapshots < 2:
        p.error(f"--snapshots must be >= 2, got {a.snapshots}")
    if a.pysph_python and not os.path.exists(a.pysph_python):
        p.error(f"--pysph-python {a.pysph_python!r} does not exist")
    return a


def main(argv=None):
    from benchmarks.saved import command, write_atomic
    a = _args(argv)
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    rows = [run_tensile(a)]
    py = _python(a)
    if py is None:
        print("pysph not found (--pysph-python): Tensile only", file=sys.stderr)
    else:
        rows.append(run_pysph(a, py))
    load_end = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"rings, dp = {a.dp} cm, eps = {a.eps}, principal rule, XSPH 0.5, one thread, "
          f"to t = {a.t_end} cm/c0; load {load[0]:.2f} -> {load_end:.2f}")
    print(f"{'code':8} {'N':>5} {'dt cm/c0':>9} {'steps':>6} {'wall s':>8} {'p-steps/s':>10} "
          f"{'dE_end/Ek0':>11} {'max|dE|/Ek0':>11} {'contact end':>11}")
    for r in rows:
        if "error" in r:
            print(f"{r['code']:8} failed: {r['error']}")
            continue
        ce = "not reached" if r["contact_end"] is None else f"{r['contact_end']:.1f}"
        print(f"{r['code']:8} {r['N']:5d} {r['dt']:9.4g} {r['steps']:6d} {r['wall']:8.2f} "
              f"{r['particle_steps_per_s']:10.3g} {r['energy_change_end']:11.3e} "
              f"{r['energy_excursion_max']:11.3e} {ce:>11}")
    ok = [r for r in rows if "error" not in r]
    if len(ok) == 2:
        print(f"speed-up per particle-step {ok[0]['particle_steps_per_s'] / ok[1]['particle_steps_per_s']:.2f}x,"
              f" to the same time {ok[1]['wall'] / ok[0]['wall']:.1f}x")
    write_atomic(a.out, {"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                         "load_1min": [load[0], load_end], "params": vars(a) | {"out": None},
                         "command": command("benchmarks.bench_vs_pysph", argv),
                         "rows": rows})
    print(f"results written to {a.out}")


if __name__ == "__main__":
    main()
