"""Measuring lattice eigenmodes: which mode a periodic box can hold, its predicted ω², the
ε at which it turns stable, and the leapfrog's phase error removed from a measured ω².

Helpers around the ``lattice_mode`` scene (:mod:`simulate.scenes.lattice_mode`) that a
study comparing the solver with the dispersion engine needs (``studies.cross_check``):

* :func:`mode_wavevector` — k = 2π (i/L_x, j/L_y, …) of a mode in the scene's box;
* :func:`nearest_commensurate` — the box and mode whose k is nearest a target k;
* :func:`branch_omega2` — ω² of the longitudinal/transverse eigenvalue of D(k), chosen
  exactly as the scene chooses the seeded polarisation;
* :func:`eps_crit_at` — the ε at which that branch's ω²(k) crosses zero at one k;
* :func:`propagation_angle` — the direction argument of :func:`dispersion.omega2`;
* :func:`leapfrog_true_omega2` — the ω² a leapfrog orbit of fitted frequency ω_fit had.

Units: lengths in Δp, k in 1/Δp, ω² in (c₀/Δp)², ρ̄ in ρ₀ (the scene's units).
"""
from __future__ import annotations

import itertools

import numpy as np

import dispersion

from .scenes.lattice_mode import branch_index, lattice_positions, parse_mode, wavevector

__all__ = ["branch_omega2", "eps_crit_at", "leapfrog_true_omega2", "mode_wavevector",
           "nearest_commensurate", "propagation_angle"]


def mode_wavevector(lattice, cells, mode):
    """The wavevector of ``mode`` in the ``lattice_mode`` scene's box of ``cells``.

    Parameters
    ----------
    lattice : str
        ``chain``, ``square``, ``hexagonal`` or ``cubic``.
    cells : int
        Particles per side (hexagonal: per row and rows).
    mode : int, str or tuple
        ``i`` or ``"i,j[,l]"``: k = 2π (i/L_x, j/L_y[, l/L_z]).

    Returns
    -------
    numpy.ndarray
        k in 1/Δp, one component per lattice dimension.

    Examples
    --------
    >>> mode_wavevector("square", 8, "4,0").round(4).tolist()
    [3.1416, 0.0]
    """
    dim = dispersion.get_lattice(lattice).dim
    return wavevector(parse_mode(mode, dim), lattice_positions(lattice, cells)[1])


def propagation_angle(kvec):
    """Propagation angle of a 1-D or 2-D wavevector, radians from the x axis (0 or π in 1D).

    Examples
    --------
    >>> propagation_angle(np.array([-1.0])), propagation_angle(np.array([1.0, 1.0]))
    (3.141592653589793, 0.7853981633974483)
    """
    kvec = np.asarray(kvec, float)
    if kvec.size == 1:
        return 0.0 if kvec[0] > 0 else np.pi
    return float(np.arctan2(kvec[1], kvec[0]))


def _mass(kernel, lattice, h_over_dp, rho_ratio):
    return dispersion.summation_mass(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp,
                                     rho_ratio=rho_ratio)


def branch_omega2(kvec, branch, *, kernel, lattice, h_over_dp, n, eps, rho_ratio,
                  local_R=True):
    """ω² (real part) of the ``longitudinal`` or ``transverse`` eigenvalue of D(k).

    The branch is chosen as the ``lattice_mode`` scene chooses the polarisation it seeds
    (:func:`~simulate.scenes.lattice_mode.branch_index`: largest / smallest |Re X·k̂|),
    with the scene's summation mass (:func:`dispersion.summation_mass`).

    Parameters
    ----------
    kvec : array_like
        Wavevector (1/Δp), one component per lattice dimension (1-D or 2-D lattices).
    branch : str
        ``longitudinal`` or ``transverse``.
    kernel, lattice, h_over_dp, n, eps, rho_ratio, local_R
        As :func:`dispersion.modes` (``local_R``: R linearised from the local pressure).

    Returns
    -------
    float
        ω² in (c₀/Δp)².

    Examples
    --------
    At ε = 0 under tension R vanishes, so along x it is the k̂·D·k̂ model's value:

    >>> kw = dict(kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4.0, eps=0.0,
    ...           rho_ratio=0.95)
    >>> w = branch_omega2(np.array([np.pi, 0.0]), "longitudinal", **kw)
    >>> ref = dispersion.omega2(np.pi, model="longitudinal", direction=0.0,
    ...                         mass=_mass("cubic_spline", "square", 1.3, 0.95), **kw)
    >>> round(w, 4), bool(abs(w - float(ref)) < 1e-12)
    (-0.0791, True)
    """
    kvec = np.asarray(kvec, float)
    kk = float(np.linalg.norm(kvec))
    md = dispersion.modes(kk, kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                          eps=eps, rho_ratio=rho_ratio, direction=propagation_angle(kvec),
                          local_R=local_R, mass=_mass(kernel, lattice, h_over_dp, rho_ratio))
    w = np.asarray(md.omega2.values).reshape(-1)
    pol = np.asarray(md.polarisation.values).reshape(w.size, -1)
    return float(np.real(w[branch_index(branch, pol, kvec / kk)]))


def nearest_commensurate(kvec, lattice, *, cells_min, cells_max):
    """The periodic box (even ``cells`` in [cells_min, cells_max]) and mode whose
    commensurate wavevector is nearest ``kvec``.

    Parameters
    ----------
    kvec : array_like
        Target wavevector (1/Δp).
    lattice : str
        Lattice of the ``lattice_mode`` scene.
    cells_min, cells_max : int
        Range of box sizes searched (odd ``cells_min`` is rounded up to even).

    Returns
    -------
    (int, str, numpy.ndarray)
        ``cells``, the mode string ``"i,j"`` and its wavevector.

    Examples
    --------
    >>> c, m, k = nearest_commensurate(np.array([2.747, 0.0]), "square", cells_min=8,
    ...                                cells_max=24)
    >>> c, m, round(float(k[0]), 4)
    (16, '7,0', 2.7489)
    """
    kvec = np.asarray(kvec, float)
    best = None
    for c in range(cells_min + cells_min % 2, cells_max + 1, 2):
        box = np.asarray(lattice_positions(lattice, c)[1])
        idx = np.rint(kvec * box / (2 * np.pi)).astype(int)
        for d in itertools.product(*[(-1, 0, 1)] * kvec.size):
            m = idx + np.asarray(d)
            if not np.any(m):
                continue
            k = 2 * np.pi * m / box
            err = float(np.linalg.norm(k - kvec))
            if best is None or err < best[0] - 1e-12:
                best = (err, c, ",".join(str(int(v)) for v in m), k)
    if best is None:
        raise ValueError(f"no even box between cells_min={cells_min!r} and "
                         f"cells_max={cells_max!r}")
    return best[1], best[2], best[3]


def eps_crit_at(kvec, branch, *, kernel, lattice, h_over_dp, n, rho_ratio, eps_hi=5.0):
    """ε at which the branch's ω²(k) at this exact wavevector crosses zero.

    Full model, R local; D = D₀ + εD₁, so ω²(ε) is bracketed on [0, ``eps_hi``] and the
    root found by Brent's method to 1e-13 relative.

    Returns
    -------
    float
        The crossing ε, or NaN if ω² does not change sign from negative to positive.

    Examples
    --------
    >>> round(eps_crit_at(np.array([np.pi, 0.0]), "longitudinal", kernel="cubic_spline",
    ...       lattice="square", h_over_dp=1.3, n=4.0, rho_ratio=0.95), 4)
    0.1498
    """
    from scipy.optimize import brentq

    def f(e):
        return branch_omega2(kvec, branch, kernel=kernel, lattice=lattice,
                             h_over_dp=h_over_dp, n=n, eps=e, rho_ratio=rho_ratio)

    lo, hi = f(0.0), f(eps_hi)
    if not (lo < 0 < hi):
        return float("nan")
    return float(brentq(f, 0.0, eps_hi, xtol=1e-14, rtol=1e-13))


def leapfrog_true_omega2(omega2_fit, dt):
    """The ω² whose leapfrog (Störmer–Verlet) orbit has the fitted frequency.

    A leapfrog orbit of ω_true oscillates exactly at ω_fit = (2/dt) arcsin(ω_true dt/2),
    so ω²_true = (4/dt²) sin²(ω_fit dt/2); for growth (ω² < 0) sinh² and a minus sign.

    Parameters
    ----------
    omega2_fit : float or array_like
        ω² fitted to the measured amplitude, (c₀/Δp)².
    dt : float or array_like
        Time step (Δp/c₀).

    Returns
    -------
    numpy.ndarray
        ω² with the phase error removed.

    Examples
    --------
    The leapfrog's relative phase error in ω² is (ω dt)²/12 to leading order:

    >>> w2, dt = 1.0, 2 * np.pi / 100
    >>> bool(abs((w2 - leapfrog_true_omega2(w2, dt)) / w2 - dt**2 / 12) < 1e-6)
    True
    """
    w2 = np.asarray(omega2_fit, float)
    dt = np.asarray(dt, float)
    s = np.sqrt(np.abs(w2)) * dt / 2
    return np.where(w2 >= 0, 4 / dt**2 * np.sin(s) ** 2, -4 / dt**2 * np.sinh(s) ** 2)
