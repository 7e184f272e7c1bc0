"""Benchmark of the SPH solver: particle-steps/s, threads, compile time, scaling, memory.

``python -m benchmarks.bench_simulate`` prints the main table (about 2 minutes):
the disk (1976 particles, two rate evaluations per step, leapfrog) and the 1D expansion
at 1 and 2 threads.  Options add sections (``--all``: every one, about 10 minutes):

* ``--ab SRC`` — before/after in one run against the source tree SRC (e.g. ``git archive``
  of main unpacked in /tmp): each case timed in fresh processes, alternating SRC and this
  tree, best of ``--repeat``;
* ``--compile`` — first-call compile time with an empty numba cache and with the cache;
* ``--scaling`` — the disk scaled up at the same Δp (10³ … 10⁶ particles, a few steps at
  10⁶): cost per particle-step and peak memory per particle, 1 and 2 threads;
* ``--skin`` — the Verlet skin against cost and number of searches;
* ``--search`` — neighbour search, compiled cell list against cKDTree;
* ``--strategy`` — the parallel pattern: per-thread buffers over the half pair list
  against a full neighbour list (gather only), 1 and 2 threads;
* ``--profile`` — where the time of a step goes (cProfile, per particle and rate
  evaluation): the geometry loop, the pair pass, the neighbour search and everything
  else (numpy and Python between the loops), at 2·10³, 2·10⁴ and 10⁶ particles, with the
  particles as built (lattice order), shuffled, and shuffled then sorted by cell
  (:func:`simulate.neighbours.cell_order`);
* ``--rings`` — an estimate of the rubber rings: 4 400 particles, h = 1.5Δp,
  dt = 0.1 h/c_L for 140 cm/c₀, from a disk of that size with the elastic terms' work
  added (the ∇v pass, σ/ρ² + R^ij f^4 in the pair pass, the XSPH pass).

A particle-step is one particle advanced one step.  Wall and CPU time are both printed
(the machine is shared: CPU time is what an idle core would take); the load average
is printed with each section.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ME = os.path.abspath(__file__)

CASES = (("disk", dict(eps=0.2)), ("disk", dict(eps=0.0)),
         ("disk", dict(eps=0.2, integrator="leapfrog1")),
         ("expansion_1d", dict(eps=0.2)),
         ("expansion_1d", dict(eps=0.2, integrator="leapfrog1")))


def _load():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def _time_run(scene, threads=None, **kw):
    """Best wall and CPU time of one run (after a short warm-up run)."""
    import simulate
    extra = {} if threads is None else {"threads": threads}
    simulate.run(scene, progress=False, **extra,
                 **{**kw, **({"steps": 2} if scene == "disk" else {"t_end": 0.05})})
    t0, c0 = time.perf_counter(), time.process_time()
    ds = simulate.run(scene, progress=False, **extra, **kw)
    return ds, time.perf_counter() - t0, time.process_time() - c0


def _worker(args):
    """Run one timing in this process; print JSON (used through subprocesses)."""
    spec = json.loads(args)
    kind = spec["kind"]
    if kind == "case":
        scene, kw = CASES[spec["k"]]
        kw = {**kw, **spec.get("kw", {})}
        ds, wall, cpu = _time_run(scene, spec.get("threads"), **kw)
        out = {"wall": wall, "cpu": cpu, "steps": int(ds.attrs["steps_done"]),
               "N": int(ds.sizes["particle"])}
    elif kind == "compile":
        t0 = time.perf_counter()
        import simulate
        t1 = time.perf_counter()
        simulate.run("disk", grid=10, steps=2, progress=False)
        t2 = time.perf_counter()
        out = {"import": t1 - t0, "first_run": t2 - t1}
    elif kind == "scaling":
        out = _scaling_point(spec["N"], spec["steps"], spec["threads"])
    elif kind == "profile":
        out = _profile_point(spec["N"], spec["steps"], spec["threads"], spec["order"])
    else:
        raise ValueError(kind)
    print(json.dumps(out))


def _sub(spec, env=None, cwd=HERE):
    e = dict(os.environ, **(env or {}))
    r = subprocess.run([sys.executable, ME, "--worker", json.dumps(spec)], env=e, cwd=cwd,
                       capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(r.stderr[-2000:])
    return json.loads(r.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------- sections
def main_table(repeat):
    print(f"\n## main table (load average {_load():.2f}; best of {repeat} runs)")
    print(f"{'scene':13s} {'opts':28s} {'thr':>3s} {'N':>5s} {'steps':>5s} {'wall s':>7s} "
          f"{'cpu s':>7s} {'p-steps/s wall':>14s} {'p-steps/s cpu':>13s}")
    for k, (scene, kw) in enumerate(CASES):
        for threads in (1, 2):
            best = None
            for _ in range(repeat):
                r = _sub({"kind": "case", "k": k, "threads": threads})
                if best is None or r["wall"] < best["wall"]:
                    best = r
            ps = best["N"] * best["steps"]
            opts = ",".join(f"{a}={b}" for a, b in kw.items())
            print(f"{scene:13s} {opts:28s} {threads:3d} {best['N']:5d} {best['steps']:5d} "
                  f"{best['wall']:7.2f} {best['cpu']:7.2f} {ps / best['wall']:14.3g} "
                  f"{ps / best['cpu']:13.3g}")


def ab(ref_src, repeat):
    """Before (numpy, ref_src) against after (compiled, this tree, 1 and 2 threads)."""
    print(f"\n## before/after in one run (load average {_load():.2f}; best of {repeat}, "
          f"alternating)\nbefore: {ref_src}\nafter:  {HERE}")
    print(f"{'scene':13s} {'opts':28s} {'N':>5s} {'before s':>8s} {'after 1t':>8s} "
          f"{'after 2t':>8s} {'p-steps/s before':>16s} {'1 thread':>9s} {'2 threads':>9s} "
          f"{'speed-up 1t/2t':>14s}")
    for k, (scene, kw) in enumerate(CASES):
        best = {"before": np.inf, 1: np.inf, 2: np.inf}
        info = None
        for _ in range(repeat):
            r = _sub({"kind": "case", "k": k}, env={"PYTHONPATH": ref_src}, cwd=ref_src)
            best["before"] = min(best["before"], r["wall"])
            for t in (1, 2):
                r = _sub({"kind": "case", "k": k, "threads": t}, env={"PYTHONPATH": HERE})
                best[t] = min(best[t], r["wall"])
                info = r
        ps = info["N"] * info["steps"]
        opts = ",".join(f"{a}={b}" for a, b in kw.items())
        print(f"{scene:13s} {opts:28s} {info['N']:5d} {best['before']:8.2f} {best[1]:8.2f} "
              f"{best[2]:8.2f} {ps / best['before']:16.3g} {ps / best[1]:9.3g} "
              f"{ps / best[2]:9.3g} {best['before'] / best[1]:6.1f}/{best['before'] / best[2]:.1f}")


def compile_times():
    print(f"\n## compile time (load average {_load():.2f}): import simulate, then a tiny disk "
          "run (every kernel of the disk compiled or loaded)")
    with tempfile.TemporaryDirectory() as cache:
        cold = _sub({"kind": "compile"}, env={"NUMBA_CACHE_DIR": cache})
        warm = _sub({"kind": "compile"}, env={"NUMBA_CACHE_DIR": cache})
    print(f"empty numba cache: import {cold['import']:.2f} s, first run {cold['first_run']:.2f} s"
          f"\ncached:            import {warm['import']:.2f} s, first run {warm['first_run']:.2f} s")


def _disk_params(N, h_over_dp=1.3):
    """Disk Params with about N particles at the paper's Δp = 0.004 (R = grid Δp/2)."""
    grid = int(round(np.sqrt(4 * N / np.pi)))
    return dict(grid=grid, radius=grid * 0.004 / 2, h_over_dp=h_over_dp)


def _scaling_point(N, steps, threads):
    """Per-step cost of the disk with about N particles: a run of ``steps`` steps minus a
    run of none (the start-up: neighbour search, first evaluation, snapshots), both after
    a warm-up run in this process; peak memory of the process."""
    import simulate
    from simulate.solver import integrate
    kw = _disk_params(N)
    mod = simulate.get_scene("disk")
    times = {}
    for k in (0, steps, 0, steps):
        built = mod.build(simulate.make_params(mod, steps=max(k, 1), snapshots=1, **kw))
        run = {**built.run, "steps": k, "snapshot_times": None}
        t0, c0 = time.perf_counter(), time.process_time()
        ds = integrate(built.model, built.state, progress=False, threads=threads, **run)
        w, c = time.perf_counter() - t0, time.process_time() - c0
        times[k] = (min(w, times.get(k, (np.inf,))[0]), min(c, times.get(k, (0, np.inf))[1]))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"N": built.state.n, "steps": steps, "wall": times[steps][0] - times[0][0],
            "cpu": times[steps][1] - times[0][1], "startup": times[0][0], "peak_kb": peak,
            "pairs": int(built.model.neighbour_list.n_pairs),
            "searches": int(ds.attrs["neighbour_searches"])}


def scaling():
    print(f"\n## cost per particle-step, disk scaled up at the same dp (load average "
          f"{_load():.2f})")
    print("(per step: a run of `steps` steps minus a run of none, so the start-up search is "
          "left out; the disk's own runs search every ~25 steps)")
    print(f"{'N':>8s} {'steps':>5s} {'pairs/N':>7s} {'thr':>3s} {'us/p-step wall':>14s} "
          f"{'us/p-step cpu':>13s} {'start-up s':>10s} {'peak MB':>8s} {'bytes/particle':>14s}")
    rows = []
    for N, steps in ((1_000, 400), (10_000, 100), (100_000, 20), (1_000_000, 4)):
        for t in (1, 2):
            r = _sub({"kind": "scaling", "N": N, "steps": steps, "threads": t})
            ps = r["N"] * r["steps"]
            rows.append(r)
            # ru_maxrss is in kB on Linux; memory per particle from the largest runs'
            # peak above a 1000-particle run's peak
            print(f"{r['N']:8d} {r['steps']:5d} {r['pairs'] / r['N']:7.1f} {t:3d} "
                  f"{r['wall'] / ps * 1e6:14.3f} {r['cpu'] / ps * 1e6:13.3f} "
                  f"{r['startup']:10.2f} {r['peak_kb'] / 1024:8.0f} "
                  f"{(r['peak_kb'] - rows[0]['peak_kb']) * 1024 / max(r['N'] - rows[0]['N'], 1):14.0f}")


_PROFILE_PARTS = (("geometry loop", "kernel_eval.py"), ("pair pass", "pairpass.py"),
                  ("neighbour search", "neighbours.py"))


def _profile_point(N, steps, threads, order):
    """cProfile of ``steps`` disk steps at about N particles, in particle ``order``
    (``built``, ``shuffled``, ``cell``: shuffled, then :func:`cell_order`); seconds of
    tottime per part (:data:`_PROFILE_PARTS`, the rest is "glue") and the evaluations."""
    import cProfile
    import pstats

    import simulate
    from simulate.neighbours import cell_order
    from simulate.solver import integrate
    from simulate.state import State, is_body_field
    mod = simulate.get_scene("disk")

    def build(k):
        built = mod.build(simulate.make_params(mod, steps=max(k, 1), snapshots=1,
                                               **_disk_params(N)))
        st = built.state
        if order != "built":
            perm = np.random.default_rng(0).permutation(st.n)
            if order == "cell":
                perm = perm[cell_order(st.x[perm], 2 * float(np.max(st.h)), box=st.box)]
            st = State({k2: (a if is_body_field(k2) else np.asarray(a)[perm])
                        for k2, a in st.fields.items()}, t=st.t, box=st.box)
        return built, st, {**built.run, "steps": k, "snapshot_times": None}

    built, st, run = build(2)
    integrate(built.model, st, progress=False, threads=threads, **run)     # warm-up
    built, st, run = build(steps)
    t0 = time.perf_counter()
    integrate(built.model, st, progress=False, threads=threads, **run)     # unprofiled
    plain = time.perf_counter() - t0
    built, st, run = build(steps)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    integrate(built.model, st, progress=False, threads=threads, **run)
    prof.disable()
    wall = time.perf_counter() - t0
    parts = dict.fromkeys([p for p, _ in _PROFILE_PARTS] + ["glue"], 0.0)
    evals = 0
    for (file, _, func), (_, ncalls, tottime, _, _) in pstats.Stats(prof).stats.items():
        for part, name in _PROFILE_PARTS:
            if file.endswith(name) and func in ("run", "geometry", "_cell_pairs_body",
                                                "_max_moved2", "_bin"):
                parts[part] += tottime
                break
        else:
            parts["glue"] += tottime
        if file.endswith("model.py") and func == "rates":
            evals = ncalls
    pairs = int(built.model.neighbour_list.n_pairs)
    return {"N": st.n, "steps": steps, "wall": wall, "plain": plain, "evals": evals,
            "pairs": pairs, "parts": parts}


def profile():
    print(f"\n## where the time goes (cProfile, one thread, load average {_load():.2f})")
    print("(µs per particle and rate evaluation, start-up search and first evaluation "
          "included; cProfile's tottime, which adds its per-call overhead to the Python "
          "'glue'; 'unprofiled' = the same run without the profiler; ns per pair too)")
    names = [p for p, _ in _PROFILE_PARTS] + ["glue"]
    print(f"{'N':>8s} {'order':>8s} {'evals':>5s} {'pairs/N':>7s} "
          + " ".join(f"{n:>16s}" for n in names) + f" {'total':>7s} {'unprofiled':>10s} "
          f"{'ns/pair geom':>12s} "
          f"{'ns/pair pass':>12s}")
    for N, steps in ((2_000, 300), (20_000, 40), (1_000_000, 2)):
        for order in ("built", "shuffled", "cell"):
            r = _sub({"kind": "profile", "N": N, "steps": steps, "threads": 1,
                      "order": order})
            pe = r["N"] * r["evals"]
            ppe = r["pairs"] * r["evals"]
            cells = " ".join(f"{r['parts'][n] / pe * 1e6:16.3f}" for n in names)
            print(f"{r['N']:8d} {order:>8s} {r['evals']:5d} {r['pairs'] / r['N']:7.1f} {cells} "
                  f"{sum(r['parts'].values()) / pe * 1e6:7.3f} {r['plain'] / pe * 1e6:10.3f} "
                  f"{r['parts']['geometry loop'] / ppe * 1e9:12.1f} "
                  f"{r['parts']['pair pass'] / ppe * 1e9:12.1f}")


def skin_scan():
    import simulate
    print(f"\n## Verlet skin (disk, 1000 steps, 1 thread; load average {_load():.2f})")
    print(f"{'skin':>5s} {'wall s':>7s} {'cpu s':>7s} {'searches':>8s} {'pairs/eval':>10s}")
    for skin in (0.0, 0.05, 0.1, 0.2, 0.3):
        ds, wall, cpu = _time_run("disk", 1, skin=skin)
        mod = simulate.get_scene("disk")
        b = mod.build(simulate.make_params(mod, skin=skin))
        npair = b.model.rates(b.state).i.size
        print(f"{skin:5.2f} {wall:7.2f} {cpu:7.2f} {int(ds.attrs['neighbour_searches']):8d} "
              f"{npair:10d}")


def search():
    from simulate.neighbours import find_pairs
    from simulate.parallel import threads
    print(f"\n## neighbour search, 2D, radius 2.6, density 1 (load average {_load():.2f}); ms")
    rng = np.random.default_rng(0)
    for n in (2_000, 40_000, 400_000):
        L = np.sqrt(n)
        x = rng.random((n, 2)) * L
        for box in (None, [L, L]):
            line = f"  N={n:7d} {'periodic' if box else 'open    '}"
            for backend, thr in (("kdtree", 1), ("cells", 1), ("cells", 2)):
                with threads(thr):
                    find_pairs(x, 2.6, box=box, backend=backend)
                    ts = []
                    for _ in range(5):
                        t0 = time.perf_counter()
                        i, _ = find_pairs(x, 2.6, box=box, backend=backend)
                        ts.append(time.perf_counter() - t0)
                line += f"  {backend}({thr}t): {min(ts) * 1e3:8.2f}"
            print(line + f"  ({i.size} pairs)")


def _strategy_kernels(table):
    """The disk's pair force (pressure + AP + viscosity) and continuity sum written two
    ways, with the kernel from its piece table (simulate.kernel_eval.table_wdw)."""
    import numba

    from simulate.kernel_eval import table_wdw
    breaks, uppers, C, dC = table

    @numba.njit(inline="always")
    def pair(a, b, x, v, pd, h, hinv, hd, hd1, alpha, beta):
        dx0, dx1 = x[a, 0] - x[b, 0], x[a, 1] - x[b, 1]
        r2 = dx0 * dx0 + dx1 * dx1
        r = np.sqrt(r2)
        w, dw = table_wdw(r * hinv, breaks, uppers, C, dC)
        if dw == 0.0 or r == 0.0:
            return 0.0, 0.0, 0.0
        f = dw * hd1 / r
        vr = (v[a, 0] - v[b, 0]) * dx0 + (v[a, 1] - v[b, 1]) * dx1
        fw = w * hd / pd[0, 4]
        f2 = fw * fw
        cf = pd[a, 0] + pd[b, 0] + (pd[a, 1] + pd[b, 1]) * f2 * f2
        if vr < 0:
            mu = h * vr / (r2 + 0.01 * h * h)
            cf += (-alpha * 0.5 * (pd[a, 2] + pd[b, 2]) * mu + beta * mu * mu) / (
                0.5 * (pd[a, 3] + pd[b, 3]))
        return cf * dx0 * f, cf * dx1 * f, vr * f

    @numba.njit(parallel=True, error_model="numpy")
    def half(m, x, v, pd, i, j, h, alpha, beta, nchunk):
        n = x.shape[0]
        hinv = 1.0 / h
        hd = hinv * hinv
        hd1 = hd * hinv
        buf = np.zeros((nchunk, n, 3))
        npair = i.size
        for c in numba.prange(nchunk):
            for p in range(c * npair // nchunk, (c + 1) * npair // nchunk):
                a, b = i[p], j[p]
                f0, f1, vg = pair(a, b, x, v, pd, h, hinv, hd, hd1, alpha, beta)
                buf[c, a, 0] -= m[b] * f0
                buf[c, a, 1] -= m[b] * f1
                buf[c, b, 0] += m[a] * f0
                buf[c, b, 1] += m[a] * f1
                buf[c, a, 2] += m[b] * vg
                buf[c, b, 2] += m[a] * vg
        out = buf[0].copy()
        for c in range(1, nchunk):
            out += buf[c]
        return out

    @numba.njit(parallel=True, error_model="numpy")
    def full(m, x, v, pd, start, nbr, h, alpha, beta):
        n = x.shape[0]
        hinv = 1.0 / h
        hd = hinv * hinv
        hd1 = hd * hinv
        out = np.empty((n, 3))
        for a in numba.prange(n):
            s0 = s1 = s2 = 0.0
            for q in range(start[a], start[a + 1]):
                b = nbr[q]
                f0, f1, vg = pair(a, b, x, v, pd, h, hinv, hd, hd1, alpha, beta)
                s0 -= m[b] * f0
                s1 -= m[b] * f1
                s2 += m[b] * vg
            out[a, 0], out[a, 1], out[a, 2] = s0, s1, s2
        return out

    return half, full


def strategy():
    import numba

    import simulate
    from simulate.parallel import threads

    mod = simulate.get_scene("disk")
    b = mod.build(simulate.make_params(mod))
    s = b.state.replace(v=np.random.default_rng(0).normal(size=b.state.x.shape) * 1e-3)
    ctx = b.model.rates(s)
    i, j = ctx.i, ctx.j
    ii, jj = np.r_[i, j], np.r_[j, i]
    o = np.lexsort((jj, ii))
    start, nbr = np.searchsorted(ii[o], np.arange(s.n + 1)), jj[o]
    P = ctx.aux["P"]
    pd = np.column_stack([P / ctx.rho**2, 0.2 * np.abs(P) / ctx.rho**2, ctx.aux["c"], ctx.rho,
                          np.full(s.n, 0.5)])
    half, full = _strategy_kernels(b.model.pair_kernel.table_tuples)
    h = float(s.h[0])
    print(f"\n## parallel pattern: the disk's pair force + continuity over its {i.size} "
          f"pairs (load average {_load():.2f}); µs, best of 200")
    ref = None
    for t in (1, 2):
        with threads(t):
            numba.set_num_threads(t)
            res = {}
            for name, f in (("half list + per-thread buffers",
                             lambda t=t: half(s.m, s.x, s.v, pd, i, j, h, 0.01, 0.02, t)),
                            ("full list (each pair twice), gather only",
                             lambda: full(s.m, s.x, s.v, pd, start, nbr, h, 0.01, 0.02))):
                out = f()
                ref = out if ref is None else ref
                assert np.allclose(out, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
                ts = []
                for _ in range(200):
                    t0 = time.perf_counter()
                    f()
                    ts.append(time.perf_counter() - t0)
                res[name] = min(ts) * 1e6
            print(f"  {t} thread(s): " + ", ".join(f"{k}: {v:.0f}" for k, v in res.items()))


def rings():
    """Estimate of the rings from a 4 400-particle disk at h = 1.5 dp with the elastic
    work added (the ∇v pass, σ/ρ² + R^ij f^4 in the pair pass, the XSPH pass)."""
    from dataclasses import dataclass

    import simulate
    from simulate.model import Model
    from simulate.solver import integrate
    from simulate.terms import XSPH, TensorSource, Term, VelocityGradient

    @dataclass(frozen=True)
    class StressProxy(Term):
        """σ/ρ² and R^ij per particle with f^4, through the pair pass's tensor source (zero
        tensors here: the cost, not the physics), the form the elastic terms will take."""

        stage = "pair"
        name = "stress_proxy"

        def __call__(self, ctx):
            s = ctx.state
            A = np.zeros((s.n, 2, 2))
            ctx.add_source("tensor", TensorSource(A, A, W_dp=float(ctx.W.max()), n=4.0))

    kw = _disk_params(4400, h_over_dp=1.5)
    mod = simulate.get_scene("disk")
    cL = np.sqrt(1 + 4 / 3 * 0.22)                     # longitudinal speed, mu = 0.22
    dp = 0.004
    dt = 0.1 * 1.5 * dp / cL
    steps_paper = int(np.ceil(140 / (0.1 * 1.5 * 0.1 / cL)))   # 140 cm/c0, dp = 0.1 cm
    print(f"\n## rings estimate (load average {_load():.2f}): {steps_paper} steps of "
          f"dt = 0.1 h/c_L for 140 cm/c0 at dp = 0.1 cm, h = 1.5 dp")
    for elastic in (False, True):
        for t in (1, 2):
            p = simulate.make_params(mod, dt=dt, steps=300, snapshots=1, **kw)
            built = mod.build(p)
            model = built.model
            if elastic:
                model = Model(kernel=model.kernel, dim=2, skin=model.skin,
                              terms=model.terms + (VelocityGradient(), StressProxy(),
                                                   XSPH(eps_x=0.5)))
            integrate(model, built.state, progress=False, threads=t, dt=dt, steps=5)
            t0 = time.perf_counter()
            ds = integrate(model, built.state, progress=False, threads=t, dt=dt, steps=300)
            wall = time.perf_counter() - t0
            n = ds.sizes["particle"]
            rate = n * 300 / wall
            label = "disk + elastic passes" if elastic else "disk terms only      "
            print(f"  {label} N={n} {t} thread(s): {rate:.3g} p-steps/s -> "
                  f"{steps_paper * n / rate:.0f} s for the rings")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ab", metavar="SRC", help="before/after against the source tree SRC")
    for name in ("compile", "scaling", "skin", "search", "strategy", "rings", "profile",
                 "all"):
        ap.add_argument(f"--{name}", action="store_true")
    ap.add_argument("--no-table", action="store_true", help="skip the main table")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker is not None:
        return _worker(a.worker)
    print(f"machine: {os.cpu_count()} cores, load average {_load():.2f} at start")
    if not a.no_table:
        main_table(a.repeat)
    if a.ab:
        ab(a.ab, a.repeat)
    if a.compile or a.all:
        compile_times()
    if a.scaling or a.all:
        scaling()
    if a.skin or a.all:
        skin_scan()
    if a.search or a.all:
        search()
    if a.strategy or a.all:
        strategy()
    if a.rings or a.all:
        rings()
    if a.profile or a.all:
        profile()
    return 0


if __name__ == "__main__":
    sys.exit(main())
