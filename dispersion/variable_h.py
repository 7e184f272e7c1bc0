"""D(k) of SPH with a density-dependent smoothing length: ``variable`` and ``grad_h`` (issue 10).

Prototype of the research lane (derivation: ``docs/variable_h.md``).  The engine of
:mod:`dispersion.api` holds h fixed; here every particle's h follows its density,
h_a = η (m/ρ_a)^{1/d}, so that δh_a = −λ δρ_a with λ = h̄/(d ρ̄), and every pair term
responds through ∂/∂h of ∇W and of f^n.  With the lattice sums of
:mod:`dispersion.lattice_sums` (G_W, G_R, t, t_f) and the h-sums of this module

    u_W = Σ_b sin(k·r_b) ∂_h∇W(r_b),         u_R = Σ_b sin(k·r_b) ∂_h(f^n ∇W)(r_b),
    C_h = Σ_b (1 − cos k·r_b) ∂_hW(r_b),      S_h = Σ_{all b} ∂_hW,   S_hh = Σ_{all b} ∂²_hW

(S_h, S_hh include the particle itself, r = 0), the dynamical matrix is

* ``fixed``:    D = m[2Ā G_W + R̄ G_R] + m² (B t + κ t_f) tᵀ                    (today's);
* ``variable``: D = m[2Ā G_W + R̄ G_R] + m² (B t + κ t_f − ½λ(2Ā u_W + R̄ u_R)) tᵀ / Z,
  Z = 1 for continuity density (3.2), Z = 1 + λ m (S_h − ½ C_h) for summation density
  solved together with h (the limit the solver's lagged h reaches as dt → 0);
* ``grad_h``:   Ω = 1 + λ m S_h, Ã = Ā/Ω,
  D = m[2Ã G_W + R̄ G_R] + (m²/Ω²) t (B t − Ā w)ᵀ + (m²κ/Ω) t_f tᵀ
      − (λm²/(2Ω)) (2Ã u_W + R̄ u_R) tᵀ,
  w = λ u_W − (λ(1 + 1/d) m S_h/ρ̄ + λ² m S_hh) t/Ω.

The pair h is (h_a + h_b)/2 (``variable``) or each particle's own (``grad_h``: pressure
terms P_a/(Ω_a ρ_a²) ∇W(h_a) + P_b/(Ω_b ρ_b²) ∇W(h_b), artificial pressure
½R_ab[f^n(h_a)∇W(h_a) + f^n(h_b)∇W(h_b)], Springel & Hernquist 2002; Price 2012).  The Δp
of f = W(r, h)/W(Δp, h) (2.3) follows h (``dp_follows_h=True``: Δp = h/η_f, η_f = h̄/Δp̄)
or is fixed; ``dp_f`` is Δp̄ in units of the lattice spacing (1: f̄ as in today's engine).

Every coefficient enters linearly except Ω and Z, which do not depend on ε: D is
D₀ + εD₁ for R frozen and for R local, so the exact critical-ε machinery of
:mod:`dispersion.critical` applies unchanged (:func:`critical_eps_hmode`).

Integration point: :func:`omega2_hmode`, :func:`dynamical_matrix_hmode` and
:func:`critical_eps_hmode` are thin prototypes on :func:`dispersion.api.prepare` /
``api._matrix``; the integration lane replaces them by an ``h_mode`` option of
``omega2``, ``dynamical_matrix``, ``modes`` and ``critical_eps`` that calls
:func:`h_tables`, :func:`h_sums` and :func:`hmode_matrix` (``docs/variable_h.md``).

Units: Δp = ρ₀ = c₀ = 1 (Δp the lattice's nearest-neighbour spacing), ω² in (c₀/Δp)².
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import api
from . import operator as op
from .critical import brillouin_kmax, stable_window, wedge_directions
from .kernels import get_kernel
from .lattices import get_lattice

__all__ = ["H_MODES", "DENSITIES", "HSums", "h_tables", "h_sums", "hmode_matrix", "delta_D",
           "eta_of", "hmode_mass", "prepare_hmode", "dynamical_matrix_hmode", "omega2_hmode",
           "critical_eps_hmode"]

#: Smoothing-length rules: fixed h (today), h_a = η(m/ρ_a)^{1/d} with the pair mean
#: (``variable``), or h and ρ solved together with the Ω_a terms (``grad_h``).
H_MODES = ("fixed", "variable", "grad_h")
#: Density rules: continuity (3.2) or summation (solved together with h).
DENSITIES = ("continuity", "summation")


# --------------------------------------------------------------------------- radial tables
def h_tables(kernel, dim, offsets, h, n, *, dp_f=1.0, dp_follows_h=True):
    """Per-offset h-derivative tables on the (h, n) × offsets layout of
    :func:`dispersion.lattice_sums.radial_tables`.

    With W = σ h^{-d} w(r/h) and W′ = ∂W/∂r:
    ∂_hW = −(dW + rW′)/h, ∂_hW′ = −((d+1)W′ + rW″)/h,
    ∂²_hW = [d(d+1)W + 2(d+1) rW′ + r²W″]/h², and for f = W(r, h)/W(Δp(h), h)
    ∂_h f = [∂_hW(r) − f (∂_hW(Δp) + W′(Δp) dΔp/dh)]/W(Δp), dΔp/dh = Δp/h if Δp follows
    h (then ∂_h f = −rW′/(h W(Δp))), else 0.

    Parameters
    ----------
    kernel : Kernel
    dim : int
    offsets : (M, d) array
    h, n : (Np,) arrays
        Unperturbed smoothing length h̄ (units of the lattice spacing) and exponent n.
    dp_f : float
        Δp of f at the unperturbed lattice, in lattice spacings (1: today's f̄).
    dp_follows_h : bool

    Returns
    -------
    dict: ``Wh``, ``Whh`` (Np, M); ``W0h``, ``W0hh`` (Np,) (the r = 0 self terms);
    ``gWh`` = ∂_h∇W, ``gWfh`` = ∂_h(f^n∇W) (Np, M, d); and the base tables with this
    ``dp_f``: ``HR`` (Np, M, d, d) = Hess[W^{n+1}/((n+1)W(Δp)^n)], ``gWf`` = f^n∇W.

    Examples
    --------
    >>> from dispersion.kernels import get_kernel
    >>> ker = get_kernel("cubic_spline")
    >>> tab = h_tables(ker, 1, np.array([[1.0], [-1.0]]), np.array([1.5]), np.array([4.0]))
    >>> e = 1e-6                      # ∂_hW at r = 1 against a central difference in h
    >>> fd = (ker.W(1.0, 1.5 + e, dim=1) - ker.W(1.0, 1.5 - e, dim=1)) / (2 * e)
    >>> bool(abs(tab["Wh"][0, 0] - fd) < 1e-8)
    True
    """
    h = np.asarray(h, dtype=float)[:, None]
    n = np.asarray(n, dtype=float)[:, None]
    d = float(dim)
    r = np.linalg.norm(offsets, axis=1)[None, :]
    rhat = offsets / r[0][:, None]
    W, W1, W2 = kernel.all_derivatives(r, h, dim=dim)
    W0 = kernel.W(0.0, h[:, 0], dim=dim)
    Wdp, Wdp1, _ = kernel.all_derivatives(float(dp_f), h, dim=dim)
    f = W / Wdp
    fn = f**n
    fnm1 = np.where(f > 0, f ** np.where(f > 0, n - 1, 0.0), 0.0)
    Wh = -(d * W + r * W1) / h
    W1h = -((d + 1) * W1 + r * W2) / h
    Whh = (d * (d + 1) * W + 2 * (d + 1) * r * W1 + r**2 * W2) / h**2
    Wdp_h = -(d * Wdp + dp_f * Wdp1) / h + (Wdp1 * dp_f / h if dp_follows_h else 0.0)
    fh = (Wh - f * Wdp_h) / Wdp
    psi1 = fn * W1                                   # f^n W′
    psi1h = n * fnm1 * fh * W1 + fn * W1h            # ∂_h (f^n W′)
    psi2 = n * fnm1 * W1**2 / Wdp + fn * W2          # (f^n W′)′ = ψ″
    outer = rhat[:, :, None] * rhat[:, None, :]
    eye = np.eye(dim)
    HR = (psi2 - psi1 / r)[..., None, None] * outer + (psi1 / r)[..., None, None] * eye
    return {"Wh": Wh, "Whh": Whh, "W0h": -d * W0 / h[:, 0],
            "W0hh": d * (d + 1) * W0 / h[:, 0] ** 2,
            "gWh": W1h[..., None] * rhat, "gWfh": psi1h[..., None] * rhat,
            "HR": HR, "gWf": psi1[..., None] * rhat}


@dataclass(frozen=True)
class HSums:
    """h-sums on a grid (kvec, param), arrays (Nk, Np, ...): ``uW``, ``uR`` (…, d); ``Ch``,
    ``Sh``, ``Shh`` (Nk, Np); ``GR``, ``tf``: the base sums with the tables' ``dp_f``."""

    uW: np.ndarray
    uR: np.ndarray
    Ch: np.ndarray
    Sh: np.ndarray
    Shh: np.ndarray
    GR: np.ndarray
    tf: np.ndarray


def h_sums(kvec, offsets, tables) -> HSums:
    """Contract (1 − cos), sin (Nk, M) with the tables of :func:`h_tables` (no loop over k
    or lattice points).

    Examples
    --------
    >>> from dispersion.kernels import get_kernel
    >>> off = np.array([[1.0], [-1.0], [2.0], [-2.0]])
    >>> tab = h_tables(get_kernel("cubic_spline"), 1, off, np.array([1.5]), np.array([4.0]))
    >>> s = h_sums(np.array([[0.0]]), off, tab)
    >>> bool(abs(s.Ch[0, 0]) == 0 and abs(s.uW[0, 0, 0]) == 0)     # k = 0: nothing moves
    True
    """
    phase = np.asarray(kvec, dtype=float) @ offsets.T
    omc = 2.0 * np.sin(0.5 * phase) ** 2
    sn = np.sin(phase)
    Np, M = tables["Wh"].shape
    Nk = phase.shape[0]

    def contract(trig, tab):
        flat = tab.reshape(Np, M, -1)
        out = np.einsum("km,pmx->kpx", trig, flat, optimize=True)
        return out.reshape((Nk, Np) + tab.shape[2:])

    Sh = tables["W0h"] + tables["Wh"].sum(axis=1)
    Shh = tables["W0hh"] + tables["Whh"].sum(axis=1)
    return HSums(uW=contract(sn, tables["gWh"]), uR=contract(sn, tables["gWfh"]),
                 Ch=contract(omc, tables["Wh"]), Sh=np.broadcast_to(Sh, (Nk, Np)),
                 Shh=np.broadcast_to(Shh, (Nk, Np)), GR=contract(omc, tables["HR"]),
                 tf=contract(sn, tables["gWf"]))


# --------------------------------------------------------------------------- the matrix
def _outer(a, b):
    return a[..., :, None] * b[..., None, :]


def hmode_matrix(GW, GR, t, tf, hs, *, A, Rb, B, kappa, m, rho, h, dim, h_mode,
                 density="continuity"):
    """D(k) of one h mode as a pure function of the lattice sums and the coefficients.

    Parameters
    ----------
    GW, GR : (..., d, d) arrays
        Σ(1 − cos) Hess W and Hess ψ (with the f̄ of the h-tables).
    t, tf : (..., d) arrays
        Σ sin ∇W and Σ sin f^n∇W.
    hs : HSums or any object with ``uW``, ``uR`` (..., d), ``Ch``, ``Sh``, ``Shh`` (...)
    A, Rb, B, kappa, m, rho, h : arrays broadcast to the leading shape (...)
        Ā = P̄/ρ̄², R̄, B = d(P/ρ²)/dρ, κ = ∂R_ab/∂ρ_b (0 for R frozen), mass, ρ̄ and the
        unperturbed h̄ (η = h̄(ρ̄/m)^{1/d}).
    dim : int
    h_mode : {"fixed", "variable", "grad_h"}
    density : {"continuity", "summation"}
        ``grad_h`` is a summation-density formulation (``continuity`` is refused).

    Returns
    -------
    D : (..., d, d); ξ̈ = −D ξ.

    Examples
    --------
    A 1D check of the variable-h term alone (Ā = −1, B = κ = R̄ = 0, unit sums):
    D = −½ λ m² (2Ā u_W) t = λ with λ = h̄/(dρ̄) = 1.5.

    >>> one, z = np.ones((1, 1)), np.zeros((1, 1))
    >>> hs = HSums(uW=one, uR=z, Ch=z[..., 0], Sh=z[..., 0], Shh=z[..., 0], GR=z, tf=z)
    >>> D = hmode_matrix(z[..., None], z[..., None], one, z, hs, A=-1.0, Rb=0.0, B=0.0,
    ...                  kappa=0.0, m=1.0, rho=1.0, h=1.5, dim=1, h_mode="variable")
    >>> float(D[0, 0, 0])
    1.5
    """
    if h_mode not in H_MODES:
        raise ValueError(f"unknown h_mode {h_mode!r}; choose one of {H_MODES}")
    if density not in DENSITIES:
        raise ValueError(f"unknown density {density!r}; choose one of {DENSITIES}")
    if h_mode == "grad_h" and density != "summation":
        raise ValueError("h_mode='grad_h' solves h and the summation density together: "
                         f"density must be 'summation', got {density!r}")
    A, Rb, B, kappa, m, rho, h = (np.asarray(c, dtype=float)
                                  for c in (A, Rb, B, kappa, m, rho, h))

    def v(c):
        return c[..., None]

    def M2(c):
        return c[..., None, None]

    lam = h / (dim * rho)
    if h_mode == "fixed":
        return M2(m) * (2 * M2(A) * GW + M2(Rb) * GR) + M2(m**2) * _outer(
            v(B) * t + v(kappa) * tf, t)
    if h_mode == "variable":
        vec = v(B) * t + v(kappa) * tf - v(0.5 * lam) * (2 * v(A) * hs.uW + v(Rb) * hs.uR)
        if density == "summation":
            vec = vec / v(1.0 + lam * m * (hs.Sh - 0.5 * hs.Ch))
        return M2(m) * (2 * M2(A) * GW + M2(Rb) * GR) + M2(m**2) * _outer(vec, t)
    Om = 1.0 + lam * m * hs.Sh
    At = A / Om
    w = v(lam) * hs.uW - v((lam * (1 + 1 / dim) * m * hs.Sh / rho + lam**2 * m * hs.Shh)
                           / Om) * t
    return (M2(m) * (2 * M2(At) * GW + M2(Rb) * GR)
            + M2(m**2 / Om**2) * _outer(t, v(B) * t - v(A) * w)
            + M2(m**2 * kappa / Om) * _outer(tf, t)
            - M2(lam * m**2 / (2 * Om)) * _outer(2 * v(At) * hs.uW + v(Rb) * hs.uR, t))


def delta_D(GW, GR, t, tf, hs, *, h_mode, density="continuity", **coef):
    """ΔD = D(h_mode) − D(fixed): the part today's engine cannot see (same arguments as
    :func:`hmode_matrix`).

    Examples
    --------
    >>> one, z = np.ones((1, 1)), np.zeros((1, 1))
    >>> hs = HSums(uW=one, uR=z, Ch=z[..., 0], Sh=z[..., 0], Shh=z[..., 0], GR=z, tf=z)
    >>> kw = dict(A=-1.0, Rb=0.0, B=0.3, kappa=0.0, m=1.0, rho=1.0, h=1.5, dim=1)
    >>> float(delta_D(z[..., None], z[..., None], one, z, hs, h_mode="variable", **kw)[0, 0, 0])
    1.5
    """
    return (hmode_matrix(GW, GR, t, tf, hs, h_mode=h_mode, density=density, **coef)
            - hmode_matrix(GW, GR, t, tf, hs, h_mode="fixed", **coef))


def eta_of(h, m, rho, dim):
    """η = h̄ (ρ̄/m)^{1/d}: the solver's ``h_factor`` that gives h̄ on the unperturbed lattice.

    Examples
    --------
    >>> float(eta_of(1.5, 0.5, 0.5, 1))   # chain with m = ρ̄Δp: η = h/Δp
    1.5
    """
    return np.asarray(h, float) * (np.asarray(rho, float) / np.asarray(m, float)) ** (1.0 / dim)


def hmode_mass(kernel, lattice, h, rho):
    """Mass whose summation density of the perfect lattice is ρ̄, m = ρ̄/Σ_{all b} W(r_b, h̄),
    broadcast over arrays ``h`` (…, 1) and ``rho`` (vectorised form of
    :func:`dispersion.summation_mass`).

    Examples
    --------
    >>> from dispersion import get_kernel, get_lattice, summation_mass
    >>> m = hmode_mass(get_kernel("cubic_spline"), get_lattice("square"), 1.3, 0.9)
    >>> bool(abs(m - summation_mass(lattice="square", h_over_dp=1.3, rho_ratio=0.9)) < 1e-15)
    True
    """
    h = np.asarray(h, float)
    off = lattice.offsets(kernel.radius * float(np.max(h)))
    r = np.linalg.norm(off, axis=1)
    total = kernel.W(0.0, h, dim=lattice.dim) + np.sum(
        kernel.W(r, h[..., None], dim=lattice.dim), axis=-1)
    return np.asarray(rho, float) / total


# --------------------------------------------------------------------------- prototype API
@dataclass(frozen=True)
class HSetup:
    """A :class:`dispersion.api.Setup` plus the h-sums on its grid."""

    st: object
    hs: HSums                   # (ndir, nk, nh, nn, ...)
    h_mode: str
    density: str
    dp_follows_h: bool
    dp_f: float
    mass: np.ndarray            # (nh, nr)


def _needs_summation_mass(h_mode, density):
    return h_mode != "fixed" and density == "summation"


def prepare_hmode(k, *, h_mode="variable", density=None, dp_follows_h=True, dp_f=1.0,
                  mass=None, **kwargs) -> HSetup:
    """Validate (before any work), then :func:`dispersion.api.prepare` and the h-sums.

    ``density`` defaults to ``continuity`` (``summation`` for ``grad_h``).  With summation
    density and h following it, the unperturbed lattice must be a summation state: ``mass``
    None gives m = ρ̄/ΣW(h̄) per (h̄, ρ̄); an explicit mass must satisfy it (1e-9).
    """
    if not isinstance(h_mode, str) or h_mode not in H_MODES:
        raise ValueError(f"unknown h_mode {h_mode!r}; choose one of {H_MODES}")
    if density is None:
        density = "summation" if h_mode == "grad_h" else "continuity"
    if not isinstance(density, str) or density not in DENSITIES:
        raise ValueError(f"unknown density {density!r}; choose one of {DENSITIES}")
    if h_mode == "grad_h" and density != "summation":
        raise ValueError(f"h_mode='grad_h' needs density='summation', got {density!r}")
    follows = api._flag("dp_follows_h", dp_follows_h)
    if isinstance(dp_f, (bool, np.bool_, str, bytes)) or not np.isscalar(dp_f) \
            or not np.isfinite(dp_f) or dp_f <= 0:
        raise ValueError(f"dp_f must be a positive number (Δp of f in lattice spacings), "
                         f"got {dp_f!r}")
    # the remaining checks need the kernel, lattice, h and ρ̄ (api.prepare's defaults)
    defaults = {p.name: p.default for p in inspect.signature(api.prepare).parameters.values()}
    ker = get_kernel(kwargs.get("kernel", defaults["kernel"]))
    lat = get_lattice(kwargs.get("lattice", defaults["lattice"]))
    h, _ = api._param("h_over_dp", kwargs.get("h_over_dp", defaults["h_over_dp"]), low=0.0)
    rho, _ = api._param("rho_ratio", kwargs.get("rho_ratio", defaults["rho_ratio"]), low=0.0)
    if lat.dim in ker.dims and np.any(h > 1.0 / ker.radius):
        wdp = ker.W(float(dp_f), h, dim=lat.dim)
        if np.any((wdp <= 0) & (h > 1.0 / ker.radius)):
            bad = float(h[(wdp <= 0) & (h > 1.0 / ker.radius)][0])
            raise ValueError(f"dp_f={dp_f!r} is beyond the kernel support at h_over_dp="
                             f"{bad!r}: W(Δp) = 0, f undefined")
    summ = _needs_summation_mass(h_mode, density)
    if summ:
        if mass is not None and (isinstance(mass, (bool, np.bool_, str, bytes))
                                 or not np.isscalar(mass)):
            raise ValueError(f"mass must be a number or None, got {mass!r}")
        m = hmode_mass(ker, lat, h[:, None], rho[None, :])    # offsets only: cheap
        if mass is not None:
            bad = np.abs(float(mass) / m - 1) > 1e-9
            if np.any(bad):
                raise ValueError(f"mass={mass!r} is not the summation mass of the lattice "
                                 f"(ρ̄/ΣW = {float(m[bad][0])!r}): with summation density "
                                 "and variable h the unperturbed density must be ρ̄")
    st = api.prepare(k, mass=None if summ else mass, **kwargs)   # validates the rest
    if not summ:
        m = np.broadcast_to(st.mass[None, :], (h.size, rho.size))
    ker, lat = st.kernel, st.lattice
    hh, nn = np.meshgrid(h, st.params["n"], indexing="ij")
    offsets = lat.offsets(ker.radius * h.max())
    kv = (st.khat[:, None, :] * st.k[None, :, None]).reshape(-1, lat.dim)
    tab = h_tables(ker, lat.dim, offsets, hh.ravel(), nn.ravel(), dp_f=float(dp_f),
                   dp_follows_h=follows)
    s = h_sums(kv, offsets, tab)
    shp = (st.khat.shape[0], st.k.size, hh.shape[0], hh.shape[1])
    hs = HSums(**{f: np.ascontiguousarray(getattr(s, f)).reshape(
        shp + getattr(s, f).shape[2:]) for f in HSums.__dataclass_fields__})
    return HSetup(st, hs, h_mode, density, follows, float(dp_f), np.asarray(m))


def _hmatrix(hst: HSetup, local_R):
    """D on the api grid (ndir, nk, nh, nn, ne, nr, ng, d, d)."""
    st, hs = hst.st, hst.hs
    if hst.h_mode == "fixed" and hst.dp_f == 1.0:
        return api._matrix(st, local_R)              # today's engine, bit for bit
    _c = api.coefficients(st, local_R)
    A, Rb, B, kap = _c.A, _c.R, _c.B, _c.kappa
    E = op._expand

    def C(c):
        return op._coef(c, 0)

    sh = (1, 1, hst.mass.shape[0], 1, 1, hst.mass.shape[1], 1)
    coef = dict(A=C(A), Rb=C(Rb), B=C(B), kappa=C(kap), m=hst.mass.reshape(sh),
                rho=st.params["rho_ratio"].reshape(1, 1, 1, 1, 1, -1, 1),
                h=st.params["h_over_dp"].reshape(1, 1, -1, 1, 1, 1, 1))
    hsx = HSums(uW=E(hs.uW, 1), uR=E(hs.uR, 1), Ch=E(hs.Ch, 0), Sh=E(hs.Sh, 0),
                Shh=E(hs.Shh, 0), GR=None, tf=None)
    return hmode_matrix(E(st.sums.GW, 2), E(hs.GR, 2), E(st.sums.t, 1), E(hs.tf, 1), hsx,
                        dim=st.dim, h_mode=hst.h_mode, density=hst.density, **coef)


def _chi(hst: HSetup):
    st = hst.st
    if st.xsph == 0.0:
        return np.ones(1)
    m = hst.mass.reshape(1, 1, hst.mass.shape[0], 1, 1, hst.mass.shape[1], 1)
    rho = st.params["rho_ratio"].reshape(1, 1, 1, 1, 1, -1, 1)
    return 1.0 - st.xsph * (m / rho) * op._expand(st.sums.SW, 0)


def _attrs(hst: HSetup, local_R):
    a = api._attrs(hst.st, "full", local_R)
    a.update({"h_mode": hst.h_mode, "density": hst.density,
              "dp_follows_h": int(hst.dp_follows_h), "dp_f": hst.dp_f,
              "reference": a["reference"] + "; docs/variable_h.md (h modes)"})
    if _needs_summation_mass(hst.h_mode, hst.density):
        a["mass"] = "rho_ratio/sum_b W(r_b, h)"
    return a


def dynamical_matrix_hmode(k, *, h_mode="variable", local_R=True, **kwargs) -> xr.DataArray:
    """D(k) of an h mode (dims ``…, i, j``), ξ̈ = −Dξ (INTEGRATION POINT: becomes the
    ``h_mode`` option of :func:`dispersion.dynamical_matrix`).

    Options as :func:`dispersion.dynamical_matrix` plus ``h_mode``, ``density``,
    ``dp_follows_h``, ``dp_f`` (:func:`prepare_hmode`).

    Examples
    --------
    >>> import dispersion
    >>> kw = dict(lattice="chain", h_over_dp=1.5, eos="linear", rho_ratio=0.5, eps=0.2)
    >>> D = dynamical_matrix_hmode(np.pi / 2, h_mode="fixed", **kw)
    >>> bool(np.array_equal(D.values, dispersion.dynamical_matrix(np.pi / 2, **kw).values))
    True
    """
    api._flag("local_R", local_R)
    hst = prepare_hmode(k, h_mode=h_mode, **kwargs)
    D = _hmatrix(hst, local_R) * _chi(hst)[..., None, None]
    return api._finish(hst.st, D, api._DIMS7 + ("i", "j"), _attrs(hst, local_R), "D")


def omega2_hmode(k, *, h_mode="variable", dp_follows_h=True, local_R=True,
                 **kwargs) -> xr.DataArray:
    """ω²(k), every branch of D(k), for an h mode (the ``full`` model; INTEGRATION POINT:
    becomes the ``h_mode`` option of :func:`dispersion.omega2`).

    Parameters
    ----------
    k : float or 1-D array
        Wavenumber in 1/Δp.
    h_mode : {"fixed", "variable", "grad_h"}
    dp_follows_h : bool
        Δp of f follows h (Δp = h/η_f) or stays at ``dp_f``.
    local_R : bool
        R from the local pressure (2.8) or frozen.
    **kwargs
        ``density``, ``dp_f``, ``mass`` and every option of :func:`dispersion.omega2`
        except ``model`` (always ``full``).

    Returns
    -------
    xarray.DataArray
        ω² in (c₀/Δp)², complex dtype (variable-h D is not symmetric), dims as
        :func:`dispersion.omega2` with ``branch``; attrs record the h mode.

    Examples
    --------
    The static chain of issue 10 (h = 1.5 m/ρ_a, ε = 0.2, ρ̄ = 0.5ρ₀, k = π/2):

    >>> kw = dict(lattice="chain", h_over_dp=1.5, n=4, eps=0.2, eos="linear", rho_ratio=0.5)
    >>> bool(omega2_hmode(np.pi / 2, h_mode="fixed", **kw).real > 0)       # stable
    True
    >>> bool(omega2_hmode(np.pi / 2, h_mode="variable", **kw).real < 0)    # grows
    True
    """
    if "model" in kwargs:
        raise ValueError("omega2_hmode is the full model only (no 'model' option)")
    api._flag("local_R", local_R)
    hst = prepare_hmode(k, h_mode=h_mode, dp_follows_h=dp_follows_h, **kwargs)
    D = _hmatrix(hst, local_R)
    w2 = op.eigvals(D, symmetric=False) * _chi(hst)[..., None]
    return api._finish(hst.st, w2, api._DIMS7 + ("branch",), _attrs(hst, local_R), "omega2")


def critical_eps_hmode(*, lattice="chain", h_over_dp=1.5, rho_ratio=0.5, h_mode="variable",
                       local_R=True, k_points=128, n_directions=7, refine=32,
                       **kwargs) -> xr.Dataset:
    """Critical ε of an h mode on a k grid (prototype; INTEGRATION POINT: becomes the
    ``h_mode`` option of :func:`dispersion.critical_eps`, whose golden refinement in k it
    does not have).

    D(ε) = D₀ + εD₁ exactly (checked here to 1e-12 relative: D(2) − 2D(1) + D(0) = 0), and
    :func:`dispersion.critical.stable_window` gives the exact stable window over the grid
    k = k_BZ j/k_points (j = 1…k_points) on ``n_directions`` wedge directions (2D), then
    over ``refine`` points in the two grid cells beside the binding k.

    Returns
    -------
    xarray.Dataset with ``eps_crit`` (all branches; inf: no ε stabilises), ``eps_max`` (the
    end of the stable window [ε_c, ε_max] on the k grid: a variable-h chain turns unstable
    again at large ε), ``k_crit`` and ``direction_crit`` (rad) over ``rho_ratio`` (and
    ``h_over_dp`` if arrays).

    Examples
    --------
    >>> ds = critical_eps_hmode(lattice="chain", h_over_dp=1.5, rho_ratio=0.5, n=4,
    ...                         eos="linear", h_mode="fixed", k_points=64)
    >>> import dispersion
    >>> ref = dispersion.critical_eps(lattice="chain", h_over_dp=1.5, n=4, eos="linear",
    ...                               rho_ratio=0.5)
    >>> bool(abs(float(ds.eps_crit) - float(ref.eps_crit)) < 1e-6)
    True
    """
    for bad in ("eps", "direction", "k"):
        if bad in kwargs:
            raise ValueError(f"critical_eps_hmode sets {bad!r} itself")
    api._flag("local_R", local_R)
    for name, val, low in (("k_points", k_points, 1), ("n_directions", n_directions, 1),
                           ("refine", refine, 0)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {val!r}")
    lat = get_lattice(lattice)
    dirs = wedge_directions(lat, n_directions)
    khat = np.atleast_2d(np.stack([np.cos(dirs), np.sin(dirs)], -1)) if lat.dim == 2 \
        else (np.ones((1, 1)) if lat.dim == 1 else dirs)
    kmax = brillouin_kmax(lat, khat)
    s = np.arange(1, k_points + 1) / k_points
    h_arr, h_sc = api._param("h_over_dp", h_over_dp, low=0.0)
    r_arr, r_sc = api._param("rho_ratio", rho_ratio, low=0.0)

    def D01(sgrid, hv=h_arr, rv=r_arr):
        """D₀, D₁ on (ndir, ns) fractions of k_BZ: (nh, nr, ndir, ns, d, d)."""
        out = []
        for i in range(khat.shape[0]):                  # few directions, k vectorised
            kk = kmax[i] * sgrid[i] if sgrid.ndim == 2 else kmax[i] * sgrid
            direc = (float(dirs[i]) if lat.dim == 2 else (0.0 if lat.dim == 1 else khat[i]))
            hst = prepare_hmode(kk, lattice=lattice, h_over_dp=hv, rho_ratio=rv,
                                h_mode=h_mode, eps=[0.0, 1.0, 2.0], direction=direc,
                                **kwargs)
            D = _hmatrix(hst, local_R)[0, :, :, 0, :, :, 0]   # (nk, nh, ne, nr, d, d)
            lin = D[:, :, 2] - 2 * D[:, :, 1] + D[:, :, 0]
            if np.max(np.abs(lin)) > 1e-12 * max(np.max(np.abs(D)), 1e-300):
                raise RuntimeError("D is not linear in eps")    # pragma: no cover
            out.append((D[:, :, 0], D[:, :, 1] - D[:, :, 0]))
        D0 = np.stack([np.moveaxis(o[0], 0, -3) for o in out], axis=-4)
        D1 = np.stack([np.moveaxis(o[1], 0, -3) for o in out], axis=-4)
        return D0, D1                                        # (nh, nr, ndir, nk, d, d)

    D0, D1 = D01(s)
    nd, nk = D0.shape[-4], D0.shape[-3]
    flat = D0.shape[:2] + (nd * nk,) + D0.shape[-2:]
    win = stable_window(D0.reshape(flat), D1.reshape(flat), symmetric=False)
    e = win["eps_crit"][..., -1]                              # (nh, nr)
    e_max = win["eps_max"][..., -1]
    i = win["i_crit"][..., -1]
    idir, ik = i // nk, i % nk
    # refine: `refine` + 1 points over the two grid cells beside the binding k (grid
    # point j is k_BZ (j + 1)/k_points), per parameter point
    e_ref, k_ref = e.copy(), s[ik] * kmax[idir]
    d_ref = dirs[idir] if lat.dim == 2 else np.zeros(e.shape)
    if refine > 0:
        frac = np.clip((ik[..., None] + 2.0 * np.arange(refine + 1) / refine) / k_points,
                       1e-6, 1.0)
        for p in np.ndindex(e.shape):                   # parameter points, not k
            Dr0, Dr1 = D01(np.broadcast_to(frac[p], (nd, refine + 1)), h_arr[p[0]:p[0] + 1],
                           r_arr[p[1]:p[1] + 1])                 # this point only
            w2 = stable_window(Dr0[0, 0, idir[p]][None], Dr1[0, 0, idir[p]][None],
                               symmetric=False)
            e2 = float(w2["eps_crit"][0, -1])
            if e2 > e[p]:
                e_ref[p] = e2
                k_ref[p] = frac[p][int(w2["i_crit"][0, -1])] * kmax[idir[p]]
    e_ref = np.where(np.isfinite(e), e_ref, np.inf)
    coords = {"h_over_dp": h_arr, "rho_ratio": r_arr}
    ds = xr.Dataset({"eps_crit": (("h_over_dp", "rho_ratio"), e_ref),
                     "eps_max": (("h_over_dp", "rho_ratio"), e_max,
                                 {"long_name": "end of the stable window (k grid only)"}),
                     "k_crit": (("h_over_dp", "rho_ratio"), k_ref, {"units": "1/dp"}),
                     "direction_crit": (("h_over_dp", "rho_ratio"), d_ref, {"units": "rad"})},
                    coords=coords,
                    attrs={"h_mode": h_mode, "local_R": int(local_R), "lattice": lattice,
                           "k_points": k_points, "refine": refine,
                           "n_directions": n_directions if lat.dim == 2 else 1})
    return ds.squeeze([d for d, sc in (("h_over_dp", h_sc), ("rho_ratio", r_sc)) if sc])
