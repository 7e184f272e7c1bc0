"""SPH physics terms, one module per physics family.

* :mod:`~simulate.terms.base` — the term interface (:class:`Context`, :class:`Term`,
  needs/provides, the registry);
* :mod:`~simulate.terms.pairsums` — pure pair sums, compiled (summation density,
  continuity rate, ∇v, XSPH) and the helpers every pair loop inlines;
* :mod:`~simulate.terms.generic` — terms for any material (density, body force, XSPH, ∇v);
* :mod:`~simulate.terms.pairpass` — the model's one loop over the pairs (pair forces,
  continuity, work rates; the fluid sources evaluated inside);
* :mod:`~simulate.terms.fluid` — equation of state, momentum with artificial pressure,
  viscosity;
* :mod:`~simulate.terms.elastic` — the deviatoric stress rate (4.8)–(4.10) and the
  momentum with stress and artificial stress (4.11)–(4.13) of elastic solids;
* later families (boundary, rigid) are new modules here: every module of this
  package is imported, so its ``@register``-ed terms appear in :data:`TERMS` and
  :func:`get_term` without touching this file.

A scene lists the terms it needs; :class:`~simulate.model.Model` runs them by stage
(:data:`STAGES`) after checking that every quantity a term needs is provided earlier.
See ``docs/solver_core.md``.
"""
from __future__ import annotations

import importlib
import pkgutil

from .base import (
    MODEL_PROVIDES,
    STAGES,
    TERMS,
    Context,
    PairPassRequest,
    Term,
    check_num,
    producers,
    register,
)
from .fluid import EquationOfState, Momentum, Viscosity, internal_energy
from .generic import (
    XSPH,
    BodyForce,
    ContinuityDensity,
    Damping,
    HeldForce,
    SummationDensity,
    VelocityGradient,
)
from .pairpass import PressureSource, TensorSource, ViscositySource, pair_pass
from .pairsums import continuity_rate, summation_density, velocity_gradient, xsph_velocity

for _m in pkgutil.iter_modules(__path__):
    if not _m.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_m.name}")

__all__ = ["STAGES", "MODEL_PROVIDES", "TERMS", "Context", "Term", "register", "producers",
           "check_num", "get_term", "PairPassRequest",
           "SummationDensity", "ContinuityDensity", "EquationOfState", "Momentum", "Viscosity",
           "BodyForce", "XSPH", "VelocityGradient", "Damping", "HeldForce",
           "summation_density", "continuity_rate", "velocity_gradient", "xsph_velocity",
           "internal_energy", "pair_pass", "PressureSource", "ViscositySource",
           "TensorSource"]


def get_term(name, **options) -> Term:
    """Build a term by name, e.g. ``get_term("viscosity", alpha=1.0)``.

    Examples
    --------
    >>> get_term("xsph").eps_x
    0.5
    >>> get_term("gravity")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown term 'gravity'; choose one of ['body_force', ...]
    """
    if name not in TERMS:
        raise ValueError(f"unknown term {name!r}; choose one of {sorted(TERMS)}")
    cls = TERMS[name]
    fields = set(cls.__dataclass_fields__)
    bad = sorted(set(options) - fields)
    if bad:
        raise ValueError(f"unknown option(s) {bad} for term {name!r}; options: {sorted(fields)}")
    return cls(**options)
