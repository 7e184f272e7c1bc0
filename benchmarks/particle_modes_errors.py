"""The measured errors of the particle operator's checks (the solid, variable h), recorded.

    python -m benchmarks.particle_modes_errors [--out FILE]

For every case of ``tests/test_particle_modes_solid.py``: the supercell's eigenvalue
mismatch against the engine's elastic D(k) (relative to max|λ|; the test asserts 1e-12),
and for the disordered solid max|D − D_FD|/max|D| against the solver's own acceleration
under the linear-from-rest seeding (the test asserts 1e-6), the other rule's miss (the
negative control) and the asymmetry max|D − Dᵀ|/max|D|, and against the independent
reference SPH; the seeded growth of the disordered solid's fastest mode; for the
variable-h cases of
``tests/test_particle_modes.py`` the supercell and solver errors and those of the fixed-h
operator (negative controls).  The numbers come from the test modules' own helpers, so
they are those the tests assert on.  Written to ``docs/particle_modes_errors.json``
(quoted by ``docs/particle_modes.md``; not a timing, so not under ``benchmarks/results``,
whose files make the performance page).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from benchmarks.saved import HERE, command, write_atomic

RESULTS = os.path.join(HERE, "docs", "particle_modes_errors.json")


def _sparse_vs_dense(t):
    """The sparse-dense test's state: its flutter pairs (unstable, Re λ > 0) among the
    fastest 20, how many eigenvalues have Re λ < 0, and the fastest 20 growth rates of the
    dense solve, of the full sparse solve and of the smallest-real-part Arnoldi alone."""
    import importlib

    import numpy as np

    from dispersion.particles import configuration, particle_dynamical_matrix, particle_physics
    pm = importlib.import_module("dispersion.particle_modes")
    x, box, m, rho, S = t._disordered_solid(seed=4, cells=12)
    ph = particle_physics(eos="linear", mu=t.MU, eps=0.2, stress_rule="principal")
    cf = configuration(x, mass=m, h=t.H, dp=1.0, box=box, rho=rho - 0.03, kernel=ph.kernel,
                       density=ph.density_rule, solid=True, stress=S)
    D, _ = particle_dynamical_matrix(cf, ph)
    dense, _ = pm._eigen(D, None)
    full, _ = pm._eigen(D, 20, flutter=True)
    sr, _ = pm._eigen(D, 20, flutter=False)
    w = dense[:20]
    flutter = w[(w.real > 0) & (np.abs(w.imag) > 1e-3)]
    return {"flutter_pairs": [[float(z.real), float(z.imag)] for z in flutter],
            "n_re_negative": int(np.sum(dense.real < 0)), "n_modes": int(dense.size),
            "growth_dense": pm.growth_of(w).tolist(), "growth_sparse": pm.growth_of(full).tolist(),
            "growth_sr_only": pm.growth_of(sr).tolist()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=RESULTS, help="results file (JSON)")
    a = ap.parse_args(argv)
    sys.path.insert(0, os.path.join(HERE, "tests"))
    import test_particle_modes_solid as t
    c0 = time.process_time()
    supercells = []
    for case in t.SUPERCELLS:
        err, scale = t.supercell_error(*case)
        supercells.append({"case": dict(zip(("lattice", "stress_rule", "local_R", "xsph",
                                             "density"), case)),
                           "rel_error": err, "max_abs_lambda": scale})
        print("supercell", case, f"{err:.2e}", flush=True)
    solver = []
    for case in t.DISORDERED:
        err, other, asym = t.solver_jacobian_errors(*case)
        solver.append({"case": dict(zip(("stress_rule", "local_R", "xsph", "density"), case)),
                       "rel_error": err, "other_rule_rel_error": other, "asymmetry": asym})
        print("solver FD", case, f"{err:.2e} (other rule {other:.2e}, asym {asym:.2e})",
              flush=True)
    reference = []
    for case in t.REFERENCE:
        err = t.reference_jacobian_error(*case)
        reference.append({"case": dict(zip(("stress_rule", "local_R", "xsph"), case)),
                          "rel_error": err})
        print("reference SPH FD", case, f"{err:.2e}", flush=True)
    rate, sigma = t.seeded_growth()
    print("seeded solid growth", f"{rate:.6g} against {sigma:.6g}", flush=True)
    import test_particle_modes as f
    variable = []
    for case in f.VARIABLE:
        err, fixed, scale = f.variable_supercell_error(*case)
        variable.append({"case": dict(zip(("lattice", "rho_ratio", "local_R", "xsph",
                                           "dp_follows_h", "eos"), case)),
                         "rel_error": err, "fixed_h_rel_error": fixed, "max_abs_lambda": scale})
        print("variable-h supercell", case, f"{err:.2e} (fixed h {fixed:.2e})", flush=True)
    variable_fd = []
    for follows in (False, True):
        err, fixed = f.variable_solver_errors(follows)
        variable_fd.append({"dp_follows_h": follows, "rel_error": err,
                            "fixed_h_rel_error": fixed})
        print("variable-h solver FD", follows, f"{err:.2e} (fixed h {fixed:.2e})", flush=True)
    write_atomic(a.out, {"command": command("benchmarks.particle_modes_errors", argv),
                         "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                         "cpu_s": time.process_time() - c0, "fd_delta": t.DELTA,
                         "supercells": supercells, "solver_fd": solver,
                         "reference_fd": reference, "sparse_vs_dense": _sparse_vs_dense(t),
                         "seeded_growth": {"measured": rate, "predicted": sigma,
                                           "rel_error": rate / sigma - 1},
                         "variable_h_supercells": variable, "variable_h_solver_fd": variable_fd})
    print(f"results written to {a.out}")


if __name__ == "__main__":
    main()
