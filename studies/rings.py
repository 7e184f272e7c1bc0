"""Study: the colliding rubber rings (Monaghan 2000 sec. 4.3, Figs 12–13) over ε, rule and XSPH.

``python -m studies.rings [--cases all|key] [--quick] [--out DIR]`` (default
``out/rings/``) runs the ``rings`` scene at the paper's resolution (Δp = 0.1 cm,
4 392 particles, to t = 140 cm/c₀ = 1 643 μs, ≈ 1–3 min a run on one core) for

* ``all``: ε ∈ {0, 0.05, 0.1, 0.15, 0.2, 0.3} × {component, principal} × XSPH {0.5, 0},
  plus ε = 0.2, XSPH 0.5 with the whole scene rotated by 30° for both rules (26 runs);
* ``key``: ε ∈ {0, 0.1, 0.2} × both rules with XSPH 0.5, ε = 0.2 without XSPH (both
  rules) and the two 30° runs (10 runs);

as independent dask tasks (local processes by default, ``--scheduler tcp://host:port``
for a cluster), each run's Dataset saved (atomically, by :func:`simulate.run`) as
``rings_<case>.nc``.  Per case it prints fragments at maximum compression, the most
fragments and those at the end, the time fragmentation starts and ends against the
time the rings separate, the rebound speed, the diameters 500 and 1000 μs after impact,
the energy drift, the principal tensile stress at maximum compression and the wall time;
the table is saved as ``rings.nc`` (dim ``case``, self-describing) and
``rings_table.txt``, followed by the paper's claims checked one by one
(``rings_claims.txt``) and, for the rotated runs, the distance between the rotated run
mapped back and the unrotated one.  Figures 12–13 analogues, the fragments against
time and ε, and a GIF of ε = 0 and ε = 0.2 side by side (component rule) are drawn from
the saved files (:mod:`figures.rings_figs`).  ``--quick`` runs a coarse version (Δp = 0.4 cm, a
short run: smoke test and a sweep that fits in a few minutes: ``--dp 0.2``).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

import simulate
from dispersion.io import atomic_to_netcdf, atomic_write_text
from figures._io import fmt

from ._common import add_common_args, cli, closing, compute_chunks, connect, fail, output_dir, save
from ._rings_explain import EPS_GROWTH, compression_snapshot, explain, principal_stresses

__all__ = ["SMOKE", "jobs", "main", "run_job", "summarise", "rotation_distance",
           "principal_stresses", "claims", "stops_fracturing"]

#: A tiny run for the smoke test of every study.
SMOKE = ["--quick", "--quiet", "--scheduler", "sync", "--cases", "key"]

EPS_ALL = (0.0, 0.05, 0.1, 0.15, 0.2, 0.3)
RULES = ("component", "principal")
#: Contact: the two rings are in contact while their closest particles are nearer than
#: this many Δp (2h = 3Δp: the kernel support; they start 3Δp apart).
CONTACT_DP = 3.0

_ROW = {  # (units, long_name) of the summary variables, on dim "case"
    "case": (None, "case label"), "file": (None, "the run's netCDF file"),
    "eps": ("1", "artificial-stress coefficient epsilon (4.13)"),
    "stress_rule": (None, "artificial-stress rule"), "xsph": ("1", "XSPH coefficient (4.14)"),
    "rotate": ("degree", "rotation of the whole scene"),
    "fragments_max_compression": ("1", "fragments per ring at maximum compression (larger "
                                       "ring count)"),
    "fragments_max": ("1", "most fragments of a ring over the run"),
    "fragments_end": ("1", "fragments per ring at the end (larger ring count)"),
    "broken_links_max": ("1", "most initial links of a ring longer than link x dp"),
    "crack_opening_max": ("cm", "largest crack opening over the run and both rings"),
    "t_fracture_start": ("cm/c0", "first snapshot with a ring in more than one fragment"),
    "t_fracture_end": ("cm/c0", "last snapshot with a ring in more than one fragment"),
    "t_contact_end": ("cm/c0", "first snapshot after maximum compression with the rings' "
                               f"fragments farther apart than {CONTACT_DP:g} dp"),
    "t_max_compression": ("cm/c0", "time of maximum compression (largest E_el)"),
    "rebound_speed": ("c0", "mean speed of the rings' centres of mass at the end"),
    "restitution": ("1", "relative speed after / before"),
    "diameter_axial_500us": ("cm", "mean horizontal diameter 500 us after impact"),
    "diameter_transverse_500us": ("cm", "mean vertical diameter 500 us after impact"),
    "diameter_axial_1000us": ("cm", "mean horizontal diameter 1000 us after impact"),
    "diameter_transverse_1000us": ("cm", "mean vertical diameter 1000 us after impact"),
    "energy_drift": ("1", "max |E_total - E_total(0)|/E_kin(0) (kinetic + internal + "
                          "elastic - viscous work)"),
    "energy_budget_drift": ("1", "max |E_budget - E_budget(0)|/E_kin(0) (with the work of "
                                 "the deviatoric and artificial stress)"),
    "thermal_fraction": ("1", "viscous heat at the end / E_kin(0)"),
    "sigma1_q50": ("rho0 c0^2", "median largest principal stress (tension > 0) at maximum "
                                "compression"),
    "sigma1_q90": ("rho0 c0^2", "90th percentile of the largest principal stress at maximum "
                                "compression"),
    "sigma1_q99": ("rho0 c0^2", "99th percentile of the largest principal stress at maximum "
                                "compression"),
    "sigma1_max": ("rho0 c0^2", "largest principal stress at maximum compression"),
    "tension_fraction": ("1", "share of particles with sigma1 > 0.01 rho0 c0^2 at maximum "
                              "compression"),
    "wall_time": ("s", "wall time of the run"),
    "n_particles": ("1", "particles"), "steps": ("1", "time steps"),
}


def rotation_distance(ds, ref):
    """How far the rotated run ``ds`` mapped back (rotated by −``rotate``) is from the
    unrotated run ``ref``, per snapshot: max |Rᵀx − x_ref|/Δp and max |RᵀSR − S_ref|
    (ρ₀c₀²).  The particles correspond one to one (the scene rotates its grid)."""
    th = np.radians(float(ds.attrs["param_rotate"]) - float(ref.attrs["param_rotate"]))
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    n = min(ds.sizes["time"], ref.sizes["time"])
    x = ds.x.values[:n] @ R                                   # Rᵀ x for row vectors
    S = np.einsum("ki,tpkl,lj->tpij", R, ds.S.values[:n], R)
    dp = float(ds.attrs["param_dp"])
    dx = np.max(np.linalg.norm(x - ref.x.values[:n], axis=-1), axis=-1) / dp
    dS = np.max(np.abs(S - ref.S.values[:n]), axis=(-3, -2, -1))
    return ds.time.values[:n], dx, dS


def _contact_end(ds, t_mc):
    """First snapshot after ``t_mc`` with the two rings' fragments (debris excluded: a
    particle one ring leaves on the other) farther apart than CONTACT_DP × Δp."""
    from simulate.scenes._rings_analysis import ring_fragments

    if not np.isfinite(t_mc):                       # maximum compression not reached
        return float("nan")
    ring = ds.ring.values
    a = ds.attrs
    dp = float(a["param_dp"])
    for k, t in enumerate(ds.time.values):
        if t <= t_mc:
            continue
        x = ds.x.values[k]
        _, _, keep = ring_fragments(x, ring, 2, float(a["param_link"]), dp,
                                    int(a["param_min_fragment"]))
        d = cKDTree(x[keep & (ring == 0)]).query(x[keep & (ring == 1)], k=1)[0].min()
        if d > CONTACT_DP * dp:
            return float(t)
    return float("nan")


def summarise(ds):
    """The study's summary row (a dict) of one rings Dataset."""
    a = ds.attrs
    times = ds.time.values
    frag = ds.fragments.values
    split = np.flatnonzero((frag > 1).any(axis=1))
    t_mc = float(a["t_max_compression"])
    k = compression_snapshot(ds)
    s1, _, _ = principal_stresses(ds.P.values[k], ds.S.values[k])
    row = {
        "fragments_max_compression": int(np.max(a["fragments_max_compression"])),
        "fragments_max": int(np.max(frag)), "fragments_end": int(np.max(a["fragments_end"])),
        "broken_links_max": int(ds.broken_links.values.max()),
        "crack_opening_max": float(np.max(a["crack_opening_max"])),
        "t_fracture_start": float(times[split[0]]) if split.size else float("nan"),
        "t_fracture_end": float(times[split[-1]]) if split.size else float("nan"),
        "t_contact_end": _contact_end(ds, t_mc), "t_max_compression": t_mc,
        "rebound_speed": float(np.mean(a["rebound_speed"])),
        "restitution": float(a["restitution"]),
        "rebound_reached": int(a.get("rebound_reached", 1)),
        "energy_drift": float(a["energy_drift"]),
        "energy_budget_drift": float(a["energy_budget_drift"]),
        "thermal_fraction": float(a["thermal_fraction_end"]),
        "sigma1_q50": float(np.quantile(s1, 0.5)), "sigma1_q90": float(np.quantile(s1, 0.9)),
        "sigma1_q99": float(np.quantile(s1, 0.99)), "sigma1_max": float(s1.max()),
        "tension_fraction": float(np.mean(s1 > 0.01)),
        "n_particles": int(a["n_particles"]), "steps": int(ds.sizes["step"]) - 1,
    }
    for us in (500, 1000):
        for w in ("axial", "transverse"):
            key = f"diameter_{w}_{us}us"
            row[key] = float(np.mean(a[key])) if key in a else float("nan")
    return row


def run_job(*, case, file, folder, params, threads=1, reuse=False):
    """Run one rings case into ``folder/file`` (atomically) and return its summary row
    (``reuse``: read the file instead if it exists and has the same parameters)."""
    t0 = time.perf_counter()
    path = Path(folder) / file
    ds = None
    if reuse and path.exists():
        with xr.open_dataset(path, engine="scipy") as f:
            same = all(np.isclose(float(f.attrs.get(f"param_{k}", np.nan)), float(v))
                       if not isinstance(v, str) else f.attrs.get(f"param_{k}") == v
                       for k, v in params.items())
            if same:
                ds = f.load()
    if ds is None:
        ds = simulate.run("rings", out=path, progress=False, threads=threads, **params)
        wall = time.perf_counter() - t0
        ds.attrs["wall_time"] = wall
        atomic_to_netcdf(ds, path)
    else:
        wall = float(ds.attrs.get("wall_time", np.nan))
    row = {"case": case, "file": file, "eps": float(params["eps"]),
           "stress_rule": params["stress_rule"], "xsph": float(params["xsph"]),
           "rotate": float(params.get("rotate", 0.0)), "dp": float(ds.attrs["param_dp"])}
    row.update(summarise(ds))
    row["wall_time"] = wall
    return row


def _dp_list(text):
    """``--dp``: one spacing or a comma list (cm)."""
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--dp takes numbers (cm), e.g. 0.1 or 0.1,0.05; "
                                         f"got {text!r}") from None


def _eps_list(text):
    """``--eps``: a comma list of ε ≥ 0."""
    try:
        out = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--eps takes numbers, e.g. 0.2 or 0.2,0.3; got "
                                         f"{text!r}") from None
    bad = [v for v in out if not (np.isfinite(v) and v >= 0)]
    if not out or bad:
        raise argparse.ArgumentTypeError(f"--eps takes numbers >= 0, got {text!r}")
    return out


def resolution_lines(rows):
    """The resolution table: per Δp and ε (principal rule, XSPH 0.5), whether the rings stay
    whole, and from which ε on they do (text lines)."""
    out = ["Does the eps that keeps the rings whole move with resolution? (principal rule, "
           "XSPH 0.5; 'whole' needs the run to reach separation)",
           f"{'dp cm':>6s} {'eps':>5s} {'particles':>9s} {'frag max':>8s} {'frag end':>8s} "
           f"{'t_fr cm/c0':>10s} {'t_sep':>6s} {'restitution':>11s} {'verdict':>12s}"]
    for r in sorted(rows, key=lambda r: (-r["dp"], r["eps"])):
        broke = r["fragments_max"] > 1
        verdict = "fractures" if broke else ("whole" if r["rebound_reached"]
                                             else "not reached")
        tf = ("-" if np.isnan(r["t_fracture_start"]) else
              f"{r['t_fracture_start']:.0f}-{r['t_fracture_end']:.0f}")
        out.append(f"{r['dp']:6g} {r['eps']:5g} {r['n_particles']:9d} {r['fragments_max']:8d} "
                   f"{r['fragments_end']:8d} {tf:>10s} {r['t_contact_end']:6.1f} "
                   f"{fmt(r['restitution'], '.3f', 'n/a'):>11s} {verdict:>12s}")
    for d in sorted({r["dp"] for r in rows}, reverse=True):
        e = stops_fracturing([r for r in rows if r["dp"] == d], "principal")
        out.append(f"dp = {d:g} cm: whole from eps = "
                   f"{fmt(e, 'g', 'none of the sweep (or not reached)')}")
    return out


def _label(eps, rule, xsph, rotate):
    return f"eps{eps:g}_{rule}_xsph{xsph:g}" + (f"_rot{rotate:g}" if rotate else "")


def check_case_options(cases, dp, eps):
    """ValueError unless ``dp`` (several spacings: the resolution set only) and ``eps``
    (not with the key set, which has its own) fit the case set."""
    dps = [] if dp is None else np.atleast_1d(dp)
    if len(dps) > 1 and cases != "resolution":
        raise ValueError(f"several --dp values ({','.join(f'{float(v):g}' for v in dps)}) go "
                         "with --cases resolution only")
    if eps is not None and cases == "key":
        raise ValueError("--eps goes with --cases all or resolution (key has its own ε)")


def jobs(*, cases="all", quick=False, dp=None, t_end=None, eps=None):
    """The runs of the study: a list of ``run_job`` keyword dicts (without ``folder``).

    Examples
    --------
    >>> len(jobs()), len(jobs(cases="key")), jobs(cases="key")[0]["case"]
    (26, 10, 'eps0_component_xsph0.5')
    """
    if cases not in CASE_SETS:
        raise ValueError(f"--cases must be one of {', '.join(CASE_SETS)}, got {cases!r}")
    base = {}
    if quick:
        base.update(dp=0.4, t_end=12.0, snapshot_every=1.0)
    if t_end is not None:
        base["t_end"] = float(t_end)
    dps = [None] if dp is None else [float(v) for v in np.atleast_1d(dp)]
    if cases == "resolution":            # the ε that keeps the rings whole, per Δp
        out = []
        for d in (dps if dp is not None else [0.1, 0.05, 0.025]):
            for e in (RESOLUTION_EPS if eps is None else eps):
                label = _label(e, "principal", 0.5, 0.0) + f"_dp{d:g}"
                out.append(dict(case=label, file=f"rings_{label}.nc",
                                params=dict(base, dp=d, eps=e, stress_rule="principal",
                                            xsph=0.5, rotate=0.0)))
        return out
    check_case_options(cases, dp, eps)
    if dps[0] is not None:
        base["dp"] = dps[0]
    if cases == "all":
        grid = [(e, r, x, 0.0) for x in (0.5, 0.0) for r in RULES
                for e in (EPS_ALL if eps is None else eps)]
    else:
        grid = ([(e, r, 0.5, 0.0) for r in RULES for e in (0.0, 0.1, 0.2)]
                + [(0.2, r, 0.0, 0.0) for r in RULES])
    grid += [(0.2, r, 0.5, 30.0) for r in RULES]
    out = []
    for e, r, x, rot in grid:
        label = _label(e, r, x, rot)
        out.append(dict(case=label, file=f"rings_{label}.nc",
                        params=dict(base, eps=e, stress_rule=r, xsph=x, rotate=rot)))
    return out


def _table(rows):
    head = (f"{'case':32s} {'fr@mc':>5s} {'frmax':>5s} {'frend':>5s} {'t_fr':>11s} "
            f"{'t_sep':>6s} {'v_reb':>6s} {'Dx500':>6s} {'Dy500':>6s} {'Dx1000':>6s} "
            f"{'Dy1000':>6s} {'dE':>8s} {'s1_q99':>7s} {'wall':>6s}")
    lines = [head]
    for r in rows:
        tf = ("-" if np.isnan(r["t_fracture_start"]) else
              f"{r['t_fracture_start']:.0f}-{r['t_fracture_end']:.0f}")
        lines.append(f"{r['case']:32s} {r['fragments_max_compression']:5d} "
                     f"{r['fragments_max']:5d} {r['fragments_end']:5d} {tf:>11s} "
                     f"{r['t_contact_end']:6.1f} {r['rebound_speed']:6.4f} "
                     f"{r['diameter_axial_500us']:6.2f} {r['diameter_transverse_500us']:6.2f} "
                     f"{r['diameter_axial_1000us']:6.2f} "
                     f"{r['diameter_transverse_1000us']:6.2f} {r['energy_drift']:8.2e} "
                     f"{r['sigma1_q99']:7.4f} {r['wall_time']:6.0f}")
    lines.append("fr@mc, frmax, frend: fragments of the more broken ring at maximum "
                 "compression, at most, at the end; t_fr: first-last snapshot with a ring in "
                 "pieces (cm/c0); t_sep: end of contact (cm/c0); v_reb: rebound speed (c0, "
                 "paper 0.059 in); Dx, Dy: horizontal/vertical diameter (cm) 500/1000 us after "
                 "impact; dE: energy drift / E_kin(0); s1_q99: 99th percentile of the largest "
                 "principal stress at maximum compression (rho0 c0^2); wall: s.")
    return "\n".join(lines)


#: The case sets of the study (``--cases``).
CASE_SETS = ("all", "key", "resolution")
#: ε of the resolution set (principal rule, XSPH 0.5): 0.15 fails late and 0.2 works at
#: Δp = 0.1 cm — does that move with Δp?
RESOLUTION_EPS = (0.1, 0.15, 0.2)


#: The verdict of a claim about the rebound in a run that ended before it.
NOT_REACHED = "not reached (the rings have not separated by t_end)"


def claims(rows):
    """The paper's claims checked one by one on the rows (text lines)."""
    by = {(r["eps"], r["stress_rule"], r["xsph"], r["rotate"]): r for r in rows}

    def broke(r):
        return r["fragments_max"] > 1

    def heals(r):
        return broke(r) and r["fragments_end"] == 1

    out = []
    for rule in RULES:
        r0 = by.get((0.0, rule, 0.5, 0.0))
        if r0:
            verdict = "yes" if broke(r0) else "NO" if r0["rebound_reached"] else NOT_REACHED
            out.append(f"[{rule}] eps=0 fractures (fragments later reattach): "
                       f"fragments max {r0['fragments_max']}, end {r0['fragments_end']} -> "
                       f"{verdict}{', reattach' if heals(r0) else ''}")
        r1 = by.get((0.1, rule, 0.5, 0.0))
        if r1:
            closes = broke(r1) and r1["t_fracture_end"] < r1["t_contact_end"]
            verdict = ("yes" if closes else "NO") if np.isfinite(r1["t_contact_end"]) else \
                NOT_REACHED
            out.append(f"[{rule}] eps=0.1 one small fracture that closes before the rings "
                       f"separate: fragments max {r1['fragments_max']}, fracture "
                       f"{r1['t_fracture_start']:.0f}-{r1['t_fracture_end']:.0f}, contact "
                       f"ends {r1['t_contact_end']:.1f}, crack opening "
                       f"{r1['crack_opening_max']:.3f} cm -> {verdict}")
        for e in (0.15, 0.2):
            r = by.get((e, rule, 0.5, 0.0))
            if r:
                verdict = ("NO" if broke(r) else "yes") if r["rebound_reached"] else \
                    ("NO (fractured)" if broke(r) else NOT_REACHED)
                out.append(f"[{rule}] eps={e:g} bounces without fracture: fragments max "
                           f"{r['fragments_max']}, rebound "
                           f"{fmt(r['rebound_speed'], '.4f', 'not reached')} c0 -> "
                           f"{verdict}")
        rx, rn = by.get((0.2, rule, 0.5, 0.0)), by.get((0.2, rule, 0.0, 0.0))
        if rx and rn:
            if broke(rx) or (rn["rebound_reached"] and not broke(rn)):
                verdict = "NO"                  # XSPH breaks too, or none breaks without it
            elif broke(rn) and rx["rebound_reached"]:
                verdict = "yes"
            else:                               # a whole run ended before separation
                verdict = NOT_REACHED
            out.append(f"[{rule}] XSPH needed even with eps=0.2: fragments max with XSPH "
                       f"{rx['fragments_max']}, without {rn['fragments_max']} -> {verdict}")
        rr = by.get((0.2, rule, 0.5, 30.0))
        if rx and rr:
            out.append(f"[{rule}] rotated 30 deg: fragments max {rr['fragments_max']} vs "
                       f"{rx['fragments_max']}, Dx1000 {rr['diameter_axial_1000us']:.3f} vs "
                       f"{rx['diameter_axial_1000us']:.3f} cm, rebound "
                       f"{rr['rebound_speed']:.4f} vs {rx['rebound_speed']:.4f} c0")
    return out


def _rotation_lines(folder, rows):
    out = []
    for rule in RULES:
        a = [r for r in rows if r["stress_rule"] == rule and r["rotate"] == 30.0]
        b = [r for r in rows if r["stress_rule"] == rule and r["rotate"] == 0.0
             and r["eps"] == 0.2 and r["xsph"] == 0.5]
        if not (a and b):
            continue
        with xr.open_dataset(folder / a[0]["file"], engine="scipy") as ds, \
                xr.open_dataset(folder / b[0]["file"], engine="scipy") as ref:
            t, dx, dS = rotation_distance(ds, ref)
        picks = [int(np.argmin(np.abs(t - tt))) for tt in (t[1], 0.25 * t[-1], 0.5 * t[-1],
                                                           t[-1])]
        out.append(f"[{rule}] rotated run mapped back vs unrotated: max |dx|/dp = "
                   + ", ".join(f"{dx[k]:.2e} (t={t[k]:.0f})" for k in picks)
                   + "; max |dS| = " + ", ".join(f"{dS[k]:.2e}" for k in picks))
    return out


def _summary(rows):
    data = {}
    for k, (units, long_name) in _ROW.items():
        vals = [r[k] for r in rows]
        arr = np.asarray(vals, dtype=str if isinstance(vals[0], str) else float)
        data[k] = ("case_index", arr, {"long_name": long_name} | ({"units": units} if units
                                                                 else {}))
    return xr.Dataset(data, coords={"case_index": ("case_index", np.arange(len(rows)),
                                                   {"long_name": "run index", "units": "1"})})


def _figures(folder, rows):
    import matplotlib.pyplot as plt

    from dispersion.io import atomic_savefig
    from figures import rings_figs as F

    files = {(r["eps"], r["stress_rule"], r["xsph"], r["rotate"]): folder / r["file"]
             for r in rows}
    for rule in RULES:
        for key, fn, name in (((0.0, rule, 0.5, 0.0), F.fig12, f"fig12_eps0_{rule}.png"),
                              ((0.2, rule, 0.5, 0.0), F.fig13, f"fig13_eps0.2_{rule}.png"),
                              ((0.2, rule, 0.0, 0.0), F.fig13, f"fig13_eps0.2_{rule}_noxsph.png"),
                              ((0.1, rule, 0.5, 0.0), F.fig13, f"fig13_eps0.1_{rule}.png")):
            if key in files:
                fig = fn(files[key])
                atomic_savefig(fig, folder / name)
                plt.close(fig)
    fig = F.fragments_figure([folder / r["file"] for r in rows if r["rotate"] == 0.0])
    atomic_savefig(fig, folder / "fragments.png")
    plt.close(fig)
    pair = [files.get((e, "component", 0.5, 0.0)) for e in (0.0, 0.2)]
    if all(pair):
        F.animation(*pair, folder / "rings_eps0_eps0.2.gif")


def main(argv=None):
    """Command line (``python -m studies.rings --help``); returns the table rows."""
    ap = argparse.ArgumentParser(prog="python -m studies.rings",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="all", choices=CASE_SETS,
                    help="all (26 runs, ≈ 50 min on 2 cores; the default), key (10 runs) or "
                         "resolution (eps 0.1, 0.15, 0.2, principal rule, XSPH 0.5 at each "
                         "--dp; default dp 0.1,0.05,0.025 cm: ≈ 2.2 CPU-hours, of which "
                         "0.1,0.05 take 23 CPU-min)")
    ap.add_argument("--quick", action="store_true",
                    help="coarse and short (dp 0.4 cm, t_end 12 cm/c0): smoke test")
    ap.add_argument("--dp", type=_dp_list, default=None,
                    help="grid spacing (cm; default 0.1); with --cases resolution a comma "
                         "list, e.g. 0.1,0.05")
    ap.add_argument("--eps", type=_eps_list, default=None,
                    help="artificial-stress coefficients, a comma list, e.g. 0.2,0.3 "
                         "(default: the case set's; resolution: 0.1,0.15,0.2)")
    ap.add_argument("--t-end", type=float, default=None, help="end time (cm/c0; default 140)")
    ap.add_argument("--threads", type=int, default=1, help="threads of each run (default 1)")
    ap.add_argument("--no-explain", action="store_true",
                    help="skip the critical-eps evaluation at the rings' stress states")
    ap.add_argument("--reuse", action="store_true",
                    help="read a case's rings_<case>.nc instead of running it if it exists "
                         "with the same parameters (wall time then NaN)")
    add_common_args(ap, name="rings", local="processes")
    args = ap.parse_args(argv)
    try:
        folder = output_dir(args.out)
        for name in ("dp", "t_end"):
            for v in np.atleast_1d(getattr(args, name) if getattr(args, name) is not None
                                   else []):
                if not (np.isfinite(v) and v > 0):
                    raise ValueError(f"--{name.replace('_', '-')} must be a positive "
                                     f"number, got {v!r}")
        if args.threads < 1:
            raise ValueError(f"--threads must be >= 1, got {args.threads!r}")
        check_case_options(args.cases, args.dp, args.eps)
        scheduler = connect(args.scheduler or "processes")
    except ValueError as exc:
        fail(ap, exc)
    todo = jobs(cases=args.cases, quick=args.quick, dp=args.dp, t_end=args.t_end,
                eps=args.eps)
    with closing(scheduler):
        rows = compute_chunks(run_job, [dict(j, folder=str(folder), threads=args.threads,
                                             reuse=args.reuse)
                                        for j in todo],
                              scheduler=scheduler, progress=not args.quiet)
    text = _table(rows)
    extra = (resolution_lines(rows) if args.cases == "resolution"
             else claims(rows) + _rotation_lines(folder, rows))
    if args.quick or args.dp is not None or args.t_end is not None:
        warn = ("NOTE: not the paper's run (--quick / --dp / --t-end): the verdicts below "
                "are for this coarse or short run only, not a test of the paper's claims")
        extra = [warn] + extra
    print(text)
    print("\n".join(extra))
    atomic_write_text(text + "\n", folder / "rings_table.txt")
    atomic_write_text("\n".join(extra) + "\n", folder / "rings_claims.txt")
    save(_summary(rows), folder / "rings.nc", source="python -m studies.rings", argv=argv,
         title="Monaghan (2000) section 4.3 colliding rubber rings: sweep summary",
         params={"cases": args.cases, "quick": args.quick,
                 "dp": (",".join(f"{v:g}" for v in args.dp) if args.dp is not None
                        else (0.4 if args.quick else 0.1)),
                 "t_end": args.t_end if args.t_end is not None else (12.0 if args.quick
                                                                     else 140.0)},
         comment="one run per row; each run's own Dataset is the file named in 'file'; "
                 "units of the rings scene (cm, c0 = 852 m/s, rho0; 1 cm/c0 = 11.74 us)")
    _figures(folder, rows)
    text = "" if args.no_explain else _explain(folder, rows, quick=args.quick, argv=argv)
    if text:
        print(text)
        atomic_write_text(text + "\n", folder / "rings_explained.txt")
    return rows


def stops_fracturing(rows, rule, xsph=0.5):
    """The smallest ε of the sweep from which on (every larger ε too) no ring breaks
    (NaN if none, or if a run above it is whole only because it ended before the rings
    separated)."""
    rs = sorted((r for r in rows if r["stress_rule"] == rule and r["xsph"] == xsph
                 and r["rotate"] == 0.0), key=lambda r: r["eps"])
    out = float("nan")
    for r in reversed(rs):
        if r["fragments_max"] > 1:
            break
        if not r["rebound_reached"]:        # whole so far, but the rings have not separated:
            return float("nan")             # it may still break (undecided)
        out = r["eps"]
    return out


def _explain(folder, rows, *, quick, argv):
    """The rings explained: ε_c at the tension states of the ε = 0.2, XSPH 0.5 runs."""

    parts, lines = [], []
    for rule in (("principal",) if quick else RULES):
        r = [r for r in rows if r["stress_rule"] == rule and r["eps"] == 0.2
             and r["xsph"] == 0.5 and r["rotate"] == 0.0]
        if not r:
            continue
        with xr.open_dataset(folder / r[0]["file"], engine="scipy") as ds:
            ex = explain(ds.load(), quick=quick)
        parts.append(ex)
        dp = float(ds.attrs["param_dp"])
        lines.append(f"run eps=0.2 {rule} rule, XSPH 0.5, t = {ex.attrs['t_state']:.1f} "
                     f"(maximum compression): {ex.attrs['tension_share']:.0%} of the "
                     f"particles in tension (sigma1 > 0.005), of these "
                     f"{ex.attrs['axis_share']:.0%} within 15 deg of a grid axis, "
                     f"{ex.attrs['diagonal_share']:.0%} within 15 deg of a diagonal")
        for a, q in enumerate(ex["quantile"].values):
            for b, ang in enumerate(ex.angle.values):
                cells = []
                for c, ru in enumerate(ex.rule.values):
                    g = ex.growth_max.values[a, b, c]
                    cells.append(f"{ru}: eps_c {ex.eps_crit.values[a, b, c]:.3g}, growth "
                                 + "/".join(f"{v:.3f}" for v in g))
                lines.append(f"  q{q * 100:.0f} sigma1 {ex.sigma1.values[a]:.4f} sigma2 "
                             f"{ex.sigma2.values[a]:+.4f} @{ang:.0f} deg: " + "; ".join(cells))
        lines.append(f"  (growth in c0/dp at eps = {'/'.join(f'{e:g}' for e in EPS_GROWTH)}; "
                     f"1 cm/c0 = {1 / dp:g} dp/c0)")
    for rule in RULES:
        e = stops_fracturing(rows, rule)
        lines.append(f"the sweep stops fracturing from eps = "
                     f"{fmt(e, 'g', 'not reached (no eps whole to separation)')} "
                     f"({rule} rule, XSPH 0.5)")
    if parts:
        ds = xr.concat(parts, dim="run", combine_attrs="drop")
        for name in ds.variables:                  # concat keeps the first part's attrs
            if name in parts[0].variables:         # of some variables only: restore all
                ds[name].attrs = dict(parts[0][name].attrs)
        ds = ds.assign_coords(run=("run", [p.attrs["run_stress_rule"] for p in parts],
                                   {"long_name": "stress rule of the eps = 0.2 run"}))
        ds["t_state"] = ("run", [p.attrs["t_state"] for p in parts],
                         {"units": "cm/c0", "long_name": "time of the state (maximum "
                                                         "compression)"})
        for k in ("tension_share", "axis_share", "diagonal_share"):
            ds[k] = ("run", [p.attrs[k] for p in parts], {"units": "1", "long_name": k})
        save(ds, folder / "rings_explained.nc", source="python -m studies.rings", argv=argv,
             title="rings explained: elastic critical eps at the rings' tension states",
             params={"quick": quick, "lattice": "square", "h_over_dp": 1.5, "n": 4.0,
                     "growth_tol": 1e-3})
    return "\n".join(lines)


if __name__ == "__main__":
    cli(main, "python -m studies.rings")
