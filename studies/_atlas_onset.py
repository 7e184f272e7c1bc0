"""The pairing onset of the kernel atlas refined by bisection in N_H
(``python -m studies.kernel_atlas --onset``; docs/kernel_atlas.md).

Per kernel × lattice × h rule, in the ideal-gas state (no artificial pressure), the
longitudinal growth rate is scanned over the atlas's N_H range (from the grid of
:func:`studies.kernel_atlas.n_grid`, its points included) at a spacing of SUBSCAN × rtol
(4 % at rtol = 1 %), in one vectorised evaluation.  The onset need not be monotone in
N_H: the quartic's square lattice pairs in a window (N_H ≈ 31-35) that falls between two
points of the 12-point atlas grid, and the truncated Gaussian's chain pairs, is stable
again when a neighbour crosses the truncation radius, and pairs again.  The scan's first
stable→unstable step [last stable, first unstable] (growth > GROWTH_TOL) is then bisected
geometrically, N_mid = √(N_lo N_hi), until N_hi/N_lo ≤ 1 + rtol: the onset lies in the
final [N_lo, N_hi] *as the zone grid resolves it* (the same k grid and refinement at every
N_H).  Not seen: an unstable window narrower than the scan's spacing lying wholly between
two stable scan points.  The first scan point above the onset that is stable again is
reported (``restabilises``).  A brute-force fine scan checks the onset
(tests/test_atlas_onset.py).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

import dispersion

__all__ = ["ONSET_RTOL", "ONSET_STATE", "SUBSCAN", "bisect_onset", "first_bracket",
           "scan_points", "onset_job", "compute_onset", "onset_rows"]

#: Default relative tolerance of the bisection: N_hi/N_lo ≤ 1 + ONSET_RTOL.
ONSET_RTOL = 0.01
#: The N_H range is scanned at a spacing of SUBSCAN × rtol (one vectorised evaluation)
#: before the bisection: the first crossing, not any crossing, is bisected.
SUBSCAN = 4
#: The state whose longitudinal branch is bisected (positive pressure, no AP).
ONSET_STATE = "ideal_gas"


def first_bracket(N, unstable):
    """(i_lo, i_hi) of the first stable→unstable step on a grid, (None, 0) if the first
    point is already unstable, (None, None) if no point is.

    Examples
    --------
    >>> first_bracket([1, 2, 3, 4], [False, False, True, False])
    (1, 2)
    >>> first_bracket([1, 2], [True, True]), first_bracket([1, 2], [False, False])
    ((None, 0), (None, None))
    """
    bad = np.nonzero(np.asarray(unstable, bool))[0]
    if bad.size == 0:
        return None, None
    if bad[0] == 0:
        return None, 0
    return int(bad[0] - 1), int(bad[0])


def bisect_onset(unstable_at, lo, hi, *, rtol=ONSET_RTOL, max_iter=60):
    """Geometric bisection of a stable (``lo``) → unstable (``hi``) bracket until
    hi/lo ≤ 1 + rtol; ``unstable_at(N)`` → bool.  Returns (lo, hi, evaluations).

    Examples
    --------
    >>> lo, hi, n = bisect_onset(lambda N: N > 10.0, 5.0, 20.0, rtol=1e-3)
    >>> lo <= 10.0 < hi and hi / lo <= 1.001, n
    (True, 11)
    """
    if not 0 < lo < hi:
        raise ValueError(f"need 0 < lo < hi, got lo={lo!r}, hi={hi!r}")
    n = 0
    while hi / lo > 1 + rtol and n < max_iter:
        mid = float(np.sqrt(lo * hi))
        if unstable_at(mid):
            hi = mid
        else:
            lo = mid
        n += 1
    return float(lo), float(hi), n


def _growth(kernel, lattice, N, *, h_mode, n, k_points, n_directions, refine_iters):
    """Longitudinal growth (c₀/Δp) of the onset state at the neighbour numbers ``N``."""
    from .kernel_atlas import _job
    lat = dispersion.get_lattice(lattice)
    hop = np.atleast_1d(lat.support_for_neighbours(np.asarray(N, float))
                        / dispersion.get_kernel(kernel).radius)
    return _job(kernel=kernel, lattice=lattice, h_over_dp=hop, h_mode=h_mode,
                states=(ONSET_STATE,), n=n, k_points=k_points, n_directions=n_directions,
                refine_iters=refine_iters)[ONSET_STATE]["growth_longitudinal"]


def scan_points(N_grid, rtol):
    """The scan of the onset: geometric from the grid's first to its last N_H at a spacing
    of at most SUBSCAN × rtol, the grid's points included.

    Examples
    --------
    >>> pts = scan_points([10.0, 20.0], 0.01)
    >>> float(pts[0]), float(pts[-1]), bool(np.all(pts[1:] / pts[:-1] <= 1.04 + 1e-12))
    (10.0, 20.0, True)
    """
    N_grid = np.asarray(N_grid, float)
    out = [N_grid[:1]]
    for lo, hi in zip(N_grid[:-1], N_grid[1:]):
        m = max(int(np.ceil(np.log(hi / lo) / np.log1p(SUBSCAN * rtol))), 1)
        out.append(np.geomspace(lo, hi, m + 1)[1:])
    return np.concatenate(out)


def onset_job(*, kernel, lattice, N_grid, h_mode, rtol, n, k_points, n_directions,
              refine_iters):
    """The scan (one vectorised evaluation) and the bisection of the first
    stable→unstable step of one (kernel, lattice, h rule)."""
    from .kernel_atlas import GROWTH_TOL
    kw = dict(h_mode=h_mode, n=n, k_points=k_points, n_directions=n_directions,
              refine_iters=refine_iters)
    N_grid = np.asarray(N_grid, float)
    pts = scan_points(N_grid, rtol)
    g = _growth(kernel, lattice, pts, **kw)
    unstable = g > GROWTH_TOL
    on_grid = np.isin(pts, N_grid)
    i_lo, i_hi = first_bracket(pts, unstable)
    out = {"growth_grid": g[on_grid], "scan": pts.size, "grid_lo": np.nan,
           "grid_hi": np.nan, "onset_lo": np.nan, "onset_hi": np.nan, "evaluations": 0,
           "restabilises": 0, "restable_N": np.nan}
    if i_hi is None:
        return out
    if i_lo is None:                          # unstable from the first point
        out.update(grid_hi=pts[0], onset_hi=pts[0])
    else:
        lo, hi, nev = bisect_onset(
            lambda N: bool(_growth(kernel, lattice, [N], **kw)[0] > GROWTH_TOL),
            pts[i_lo], pts[i_hi], rtol=rtol)
        out.update(grid_lo=pts[i_lo], grid_hi=pts[i_hi], onset_lo=lo, onset_hi=hi,
                   evaluations=nev)
    back = np.nonzero(~unstable[i_hi:])[0]    # stable again above the onset
    if back.size:
        out.update(restabilises=1, restable_N=pts[i_hi + back[0]])
    return out


def compute_onset(*, kernel, lattice, n_max, points, n, k_points, n_directions,
                  refine_iters, h_mode, rtol=ONSET_RTOL, scheduler=None, progress=True):
    """The pairing onset as a Dataset (dims kernel, lattice, h_mode; the grid scan over
    ``point``)."""
    from ._common import compute_chunks
    from .kernel_atlas import GROWTH_TOL, STATES, n_grid
    if not (np.isfinite(rtol) and 0 < rtol < 1):
        raise ValueError(f"rtol must be in (0, 1), got {rtol!r}")
    kernels = [dispersion.get_kernel(k).name for k in kernel]
    lats = [dispersion.get_lattice(lt) for lt in lattice]
    dims = sorted({lt.dim for lt in lats})
    grids = {d: n_grid(d, [lt.name for lt in lats if lt.dim == d], float(n_max[d]), points)
             for d in dims}
    jobs, keys = [], []
    for a, k in enumerate(kernels):
        for b, lt in enumerate(lats):
            for c, hm in enumerate(h_mode):
                keys.append((a, b, c))
                jobs.append(dict(kernel=k, lattice=lt.name, N_grid=grids[lt.dim],
                                 h_mode=hm, rtol=float(rtol), n=float(n),
                                 k_points=int(k_points),
                                 n_directions=int(n_directions[lt.dim]),
                                 refine_iters=int(refine_iters)))
    parts = compute_chunks(onset_job, jobs, scheduler=scheduler, progress=progress)
    shape = (len(kernels), len(lats), len(h_mode))
    data = {nm: np.full(shape, np.nan) for nm in ("grid_lo", "grid_hi", "onset_lo",
                                                  "onset_hi", "restable_N")}
    data.update(evaluations=np.zeros(shape, np.int16), scan=np.zeros(shape, np.int16),
                restabilises=np.zeros(shape, np.int8))
    grid_g = np.zeros(shape + (points,))
    for (a, b, c), part in zip(keys, parts):
        for nm in data:
            data[nm][a, b, c] = part[nm]
        grid_g[a, b, c] = part["growth_grid"]
    dv = ("kernel", "lattice", "h_mode")
    radius = np.array([dispersion.get_kernel(k).radius for k in kernels])
    ds = xr.Dataset(
        {"pairing_onset_lo": (dv, data["onset_lo"]),
         "pairing_onset_hi": (dv, data["onset_hi"]),
         "scan_bracket_lo": (dv, data["grid_lo"]),
         "scan_bracket_hi": (dv, data["grid_hi"]),
         "bisection_steps": (dv, data["evaluations"]),
         "scan_points": (dv, data["scan"]),
         "restabilises": (dv, data["restabilises"]),
         "restable_N_H": (dv, data["restable_N"]),
         "growth_longitudinal": (dv + ("point",), grid_g)},
        coords={"kernel": kernels, "lattice": [lt.name for lt in lats],
                "h_mode": list(h_mode), "point": np.arange(points),
                "N_H": (("lattice", "point"), np.array([grids[lt.dim] for lt in lats])),
                "lattice_dim": ("lattice", [lt.dim for lt in lats]),
                "kernel_support": ("kernel", radius)})
    meta = {
        "pairing_onset_lo": ("1", "largest N_H found stable below the onset (bisection)"),
        "pairing_onset_hi": ("1", "smallest N_H found pairing (bisection; nan: none)"),
        "scan_bracket_lo": ("1", "last stable N_H of the scan below the first pairing one"),
        "scan_bracket_hi": ("1", "first pairing N_H of the scan"),
        "bisection_steps": ("1", "bisection evaluations"),
        "scan_points": ("1", "N_H values of the scan"),
        "restabilises": ("1", "1 if an N_H of the scan above the onset is stable again"),
        "restable_N_H": ("1", "first N_H of the scan above the onset found stable again"),
        "growth_longitudinal": ("c0/dp", "longitudinal growth on the atlas N_H grid"),
        "N_H": ("1", "neighbour number, continuum c_d H^d n"),
        "kernel_support": ("h", "support radius of the kernel in units of h"),
        "lattice_dim": ("1", "dimension of the lattice"),
        "point": ("1", "index of the N_H grid"),
        "kernel": ("1", "kernel name"), "lattice": ("1", "lattice name"),
        "h_mode": ("1", "smoothing-length rule"),
    }
    for nm, (u, ln) in meta.items():
        ds[nm].attrs.update(units=u, long_name=ln)
    s = STATES[ONSET_STATE]
    ds.attrs.update({
        "title": "kernel atlas: pairing onset in N_H by bisection",
        "state": f"{ONSET_STATE}: eos={s['eos']} rho_ratio={s['rho_ratio']} "
                 f"gamma={s['gamma']:.6g}, eps=0, no 0.01 term",
        "onset_rtol": float(rtol), "growth_tol": GROWTH_TOL, "k_points": int(k_points),
        "refine_iters": int(refine_iters),
        "n_directions": repr({int(d): int(v) for d, v in n_directions.items()}),
        "n_max": repr({int(d): float(v) for d, v in n_max.items()}),
        "subscan_factor": SUBSCAN,
        "method": "longitudinal growth > growth_tol scanned over the atlas N_H range at a "
                  "spacing of subscan_factor*onset_rtol (the atlas grid included); the "
                  "first stable-to-unstable step bisected geometrically to "
                  "N_hi/N_lo <= 1 + onset_rtol (the same zone grid at every N_H)",
        "units": "N_H dimensionless, growth in c0/dp",
    })
    return ds


def onset_rows(ds):
    """Rows per kernel, lattice and h rule of a saved onset file: the grid bracket, the
    bisected onset (its h/Δp), the bracket's relative width and whether the grid is stable
    again above it."""
    rows = []
    for k in ds.kernel.values:
        R = float(ds.kernel_support.sel(kernel=k))
        for lt in ds.lattice.values:
            lat = dispersion.get_lattice(str(lt))
            for hm in ds.h_mode.values:
                s = ds.sel(kernel=k, lattice=lt, h_mode=hm)
                lo, hi = float(s.pairing_onset_lo), float(s.pairing_onset_hi)
                glo, ghi = float(s.scan_bracket_lo), float(s.scan_bracket_hi)
                Nmax = float(s.N_H.values[-1])
                if not np.isfinite(hi):
                    grid, onset, hop, width = f"none up to {Nmax:.0f}", "-", "-", "-"
                elif not np.isfinite(lo):
                    grid, onset, hop, width = f"<= {ghi:.3g}", f"<= {hi:.3g}", "-", "-"
                else:
                    grid = f"{glo:.3g}-{ghi:.3g}"
                    onset = f"{lo:.4g}-{hi:.4g}"
                    h = [float(lat.support_for_neighbours(x)) / R for x in (lo, hi)]
                    hop = f"{h[0]:.4g}-{h[1]:.4g}"
                    width = f"{100 * (hi / lo - 1):.2f}%"
                back = (f"yes, at {float(s.restable_N_H):.3g}" if int(s.restabilises)
                        else "no")
                rows.append([str(k), str(lt), str(hm), grid, onset, hop, width, back])
    heads = ["kernel", "lattice", "h rule", "scan bracket N_H", "bisected onset N_H",
             "h/dp there", "width", "stable again above"]
    return rows, heads
