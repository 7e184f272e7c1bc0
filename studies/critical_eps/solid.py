"""The critical-ε study for a solid: artificial-stress ε_c of a prestressed SPH solid over the stress state (≈ 3 min on 2 cores).

``python -m studies.critical_eps --solid`` (alias ``python -m studies.elastic_eps``) maps :func:`dispersion.critical_eps` for solids — the
exact whole-zone search of the fluid maps, over every direction (a prestress breaks the
lattice's point symmetry) — over the stress state (principal total stresses σ₁, σ₂ in
ρ₀c₀² and the angle of σ₁ to the lattice x axis), the shear modulus μ, kernel, lattice,
h/Δp and n, for both artificial-stress rules ((4.13) as printed, and principal axes), R
frozen at the prestress and from the local stress (as the solver computes it), XSPH 0.5
(``--xsph 0.5 0`` adds XSPH off).  The default is the rings' material of Monaghan (2000) sec. 4.3: μ = 0.22 ρ₀c₀²,
P = c₀²(ρ − ρ₀) (4.7), cubic spline, h = 1.5Δp, n = 4, on the square and hexagonal
lattices.  Each state is converted to (ρ̄, S̄) by :func:`dispersion.stress_state`.  Every
(state, μ, lattice, rule, R, XSPH) is one independent task (dask: local processes, or a
cluster with ``--scheduler``).  Saves ``elastic_eps.nc`` and ``elastic_eps.png``, and
prints ε_c and the largest growth rates beside the paper's "ε = 0.1 fails, 0.15–0.2
works".  Growth rates below ``--growth-tol`` (default 1e-3 c₀/Δp, < 1 e-folding in the
paper's 850 Δp/c₀) count as stable.
"""
from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

import dispersion

from .._common import (
    add_common_args,
    check_scheduler,
    compute_chunks,
    fail,
    float_range,
    output_dir,
    save,
)

__all__ = ["compute", "states", "summary", "table", "main", "DEFAULTS"]

#: The rings' material and the default map.
DEFAULTS = {
    "mu": [0.22],                       # shear modulus (ρ₀c₀²)
    "kernel": ["cubic_spline"],         # kernel names
    "h_over_dp": [1.5],                 # smoothing length / spacing
    "n": [4.0],                         # exponent of f
    "lattice": ["square", "hexagonal"],
    "rule": ["component", "principal"],  # artificial-stress rules
    "R": ["local", "frozen"],           # R from the local stress (the solver) or frozen
    "xsph": [0.5],                      # XSPH coefficient (0.5 in the paper's rings)
    "k_points": 48,                     # radial levels of the zone grid
    "refine_iters": 20,                 # golden-section iterations of the refinements
    "growth_tol": 1e-3,                 # growth-rate floor (c₀/Δp)
}
#: Other fixed material parameters: EOS (4.7) and the trace factor of (4.8).
MATERIAL = dict(eos="linear", trace_factor=1 / 3)
#: ε at which growth rates are printed, and the saved scan (0.01 steps to 0.6, for ε_opt
#: and the figure; it contains EPS_REPORT).
EPS_REPORT = (0.0, 0.1, 0.15, 0.2)
EPS_SCAN = np.round(np.linspace(0.0, 0.6, 61), 10)


def states(quick=False):
    """(label, σ₁, σ₂, angle of σ₁ in degrees) of the mapped stress states (total stress,
    tension > 0, in ρ₀c₀²).

    Examples
    --------
    >>> [s[0] for s in states(quick=True)]
    ['uniaxial 0.03 @0', 'uniaxial 0.03 @45', 'pure shear 0.03 @45']
    """
    if quick:
        return [("uniaxial 0.03 @0", 0.03, 0.0, 0.0), ("uniaxial 0.03 @45", 0.03, 0.0, 45.0),
                ("pure shear 0.03 @45", 0.03, -0.03, 45.0)]
    out = []
    for s in (0.01, 0.03, 0.05):
        for a in (0.0, 15.0, 30.0, 45.0, 135.0):
            out.append((f"uniaxial {s:g} @{a:g}", s, 0.0, a))
    out += [("biaxial 0.01", 0.01, 0.01, 0.0), ("biaxial 0.03", 0.03, 0.03, 0.0),
            ("pure shear 0.03 @0", 0.03, -0.03, 0.0), ("pure shear 0.03 @45", 0.03, -0.03, 45.0),
            ("tension 0.03 / compression 0.01 @0", 0.03, -0.01, 0.0),
            ("tension 0.03 / compression 0.01 @45", 0.03, -0.01, 45.0)]
    return out


#: Saved variables of every task.
KEEP = ("eps_crit", "eps_max", "stable_start", "stable_end", "k_crit", "direction_crit",
        "growth_max")


def _task(*, sigma1, sigma2, angle_deg, mu, lattice, rule, R, xsph, kernel, h_over_dp, n,
          k_points, refine_iters, growth_tol, switch_slope):
    """One (state, μ, lattice, rule, R, XSPH): :func:`dispersion.critical_eps` with the
    growth rates on :data:`EPS_SCAN` ∪ :data:`EPS_REPORT`, and ε_opt."""
    rho, S = dispersion.stress_state([sigma1, sigma2], np.radians(angle_deg), mu=mu,
                                     **MATERIAL)
    eps = EPS_SCAN
    ds = dispersion.critical_eps(kernel=list(kernel), lattice=lattice,
                                 h_over_dp=np.asarray(h_over_dp, float),
                                 n=np.asarray(n, float), rho_ratio=float(rho[0]),
                                 stress=S[0], mu=mu, stress_rule=rule, local_R=R == "local",
                                 xsph=xsph, eps=eps, k_points=k_points,
                                 refine_iters=refine_iters, growth_tol=growth_tol,
                                 switch_slope=switch_slope, **MATERIAL)
    out = ds[list(KEEP)]
    g = ds.growth_max
    # the smallest ε of the scan at the minimum (a flat minimum: growth set by a mode ε does
    # not touch, equal to 1e-6 relative)
    gmin = g.min("eps")
    i = (g <= gmin * (1 + 1e-6) + 1e-12).argmax("eps")
    out["eps_opt"] = g.eps[i].drop_vars("eps")
    out["growth_opt"] = gmin
    out["rho_ratio"] = ((), float(rho[0]))
    out["stress"] = (("xy", "xy2"), S[0])
    out.attrs = {k: ds.attrs[k] for k in ("direction", "eps_tolerance", "growth_tol")}
    return out


def check(*, states_list, mu, kernel, h_over_dp, n, lattice, rule, xsph, k_points,
          refine_iters, growth_tol, switch_slope):
    """Every input of :func:`compute`, cheaply (ValueError naming the bad value)."""
    from dispersion.critical import check_critical_args
    for s in states_list:
        if len(s) != 4 or not all(np.isfinite(np.asarray(s[1:], float))):
            raise ValueError(f"a state is (label, sigma1, sigma2, angle in degrees), got {s!r}")
    for m in mu:
        for ru in rule:
            for xs in xsph:
                check_critical_args(kernel=list(kernel), lattice=list(lattice),
                                    h_over_dp=np.asarray(h_over_dp, float),
                                    n=np.asarray(n, float), rho_ratio=1.0, model="full",
                                    direction=None, gamma=7.0, eps=list(EPS_REPORT),
                                    eos=MATERIAL["eos"], positive_term=None, k_points=k_points,
                                    n_directions=None, refine_iters=refine_iters,
                                    growth_tol=growth_tol, mu=m, stress_rule=ru, xsph=xs,
                                    trace_factor=MATERIAL["trace_factor"],
                                    switch_slope=switch_slope)


def compute(*, states_list=None, quick=False, mu=DEFAULTS["mu"], kernel=DEFAULTS["kernel"],
            h_over_dp=DEFAULTS["h_over_dp"], n=DEFAULTS["n"], lattice=DEFAULTS["lattice"],
            rule=DEFAULTS["rule"], R=DEFAULTS["R"], xsph=DEFAULTS["xsph"],
            k_points=DEFAULTS["k_points"], refine_iters=DEFAULTS["refine_iters"],
            growth_tol=DEFAULTS["growth_tol"], switch_slope=0.0, scheduler=None,
            progress=True) -> xr.Dataset:
    """The map as a Dataset with dims (lattice, rule, R, xsph, mu, state, kernel, h_over_dp,
    n[, eps, interval]); every task an independent :func:`dispersion.critical_eps` call.

    Examples
    --------
    >>> ds = compute(quick=True, lattice=["hexagonal"], rule=["principal"], R=["frozen"],
    ...              xsph=[0.5], k_points=6, refine_iters=2, scheduler="sync", progress=False)
    >>> ds.eps_crit.dims
    ('lattice', 'rule', 'R', 'xsph', 'mu', 'state', 'kernel', 'h_over_dp', 'n')
    """
    st = states(quick) if states_list is None else states_list
    bad = [v for v in R if v not in ("local", "frozen")]
    if bad:
        raise ValueError(f"R must be 'local' or 'frozen', got {bad[0]!r}")
    lists = {"lattice": list(lattice), "rule": list(rule), "R": list(R),
             "xsph": [float(x) for x in xsph], "mu": [float(m) for m in mu]}
    common = dict(kernel=list(kernel), h_over_dp=list(h_over_dp), n=list(n),
                  k_points=k_points, refine_iters=refine_iters, growth_tol=growth_tol,
                  switch_slope=switch_slope)
    check(states_list=st, mu=lists["mu"], kernel=kernel, h_over_dp=h_over_dp, n=n,
          lattice=lists["lattice"], rule=lists["rule"], xsph=lists["xsph"], k_points=k_points,
          refine_iters=refine_iters, growth_tol=growth_tol, switch_slope=switch_slope)
    keys = [(lat, ru, r, xs, m, s) for lat in lists["lattice"] for ru in lists["rule"]
            for r in lists["R"] for xs in lists["xsph"] for m in lists["mu"] for s in st]
    jobs = [dict(sigma1=s[1], sigma2=s[2], angle_deg=s[3], mu=m, lattice=lat, rule=ru, R=r,
                 xsph=xs, **common) for lat, ru, r, xs, m, s in keys]
    parts = iter(compute_chunks(_task, jobs, scheduler=scheduler, progress=progress))

    def nest(level):
        names = ["lattice", "rule", "R", "xsph", "mu", "state"]
        if level == len(names):
            return next(parts)
        vals = st if names[level] == "state" else lists[names[level]]
        return [nest(level + 1) for _ in vals]
    nested = nest(0)
    ds = xr.combine_nested(nested, concat_dim=["lattice", "rule", "R", "xsph", "mu", "state"],
                           combine_attrs="override", data_vars="all", coords="minimal",
                           compat="override", join="outer")    # interval axes differ
    ds = ds.assign_coords(lattice=lists["lattice"], rule=lists["rule"], R=lists["R"],
                          xsph=lists["xsph"], mu=lists["mu"], state=[s[0] for s in st])
    if "kernel" not in ds.dims:
        ds = ds.expand_dims(kernel=list(kernel))
    ds["sigma1"] = ("state", np.array([s[1] for s in st]))
    ds["sigma2"] = ("state", np.array([s[2] for s in st]))
    ds["angle_deg"] = ("state", np.array([s[3] for s in st]))
    order = [d for d in ("lattice", "rule", "R", "xsph", "mu", "state", "kernel", "h_over_dp",
                         "n", "eps", "interval", "xy", "xy2") if d in ds.dims]
    ds = ds.transpose(*order, ...)
    ds.attrs.update(material="mu (dim), P = c0^2 (rho - rho0) (4.7), trace_factor 1/3",
                    k_points=int(k_points), refine_iters=int(refine_iters),
                    switch_slope=float(switch_slope))
    return ds


# ----------------------------------------------------------------------------- tables
def _fmt(x, x_max=np.inf):
    """ε_c, or the stable window ε_c–ε_max when it is bounded above."""
    if not np.isfinite(x):
        return "∞"
    lo = f"{x:.3f}" if x < 10 else f"{x:.3g}"
    return lo if not np.isfinite(x_max) else f"{lo}–{x_max:.3f}"


def _material(ds):
    """The first (μ, kernel, h/Δp, n) of the map: the rings' material by default."""
    return ds.isel(mu=0, kernel=0, h_over_dp=0, n=0)


def _label(ds):
    m = _material(ds)
    return (f"μ = {float(m.mu):g} ρ₀c₀², {str(m.kernel.values)}, h = {float(m.h_over_dp):g}Δp, "
            f"n = {float(m.n):g}")


SUMMARY_STATES = ("uniaxial 0.03 @0", "uniaxial 0.03 @45", "uniaxial 0.03 @135", "biaxial 0.03",
                  "pure shear 0.03 @45", "tension 0.03 / compression 0.01 @45")


def summary(ds, *, xsph=0.5, states_shown=SUMMARY_STATES):
    """The condensed table: per state and (lattice, rule), for each treatment of R, the cell
    "ε_c (–ε_max) · γ(0.1) / γ(0.2) · ε_opt" (γ in c₀/Δp)."""
    d0 = _material(ds).sel(xsph=xsph)
    cols = [(lat, rule) for lat in d0.lattice.values for rule in d0.rule.values]
    lines = []
    for R in d0.R.values:
        lines.append(f"\nR {R}, XSPH {xsph:g}, {_label(ds)}: ε_c (–ε_max) · γ(ε=0.1) / "
                     "γ(ε=0.2) · ε_opt (paper: 0.1 fails, 0.15–0.2 works)\n")
        lines.append("| state (σ₁, σ₂ in ρ₀c₀², σ₁ axis) | "
                     + " | ".join(f"{lat} {rule}" for lat, rule in cols) + " |")
        lines.append("|---" * (len(cols) + 1) + "|")
        for st in [s for s in states_shown if s in d0.state.values] or d0.state.values:
            cells = []
            for lat, rule in cols:
                d = d0.sel(lattice=lat, rule=rule, R=R, state=st)
                g = d.growth_max.sel(eps=[0.1, 0.2]).values
                cells.append(f"{_fmt(float(d.eps_crit), float(d.eps_max))} · {g[0]:.3f} / "
                             f"{g[1]:.3f} · {float(d.eps_opt):.2f}")
            lines.append(f"| {st} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table(ds, *, xsph=0.5):
    """The full table: per lattice and R, every state, both rules."""
    d0 = _material(ds).sel(xsph=xsph)
    lines = []
    for lat in d0.lattice.values:
        for R in d0.R.values:
            d = d0.sel(lattice=lat, R=R)
            lines.append(f"\n{lat}, R {R}, XSPH {xsph:g}, {_label(ds)}  (paper: ε = 0.1 fails, "
                         "0.15–0.2 works; γ = max growth rate in c₀/Δp)\n")
            rules = list(d.rule.values)
            lines.append("| state | " + " | ".join(f"ε_c (–ε_max) {r}" for r in rules) + " | "
                         + " | ".join(f"γ {r} ε=0/0.1/0.15/0.2" for r in rules) + " | "
                         + " | ".join(f"ε_opt {r} (γ)" for r in rules) + " |")
            lines.append("|---" * (3 * len(rules) + 1) + "|")
            for s in d.state.values:
                c = [d.sel(rule=r, state=s) for r in rules]
                lines.append(
                    f"| {s} | " + " | ".join(_fmt(float(x.eps_crit), float(x.eps_max)) for x in c)
                    + " | " + " | ".join("/".join(f"{v:.3f}" for v in x.growth_max.sel(
                        eps=list(EPS_REPORT)).values) for x in c)
                    + " | " + " | ".join(f"{float(x.eps_opt):.2f} ({float(x.growth_opt):.3f})"
                                         for x in c) + " |")
    return "\n".join(lines)


#: Units and long names of the saved variables that dispersion.io does not know.
UNITS = {"angle_deg": "degree", "xsph": "1", "sigma1": "rho0 c0^2", "sigma2": "rho0 c0^2",
         "mu": "rho0 c0^2", "stress": "rho0 c0^2", "eps_opt": "1", "growth_opt": "c0/dp"}
LONG_NAMES = {
    "sigma1": "first principal prestress (tension > 0)",
    "sigma2": "second principal prestress (tension > 0)",
    "angle_deg": "axis of sigma1 from the lattice x axis",
    "eps_opt": "smallest eps of the 0.01 scan to 0.6 with the smallest max growth rate",
    "growth_opt": "smallest max growth rate over the eps scan (at eps_opt)",
    "stress": "deviatoric prestress S of the state", "rho_ratio": "density of the state",
    "state": "prestress state", "rule": "artificial-stress rule",
    "R": "artificial stress frozen at the prestress or from the local stress",
    "xsph": "XSPH coefficient (4.14)", "mu": "shear modulus",
}

#: Tiny configuration of the discovery smoke test (tests/test_studies_smoke.py).
SMOKE = ["--quick", "--lattice", "hexagonal", "--rule", "principal", "--scheduler", "sync",
         "--quiet"]


def main(argv=None, *, prog="python -m studies.critical_eps --solid", name="critical_eps"):
    """Command line entry point (``python -m studies.critical_eps --solid --help``);
    ``prog`` names the command, ``name`` the default output folder ``out/<name>``."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true",
                   help="smoke run: 3 states, XSPH 0.5, 8 radial levels, 4 refinement steps")
    p.add_argument("--lattice", nargs="+", default=DEFAULTS["lattice"])
    p.add_argument("--rule", nargs="+", default=DEFAULTS["rule"],
                   help="artificial-stress rules: component (4.13), principal")
    p.add_argument("--R", nargs="+", default=DEFAULTS["R"], help="local and/or frozen")
    p.add_argument("--xsph", nargs="+", default=None,
                   help="XSPH coefficients (default 0.5, the rings'; e.g. --xsph 0.5 0)")
    p.add_argument("--mu", nargs="+", default=[str(v) for v in DEFAULTS["mu"]],
                   help="shear moduli in rho0 c0^2 (values or start:stop:num)")
    p.add_argument("--kernel", nargs="+", default=DEFAULTS["kernel"])
    p.add_argument("--h", nargs="+", default=[str(v) for v in DEFAULTS["h_over_dp"]],
                   help="h/Δp values or start:stop:num")
    p.add_argument("--n", nargs="+", default=[str(v) for v in DEFAULTS["n"]],
                   help="exponents n of f (values or start:stop:num)")
    p.add_argument("--k-points", type=int, default=None,
                   help=f"radial levels of the zone grid (default {DEFAULTS['k_points']})")
    p.add_argument("--refine-iters", type=int, default=None,
                   help=f"golden-section iterations (default {DEFAULTS['refine_iters']})")
    p.add_argument("--growth-tol", type=float, default=DEFAULTS["growth_tol"],
                   help="growth-rate floor in c0/dp (default 1e-3; 0: strict)")
    p.add_argument("--switch-slope", type=float, default=0.0,
                   help="slope of the rule at switch points (0 default, 0.5, 1); see "
                        "dispersion.artificial_stress")
    p.add_argument("--from", dest="source", default=None,
                   help="print the tables of a saved elastic_eps.nc (no computation)")
    add_common_args(p, name=name, local="processes")
    a = p.parse_args(argv)
    try:
        if a.source is not None:
            with xr.open_dataset(a.source, engine="scipy") as f:
                ds = f.load()
            out = None
        else:
            kw = dict(mu=float_range(a.mu, "mu"), kernel=a.kernel,
                      h_over_dp=float_range(a.h, "h_over_dp"), n=float_range(a.n, "n"),
                      lattice=a.lattice, rule=a.rule, R=a.R,
                      xsph=float_range(a.xsph or ["0.5"], "xsph"),
                      k_points=(a.k_points if a.k_points is not None
                                else 8 if a.quick else DEFAULTS["k_points"]),
                      refine_iters=(a.refine_iters if a.refine_iters is not None
                                    else 4 if a.quick else DEFAULTS["refine_iters"]),
                      growth_tol=a.growth_tol, switch_slope=a.switch_slope)
            if any(v not in ("local", "frozen") for v in a.R):
                raise ValueError(f"--R must be local and/or frozen, got {a.R}")
            check(states_list=states(a.quick), **{k: v for k, v in kw.items() if k != "R"})
            out = output_dir(a.out)
            check_scheduler(a.scheduler)
    except ValueError as exc:
        fail(p, exc)
    if a.source is None:
        ds = compute(quick=a.quick, scheduler=a.scheduler or "processes",
                     progress=not a.quiet, **kw)
        params = {"kernel": ",".join(kw["kernel"]), "growth_tol": kw["growth_tol"],
                  "switch_slope": kw["switch_slope"], "k_points": kw["k_points"],
                  "refine_iters": kw["refine_iters"], "eos": MATERIAL["eos"],
                  "trace_factor": MATERIAL["trace_factor"],
                  "direction": ds.attrs.pop("direction"),
                  "eps_tolerance": ds.attrs.pop("eps_tolerance")}
        ds.attrs = {}
        path = save(ds, out / "elastic_eps.nc",
                    title="elastic critical artificial-stress eps over the stress state",
                    source=prog, argv=argv, params=params,
                    comment="Monaghan 2000 sec. 4.3 (rings): eps = 0.1 fails, 0.15 (text) / "
                            "0.2 (Fig. 13) works", units=UNITS, long_names=LONG_NAMES)
        from figures.elastic_figs import elastic_eps_figure
        png = elastic_eps_figure(path, out / "elastic_eps.png")
        print(f"wrote {path} and {png}")
    xs_list = sorted(ds.xsph.values.tolist(), reverse=True)
    for xs in xs_list:
        print(summary(ds, xsph=xs))
    for xs in xs_list:
        print(table(ds, xsph=xs))
    if a.source is not None:
        print(f"\nfrom {a.source}")
    return ds
