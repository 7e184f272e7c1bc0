"""Elastic D(k): small oscillations of a prestressed SPH solid lattice with artificial stress.

Derivation, limits and proof: ``docs/elastic_dispersion.md``.  In the engine the
solid is an operator model (:class:`SolidModel`) of :mod:`dispersion.models`, selected by
the elastic options ``mu``, ``stress``, ``stress_rule``, ``trace_factor`` of
:func:`dispersion.omega2`, ``dynamical_matrix``, ``modes``, ``polarised_omega2`` and
:func:`dispersion.critical_eps`.

The solid (the solver's conventions, docs/solver_core.md): momentum (4.11) with ∇_a, σ = −P I + S (4.6), P from
the EOS (P = c₀²(ρ − ρ₀), (4.7), or Tait), continuity density (3.2), S by (4.8)–(4.10)
with the SPH velocity gradient Σ_b (m_b/ρ_b)(v_b − v_a) ⊗ ∇_a W_ab and the trace factor
t_f, artificial stress R_ab f^n (4.12)–(4.13) by :mod:`dispersion.artificial_stress`,
XSPH (4.14).  Linearised about a uniform state (ρ̄, S̄, v = 0) with ξ̃ = ∫δv dt (not the
XSPH displacement X = χ ξ̃), ``ξ̃̈ = −D ξ̃`` with, in the lattice sums of
:mod:`dispersion.lattice_sums` (t, t_R = ``tf``, G_W, G_R, SW) and m, ρ̄, c = m/ρ̄,

    D = −χ m [(2/ρ̄²) σ̄ G_W + 2 R̄ G_R]                       geometric (positions)
        + χ_ρ (m² B t tᵀ + (2m²/ρ̄³) S̄ t tᵀ)                   δρ in σ/ρ²
        − (m/ρ̄²) 𝕊·t                                         δS in σ/ρ²
        − m (𝓛[−c_s² ρ₁ I + 𝕊] + (∂R/∂ρ) ρ₁)·t_R             δR (local R only)

with χ = 1 − ε_X (m/ρ̄) SW (XSPH, on the geometric part only), χ_ρ = 1 (continuity
density; χ for summation density), ρ₁ = χ_ρ m t·ξ̃ and
𝕊 ξ̃ = 2μ dev_t(sym Γ) + S̄ ωᵀ + ω S̄, Γ = −c ξ̃ tᵀ, ω = antisym Γ.  D is real and in
general not symmetric; it is exactly D₀ + ε D₁ (R̄ and 𝓛 are ∝ ε).  The artificial-stress
rules have no positive-pressure term (2.9): at μ = 0 and S̄ = 0 the solid operator equals
the fluid's with ``positive_term=False``.

Units: Δp = ρ₀ = c₀ = 1; k in 1/Δp, stresses and μ in ρ₀c₀², ω² in (c₀/Δp)².
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from . import operator as op
from .artificial_stress import linearised_R_stress
from .eos import get_eos
from .kernels import get_kernel
from .lattice_sums import radial_tables
from .lattices import get_lattice
from .models import OperatorModel
from .physics import check_number

__all__ = ["SolidCoefficients", "SolidModel", "SOLID_TERMS", "stress_state",
           "long_wave_moments", "eigvals_sorted"]


# ----------------------------------------------------------------------------- coefficients
@dataclass(frozen=True)
class SolidCoefficients:
    """Coefficients of the solid D on the (ε, ρ̄, γ) grid (ne, nr, ng, …).

    ``m``, ``rho`` = ρ̄, ``B`` = d(P/ρ²)/dρ, ``cs2`` = dP/dρ, ``mu``, ``tf`` (t_f),
    ``cL2`` = c_s² + 2μ(1 − t_f)/ρ̄ (the continuum longitudinal ω²/k²); tensors (…, d, d):
    ``sigma`` = σ̄ = −P̄I + S̄, ``S`` = S̄, ``Rbar`` = R̄ (∝ ε), ``K`` = ε(−c_s² 𝓛[I] + ∂R/∂ρ)
    (the density response of R; 0 frozen); ``L`` (…, d, d, d, d) = 𝓛 = ∂R/∂σ (∝ ε; 0
    frozen).
    """

    m: np.ndarray
    rho: np.ndarray
    B: np.ndarray
    cs2: np.ndarray
    mu: np.ndarray
    tf: np.ndarray
    cL2: np.ndarray
    sigma: np.ndarray
    S: np.ndarray
    Rbar: np.ndarray
    K: np.ndarray
    L: np.ndarray


def solid_coefficients(params, eos, mass, phys, *, local_R) -> SolidCoefficients:
    """The coefficients for every (ε, ρ̄, γ) of ``params`` (``phys``: the options)."""
    d = phys.dim
    eps = params["eps"][:, None, None]
    rho = params["rho_ratio"][None, :, None]
    gam = params["gamma"][None, None, :]
    shape = np.broadcast_shapes(eps.shape, rho.shape, gam.shape)
    P = eos.pressure(rho, gamma=gam)                                  # (1, nr, ng)
    cs2 = eos.sound_speed2(rho, gamma=gam)
    B = eos.B(rho, gamma=gam)
    eye = np.eye(d)
    sigma = -P[..., None, None] * eye + phys.stress                   # (1, nr, ng, d, d)
    R1, L1, dR1 = linearised_R_stress(sigma, np.broadcast_to(rho, P.shape),
                                      rule=phys.stress_rule, switch_slope=phys.switch_slope)
    e4 = eps[..., None, None]
    Rbar = e4 * R1
    if local_R:
        L = eps[..., None, None, None, None] * L1
        K = e4 * (-cs2[..., None, None] * np.einsum("...ijpp->...ij", L1) + dR1)
    else:
        L = np.zeros(shape + (d,) * 4)
        K = np.zeros(shape + (d, d))
    m = np.asarray(mass, float)[None, :, None]
    mu = np.full(shape, phys.mu)

    def full(a, trail=()):
        return np.broadcast_to(a, shape + trail)
    return SolidCoefficients(
        m=full(m), rho=full(rho), B=full(B), cs2=full(cs2), mu=mu,
        tf=np.full(shape, phys.trace_factor),
        cL2=full(cs2 + 2 * phys.mu * (1 - phys.trace_factor) / rho),
        sigma=full(sigma, (d, d)), S=full(phys.stress, (d, d)), Rbar=full(Rbar, (d, d)),
        K=full(K, (d, d)), L=full(L, (d,) * 4))


# ----------------------------------------------------------------------------- terms
def _stress_tensor(t, c, mu, S, tf):
    """𝕊[..., i, j, l]: δS = i 𝕊 ξ̃ for the Bloch amplitude ξ̃ (stress rate (4.8) integrated
    with S̄ constant): 2μ dev_t(sym Γ) + S̄ ωᵀ + ω S̄, Γ^{ij} = −c δ^{il} t^j."""
    d = t.shape[-1]
    eye = np.eye(d)
    G = -c[..., None, None, None] * eye[:, None, :] * t[..., None, :, None]   # [i, j, l]
    Gt = np.swapaxes(G, -3, -2)
    sym, om = 0.5 * (G + Gt), 0.5 * (G - Gt)
    tr = -c[..., None] * t                                                    # [l]
    dev = sym - tf[..., None, None, None] * eye[:, :, None] * tr[..., None, None, :]
    jaum = np.einsum("...ik,...jkl->...ijl", S, om) + np.einsum("...ikl,...kj->...ijl", om, S)
    return 2 * mu[..., None, None, None] * dev + jaum


@dataclass(frozen=True)
class TensorTerm:
    """``C @ S`` with C a d×d coefficient and S a d×d lattice sum (positions)."""

    name: str
    sum: str
    coefficient: object
    equation: str = ""
    drive: str = "position"

    @property
    def needs(self):
        return (self.sum,)

    def contribution(self, sums, coef, layout=None):
        lay = layout or op.GRID
        return lay.tensor(self.coefficient(coef)) @ lay.sums(sums.get(self.sum), 2)


@dataclass(frozen=True)
class TensorOuterTerm:
    """``(C u) vᵀ`` with C a d×d coefficient, u = ``left``, v = ``right`` (density-driven)."""

    name: str
    left: str
    right: str
    coefficient: object
    equation: str = ""
    drive: str = "density"

    @property
    def needs(self):
        return (self.left, self.right)

    def contribution(self, sums, coef, layout=None):
        lay = layout or op.GRID
        u = np.einsum("...ij,...j->...i", lay.tensor(self.coefficient(coef)),
                      lay.sums(sums.get(self.left), 1))
        return u[..., :, None] * lay.sums(sums.get(self.right), 1)[..., None, :]


@dataclass(frozen=True)
class StressTerm:
    """δS in the momentum equation: −(m/ρ̄²) 𝕊·t (4.8)–(4.11); with R local also the shear
    part of δR, −m 𝓛[𝕊]·t_R (4.12)–(4.13).  Driven by the velocity gradient (no XSPH χ)."""

    name: str = "deviatoric_stress"
    local_R: bool = True
    equation: str = "(4.8)-(4.11): −(m/ρ̄²) 𝕊 t; (4.13) linearised: −m 𝓛[𝕊] t_R"
    drive: str = "stress"

    @property
    def needs(self):
        return ("t", "tf") if self.local_R else ("t",)

    def contribution(self, sums, coef, layout=None):
        lay = layout or op.GRID
        t = lay.sums(sums.get("t"), 1)
        c, mu, tf = (lay.coef(x, 0) for x in (coef.m / coef.rho, coef.mu, coef.tf))
        shp = np.broadcast_shapes(t.shape[:-1], c.shape)
        SS = _stress_tensor(np.broadcast_to(t, shp + t.shape[-1:]), np.broadcast_to(c, shp),
                            np.broadcast_to(mu, shp), lay.tensor(coef.S), np.broadcast_to(tf, shp))
        m, rho = lay.coef(coef.m, 2), lay.coef(coef.rho, 2)
        D = -(m / rho**2) * np.einsum("...ijl,...j->...il", SS, t)
        if self.local_R:
            tR = lay.sums(sums.get("tf"), 1)
            R1 = np.einsum("...ijpq,...pql->...ijl", lay.tensor(coef.L), SS)
            D = D - m * np.einsum("...ijl,...j->...il", R1, tR)
        return D


def _geometric(c):
    return -2 * (c.m / c.rho**2)[..., None, None] * c.sigma


#: The solid operator, term by term.
SOLID_TERMS = (
    TensorTerm("geometric", "GW", _geometric,
               "(4.11) positions: −(2m/ρ̄²) σ̄ G_W (prestress stiffness)"),
    TensorTerm("artificial_stress", "GR", lambda c: -2 * c.m[..., None, None] * c.Rbar,
               "(4.12)-(4.13) positions: −2m R̄ G_R"),
    TensorOuterTerm("density", "t", "t",
                    lambda c: (c.m**2 * c.B)[..., None, None] * np.eye(c.S.shape[-1])
                    + (2 * c.m**2 / c.rho**3)[..., None, None] * c.S,
                    "(3.2), (4.11): m²(B I + 2S̄/ρ̄³) t tᵀ"),
    TensorOuterTerm("local_artificial_stress", "tf", "t",
                    lambda c: -(c.m**2)[..., None, None] * c.K,
                    "(4.13) linearised, density part: −m² (𝓛[−c_s² I] + ∂R/∂ρ) t_R tᵀ"),
)


class SolidModel(OperatorModel):
    """The elastic solid (:mod:`dispersion.models`): the fluid's lattice sums, tensor
    coefficients on the (ε, ρ̄, γ) grid; D is never symmetric.

    Examples
    --------
    >>> from dispersion import Physics
    >>> from dispersion.api import build_model
    >>> m = build_model(Physics(mu=0.22).resolve(2))
    >>> [t.name for t in m.terms(local_R=True)]
    ['geometric', 'artificial_stress', 'density', 'local_artificial_stress', 'deviatoric_stress']
    """

    name = "solid"

    def coefficients(self, params, eos, mass, tables, *, local_R):
        return solid_coefficients(params, eos, mass, self.phys, local_R=local_R)

    def terms(self, local_R):
        t = SOLID_TERMS if local_R else SOLID_TERMS[:3]
        return t + (StressTerm(local_R=local_R),)

    def cs2_ref(self, coef):
        """(nr, ng): c_s² + 2μ(1 − t_f)/ρ̄, the continuum longitudinal ω²/k² (no prestress)."""
        return coef.cL2[0]

    def invariant(self, lattice, coef):
        """Whether D(gk) = g D(k) gᵀ for every g of the lattice's point group: S̄, R̄ and 𝓛
        invariant (a prestress, or the component rule's frame, breaks the symmetry)."""
        def same(a, b):
            return np.max(np.abs(a - b)) <= 1e-12 * max(1.0, float(np.max(np.abs(b))))
        for g in lattice.point_group():
            for T in (coef.S, coef.Rbar):
                if not same(np.einsum("ia,jb,...ab->...ij", g, g, T), T):
                    return False
            if not same(np.einsum("ia,jb,pc,qd,...abcd->...ijpq", g, g, g, g, coef.L), coef.L):
                return False
        return True

    def attrs(self):
        p = self.phys
        out = {"h_mode": p.h_mode, "density": p.density, "mu": p.mu,
               "stress": repr(p.stress.tolist()), "stress_rule": p.stress_rule,
               "trace_factor": p.trace_factor, "switch_slope": p.switch_slope}
        if p.dp_f != 1.0:
            out["dp_f"] = p.dp_f
        return out


def eigvals_sorted(D):
    """Eigenvalues of real non-symmetric matrices (..., d, d), complex, ordered by real then
    imaginary part (a complex pair: −Im first), |Im| below 1e-14|λ| set to 0.

    Examples
    --------
    >>> eigvals_sorted(np.array([[0.0, 1.0], [-1.0, 0.0]])).tolist()
    [-1j, 1j]
    """
    w = np.asarray(op.eigvals(np.asarray(D, dtype=float), False), complex)
    w = np.where(np.abs(w.imag) <= 1e-14 * np.maximum(np.abs(w), 1e-300), w.real + 0j, w)
    order = np.lexsort((w.imag, w.real), axis=-1)
    return np.take_along_axis(w, order, axis=-1)


def _array(name, value):
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") \
            from None
    if np.asarray(value).dtype == bool:
        raise ValueError(f"{name} must be numbers, not bools: {value!r}")
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be non-empty and finite, got {value!r}")
    return arr


# ----------------------------------------------------------------------------- stress states
def stress_state(principal, angle=0.0, *, mu=0.22, trace_factor=1 / 3, eos="linear",
                 gamma=7.0):
    """(ρ̄/ρ₀, S̄) of the uniform elastic state whose total stress σ̄ = −P(ρ̄) I + S̄ has the
    given principal stresses, reached by a small homogeneous strain ε from the reference
    state (ρ₀, S = 0): ρ̄ = ρ₀(1 − tr ε) (linearised continuity) and S̄ = 2μ(ε − t_f tr ε I)
    (Hooke's law (4.8) integrated).  The trace of σ̄ fixes tr ε (one monotone scalar
    equation, exact for the linear EOS (4.7)); then S̄ = σ̄ + P̄ I.

    Parameters
    ----------
    principal : array (d,) or (Ns, d)
        Principal total stresses σ₁, σ₂ (, σ₃) in ρ₀c₀² (tension > 0).
    angle : float or (Ns,) array
        2D: angle of the σ₁ axis from the lattice x axis in radians; ignored in 1D; in 3D
        the principal axes are the coordinate axes (angle must be 0).

    Returns
    -------
    rho_ratio : (Ns,) array;  S : (Ns, d, d) array

    Examples
    --------
    >>> r, S = stress_state([0.05, 0.0], 0.0, mu=0.22)       # uniaxial tension along x
    >>> round(float(r[0]), 6), (S[0].round(6) + 0.0).tolist()
    (0.976708, [[0.026708, 0.0], [0.0, -0.023292]])
    """
    p = _array("principal", principal)
    if p.ndim not in (1, 2) or p.shape[-1] not in (1, 2, 3):
        raise ValueError(f"principal must be (d,) or (N, d) principal stresses, got {p.shape}")
    single = p.ndim == 1
    p = np.atleast_2d(p)
    d = p.shape[-1]
    ang = _array("angle", angle)
    if ang.ndim > 1:
        raise ValueError(f"angle must be a number or a 1-D array, got shape {ang.shape}")
    if d == 3 and np.any(ang != 0):
        raise ValueError("in 3D the principal axes are the coordinate axes: angle must be 0")
    try:
        ns = np.broadcast_shapes(p.shape[:1], np.atleast_1d(ang).shape)
    except ValueError:
        raise ValueError(f"principal ({p.shape[0]} states) and angle ({ang.size} angles) "
                         "must have the same length, or one of them one entry") from None
    single = single and ns == (1,)              # one principal state at several angles: all
    p = np.broadcast_to(p, ns + (d,))
    ang = np.broadcast_to(np.atleast_1d(ang), ns)
    muv = check_number("mu", mu, low=0.0)
    tf = check_number("trace_factor", trace_factor, low=0.0, high=1.0)
    eo = get_eos(eos)
    gam = check_number("gamma", gamma, low=0.0, strict_low=True)
    sig = np.zeros(ns + (d, d))
    if d == 2:
        c, s = np.cos(ang), np.sin(ang)
        Q = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)   # columns: axes
        sig = np.einsum("nik,nk,njk->nij", Q, p, Q)
    else:
        sig[:, np.arange(d), np.arange(d)] = p
    rho = np.empty(ns)
    for i, tr in enumerate(np.trace(sig, axis1=-2, axis2=-1)):   # loop over states only

        def f(e, tr=tr):
            return -d * float(eo.pressure(1.0 - e, gamma=gam)) + 2 * muv * (1 - d * tf) * e - tr
        if f(-0.5) * f(0.5) > 0:
            raise ValueError(f"principal={p[i].tolist()!r} (state {i}): no density in "
                             "(0.5, 1.5) rho0 carries this mean stress with this eos/mu "
                             f"(|stress| must be well below rho0 c0^2; mean stress "
                             f"{tr / d:.4g} rho0 c0^2)")
        rho[i] = 1.0 - scipy.optimize.brentq(f, -0.5, 0.5, xtol=1e-15, rtol=1e-15)
    P = eo.pressure(rho, gamma=gam)
    S = sig + P[:, None, None] * np.eye(d)
    if single:
        return rho[:1], S[:1]
    return rho, S


def long_wave_moments(lattice="square", h_over_dp=1.5, n=4, *, kernel="cubic_spline",
                      khat=None):
    """Lattice moments of the long-wave limit (docs/elastic_dispersion.md, "Long waves").

    α = −(V/d) Σ r W'(r) (t → −(α/V) k), α_R the same for ψ = W^{n+1}/((n+1)W(Δp)^n),
    and 𝒩_W(k̂) = V Σ (k̂·r)² Hess W(r), 𝒩_R(k̂) likewise (G_W → k² 𝒩_W/(2V)); in the
    continuum α = 1, 𝒩_W = 2k̂k̂ᵀ.

    Examples
    --------
    >>> a, aR, NW, NR = long_wave_moments("square", 1.5)
    >>> round(a, 4), (NW.round(4) + 0.0).tolist()
    (1.0067, [[1.7617, 0.0], [0.0, 0.0156]])
    """
    ker, lat = get_kernel(kernel), get_lattice(lattice)
    h = check_number("h_over_dp", h_over_dp, low=1.0 / ker.radius, strict_low=True)
    d = lat.dim
    kh = np.eye(d)[0] if khat is None else np.asarray(khat, float) / np.linalg.norm(khat)
    off = lat.offsets(ker.radius * h)
    tab = radial_tables(ker, d, off, np.array([h]), np.array([float(n)]))
    r = np.linalg.norm(off, axis=1)
    w2 = (off @ kh) ** 2
    alpha = -lat.volume * np.sum(r * np.einsum("mi,mi->m", tab["gW"][0], off / r[:, None])) / d
    alpha_R = -lat.volume * np.sum(r * np.einsum("mi,mi->m", tab["gWf"][0],
                                                 off / r[:, None])) / d
    NW = lat.volume * np.einsum("m,mij->ij", w2, tab["HW"][0]) + 0.0
    NR = lat.volume * np.einsum("m,mij->ij", w2, tab["HR"][0]) + 0.0
    return float(alpha), float(alpha_R), NW, NR
