"""Critical artificial-stress ε for the rubber rings' material (issue 13), ≈ 5 min.

``python -m studies.elastic_eps`` maps the elastic critical ε (prototype
:func:`dispersion.elastic_critical.elastic_critical_eps`, whole Brillouin zone) and the
maximum growth rate at ε = 0, 0.1, 0.15, 0.2 for the rings' material of Monaghan (2000)
sec. 4.3 — μ = 0.22 ρ₀c₀², P = c₀²(ρ − ρ₀) (4.7), cubic spline, h = 1.5Δp, n = 4 — on the
square and hexagonal lattices, for both artificial-stress rules, R frozen and local, XSPH
0 and 0.5, over representative stress states (uniaxial tension 0.01–0.05 ρ₀c₀² at several
angles to the lattice axes, biaxial tension, pure shear, tension with compression).  It
saves ``elastic_eps.nc`` and prints the table beside the paper's "0.1 fails, 0.15–0.2
works".  ``--quick`` is a smoke run (coarse grid, three states, XSPH 0.5 only).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import xarray as xr

from dispersion.elastic_critical import elastic_critical_eps

MATERIAL = dict(mu=0.22, kernel="cubic_spline", h_over_dp=1.5, n=4, eos="linear",
                trace_factor=1 / 3)
EPS_REPORT = (0.0, 0.1, 0.15, 0.2)


def states(quick=False):
    """(label, σ₁, σ₂, angle of σ₁ in degrees) of the mapped stress states (total stress)."""
    out = []
    if quick:
        return [("uniaxial 0.03 @0", 0.03, 0.0, 0.0), ("uniaxial 0.03 @45", 0.03, 0.0, 45.0),
                ("pure shear 0.03 @45", 0.03, -0.03, 45.0)]
    for s in (0.01, 0.03, 0.05):
        for a in (0.0, 15.0, 30.0, 45.0, 135.0):
            out.append((f"uniaxial {s:g} @{a:g}", s, 0.0, a))
    out += [("biaxial 0.01", 0.01, 0.01, 0.0), ("biaxial 0.03", 0.03, 0.03, 0.0),
            ("pure shear 0.03 @0", 0.03, -0.03, 0.0), ("pure shear 0.03 @45", 0.03, -0.03, 45.0),
            ("tension 0.03 / compression 0.01 @0", 0.03, -0.01, 0.0),
            ("tension 0.03 / compression 0.01 @45", 0.03, -0.01, 45.0)]
    return out


def compute(*, quick=False, k_grid=48, refine_iters=4, lattices=("square", "hexagonal"),
            xsph_values=(0.0, 0.5), switch_slope=0.0, progress=True):
    """The map as an xarray Dataset with dims (lattice, rule, R, xsph, state[, eps])."""
    st = states(quick)
    principal = np.array([[s1, s2] for _, s1, s2, _ in st])
    angle = np.radians([a for *_, a in st])
    combos = [(lat, rule, R, xs) for lat in lattices for rule in ("component", "principal")
              for R in ("frozen", "local") for xs in xsph_values]
    parts = {}
    t0 = time.time()
    for i, (lat, rule, R, xs) in enumerate(combos):   # loop over 16 models; states vectorised
        ds = elastic_critical_eps(principal=principal, angle=angle, stress_rule=rule,
                                  local_R=(R == "local"), xsph=xs, lattice=lat,
                                  eps=list(EPS_REPORT), k_grid=k_grid,
                                  refine_iters=refine_iters, switch_slope=switch_slope,
                                  **MATERIAL)
        parts[(lat, rule, R, xs)] = ds
        if progress:
            print(f"\r[{i + 1}/{len(combos)}] {time.time() - t0:.0f} s", end="", file=sys.stderr)
    if progress:
        print(file=sys.stderr)
    keep = ["eps_crit", "eps_crit_strict", "eps_max", "k_crit", "direction_crit", "eps_opt",
            "growth_opt", "growth_max"]
    arr = xr.concat([xr.concat([xr.concat([xr.concat([parts[(lat, rule, R, xs)][keep]
                                                      for xs in xsph_values], "xsph")
                                           for R in ("frozen", "local")], "R")
                                for rule in ("component", "principal")], "rule")
                     for lat in lattices], "lattice")
    first = parts[combos[0]]
    arr = arr.assign_coords(lattice=list(lattices), rule=["component", "principal"],
                            R=["frozen", "local"], xsph=list(xsph_values),
                            state=[s[0] for s in st])
    arr["sigma1"] = ("state", principal[:, 0], {"units": "rho0 c0^2"})
    arr["sigma2"] = ("state", principal[:, 1], {"units": "rho0 c0^2"})
    arr["angle_deg"] = ("state", np.degrees(angle), {"long_name": "axis of σ₁ from x"})
    arr["rho_ratio"] = ("state", first.rho_ratio.values)
    arr.attrs = {k: v for k, v in first.attrs.items()
                 if k not in ("stress_rule", "local_R", "xsph", "stress", "lattice")}
    arr.attrs["switch_slope"] = float(switch_slope)
    arr.attrs.update(title="elastic critical artificial-stress ε, rings' material (issue 13)",
                     paper="Monaghan 2000 sec. 4.3: eps = 0.1 fails, 0.15 (text) / 0.2 "
                           "(Fig. 13) works", command="python -m studies.elastic_eps")
    return arr


def _fmt(x, x_max=np.inf):
    """ε_c, or the stable window ε_c–ε_max when it is bounded above."""
    if not np.isfinite(x):
        return "∞"
    return f"{x:.3f}" if not np.isfinite(x_max) else f"{x:.3f}–{x_max:.3f}"


def table(ds, *, xsph=0.5):
    """Markdown table: per state, ε_c and growth rates for both rules (one lattice/R each)."""
    lines = []
    for lat in ds.lattice.values:
        for R in ds.R.values:
            d = ds.sel(lattice=lat, R=R, xsph=xsph)
            lines.append(f"\n{lat}, R {R}, XSPH {xsph:g}  (paper: ε = 0.1 fails, 0.15–0.2 "
                         "works; γ = max growth rate in c₀/Δp)\n")
            lines.append("| state (σ₁, σ₂ in ρ₀c₀², σ₁ axis) | ε_c (–ε_max) comp. | "
                         "ε_c (–ε_max) princ. | "
                         "γ comp. ε=0/0.1/0.15/0.2 | γ princ. ε=0/0.1/0.15/0.2 | "
                         "ε_opt comp. (γ) | ε_opt princ. (γ) |")
            lines.append("|---|---|---|---|---|---|---|")
            for s in d.state.values:
                c, p = d.sel(rule="component", state=s), d.sel(rule="principal", state=s)

                def g(x):
                    return "/".join(f"{v:.3f}" for v in x.growth_max.values)
                lines.append(f"| {s} | {_fmt(float(c.eps_crit), float(c.eps_max))} | "
                             f"{_fmt(float(p.eps_crit), float(p.eps_max))} | "
                             f"{g(c)} | {g(p)} | {float(c.eps_opt):.3f} "
                             f"({float(c.growth_opt):.3f}) | {float(p.eps_opt):.3f} "
                             f"({float(p.growth_opt):.3f}) |")
    return "\n".join(lines)


SUMMARY_STATES = ("uniaxial 0.03 @0", "uniaxial 0.03 @45", "uniaxial 0.03 @135", "biaxial 0.03",
                  "pure shear 0.03 @45", "tension 0.03 / compression 0.01 @45")


def summary(ds, *, xsph=0.5):
    """The condensed table: per state and (lattice, rule), R local and frozen, the cell
    "ε_c (–ε_max) · γ(0.1) / γ(0.2) · ε_opt" (γ in c₀/Δp)."""
    cols = [(lat, rule) for lat in ds.lattice.values for rule in ds.rule.values]
    lines = []
    for R in ("local", "frozen"):
        lines.append(f"\nR {R}, XSPH {xsph:g}: ε_c (–ε_max) · γ(ε=0.1) / γ(ε=0.2) · ε_opt "
                     "(paper: 0.1 fails, 0.15–0.2 works)\n")
        lines.append("| state | " + " | ".join(f"{lat} {rule}" for lat, rule in cols) + " |")
        lines.append("|---" * (len(cols) + 1) + "|")
        for st in SUMMARY_STATES:
            if st not in ds.state.values:
                continue
            cells = []
            for lat, rule in cols:
                d = ds.sel(lattice=lat, rule=rule, R=R, xsph=xsph, state=st)
                g = d.growth_max.sel(eps=[0.1, 0.2]).values
                cells.append(f"{_fmt(float(d.eps_crit), float(d.eps_max))} · {g[0]:.3f} / "
                             f"{g[1]:.3f} · {float(d.eps_opt):.2f}")
            lines.append(f"| {st} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: Units and long names of the saved variables that dispersion.io does not know.
UNITS = {"angle_deg": "degree", "xsph": "1", "sigma1": "rho0 c0^2", "sigma2": "rho0 c0^2"}
LONG_NAMES = {
    "sigma1": "first principal prestress (tension > 0)",
    "sigma2": "second principal prestress (tension > 0)",
    "angle_deg": "axis of sigma1 from the x axis",
    "growth_opt": "smallest max growth rate over eps (at eps_opt)",
    "state": "prestress state", "rule": "artificial-stress rule",
    "R": "artificial stress frozen at the prestress or from the local stress",
    "xsph": "XSPH coefficient (4.14)",
}

#: Tiny configuration of the discovery smoke test (tests/test_studies_smoke.py).
SMOKE = ["--quick"]


def main(argv=None):
    """Command line entry point (``python -m studies.elastic_eps --help``)."""
    from studies._common import add_common_args, fail, output_dir, save

    parser = argparse.ArgumentParser(prog="python -m studies.elastic_eps", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="smoke run: 3 states, 16-grid")
    parser.add_argument("--k-grid", type=int, default=None,
                        help="zone grid points per reciprocal axis (default 48; 16 quick)")
    parser.add_argument("--xsph", type=float, default=None, choices=(0.0, 0.5),
                        help="print only this XSPH coefficient (default: both)")
    parser.add_argument("--switch-slope", type=float, default=0.0,
                        help="slope of the rule at switch points (0 default, 0.5, 1); see "
                             "dispersion.artificial_stress")
    add_common_args(parser, name="elastic_eps", scheduler=False)
    parser.add_argument("--from", dest="source", default=None,
                        help="print the tables of a saved elastic_eps.nc (no computation)")
    args = parser.parse_args(argv)
    try:
        if args.k_grid is not None and (args.k_grid < 4 or args.k_grid % 2):
            raise ValueError(f"--k-grid must be an even integer >= 4, got {args.k_grid}")
        if not 0.0 <= args.switch_slope <= 1.0:
            raise ValueError(f"--switch-slope must be in [0, 1], got {args.switch_slope}")
        out = output_dir(args.out) if args.source is None else None
    except ValueError as exc:
        fail(parser, exc)
    if args.source is not None:
        ds = xr.open_dataset(args.source, engine="scipy").load()
        path = args.source
    else:
        k_grid = args.k_grid or (16 if args.quick else 48)
        ds = compute(quick=args.quick, k_grid=k_grid, refine_iters=1 if args.quick else 4,
                     xsph_values=(0.5,) if args.quick else (0.0, 0.5),
                     switch_slope=args.switch_slope, progress=not args.quiet)
        title = ds.attrs.pop("title")
        ds.attrs.pop("command", None)
        paper = ds.attrs.pop("paper", None)
        for key in ("units", "reference", "prototype"):      # described by save() itself
            ds.attrs.pop(key, None)
        params = {k: ds.attrs.pop(k) for k in list(ds.attrs)}
        path = save(ds, out / "elastic_eps.nc", title=title,
                    source="python -m studies.elastic_eps", argv=argv, params=params,
                    comment=paper, units=UNITS, long_names=LONG_NAMES)
        from figures.elastic_figs import elastic_eps_figure
        png = elastic_eps_figure(path, out / "elastic_eps.png")
        print(f"wrote {png}")
    xs_list = [args.xsph] if args.xsph is not None else sorted(ds.xsph.values, reverse=True)
    for xs in xs_list:
        print(summary(ds, xsph=xs))
    for xs in xs_list:
        print(table(ds, xsph=xs))
    print(f"\nsaved {path}" if args.source is None else f"\nfrom {path}")
    return ds


if __name__ == "__main__":
    main()
