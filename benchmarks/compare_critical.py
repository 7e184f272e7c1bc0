"""Compare two critical-ε maps (``critical_eps.nc``) to the search's stated tolerance.

    python -m benchmarks.compare_critical REF.nc NEW.nc [--witness-every N]

Checks, for the every-branch and the per-branch stable sets of every (lattice, model,
h/Δp, n, ρ̄): the same number of stable intervals, the same unbounded ends (inf) and
unused slots (NaN), and every finite end within EPS_TOL·max(1, ε) of the reference; and
that every witness of NEW is genuine: ``dispersion.omega2`` at ``witness_kvec`` and
``witness_eps`` grows (every N-th witness with ``--witness-every N``).  Prints the
counts and the worst |difference|/tolerance; exit status 1 if any check fails.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def _ends(ref, new, name, tol):
    a, b = ref[name].values, new[name].values
    n = max(a.shape[-1], b.shape[-1])
    pad = [(0, 0)] * (a.ndim - 1)
    a = np.pad(a, pad + [(0, n - a.shape[-1])], constant_values=np.nan)
    b = np.pad(b, pad + [(0, n - b.shape[-1])], constant_values=np.nan)
    same_kind = (np.isnan(a) == np.isnan(b)) & (np.isinf(a) == np.isinf(b))
    fin = np.isfinite(a) & np.isfinite(b)
    with np.errstate(invalid="ignore"):
        err = np.where(fin, np.abs(a - b) / (tol * np.maximum(1.0, np.abs(a))), 0.0)
    return int((~same_kind).sum()), int((err > 1).sum()), float(err.max()), int(fin.sum())


def _growth_at(kvec, eps, **kw):
    import dispersion

    lat = dispersion.get_lattice(kw["lattice"])
    kvec = np.asarray(kvec, float)[:lat.dim]
    kk = float(np.linalg.norm(kvec))
    direction = float(np.arctan2(kvec[1], kvec[0])) if lat.dim == 2 else kvec / kk
    w = dispersion.omega2(kk, direction=direction, eps=float(eps), **kw)
    w = np.asarray(w.values if hasattr(w, "values") else w, complex).ravel()
    return float(np.abs(np.sqrt(w).imag).max())


def _witnesses(ds, every):
    """(checked, not growing) over every witnessed end of ds."""
    checked = bad = 0
    i = 0
    for sfx in ("", "_branch"):
        kv, ew = ds["witness_kvec" + sfx], ds["witness_eps" + sfx]
        ok = ds["end_witnessed" + sfx].values
        e = ew.values
        for idx in zip(*np.nonzero(np.isfinite(e) & (ok == 1))):
            i += 1
            if (i - 1) % every:
                continue
            sel = dict(zip(ew.dims, idx))
            kw = dict(kernel=str(ds.attrs.get("param_kernel", "cubic_spline")),
                      lattice=str(ds.lattice.values[sel["lattice"]]),
                      model=str(ds.model.values[sel["model"]]),
                      h_over_dp=float(ds.h_over_dp.values[sel["h_over_dp"]]),
                      n=float(ds.n.values[sel["n"]]),
                      rho_ratio=float(ds.rho_ratio.values[sel["rho_ratio"]]))
            k = kv.isel(sel).values
            checked += 1
            if not _growth_at(k, e[idx], **kw) > 0:
                bad += 1
                print("  not growing:", kw, idx, k, e[idx])
    return checked, bad


def main(argv=None):
    import xarray as xr

    from dispersion.critical.eps_window import EPS_TOL

    ap = argparse.ArgumentParser(prog="python -m benchmarks.compare_critical",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("ref")
    ap.add_argument("new")
    ap.add_argument("--witness-every", type=int, default=1,
                    help="check every N-th witness of NEW (default 1: all; 0: none)")
    a = ap.parse_args(argv)
    if a.witness_every < 0:
        print(f"--witness-every must be >= 0, got {a.witness_every}", file=sys.stderr)
        return 2
    ref, new = xr.open_dataset(a.ref), xr.open_dataset(a.new)
    fail = False
    for name in ("n_stable_intervals", "n_stable_intervals_branch"):
        x, y = ref[name].values, new[name].values
        d = int((~((x == y) | (np.isnan(x) & np.isnan(y)))).sum())
        print(f"{name}: {d} of {ref[name].size} differ")
        fail |= d > 0
    for name in ("stable_start", "stable_end", "stable_start_branch", "stable_end_branch",
                 "eps_crit", "eps_max", "eps_crit_branch", "eps_max_branch"):
        kind, beyond, worst, nfin = _ends(ref, new, name, EPS_TOL)
        print(f"{name}: {nfin} finite ends, {kind} differ in NaN/inf, {beyond} beyond "
              f"tolerance, worst |diff|/tol = {worst:.3g}")
        fail |= kind > 0 or beyond > 0
    for sfx in ("", "_branch"):
        ok_r = np.nansum(ref["end_witnessed" + sfx].values == 0)
        ok_n = np.nansum(new["end_witnessed" + sfx].values == 0)
        print(f"unwitnessed ends{sfx}: ref {int(ok_r)}, new {int(ok_n)}")
        fail |= ok_n > ok_r
    if a.witness_every:
        checked, bad = _witnesses(new, a.witness_every)
        print(f"witnesses checked with dispersion.omega2: {checked}, not growing: {bad}")
        fail |= bad > 0
    print("FAIL" if fail else "OK")
    return 1 if fail else 0


if __name__ == "__main__":
    sys.exit(main())
