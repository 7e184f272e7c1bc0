"""SPH physics terms: pure pair-sum functions and the pluggable Term objects that use them.

Every physics formula is a pure function of named arrays and the pair index
arrays ``i < j`` (each pair once).  ``dx`` = x_i − x_j and ``gW`` = ∇_i W_ij are
stored component-first, shape (d, npair) (contiguous per component, which is
what makes the gathers and bincounts fast); the gradient for j is −gW.  Pair → particle sums use :func:`scatter`
(``np.bincount``, much faster than ``np.add.at``).

The :class:`Term` classes adapt those functions to the solver's evaluation
:class:`Context`.  A scene lists the terms it needs; the solver runs them by
stage: ``density`` → ``eos`` → ``pair`` (contributions to the symmetric pair
coefficient of (2.1)/(2.4)) → ``body`` → ``position``.  A future deviatoric
stress / artificial stress term is a ``pair`` term adding its own tensor force;
walls and rigid bodies are further terms with state fields of their own.

References: Monaghan (2000) J. Comput. Phys. 159 — momentum (2.1), artificial
pressure (2.3)–(2.9), continuity (3.2), XSPH (4.14); Monaghan (1992) ARA&A 30
for the viscosity Π_ab.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from dispersion.artificial_pressure import indexed_pair_R
from dispersion.eos import get_eos
from dispersion.eos import rho as _rho_sym

__all__ = ["scatter", "scatter_vec", "summation_density", "continuity_rate",
           "pair_pressure_coefficient", "indexed_pair_R", "artificial_pressure_coefficient",
           "viscosity_Pi",
           "pair_acceleration", "xsph_velocity", "internal_energy", "ipow",
           "Context", "Term", "SummationDensity", "ContinuityDensity", "EquationOfState",
           "Momentum", "Viscosity", "BodyForce", "XSPH", "TERMS", "get_term", "STAGES"]

STAGES = ("density", "eos", "pair", "body", "position")


# --------------------------------------------------------------------------- pure functions
def scatter(i, j, w_i, w_j, n):
    """Particle sums s_a = Σ_{pairs (a, ·)} w_i + Σ_{pairs (·, a)} w_j via bincount."""
    return np.bincount(i, weights=w_i, minlength=n) + np.bincount(j, weights=w_j, minlength=n)


def scatter_vec(i, j, w_i, w_j, n):
    """:func:`scatter` for (d, npair) weights → (n, d)."""
    d = w_i.shape[0]
    out = np.empty((n, d))
    for k in range(d):                                  # over dimensions, not particles
        out[:, k] = scatter(i, j, w_i[k], w_j[k], n)
    return out


def ipow(f, n):
    """f**n, by repeated squaring when n is a small non-negative integer (30x faster
    than the float power for n = 4)."""
    if float(n).is_integer() and 0 <= n <= 16:
        n = int(n)
        if n == 0:
            return np.ones_like(f)
        out = None                                      # 1 * base = base exactly
        base = f
        while n:
            if n & 1:
                out = base if out is None else out * base
            n >>= 1
            if n:
                base = base * base
        return out.copy() if out is f else out
    return f**n


def summation_density(m, W, W0, i, j):
    """ρ_a = m_a W(0, h_a) + Σ_b m_b W_ab (summation density, Monaghan 1992 eq. 2.6)."""
    n = m.shape[0]
    return m * W0 + scatter(i, j, m[j] * W, m[i] * W, n)


def continuity_rate(m, vgW, i, j, *, m_i=None, m_j=None):
    """dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab  (eq. 3.2); ``vgW`` = (v_i − v_j)·∇_i W_ij."""
    m_i = np.take(m, i) if m_i is None else m_i
    m_j = np.take(m, j) if m_j is None else m_j
    w_i = m_j * vgW
    w_j = w_i if m_j is m_i else m_i * vgW               # equal masses: one product
    return scatter(i, j, w_i, w_j, m.shape[0])


def pair_pressure_coefficient(P, rho, i, j):
    """P_a/ρ_a² + P_b/ρ_b² per pair (eq. 2.1)."""
    A = P / rho**2
    return np.take(A, i) + np.take(A, j)


def artificial_pressure_coefficient(P, rho, W, W_dp, i, j, *, eps, n, positive_term=True,
                                    A_pair=None):
    """R_ab f_ab^n with f_ab = W_ab/W(Δp) (eqs. 2.3–2.9); R_ab from :func:`pair_R`
    (via :func:`indexed_pair_R`).

    Returns ``(Rf, R)`` per pair.
    """
    R = indexed_pair_R(P, rho, i, j, eps, positive_term=positive_term, A_pair=A_pair)
    return R * ipow(W / W_dp, n), R


def viscosity_Pi(vij, dx, r2, h, c, rho, i, j, *, alpha, beta, always_on=False):
    """Monaghan's artificial viscosity Π_ab and μ_ab (Monaghan 1992 eq. 4.1).

    Π_ab = (−α c̄_ab μ_ab + β μ_ab²)/ρ̄_ab, μ_ab = h_ab v_ab·r_ab/(r_ab² + 0.01 h_ab²),
    applied to approaching pairs (v_ab·r_ab < 0) only, or to every pair if
    ``always_on`` (as Monaghan 2000 does for the 1D expansion).
    """
    vr = np.einsum("kp,kp->p", vij, dx)
    mu = h * vr / (r2 + 0.01 * h**2)
    cbar = 0.5 * (np.take(c, i) + np.take(c, j))
    rbar = 0.5 * (np.take(rho, i) + np.take(rho, j))
    Pi = (-alpha * cbar * mu + beta * mu**2) / rbar
    if not always_on:
        approaching = vr < 0
        Pi = np.where(approaching, Pi, 0.0)
        mu = np.where(approaching, mu, 0.0)
    return Pi, mu


def pair_acceleration(m, coef, gW, i, j, *, m_i=None, m_j=None):
    """dv_a/dt = −Σ_b m_b coef_ab ∇_a W_ab for a symmetric pair coefficient (eq. 2.1)."""
    m_i = m[i] if m_i is None else m_i
    m_j = m[j] if m_j is None else m_j
    d, n = gW.shape[0], m.shape[0]
    out = np.empty((n, d))
    ci = m_i * coef
    if np.ndim(m_i) == 0 and np.ndim(m_j) == 0 and m_i == m_j:
        # equal masses: the i-side weight is exactly minus the j-side one
        for k in range(d):
            w = ci * gW[k]
            out[:, k] = np.bincount(j, weights=w, minlength=n) - np.bincount(i, weights=w,
                                                                            minlength=n)
        return out
    cj = -m_j * coef
    for k in range(d):                                  # over dimensions, not particles
        out[:, k] = scatter(i, j, cj * gW[k], ci * gW[k], n)
    return out


def xsph_velocity(v, m, rho, W, i, j, *, eps_x=0.5):
    """dx_a/dt = v_a + ε_X Σ_b m_b/ρ̄_ab (v_b − v_a) W_ab  (eq. 4.14, ε_X = 0.5)."""
    rbar = 0.5 * (rho[i] + rho[j])
    w = (eps_x * W / rbar)[None, :] * (v[j] - v[i]).T
    return v + scatter_vec(i, j, m[j][None, :] * w, -m[i][None, :] * w, m.shape[0])


@functools.cache
def _u_expr(eos_name):
    e = get_eos(eos_name)
    return sp.integrate(e.expr / _rho_sym**2, _rho_sym)


@functools.cache
def _u_fn(eos_name):
    from dispersion.eos import c0, gamma, rho0
    return sp.lambdify((_rho_sym, rho0, c0, gamma), _u_expr(eos_name), "numpy")


def internal_energy(rho, *, eos, rho0, c0, gamma):
    """Specific internal energy u(ρ) = ∫_{ρ0}^{ρ} P/ρ'² dρ' of a barotropic EOS.

    Derived by sympy from the EOS expression in :mod:`dispersion.eos`, so
    du/dρ = P/ρ² holds exactly (the energy budget of continuity + momentum).
    """
    name = get_eos(eos).name
    f = _u_fn(name)
    return np.asarray(f(np.asarray(rho, float), rho0, c0, gamma) - _u_ref(name, rho0, c0, gamma),
                      dtype=float)


@functools.lru_cache(maxsize=64)
def _u_ref(eos_name, rho0, c0, gamma):
    """The integration constant f(ρ0) of :func:`internal_energy` (the same every step)."""
    return _u_fn(eos_name)(rho0, rho0, c0, gamma)


@functools.lru_cache(maxsize=64)
def _kernel_at_dp(kernel, h, h_over_dp):
    """W(Δp, h), Δp = h/h_over_dp, as a read-only 1-element array (uniform h: the same
    every evaluation)."""
    hp = np.array([h])
    out = kernel(hp / h_over_dp, hp)[0]
    out.setflags(write=False)
    return out


# --------------------------------------------------------------------------- context
@dataclass
class Context:
    """Everything one rate evaluation shares: state arrays, pair geometry, results.

    ``rates`` maps a state field to its time derivative; ``derived`` holds fields
    recomputed from positions (summation density, h) that replace the state's;
    ``pair_coef`` accumulates the symmetric coefficient of (2.4);
    ``aux`` holds intermediate arrays (P, c, μ, energies); ``deferred`` maps a scalar
    diagnostic name to a function computing it, evaluated only if the solver asks for
    it (:meth:`diagnostic`), not at the predictor stages whose diagnostics are dropped.
    """

    state: object
    i: np.ndarray
    j: np.ndarray
    dx: np.ndarray         # (d, npair) x_i − x_j (minimum image)
    r: np.ndarray
    W: np.ndarray
    dW: np.ndarray
    gW: np.ndarray         # (d, npair) ∇_i W_ij
    h: np.ndarray          # per particle
    h_pair: np.ndarray     # per pair (symmetric mean)
    kernel: object         # PairKernel
    rho: np.ndarray        # current density (state's, or summation result)
    rates: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    pair_coef: np.ndarray | None = None
    aux: dict = field(default_factory=dict)
    uniform_h: bool = False  # every h equal: h_pair is h_pair[0] everywhere
    deferred: dict = field(default_factory=dict)

    def diagnostic(self, name, default=0.0):
        """``aux[name]``, computing (once) a :attr:`deferred` diagnostic; ``default``
        if neither holds it."""
        if name not in self.aux and name in self.deferred:
            self.aux[name] = self.deferred.pop(name)()
        return self.aux.get(name, default)

    @property
    def n(self):
        return self.state.n

    @property
    def vij(self):
        """v_i − v_j per pair, (d, npair) (computed once per evaluation)."""
        if "vij" not in self.aux:
            vt = np.ascontiguousarray(self.state.v.T)
            self.aux["vij"] = np.take(vt, self.i, axis=1) - np.take(vt, self.j, axis=1)
        return self.aux["vij"]

    @property
    def vij_dot_gW(self):
        """(v_i − v_j)·∇_i W_ij per pair (computed once per evaluation)."""
        if "vgW" not in self.aux:
            self.aux["vgW"] = np.einsum("kp,kp->p", self.vij, self.gW)
        return self.aux["vgW"]

    @property
    def m_i(self):
        """m_i per pair (computed once per evaluation; a scalar when all masses are equal)."""
        if "m_i" not in self.aux:
            self.aux["m_i"] = np.take(self.state.m, self.i)
        return self.aux["m_i"]

    @property
    def m_j(self):
        """m_j per pair (computed once per evaluation; a scalar when all masses are equal)."""
        if "m_j" not in self.aux:
            self.aux["m_j"] = np.take(self.state.m, self.j)
        return self.aux["m_j"]

    def add_pair_coef(self, c):
        self.pair_coef = c if self.pair_coef is None else self.pair_coef + c

    def add_rate(self, name, value):
        self.rates[name] = value if name not in self.rates else self.rates[name] + value


class Term:
    """Base of the pluggable physics terms: ``stage`` and ``__call__(ctx)``."""

    stage = "pair"
    name = "term"

    def __call__(self, ctx: Context) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def attrs(self) -> dict:
        """netCDF-safe description of this term and its options."""
        out = {}
        for k, v in self.__dict__.items():
            out[f"{self.name}.{k}"] = int(v) if isinstance(v, bool) else v
        return out


def _check_num(name, value, *, low=None, strict=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (value <= low if strict else value < low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low}, got {value!r}")


@dataclass(frozen=True)
class SummationDensity(Term):
    """ρ_a from the kernel sum (replaces the state's density; nothing integrated)."""

    stage = "density"
    name = "summation_density"

    def __call__(self, ctx):
        s = ctx.state
        rho = summation_density(s.m, ctx.W, ctx.kernel.W0(ctx.h), ctx.i, ctx.j)
        ctx.rho = rho
        ctx.derived["rho"] = rho


@dataclass(frozen=True)
class ContinuityDensity(Term):
    """dρ_a/dt from the continuity equation (3.2)."""

    stage = "density"
    name = "continuity_density"

    def __call__(self, ctx):
        s = ctx.state
        ctx.add_rate("rho", continuity_rate(s.m, ctx.vij_dot_gW, ctx.i, ctx.j,
                                            m_i=ctx.m_i, m_j=ctx.m_j))


@dataclass(frozen=True)
class EquationOfState(Term):
    """P and c from :mod:`dispersion.eos` (Tait 2.2 or linear 4.1)."""

    eos: str = "tait"
    rho0: float = 1.0       # reference density
    c0: float = 1.0         # sound speed at rho0
    gamma: float = 7.0      # Tait exponent (ignored by the linear EOS)
    stage = "eos"
    name = "eos"

    def __post_init__(self):
        get_eos(self.eos)
        _check_num("rho0", self.rho0, low=0, strict=True)
        _check_num("c0", self.c0, low=0, strict=True)
        _check_num("gamma", self.gamma, low=0, strict=True)

    def __call__(self, ctx):
        e = get_eos(self.eos)
        kw = dict(rho0=self.rho0, c0=self.c0, gamma=self.gamma)
        ctx.aux["P"] = e.pressure(ctx.rho, **kw)
        ctx.aux["c"] = np.sqrt(np.maximum(e.sound_speed2(ctx.rho, **kw), 0.0))
        # specific internal energy, evaluated only when the solver records diagnostics
        ctx.aux["u_fn"] = lambda rho, kw=kw: internal_energy(rho, eos=self.eos, **kw)


@dataclass(frozen=True)
class Momentum(Term):
    """Pressure and artificial-pressure part of the pair coefficient (2.1), (2.4).

    Adds P_a/ρ_a² + P_b/ρ_b² + R_ab f_ab^n, f_ab = W(r_ab, h_ab)/W(Δp_ab, h_ab),
    Δp_ab = h_ab / ``h_over_dp``.  ``R_from="frozen"`` evaluates R_ab from the
    state fields ``P_R`` and ``rho_R`` (e.g. the unperturbed lattice) instead of
    the local pressures — the linearisation with R frozen.
    """

    eps: float = 0.0            # artificial-pressure coefficient ε (2.8); 0 = off
    n: float = 4.0              # exponent of f (2.4)
    h_over_dp: float = 1.3      # h/Δp, gives the Δp of f = W(r)/W(Δp) (2.3)
    positive_term: bool = True  # the 0.01 positive-pressure term (2.9)
    R_from: str = "local"       # "local" (the algorithm, 2.8) or "frozen" (state P_R, rho_R)
    stage = "pair"
    name = "momentum"

    def __post_init__(self):
        _check_num("eps", self.eps, low=0)
        _check_num("n", self.n, low=0)
        _check_num("h_over_dp", self.h_over_dp, low=0, strict=True)
        if self.R_from not in ("local", "frozen"):
            raise ValueError(f"R_from must be 'local' or 'frozen', got {self.R_from!r}")

    def __call__(self, ctx):
        if "P" not in ctx.aux:
            raise ValueError("the momentum term needs an equation-of-state term")
        P, rho, i, j = ctx.aux["P"], ctx.rho, ctx.i, ctx.j
        coef = pair_pressure_coefficient(P, rho, i, j)
        if self.eps > 0 or self.positive_term:
            hp = ctx.h_pair
            if hp.size and (ctx.uniform_h or hp[0] == hp.min() == hp.max()):  # one value
                W_dp = _kernel_at_dp(ctx.kernel, float(hp[0]), float(self.h_over_dp))
            else:
                W_dp = ctx.kernel(hp / self.h_over_dp, hp)[0]
            if self.R_from == "frozen":
                PR, rR, A_pair = ctx.state.P_R, ctx.state.rho_R, None
            else:
                PR, rR, A_pair = P, rho, coef               # P_a/ρ_a² + P_b/ρ_b² again
            Rf, R = artificial_pressure_coefficient(PR, rR, ctx.W, W_dp, i, j, eps=self.eps,
                                                    n=self.n, positive_term=self.positive_term,
                                                    A_pair=A_pair)
            coef = coef + Rf
            # potential of the frozen-R pair force: R W^{n+1} / ((n+1) W(Δp)^n)
            ctx.deferred["E_ap"] = lambda: float(np.sum(ctx.m_i * ctx.m_j * Rf * ctx.W
                                                       / (self.n + 1)))
            # rate of work of the artificial-pressure forces (exact budget for local R)
            ctx.deferred["P_ap"] = lambda: float(-np.sum(ctx.m_i * ctx.m_j * Rf * ctx.vij_dot_gW))
        ctx.add_pair_coef(coef)


@dataclass(frozen=True)
class Viscosity(Term):
    """Monaghan artificial viscosity Π_ab added to the pair coefficient (2.1)."""

    alpha: float = 0.01         # linear (bulk) coefficient α
    beta: float = 0.02          # quadratic coefficient β
    always_on: bool = False     # True: also for receding pairs (the 1D expansion test)
    stage = "pair"
    name = "viscosity"

    def __post_init__(self):
        _check_num("alpha", self.alpha, low=0)
        _check_num("beta", self.beta, low=0)

    def __call__(self, ctx):
        if "c" not in ctx.aux:
            raise ValueError("the viscosity term needs an equation-of-state term")
        r2 = ctx.r**2
        hp = ctx.h_pair[0] if ctx.uniform_h and ctx.h_pair.size else ctx.h_pair
        Pi, mu = viscosity_Pi(ctx.vij, ctx.dx, r2, hp, ctx.aux["c"], ctx.rho,
                              ctx.i, ctx.j, alpha=self.alpha, beta=self.beta,
                              always_on=self.always_on)
        ctx.aux["mu_max"] = float(np.max(np.abs(mu), initial=0.0))
        ctx.aux["visc"] = (self.alpha, self.beta)
        # rate of work of the viscous forces (dissipation when < 0)
        ctx.deferred["P_visc"] = lambda: float(-np.sum(ctx.m_i * ctx.m_j * Pi * ctx.vij_dot_gW))
        ctx.add_pair_coef(Pi)


@dataclass(frozen=True)
class BodyForce(Term):
    """Constant body force per unit mass g (2.1)."""

    g: tuple = (0.0,)           # acceleration vector, length dim
    stage = "body"
    name = "body_force"

    def __call__(self, ctx):
        g = np.asarray(self.g, float)
        if g.shape != (ctx.state.dim,):
            raise ValueError(f"body force g={self.g!r} does not match dim {ctx.state.dim}")
        ctx.add_rate("v", np.broadcast_to(g, ctx.state.v.shape))

    def attrs(self):
        return {"body_force.g": np.asarray(self.g, float)}


@dataclass(frozen=True)
class XSPH(Term):
    """Move particles with the XSPH velocity (4.14)."""

    eps_x: float = 0.5          # XSPH coefficient (0.5 in eq. 4.14)
    stage = "position"
    name = "xsph"

    def __post_init__(self):
        _check_num("eps_x", self.eps_x, low=0)

    def __call__(self, ctx):
        s = ctx.state
        ctx.rates["x"] = xsph_velocity(s.v, s.m, ctx.rho, ctx.W, ctx.i, ctx.j, eps_x=self.eps_x)


TERMS = {t.name: t for t in (SummationDensity, ContinuityDensity, EquationOfState, Momentum,
                             Viscosity, BodyForce, XSPH)}


def get_term(name, **options) -> Term:
    """Build a term by name, e.g. ``get_term("viscosity", alpha=1.0)``.

    Examples
    --------
    >>> get_term("xsph").eps_x
    0.5
    >>> get_term("gravity")
    Traceback (most recent call last):
    ...
    ValueError: unknown term 'gravity'; choose one of ['body_force', 'continuity_density', 'eos', 'momentum', 'summation_density', 'viscosity', 'xsph']
    """
    if name not in TERMS:
        raise ValueError(f"unknown term {name!r}; choose one of {sorted(TERMS)}")
    cls = TERMS[name]
    fields = set(cls.__dataclass_fields__)
    bad = sorted(set(options) - fields)
    if bad:
        raise ValueError(f"unknown option(s) {bad} for term {name!r}; options: {sorted(fields)}")
    return cls(**options)
