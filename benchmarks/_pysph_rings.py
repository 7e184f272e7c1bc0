"""PySPH's rubber-rings example at a given resolution, step and end time (run by the
python of a separate environment that has PySPH; imports nothing of this project).

``python _pysph_rings.py OUT.npz DX_M DT_S TF_S PFREQ WORKDIR``: subclasses the example's
application (pysph.examples.solid_mech.rings, Gray, Monaghan & Swift 2001 scheme:
``ElasticSolidsScheme``, artificial stress ε = 0.3, XSPH 0.5, α = β = 1, cubic spline,
h = 1.5Δx, EPEC integrator), changing only Δx, dt and t_f; times the solve (after set-up,
which compiles), and writes every saved snapshot's arrays, SI units, to OUT.npz with the
wall time.  One thread (no ``--openmp``).
"""
import glob
import json
import os
import sys
import time

import numpy as np


def main(out, dx, dt, tf, pfreq, workdir):
    from pysph.examples.solid_mech.rings import Rings
    from pysph.solver.utils import load

    class Matched(Rings):
        def initialize(self):
            super().initialize()
            self.dx, self.dt, self.tf = dx, dt, tf
            self.h = self.hdx * self.dx

        def create_scheme(self):
            s = super().create_scheme()
            s.configure_solver(dt=self.dt, tf=self.tf, pfreq=pfreq)
            return s

    outdir = os.path.join(workdir, "rings_output")
    app = Matched(fname="rings", output_dir=outdir)
    app.setup(["--detailed-output", "-q", "--pfreq", str(pfreq), "--tf", repr(tf),
               "--timestep", repr(dt)])
    t0, c0 = time.perf_counter(), time.process_time()
    app.solve()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    files = sorted(glob.glob(os.path.join(outdir, "rings_*.npz"))
                   + glob.glob(os.path.join(outdir, "rings_*.hdf5")),
                   key=lambda f: int(f.rsplit("_", 1)[1].split(".")[0]))
    arrays = {k: [] for k in ("x", "y", "u", "v", "rho", "m", "s00", "s01", "s11", "s22")}
    times, gid = [], None
    for f in files:
        data = load(f)
        pa = data["arrays"]["solid"]
        order = np.argsort(pa.gid) if "gid" in pa.properties else np.arange(pa.get_number_of_particles())
        times.append(float(data["solver_data"]["t"]))
        for k in arrays:
            arrays[k].append(np.asarray(pa.get(k))[order])
        gid = order
    c0_ref = float(app.particles[0].c0_ref[0])
    np.savez(out, t=np.array(times), c0=c0_ref, dx=dx, dt=dt, wall=wall, cpu=cpu,
             n=len(gid), steps=int(round(tf / dt)), G=float(app.particles[0].G[0]),
             **{k: np.array(v) for k, v in arrays.items()})
    print(json.dumps({"wall": wall, "cpu": cpu, "snapshots": len(times), "n": len(gid)}))


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], float(a[1]), float(a[2]), float(a[3]), int(a[4]), a[5])
