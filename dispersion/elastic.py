"""Elastic D(k): small oscillations of a prestressed SPH solid lattice with artificial stress.

PROTOTYPE — the integration point for the refactored operator engine (issue 13; see
``docs/elastic_dispersion.md``, "Integration notes").  The functions here take the
elastic parameters the engine's ``omega2`` / ``dynamical_matrix`` / ``modes`` /
``critical_eps`` are to gain: ``mu``, ``stress``, ``stress_rule``, ``trace_factor``.

The solid (COMMON.md conventions): momentum (4.11) with ∇_a, σ = −P I + S (4.6), P from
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
general not symmetric; it is exactly D₀ + ε D₁ (R̄ and 𝓛 are ∝ ε).

Units: Δp = ρ₀ = c₀ = 1; k in 1/Δp, stresses and μ in ρ₀c₀², ω² in (c₀/Δp)².
"""
from __future__ import annotations

from numbers import Real

import numpy as np
import scipy.optimize
import xarray as xr

from .artificial_stress import STRESS_RULES, linearised_R_stress
from .eos import get_eos
from .kernels import get_kernel
from .lattice_sums import lattice_sums, radial_tables
from .lattices import direction_vector, get_lattice

__all__ = ["DENSITIES", "ElasticSetup", "prepare_elastic", "elastic_D01", "stress_state",
           "elastic_dynamical_matrix", "elastic_omega2", "elastic_modes", "eigvals_sorted",
           "long_wave_moments"]

#: Density formulations: ``continuity`` (3.2), the solid scenes' choice; ``summation``.
DENSITIES = ("continuity", "summation")
#: Wavevectors per block of the vectorised assembly (bounds the temporaries' memory).
CHUNK = 4096


# ----------------------------------------------------------------------------- validation
def _number(name, value, *, low=None, high=None, strict_low=False):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Real, np.number)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (v <= low if strict_low else v < low):
        raise ValueError(f"{name} must be {'>' if strict_low else '>='} {low}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high}, got {value!r}")
    return v


def _array(name, value, *, low=None, strict_low=False):
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") \
            from None
    if arr.dtype == bool or np.asarray(value).dtype == bool:
        raise ValueError(f"{name} must be numbers, not bools: {value!r}")
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be non-empty and finite, got {value!r}")
    if low is not None:
        bad = arr <= low if strict_low else arr < low
        if np.any(bad):
            raise ValueError(f"{name} must be {'>' if strict_low else '>='} {low}, got "
                             f"{float(arr[bad].ravel()[0])!r}")
    return arr


def _choice(name, value, options):
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; choose one of {list(options)}")
    return value


def _flag(name, value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def _stress_batch(stress, dim):
    S = _array("stress", 0.0 if stress is None else stress)
    if S.ndim == 0 and S == 0:
        S = np.zeros((dim, dim))
    if S.ndim not in (2, 3) or S.shape[-2:] != (dim, dim):
        raise ValueError(f"stress must be a {dim}x{dim} array (or (N, {dim}, {dim}) for a "
                         f"batch of states) in rho0*c0^2, got shape {S.shape}")
    if not np.allclose(S, np.swapaxes(S, -1, -2), rtol=0, atol=1e-14 * max(1.0, np.abs(S).max())):
        raise ValueError(f"stress must be symmetric, got {S.tolist()!r}")
    S = 0.5 * (S + np.swapaxes(S, -1, -2))
    return S, S.ndim == 3


# ----------------------------------------------------------------------------- setup
class ElasticSetup:
    """Validated inputs of one elastic call: kernel, lattice, radial tables and the batch of
    uniform states (arrays over ``state``: ρ̄, P̄, c_s², B, S̄, μ, m)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @property
    def dim(self):
        return self.lattice.dim

    @property
    def sigma(self):
        """σ̄ = −P̄ I + S̄, (Ns, d, d)."""
        return -self.P[:, None, None] * np.eye(self.dim) + self.S


def prepare_elastic(*, kernel="cubic_spline", lattice="square", h_over_dp=1.5, n=4,
                    rho_ratio=1.0, stress=None, mu=0.22, stress_rule="component",
                    trace_factor=1 / 3, local_R=True, xsph=0.0, eos="linear", gamma=7.0,
                    mass=None, density="continuity", switch_slope=0.0) -> ElasticSetup:
    """Validate every elastic input (before any work) and build the radial tables.

    ``rho_ratio``, ``stress`` ((d, d) or (Ns, d, d)) and ``mu`` broadcast to one batch of
    uniform states (dim ``state`` when any of them is a batch).

    Examples
    --------
    >>> st = prepare_elastic(stress=[[0.01, 0.0], [0.0, -0.01]])
    >>> st.S.shape, st.batch
    ((1, 2, 2), False)
    >>> prepare_elastic(stress_rule="rotated")
    Traceback (most recent call last):
    ...
    ValueError: unknown stress_rule 'rotated'; choose one of ['component', 'principal']
    """
    ker = get_kernel(kernel)
    lat = get_lattice(lattice)
    eo = get_eos(eos)
    if lat.dim not in ker.dims:
        raise ValueError(f"kernel {ker.name!r} has no {lat.dim}D form for lattice {lat.name!r}")
    h = _number("h_over_dp", h_over_dp, low=1.0 / ker.radius, strict_low=True)
    nn = _number("n", n, low=0.0)
    gam = _number("gamma", gamma, low=0.0, strict_low=True)
    rule = _choice("stress_rule", stress_rule, STRESS_RULES)
    dens = _choice("density", density, DENSITIES)
    tf = _number("trace_factor", trace_factor, low=0.0, high=1.0)
    xs = _number("xsph", xsph, low=0.0)
    sl = _number("switch_slope", switch_slope, low=0.0, high=1.0)
    loc = _flag("local_R", local_R)
    rho = _array("rho_ratio", rho_ratio, low=0.0, strict_low=True)
    mu_a = _array("mu", mu, low=0.0)
    if rho.ndim > 1 or mu_a.ndim > 1:
        raise ValueError("rho_ratio and mu must be numbers or 1-D arrays over the states")
    S, s_batch = _stress_batch(stress, lat.dim)
    batch = s_batch or rho.ndim == 1 or mu_a.ndim == 1
    S = S.reshape((-1, lat.dim, lat.dim))
    try:
        ns = np.broadcast_shapes(S.shape[:1], np.atleast_1d(rho).shape,
                                 np.atleast_1d(mu_a).shape)
    except ValueError:
        raise ValueError(f"stress ({S.shape[0]} states), rho_ratio ({rho.size}) and mu "
                         f"({mu_a.size}) do not broadcast to one batch of states") from None
    rho = np.broadcast_to(np.atleast_1d(rho), ns).astype(float)
    mu_a = np.broadcast_to(np.atleast_1d(mu_a), ns).astype(float)
    S = np.broadcast_to(S, ns + S.shape[1:]).astype(float)
    if mass is None:
        m = rho * lat.volume
    else:
        m = np.full(ns, _number("mass", mass, low=0.0, strict_low=True))
    # --- work starts here -----------------------------------------------------------
    P = eo.pressure(rho, gamma=gam)
    cs2 = eo.sound_speed2(rho, gamma=gam)
    B = eo.B(rho, gamma=gam)
    offsets = lat.offsets(ker.radius * h)
    tables = radial_tables(ker, lat.dim, offsets, np.array([h]), np.array([nn]))
    return ElasticSetup(kernel=ker, lattice=lat, eos=eo, h_over_dp=h, n=nn, gamma=gam,
                        rule=rule, density=dens, trace_factor=tf, xsph=xs, switch_slope=sl,
                        local_R=loc, rho=rho, P=P, cs2=cs2, B=B, S=S, mu=mu_a, m=m,
                        offsets=offsets, tables=tables, batch=batch)


# ----------------------------------------------------------------------------- assembly
def _stress_tensor(t, c, mu, S, tf):
    """𝕊[..., i, j, l]: δS = i 𝕊 ξ̃ for the Bloch amplitude ξ̃ (stress-rate (4.8) integrated
    with S̄ constant): 2μ dev_t(sym Γ) + S̄ ωᵀ + ω S̄, Γ^{ij} = −c δ^{il} t^j."""
    d = t.shape[-1]
    eye = np.eye(d)
    G = -c[..., None, None, None] * eye[:, None, :] * t[..., None, :, None]   # [i, j, l]
    Gt = np.swapaxes(G, -3, -2)
    sym, om = 0.5 * (G + Gt), 0.5 * (G - Gt)
    tr = -c[..., None] * t                                                    # [l]
    dev = sym - tf * eye[:, :, None] * tr[..., None, None, :]
    jaum = np.einsum("...ik,...jkl->...ijl", S, om) + np.einsum("...ikl,...kj->...ijl", om, S)
    return 2 * mu[..., None, None, None] * dev + jaum


def _assemble(st: ElasticSetup, sums):
    """D₀, D₁ (K, Ns, d, d) from lattice sums of K wavevectors (Np = 1 parameter point)."""
    d = st.dim
    t, tR = sums.t[:, 0][:, None], sums.tf[:, 0][:, None]                    # (K, 1, d)
    GW, GR = sums.GW[:, 0][:, None], sums.GR[:, 0][:, None]                  # (K, 1, d, d)
    SW = sums.SW[:, 0][:, None]                                              # (K, 1)
    m, rho, mu = st.m[None], st.rho[None], st.mu[None]                      # (1, Ns)
    S, sig = st.S[None], st.sigma[None]                                      # (1, Ns, d, d)
    chi = 1.0 - st.xsph * (m / rho) * SW                                     # (K, Ns)
    chi_r = chi if st.density == "summation" else np.ones_like(chi)
    ttT = t[..., :, None] * t[..., None, :]
    c = m / rho
    SS = _stress_tensor(t, np.broadcast_to(c, chi.shape), np.broadcast_to(mu, chi.shape),
                        S, st.trace_factor)                                  # (K, Ns, d, d, d)
    D0 = -(chi * 2 * m / rho**2)[..., None, None] * (sig @ GW)
    D0 = D0 + (chi_r * m**2 * st.B[None])[..., None, None] * ttT
    D0 = D0 + (chi_r * 2 * m**2 / rho**3)[..., None, None] * (S @ ttT)
    D0 = D0 - (m / rho**2)[..., None, None] * np.einsum("...ijl,...j->...il", SS, t)
    Rbar, L, dRdr = linearised_R_stress(st.sigma, st.rho, rule=st.rule,
                                        switch_slope=st.switch_slope)
    D1 = -(chi * 2 * m)[..., None, None] * (Rbar[None] @ GR)
    if st.local_R:
        rho1 = (chi_r * m)[..., None] * t                                    # [l]
        dsig = -(st.cs2[None, :, None, None, None] * np.eye(d)[:, :, None]) * rho1[..., None,
                                                                                     None, :]
        dsig = dsig + SS
        R1 = np.einsum("...ijpq,...pql->...ijl", L[None], dsig) \
            + dRdr[None][..., None] * rho1[..., None, None, :]
        D1 = D1 - m[..., None, None] * np.einsum("...ijl,...j->...il", R1, tR)
    return D0, D1


def elastic_D01(st: ElasticSetup, kvec):
    """D₀ and D₁ (D = D₀ + εD₁) at arbitrary wavevectors, vectorised, in blocks of CHUNK.

    Parameters
    ----------
    st : ElasticSetup
    kvec : array (K, d), in 1/Δp

    Returns
    -------
    D0, D1 : arrays (K, Ns, d, d)

    Examples
    --------
    >>> st = prepare_elastic(lattice="chain", mu=0.0, rho_ratio=0.95, eos="tait")
    >>> D0, D1 = elastic_D01(st, np.array([[np.pi]]))
    >>> D0.shape
    (1, 1, 1, 1)
    """
    kvec = np.asarray(kvec, dtype=float).reshape(-1, st.dim)
    out0, out1 = [], []
    for s in range(0, kvec.shape[0], CHUNK):
        sums = lattice_sums(kvec[s:s + CHUNK], st.offsets, st.tables)
        a, b = _assemble(st, sums)
        out0.append(a)
        out1.append(b)
    if not out0:
        z = np.zeros((0, st.rho.size, st.dim, st.dim))
        return z, z.copy()
    return np.concatenate(out0), np.concatenate(out1)


def eigvals_sorted(D):
    """Eigenvalues of real non-symmetric matrices (..., d, d), complex, ordered by real then
    imaginary part (a complex pair: −Im first).

    Examples
    --------
    >>> eigvals_sorted(np.array([[0.0, 1.0], [-1.0, 0.0]])).tolist()
    [-1j, 1j]
    """
    D = np.asarray(D, dtype=float)
    if D.shape[-1] == 1:
        w = D[..., 0, :].astype(complex)
    elif D.shape[-1] == 2:                       # closed form: 3.8x faster than eigvals
        a, b, c, dd = D[..., 0, 0], D[..., 0, 1], D[..., 1, 0], D[..., 1, 1]
        half, disc = 0.5 * (a + dd), (0.5 * (a - dd)) ** 2 + b * c
        root = np.sqrt(disc.astype(complex))
        w = np.stack([half - root, half + root], axis=-1)
    else:
        w = np.linalg.eigvals(D).astype(complex)
    w = np.where(np.abs(w.imag) <= 1e-14 * np.maximum(np.abs(w), 1e-300), w.real + 0j, w)
    order = np.lexsort((w.imag, w.real), axis=-1)
    return np.take_along_axis(w, order, axis=-1)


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
    ns = np.broadcast_shapes(p.shape[:1], np.atleast_1d(ang).shape)
    p = np.broadcast_to(p, ns + (d,))
    ang = np.broadcast_to(np.atleast_1d(ang), ns)
    muv = _number("mu", mu, low=0.0)
    tf = _number("trace_factor", trace_factor, low=0.0, high=1.0)
    eo = get_eos(eos)
    gam = _number("gamma", gamma, low=0.0, strict_low=True)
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
    h = _number("h_over_dp", h_over_dp, low=1.0 / ker.radius, strict_low=True)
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


# ----------------------------------------------------------------------------- public ω²
def _kvecs(k, direction, dim):
    karr = _array("k", k)
    if karr.ndim > 1:
        raise ValueError(f"k must be a number or a 1-D array (units 1/Δp), got {k!r}")
    if direction is None:
        raise ValueError("direction must be an angle (2D), a vector (3D) or 0 (1D), got None")
    khat, dscalar = direction_vector(direction, dim)
    kv = khat[:, None, :] * np.atleast_1d(karr)[None, :, None]                # (ndir, nk, d)
    return karr, khat, dscalar, kv


def _da(st, karr, khat, dscalar, data, trail, name, attrs):
    dims = ("direction", "k", "state") + trail
    coords = {"k": ("k", np.atleast_1d(karr), {"units": "1/Δp"}),
              "rho_ratio": ("state", st.rho), "mu": ("state", st.mu)}
    if st.dim == 2:
        coords["direction"] = ("direction", np.arctan2(khat[:, 1], khat[:, 0]), {"units": "rad"})
    da = xr.DataArray(data, dims=dims, coords=coords, name=name, attrs=attrs)
    sq = [dd for dd, s in (("direction", dscalar), ("k", karr.ndim == 0),
                           ("state", not st.batch)) if s]
    da = da.squeeze(sq, drop=False)
    return da.transpose(*[dd for dd in ("k", "direction", "state") if dd in da.dims], ...)


def _attrs(st, eps):
    return {"kernel": st.kernel.name, "lattice": st.lattice.name, "dim": st.dim,
            "h_over_dp": st.h_over_dp, "n": st.n, "eps": float(eps), "stress_rule": st.rule,
            "trace_factor": st.trace_factor, "local_R": int(st.local_R), "xsph": st.xsph,
            "eos": st.eos.name, "gamma": st.gamma, "density": st.density,
            "switch_slope": st.switch_slope, "model": "elastic",
            "stress": repr(st.S.tolist()),
            "units": "omega2 in (c0/dp)^2, k in 1/dp, stress and mu in rho0*c0^2",
            "reference": "Monaghan 2000 (4.6)-(4.14); docs/elastic_dispersion.md",
            "prototype": "dispersion.elastic (issue 13); to be wired into the operator engine"}


def elastic_dynamical_matrix(k, *, direction=0.0, eps=0.2, **kwargs) -> xr.DataArray:
    """The elastic D(k) (dims ``k``, ``direction``, ``state``, ``i``, ``j``): ξ̃̈ = −D ξ̃.

    Same options as :func:`elastic_omega2`.

    Examples
    --------
    >>> D = elastic_dynamical_matrix(1.0, direction=0.3, stress=[[0.02, 0.01], [0.01, 0.0]])
    >>> D.dims
    ('i', 'j')
    """
    e = _number("eps", eps, low=0.0)
    st = prepare_elastic(**kwargs)
    karr, khat, dsc, kv = _kvecs(k, direction, st.dim)
    D0, D1 = elastic_D01(st, kv.reshape(-1, st.dim))
    D = (D0 + e * D1).reshape(kv.shape[:2] + D0.shape[1:])
    return _da(st, karr, khat, dsc, D, ("i", "j"), "D", _attrs(st, e))


def elastic_omega2(k=None, *, direction=0.0, kvec=None, eps=0.2, kernel="cubic_spline",
                   lattice="square",
                   h_over_dp=1.5, n=4, rho_ratio=1.0, stress=None, mu=0.22,
                   stress_rule="component", trace_factor=1 / 3, local_R=True, xsph=0.0,
                   eos="linear", gamma=7.0, mass=None, density="continuity",
                   switch_slope=0.0) -> xr.DataArray:
    """ω²(k) of a prestressed elastic SPH lattice with artificial stress (every branch).

    Parameters
    ----------
    k : float or 1-D array
        Wavenumber in 1/Δp.
    direction : float, 1-D array (2D angles, rad), 0 (1D) or 3-vector(s) (3D)
    kvec : (K, d) array, optional
        Arbitrary wavevectors instead of ``k`` × ``direction`` (then ``k`` must be None);
        the result has a dim ``kpoint``.
    eps : float
        Artificial-stress coefficient ε of (4.13).
    kernel, lattice, h_over_dp, n : as in :func:`dispersion.omega2` (h/Δp, exponent of f).
    rho_ratio : float or 1-D array
        ρ̄/ρ₀ (gives P̄ from the EOS).
    stress : (d, d) or (Ns, d, d) array, optional
        Deviatoric prestress S̄ in ρ₀c₀² (symmetric; with t_f = 1/3 in 2D it need not be
        traceless).  Default zero.  :func:`stress_state` converts principal stresses.
    mu : float or 1-D array
        Shear modulus in ρ₀c₀² (0.22 for the paper's rubber).
    stress_rule : {"component", "principal"}
        (4.13) as printed, or the principal-axis rule (Gray, Monaghan & Swift 2001).
    trace_factor : float
        t_f of (4.8): 1/3 as printed (default), 1/2 for a strictly 2D deviator.
    local_R : bool
        R from the local stress (as the solver computes it) or frozen at σ̄.
    xsph : float
        XSPH coefficient ε_X of (4.14) (0.5 in the paper's rings).
    eos : {"linear", "tait"}
        (4.7) or (2.2).
    mass : float, optional
        Particle mass (default ρ̄V).
    density : {"continuity", "summation"}
        (3.2) as the solid scenes use, or summation density (then XSPH multiplies every
        term, as in the fluid engine).
    switch_slope : float in [0, 1]
        Slope of the rule at a switch point (σ̄^ij = 0 or σ'_k = 0); see
        :mod:`dispersion.artificial_stress`.

    Returns
    -------
    xarray.DataArray
        ω² (complex dtype: D is not symmetric) with dims ``k``, ``direction``, ``state``,
        ``branch`` (scalar inputs squeezed); branches ordered by increasing real part.

    Examples
    --------
    >>> w2 = elastic_omega2(0.01, mu=0.22, eps=0.0)           # long waves along x
    >>> [round(float(x), 4) for x in (w2.real / 0.01**2)]     # μ/ρ̄, c₀² + (4/3)μ/ρ̄ = 1.2933
    [0.223, 1.3107]
    """
    e = _number("eps", eps, low=0.0)
    st = prepare_elastic(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                         rho_ratio=rho_ratio, stress=stress, mu=mu, stress_rule=stress_rule,
                         trace_factor=trace_factor, local_R=local_R, xsph=xsph, eos=eos,
                         gamma=gamma, mass=mass, density=density, switch_slope=switch_slope)
    if kvec is not None:
        if k is not None:
            raise ValueError("give either k (with direction) or kvec, not both")
        kv = _array("kvec", kvec)
        if kv.ndim != 2 or kv.shape[1] != st.dim:
            raise ValueError(f"kvec must be a (K, {st.dim}) array in 1/Δp, got shape {kv.shape}")
        D0, D1 = elastic_D01(st, kv)
        w = eigvals_sorted(D0 + e * D1)
        da = xr.DataArray(w, dims=("kpoint", "state", "branch"), name="omega2",
                          attrs=_attrs(st, e),
                          coords={f"k_{ax}": ("kpoint", kv[:, i], {"units": "1/Δp"})
                                  for i, ax in enumerate("xyz"[:st.dim])})
        return da if st.batch else da.squeeze("state", drop=True)
    if k is None:
        raise ValueError("k (1/Δp) or kvec is required")
    karr, khat, dsc, kv = _kvecs(k, direction, st.dim)
    D0, D1 = elastic_D01(st, kv.reshape(-1, st.dim))
    w = eigvals_sorted(D0 + e * D1).reshape(kv.shape[:2] + (st.rho.size, st.dim))
    return _da(st, karr, khat, dsc, w, ("branch",), "omega2", _attrs(st, e))


def elastic_modes(k, *, direction=0.0, eps=0.2, **kwargs) -> xr.Dataset:
    """Eigenvalues ω² and (right) polarisations of the elastic D(k).

    Examples
    --------
    >>> m = elastic_modes(np.pi, direction=0.0, eps=0.0, mu=0.22)
    >>> m.polarisation.dims
    ('branch', 'dim')
    """
    e = _number("eps", eps, low=0.0)
    st = prepare_elastic(**kwargs)
    karr, khat, dsc, kv = _kvecs(k, direction, st.dim)
    D0, D1 = elastic_D01(st, kv.reshape(-1, st.dim))
    w, v = np.linalg.eig(D0 + e * D1)
    order = np.lexsort((w.imag, w.real), axis=-1)
    w = np.take_along_axis(w.astype(complex), order, -1)
    v = np.swapaxes(np.take_along_axis(v.astype(complex), order[..., None, :], -1), -1, -2)
    shp = kv.shape[:2] + (st.rho.size,)
    attrs = _attrs(st, e)
    return xr.Dataset({"omega2": _da(st, karr, khat, dsc, w.reshape(shp + (st.dim,)),
                                     ("branch",), "omega2", attrs),
                       "polarisation": _da(st, karr, khat, dsc,
                                           v.reshape(shp + (st.dim, st.dim)),
                                           ("branch", "dim"), "polarisation", attrs)},
                      attrs=attrs)
