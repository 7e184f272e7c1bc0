"""Are ``disk``, ``expansion_1d``, the lattice-mode runs and the rings unchanged by a refactor?

Save reference runs from one checkout, compare a later one against them::

    PYTHONPATH=/tmp/ref_src python benchmarks/bit_identity.py --save /tmp/ref
    python benchmarks/bit_identity.py --compare /tmp/ref            # bit-identical?
    python benchmarks/bit_identity.py --compare /tmp/ref --rtol 1e-12

Only :func:`simulate.run` is used, so the script runs on old and new code alike.  Each
case is pickled as its Dataset (exact floats).  ``--compare`` checks every data variable
of the reference: the same dims, and values equal bit for bit (NaN = NaN), or within
``--rtol`` of the variable's largest magnitude when given; the reference's numeric attrs
must be equal too (except the time stamp ``history``).  Variables and attrs the new code
adds are listed, not failed.  The coordinate labels of ``dim`` may change (0, 1 → "x", "y"), and a reference variable that
was identically zero may be gone (e.g. ``E_visc`` of a run without viscosity): reported,
not failed.
About 40 s.
"""
from __future__ import annotations

import argparse
import pickle
import sys
import time
from pathlib import Path

import numpy as np

import simulate

CASES = {
    "disk_eps0.2": ("disk", dict(eps=0.2, steps=300)),
    "disk_eps0": ("disk", dict(eps=0.0, steps=300)),
    "disk_leapfrog1": ("disk", dict(eps=0.2, steps=200, integrator="leapfrog1")),
    "disk_midpoint_summation_xsph": ("disk", dict(grid=20, steps=100, integrator="midpoint",
                                                  density="summation", xsph=0.5)),
    "disk_cfl": ("disk", dict(grid=20, steps=100, dt=0.0)),
    "expansion_default": ("expansion_1d", dict()),
    "expansion_hfixed_summation": ("expansion_1d", dict(eps=0.0, h_mode="fixed",
                                                        density="summation", t_end=3.0)),
    "expansion_midpoint": ("expansion_1d", dict(integrator="midpoint", t_end=3.0)),
    "expansion_leapfrog1_fixed_dt": ("expansion_1d", dict(integrator="leapfrog1", t_end=3.0,
                                                          dt=0.01)),
    "lattice_square": ("lattice_mode", dict()),
    "lattice_hexagonal": ("lattice_mode", dict(lattice="hexagonal", cells=12, mode="2,2")),
    "lattice_continuity_frozen": ("lattice_mode", dict(density="continuity", local_R=False,
                                                       eps=0.3, cells=12, mode="3")),
    "lattice_chain": ("lattice_mode", dict(lattice="chain", cells=24, mode="5")),
    "lattice_cubic": ("lattice_mode", dict(lattice="cubic", cells=6, mode="1,1,0",
                                           steps_per_period=50)),
    "elastic_square": ("elastic_lattice_mode", dict(cells=10, periods=0.5)),
    "elastic_principal_xsph": ("elastic_lattice_mode", dict(
        cells=10, mode="1,1", branch="transverse", eps=0.2, stress="0.01,0.005,-0.01",
        stress_rule="principal", xsph=0.5, periods=0.5)),
    "elastic_hexagonal_frozen": ("elastic_lattice_mode", dict(
        lattice="hexagonal", cells=8, mode="2,1", eps=0.2, stress="0.01,0.005,-0.01",
        local_R=False, periods=0.5)),
    "rings_component": ("rings", dict(t_end=4.0)),
    "rings_principal": ("rings", dict(t_end=4.0, stress_rule="principal", eps=0.15)),
}


#: Attrs that record when a run was made, not what it computed (not compared).
VOLATILE_ATTRS = ("history",)


def _run(name):
    scene, kw = CASES[name]
    t0 = time.perf_counter()
    ds = simulate.run(scene, progress=False, **kw)
    return ds, time.perf_counter() - t0


def _equal(a, b, rtol):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False, f"shape {a.shape} != {b.shape}"
    if a.dtype.kind in "fc":
        same_nan = np.array_equal(np.isnan(a), np.isnan(b))
        fa, fb = np.nan_to_num(a), np.nan_to_num(b)
        if rtol == 0:
            ok = same_nan and np.array_equal(fa, fb)
            return ok, "" if ok else f"max |diff| {np.max(np.abs(fa - fb)):.3g}"
        scale = max(float(np.max(np.abs(fa), initial=0.0)), 1e-300)
        err = float(np.max(np.abs(fa - fb), initial=0.0)) / scale
        return same_nan and err <= rtol, f"relative diff {err:.3g}"
    ok = np.array_equal(a, b)
    return ok, "" if ok else "differs"


def compare(ref_dir, rtol=0.0):
    """Compare every saved case with a fresh run; returns the number of failures."""
    failures = 0
    for name in CASES:
        path = Path(ref_dir) / f"{name}.pkl"
        with open(path, "rb") as f:
            ref = pickle.load(f)
        new, t = _run(name)
        bad, notes = [], []
        for var in ref.data_vars:
            if var not in new:
                if ref[var].dtype.kind == "f" and not np.any(ref[var].values):
                    notes.append(f"{var} (all zeros in the reference) not written")
                else:
                    bad.append(f"{var} missing")
                continue
            if ref[var].dims != new[var].dims:
                bad.append(f"{var} dims {ref[var].dims} != {new[var].dims}")
                continue
            ok, msg = _equal(ref[var].values, new[var].values, rtol)
            if not ok:
                bad.append(f"{var}: {msg}")
        for key, val in ref.attrs.items():
            if key in VOLATILE_ATTRS:
                continue
            if key not in new.attrs:
                bad.append(f"attr {key} missing")
            elif isinstance(val, str) or np.asarray(val).dtype.kind not in "fciub":
                if val != new.attrs[key]:
                    bad.append(f"attr {key}: {val!r} != {new.attrs[key]!r}")
            else:
                ok, msg = _equal(val, new.attrs[key], rtol)
                if not ok:
                    bad.append(f"attr {key}: {msg}")
        for c in ref.coords:
            if c in new.coords and not np.array_equal(ref[c].values, new[c].values):
                notes.append(f"coord {c}: {ref[c].values.tolist()} -> {new[c].values.tolist()}")
        extra = sorted(set(new.data_vars) - set(ref.data_vars))
        extra_attrs = sorted(set(new.attrs) - set(ref.attrs))
        if extra:
            notes.append(f"new variables {extra}")
        if extra_attrs:
            notes.append(f"new attrs {extra_attrs}")
        status = "IDENTICAL" if not bad and rtol == 0 else ("OK" if not bad else "DIFFERS")
        print(f"{name:32s} {status:9s} {t:6.2f} s  " + "; ".join(bad + notes))
        failures += bool(bad)
    print(f"{len(CASES) - failures}/{len(CASES)} cases "
          + ("bit-identical" if rtol == 0 else f"within rtol {rtol:g}"))
    return failures


def save(ref_dir):
    Path(ref_dir).mkdir(parents=True, exist_ok=True)
    print(f"simulate from {simulate.__file__}")
    for name in CASES:
        ds, t = _run(name)
        with open(Path(ref_dir) / f"{name}.pkl", "wb") as f:
            pickle.dump(ds, f)
        print(f"{name:32s} saved {t:6.2f} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", metavar="DIR")
    g.add_argument("--compare", metavar="DIR")
    ap.add_argument("--rtol", type=float, default=0.0,
                    help="relative tolerance (of each variable's max |value|); 0: bit-identical")
    a = ap.parse_args(argv)
    if a.save:
        save(a.save)
        return 0
    print(f"simulate from {simulate.__file__}")
    return 1 if compare(a.compare, a.rtol) else 0


if __name__ == "__main__":
    sys.exit(main())
