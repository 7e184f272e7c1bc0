"""D(k) of SPH with a density-dependent smoothing length: ``variable`` and ``grad_h``.

Derivation and proof: ``docs/variable_h.md``.  With h_a = η (m/ρ_a)^{1/d} every particle's
h follows its density, δh_a = −λ δρ_a with λ = h̄/(d ρ̄), and every pair term responds
through ∂/∂h of ∇W and of f^n.  With the lattice sums of :mod:`dispersion.lattice_sums`
(G_W, G_R, t, t_f) and the h-sums of this module

    u_W = Σ_b sin(k·r_b) ∂_h∇W(r_b),         u_R = Σ_b sin(k·r_b) ∂_h(f^n ∇W)(r_b),
    C_h = Σ_b (1 − cos k·r_b) ∂_hW(r_b),      S_h = Σ_{all b} ∂_hW,   S_hh = Σ_{all b} ∂²_hW

(S_h, S_hh include the particle itself, r = 0), the dynamical matrix is

* ``fixed``:    D = m[2Ā G_W + R̄ G_R] + m² (B t + κ t_f) tᵀ;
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
or is fixed; ``dp_f`` is Δp̄ in units of the lattice spacing (1: f̄ of the fixed-h engine).

In the engine these are operator terms (:class:`HModeModel`: the fluid terms plus outer
terms on the new odd sums u_W, u_R and the summation screening 1/Z), selected by the
``h_mode`` option of :func:`dispersion.omega2`, ``dynamical_matrix``, ``modes``,
``polarised_omega2`` and :func:`dispersion.critical_eps`.  :func:`hmode_matrix` is the same
D written once more as a closed-form pure function (the reference the terms are tested
against).  Every coefficient enters linearly except Ω and Z, which do not depend on ε: D
is D₀ + εD₁ for R frozen and for R local.

Units: Δp = ρ₀ = c₀ = 1 (Δp the lattice's nearest-neighbour spacing), ω² in (c₀/Δp)².
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import operator as op
from .lattice_sums import LATTICE_SUMS, h_tables, radial_tables
from .models import OperatorModel
from .physics import Physics

__all__ = ["HSums", "h_tables", "h_sums", "hmode_matrix", "delta_D",
           "eta_of", "hmode_mass", "HCoefficients", "HModeModel", "HMODE_SUMS"]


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
    Physics(h_mode=h_mode, density=density)          # the choices and their rules, checked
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



# --------------------------------------------------------------------------- the operator
#: The lattice sums of the h modes: the fluid's and u_W, u_R (odd), C_h (even).
HMODE_SUMS = {**LATTICE_SUMS, "uW": ("gWh", "odd"), "uR": ("gWfh", "odd"),
              "Ch": ("Wh", "even")}


@dataclass(frozen=True)
class HCoefficients:
    """Coefficients of an h-mode D on the (h, ε, ρ̄, γ) grid, each (nh, ne, nr, ng).

    The fluid's ``A`` = P̄/ρ̄², ``R`` = R̄, ``B``, ``kappa``, ``cs2``, ``rho`` = ρ̄, the mass
    ``m`` (ρ̄V, or ρ̄/Σ_all W(h̄) with summation density), ``lam`` = λ = h̄/(dρ̄), ``Om`` =
    1 + λ m S_h (Ω of grad-h; the k-independent part of Z) and ``cw`` = (λ(1 + 1/d) m S_h/ρ̄
    + λ² m S_hh)/Ω (the t-part of w).
    """

    A: np.ndarray
    R: np.ndarray
    B: np.ndarray
    kappa: np.ndarray
    m: np.ndarray
    cs2: np.ndarray
    rho: np.ndarray
    lam: np.ndarray
    Om: np.ndarray
    cw: np.ndarray


@dataclass(frozen=True)
class Screened:
    """Density-driven outer terms divided by Z(k) = 1 + λ m (S_h − ½ C_h(k)): summation
    density solved together with h (the h response of the summation itself, docs (V2))."""

    name: str
    terms: tuple
    equation: str = "(V2): (...) tᵀ / Z, Z = 1 + λ m (S_h − ½ C_h)"
    drive: str = "density"

    @property
    def needs(self):
        return tuple(s for t in self.terms for s in t.needs) + ("Ch",)

    def contribution(self, sums, coef, layout=None):
        lay = layout or op.GRID_H
        u = None
        for t in self.terms:
            part = lay.coef(t.coefficient(coef), 1) * lay.sums(sums.get(t.left), 1)
            u = part if u is None else u + part
        Z = lay.coef(coef.Om, 0) - lay.coef(0.5 * coef.lam * coef.m, 0) * lay.sums(
            sums.get("Ch"), 0)
        u = u / Z[..., None]
        return u[..., :, None] * lay.sums(sums.get("t"), 1)[..., None, :]


def _terms(h_mode, density, local_R):
    """The terms of D for an h mode (docs/variable_h.md (V1), (V2), (G4))."""
    Mt, Ot = op.MatrixTerm, op.OuterTerm
    if h_mode == "variable":
        out = (Ot("density", "t", "t", lambda c: c.m**2 * c.B, "(3.2), (3.8): m²B t tᵀ"),)
        if local_R:
            out += (Ot("local_R", "tf", "t", lambda c: c.m**2 * c.kappa,
                      "(2.8) linearised: m²κ t_f tᵀ"),)
        out += (Ot("h_pressure", "uW", "t", lambda c: -c.lam * c.m**2 * c.A,
                  "(V1): −½λm² 2Ā u_W tᵀ, δh = −λδρ through ∂_h∇W"),
                Ot("h_artificial_pressure", "uR", "t", lambda c: -0.5 * c.lam * c.m**2 * c.R,
                  "(V1): −½λm² R̄ u_R tᵀ, through ∂_h(f^n ∇W)"))
        if density == "summation":
            out = (Screened("summation_screening", out),)
        return (Mt("pressure", "GW", lambda c: 2 * c.m * c.A, "(2.1)"),
                Mt("artificial_pressure", "GR", lambda c: c.m * c.R, "(2.4)")) + out
    # grad-h (G4): every pressure term carries 1/Ω; the AP term keeps R_ab whole, no Ω
    out = (Mt("pressure", "GW", lambda c: 2 * c.m * c.A / c.Om, "(G3): 2m(Ā/Ω) G_W"),
           Mt("artificial_pressure", "GR", lambda c: c.m * c.R, "(G3): m R̄ G_R"),
           Ot("density", "t", "t", lambda c: c.m**2 * (c.B + c.A * c.cw) / c.Om**2,
             "(G4): (m²/Ω²)(B + Ā c_w) t tᵀ"),
           Ot("h_pressure", "uW", "t", lambda c: -c.lam * c.m**2 * c.A / c.Om**2,
             "(G4): −(λm²Ā/Ω²) u_W tᵀ"),
           Ot("h_pressure_transpose", "t", "uW", lambda c: -c.lam * c.m**2 * c.A / c.Om**2,
             "(G4): −(λm²Ā/Ω²) t u_Wᵀ (δΩ through ∂_h∇W)"),
           Ot("h_artificial_pressure", "uR", "t", lambda c: -0.5 * c.lam * c.m**2 * c.R / c.Om,
             "(G4): −(λm²/(2Ω)) R̄ u_R tᵀ"))
    if local_R:
        out += (Ot("local_R", "tf", "t", lambda c: c.m**2 * c.kappa / c.Om,
                  "(G4): (m²κ/Ω) t_f tᵀ"),)
    return out


class HModeModel(OperatorModel):
    """The ``variable`` and ``grad_h`` operators (:mod:`dispersion.models`): the fluid's
    sums plus u_W, u_R, C_h; coefficients on the (h, ε, ρ̄, γ) grid (:data:`op.GRID_H`).

    Examples
    --------
    >>> from dispersion import Physics
    >>> from dispersion.api import build_model
    >>> m = build_model(Physics(h_mode="variable").resolve(1))
    >>> [t.name for t in m.terms(local_R=False)]
    ['pressure', 'artificial_pressure', 'density', 'h_pressure', 'h_artificial_pressure']
    """

    layout = op.GRID_H
    spec = HMODE_SUMS

    def __init__(self, phys):
        super().__init__(phys)
        self.name = phys.h_mode

    def tables(self, kernel, dim, offsets, h, n):
        tab = radial_tables(kernel, dim, offsets, h, n)
        ht = h_tables(kernel, dim, offsets, h, n, dp_f=self.phys.dp_f,
                      dp_follows_h=self.phys.dp_follows_h)
        if self.phys.dp_f != 1.0:
            tab["HR"], tab["gWf"] = ht["HR"], ht["gWf"]
        tab.update(Wh=ht["Wh"], gWh=ht["gWh"], gWfh=ht["gWfh"])
        tab["Sh"] = ht["W0h"] + ht["Wh"].sum(axis=1)            # (Np,): Σ_all ∂_hW
        tab["Shh"] = ht["W0hh"] + ht["Whh"].sum(axis=1)
        return tab

    def mass(self, kernel, lattice, params, mass):
        """(nh, nr) masses: the summation mass ρ̄/Σ_all W(h̄) with summation density (an
        explicit ``mass`` must equal it to 1e-9), else ρ̄V or the given one."""
        h, rho = params["h_over_dp"], params["rho_ratio"]
        if self.phys.density == "summation":
            m = hmode_mass(kernel, lattice, h[:, None], rho[None, :])
            if mass is not None:
                bad = np.abs(float(mass) / m - 1) > 1e-9
                if np.any(bad):
                    raise ValueError(
                        f"mass={mass!r} is not the summation mass of the lattice (ρ̄/ΣW = "
                        f"{float(m[bad][0])!r}): with summation density and variable h the "
                        "unperturbed density must be ρ̄")
            return m
        m = rho * lattice.volume if mass is None else np.full_like(rho, float(mass))
        return np.broadcast_to(m[None, :], (h.size, rho.size))

    def coefficients(self, params, eos, mass, tables, *, local_R):
        fc = op.fluid_coefficients(params, eos, params["rho_ratio"],
                                   positive_term=self.phys.positive_term, local_R=local_R)
        nh, nn = params["h_over_dp"].size, params["n"].size
        d = self.phys.dim
        shape = (nh,) + fc.A.shape
        h = params["h_over_dp"][:, None, None, None]
        rho = params["rho_ratio"][None, None, :, None]
        m = np.asarray(mass, float)[:, None, :, None]
        Sh = tables["Sh"].reshape(nh, nn)[:, 0][:, None, None, None]
        Shh = tables["Shh"].reshape(nh, nn)[:, 0][:, None, None, None]
        lam = h / (d * rho)
        Om = 1.0 + lam * m * Sh
        cw = (lam * (1 + 1 / d) * m * Sh / rho + lam**2 * m * Shh) / Om

        def full(a):
            return np.broadcast_to(a, shape)
        return HCoefficients(A=full(fc.A[None]), R=full(fc.R[None]), B=full(fc.B[None]),
                             kappa=full(fc.kappa[None]), m=full(m), cs2=full(fc.cs2[None]),
                             rho=full(rho), lam=full(lam), Om=full(Om), cw=full(cw))

    def terms(self, local_R):
        return _terms(self.phys.h_mode, self.phys.density, local_R)

    def take(self, coef, ih, ir, ig):
        return op.take_points_h(coef, ih, ir, ig)

    def cs2_ref(self, coef):
        return coef.cs2[0, 0]

    def attrs(self):
        p = self.phys
        return {"h_mode": p.h_mode, "density": p.density,
                "dp_follows_h": int(p.dp_follows_h), "dp_f": p.dp_f}
