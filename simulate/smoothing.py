"""Smoothing-length rules: the swappable piece that gives each particle its h.

A rule is asked for h before the neighbour search (:meth:`SmoothingRule.smoothing_length`)
and may add to the evaluation afterwards (:meth:`SmoothingRule.finish`, e.g. the Ω_a
correction terms of a grad-h formulation).  ``provides`` names what it adds to the
context (checked like a term's, :mod:`simulate.terms.base`).

* ``fixed`` — h is the state's field ``h`` (constant unless a term gives it a rate);
* ``variable`` — h_a = η (m_a/ρ_a)^{1/d} from the current density, with the pair
  kernel W(r_ab, (h_a + h_b)/2) (what the solver does for the 1D expansion);
* ``grad_h`` (issue 10, a later lane) — h and the summation density solved together,
  Ω_a = 1 − (∂h_a/∂ρ_a) Σ_b m_b ∂W_ab/∂h_a: a subclass overriding both methods, with
  ``provides = ("h", "omega")``; the core needs no change for it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["SmoothingRule", "FixedH", "VariableH", "SMOOTHING", "get_smoothing"]


class SmoothingRule:
    """Base class: ``smoothing_length(state, model) -> (N,) h``; ``finish(ctx)`` hook."""

    name = "rule"
    provides: tuple = ()

    def smoothing_length(self, state, model):  # pragma: no cover - interface
        raise NotImplementedError

    def finish(self, ctx) -> None:
        """Called after the pair geometry is built, before the terms run."""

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

    Parameters
    ----------
    eta : float
        η, the ratio h/Δp of the particle's own spacing (m/ρ)^{1/d}.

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

    def __init__(self, eta):
        if isinstance(eta, bool) or not isinstance(eta, (int, float, np.number)) \
                or not np.isfinite(eta) or eta <= 0:
            raise ValueError(f"h_factor must be positive, got {eta!r}")
        self.eta = float(eta)

    def smoothing_length(self, state, model):
        return self.eta * (state.m / state.rho) ** (1.0 / model.dim)

    def finish(self, ctx):
        ctx.derived["h"] = ctx.h

    def attrs(self):
        return {"model.smoothing": self.name, "model.h_factor": self.eta}

    def __eq__(self, other):
        return type(other) is VariableH and other.eta == self.eta

    def __hash__(self):
        return hash(("variable", self.eta))

    def __repr__(self):
        return f"VariableH({self.eta!r})"


SMOOTHING = {"fixed": FixedH, "variable": VariableH}


def get_smoothing(rule=None, *, h_factor=None) -> SmoothingRule:
    """A rule from a name (``fixed``; ``variable`` needs ``h_factor``), an instance, or
    None (``variable`` if ``h_factor`` is given, else ``fixed``).

    Examples
    --------
    >>> get_smoothing(), get_smoothing(h_factor=1.3), get_smoothing("variable", h_factor=2)
    (FixedH(), VariableH(1.3), VariableH(2.0))
    >>> get_smoothing("grad_h")
    Traceback (most recent call last):
    ...
    ValueError: unknown smoothing rule 'grad_h'; choose one of ['fixed', 'variable'] or pass a SmoothingRule
    """
    if isinstance(rule, SmoothingRule):
        return rule
    if rule is None:
        return FixedH() if h_factor is None else VariableH(h_factor)
    if rule not in SMOOTHING:
        raise ValueError(f"unknown smoothing rule {rule!r}; choose one of {sorted(SMOOTHING)} "
                         "or pass a SmoothingRule")
    if rule == "variable":
        if h_factor is None:
            raise ValueError("smoothing='variable' needs h_factor (eta)")
        return VariableH(h_factor)
    return FixedH()
