"""The linearised SPH equations of motion of any particle configuration: a sparse D.

Off the lattice the linearisation of the solver's equations about a frozen configuration
is a sparse dN × dN matrix, ``ξ̈ = −D ξ``, built here analytically, vectorised over the
pairs of one neighbour search (:class:`scipy.spatial.cKDTree`, periodic through
``boxsize``).  The fluid with h fixed per particle (pair mean h_ab = (h_a + h_b)/2):

* momentum (2.1) with artificial pressure (2.3)–(2.9): the pair force of particle b on a
  is −m_b ∇Φ_ab with Φ_ab(r) = (A_a + A_b) W(r) + R_ab W^{n+1}/((n+1) W(Δp)^n),
  A = P/ρ², f = W(r, h_ab)/W(Δp, h_ab); its position Hessian
  H = Φ'' r̂r̂ᵀ + (Φ'/r)(I − r̂r̂ᵀ) gives the block K_x (the background force is kept:
  a disordered state is not an equilibrium, the analysis is frozen-state);
* the density response δρ_a = Σ_b m_b ∇_aW_ab·(δx_a − δx_b) — summation density, and
  continuity (3.2) integrated about a state at rest, alike — times ∂a/∂ρ: B = d(P/ρ²)/dρ
  of :mod:`dispersion.eos` and, with ``local_R``, ∂R_ab/∂ρ of the rule (2.7)–(2.9)
  (:mod:`dispersion.artificial_pressure`: −εB_a where P_a < 0, 0.01 B_a on the positive
  branch, 0 at P = 0 exactly, as :func:`dispersion.linearised_R`);
* XSPH (4.14): ẋ = v + ε_X Σ_b m_b W_ab/ρ̄_ab (v_b − v_a) = M v, so with ξ = ∫δv dt
  (the engine's ξ̃) δx = M ξ and D = (K_x + K_ρC) M (summation) or K_x M + K_ρ C
  (continuity: δρ follows v, not the XSPH velocity), as the solver integrates.

The prestressed elastic solid (``mu``, a deviatoric stress S per particle, ``stress_rule``:
:func:`solid_dynamical_matrix`) is linearised the way the engine's
:mod:`dispersion.elastic` does it (docs/elastic_dispersion.md, section 2), about a state
at rest with per-particle ρ_a and S_a frozen: with ξ̃ = ∫δv dt the linear system started
from rest has δx = M ξ̃, δρ_a = Σ_b m_b (ξ̃_a − ξ̃_b)·∇_aW_ab (continuity (3.2); summation:
of δx), Γ_a = Σ_b (m_b/ρ_b)(ξ̃_b − ξ̃_a) ⊗ ∇_aW_ab (the solver's velocity-gradient sum
(4.10), integrated) and δS_a = 2μ dev_t(sym Γ_a) + S_a ω_aᵀ + ω_a S_a, ω = antisym Γ
((4.8)–(4.9) integrated); the momentum (4.11) with σ = −P I + S and the artificial
stress (4.12)–(4.13) of :mod:`dispersion.artificial_stress` (R local: its linearisation
𝓛, ∂R/∂ρ per particle; or frozen) then gives D = −∂a/∂ξ̃.

For a fluid with continuity density h may follow the density (``h_mode="variable"``,
h_a = η(m_a/ρ_a)^{1/d}): δh_a = −h_a δρ_a/(d ρ_a) enters through ∂_h of the pair force at
h_ab (:func:`_variable_h_block`; docs/variable_h.md section 2 on the lattice).

On a perfect lattice supercell this is the engine's D(k) at every commensurate k, fluid
(h fixed or variable) and solid (``tests/test_particle_modes.py``,
``tests/test_particle_modes_solid.py``).  The viscosity does not enter (it is ∝ v, zero in
a state at rest); grad-h and variable h with summation density are not covered
(``docs/particle_modes.md``).

Units: those of the inputs (positions, c₀, ρ₀); with Δp = ρ₀ = c₀ = 1, D is in (c₀/Δp)².
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
from scipy.spatial import cKDTree

from .artificial_pressure import indexed_pair_R, linearised_R
from .artificial_stress import linearised_R_stress, particle_R_stress
from .eos import get_eos
from .kernels import get_kernel
from .physics import Physics, check_number, merge

__all__ = ["particle_physics", "physics_attrs", "Configuration", "configuration",
           "particle_dynamical_matrix", "solid_dynamical_matrix", "hooke_jaumann"]


def particle_physics(physics=None, **given) -> Physics:
    """The :class:`dispersion.Physics` of :func:`dispersion.particle_modes`: ``physics``
    itself, or one made from the keyword values ``given`` (checked when it is made, as for
    every entry point: :func:`dispersion.physics.merge`), and then what this operator
    covers: a fluid or an elastic solid, each particle's h held fixed
    (``h_mode="fixed"``) or, for a fluid with continuity density, following the density
    (``h_mode="variable"``: h_a = η(m_a/ρ_a)^{1/d}), one value of ``eps``, ``n`` and
    ``gamma``.

    Examples
    --------
    >>> particle_physics(eps=0.3).eps
    0.3
    >>> particle_physics(density="sph")
    Traceback (most recent call last):
    ...
    ValueError: unknown density 'sph'; choose one of ['continuity', 'summation']
    """
    ph = merge(physics, given)
    if ph.h_mode == "grad_h":
        raise ValueError("h_mode='grad_h' is not covered by the particle operator; it holds "
                         "each particle's h fixed (h_mode='fixed') or follows the density "
                         "with continuity density (h_mode='variable')")
    if ph.h_mode == "variable" and ph.density_rule != "continuity":
        raise ValueError("h_mode='variable' with density='summation' (h and ρ solved "
                         "together) is not covered by the particle operator: use "
                         "density='continuity'")
    for name in ("eps", "n", "gamma"):
        if isinstance(getattr(ph, name), tuple):
            raise ValueError(f"{name} must be one number for particle_modes, got "
                             f"{getattr(ph, name)!r}")
    return ph


def physics_attrs(ph: Physics) -> dict:
    """The options of ``ph`` that the particle operator uses, as netCDF-safe attributes."""
    out = {"kernel": get_kernel(ph.kernel).name, "n": ph.n, "eps": ph.eps,
           "eos": get_eos(ph.eos).name, "rho0": ph.rho0, "c0": ph.c0, "gamma": ph.gamma,
           "positive_term": int(ph.positive_term is not False and not ph.solid),
           "local_R": int(ph.local_R), "density": ph.density_rule, "xsph": ph.xsph,
           "solid": int(ph.solid)}
    if ph.solid:
        out.update(mu=ph.mu, stress_rule=ph.stress_rule or "component",
                   trace_factor=ph.trace_factor, switch_slope=ph.switch_slope)
    return out


@dataclass(frozen=True)
class Configuration:
    """A checked particle configuration: positions (wrapped into the box), masses,
    smoothing lengths, Δp of f, the box (None: open), the state density (or None) and the
    deviatoric stress of a solid (N, d, d) (or None: a fluid)."""

    x: np.ndarray
    m: np.ndarray
    h: np.ndarray
    dp: float
    box: np.ndarray | None
    rho: np.ndarray | None
    S: np.ndarray | None = None

    @property
    def n(self):
        return self.x.shape[0]

    @property
    def dim(self):
        return self.x.shape[1]


def _per_particle(name, value, N, *, positive=True):
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ValueError(f"{name} must be a number or an array of N = {N} numbers, "
                         f"got {value!r}")
    a = np.asarray(value)
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) \
            or np.issubdtype(a.dtype, np.complexfloating) or a.dtype == bool:
        raise ValueError(f"{name} must be real numbers, got dtype {a.dtype}")
    a = a.astype(float)
    if a.ndim == 0:
        a = np.full(N, float(a))
    if a.shape != (N,):
        raise ValueError(f"{name} has shape {a.shape}; it must be a scalar or ({N},) for "
                         f"N = {N} particles")
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"{name}[{k}] = {a[k]!r} is not finite")
    if positive and np.any(a <= 0):
        k = int(np.flatnonzero(a <= 0)[0])
        raise ValueError(f"{name}[{k}] = {a[k]!r} must be > 0")
    return a


def configuration(x, *, mass, h, dp, box=None, rho=None, stress=None, kernel, density,
                  solid=False) -> Configuration:
    """Check a configuration before any work (one-line ValueError naming the problem):
    shapes and lengths, NaN, h ≤ 0, a box smaller than twice the kernel support, a
    state density given where it is not a state (summation) or missing (continuity), and
    for a ``solid`` the deviatoric stress ``stress`` ((N, d, d), one (d, d) for every
    particle, or None: zero; finite and symmetric).  Overlapping particles (r = 0) are
    found with the pairs (:func:`_pairs`)."""
    xa = np.asarray(x)
    if xa.dtype == object or not np.issubdtype(xa.dtype, np.number) or xa.dtype == bool:
        raise ValueError(f"x must be an (N, d) array of real numbers, got dtype {xa.dtype}")
    if xa.ndim == 1:
        xa = xa[:, None]
    if xa.ndim != 2 or xa.shape[1] not in (1, 2, 3) or xa.shape[0] < 2:
        raise ValueError(f"x must have shape (N, d) with N >= 2 and d in 1, 2, 3; got "
                         f"{np.shape(x)}")
    xa = xa.astype(float)
    N, d = xa.shape
    bad = ~np.all(np.isfinite(xa), axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"x[{k}] = {xa[k].tolist()} is not finite")
    m = _per_particle("mass", mass, N)
    hh = _per_particle("h", h, N)
    dp = check_number("dp", dp, low=0.0, strict_low=True)
    ker = get_kernel(kernel)
    ker._check_dim(d)
    support = ker.radius * float(hh.max())
    if not float(ker.W(dp, float(hh.min()), dim=d)) > 0:
        raise ValueError(f"dp={dp!r} is beyond the kernel support at h = {hh.min():.4g}: "
                         "W(dp, h) = 0, f = W(r)/W(dp) undefined")
    if box is not None:
        bx = np.atleast_1d(np.asarray(box, dtype=float))
        if bx.shape != (d,):
            raise ValueError(f"box must give {d} lengths for {d}D positions, got {box!r}")
        if not np.all(np.isfinite(bx)) or np.any(bx <= 2 * support):
            raise ValueError(f"box={bx.tolist()} must exceed twice the kernel support "
                             f"{2 * support:.4g} = 2 x {ker.radius:g} h_max in every direction")
        xa = np.mod(xa, bx)
        xa[xa >= bx] -= bx[np.nonzero(xa >= bx)[1]]
    else:
        bx = None
    if density == "continuity":
        if rho is None:
            raise ValueError("density='continuity' needs rho, the state's density per particle")
        rr = _per_particle("rho", rho, N)
    else:
        if rho is not None:
            raise ValueError("rho is the state of density='continuity'; with summation "
                             "density it follows from x (leave rho=None)")
        rr = None
    S = _stress_state(stress, N, d) if solid else None
    return Configuration(xa, m, hh, dp, bx, rr, S)


def _stress_state(stress, N, d):
    """The deviatoric stress per particle (N, d, d) from None (zero), one (d, d) or (N, d, d)."""
    if stress is None:
        return np.zeros((N, d, d))
    a = np.asarray(stress)
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or a.dtype == bool \
            or np.issubdtype(a.dtype, np.complexfloating):
        raise ValueError(f"stress must be real numbers, got dtype {a.dtype}")
    a = a.astype(float)
    if a.shape == (d, d):
        a = np.broadcast_to(a, (N, d, d))
    if a.shape != (N, d, d):
        raise ValueError(f"stress has shape {a.shape}; it must be ({d}, {d}) or "
                         f"({N}, {d}, {d}) for N = {N} particles in {d}D")
    bad = ~np.all(np.isfinite(a), axis=(1, 2))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"stress[{k}] = {a[k].tolist()} is not finite")
    asym = np.max(np.abs(a - np.swapaxes(a, 1, 2)), axis=(1, 2))
    big = asym > 1e-14 * np.maximum(1.0, np.max(np.abs(a), axis=(1, 2)))
    if big.any():
        k = int(np.flatnonzero(big)[0])
        raise ValueError(f"stress[{k}] = {a[k].tolist()} is not symmetric")
    return np.array(a)


def _pairs(cf: Configuration, radius):
    """Pairs i < j closer than ``radius`` (minimum image), their separation x_i − x_j and
    distance; ValueError on overlapping particles (r = 0)."""
    x, box = cf.x, cf.box
    tree = cKDTree(x, boxsize=box)
    ij = tree.query_pairs(r=radius, output_type="ndarray")
    i, j = ij[:, 0].astype(np.intp), ij[:, 1].astype(np.intp)
    dx = x[i] - x[j]
    if box is not None:
        dx -= box * np.round(dx / box)
    r = np.sqrt(np.einsum("pk,pk->p", dx, dx))
    if np.any(r == 0):
        p = int(np.flatnonzero(r == 0)[0])
        raise ValueError(f"particles {int(i[p])} and {int(j[p])} overlap (r = 0 at "
                         f"{x[i[p]].tolist()}): the SPH force is undefined there")
    return i, j, dx, r


def _blocks(rows, cols, vals, shape):
    """A sparse matrix from per-pair d×d blocks: rows/cols (P,) block indices, vals
    (P, d, d)."""
    d = vals.shape[1]
    rr = np.broadcast_to(rows[:, None, None] * d + np.arange(d)[None, :, None], vals.shape)
    cc = np.broadcast_to(cols[:, None, None] * d + np.arange(d)[None, None, :], vals.shape)
    return sps.coo_matrix((vals.ravel(), (rr.ravel(), cc.ravel())), shape=shape)


def _density(cf: Configuration, ker, i, j, W):
    """ρ_a of summation density, Σ_b m_b W(r_ab, h_ab) + m_a W(0, h_a), as the solver sums."""
    rho = cf.m * ker.W(0.0, cf.h, dim=cf.dim)
    rho += np.bincount(i, weights=cf.m[j] * W, minlength=cf.n)
    rho += np.bincount(j, weights=cf.m[i] * W, minlength=cf.n)
    return rho


def _density_map(m, i, j, g, N):
    """C (N × dN): δρ_a = Σ_b m_b g_ab·(δq_a − δq_b), g_ab = ∇_aW_ab (per pair i < j, the
    gradient for i); δq = δx (summation) or ξ̃ ((3.2) integrated from rest)."""
    d = g.shape[1]
    mi, mj = m[i], m[j]
    comp = np.arange(d)
    crow = np.repeat(np.concatenate([i, i, j, j]), d)
    ccol = (np.concatenate([i, j, i, j])[:, None] * d + comp[None, :]).ravel()
    cval = np.concatenate([mj[:, None] * g, -mj[:, None] * g, mi[:, None] * g,
                           -mi[:, None] * g]).ravel()
    return sps.coo_matrix((cval, (crow, ccol)), shape=(N, N * d)).tocsr()


def _xsph_map(m, i, j, W, rho, eps_x, d):
    """M (dN × dN) of XSPH (4.14): ẋ = M v, ρ̄_ab = (ρ_a + ρ_b)/2 as the solver sums."""
    N = m.size
    mi, mj = m[i], m[j]
    s = eps_x * W / (0.5 * (rho[i] + rho[j]))
    diag = 1.0 - (np.bincount(i, weights=mj * s, minlength=N)
                  + np.bincount(j, weights=mi * s, minlength=N))
    Ms = sps.coo_matrix((np.concatenate([diag, mj * s, mi * s]),
                         (np.concatenate([np.arange(N), i, j]),
                          np.concatenate([np.arange(N), j, i]))), shape=(N, N)).tocsr()
    return sps.kron(Ms, sps.identity(d), format="csr")


def _variable_h_block(cf, ph, ker, pairs, cA, R, fn, fn1, Wdp):
    """−∂a/∂h (dN × N) of the fluid's pair force at h_ab = (h_a + h_b)/2 (δh_ab =
    ½(δh_a + δh_b)), through ∂_h W' and ∂_h f of the kernel's scaling form
    W = σ h^{−d} w(r/h): ∂_hW = −(dW + rW′)/h, ∂_hW′ = −((d+1)W′ + rW″)/h; Δp of f
    following h (``dp_follows_h``: ∂_h f = −rW′/(hW(Δp)), Δp = ``dp`` at the
    configuration) or fixed (∂_h f = [∂_hW(r) − f ∂_hW(Δp)]/W(Δp))."""
    i, j, dx, r, hp, W, W1, W2 = pairs
    d, N = cf.dim, cf.n
    dhW1 = -((d + 1) * W1 + r * W2) / hp
    if ph.dp_follows_h:
        dhf = -r * W1 / (hp * Wdp)
    else:
        Wd, Wd1, _ = ker.all_derivatives(np.full_like(hp, cf.dp), hp, dim=d)
        dhf = (-(d * W + r * W1) / hp + (W / Wdp) * (d * Wd + cf.dp * Wd1) / hp) / Wdp
    dF = cA * dhW1 + R * (ph.n * fn1 * dhf * W1 + fn * dhW1)   # ∂_h of the pair's F = Φ'
    e = dx / r[:, None]
    mi, mj = cf.m[i], cf.m[j]
    comp = np.arange(d)
    rows = (np.concatenate([i, i, j, j])[:, None] * d + comp[None, :]).ravel()
    cols = np.repeat(np.concatenate([i, j, i, j]), d)
    vi, vj = 0.5 * (mj * dF)[:, None] * e, -0.5 * (mi * dF)[:, None] * e
    return sps.coo_matrix((np.concatenate([vi, vi, vj, vj]).ravel(), (rows, cols)),
                          shape=(N * d, N)).tocsr()


def particle_dynamical_matrix(cf: Configuration, ph: Physics):
    """D (dN × dN, CSR) with ξ̈ = −D ξ for configuration ``cf`` and physics ``ph``, and
    a dict of the state it was built about (``rho``, ``P``, ``npair``).

    Blocks (module docstring): K_x from the Hessian of the pair potential Φ_ab
    ((2.1), (2.4)), K_ρ = −∂a/∂ρ (B of (3.8)–(3.9), κ of (2.8)–(2.9) with ``local_R``),
    C = ∂ρ/∂x (summation, or (3.2) integrated), M the XSPH map (4.14).  A configuration
    with a stress state (``cf.S``) is the solid's: :func:`solid_dynamical_matrix`.
    """
    ker, d, N = get_kernel(ph.kernel), cf.dim, cf.n
    density, positive = ph.density_rule, ph.positive_term is not False
    h = cf.h
    i, j, dx, r = _pairs(cf, ker.radius * float(h.max()))
    hp = 0.5 * (h[i] + h[j])
    W, W1, W2 = ker.all_derivatives(r, hp, dim=d)
    keep = (W1 != 0) | (W != 0)
    i, j, dx, r, hp, W, W1, W2 = (a[keep] for a in (i, j, dx, r, hp, W, W1, W2))
    rho = _density(cf, ker, i, j, W) if density == "summation" else cf.rho
    if cf.S is not None:
        return solid_dynamical_matrix(cf, ph, (i, j, dx, r, hp, W, W1, W2), rho)
    eos = get_eos(ph.eos)
    kw = {"rho0": ph.rho0, "c0": ph.c0, "gamma": ph.gamma}
    P = eos.pressure(rho, **kw)
    B = eos.B(rho, **kw)
    A = P / rho**2
    R = indexed_pair_R(P, rho, i, j, ph.eps, positive_term=positive)
    Wdp = ker.W(cf.dp, hp, dim=d)
    f = W / Wdp
    n = ph.n
    fn = f**n
    fn1 = np.zeros_like(f)
    np.power(f, n - 1, out=fn1, where=f > 0)          # f^{n−1}, 0 where f = 0
    cA = A[i] + A[j]
    dphi = (cA + R * fn) * W1
    d2phi = cA * W2 + R * (fn * W2 + n * fn1 * W1**2 / Wdp)
    e = dx / r[:, None]
    ee = e[:, :, None] * e[:, None, :]
    eye = np.eye(d)[None]
    H = d2phi[:, None, None] * ee + (dphi / r)[:, None, None] * (eye - ee)
    mi, mj = cf.m[i], cf.m[j]
    shape = (N * d, N * d)
    rows = np.concatenate([i, i, j, j])
    cols = np.concatenate([i, j, j, i])
    vals = np.concatenate([mj[:, None, None] * H, -mj[:, None, None] * H,
                           mi[:, None, None] * H, -mi[:, None, None] * H])
    Kx = _blocks(rows, cols, vals, shape).tocsr()
    # density response: δρ_a = Σ_b m_b g_ab·(δx_a − δx_b), g_ab = ∇_aW_ab = (W'/r) dx_ab
    g = (W1 / r)[:, None] * dx
    comp = np.arange(d)
    C = _density_map(cf.m, i, j, g, N)
    # −∂a/∂ρ: B and, with R from the local pressure, ∂R_ab/∂ρ on the rule's branch
    if ph.local_R:
        k_neg = linearised_R(P, rho, B, ph.eps, positive_term=False)[1]
        k_pos = linearised_R(P, rho, B, ph.eps, positive_term=True)[1]
        both = (P[i] > 0) & (P[j] > 0) if positive else np.zeros(i.size, bool)
        ki = np.where(both, k_pos[i], k_neg[i])
        kj = np.where(both, k_pos[j], k_neg[j])
    else:
        ki = kj = np.zeros(i.size)
    si = B[i] + ki * fn                 # ∂(pair coefficient)/∂ρ_i
    sj = B[j] + kj * fn
    krow = (np.concatenate([i, i, j, j])[:, None] * d + comp[None, :]).ravel()
    kcol = np.repeat(np.concatenate([i, j, i, j]), d)
    kval = np.concatenate([(mj * si)[:, None] * g, (mj * sj)[:, None] * g,
                           -(mi * si)[:, None] * g, -(mi * sj)[:, None] * g]).ravel()
    Krho = sps.coo_matrix((kval, (krow, kcol)), shape=(N * d, N)).tocsr()
    KC = Krho @ C
    if ph.h_mode == "variable":                      # δh_a = −h_a δρ_a/(d ρ_a), δρ = C ξ
        KC = KC + _variable_h_block(cf, ph, ker, (i, j, dx, r, hp, W, W1, W2), cA, R, fn,
                                    fn1, Wdp) @ (sps.diags(-h / (d * rho)) @ C)
    if ph.xsph > 0:
        M = _xsph_map(cf.m, i, j, W, rho, ph.xsph, d)
        D = (Kx + KC) @ M if density == "summation" else Kx @ M + KC
    else:
        D = Kx + KC
    D = sps.csr_matrix(D)
    D.sum_duplicates()
    return D, {"rho": rho, "P": P, "npair": int(i.size)}


# --------------------------------------------------------------------------- the solid
def hooke_jaumann(S, gamma, mu, trace_factor):
    """δS = 2μ dev_t(sym Γ) + S ωᵀ + ω S, ω = antisym Γ, dev_t(A) = A − t_f tr(A) I: the
    stress rate (4.8)–(4.9) about a state at rest integrated over the linear system's
    displacement gradient Γ (S fixed), for (..., d, d) arrays.

    Examples
    --------
    >>> G = np.array([[0.0, -1.0], [1.0, 0.0]])               # a rotation by 1 rad
    >>> hooke_jaumann(np.diag([1.0, 0.0]), G, 0.3, 1 / 3).tolist()   # S rotates with it
    [[0.0, 1.0], [1.0, 0.0]]
    """
    gamma = np.asarray(gamma, dtype=float)
    d = gamma.shape[-1]
    gt = np.swapaxes(gamma, -1, -2)
    sym, om = 0.5 * (gamma + gt), 0.5 * (gamma - gt)
    tr = np.trace(gamma, axis1=-2, axis2=-1)[..., None, None]
    return (2.0 * mu * (sym - trace_factor * tr * np.eye(d)) + S @ np.swapaxes(om, -1, -2)
            + om @ S)


def _block_diag(Z):
    """A block-diagonal sparse matrix from per-particle blocks Z (N, p, q)."""
    N, p, q = Z.shape
    rows = np.broadcast_to(np.arange(N)[:, None, None] * p + np.arange(p)[None, :, None], Z.shape)
    cols = np.broadcast_to(np.arange(N)[:, None, None] * q + np.arange(q)[None, None, :], Z.shape)
    return sps.coo_matrix((Z.ravel(), (rows.ravel(), cols.ravel())), shape=(N * p, N * q)).tocsr()


def solid_dynamical_matrix(cf: Configuration, ph: Physics, pairs, rho):
    """D (dN × dN, CSR) of the elastic solid about ``cf`` (its stress state ``cf.S``, ρ the
    state's or the summation density ``rho``), ξ̃̈ = −D ξ̃ with ξ̃ = ∫δv dt; and the state
    dict (``rho``, ``P``, ``npair``).  ``pairs``: (i, j, dx, r, h_ab, W, W', W'') of the
    neighbour search.

    The solver's equations (:mod:`simulate.terms.elastic`): a_a = Σ_b m_b [T_ab ∇_aW_ab +
    R_ab ∇_aψ_ab], T_ab = σ_a/ρ_a² + σ_b/ρ_b², σ = −P I + S, R_ab = R_a + R_b of the rule,
    ψ = W^{n+1}/((n+1)W(Δp)^n) (so ∇ψ = f^n ∇W).  Linear system from rest (module
    docstring):

    * positions, δx = M ξ̃ (M the XSPH map, I without XSPH): K_x, the pair blocks
      −m_b (T_ab Hess W + R_ab Hess ψ) with the background tensors T_ab, R_ab;
    * density, δρ = C ξ̃ (continuity) or C M ξ̃ (summation): δ(σ/ρ²) = −(B I + 2S/ρ³) δρ,
      and with R local δR = ε(−c_s² 𝓛[I] + ∂R/∂ρ) δρ;
    * stress, δS = J Γ, Γ = G ξ̃ (:func:`hooke_jaumann` per particle): δ(σ/ρ²) = δS/ρ²,
      and with R local δR = ε 𝓛[δS].

    𝓛 = ∂R/∂σ and ∂R/∂ρ per particle are the rule's own linearisation
    (:func:`dispersion.artificial_stress.linearised_R_stress`, with ``switch_slope``);
    the background R_a is :func:`dispersion.artificial_stress.particle_R_stress`.
    """
    i, j, dx, r, hp, W, W1, W2 = pairs
    ker, d, N = get_kernel(ph.kernel), cf.dim, cf.n
    res = ph.resolve(d)
    rule, eps = res.stress_rule, ph.eps
    eos = get_eos(ph.eos)
    kw = {"rho0": ph.rho0, "c0": ph.c0, "gamma": ph.gamma}
    P, B, cs2 = eos.pressure(rho, **kw), eos.B(rho, **kw), eos.sound_speed2(rho, **kw)
    eye = np.eye(d)
    S = cf.S
    sigma = S - P[:, None, None] * eye
    r2 = (rho**2)[:, None, None]
    A = sigma / r2
    Rp = particle_R_stress(sigma, rho, eps, rule=rule)
    Wdp = ker.W(cf.dp, hp, dim=d)
    f = W / Wdp
    n = ph.n
    fn = f**n
    fn1 = np.zeros_like(f)
    np.power(f, n - 1, out=fn1, where=f > 0)
    e = dx / r[:, None]
    ee = e[:, :, None] * e[:, None, :]
    trans = eye[None] - ee
    HW = W2[:, None, None] * ee + (W1 / r)[:, None, None] * trans
    Hpsi = (fn * W2 + n * fn1 * W1**2 / Wdp)[:, None, None] * ee \
        + (fn * W1 / r)[:, None, None] * trans
    Q = (A[i] + A[j]) @ HW + (Rp[i] + Rp[j]) @ Hpsi
    mi, mj = cf.m[i], cf.m[j]
    shape = (N * d, N * d)
    Kx = _blocks(np.concatenate([i, i, j, j]), np.concatenate([i, j, j, i]),
                 np.concatenate([-mj[:, None, None] * Q, mj[:, None, None] * Q,
                                 -mi[:, None, None] * Q, mi[:, None, None] * Q]), shape).tocsr()
    g = (W1 / r)[:, None] * dx                       # ∇_iW_ij per pair
    C = _density_map(cf.m, i, j, g, N)
    # F: per-particle tensor perturbations δY_a (N·d² vector, [a, p, k]) to accelerations,
    # δa_i = m_j (δY_i + δY_j) g, δa_j = −m_i (δY_i + δY_j) g (weights w: 1 or f^n)
    dd = d * d
    pp, kk = np.meshgrid(np.arange(d), np.arange(d), indexing="ij")
    ri, rj = i[:, None, None] * d + pp, j[:, None, None] * d + pp
    ci, cj = i[:, None, None] * dd + pp * d + kk, j[:, None, None] * dd + pp * d + kk
    gk = np.broadcast_to(g[:, None, :], (i.size, d, d))

    def tensor_force(w):
        vi, vj = (w * mj)[:, None, None] * gk, -(w * mi)[:, None, None] * gk
        return sps.coo_matrix((np.concatenate([vi, vi, vj, vj]).ravel(),
                               (np.concatenate([ri, ri, rj, rj]).ravel(),
                                np.concatenate([ci, cj, ci, cj]).ravel())),
                              shape=(N * d, N * dd)).tocsr()
    FA = tensor_force(np.ones_like(W))
    # G: Γ_a^{kl} = Σ_b V_b (ξ̃_b − ξ̃_a)^k g_ab^l, V = m/ρ (the solver's grad_v sum)
    V = cf.m / rho
    gi, gj = i[:, None, None] * dd + pp * d + kk, j[:, None, None] * dd + pp * d + kk
    xi_, xj_ = i[:, None, None] * d + pp, j[:, None, None] * d + pp
    gl = np.broadcast_to(g[:, None, :], (i.size, d, d))
    vJ, vI = V[j][:, None, None] * gl, V[i][:, None, None] * gl
    G = sps.coo_matrix((np.concatenate([vJ, -vJ, vI, -vI]).ravel(),
                        (np.concatenate([gi, gi, gj, gj]).ravel(),
                         np.concatenate([xj_, xi_, xj_, xi_]).ravel())),
                       shape=(N * dd, N * d)).tocsr()
    # J: the Hooke–Jaumann map per particle, (N, d², d²), column (k, l) its response to E_kl
    J = np.empty((N, d, d, d, d))
    for a in range(d):                        # over the d² basis tensors, not the particles
        for b in range(d):
            E = np.zeros((d, d))
            E[a, b] = 1.0
            J[:, :, :, a, b] = hooke_jaumann(S, E, ph.mu, ph.trace_factor)
    J = J.reshape(N, dd, dd)
    ZA = J / (rho**2)[:, None, None]                          # δ(σ/ρ²) from δS
    YA = (-B[:, None, None] * eye - 2.0 * S / (rho**3)[:, None, None]).reshape(N, dd, 1)
    Zs, Ys = FA @ _block_diag(ZA), FA @ _block_diag(YA)
    if ph.local_R and eps != 0:
        _, L1, dR1 = linearised_R_stress(sigma, rho, rule=rule, switch_slope=ph.switch_slope)
        L = (eps * L1).reshape(N, dd, dd)
        YR = (eps * (-cs2[:, None, None] * np.einsum("aijpp->aij", L1) + dR1)).reshape(N, dd, 1)
        FR = tensor_force(fn)
        Zs = Zs + FR @ _block_diag(L @ J)
        Ys = Ys + FR @ _block_diag(YR)
    Kstress, Krho = -(Zs @ G), -(Ys @ C)
    if ph.xsph > 0:
        M = _xsph_map(cf.m, i, j, W, rho, ph.xsph, d)
        D = Kx @ M + Kstress + (Krho @ M if ph.density_rule == "summation" else Krho)
    else:
        D = Kx + Kstress + Krho
    D = sps.csr_matrix(D)
    D.sum_duplicates()
    return D, {"rho": rho, "P": P, "npair": int(i.size)}
