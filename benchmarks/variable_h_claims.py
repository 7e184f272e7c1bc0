"""The variable-h claims, checked: variable-h growth on a static chain, critical ε per h mode,
today's solver against the variable-h prediction, and the 2D lattices (not a timed test).

    python -m benchmarks.variable_h_claims [--skip-expansion] [--skip-solver] [--skip-2d]

Prints five tables (units: lengths in the current spacing Δp, ρ in ρ₀, rates in c₀/Δp; the
expansion scene's 1/time is 10 r × that, its Δp₀ = 0.1 and Δp = Δp₀/r at ρ̄ = rρ₀):

0. ``simulate.run("expansion_1d", eps=0.2, alpha=0.0, t_end=5.0)``: the onset of the 10 %
   departure of the central density and the growth per unit time of the interior
   displacement from the exact motion, beside the frozen-state prediction 10 r γ_max(r)
   (variable h, continuity, Δp following h — the scene's choices) at r = 1/(1 + t);
1. growth rate γ = √(−ω²) at k = π/2 and the fastest k, chain, h = 1.5 m/ρ_a, n = 4,
   ε = 0.2, linear EOS, R local, for every h mode;
2. ε_c (and the end of the stable window ε_max) along the expansion path ρ̄/ρ₀ = r, per
   h mode, beside today's ``dispersion.critical_eps(lattice="chain", h_over_dp=1.5, n=4,
   eos="linear", rho_ratio=r)``; "dp_f=r" is Δp of f fixed at the *initial* spacing of the
   expansion (Δp₀ = r Δp);
3. today's solver (``simulate.Model`` with ``h_factor``, a periodic 32-particle chain
   seeded with the k = π/2 mode, 1e-7 Δp, leapfrog dt = 0.02) fitted growth rate against
   the engine's prediction, for continuity and (lagged) summation density and fixed h;
4. square and hexagonal lattices at the paper's parameters (h = 1.3Δp, n = 4, ε = 0.2,
   Tait γ = 7): fastest growth over the Brillouin zone at ε = 0.2 per polarisation and
   the stable ε of the longitudinal-like branch and of every branch, per h mode.

Everything goes through the public engine (``dispersion.omega2(..., h_mode=...)``,
``dispersion.critical_eps(..., h_mode=...)``: the exact whole-zone search).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import dispersion
from dispersion.variable_h import eta_of, hmode_mass


def omega2_hmode(k, *, h_mode, density=None, dp_follows_h=True, **kw):
    """ω² of every branch (the ``full`` model) for an h mode."""
    return dispersion.omega2(k, h_mode=h_mode, density=density, dp_follows_h=dp_follows_h,
                             **kw)


def critical_eps_hmode(*, h_mode, density=None, dp_follows_h=True, dp_f=1.0, **kw):
    """The whole-zone critical ε for an h mode (every branch)."""
    return dispersion.critical_eps(h_mode=h_mode, density=density, dp_follows_h=dp_follows_h,
                                   dp_f=dp_f, **kw)

CHAIN = dict(lattice="chain", h_over_dp=1.5, n=4, eos="linear")
MODES = [("fixed", "continuity", True, 1.0, "fixed h (today)"),
         ("variable", "continuity", True, 1.0, "variable, continuity, dp follows h"),
         ("variable", "continuity", False, 1.0, "variable, continuity, dp fixed"),
         ("variable", "summation", True, 1.0, "variable, summation, dp follows h"),
         ("variable", "summation", False, 1.0, "variable, summation, dp fixed"),
         ("grad_h", "summation", True, 1.0, "grad-h, dp follows h"),
         ("grad_h", "summation", False, 1.0, "grad-h, dp fixed")]
RHOS = (0.5, 0.3, 0.2)
PATH = (0.9, 0.7, 0.5, 0.4, 0.3, 0.2)


def growth(w2):
    return np.abs(np.sqrt(np.asarray(w2, complex)).imag)


def table_expansion():
    import simulate
    from simulate.scenes.expansion_1d import exact_rho
    print("\n0. expansion_1d, eps = 0.2, alpha = 0, t_end = 5 (seed 1e-6 dp): claimed > 10 % "
          "off at t ~ 4.25 (4.249-4.256), ~500 % at t = 5, growth 3.3-3.6 per unit time")
    ds = simulate.run("expansion_1d", eps=0.2, alpha=0.0, t_end=5.0, progress=False)
    t = ds.step_time.values
    err = ds.rho_centre.values / exact_rho(t) - 1
    print(f"   first |rho_c/rho_exact - 1| > 10 % at t = {t[np.argmax(np.abs(err) > 0.1)]:.3f};"
          f" at t = 5: {100 * err[-1]:+.0f} %")
    x0 = ds.x0.values
    sel = np.abs(x0) < 5

    def rms(T):
        s = ds.sel(time=T, method="nearest")
        return np.sqrt(np.mean((s.x.values - x0 * (1 + float(s.time)))[sel] ** 2))

    k = np.linspace(np.pi / 128, np.pi, 128)
    for t0 in (1.0, 2.0, 3.0):
        rate = np.log(rms(t0 + 1) / rms(t0))
        r = 1.0 / (1.0 + t0 + 0.5)
        g = growth(omega2_hmode(k, h_mode="variable", eps=0.2, rho_ratio=r,
                                **CHAIN).values[:, 0]).max()
        print(f"   t = {t0:.0f}-{t0 + 1:.0f}: measured ln(rms ratio) = {rate:.2f}/time; frozen "
              f"state at t = {t0 + 0.5} (r = {r:.3f}): 10 r gamma_max = {10 * r * g:.2f}/time")


def table_static_chain():
    print("\n1. Static chain, h = 1.5 m/rho_a, eps = 0.2, n = 4, linear EOS, R local: growth "
          "rate gamma in c0/dp (dp = current spacing) [expansion units 1/time = 10 r gamma]")
    print("   claimed: 0.7 / 1.25 / 1.7 c0/dp at r = 0.5 / 0.3 / 0.2 (variable h), none with h "
          "fixed")
    k = np.linspace(np.pi / 256, np.pi, 256)
    print(f"   {'mode':38s}" + "".join(f"  r={r:<4} g(pi/2)  g_max@k  " for r in RHOS))
    for h_mode, dens, fol, _, label in MODES:
        row = f"   {label:38s}"
        for r in RHOS:
            g2 = float(growth(omega2_hmode(np.pi / 2, h_mode=h_mode, density=dens,
                                           dp_follows_h=fol, eps=0.2, rho_ratio=r,
                                           **CHAIN).values).max())
            gk = growth(omega2_hmode(k, h_mode=h_mode, density=dens, dp_follows_h=fol,
                                     eps=0.2, rho_ratio=r, **CHAIN).values[:, 0])
            j = int(np.argmax(gk))
            row += f"  {g2:7.3f} [{10 * r * g2:5.2f}/t] {gk[j]:5.3f}@{k[j]:4.2f}"
        print(row)


def table_critical_path():
    print("\n2. Critical eps along the expansion path (chain, h = 1.5 m/rho, n = 4, linear "
          "EOS, R local; exact search over the zone): eps_c [eps_max]")
    print("   claimed: variable h needs ~0.38 at r = 0.5 and ~0.58 at r = 0.2; fixed-h engine "
          "0.13-0.16")
    ref = dispersion.critical_eps(lattice="chain", h_over_dp=1.5, n=4, eos="linear",
                                  rho_ratio=np.array(PATH))
    print(f"   {'mode':38s}" + "".join(f"  r={r:<5}       " for r in PATH))
    print(f"   {'dispersion.critical_eps (today)':38s}"
          + "".join(f"  {float(v):6.4f}          " for v in ref.eps_crit.values))
    rows = MODES + [("variable", "continuity", False, "r", "variable, cont., dp_f = r (dp0)"),
                    ("grad_h", "summation", False, "r", "grad-h, dp_f = r (dp0)")]
    for h_mode, dens, fol, dpf, label in rows:
        row = f"   {label:38s}"
        for r in PATH:
            ds = critical_eps_hmode(rho_ratio=r, h_mode=h_mode, density=dens,
                                    dp_follows_h=fol, dp_f=r if dpf == "r" else dpf, **CHAIN)
            row += f"  {float(ds.eps_crit):6.4f} [{float(ds.eps_max):6.3g}]"
        print(row)


def _solver_chain(r, *, h_mode, density, eps=0.2, N=32, mode=8, amp=1e-7, dt=0.02):
    """Fitted ω² of today's solver on a periodic chain seeded with one mode."""
    from simulate.analysis import fit_omega2
    from simulate.model import Model
    from simulate.solver import integrate
    from simulate.state import State
    from simulate.terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity

    h = 1.5
    x0 = np.arange(N) + 0.5
    k = 2 * np.pi * mode / N
    ker, lat = dispersion.get_kernel("cubic_spline"), dispersion.get_lattice("chain")
    m = float(hmode_mass(ker, lat, h, r)) if density == "summation" else r
    xi = amp * np.cos(k * x0)
    # density consistent with the displacement (continuity, first order): ρ̄ + Σ m ξ_ab W′ sgn
    dx = x0[:, None] - x0[None, :]
    dx -= N * np.round(dx / N)
    gW = ker.dW(np.abs(dx), h, dim=1) * np.sign(dx)
    rho0 = r + m * np.sum((xi[:, None] - xi[None, :]) * gW, axis=1)
    dens = ContinuityDensity() if density == "continuity" else SummationDensity()
    # h_factor η = h̄(ρ̄/m)^{1/d} so that the unperturbed h is h̄ = 1.5 (with the summation
    # mass m ≠ ρ̄Δp, η = 1.5 would give h̄ = 1.5 m/ρ̄ ≈ 1.494 and ω² 1.5 % off)
    eta = float(eta_of(h, m, r, 1))
    model = Model(kernel="cubic_spline", dim=1, h_factor=eta if h_mode == "variable" else None,
                  terms=(dens, EquationOfState(eos="linear", rho0=1.0, c0=1.0),
                         Momentum(eps=eps, n=4.0, h_over_dp=h)))
    state = State({"x": (x0 + xi)[:, None], "v": np.zeros((N, 1)), "rho": rho0,
                   "m": np.full(N, m), "h": np.full(N, h)}, box=(float(N),))
    if density == "summation":
        for _ in range(80):                   # converge the lagged h-ρ pair at t = 0
            state = state.replace(rho=model.rates(state).rho)
    w2p = complex(omega2_hmode(k, h_mode=h_mode, density=density, eps=eps, rho_ratio=r,
                               mass=None if density == "summation" and h_mode != "fixed"
                               else m, **CHAIN).values.ravel()[0])
    T = 8.0 / np.sqrt(abs(w2p.real))          # 8 e-foldings (or 8/omega)
    cosk = np.cos(k * x0)

    def diag(s, ctx):
        return {"a": float(np.sum((s.x[:, 0] - x0) * cosk) / np.sum(cosk**2))}

    ds = integrate(model, state, dt=dt, t_end=dt * np.ceil(T / dt), diagnostics=diag,
                   progress=False)
    fit = fit_omega2(ds.step_time.values, ds.a.values, omega2_guess=w2p.real)
    return fit["omega2"], w2p.real


def table_solver():
    print("\n3. Today's solver (simulate.Model, periodic chain N = 32, k = pi/2 seeded 1e-7 dp, "
          "leapfrog, eps = 0.2): fitted omega^2 vs engine")
    for h_mode, density in (("variable", "continuity"), ("fixed", "continuity"),
                            ("variable", "summation")):
        for r in RHOS:
            t0 = time.perf_counter()
            w2m, w2p = _solver_chain(r, h_mode=h_mode, density=density, dt=0.02)
            print(f"   {h_mode:8s} {density:10s} r={r:<4} dt=0.02: measured omega2={w2m:+.5f} "
                  f"predicted {w2p:+.5f}  rel. diff {abs(w2m / w2p - 1):.2e}  "
                  f"[{time.perf_counter() - t0:.1f} s]")
    print("   summation density: the solver computes h from the previous evaluation's density "
          "(a lag of O(dt));\n   gamma at dt = 0.02, 0.01 and the Richardson limit "
          "2 gamma(0.01) - gamma(0.02):")
    for r in RHOS:
        g = [np.sqrt(-_solver_chain(r, h_mode="variable", density="summation", dt=dt)[0])
             for dt in (0.02, 0.01)]
        gp = np.sqrt(-_solver_chain(r, h_mode="variable", density="summation", dt=0.01)[1])
        ext = 2 * g[1] - g[0]
        alt = float(omega2_hmode(np.pi / 2, h_mode="variable", density="continuity", eps=0.2,
                                 rho_ratio=r, mass=float(hmode_mass(
                                     dispersion.get_kernel("cubic_spline"),
                                     dispersion.get_lattice("chain"), 1.5, r)),
                                 **CHAIN).values.real.ravel()[0])
        print(f"   r={r:<4} gamma {g[0]:.4f}, {g[1]:.4f} -> {ext:.4f}; predicted (summation "
              f"solved with h) {gp:.4f}, rel. diff {abs(ext / gp - 1):.1e}; the continuity "
              f"formula would say {np.sqrt(max(-alt, 0)):.4f}")


def _interval(start, end):
    ok = np.isfinite(start)
    if not ok.any():
        return "never"
    return " U ".join(f"[{a:.3f}, {b:.3g}]" for a, b in zip(start[ok], end[ok]))


def table_2d():
    print("\n4. 2D lattices at the paper's parameters (h = 1.3 dp, n = 4, Tait gamma = 7, R "
          "local; exact whole-zone search): max growth at eps = 0.2 of the longitudinal-like "
          "(L) and transverse-like (T) branches; the stable eps of L and of every branch")
    for lattice in ("square", "hexagonal"):
        for rho in (0.8, 0.9, 0.95, 0.99):
            for h_mode, dens, fol, _, label in MODES:
                ds = critical_eps_hmode(lattice=lattice, h_over_dp=1.3, n=4, rho_ratio=rho,
                                        h_mode=h_mode, density=dens, dp_follows_h=fol, eps=0.2)
                g = ds.growth_max_branch
                L = ds.sel(branch="longitudinal")
                print(f"   {lattice:9s} r={rho:<4} {label:38s} "
                      f"L {float(g.sel(branch='longitudinal')):9.3e}  "
                      f"T {float(g.sel(branch='transverse')):9.3e}   "
                      f"L stable {_interval(L.stable_start_branch.values, L.stable_end_branch.values):28s}"
                      f" all {_interval(ds.stable_start.values, ds.stable_end.values)}")


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m benchmarks.variable_h_claims",
                                description=__doc__.splitlines()[0])
    p.add_argument("--skip-expansion", action="store_true")
    p.add_argument("--skip-solver", action="store_true")
    p.add_argument("--skip-2d", action="store_true")
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    if not a.skip_expansion:
        table_expansion()
    table_static_chain()
    table_critical_path()
    if not a.skip_solver:
        table_solver()
    if not a.skip_2d:
        table_2d()
    print(f"\n(total {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
