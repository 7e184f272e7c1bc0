"""Measures computed from saved Datasets: clumping, nearest-neighbour distances, mode fits."""
from __future__ import annotations

import warnings

import numpy as np
from scipy.optimize import curve_fit
from scipy.spatial import cKDTree

__all__ = ["nearest_neighbour_distance", "clumping_fraction", "fit_omega2"]


def nearest_neighbour_distance(x, *, box=None):
    """Distance from each particle to its nearest other particle (open or periodic box)."""
    x = np.asarray(x, float)
    if x.ndim == 1:
        x = x[:, None]
    if box is not None:
        box = np.asarray(box, float)
        tree = cKDTree(np.mod(x, box), boxsize=box)
        d, _ = tree.query(np.mod(x, box), k=2)
    else:
        d, _ = cKDTree(x).query(x, k=2)
    return d[:, 1]


def clumping_fraction(x, dp, *, threshold=0.5, box=None):
    """Share of particles whose nearest neighbour is closer than ``threshold`` × ``dp``.

    Examples
    --------
    >>> clumping_fraction(np.array([[0.0], [0.1], [1.0], [2.0]]), 1.0)
    0.5
    """
    d = nearest_neighbour_distance(x, box=box)
    return float(np.mean(d < threshold * dp))


def fit_omega2(t, a, *, omega2_guess):
    """Fit ω² to a mode-amplitude series a(t) that started at rest.

    Oscillation (ω² > 0): a = A cos(ωt) + B sin(ωt) + C; growth (ω² < 0):
    a = A cosh(γt) + B sinh(γt) + C, ω² = −γ², by non-linear least squares
    started from the prediction; the branch (cos or cosh) is the one with the
    smaller residual.  Also returns the linear estimate −⟨a a''⟩/⟨a²⟩ from
    central second differences (independent of the fit's form).

    Returns
    -------
    dict with ``omega2``, ``omega2_fd``, ``residual`` (relative rms).
    """
    t = np.asarray(t, float)
    a = np.asarray(a, float)
    scale = np.max(np.abs(a))
    y = a / scale
    best = None
    for kind in ("cos", "cosh"):
        if kind == "cos":
            def f(tt, A, B, C, w):
                return A * np.cos(w * tt) + B * np.sin(w * tt) + C
        else:
            def f(tt, A, B, C, w):
                return A * np.cosh(w * tt) + B * np.sinh(w * tt) + C
        w0 = np.sqrt(abs(omega2_guess)) if omega2_guess != 0 else 1.0 / max(t[-1], 1e-300)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")          # covariance of an exact fit
                popt, _ = curve_fit(f, t, y, p0=[y[0], 0.0, 0.0, w0], maxfev=20000)
        except RuntimeError:
            continue
        res = float(np.sqrt(np.mean((f(t, *popt) - y) ** 2)))
        w2 = popt[3] ** 2 if kind == "cos" else -popt[3] ** 2
        if best is None or res < best["residual"]:
            best = {"omega2": float(w2), "residual": res, "form": kind}
    dt = np.diff(t)
    if np.allclose(dt, dt[0], rtol=1e-9):
        a2 = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt[0] ** 2
        fd = float(-np.sum(y[1:-1] * a2) / np.sum(y[1:-1] ** 2))
    else:
        fd = float("nan")
    if best is None:
        best = {"omega2": float("nan"), "residual": float("nan"), "form": "none"}
    best["omega2_fd"] = fd
    return best
