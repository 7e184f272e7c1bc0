"""The fastest-growing modes of any particle configuration: :func:`particle_modes`.

D of :func:`dispersion.particles.particle_dynamical_matrix` (ξ̈ = −D ξ) is solved for its
eigenvalues λ = ω² of smallest real part and the complex pairs; a mode grows at
Im √λ (√ on the principal branch, so Im √λ ≥ 0): √(−λ) for a real λ < 0.

Non-symmetric D.  With R from the local pressure (or unequal masses, or XSPH) D is not
symmetric and λ can be complex (in conjugate pairs, D being real).  The sparse solve is
ARPACK's implicitly restarted Arnoldi (:func:`scipy.sparse.linalg.eigs`, which does not
assume symmetry) asked for the eigenvalues of smallest real part (``which="SR"``);
more are asked for than returned (n_modes + max(10, n_modes/2), with 4× as many Arnoldi
vectors), so that a complex pair of slightly larger real part but faster growth is among
them, and all are then sorted by growth.  A complex pair whose real part lies beyond
those would be missed.  The elastic solid has such pairs (flutter: the Jaumann terms and
the local artificial stress make D far from symmetric, and an unstable pair can have
Re λ > 0), so for a solid a second Arnoldi solve finds the rightmost eigenvalues s of
the first-order system [[0, I], [−D, 0]] (s² = −λ, Re s = Im √λ exactly the growth
rate, ``which="LR"``), and its unstable eigenpairs are merged with the first set.
The dense solve (``n_modes=None``) is :func:`numpy.linalg.eig` of the full matrix and has
no such limit.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla
import xarray as xr

from .checks import check_memory
from .kernels import get_kernel
from .particles import configuration, particle_dynamical_matrix, particle_physics, physics_attrs

__all__ = ["particle_modes", "DENSE_MAX", "growth_of", "mode_measures"]

#: Restarts of the first-order (flutter) Arnoldi solve of a solid: fewer unstable modes
#: than asked for leave the rest of the wanted set tied at Re s = 0, which ARPACK does not
#: converge; the converged (unstable, isolated) ones are kept after this many.
FLUTTER_MAXITER = 300

#: Largest d·N of the dense solve (n_modes=None): the d·N × d·N matrix and its complex
#: eigenvectors take 24 (dN)² bytes, 0.6 GB at 5000.
DENSE_MAX = 5000


def growth_of(lam):
    """Growth rate Im √λ ≥ 0 of eigenvalues λ = ω² (0 for a stable real λ ≥ 0).

    Examples
    --------
    >>> growth_of(np.array([-4.0, 1.0, 3j])).round(4).tolist()
    [2.0, 0.0, 1.2247]
    """
    return np.abs(np.sqrt(np.asarray(lam, dtype=complex)).imag)


def _order(lam):
    """Fastest growing first; the stable ones by increasing Re λ; a conjugate pair with
    −Im λ first."""
    return np.lexsort((lam.imag, np.round(lam.real, 12), -np.round(growth_of(lam), 12)))


def _flutter(D, k):
    """The unstable eigenpairs of D found as the rightmost eigenvalues s of the first-order
    system [[0, I], [−D, 0]] (s² = −λ, Re s = Im √λ the growth rate): each unstable λ,
    real or complex, is one s with Re s > 0; stable ones (Re s = 0) are dropped."""
    dN = D.shape[0]
    A = sps.bmat([[None, sps.identity(dN)], [-D, None]], format="csr")
    try:
        s, v = spla.eigs(A, k=min(k, 2 * dN - 2), ncv=min(4 * k, 2 * dN - 1), which="LR",
                         tol=1e-10, maxiter=FLUTTER_MAXITER)
    except spla.ArpackNoConvergence as exc:    # the converged ones: the isolated Re s > 0
        s, v = exc.eigenvalues, exc.eigenvectors
    if s.size == 0:
        return np.zeros(0, complex), np.zeros((dN, 0), complex)
    keep = s.real > 1e-9 * max(1.0, float(np.max(np.abs(s))))
    return -(s[keep] ** 2), v[:dN, keep]


def flutter_search(D, physics):
    """Whether the sparse solve also looks for flutter pairs (:func:`_eigen`): for a solid
    and for any D that is not symmetric (R from the local pressure, XSPH), whose complex
    pairs of positive real part can grow fastest yet lie beyond the smallest-real-part
    set.  A symmetric D has real eigenvalues only."""
    if physics.solid:
        return True
    scale = abs(D).max() if D.nnz else 0.0
    return bool(D.nnz) and abs(D - D.T).max() > 1e-12 * scale


def _eigen(D, n_modes, flutter=False):
    """Eigenvalues and eigenvectors (columns) of D, the n_modes fastest (all if None);
    ``flutter``: also the rightmost of the first-order system (:func:`_flutter`), merged
    (a complex pair of positive real part is beyond the smallest-real-part set)."""
    dN = D.shape[0]
    if n_modes is None or n_modes >= dN - 1:
        if dN > DENSE_MAX:
            raise ValueError(f"n_modes=None is the dense solve of a {dN} x {dN} matrix; it is "
                             f"refused above d*N = {DENSE_MAX}: give n_modes (the sparse solve)")
        check_memory(24.0 * dN**2, what="the dense eigen-solve")
        lam, vec = np.linalg.eig(D.toarray())
    else:
        k = min(n_modes + max(10, n_modes // 2), dN - 2)
        lam, vec = spla.eigs(D, k=k, ncv=min(4 * k, dN - 1), which="SR", tol=1e-10,
                             maxiter=max(20 * dN, 5000))
        if flutter:
            lf, vf = _flutter(D, k)
            scale = max(1.0, float(np.max(np.abs(lam))))
            new = np.min(np.abs(lf[:, None] - lam[None, :]), axis=1) > 1e-8 * scale
            lam, vec = np.concatenate([lam, lf[new]]), np.concatenate([vec, vf[:, new]], 1)
    o = _order(lam)
    if n_modes is not None:
        o = o[:n_modes]
    return lam[o], vec[:, o]


def _real_displacement(vec, N, d):
    """Unit-norm real displacements (mode, particle, dim): each eigenvector rotated by the
    phase that makes its real part largest (exactly real for a real λ), real part kept."""
    v = vec.T.reshape(-1, N, d)
    z = np.einsum("mpk,mpk->m", v, v)           # Σ v², phase 2θ of the best rotation
    v = v * np.exp(-0.5j * np.angle(z))[:, None, None]
    u = v.real
    return u / np.linalg.norm(u.reshape(u.shape[0], -1), axis=1)[:, None, None]


def mode_measures(u, x, box, spacing):
    """Participation ratio, centre and wavelength of displacements u (mode, N, d).

    * participation (Σ|u_a|²)² / (N Σ|u_a|⁴): 1 for equal amplitude everywhere, ~1/N for
      one particle;
    * centre: the |u_a|²-weighted mean position (circular mean along periodic axes);
    * wavelength 2π/|k| at the peak of |Σ_a u_a e^{−ik·x_a}|² over the box harmonics
      (the field binned to a grid of about the mean spacing and FFT'd; an open
      configuration is zero-padded to twice its extent); inf for k = 0.
    """
    M, N, d = u.shape
    w = np.sum(u**2, axis=2)                                   # (M, N), rows sum to 1
    part = 1.0 / (N * np.sum(w**2, axis=1))
    if box is not None:
        th = 2 * np.pi * x / box                               # (N, d)
        c = w @ np.cos(th)
        s = w @ np.sin(th)
        centre = np.mod(np.arctan2(s, c) * box / (2 * np.pi), box)
        lo, L = np.zeros(d), np.asarray(box, float)
    else:
        centre = w @ x
        lo = x.min(axis=0) - spacing
        L = 2 * (x.max(axis=0) - lo + spacing)
    ng = np.maximum(np.round(L / spacing).astype(int), 2)
    idx = np.minimum(((x - lo) / L * ng).astype(int), ng - 1)
    flat = np.ravel_multi_index(idx.T, ng)
    kax = [2 * np.pi * np.fft.fftfreq(g, d=Lk / g) for g, Lk in zip(ng, L)]
    kk = np.sqrt(sum(k**2 for k in np.meshgrid(*kax, indexing="ij")))
    wl = np.empty(M)
    for mi in range(M):                       # over the modes asked for, not the particles
        p = 0.0
        for c_ in range(d):
            grid = np.bincount(flat, weights=u[mi, :, c_], minlength=int(np.prod(ng)))
            p = p + np.abs(np.fft.fftn(grid.reshape(ng))) ** 2
        kp = kk.ravel()[int(np.argmax(p))]
        wl[mi] = 2 * np.pi / kp if kp > 0 else np.inf
    return part, centre, wl


def _is_default(value, default):
    """Whether a keyword was left at its default (so that ``physics`` decides it)."""
    if value is None or default is None:
        return value is default
    return type(value) is type(default) and value == default


def particle_modes(x, *, mass, h, dp, box=None, rho=None, physics=None,
                   kernel="cubic_spline", n=4, eps=0.2, eos="tait", rho0=1.0, c0=1.0,
                   gamma=7.0, positive_term=True, local_R=True, density="summation", xsph=0.0,
                   h_mode="fixed", dp_follows_h=True,
                   mu=0.0, stress=None, stress_rule=None, trace_factor=1 / 3, switch_slope=0.0,
                   n_modes=20) -> xr.Dataset:
    """The fastest-growing modes of the linearised SPH equations about a configuration.

    The configuration is frozen: D = −∂a/∂ξ about the given positions, masses, h,
    densities (and a solid's stresses), background forces included (a disordered state is
    not an equilibrium; the answer holds while the state changes slowly on the modes'
    e-folding time).

    Parameters
    ----------
    x : (N, d) array
        Positions (lengths in the units of ``h``, ``dp`` and ``box``).
    mass, h : float or (N,) array
        Particle masses; smoothing lengths (pair mean (h_a + h_b)/2), held fixed or
        following the density (``h_mode``).
    dp : float
        Δp of f = W(r, h_ab)/W(Δp, h_ab) (2.3).
    box : (d,) lengths, optional
        Periodic box [0, L); None: no periodic images.  Must exceed twice the support.
    rho : (N,) array, optional
        The state density, for ``density="continuity"`` only (the default of a solid).
    physics : dispersion.Physics, optional
        The physics as one object (as :func:`dispersion.omega2` takes it); the keywords
        below build one when it is not given, and a keyword that differs from both its
        default and ``physics`` is an error.
    kernel, n, eps, eos, rho0, c0, gamma, positive_term
        As for :func:`dispersion.omega2`: kernel, f's exponent (2.4), ε (2.8) (a solid's
        (4.13)), EOS (2.2) or (4.1) with its parameters, the 0.01 positive-pressure term
        (2.9) (a fluid's only: a solid's rules have none).
    local_R : bool
        R from the local pressure (2.8) as the solver computes it (D non-symmetric), or
        frozen at the configuration's.
    density : {"summation", "continuity"}
        Summation density (ρ from x) or continuity (3.2) (ρ the state ``rho``);
        δρ_a = Σ_b m_b ∇_aW_ab·(δx_a − δx_b) for both.
    xsph : float
        XSPH ε_X (4.14).
    h_mode : {"fixed", "variable"}
        h held fixed per particle, or (a fluid with continuity density) following the
        density, h_a = η(m_a/ρ_a)^{1/d} as :class:`simulate.smoothing.VariableH`:
        δh_a = −h_a δρ_a/(d ρ_a) through ∂_h of the pair force (``docs/variable_h.md``).
    dp_follows_h : bool
        With ``h_mode="variable"``: the Δp of f follows h (Δp_ab = ``dp`` at the
        configuration, ∝ h_ab in the perturbation; the solver's Δp_ab = h_ab/h_over_dp,
        the same when every h is equal) or stays ``dp``.
    mu, stress, stress_rule, trace_factor, switch_slope
        The elastic solid (4.6)–(4.13), selected by ``mu > 0``, a non-zero ``stress`` or a
        ``stress_rule``: shear modulus μ (ρ₀c₀²); the frozen deviatoric stress S of each
        particle, (N, d, d), or one (d, d) for all (symmetric, ρ₀c₀²); the artificial-
        stress rule of :data:`dispersion.artificial_stress.STRESS_RULES` (None:
        ``component``), R from the local stress (``local_R``) or frozen; t_f of (4.8); the
        rule's slope at a switch point.  D then acts on ξ̃ = ∫δv dt, the linear system
        started from rest (:func:`dispersion.particles.solid_dynamical_matrix`).
    n_modes : int or None
        Number of modes (sparse Arnoldi solve); None: every mode (dense, refused above
        d·N = :data:`DENSE_MAX`).

    Returns
    -------
    xarray.Dataset
        ``omega2`` (mode; complex), ``growth`` (mode; Im √ω²), ``displacement``
        (mode, particle, dim; real, unit norm), ``participation``, ``centre`` (mode, dim),
        ``wavelength`` (mode), ``rho`` and ``P`` (particle) of the state, sorted fastest
        growing first; attrs: the parameters and units.

    Examples
    --------
    >>> from dispersion.lattices import get_lattice
    >>> xs, box = get_lattice("square").supercell(6)
    >>> ds = particle_modes(xs, mass=0.95 / 1.0031, h=1.3, dp=1.0, box=box, n_modes=None)
    >>> bool(ds.growth[0] > 0), ds.sizes["mode"]          # tension: unstable
    (True, 72)

    A solid (μ = 0.22, P = c₀²(ρ − ρ₀), continuity density) under a shear prestress:

    >>> ds = particle_modes(xs, mass=1.0, h=1.3, dp=1.0, box=box, rho=np.ones(36),
    ...                     eos="linear", mu=0.22, stress=[[0.05, 0.0], [0.0, -0.05]],
    ...                     n_modes=None)
    >>> round(float(ds.growth[0]), 4), ds.attrs["param_stress_rule"]
    (0.1561, 'component')
    """
    given = {k: v for k, v, default in (
        ("kernel", kernel, "cubic_spline"), ("n", n, 4), ("eps", eps, 0.2), ("eos", eos, "tait"),
        ("rho0", rho0, 1.0), ("c0", c0, 1.0), ("gamma", gamma, 7.0),
        ("positive_term", positive_term, True), ("local_R", local_R, True),
        ("density", density, "summation"), ("xsph", xsph, 0.0), ("mu", mu, 0.0),
        ("h_mode", h_mode, "fixed"), ("dp_follows_h", dp_follows_h, True),
        ("stress_rule", stress_rule, None), ("trace_factor", trace_factor, 1 / 3),
        ("switch_slope", switch_slope, 0.0)) if not _is_default(v, default)}
    per_particle = stress is not None and np.ndim(stress) == 3
    if stress is not None and not per_particle:
        given["stress"] = stress                   # one (d, d) S̄ for every particle
    ph = particle_physics(physics, **given)
    if per_particle:
        if ph.stress is not None and np.any(np.array(ph.stress)):
            raise ValueError("stress is given twice: per particle and in physics.stress; "
                             "give one")
        try:
            nonzero = bool(np.any(np.asarray(stress, dtype=float)))
        except (TypeError, ValueError):
            raise ValueError(f"stress must be real numbers, got {type(stress).__name__}") \
                from None
        if nonzero and not ph.solid:               # a prestress makes the physics a solid
            ph = dataclasses.replace(ph, stress_rule="component")
    ker = get_kernel(ph.kernel)
    cf = configuration(x, mass=mass, h=h, dp=dp, box=box, rho=rho, kernel=ker,
                       density=ph.density_rule, solid=ph.solid,
                       stress=stress if per_particle else
                       (None if ph.stress is None else np.array(ph.stress)))
    if n_modes is not None:
        if isinstance(n_modes, (bool, np.bool_)) or not isinstance(n_modes, (int, np.integer)) \
                or n_modes < 1:
            raise ValueError(f"n_modes must be a positive integer or None, got {n_modes!r}")
        if n_modes > cf.n * cf.dim - 2 and cf.n * cf.dim > DENSE_MAX:
            raise ValueError(f"n_modes={n_modes} exceeds d*N - 2 = {cf.n * cf.dim - 2}")
    N, d = cf.n, cf.dim
    # CSR of D: about (4 κ²h²π/V)² … entries per row; estimate from 2-hop neighbours
    check_memory(N * d * 12.0 * d * 4 * (2 * ker.radius * cf.h.max() / cf.dp + 1) ** d,
                 what="the sparse dynamical matrix")
    D, state = particle_dynamical_matrix(cf, ph)
    flutter = flutter_search(D, ph)
    lam, vec = _eigen(D, n_modes, flutter=flutter)
    u = _real_displacement(vec, N, d)
    spacing = float(np.mean(cf.m / state["rho"]) ** (1 / d))
    part, centre, wl = mode_measures(u, cf.x, cf.box, spacing)
    dims = ["x", "y", "z"][:d]
    g = growth_of(lam)
    ds = xr.Dataset(
        {"omega2": ("mode", lam.astype(complex),
                    {"long_name": "eigenvalue omega^2 of D", "units": "1/time^2"}),
         "growth": ("mode", g, {"long_name": "growth rate Im sqrt(omega^2)",
                                "units": "1/time"}),
         "displacement": (("mode", "particle", "dim"), u,
                          {"long_name": "mode displacement (unit norm)", "units": "1"}),
         "participation": ("mode", part, {"long_name": "participation ratio", "units": "1"}),
         "centre": (("mode", "dim"), centre, {"long_name": "amplitude-weighted centre",
                                              "units": "length"}),
         "wavelength": ("mode", wl, {"long_name": "dominant wavelength", "units": "length"}),
         "rho": ("particle", state["rho"], {"long_name": "density of the frozen state",
                                            "units": "mass/length^d"}),
         "P": ("particle", state["P"], {"long_name": "pressure of the frozen state",
                                        "units": "rho0 c0^2"}),
         "x0": (("particle", "dim"), cf.x, {"long_name": "positions", "units": "length"})},
        coords={"mode": np.arange(lam.size), "particle": np.arange(N), "dim": dims})
    ds.mode.attrs.update(long_name="mode index, fastest growing first", units="1")
    ds.particle.attrs.update(long_name="particle index", units="1")
    ds.attrs.update({f"param_{k}": v for k, v in physics_attrs(ph).items()})
    ds.attrs.update({"param_dp": cf.dp, "param_n_particles": N, "param_dim": d,
                     "param_box": "" if cf.box is None else cf.box,
                     "param_h_min": float(cf.h.min()), "param_h_max": float(cf.h.max()),
                     "param_n_modes": "all" if n_modes is None else int(n_modes),
                     "n_pairs": state["npair"], "solver": "dense" if n_modes is None
                     else ("arpack SR + first-order LR" if flutter else "arpack SR"), "units": "lengths as x; time = length/c0 units",
                     "frozen_state": "D = -da/dxi about the given state, background forces "
                                     "included; valid while the state changes slowly"})
    return ds
