"""Smoothing-length rules: the swappable piece that gives each particle its h.

A rule is asked for h before the neighbour search (:meth:`SmoothingRule.smoothing_length`)
and may add to the evaluation afterwards (:meth:`SmoothingRule.finish`, e.g. the Ω_a
correction terms of a grad-h formulation).  ``provides`` names what it adds to the
context (checked like a term's, :mod:`simulate.terms.base`).

* ``fixed`` — h is the state's field ``h`` (constant unless a term gives it a rate);
* ``variable`` — h_a = η (m_a/ρ_a)^{1/d} from the current density, with the pair
  kernel W(r_ab, (h_a + h_b)/2) (what the solver does for the 1D expansion);
  With summation density the rule solves h and ρ together in every evaluation (the
  fixed point of ρ ← Σ m W(r, h_ab), h ← η(m/ρ)^{1/d}; ``lagged=True`` keeps the old
  one-pass form, h from the previous evaluation's density, an O(dt) error);
* ``grad_h`` — h and the summation density ρ_a = Σ_b m_b W(r_ab, h_a) solved together
  per particle (Newton), Ω_a = 1 − (∂h_a/∂ρ_a) Σ_b m_b ∂W_ab/∂h_a, for the grad-h
  momentum equation of :class:`~simulate.terms.fluid.Momentum` (Springel & Hernquist
  2002; Price 2012);
* ``global`` — one h for every particle, η ⟨m/ρ⟩^{1/d} (h follows the mean expansion,
  not each particle's density).

A rule that solves h with the density (:meth:`SmoothingRule.solves`) gets
:meth:`SmoothingRule.solve` called by the model after the neighbour search, before the
pair geometry; it may search again (the ``search`` callable) when h grows, and returns
the converged h, the pairs and quantities for the context (``aux``).  Derivation and
the engine these rules are linearised by: ``docs/variable_h.md``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["SmoothingRule", "FixedH", "VariableH", "GradH", "GlobalH", "Solved",
           "HSolveError", "SMOOTHING", "get_smoothing"]


class HSolveError(RuntimeError):
    """The smoothing lengths and the density did not converge in an evaluation."""


class Solved:
    """What :meth:`SmoothingRule.solve` returns: converged ``h``, the pairs ``i``, ``j``
    (searched again if h grew) and ``aux`` quantities for the context."""

    __slots__ = ("h", "i", "j", "aux", "iterations")

    def __init__(self, h, i, j, aux=None, iterations=0):
        self.h, self.i, self.j, self.aux, self.iterations = h, i, j, aux or {}, iterations


def _check_eta(eta):
    if isinstance(eta, bool) or not isinstance(eta, (int, float, np.number)) \
            or not np.isfinite(eta) or eta <= 0:
        raise ValueError(f"h_factor must be positive, got {eta!r}")
    return float(eta)


def _check_tol(tol, max_iter):
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 < tol < 1e-3:
        raise ValueError(f"tol must be a number in (0, 1e-3), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
            or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")


#: h may outgrow the searched support by this fraction before the pairs are searched
#: again (the missed pairs then have W′ ≲ (2·1e-9)² W′_max: below round-off), and a new
#: search reaches _MARGIN further (so that round-off growth does not search every step).
_REACH, _MARGIN = 1e-9, 1e-6


def _research(search, pk, h):
    reach = float(h.max()) * (1 + _MARGIN)
    i, j = search(np.array([reach]))
    return i, j, pk.radius * reach


def _has_summation(model):
    return any(t.name == "summation_density" for t in model.terms)


class SmoothingRule:
    """Base class: ``smoothing_length(state, model) -> (N,) h``; ``finish(ctx)`` hook."""

    name = "rule"
    provides: tuple = ()

    def smoothing_length(self, state, model):  # pragma: no cover - interface
        raise NotImplementedError

    def finish(self, ctx) -> None:
        """Called after the pair geometry is built, before the terms run."""

    def check(self, model) -> None:
        """ValueError if the rule cannot be used with ``model`` (called when it is built)."""

    def solves(self, model) -> bool:
        """Whether :meth:`solve` is called in ``model``'s evaluations."""
        return False

    def solve(self, model, state, h, i, j, box, search, ops) -> Solved:  # pragma: no cover
        """Converge h (and the density) from the start value ``h``; ``search(h)`` returns
        pairs covering the support κ max h."""
        raise NotImplementedError

    def attrs(self) -> dict:
        return {"model.smoothing": self.name}


class FixedH(SmoothingRule):
    """h is the state's field (no rule).

    Examples
    --------
    >>> FixedH().name
    'fixed'
    """

    name = "fixed"

    def smoothing_length(self, state, model):
        return state.h

    def __eq__(self, other):
        return type(other) is FixedH

    def __hash__(self):
        return hash("fixed")

    def __repr__(self):
        return "FixedH()"


class VariableH(SmoothingRule):
    """h_a = η (m_a/ρ_a)^{1/d}; the rule also records h as a derived field.

    With continuity density ρ is the state's.  With summation density,
    ρ_a = m_a W(0, h_a) + Σ_b m_b W(r_ab, (h_a + h_b)/2) depends on h: the rule iterates
    ρ ← summation(h), h ← η(m/ρ)^{1/d} to the fixed point in every evaluation (from the
    state's ρ; converged when max |Δh/h| < ``tol``; the error contracts by |q(k)| ≤ 0.4
    per iteration, ``docs/variable_h.md``), so that every evaluation is the
    self-consistent pair the dispersion engine linearises, whatever dt and integrator.
    ``lagged=True`` is the one-pass form instead (h from the previous evaluation's
    density: an O(dt) error in growth rates, −1.4 % at dt = 0.02 on the variable-h chain of docs/variable_h.md).

    Parameters
    ----------
    eta : float
        η, the ratio h/Δp of the particle's own spacing (m/ρ)^{1/d}.
    lagged : bool
        One pass with h from the state's density (no iteration).
    tol, max_iter : float, int
        Convergence of the summation fixed point.

    Examples
    --------
    >>> from simulate.state import State
    >>> s = State({"x": np.zeros((2, 1)), "v": np.zeros((2, 1)), "rho": np.array([1.0, 2.0]),
    ...            "m": np.ones(2), "h": np.ones(2)})
    >>> class M:
    ...     dim = 1
    >>> VariableH(1.5).smoothing_length(s, M()).tolist()
    [1.5, 0.75]
    """

    name = "variable"
    provides = ("h",)

    def __init__(self, eta, *, lagged=False, tol=1e-14, max_iter=300):
        self.eta = _check_eta(eta)
        if not isinstance(lagged, (bool, np.bool_)):
            raise ValueError(f"lagged must be True or False, got {lagged!r}")
        _check_tol(tol, max_iter)
        self.lagged, self.tol, self.max_iter = bool(lagged), float(tol), int(max_iter)

    def smoothing_length(self, state, model):
        return self.eta * (state.m / state.rho) ** (1.0 / model.dim)

    def solves(self, model):
        return not self.lagged and _has_summation(model)

    def solve(self, model, state, h, i, j, box, search, ops):
        pk, m, x, d = model.pair_kernel, state.m, state.x, model.dim
        covered = pk.radius * float(h.max())
        change = np.inf
        for it in range(1, self.max_iter + 1):
            W, F = ops.pair_geometry(pk, x, box, i, j, h, bool(h.min() == h.max()))[:2]
            rho = ops.summation_density(m, W, pk.W0(h), i, j)
            new = self.eta * (m / rho) ** (1.0 / d)
            change = float(np.max(np.abs(new / h - 1.0)))
            h = new
            if pk.radius * float(h.max()) > covered * (1 + _REACH):   # h grew: search again
                i, j, covered = _research(search, pk, h)
            elif change < self.tol:
                return Solved(h, i, j, iterations=it)
        raise HSolveError(f"variable h with summation density: h and rho did not converge "
                          f"in {self.max_iter} iterations (last max |dh/h| = {change:.3g}, "
                          f"tol {self.tol:g})")

    def finish(self, ctx):
        ctx.derived["h"] = ctx.h

    def attrs(self):
        return {"model.smoothing": self.name, "model.h_factor": self.eta,
                "model.h_lagged": int(self.lagged)}

    def __eq__(self, other):
        return type(other) is VariableH and (other.eta, other.lagged, other.tol,
                                             other.max_iter) == (self.eta, self.lagged,
                                                                 self.tol, self.max_iter)

    def __hash__(self):
        return hash(("variable", self.eta, self.lagged))

    def __repr__(self):
        return f"VariableH({self.eta!r}" + (", lagged=True)" if self.lagged else ")")


class GradH(SmoothingRule):
    """h and the summation density solved together per particle, with the Ω_a terms.

    In every evaluation, for every particle at once: Newton on
    F(h_a) = Σ_{all b} m_b W(r_ab, h_a) − m_a (η/h_a)^d, F′ = ∂ρ_a/∂h_a + d m_a η^d/h_a^{d+1}
    (:func:`~simulate.terms.gradh.gradh_density`), from the state's h (the previous
    evaluation's, recorded as a derived field).  Steps are limited to [h/2, 2h]; where
    F′ ≤ 0 or the step leaves the bracket of signs of F seen so far, bisection (or
    doubling / halving before a bracket exists).  Converged when max |Δh/h| < ``tol``
    (quadratic: the last step's error is below round-off); if h grew past the searched
    support the pairs are searched again and Newton continues.  Then ρ_a and
    Ω_a = 1 + (h_a/(dρ_a)) Σ_{all b} m_b ∂_hW(r_ab, h_a) at the converged h go to the
    context (``rho_solved``, ``omega``): :class:`~simulate.terms.generic.SummationDensity`
    takes that ρ and :class:`~simulate.terms.fluid.Momentum` switches to the grad-h
    momentum equation.  Needs a summation density term and a kernel with a piece table.

    Parameters
    ----------
    eta : float
        η of h_a = η (m_a/ρ_a)^{1/d}.
    tol, max_iter : float, int

    Examples
    --------
    >>> GradH(1.5)
    GradH(1.5)
    """

    name = "grad_h"
    provides = ("h", "omega")

    def __init__(self, eta, *, tol=1e-12, max_iter=60):
        self.eta = _check_eta(eta)
        _check_tol(tol, max_iter)
        self.tol, self.max_iter = float(tol), int(max_iter)

    def check(self, model):
        if not _has_summation(model):
            raise ValueError("smoothing 'grad_h' solves h with the summation density: the "
                             "model needs the summation_density term (got "
                             f"{[t.name for t in model.terms if t.stage == 'density']})")
        if model.pair_kernel.table is None:
            raise ValueError(f"smoothing 'grad_h' needs a piecewise-polynomial kernel; "
                             f"{model.kernel!r} has no piece table")

    def smoothing_length(self, state, model):
        h = np.asarray(state.h, float)
        if h.shape != state.m.shape or not np.all(np.isfinite(h) & (h > 0)):
            h = self.eta * (state.m / state.rho) ** (1.0 / model.dim)
        return h

    def solves(self, model):
        return True

    def solve(self, model, state, h, i, j, box, search, ops):
        pk, m, x, d = model.pair_kernel, state.m, state.x, model.dim
        meta = m * self.eta**d
        covered = pk.radius * float(h.max())
        h = np.array(h, dtype=float)
        lo, hi = np.zeros_like(h), np.full_like(h, np.inf)
        change = np.inf
        for it in range(1, self.max_iter + 1):
            rho, drho = ops.gradh_density(pk, m, x, box, i, j, h)
            F = rho - meta / h**d
            dF = drho + d * meta / h ** (d + 1)
            lo = np.where(F < 0, np.maximum(lo, h), lo)
            hi = np.where(F > 0, np.minimum(hi, h), hi)
            with np.errstate(divide="ignore", invalid="ignore"):
                newton = np.clip(h - F / dF, 0.5 * h, 2.0 * h)
            bad = ~(dF > 0) | ~np.isfinite(newton) | (newton < lo) | (newton > hi)
            if np.any(bad):
                fallback = np.where(np.isfinite(hi) & (lo > 0), 0.5 * (lo + hi),
                                    np.where(F < 0, 2.0 * h, 0.5 * h))
                newton = np.where(bad, fallback, newton)
            new = np.where(F == 0, h, newton)
            change = float(np.max(np.abs(new / h - 1.0)))
            h = new
            if pk.radius * float(h.max()) > covered * (1 + _REACH):   # h grew: search again
                i, j, covered = _research(search, pk, h)
                lo, hi = np.zeros_like(h), np.full_like(h, np.inf)
            elif change < self.tol:
                rho, drho = ops.gradh_density(pk, m, x, box, i, j, h)
                omega = 1.0 + h / (d * rho) * drho
                return Solved(h, i, j, {"rho_solved": rho, "omega": omega}, iterations=it)
        raise HSolveError(f"grad-h: h and rho did not converge in {self.max_iter} Newton "
                          f"iterations (last max |dh/h| = {change:.3g}, tol {self.tol:g})")

    def finish(self, ctx):
        ctx.derived["h"] = ctx.h

    def attrs(self):
        return {"model.smoothing": self.name, "model.h_factor": self.eta}

    def __eq__(self, other):
        return type(other) is GradH and (other.eta, other.tol, other.max_iter) == (
            self.eta, self.tol, self.max_iter)

    def __hash__(self):
        return hash(("grad_h", self.eta))

    def __repr__(self):
        return f"GradH({self.eta!r})"


class GlobalH(SmoothingRule):
    """One h for every particle, h = η ⟨m/ρ⟩^{1/d} (the mean over particles of the state's
    m/ρ): h follows the mean expansion, not each particle's density.  On a lattice a
    mode k ≠ 0 leaves the mean unchanged to first order (δh = 0), so the dispersion is
    the fixed-h one at the current h.

    Examples
    --------
    >>> from simulate.state import State
    >>> s = State({"x": np.zeros((2, 1)), "v": np.zeros((2, 1)), "rho": np.array([1.0, 0.5]),
    ...            "m": np.ones(2), "h": np.ones(2)})
    >>> class M:
    ...     dim = 1
    >>> GlobalH(1.5).smoothing_length(s, M()).tolist()
    [2.25, 2.25]
    """

    name = "global"
    provides = ("h",)

    def __init__(self, eta):
        self.eta = _check_eta(eta)

    def smoothing_length(self, state, model):
        vol = float(np.mean(state.m / state.rho))
        return np.full(state.m.shape, self.eta * vol ** (1.0 / model.dim))

    def finish(self, ctx):
        ctx.derived["h"] = ctx.h

    def attrs(self):
        return {"model.smoothing": self.name, "model.h_factor": self.eta}

    def __eq__(self, other):
        return type(other) is GlobalH and other.eta == self.eta

    def __hash__(self):
        return hash(("global", self.eta))

    def __repr__(self):
        return f"GlobalH({self.eta!r})"


SMOOTHING = {"fixed": FixedH, "variable": VariableH, "grad_h": GradH, "global": GlobalH}


def get_smoothing(rule=None, *, h_factor=None) -> SmoothingRule:
    """A rule from a name (``fixed``; ``variable``, ``grad_h``, ``global`` need
    ``h_factor``), an instance, or None (``variable`` if ``h_factor`` is given, else
    ``fixed``).

    Examples
    --------
    >>> get_smoothing(), get_smoothing(h_factor=1.3), get_smoothing("grad_h", h_factor=2)
    (FixedH(), VariableH(1.3), GradH(2.0))
    >>> get_smoothing("adaptive")
    Traceback (most recent call last):
    ...
    ValueError: unknown smoothing rule 'adaptive'; choose one of ['fixed', 'global', 'grad_h', 'variable'] or pass a SmoothingRule
    """
    if isinstance(rule, SmoothingRule):
        return rule
    if rule is None:
        return FixedH() if h_factor is None else VariableH(h_factor)
    if rule not in SMOOTHING:
        raise ValueError(f"unknown smoothing rule {rule!r}; choose one of {sorted(SMOOTHING)} "
                         "or pass a SmoothingRule")
    if rule != "fixed":
        if h_factor is None:
            raise ValueError(f"smoothing={rule!r} needs h_factor (eta)")
        return SMOOTHING[rule](h_factor)
    return FixedH()
