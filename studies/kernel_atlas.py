"""Study: the kernel atlas — tensile and pairing instability for every kernel, lattice and neighbour number (docs/kernel_atlas.md; cost: python -m benchmarks.bench_atlas).

``python -m studies.kernel_atlas`` answers, for every kernel (M4 cubic, M5 quartic, M6
quintic, Wendland C2/C4/C6, Gaussian) × lattice (chain; square, hexagonal; simple cubic,
bcc, fcc) × neighbour number N_H (the continuum (4π/3)H³n in 3D, πH²n in 2D, 2Hn in 1D,
H = support × h; :meth:`dispersion.lattices.Lattice.neighbour_number`) × state × h rule:

* ``tension`` — Tait (2.2), γ = 7, ρ̄/ρ₀ = 0.95 (P̄ < 0), n = 4: the growth without
  artificial pressure, ε_c and the stable ε set with it (:func:`dispersion.critical_eps`,
  R from the local pressure, the whole Brillouin zone);
* ``ideal_gas`` — polytropic P = ρ₀c₀²/γ (ρ/ρ₀)^γ, γ = 5/3, ρ̄ = ρ₀ (P̄ = 0.6 ρ₀c₀²);
* ``tait_compressed`` — Tait, γ = 7, ρ̄/ρ₀ = 1.05 (P̄ ≈ 0.058 ρ₀c₀²);

the positive-pressure states with ε = 0 and no 0.01 term (2.9), i.e. no artificial
pressure at all.  Each is done with h fixed and with grad-h and summation density
(``h_mode="grad_h"``, the formulation of Dehnen & Aly 2012).  Stored: the fastest growth
rate (c₀/Δp) per polarisation (longitudinal = pairing/tensile clumping, transverse),
the fastest mode's polarisation and |k|, and the kernel's Fourier-transform sign
(:func:`dispersion.kernel_fourier`).  Writes ``kernel_atlas.nc``, the figure
``kernel_atlas.png`` (:mod:`figures.kernel_atlas`) and ``kernel_atlas_table.txt`` to
``--out`` (default ``out/kernel_atlas/``) and prints the table: per kernel and dimension,
the N_H free of pairing (both positive-pressure states, every lattice of that dimension)
and curable in tension (finite ε_c), with the ε it needs there.  docs/kernel_atlas.md.

``--onset`` computes instead the pairing onset in N_H per kernel, lattice and h rule
(ideal gas, longitudinal branch): a 4 % scan of the atlas's N_H range and a bisection of
its first stable→unstable step to ``--onset-rtol`` (1 %) (:mod:`studies._atlas_onset`),
saved to ``kernel_atlas_onset.nc``; ``--claims`` on that file prints its table again.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import xarray as xr

import dispersion
from dispersion.io import atomic_write_text

from ._atlas_onset import ONSET_RTOL
from ._common import (
    add_common_args,
    check_scheduler,
    compute_chunks,
    fail,
    output_dir,
    print_table,
    save,
)

__all__ = ["DEFAULTS", "QUICK", "STATES", "compute", "table_rows", "main"]

#: Every kernel of the engine (:data:`dispersion.KERNELS`).
ATLAS_KERNELS = tuple(dispersion.KERNELS)
LATTICES = ("chain", "square", "hexagonal", "cubic", "bcc", "fcc")

#: The states: (EOS, ρ̄/ρ₀, γ, with artificial pressure?).
STATES = {
    "tension": dict(eos="tait", rho_ratio=0.95, gamma=7.0, ap=True),
    "ideal_gas": dict(eos="polytropic", rho_ratio=1.0, gamma=5.0 / 3.0, ap=False),
    "tait_compressed": dict(eos="tait", rho_ratio=1.05, gamma=7.0, ap=False),
}
#: The smoothing rules the atlas compares (of :data:`dispersion.physics.H_MODES`): h fixed,
#: and grad-h with the summation density as Dehnen & Aly (2012) use it.
ATLAS_H_MODES = ("fixed", "grad_h")
#: Smallest support radius of the N_H grid (Δp): just beyond the first shell, so that
#: W(Δp) > 0 and f = W/W(Δp) is defined.
H_MIN = 1.15
#: A growth rate at or below this (c₀/Δp: one e-folding in 10⁴ Δp/c₀) counts as stable.
GROWTH_TOL = 1e-4

DEFAULTS = {
    "kernel": list(ATLAS_KERNELS),                  # kernels
    "lattice": list(LATTICES),                # lattices
    "n_max": {1: 24.0, 2: 120.0, 3: 400.0},   # largest N_H per dimension
    "points": 12,                             # N_H values per lattice (geometric)
    "n": 4.0,                                 # artificial-pressure exponent (tension)
    "k_points": 12,                           # radial levels of the zone grid
    "n_directions": {1: 1, 2: 6, 3: 4},       # zone-grid directions per dimension
    "refine_iters": 8,                        # golden-section iterations
    "h_mode": list(ATLAS_H_MODES),
}
#: --quick: three kernels, one lattice per dimension, four N_H.
QUICK = dict(kernel=["cubic_spline", "quartic", "wendland_c2"],
             lattice=["chain", "square", "cubic"], points=4, k_points=8, refine_iters=4,
             n_directions={1: 1, 2: 4, 3: 3})

#: A tiny run for the smoke test of every study.
SMOKE = ["--kernel", "cubic_spline", "wendland_c2", "--lattice", "chain", "square",
         "--points", "2", "--k-points", "6", "--refine-iters", "2", "--h-mode", "fixed",
         "--scheduler", "sync", "--quiet"]


def n_grid(dim, lattices, n_max, points):
    """The N_H grid of one dimension (shared by its lattices): geometric from the largest
    N_H(H_MIN) of those lattices to ``n_max``."""
    lo = max(float(dispersion.get_lattice(lt).neighbour_number(H_MIN)) for lt in lattices)
    if n_max <= lo:
        raise ValueError(f"n_max={n_max!r} in {dim}D must exceed the smallest neighbour "
                         f"number {lo:.3g} (support radius {H_MIN} dp)")
    return np.geomspace(lo, n_max, points)


def state_groups(states=tuple(STATES)):
    """The states solved together: those with one EOS and γ, in one
    :func:`dispersion.critical_eps` call over their ρ̄ (the lattice sums and the zone
    search shared).  All are solved without the 0.01 positive-pressure term (2.9): the
    positive-pressure states have none by definition, and a tension state (ρ̄ < ρ₀,
    P̄ < 0) gives it nothing to act on — the same numbers with or without it."""
    groups = {}
    for st in states:
        s = STATES[st]
        if s["ap"] and not s["rho_ratio"] < 1:
            raise ValueError(f"state {st!r}: artificial pressure needs rho_ratio < 1")
        groups.setdefault((s["eos"], s["gamma"]), []).append(st)
    return [tuple(g) for g in groups.values()]


def _job(*, kernel, lattice, h_over_dp, h_mode, states, n, k_points, n_directions,
         refine_iters):
    """The atlas outputs of one kernel, lattice and h rule for a group of states
    (:func:`state_groups`): ``{state: {name: array over h_over_dp}}``."""
    s0 = STATES[states[0]]
    rho = np.array([STATES[st]["rho_ratio"] for st in states], dtype=float)
    kw = dict(kernel=kernel, lattice=lattice, h_over_dp=np.atleast_1d(h_over_dp), n=n,
              eps=0.0, rho_ratio=rho, gamma=s0["gamma"], eos=s0["eos"], model="full",
              k_points=k_points, n_directions=n_directions, refine_iters=refine_iters,
              positive_term=False)
    if h_mode != "fixed":
        kw.update(h_mode=h_mode, density="summation")
    full = dispersion.critical_eps(**kw)
    return {st: _outputs(full.isel(rho_ratio=i), lattice, STATES[st]["ap"])
            for i, st in enumerate(states)}


def _outputs(ds, lattice, ap):
    """The atlas variables of one state from its critical_eps Dataset (dim h_over_dp)."""
    lat = dispersion.get_lattice(lattice)
    branches = list(ds.branch.values)
    il = branches.index("longitudinal")
    gv = np.atleast_2d(ds.growth_max_branch.transpose("h_over_dp", "branch").values)
    rows = np.arange(gv.shape[0])
    glong = gv[:, il]
    tr = [i for i, b in enumerate(branches) if b != "longitudinal"]
    it = np.array(tr)[np.argmax(gv[:, tr], axis=1)] if tr else np.full(rows.size, il)
    gtrans = gv[rows, it] if tr else np.zeros_like(glong)
    fast = (gtrans > glong).astype(int)                 # 1: a transverse branch is fastest
    kv = ds.kvec_unstable_branch.transpose("h_over_dp", "branch", "xyz").values
    kfast = np.atleast_3d(kv)[rows, np.where(fast == 1, it, il), :lat.dim]
    # |k| of the fastest mode and |k|/k_BZ along its direction (nan where stable)
    kabs = np.linalg.norm(kfast, axis=-1)
    good = np.isfinite(kabs) & (kabs > 0)
    khat = np.where(good[:, None], kfast / np.where(good, kabs, 1.0)[:, None], 0.0)
    khat[~good, 0] = 1.0
    kbz = lat.brillouin_kmax(khat)
    grow = np.maximum(glong, gtrans)
    stable = grow <= GROWTH_TOL
    kabs = np.where(stable, np.nan, kabs)
    out = {"growth": grow, "growth_longitudinal": glong, "growth_transverse": gtrans,
           "fastest_polarisation": np.where(stable, -1, fast).astype(np.int8),
           "fastest_k": kabs, "fastest_k_zone": np.where(stable, np.nan, kabs / kbz)}
    if ap:
        out.update(eps_crit=np.atleast_1d(ds.eps_crit.values),
                   eps_max=np.atleast_1d(ds.eps_max.values),
                   n_stable_intervals=np.atleast_1d(ds.n_stable_intervals.values)
                   .astype(np.int16))
    else:
        nan = np.full(glong.shape, np.nan)
        out.update(eps_crit=nan, eps_max=nan, n_stable_intervals=np.zeros(glong.shape,
                                                                           np.int16))
    return out


def compute(*, kernel=DEFAULTS["kernel"], lattice=DEFAULTS["lattice"],
            n_max=DEFAULTS["n_max"], points=DEFAULTS["points"], n=DEFAULTS["n"],
            k_points=DEFAULTS["k_points"], n_directions=DEFAULTS["n_directions"],
            refine_iters=DEFAULTS["refine_iters"], h_mode=DEFAULTS["h_mode"],
            scheduler=None, progress=True) -> xr.Dataset:
    """The atlas as one Dataset (dims kernel, lattice, h_mode, state, point).

    ``point`` indexes the N_H grid of each lattice's dimension (coordinate ``N_H``); the
    h/Δp of each kernel is ``h_over_dp`` = H/support.

    Examples
    --------
    >>> ds = compute(kernel=["wendland_c2"], lattice=["chain"], points=2, k_points=6,
    ...              refine_iters=2, h_mode=["fixed"], scheduler="sync", progress=False)
    >>> ds.growth.dims
    ('kernel', 'lattice', 'h_mode', 'state', 'point')
    """
    kernels = [dispersion.get_kernel(k).name for k in kernel]
    lats = [dispersion.get_lattice(lt) for lt in lattice]
    for hm in h_mode:
        if hm not in ATLAS_H_MODES:
            raise ValueError(f"h_mode must be among {ATLAS_H_MODES}, got {hm!r}")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 1:
        raise ValueError(f"points must be a positive integer, got {points!r}")
    dims = sorted({lt.dim for lt in lats})
    grids = {d: n_grid(d, [lt.name for lt in lats if lt.dim == d], float(n_max[d]), points)
             for d in dims}
    H = np.array([lt.support_for_neighbours(grids[lt.dim]) for lt in lats])   # (lat, point)
    count = np.array([lt.neighbour_number(H[i], count=True) for i, lt in enumerate(lats)])
    hop = np.array([[H[i] / dispersion.get_kernel(k).radius for i in range(len(lats))]
                    for k in kernels])                                         # (ker, lat, pt)
    jobs, keys = [], []
    for a, k in enumerate(kernels):
        for b, lt in enumerate(lats):
            for hm in h_mode:
                for group in state_groups():
                    keys.append((a, b, hm))
                    jobs.append(dict(kernel=k, lattice=lt.name, h_over_dp=hop[a, b],
                                     h_mode=hm, states=group, n=float(n),
                                     k_points=k_points,
                                     n_directions=int(n_directions[lt.dim]),
                                     refine_iters=refine_iters))
    parts = compute_chunks(_job, jobs, scheduler=scheduler, progress=progress)
    shape = (len(kernels), len(lats), len(h_mode), len(STATES), points)
    first = next(iter(parts[0].values()))
    names = list(first)
    data = {nm: np.zeros(shape, dtype=np.asarray(first[nm]).dtype) for nm in names}
    for (a, b, hm), part in zip(keys, parts):
        for st, out in part.items():
            for nm in names:
                data[nm][a, b, list(h_mode).index(hm), list(STATES).index(st)] = out[nm]
    dv = ("kernel", "lattice", "h_mode", "state", "point")
    ds = xr.Dataset({nm: (dv, v) for nm, v in data.items()},
                    coords={"kernel": kernels, "lattice": [lt.name for lt in lats],
                            "h_mode": list(h_mode), "state": list(STATES),
                            "point": np.arange(points),
                            "N_H": (("lattice", "point"), np.array([grids[lt.dim]
                                                                     for lt in lats])),
                            "N_H_count": (("lattice", "point"), count.astype(np.int32)),
                            "support_radius": (("lattice", "point"), H),
                            "h_over_dp": (("kernel", "lattice", "point"), hop),
                            "lattice_dim": ("lattice", [lt.dim for lt in lats])})
    ft = {d: [dispersion.kernel_fourier(k, d) for k in kernels] for d in (1, 2, 3)}
    ds["fourier_negative"] = (("kernel", "fourier_dim"),
                              np.array([[int(ft[d][a].negative) for d in (1, 2, 3)]
                                        for a in range(len(kernels))], np.int8))
    ds["fourier_min"] = (("kernel", "fourier_dim"),
                         np.array([[ft[d][a].min_value for d in (1, 2, 3)]
                                   for a in range(len(kernels))]))
    ds["fourier_first_zero"] = (("kernel", "fourier_dim"),
                                np.array([[ft[d][a].first_zero for d in (1, 2, 3)]
                                          for a in range(len(kernels))]))
    ds = ds.assign_coords(fourier_dim=[1, 2, 3])
    _describe_vars(ds)
    ds.attrs.update({
        "title": "kernel atlas: tensile and pairing instability over kernel, lattice, N_H",
        "study": "python -m studies.kernel_atlas",
        "states": "; ".join(f"{k}: eos={v['eos']} rho_ratio={v['rho_ratio']} "
                            f"gamma={v['gamma']:.6g} "
                            + (f"artificial pressure n={n:g} (eps_crit)" if v["ap"] else
                               "eps=0, no 0.01 term")
                            for k, v in STATES.items()),
        "growth_tol": GROWTH_TOL, "support_radius_min": H_MIN, "n": float(n),
        "k_points": int(k_points), "refine_iters": int(refine_iters),
        "n_directions": repr({int(d): int(v) for d, v in n_directions.items()}),
        "n_max": repr({int(d): float(v) for d, v in n_max.items()}),
        "model": "full, R from the local pressure, whole Brillouin zone",
        "polarisation_codes": "0 longitudinal, 1 transverse, -1 stable",
        "N_H_definition": "particles inside the support radius H = support*h, self "
                          "included; N_H continuum c_d H^d n (c_d = 2, pi, 4pi/3), "
                          "N_H_count on the lattice",
        "units": "lengths in dp, k in 1/dp, growth in c0/dp, rho0 = c0 = dp = 1",
        "reference": "Monaghan 2000 sec. 3; Dehnen & Aly 2012 MNRAS 425, 1068 secs. 3-5; "
                     "docs/kernel_atlas.md",
    })
    return ds


def _describe_vars(ds):
    meta = {
        "growth": ("c0/dp", "fastest growth rate over the zone at eps = 0"),
        "growth_longitudinal": ("c0/dp", "fastest growth of the longitudinal branch"),
        "growth_transverse": ("c0/dp", "fastest growth of the transverse branches"),
        "fastest_polarisation": ("1", "polarisation of the fastest mode"),
        "fastest_k": ("1/dp", "|k| of the fastest mode"),
        "fastest_k_zone": ("1", "|k| of the fastest mode / zone boundary along k"),
        "eps_crit": ("1", "smallest stabilising eps (tension; inf: none)"),
        "eps_max": ("1", "end of the stable eps interval from eps_crit"),
        "n_stable_intervals": ("1", "number of stable eps intervals"),
        "fourier_negative": ("1", "kernel Fourier transform negative somewhere"),
        "fourier_min": ("1", "minimum of the kernel Fourier transform (W~(0) = 1)"),
        "fourier_first_zero": ("1", "first zero of W~ in kh (nan: none)"),
        "N_H": ("1", "neighbour number, continuum c_d H^d n"),
        "N_H_count": ("1", "particles within the support radius on the lattice"),
        "support_radius": ("dp", "support radius H = support*h"),
        "h_over_dp": ("1", "smoothing length h/dp"),
        "state": ("1", "state: tension (Tait 0.95 rho0), ideal gas, Tait 1.05 rho0"),
        "h_mode": ("1", "smoothing-length rule"),
        "kernel": ("1", "kernel name"),
        "lattice": ("1", "lattice name"),
        "fourier_dim": ("1", "dimension of the Fourier transform"),
        "point": ("1", "index of the N_H grid"),
        "lattice_dim": ("1", "dimension of the lattice"),
    }
    for nm, (u, ln) in meta.items():
        if nm in ds.variables:
            ds[nm].attrs.update(units=u, long_name=ln)


def _ranges(mask, values):
    """'a-b, c-d' of the runs of True in ``mask`` (values at the run ends), or 'none'."""
    out, i = [], 0
    while i < mask.size:
        if mask[i]:
            j = i
            while j + 1 < mask.size and mask[j + 1]:
                j += 1
            out.append(f"{values[i]:.3g}" if i == j else f"{values[i]:.3g}-{values[j]:.3g}")
            i = j + 1
        else:
            i += 1
    return ", ".join(out) if out else "none"


def table_rows(ds):
    """Rows per kernel and dimension: for each h rule, the N_H free of pairing (no
    longitudinal growth in either positive-pressure state on any lattice of that
    dimension) and curable in tension (finite ε_c on each), the ε_c range needed there,
    and the largest transverse growth left under positive pressure."""
    rows = []
    for k in ds.kernel.values:
        for d in sorted(set(ds.lattice_dim.values.tolist())):
            sub = ds.sel(kernel=k).isel(lattice=np.nonzero(ds.lattice_dim.values == d)[0])
            row = [k, f"{d}D"]
            N = sub.N_H.values[0]
            for hm in ds.h_mode.values:
                s = sub.sel(h_mode=hm)
                pos = s.sel(state=["ideal_gas", "tait_compressed"])
                no_pair = (pos.growth_longitudinal <= GROWTH_TOL).all(["lattice", "state"])
                eps = s.sel(state="tension").eps_crit
                curable = np.isfinite(eps).all("lattice")
                ok = (no_pair & curable).values
                need = eps.max("lattice").values[ok]
                tr = pos.growth_transverse.max(["lattice", "state"]).values[ok]
                row += [_ranges(ok, N),
                        f"{need.min():.3f}-{need.max():.3f}" if need.size else "-",
                        f"{tr.max():.2g}" if tr.size else "-"]
            rows.append(row)
    heads = ["kernel", "dim"]
    for hm in ds.h_mode.values:
        heads += [f"{hm}: N_H free", f"{hm}: eps_c", f"{hm}: transv. growth"]
    return rows, heads


def _text(ds):
    import contextlib
    import io
    rows, heads = table_rows(ds)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print("Kernel atlas: N_H free of pairing (ideal gas and Tait at 1.05 rho0, eps = 0, "
              "every lattice of the dimension) and curable in tension (rho = 0.95 rho0, "
              "n = 4: finite eps_c), with the eps_c it needs there (max over lattices) and "
              f"the transverse growth left (c0/dp); growth <= {GROWTH_TOL:g} is stable.")
        print_table(rows, heads)
    return buf.getvalue().rstrip("\n")


def _onset_file(path):
    """The Dataset of a saved onset file, None if not given; ValueError if not one."""
    if path is None:
        return None
    from figures._io import load
    try:
        ds = load(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"--onset-file {path!r}: not a readable onset file ({exc})") from None
    if "pairing_onset_hi" not in ds:
        raise ValueError(f"--onset-file {path!r}: no pairing_onset_hi (not written by --onset)")
    return ds


def _positive_int(p, name, v):
    if v < 1:
        fail(p, ValueError(f"--{name} must be a positive integer, got {v}"))


def claims(p, path):
    """Print the claims tables (:mod:`studies._atlas_claims`) for a saved atlas file."""
    from figures._io import load

    from . import _atlas_claims as c
    try:
        ds = load(path)
    except (OSError, ValueError) as exc:
        fail(p, ValueError(f"--claims {path!r}: not a readable atlas file ({exc})"))
    if "pairing_onset_hi" in ds:             # a file written by --onset
        print(onset_text(ds))
        return ds
    print("Swegle et al. 1995: chain, k = pi, eps = 0, Tait at 0.95 and 1.05 rho0; cases "
          "where the sign of omega2(pi) is predicted by W''(dp) sigma > 0 (Swegle) and by "
          "the exact odd-neighbour sum sigma sum_odd W''(b dp) > 0")
    print_table(c.swegle_rows(ds.kernel.values), ["kernel", "Swegle W''(dp)", "odd-b sum",
                                                  "first h/dp Swegle fails"])
    if 3 not in ds.lattice_dim.values:
        print("\n(no 3D lattice in this atlas: the pairing and continuum tables need one)")
    for hm in ds.h_mode.values if 3 in ds.lattice_dim.values else ():
        print(f"\nDehnen & Aly 2012: pairing on the 3D lattices, ideal gas, h rule {hm} "
              f"(longitudinal growth > {c.GROWTH_TOL:g} c0/dp; bracket on the atlas grid)")
        print_table(c.pairing_rows(ds, h_mode=hm), ["kernel", "lattice", "first pairing N_H",
                                                    "max longit. growth",
                                                    "max transv. growth"])
    if 3 in ds.lattice_dim.values:
        print("\nContinuum limit: W~ (3D) negative somewhere <=> 3D lattices pair at the "
              "largest N_H")
        print_table(c.continuum_rows(ds), ["kernel", "W~ sign", "min W~", "first zero kh",
                                           "pairs at max N_H", "growth", "agrees"])
    print("\nMonaghan 2000 sec. 3 for every kernel: the smallest eps_c in tension on the "
          f"atlas grid (fixed h, n = {float(ds.attrs['n']):g}) and where")
    print_table(c.eps_min_rows(ds), ["kernel", "lattice", "min eps_c", "at N_H", "at h/dp"])
    return ds


def onset_text(ds):
    """The onset table of a saved ``kernel_atlas_onset.nc`` (:mod:`studies._atlas_onset`)."""
    import contextlib
    import io

    from ._atlas_onset import onset_rows
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print(f"Pairing onset ({ds.attrs['state']}): longitudinal growth > "
              f"{ds.attrs['growth_tol']:g} c0/dp; the first stable-to-unstable step of a scan "
              f"at {100 * ds.attrs['subscan_factor'] * ds.attrs['onset_rtol']:g} % spacing "
              f"bisected in N_H to N_hi/N_lo <= 1 + {ds.attrs['onset_rtol']:g}")
        print_table(*onset_rows(ds))
    return buf.getvalue().rstrip("\n")


def onset(a, *, kernel, lattice, n_max, points, k_points, n_directions, refine_iters,
          rtol, out, argv):
    """``--onset``: compute and save the bisected pairing onset, print its table from the
    saved file (:mod:`studies._atlas_onset`)."""
    from figures._io import load

    from ._atlas_onset import compute_onset
    ds = compute_onset(kernel=kernel, lattice=lattice, n_max=n_max, points=points, n=a.n,
                       k_points=k_points, n_directions=n_directions,
                       refine_iters=refine_iters, h_mode=a.h_mode, rtol=rtol,
                       scheduler=a.scheduler or "processes", progress=not a.quiet)
    params = {"kernel": " ".join(kernel), "lattice": " ".join(lattice), "points": points,
              "k_points": k_points, "refine_iters": refine_iters, "onset_rtol": rtol,
              "h_mode": " ".join(a.h_mode), "quick": int(a.quick),
              "n_max": " ".join(f"{float(n_max[d]):g}" for d in (1, 2, 3))}
    nc = save(ds, out / "kernel_atlas_onset.nc", title=ds.attrs["title"], argv=argv,
              source="python -m studies.kernel_atlas", params=params)
    saved = load(nc)
    text = onset_text(saved)
    print(text)
    txt = atomic_write_text(text + "\n", out / "kernel_atlas_onset.txt")
    print(f"wrote {nc} and {txt}")
    return saved


def main(argv=None):
    """Command line entry point (``python -m studies.kernel_atlas --help``)."""
    p = argparse.ArgumentParser(prog="python -m studies.kernel_atlas",
                                description=__doc__.splitlines()[0])
    p.add_argument("--kernel", nargs="+", default=None,
                   help=f"kernels (default all: {' '.join(ATLAS_KERNELS)})")
    p.add_argument("--lattice", nargs="+", default=None,
                   help=f"lattices (default all: {' '.join(LATTICES)})")
    p.add_argument("--n-max", nargs=3, type=float, default=None, metavar=("N1", "N2", "N3"),
                   help="largest neighbour number N_H in 1D, 2D, 3D (dimensionless; "
                        "default 24 120 400)")
    p.add_argument("--points", type=int, default=None,
                   help=f"N_H values per lattice, geometric from the first shell "
                        f"(H = {H_MIN} dp) to --n-max (default {DEFAULTS['points']})")
    p.add_argument("--n", type=float, default=DEFAULTS["n"],
                   help="artificial-pressure exponent n of the tension state (default 4)")
    p.add_argument("--k-points", type=int, default=None,
                   help=f"radial levels of the zone grid (default {DEFAULTS['k_points']})")
    p.add_argument("--refine-iters", type=int, default=None,
                   help=f"golden-section iterations (default {DEFAULTS['refine_iters']})")
    p.add_argument("--h-mode", nargs="+", default=list(ATLAS_H_MODES), choices=ATLAS_H_MODES,
                   help="h rules: fixed and/or grad_h (summation density; default both)")
    p.add_argument("--quick", action="store_true",
                   help="cubic spline, quartic and Wendland C2 on chain, square and cubic, "
                        "4 N_H, a coarser zone grid")
    p.add_argument("--onset", action="store_true",
                   help="instead of the atlas: the pairing onset (ideal gas, longitudinal "
                        "branch) per kernel, lattice and h rule, bracketed on the N_H grid "
                        "and bisected to --onset-rtol; writes kernel_atlas_onset.nc and "
                        "kernel_atlas_onset.txt")
    p.add_argument("--onset-rtol", type=float, default=None,
                   help="relative tolerance of the onset bisection in N_H, N_hi/N_lo <= "
                        "1 + rtol (dimensionless; default 0.01)")
    p.add_argument("--onset-file", metavar="FILE", default=None,
                   help="mark the bisected onsets of a saved kernel_atlas_onset.nc (from "
                        "--onset) on the atlas figure")
    p.add_argument("--claims", metavar="FILE", default=None,
                   help="print the literature's claims checked against a saved atlas file "
                        "(kernel_atlas.nc) and the 1D k = pi check of Swegle et al., or the "
                        "onset table of a kernel_atlas_onset.nc, and exit")
    add_common_args(p, name="kernel_atlas", local="processes")
    a = p.parse_args(argv)
    if a.claims is not None:
        return claims(p, a.claims)
    base = dict(DEFAULTS, **QUICK) if a.quick else dict(DEFAULTS)
    kernel = a.kernel or base["kernel"]
    lattice = a.lattice or base["lattice"]
    points = a.points if a.points is not None else base["points"]
    kpts = a.k_points if a.k_points is not None else base["k_points"]
    refine = a.refine_iters if a.refine_iters is not None else base["refine_iters"]
    for name, v in (("points", points), ("k-points", kpts)):
        _positive_int(p, name, v)
    if refine < 0:
        fail(p, ValueError(f"--refine-iters must be >= 0, got {refine}"))
    n_max = dict(zip((1, 2, 3), a.n_max)) if a.n_max else base["n_max"]
    try:
        for k in kernel:
            dispersion.get_kernel(k)
        lats = [dispersion.get_lattice(lt) for lt in lattice]
        if not np.isfinite(a.n) or a.n < 0:
            raise ValueError(f"--n must be a finite number >= 0, got {a.n}")
        for d in sorted({lt.dim for lt in lats}):
            n_grid(d, [lt.name for lt in lats if lt.dim == d], float(n_max[d]), points)
        rtol = ONSET_RTOL if a.onset_rtol is None else a.onset_rtol
        if not (np.isfinite(rtol) and 0 < rtol < 1):
            raise ValueError(f"--onset-rtol must be in (0, 1), got {rtol}")
        if a.onset_rtol is not None and not a.onset:
            raise ValueError("--onset-rtol needs --onset")
        onset_file = _onset_file(a.onset_file)
        out = output_dir(a.out)
        check_scheduler(a.scheduler)
    except ValueError as exc:
        fail(p, exc)
    if a.onset:
        return onset(a, kernel=kernel, lattice=lattice, n_max=n_max, points=points,
                     k_points=kpts, n_directions=base["n_directions"], refine_iters=refine,
                     rtol=rtol, out=out, argv=argv)
    ds = compute(kernel=kernel, lattice=lattice, n_max=n_max, points=points, n=a.n,
                 k_points=kpts, n_directions=base["n_directions"], refine_iters=refine,
                 h_mode=a.h_mode, scheduler=a.scheduler or "processes", progress=not a.quiet)
    ds.attrs["quick"] = int(a.quick)
    params = {"kernel": " ".join(kernel), "lattice": " ".join(lattice), "points": points,
              "n": a.n, "k_points": kpts, "refine_iters": refine, "quick": int(a.quick),
              "h_mode": " ".join(a.h_mode),
              "n_max": " ".join(f"{float(n_max[d]):g}" for d in (1, 2, 3))}
    nc = save(ds, out / "kernel_atlas.nc", title=ds.attrs["title"], argv=argv,
              source="python -m studies.kernel_atlas", params=params)
    from figures.kernel_atlas import atlas_figure
    png = atlas_figure(nc, out / "kernel_atlas.png", onset=onset_file)
    text = _text(ds)
    print(text)
    txt = atomic_write_text(text + "\n", out / "kernel_atlas_table.txt")
    print(f"wrote {nc}, {png} and {txt}")
    return ds


if __name__ == "__main__":
    main(sys.argv[1:])
