"""The elastic group of the cross-check (full set ≈ 141 s in one process).

``python -m studies.cross_check --groups elastic`` runs the ``elastic_lattice_mode`` scene (the
``lattice_mode`` scene with the solid's defaults: one eigenmode of a periodic, prestressed
elastic lattice of the rings' material, μ = 0.22,
h = 1.5Δp, n = 4, ε = 0.2, P = c₀²(ρ − ρ₀) (4.7), continuity density, no viscosity) and
compares the measured ω² (cos ωt / cosh γt fit) with the elastic D(k) of the public
engine, :func:`dispersion.modes` with the scene's :class:`dispersion.Physics`
(:func:`simulate.scenes.lattice_mode.scene_physics`: ``mu``, ``stress``, ``stress_rule``,
``trace_factor``, ``local_R``, ``xsph``), one source of truth.

The cases (``--set full``, default) are the product of

* stress states (principal total stresses σ₁, σ₂ in ρ₀c₀², σ₁ at 30° to the lattice x
  axis, converted to (ρ̄, S̄) by :func:`dispersion.elastic.stress_state`): uniaxial tension
  and compression, biaxial tension and compression, pure shear, and uniaxial tension 0.03
  along x, whose zone-boundary row shear k = (0, π) grows for every ε
  (docs/elastic_dispersion.md, sec. 5) (:data:`STATES`);
* both artificial-stress rules (``component`` (4.13) as printed, ``principal``);
* R frozen at the prestress and R local (the algorithm);
* square and hexagonal lattices (8 × 8 particles);
* XSPH off and ε_X = 0.5;
* four modes: the longitudinal and transverse branch at k = 2π(2/L_x, 1/L_y) and the
  lower branch of the zone-edge modes (4, 2) (square) / (4, 0) (hexagonal) and (0, 4),
  unstable for several states (then ω² < 0 is a growth rate, γ = √−ω²).

A case whose lower zone-edge branch has |ω²| < :data:`MIN_OMEGA2` (a period longer than
280 Δp/c₀) or a complex ω² (flutter, which neither cos nor cosh fits) is recorded as not
run (``status``).  The 30° axes keep the states off the component rule's switch points
(σ̄^ij = 0) except the one along x; the uniaxial states have a zero principal stress,
a switch point of the principal rule.  At a switch point the solver's response to a
Bloch mode is the first harmonic of max(·, 0), slope ½, so the cases on one (R local) are
predicted with ``switch_slope=0.5`` (docs/elastic_dispersion.md, sec. 3).

A case *matches* when |ω²_engine − ω²_measured| ≤ max(1 % |ω²_measured|, 10⁻⁴ (c₀/Δp)²),
the fluid groups' rule (:data:`studies.cross_check.REL_TOL`, ``ABS_TOL``).
Negative controls, from the same runs: the engine with the other trace factor (1/2
instead of 1/3), the other rule and the other R treatment, each on the branch with the
seeded polarisation; where they differ from the prediction by more than the tolerance
they must not match.  ``--table quick``: seven cases for the tests (any other table: the
full set).  The command line (:mod:`studies.cross_check.cli`) writes
``elastic_cross_check.nc`` and the parity figure ``elastic_cross_check.png``
(:func:`figures.cross_check.elastic_parity_plot`, drawn from the saved file) to ``--out``.
"""
from __future__ import annotations

import dataclasses
import itertools
import time
import warnings

import numpy as np
import xarray as xr

import dispersion
import simulate
from dispersion.elastic import stress_state
from dispersion.io import param_attrs
from simulate.scenes import elastic_lattice_mode as scene

from .._common import compute_chunks, print_table
from .cases import ABS_TOL, REL_TOL

__all__ = ["CONTROLS", "MATERIAL", "MIN_OMEGA2", "SETS", "STATES", "case_list", "compute",
           "measure", "print_results", "quick_cases", "summarise", "to_dataset"]

#: The rings' material and the artificial stress (Δp = ρ₀ = c₀ = 1).
MATERIAL = {"mu": 0.22, "h_over_dp": 1.5, "n": 4.0, "eps": 0.2, "trace_factor": 1 / 3,
            "kernel": "cubic_spline", "cells": 8}
#: Stress states: name → ((σ₁, σ₂) principal total stresses in ρ₀c₀², angle of σ₁ in deg).
STATES = {"uniaxial_tension": ((0.02, 0.0), 30.0),
          "uniaxial_tension_x": ((0.03, 0.0), 0.0),
          "uniaxial_compression": ((-0.02, 0.0), 30.0),
          "biaxial_tension": ((0.02, 0.01), 30.0),
          "biaxial_compression": ((-0.02, -0.01), 30.0),
          "pure_shear": ((0.02, -0.02), 30.0)}
RULES = ("component", "principal")
LATTICES = ("square", "hexagonal")
XSPH = (0.0, 0.5)
#: Modes per lattice: (mode, branch, label).
MODES = {"square": (("2,1", "longitudinal", "mid L"), ("2,1", "transverse", "mid T"),
                    ("4,2", "0", "edge low"), ("0,4", "0", "edge y low")),
         "hexagonal": (("2,1", "longitudinal", "mid L"), ("2,1", "transverse", "mid T"),
                       ("4,0", "0", "edge low"), ("0,4", "0", "edge y low"))}
#: Smallest |ω²| run (c₀/Δp)²: a period of 2π/√MIN_OMEGA2 ≈ 280 Δp/c₀.
MIN_OMEGA2 = 5e-4
SETS = ("full", "quick")
RUN = {"periods": 2.0, "steps_per_period": 100, "amplitude": 1e-5}
CONTROLS = ("other_trace", "other_rule", "other_R")


def _stress_string(S):
    return ",".join(repr(float(v)) for v in (S[0, 0], S[0, 1], S[1, 1]))


def _case(state, rule, local_R, lattice, xsph, mode, branch, label):
    (s1, s2), ang = STATES[state]
    rho, S = stress_state([s1, s2], np.radians(ang), mu=MATERIAL["mu"],
                          trace_factor=MATERIAL["trace_factor"])
    sigma = S[0] - float(dispersion.get_eos("linear").pressure(rho[0])) * np.eye(2)
    vals = np.linalg.eigvalsh(sigma) if rule == "principal" else sigma.ravel()
    on_switch = bool(local_R) and bool(np.any(np.abs(vals) < 1e-12 * np.abs(sigma).max()))
    return {"state": state, "sigma1": float(s1), "sigma2": float(s2), "angle_deg": float(ang),
            "rho_ratio": float(rho[0]), "stress": _stress_string(S[0]),
            "stress_rule": rule, "local_R": bool(local_R), "lattice": lattice,
            "xsph": float(xsph), "mode": mode, "branch": branch, "mode_label": label,
            "switch_slope": 0.5 if on_switch else 0.0}


def case_list(set_name="full"):
    """The cases of ``set_name`` (``full``: the product in the module docstring, 384
    cases; ``quick``: :func:`quick_cases`), as dicts of scene parameters and labels.

    Examples
    --------
    >>> len(case_list()), len(case_list("quick"))
    (384, 7)
    """
    if set_name not in SETS:
        raise ValueError(f"unknown set {set_name!r}; choose one of {SETS}")
    if set_name == "quick":
        return quick_cases()
    out = []
    for state, rule, loc, lat, xs in itertools.product(STATES, RULES, (False, True), LATTICES,
                                                       XSPH):
        for mode, branch, label in MODES[lat]:
            out.append(_case(state, rule, loc, lat, xs, mode, branch, label))
    return out


def quick_cases():
    """Seven cases for the default tests: every state, both rules, R frozen and local, both
    lattices, XSPH on and off, stable and growing modes, a switch-point case.

    Examples
    --------
    >>> [c["state"] for c in quick_cases()][:2]
    ['uniaxial_tension', 'pure_shear']
    """
    return [_case("uniaxial_tension", "component", True, "square", 0.0, "2,1",
                  "longitudinal", "mid L"),
            _case("pure_shear", "principal", True, "square", 0.5, "2,1", "transverse",
                  "mid T"),
            _case("pure_shear", "component", False, "square", 0.0, "4,2", "0", "edge low"),
            _case("uniaxial_tension_x", "component", True, "square", 0.5, "0,4", "0",
                  "edge y low"),
            _case("biaxial_tension", "principal", False, "hexagonal", 0.5, "2,1",
                  "longitudinal", "mid L"),
            _case("uniaxial_compression", "principal", True, "hexagonal", 0.0, "2,1",
                  "transverse", "mid T"),
            _case("biaxial_compression", "component", True, "hexagonal", 0.0, "4,0", "0",
                  "edge low")]


def _params(case, **run):
    keys = ("lattice", "rho_ratio", "stress", "stress_rule", "local_R", "xsph", "mode",
            "branch", "switch_slope")
    return simulate.make_params(scene, **{k: case[k] for k in keys},
                                **{k: v for k, v in MATERIAL.items()}, snapshots=1, **run)


def _same_branch(p, kvec, X):
    """The engine's ω² for ``p`` on the branch whose polarisation overlaps X most."""
    w2, pol = scene.scene_modes(p, kvec)
    return complex(w2[int(np.argmax(np.abs(np.real(pol) @ X)))])


def _controls(p, kvec, X):
    other = {"other_trace": dict(trace_factor=0.5 if p.trace_factor != 0.5 else 1 / 3),
             "other_rule": dict(stress_rule="principal" if p.stress_rule == "component"
                                else "component", switch_slope=0.0),
             "other_R": dict(local_R=not p.local_R, switch_slope=0.0)}
    return {name: _same_branch(dataclasses.replace(p, **kw), kvec, X).real
            for name, kw in other.items()}


def measure(case, *, periods=RUN["periods"], steps_per_period=RUN["steps_per_period"],
            amplitude=RUN["amplitude"]):
    """Run one case; return its keys with the prediction, the measurement and the
    controls (a flat dict of scalars)."""
    p = _params(case, periods=periods, steps_per_period=steps_per_period,
                amplitude=amplitude)
    try:
        pl = scene.plan(p)
    except scene.NullModeError as err:       # ω² = 0 to round-off: no period
        return {**case, "local_R": int(case["local_R"]), "omega2_predicted": err.omega2,
                "omega2_predicted_imag": 0.0, "status": "near null"}
    w2 = pl["omega2"]
    row = {**case, "local_R": int(case["local_R"]), "omega2_predicted": w2.real,
           "omega2_predicted_imag": w2.imag, "k": float(np.linalg.norm(pl["kvec"])),
           "kx": float(pl["kvec"][0]), "ky": float(pl["kvec"][1]),
           "growth_max_lattice": pl["growth_max"], "omega_max_lattice": pl["omega_max"]}
    row.update({f"omega2_{c}": v for c, v in _controls(p, pl["kvec"],
                                                         pl["polarisation"]).items()})
    scale = max(abs(w2), 1e-300)
    if abs(w2.imag) > 1e-6 * scale:
        return {**row, "status": "flutter"}
    if abs(w2.real) < MIN_OMEGA2:
        return {**row, "status": "near null"}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ds = simulate.run("elastic_lattice_mode", progress=False, **dataclasses.asdict(p))
    a = ds.attrs
    return {**row, "status": "ok", "omega2_measured": float(a["omega2_measured"]),
            "omega2_measured_fd": float(a["omega2_measured_fd"]),
            "fit_residual": float(a["fit_residual"]), "fit_form": str(a["fit_form"]),
            "dt": float(a["dt"]), "duration": float(a["t_end"]),
            "steps": int(round(float(a["t_end"]) / float(a["dt"]))),
            "run_capped": int(a["run_capped"]), "n_particles": int(a["n_particles"]),
            "wall_time": time.perf_counter() - t0}


def _job(case, opts):
    return measure(case, **opts)


#: (units, long_name) of the saved variables.
FIELDS = {
    "state": (None, "stress state"), "sigma1": ("rho0 c0^2", "principal total stress 1"),
    "sigma2": ("rho0 c0^2", "principal total stress 2"),
    "angle_deg": ("degree", "angle of the sigma1 axis from the lattice x axis"),
    "rho_ratio": ("1", "lattice density rho_bar/rho0 of the state"),
    "stress": (None, "deviatoric prestress S_bar: sxx,sxy,syy (rho0 c0^2)"),
    "stress_rule": (None, "artificial-stress rule"), "local_R": ("1", "1: R local, 0: frozen"),
    "lattice": (None, "lattice"), "xsph": ("1", "XSPH coefficient (4.14)"),
    "mode": (None, "mode indices i,j: k = 2 pi (i/Lx, j/Ly)"),
    "branch": (None, "branch seeded: longitudinal, transverse or index by Re omega^2"),
    "mode_label": (None, "where the mode lies"),
    "switch_slope": ("1", "engine's slope of the rule at a zero principal stress"),
    "status": (None, "ok, flutter (complex omega^2, not run) or near null (not run)"),
    "omega2_predicted": ("(c0/dp)^2", "Re omega^2 of the elastic D(k), dispersion.modes"),
    "omega2_predicted_imag": ("(c0/dp)^2", "Im omega^2 of the elastic D(k)"),
    "omega2_measured": ("(c0/dp)^2", "omega^2 fitted to the mode amplitude (cos/cosh)"),
    "omega2_measured_fd": ("(c0/dp)^2", "omega^2 from second differences -<a a''>/<a^2>"),
    "fit_residual": ("1", "relative rms residual of the fit"),
    "fit_form": (None, "fitted form: cos or cosh"),
    "k": ("1/dp", "wavenumber |k|"), "kx": ("1/dp", "x component of k"),
    "ky": ("1/dp", "y component of k"),
    "growth_max_lattice": ("c0/dp", "fastest growth rate over the box's modes"),
    "omega_max_lattice": ("c0/dp", "largest Re omega over the box's modes"),
    "dt": ("dp/c0", "time step"), "duration": ("dp/c0", "run length"),
    "steps": ("1", "time steps run"), "run_capped": ("1", "1: run cut at max_efold"),
    "n_particles": ("1", "particles"), "wall_time": ("s", "wall-clock time of the run"),
    "rel_err": ("1", "(omega2_predicted - omega2_measured) / |omega2_measured|"),
    "tolerance": ("(c0/dp)^2", "max(rel_tol |omega2_measured|, abs_tol)"),
    "match": ("1", "1 where the engine matches the measurement"),
    "case": ("1", "case index"),
}
for _c, _what in (("other_trace", "the other trace factor (1/2 for 1/3)"),
                  ("other_rule", "the other stress rule"),
                  ("other_R", "the other R treatment (frozen for local)")):
    FIELDS[f"omega2_{_c}"] = ("(c0/dp)^2", f"control: engine omega^2 with {_what}")
    FIELDS[f"rel_err_{_c}"] = ("1", f"control {_c}: relative error against the measurement")
    FIELDS[f"match_{_c}"] = ("1", f"control {_c}: 1 where it matches the measurement")
    FIELDS[f"distinct_{_c}"] = ("1", f"control {_c}: 1 where it differs from the prediction "
                                     "by more than the tolerance")


def to_dataset(rows, *, options):
    """Rows of :func:`measure` → Dataset on dim ``case`` with errors and verdicts."""
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    cols = {}
    for k in keys:
        vals = [r.get(k) for r in rows]
        if any(isinstance(v, str) for v in vals):
            cols[k] = np.asarray(["" if v is None else str(v) for v in vals], dtype=str)
        else:
            cols[k] = np.asarray([np.nan if v is None else v for v in vals], float)
    ds = xr.Dataset({k: ("case", v) for k, v in cols.items()},
                    coords={"case": np.arange(len(rows))})
    ok = ds.status == "ok"
    meas = ds.omega2_measured if "omega2_measured" in ds else ds.omega2_predicted * np.nan
    ds["omega2_measured"] = meas
    scale = np.maximum(np.abs(meas), 1e-300)
    tol = np.maximum(REL_TOL * np.abs(meas), ABS_TOL)
    ds["tolerance"] = tol
    ds["rel_err"] = (ds.omega2_predicted - meas) / scale
    ds["match"] = ((np.abs(ds.omega2_predicted - meas) <= tol) & ok).astype(np.int8)
    for c in CONTROLS:
        w = ds[f"omega2_{c}"]
        ds[f"rel_err_{c}"] = (w - meas) / scale
        ds[f"match_{c}"] = ((np.abs(w - meas) <= tol) & ok).astype(np.int8)
        ds[f"distinct_{c}"] = ((np.abs(w - ds.omega2_predicted) > 2 * tol) & ok).astype(np.int8)
    for name, (units, long_name) in FIELDS.items():
        if name in ds.variables:
            ds[name].attrs.update({"long_name": long_name} | ({"units": units} if units else {}))
    ds.attrs.update({
        "title": "elastic cross-check: the elastic D(k) against the time-domain solver",
        "rel_tol": REL_TOL, "abs_tol": ABS_TOL,
        "match_rule": "|omega2_predicted - omega2_measured| <= max(rel_tol |omega2_measured|,"
                      " abs_tol)",
        "engine": "dispersion.modes(mu, stress, stress_rule, trace_factor, local_R, xsph, "
                  "eos=linear, continuity density)",
        "unit_system": "dp = rho0 = c0 = 1", "comment": "docs/elastic_dispersion.md, sec. 10",
        **param_attrs({**MATERIAL, **options})})
    return ds


def compute(cases, *, scheduler=None, progress=True, **opts):
    """Run every case as an independent dask task; the Dataset of :func:`to_dataset`.

    Examples
    --------
    >>> ds = compute(quick_cases()[:1], scheduler="sync", progress=False)
    >>> int(ds.match[0]), int(ds.distinct_other_trace[0]), int(ds.match_other_trace[0])
    (1, 1, 0)
    """
    if not cases:
        raise ValueError("cases is empty")
    run = {**RUN, **opts}
    rows = compute_chunks(_job, [{"case": c, "opts": run} for c in cases],
                          scheduler=scheduler, progress=progress)
    return to_dataset(rows, options=run)


def summarise(ds):
    """Counts and worst errors: a dict (also stored as ``summary_*`` attrs)."""
    ok = ds.status.values == "ok"
    out = {"cases": int(ds.sizes["case"]), "run": int(ok.sum()),
           "match": int(ds.match.values[ok].sum()),
           "max_rel_err": float(np.nanmax(np.abs(ds.rel_err.values[ok]))) if ok.any()
           else float("nan"),
           "not_run": {s: int((ds.status.values == s).sum()) for s in ("flutter", "near null")}}
    for c in CONTROLS:
        dist = ok & (ds[f"distinct_{c}"].values == 1)
        out[f"{c}_distinct"] = int(dist.sum())
        out[f"{c}_matches_where_distinct"] = int(ds[f"match_{c}"].values[dist].sum())
    return out


def print_results(ds, summ):
    rows = []
    for i in range(ds.sizes["case"]):
        s = ds.isel(case=i)
        if str(s.status.values) != "ok":
            continue
        rows.append([str(s.state.values), str(s.stress_rule.values)[:4],
                     "local" if int(s.local_R) else "frozen", str(s.lattice.values)[:3],
                     float(s.xsph), str(s["mode"].values), str(s.branch.values)[:5],
                     float(s.omega2_predicted), float(s.omega2_measured), float(s.rel_err),
                     float(s.rel_err_other_trace), float(s.rel_err_other_rule),
                     "ok" if int(s.match) else "FAIL"])
    print_table(rows, ["state", "rule", "R", "lat", "xsph", "mode", "branch", "predicted",
                       "measured", "rel err", "t_f=1/2", "other rule", ""])
    ok = ds.status.values == "ok"
    rows = []
    for state, rule, loc in itertools.product(STATES, RULES, (0, 1)):
        m = ok & (ds.state.values == state) & (ds.stress_rule.values == rule) & (
            ds.local_R.values == loc)
        if not m.any():
            continue
        grow = m & (ds.omega2_measured.values < 0)
        rel = np.abs(ds.rel_err.values)
        ctrl = [np.abs(ds[f"rel_err_{c}"].values[m & (ds[f"distinct_{c}"].values == 1)])
                for c in CONTROLS[:2]]
        rows.append([state, rule, "local" if loc else "frozen", int(m.sum()),
                     f"{int(ds.match.values[m].sum())}/{int(m.sum())}",
                     float(rel[m & ~grow].max()) if (m & ~grow).any() else float("nan"),
                     int(grow.sum()),
                     float(rel[grow].max()) if grow.any() else float("nan")]
                    + [float(c.min()) if c.size else float("nan") for c in ctrl])
    print("\nby state, rule and R (both lattices, XSPH 0 and 0.5):")
    print_table(rows, ["state", "rule", "R", "runs", "match", "max rel stable", "growing",
                       "max rel growing", "min rel t_f=1/2", "min rel other rule"])
    print(f"\n{summ['match']}/{summ['run']} run cases within max({REL_TOL:g}|w2|, "
          f"{ABS_TOL:g}); max |rel err| {summ['max_rel_err']:.2e}; not run: "
          f"{summ['not_run']}")
    for c in CONTROLS:
        print(f"control {c}: differs from the prediction in {summ[c + '_distinct']} cases, "
              f"matches the measurement in {summ[c + '_matches_where_distinct']} of them")
