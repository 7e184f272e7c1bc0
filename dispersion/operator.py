"""The linearised SPH operator D(k) of a perfect lattice: coefficients, terms, assembly, eigen-solver.

For particle a at the origin of a perfect lattice, displacement ξ_a = X e^{ik·r_a} and
the lattice sums of :mod:`dispersion.lattice_sums`, the linearised (2.1), (3.2), (3.3)
with artificial pressure (2.3)–(2.9) give ξ̈ = −D(k) ξ with (term by term below; docs/dispersion_models.md)

    D(k) = m [2Ā G_W + R̄ G_R] + m² (B t + κ t_f) tᵀ.

D is a sum of **terms**, each a coefficient that depends only on the state (ε, ρ̄, γ:
:class:`FluidCoefficients`) times a k-dependent lattice sum that depends only on
(k, h, n).  Two kinds cover the fluid:

* :class:`MatrixTerm` — ``c · S`` with S a d×d sum (the pressure and artificial-pressure
  Hessian sums G_W, G_R of (2.1) and (2.4));
* :class:`OuterTerm` — ``c · u vᵀ``: the force along the sum u that a density change
  δρ_a ∝ v·ξ produces (B t tᵀ from (3.2) and (3.8); κ t_f tᵀ from R linearised from the
  local pressure, (2.8)).

The coefficients live on the small (ε, ρ̄, γ) grid and the sums on the large
(direction, k, h, n) grid; :func:`assemble` combines them with one full-size
accumulator, so a term costs one multiply-add of full size.

Adding a term (how the variable-h and elastic operators slot in)
-----------------------------------------------------------------
* a **variable-h** term δh = −(h/(dρ̄)) δρ is an :class:`OuterTerm` with ``right="t"``
  (the density change) and ``left`` a new odd lattice sum u = Σ sin(k·r) ∂_h[…]∇W: add the
  radial table to a dict of tables, the sum to a copy of
  :data:`dispersion.lattice_sums.LATTICE_SUMS`, and the term to the tuple passed to
  :func:`assemble` — the outer terms sharing ``right`` are fused;
* an **elastic** operator has its own coefficient object (shear modulus μ, the stress σ̄,
  the artificial stress R^ij of (4.12)–(4.13)); a term whose coefficient is a d×d tensor
  is any object with ``name``, ``needs`` and ``contribution(sums, coef)`` returning the
  full-size (…, d, d) array (see :class:`Term`).

The critical-ε search (:mod:`dispersion.critical`) needs only that D is affine in ε
(D = D₀ + εD₁): true for every term above, since R̄, κ and R^ij are linear in ε.

Eigenvalues: :func:`eigvals` and :func:`eig` are the one sorted eigen-solver (ascending
real part, then imaginary part); D is symmetric when R is frozen, non-symmetric (complex
ω² possible) when R follows the local pressure.

Units: Δp = ρ₀ = c₀ = 1, so D is in (c₀/Δp)².
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from .artificial_pressure import linearised_R

__all__ = ["FluidCoefficients", "fluid_coefficients", "Term", "MatrixTerm", "OuterTerm",
           "FLUID_TERMS", "fluid_terms", "assemble", "assemble_xsph", "projected_omega2",
           "xsph_factor", "eigvals", "eig", "PROJECTED_MODELS", "DRIVES", "Layout", "GRID",
           "GRID_H", "POINTS", "take_points", "take_points_h"]

#: What drives a term, for XSPH (4.14): the positions X = χ ξ̃ (``position``), the density
#: (``density``: δρ from the velocity with continuity density (3.2), from X with summation
#: density), or the deviatoric stress (``stress``: δS from the velocity gradient, (4.8)).
DRIVES = ("position", "density", "stress")

#: The one-branch models: a projection of the same sums on k̂ (R frozen).
PROJECTED_MODELS = ("paper", "longitudinal")


# --------------------------------------------------------------------------------------
# coefficients: functions of the state only, on the (eps, rho_ratio, gamma) grid
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FluidCoefficients:
    """Coefficients of the fluid operator on the (ε, ρ̄, γ) grid, each of shape (ne, nr, ng).

    ``A`` = P̄/ρ̄², ``R`` = R̄ (2.7)–(2.9), ``B`` = d(P/ρ²)/dρ (3.9), ``kappa`` = ∂R_ab/∂ρ_b
    (0 when R is frozen), ``m`` the particle mass, ``cs2`` = c_s² (3.10), ``rho`` = ρ̄.
    """

    A: np.ndarray
    R: np.ndarray
    B: np.ndarray
    kappa: np.ndarray
    m: np.ndarray
    cs2: np.ndarray
    rho: np.ndarray


def fluid_coefficients(params, eos, mass, *, positive_term, local_R) -> FluidCoefficients:
    """The coefficients of D(k) for every (ε, ρ̄, γ) of ``params``.

    Parameters
    ----------
    params : dict
        1-D arrays ``eps``, ``rho_ratio`` (ρ̄/ρ₀), ``gamma``.
    eos : EOS object of :mod:`dispersion.eos`
    mass : (nr,) array
        Particle mass per ρ̄ (units ρ₀Δp^d).
    positive_term : bool
        The 0.01 positive-pressure term (2.9).
    local_R : bool
        R linearised from the local pressure (κ ≠ 0) or frozen (κ = 0).

    Examples
    --------
    >>> from dispersion.eos import get_eos
    >>> c = fluid_coefficients({"eps": np.array([0.2]), "rho_ratio": np.array([0.95]),
    ...                         "gamma": np.array([7.0])}, get_eos("tait"), np.array([0.95]),
    ...                        positive_term=True, local_R=True)
    >>> bool(np.isclose(c.R[0, 0, 0], -2 * 0.2 * c.A[0, 0, 0]))   # R̄ = R_a + R_b = 2ε|P̄|/ρ̄²
    True
    """
    eps = params["eps"][:, None, None]
    rho = params["rho_ratio"][None, :, None]
    gam = params["gamma"][None, None, :]
    P = eos.pressure(rho, gamma=gam)
    cs2 = eos.sound_speed2(rho, gamma=gam)
    B = eos.B(rho, gamma=gam)
    Rbar, kappa = linearised_R(P, rho, B, eps, positive_term=positive_term)
    shape = np.broadcast_shapes(eps.shape, rho.shape, gam.shape)
    A = np.broadcast_to(P / rho**2, shape)
    if not local_R:
        kappa = np.zeros(shape)
    m = np.broadcast_to(np.asarray(mass)[None, :, None], shape)
    return FluidCoefficients(A, np.broadcast_to(Rbar, shape), np.broadcast_to(B, shape),
                             np.broadcast_to(kappa, shape), m, np.broadcast_to(cs2, shape),
                             np.broadcast_to(rho, shape))


# --------------------------------------------------------------------------------------
# layouts: how sums and coefficients broadcast
# --------------------------------------------------------------------------------------
def _expand(a, ntrail):
    """(ndir, nk, nh, nn, *trail) -> (ndir, nk, nh, nn, 1, 1, 1, *trail)."""
    return a.reshape(a.shape[:4] + (1, 1, 1) + a.shape[4:4 + ntrail])


def _coef(c, ntrail):
    """(ne, nr, ng) -> (1, 1, 1, 1, ne, nr, ng, 1 × ntrail)."""
    return c.reshape((1, 1, 1, 1) + c.shape + (1,) * ntrail)


def _tensor(c):
    """(ne, nr, ng, *t) -> (1, 1, 1, 1, ne, nr, ng, *t): a tensor-valued coefficient."""
    return c.reshape((1, 1, 1, 1) + c.shape)


def _coef_h(c, ntrail):
    """(nh, ne, nr, ng) -> (1, 1, nh, 1, ne, nr, ng, 1 × ntrail): a coefficient that also
    depends on h (the variable-h operators: λ = h̄/(dρ̄), a summation mass)."""
    return c.reshape((1, 1, c.shape[0], 1) + c.shape[1:4] + (1,) * ntrail)


def _tensor_h(c):
    return c.reshape((1, 1, c.shape[0], 1) + c.shape[1:])


def _expand_points(a, ntrail):
    """(M, *trail) -> (M, 1, *trail)."""
    return a.reshape(a.shape[:1] + (1,) + a.shape[1:1 + ntrail])


def _coef_points(c, ntrail):
    """(ne, M) -> (M, ne, 1 × ntrail)."""
    return np.swapaxes(c, 0, 1).reshape(c.shape[::-1] + (1,) * ntrail)


def _tensor_points(c):
    """(ne, M, *t) -> (M, ne, *t)."""
    return np.swapaxes(c, 0, 1)


class Layout(NamedTuple):
    """How lattice sums (``sums``), scalar coefficients (``coef``) and tensor-valued
    coefficients (``tensor``: trailing d×d… axes kept as they are) broadcast into D."""

    sums: Callable
    coef: Callable
    tensor: Callable = _tensor


#: Sums on the (direction, k, h, n) grid, coefficients on the (ε, ρ̄, γ) grid: D is
#: (ndir, nk, nh, nn, ne, nr, ng, d, d).
GRID = Layout(_expand, _coef, _tensor)
#: As :data:`GRID`, with coefficients on the (h, ε, ρ̄, γ) grid (variable-h operators).
GRID_H = Layout(_expand, _coef_h, _tensor_h)
#: One wavevector and one (h, n, ρ̄, γ) per point: sums (M, …), coefficients (ne, M),
#: D is (M, ne, d, d) (see :func:`take_points`).
POINTS = Layout(_expand_points, _coef_points, _tensor_points)


def take_points(coef, ir, ig):
    """Coefficients (ne, nr, ng) → (ne, M) at the (ρ̄, γ) indices of M points, for the
    :data:`POINTS` layout (any dataclass of such arrays).

    Examples
    --------
    >>> from dispersion.eos import get_eos
    >>> c = fluid_coefficients({"eps": np.array([0.0, 1.0]), "rho_ratio": np.array([0.9, 0.95]),
    ...                         "gamma": np.array([7.0])}, get_eos("tait"), np.array([0.9, 0.95]),
    ...                        positive_term=True, local_R=True)
    >>> take_points(c, np.array([1, 0, 1]), np.array([0, 0, 0])).A.shape
    (2, 3)
    """
    return type(coef)(**{f.name: np.asarray(getattr(coef, f.name))[:, ir, ig]
                         for f in dataclasses.fields(coef)})


def take_points_h(coef, ih, ir, ig):
    """Coefficients (nh, ne, nr, ng, …) → (ne, M, …) at the (h, ρ̄, γ) indices of M points
    (coefficients on the :data:`GRID_H` grid), for the :data:`POINTS` layout."""
    return type(coef)(**{f.name: np.moveaxis(np.asarray(getattr(coef, f.name))[ih, :, ir, ig],
                                             0, 1) for f in dataclasses.fields(coef)})


# --------------------------------------------------------------------------------------
# terms
# --------------------------------------------------------------------------------------
class Term(Protocol):
    """One term of D(k).  ``needs``: the lattice sums it reads; ``contribution`` returns its
    full-size part of D in the given :class:`Layout` (broadcast sums with
    ``layout.sums(a, ntrail)`` and coefficients with ``layout.coef(c, ntrail)``)."""

    name: str
    needs: tuple

    def contribution(self, sums, coef, layout=None) -> np.ndarray: ...


@dataclass(frozen=True)
class MatrixTerm:
    """``coefficient(coef) · S`` with S = ``sums.<sum>``, a d×d lattice sum.

    Examples
    --------
    >>> MatrixTerm("pressure", "GW", lambda c: 2 * c.m * c.A, "(2.1)").needs
    ('GW',)
    """

    name: str
    sum: str
    coefficient: Callable
    equation: str = ""
    drive: str = "position"

    @property
    def needs(self):
        return (self.sum,)

    def contribution(self, sums, coef, layout=None):
        lay = layout or GRID
        return lay.coef(self.coefficient(coef), 2) * lay.sums(sums.get(self.sum), 2)


@dataclass(frozen=True)
class OuterTerm:
    """``coefficient(coef) · u vᵀ`` with u = ``sums.<left>`` (the force direction) and
    v = ``sums.<right>`` (δρ_a ∝ i m v·ξ: the density change the term responds to).

    Examples
    --------
    >>> OuterTerm("density", "t", "t", lambda c: c.m**2 * c.B, "(3.2), (3.8)").needs
    ('t', 't')
    """

    name: str
    left: str
    right: str
    coefficient: Callable
    equation: str = ""
    drive: str = "density"

    @property
    def needs(self):
        return (self.left, self.right)

    def contribution(self, sums, coef, layout=None):
        lay = layout or GRID
        u = lay.coef(self.coefficient(coef), 1) * lay.sums(sums.get(self.left), 1)
        return u[..., :, None] * lay.sums(sums.get(self.right), 1)[..., None, :]


#: The fluid operator, term by term (R local adds the last one).
FLUID_TERMS = (
    MatrixTerm("pressure", "GW", lambda c: 2 * c.m * c.A,
               "(2.1): 2m(P̄/ρ̄²) Σ(1 − cos k·r) Hess W"),
    MatrixTerm("artificial_pressure", "GR", lambda c: c.m * c.R,
               "(2.4): m R̄ Σ(1 − cos k·r) Hess ψ, ψ = W^{n+1}/((n+1)W(Δp)^n)"),
    OuterTerm("density", "t", "t", lambda c: c.m**2 * c.B,
              "(3.2), (3.8): m²B t tᵀ, t = Σ sin(k·r) ∇W"),
    OuterTerm("local_R", "tf", "t", lambda c: c.m**2 * c.kappa,
              "(2.8) linearised: m²κ t_f tᵀ, t_f = Σ sin(k·r) f^n ∇W"),
)


def fluid_terms(local_R: bool) -> tuple:
    """The terms of the fluid D(k): R local (as the algorithm computes it) or frozen.

    Examples
    --------
    >>> [t.name for t in fluid_terms(False)]
    ['pressure', 'artificial_pressure', 'density']
    """
    return FLUID_TERMS if local_R else FLUID_TERMS[:3]


def assemble(sums, coef, terms, layout=None) -> np.ndarray:
    """D as the sum of ``terms``: (ndir, nk, nh, nn, ne, nr, ng, d, d) in the :data:`GRID`
    layout (default), (M, ne, d, d) in the :data:`POINTS` layout.

    Matrix terms are added to one accumulator; outer terms with the same ``right`` sum are
    combined into one vector first (u = Σ c_i u_i, then D += u vᵀ); any other term adds
    its ``contribution``.

    Examples
    --------
    >>> import dispersion
    >>> st = dispersion.prepare([0.5, 1.0], eps=[0.0, 0.2])
    >>> c = fluid_coefficients(st.params, st.eos, st.mass, positive_term=True, local_R=False)
    >>> assemble(st.sums, c, fluid_terms(False)).shape
    (1, 2, 1, 1, 2, 1, 1, 2, 2)
    """
    lay = layout or GRID
    D = None
    outer = {}
    for term in terms:
        if isinstance(term, MatrixTerm):
            part = lay.coef(term.coefficient(coef), 2) * lay.sums(sums.get(term.sum), 2)
            if D is None:
                D = part
            else:
                D += part
        elif isinstance(term, OuterTerm):
            outer.setdefault(term.right, []).append(term)
    for right, group in outer.items():
        u = None
        for term in group:
            part = lay.coef(term.coefficient(coef), 1) * lay.sums(sums.get(term.left), 1)
            if u is None:
                u = part
            else:
                u += part
        part = u[..., :, None] * lay.sums(sums.get(right), 1)[..., None, :]
        if D is None:
            D = part
        else:
            D += part
    for term in terms:
        if not isinstance(term, (MatrixTerm, OuterTerm)):
            part = term.contribution(sums, coef, lay)
            D = part if D is None else D + part
    if D is None:
        raise ValueError("the operator has no terms")
    return D


def assemble_xsph(sums, coef, terms, layout=None, *, chi=None, summation=True) -> np.ndarray:
    """D with XSPH (4.14): χ = 1 − ε_X Σ(m/ρ̄)(1 − cos k·r)W multiplies the terms driven by
    the positions; the density-driven ones too with summation density (then χ simply
    multiplies D), not with continuity density (3.2), whose δρ follows the velocity; the
    stress-driven ones (δS from the velocity gradient, (4.8)) never (``chi`` None: no XSPH).

    The positions follow X = χ ξ̃ with ξ̃ = ∫δv dt, and D acts on ξ̃
    (docs/elastic_dispersion.md, sec. 2): the XSPH factor is not a factor on ω² in general.
    """
    if chi is None:
        return assemble(sums, coef, terms, layout)
    chi = np.asarray(chi)[..., None, None]
    scaled = ("position", "density") if summation else ("position",)
    if all(getattr(t, "drive", "position") in scaled for t in terms):
        return assemble(sums, coef, terms, layout) * chi
    D = None
    for group, factor in ((tuple(t for t in terms if getattr(t, "drive", "position") in scaled),
                           chi),
                          (tuple(t for t in terms if getattr(t, "drive", "position")
                                 not in scaled), None)):
        if not group:
            continue
        part = assemble(sums, coef, group, layout)
        if factor is not None:
            part = part * factor
        D = part if D is None else D + part
    return D


def projected_omega2(sums, coef, khat, model, layout=None) -> np.ndarray:
    """ω² of a one-branch model: (ndir, nk, nh, nn, ne, nr, ng) in the :data:`GRID` layout
    (``khat`` (ndir, d)), (M, ne) in the :data:`POINTS` layout (``khat`` (M, d)).

    ``paper``: (3.12) as printed — the trace (Laplacian) sums S1, S2 of (3.13)–(3.14)
    and the longitudinal S3 of (3.15); ``longitudinal``: k̂·D·k̂ with R frozen.

    Examples
    --------
    >>> import dispersion
    >>> st = dispersion.prepare(np.pi, eps=0.2)
    >>> c = fluid_coefficients(st.params, st.eos, st.mass, positive_term=True, local_R=False)
    >>> D = assemble(st.sums, c, fluid_terms(False))
    >>> w = projected_omega2(st.sums, c, st.khat, "longitudinal")
    >>> bool(np.isclose(w.ravel()[0], D.ravel()[0]))         # along x: D_xx
    True
    """
    if model not in PROJECTED_MODELS:
        raise ValueError(f"unknown one-branch model {model!r}; choose one of {PROJECTED_MODELS}")
    lay = layout or GRID
    dim = khat.shape[-1]
    khat = khat.reshape((-1,) + (1,) * (sums.t.ndim - 2) + (dim,))
    tl = lay.sums(np.einsum("...i,...i->...", sums.t, np.broadcast_to(khat, sums.t.shape)), 0)
    if model == "paper":
        gw = lay.sums(np.trace(sums.GW, axis1=-2, axis2=-1), 0)
        gr = lay.sums(np.trace(sums.GR, axis1=-2, axis2=-1), 0)
    else:
        kk = khat[..., :, None] * khat[..., None, :]
        gw = lay.sums(np.einsum("...ij,...ij->...", sums.GW, kk), 0)
        gr = lay.sums(np.einsum("...ij,...ij->...", sums.GR, kk), 0)
    return (lay.coef(coef.m, 0) * (2 * lay.coef(coef.A, 0) * gw + lay.coef(coef.R, 0) * gr)
            + lay.coef(coef.m**2 * coef.B, 0) * tl**2)


def xsph_factor(sums, coef, xsph, layout=None):
    """XSPH factor χ = 1 − ε_X Σ_b (m/ρ̄)(1 − cos k·r_b) W(r_b) (4.14); 1.0 when ε_X = 0.

    With summation density (and for the fixed-h fluid by default, as before) χ multiplies
    D, so ω²; in general it multiplies the position-driven terms only
    (:func:`assemble_xsph`).  ``coef`` needs ``m`` and ``rho`` (ρ̄) in the layout's
    coefficient form.
    """
    if xsph == 0.0:
        return 1.0
    lay = layout or GRID
    return 1.0 - xsph * lay.coef(coef.m / coef.rho, 0) * lay.sums(sums.SW, 0)


# --------------------------------------------------------------------------------------
# the sorted eigen-solver
# --------------------------------------------------------------------------------------
def _eig2(D):
    a, b, c, d = D[..., 0, 0], D[..., 0, 1], D[..., 1, 0], D[..., 1, 1]
    half_tr = 0.5 * (a + d)
    disc = (0.5 * (a - d)) ** 2 + b * c
    return half_tr, disc


def eigvals(D, symmetric) -> np.ndarray:
    """Eigenvalues of D (…, d, d), ascending real part (then imaginary part).

    Symmetric: real (D is symmetrised); otherwise complex dtype.  d = 1 and d = 2 in
    closed form.

    Examples
    --------
    >>> eigvals(np.array([[2.0, 1.0], [-1.0, 2.0]]), False).tolist()
    [(2-1j), (2+1j)]
    """
    d = D.shape[-1]
    if d == 1:
        return D[..., 0, :].astype(float if symmetric else complex)
    if d == 2:
        half_tr, disc = _eig2(D)
        if symmetric:
            root = np.sqrt(np.maximum(disc, 0.0))
            return np.stack([half_tr - root, half_tr + root], axis=-1)
        root = np.sqrt(disc.astype(complex))
        # order by real part, then imaginary part (a complex pair: −Im first)
        lo, hi = half_tr - root, half_tr + root
        swap = (lo.real > hi.real) | ((lo.real == hi.real) & (lo.imag > hi.imag))
        return np.stack([np.where(swap, hi, lo), np.where(swap, lo, hi)], axis=-1)
    if symmetric:
        return np.linalg.eigvalsh(0.5 * (D + np.swapaxes(D, -1, -2)))
    w = np.linalg.eigvals(D).astype(complex)     # complex dtype even when all are real
    order = np.lexsort((w.imag, w.real), axis=-1)
    return np.take_along_axis(w, order, axis=-1)


def eig(D, symmetric):
    """Eigenvalues and eigenvectors (columns) of D, sorted as :func:`eigvals`.

    Symmetric: real ``eigh`` of the symmetrised D; otherwise complex ``eig``.

    Examples
    --------
    >>> w, v = eig(np.diag([3.0, 1.0]), True)
    >>> w.tolist(), np.abs(v[:, 0]).tolist()
    ([1.0, 3.0], [0.0, 1.0])
    """
    if symmetric:
        return np.linalg.eigh(0.5 * (D + np.swapaxes(D, -1, -2)))
    w, v = np.linalg.eig(D)
    w, v = w.astype(complex), v.astype(complex)
    order = np.lexsort((w.imag, w.real), axis=-1)
    return np.take_along_axis(w, order, -1), np.take_along_axis(v, order[..., None, :], -1)
