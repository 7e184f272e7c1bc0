"""The physics of one SPH description, declared and checked once: :class:`Physics`.

Every choice set of the engine and the solver is declared here or beside the physics it
names, and nowhere else:

* :data:`H_MODES` — smoothing-length rules (engine: :mod:`dispersion.variable_h`; solver:
  :mod:`simulate.smoothing`);
* :data:`DENSITIES` — continuity (3.2) or summation density;
* :data:`dispersion.artificial_stress.STRESS_RULES` — the artificial-stress rules of a
  solid, a registry of the rules themselves (a new rule is one entry there);
* :data:`dispersion.eos.EOSES`, :data:`dispersion.kernels.KERNELS` — EOS and kernels.

Every rule between choices (grad-h needs the summation density, a solid needs h fixed and
has no positive-pressure term, …) is checked once, by :class:`Physics` when it is made.
Units: Δp = ρ₀ = c₀ = 1; stresses and μ in ρ₀c₀².
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .artificial_stress import STRESS_RULES
from .checks import check_choice, check_flag, check_number, check_param
from .eos import EOS, get_eos
from .kernels import KERNELS, Kernel

__all__ = ["Physics", "Resolved", "H_MODES", "DENSITIES", "STRESS_RULES", "FIELDS",
           "check_number", "merge"]

#: Smoothing-length rules: fixed h; h_a = η(m/ρ_a)^{1/d} with the pair mean h_ab
#: (``variable``); h and ρ solved together with the Ω_a terms (``grad_h``).
H_MODES = ("fixed", "variable", "grad_h")
#: Density rules: continuity (3.2) or summation.
DENSITIES = ("continuity", "summation")


def _axis(name, value, *, strict):
    """A number (kept a float) or a 1-D array of numbers (kept a tuple, a dim of the
    result), each >= 0 (> 0 if ``strict``)."""
    arr, scalar = check_param(name, value, low=0.0, strict=strict)
    return float(arr[0]) if scalar else tuple(float(v) for v in arr)


def _kernel(value):
    if isinstance(value, Kernel):
        return value
    if isinstance(value, str):
        return check_choice("kernel", value, KERNELS)
    if isinstance(value, (bool, np.bool_)) or value is None:
        raise ValueError(f"kernel must be a name, a Kernel or a sympy expression, got {value!r}")
    from .kernels import get_kernel
    return get_kernel(value)                    # a sympy expression: made (and checked) once


def _eos(value):
    """An EOS name (kept) or an :class:`~dispersion.eos.EOS`; unknown: ValueError."""
    if isinstance(value, EOS):
        return value
    get_eos(value)
    return value


def _stress(value):
    """A square symmetric array of finite numbers, kept as a tuple of rows (or None)."""
    if value is None:
        return None
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ValueError(f"stress must be a dxd array in rho0*c0^2, got {value!r}")
    if np.asarray(value).dtype == bool:
        raise ValueError(f"stress must be numbers, not bools: {value!r}")
    try:
        S = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"stress must be a dxd array in rho0*c0^2, got {value!r}") from None
    if not np.all(np.isfinite(S)):
        raise ValueError(f"stress must be finite, got {value!r}")
    if S.ndim != 2 or S.shape[0] != S.shape[1]:     # the lattice's d is checked by resolve
        return _tuples(S)
    if np.max(np.abs(S - S.T)) > 1e-14 * max(1.0, float(np.max(np.abs(S)))):
        raise ValueError(f"stress must be symmetric, got {S.tolist()!r}")
    return _tuples(S)


def _tuples(a):
    """An array as nested tuples of floats (hashable, comparable)."""
    return tuple(_tuples(v) for v in a) if np.ndim(a) else float(a)


@dataclass(frozen=True)
class Physics:
    """One description of the SPH physics: kernel, EOS, smoothing, artificial pressure or
    stress, XSPH and the material, validated when made (a one-line ValueError naming the
    value) and frozen.

    The lattice and the state it is taken about stay arguments of the calls: ``lattice``,
    ``h_over_dp``, ``rho_ratio``, ``direction``, ``mass`` (and the wavenumbers).  Of the
    physics, ``eps``, ``n`` and ``gamma`` may be 1-D arrays (kept as tuples): each gives a
    dim of that name in the result; every other field is one value.

    Parameters
    ----------
    kernel : str or Kernel
        A name of :data:`dispersion.KERNELS`, a :class:`~dispersion.Kernel`
        (``make_kernel``, ``gaussian(5)``) or a sympy expression in q.
    eos : {"tait", "linear"}
        Tait (2.2) or the linear P = c₀²(ρ − ρ₀) (4.1), :data:`dispersion.EOSES`.
    gamma : float or 1-D array
        Tait exponent γ (2.2) (unused by ``linear``).
    rho0, c0 : float
        Reference density and sound speed of the EOS; the engine's units are ρ₀ = c₀ = 1
        (and it refuses other values).
    h_mode : {"fixed", "variable", "grad_h"}
        :data:`H_MODES`: h fixed; h_a = η(m/ρ_a)^{1/d} with the pair mean h; or grad-h
        (Ω_a terms), docs/variable_h.md.
    density : {None, "continuity", "summation"}
        :data:`DENSITIES`; None: ``summation`` for the fixed-h fluid and for grad-h,
        ``continuity`` for ``variable`` and for solids (:attr:`density_rule`).
    dp_follows_h : bool
        Δp of f = W/W(Δp) (2.3) follows h (h modes only).
    dp_f : float > 0
        Δp of f at the unperturbed lattice, in lattice spacings.
    eps, n : float or 1-D array
        Artificial-pressure coefficient ε (2.8) / artificial-stress ε (4.13), and the
        exponent n of f^n (2.4), (4.11).
    positive_term : None or bool
        The 0.01 positive-pressure term (2.9) of the fluid rule; None: on for a fluid
        (a solid's rules have none: True is refused there).
    local_R : bool
        R from the local pressure (stress), as the algorithm computes it (2.8), or frozen
        at the unperturbed state.
    stress_rule : None or str
        Artificial-stress rule of a solid, :data:`dispersion.artificial_stress.STRESS_RULES`
        (None: ``component`` (4.13) as printed).  Giving one makes the physics a solid.
    switch_slope : float in [0, 1]
        Slope of the stress rule where a component (principal stress) is exactly 0.
    xsph : float >= 0
        XSPH coefficient ε_X (4.14).
    mu : float >= 0
        Shear modulus in ρ₀c₀² (0: no shear stiffness).
    stress : None or (d, d) array
        Deviatoric prestress S̄ in ρ₀c₀² (symmetric; kept as a tuple of rows).
    trace_factor : float in [0, 1]
        t_f of (4.8): 1/3 as printed, 1/2 for a strictly 2D deviator.

    The description is a **solid** (:attr:`solid`) when ``mu > 0``, ``stress`` is non-zero
    or a ``stress_rule`` is given; otherwise the fluid (2.1)–(2.9).

    Examples
    --------
    >>> p = Physics(eps=[0.1, 0.2], xsph=0.5)
    >>> p.eps, p.n, p.solid, p.density_rule          # eps an axis, n one value
    ((0.1, 0.2), 4.0, False, 'summation')
    >>> import dataclasses
    >>> dataclasses.replace(p, mu=0.22).density_rule   # a solid: continuity density
    'continuity'
    >>> Physics(h_mode="grad_h", density="continuity")
    Traceback (most recent call last):
    ...
    ValueError: h_mode='grad_h' solves h and the summation density together: it needs density='summation', got density='continuity'
    >>> Physics(stress_rule="sideways")
    Traceback (most recent call last):
    ...
    ValueError: unknown stress_rule 'sideways'; choose one of ['component', 'principal']
    """

    kernel: object = "cubic_spline"
    eos: str = "tait"
    gamma: object = 7.0
    rho0: float = 1.0
    c0: float = 1.0
    h_mode: str = "fixed"
    density: object = None
    dp_follows_h: bool = True
    dp_f: float = 1.0
    eps: object = 0.2
    n: object = 4.0
    positive_term: object = None
    local_R: bool = True
    stress_rule: object = None
    switch_slope: float = 0.0
    xsph: float = 0.0
    mu: float = 0.0
    stress: object = None
    trace_factor: float = 1 / 3

    def __post_init__(self):
        for name, value in self._normalised().items():
            object.__setattr__(self, name, value)
        # --- the rules between choices, each once -------------------------------------
        if self.h_mode == "grad_h" and self.density not in (None, "summation"):
            raise ValueError("h_mode='grad_h' solves h and the summation density together: "
                             f"it needs density='summation', got density={self.density!r}")
        if self.solid:
            if self.h_mode != "fixed":
                raise ValueError(f"h_mode={self.h_mode!r} is derived for fluids only: a solid "
                                 "(mu > 0, a stress or a stress_rule) needs h_mode='fixed'")
            if self.positive_term:
                raise ValueError("positive_term=True: the artificial-stress rules of a solid "
                                 "(4.13) have no positive-pressure term (2.9); leave it None")

    def _normalised(self):
        """Each field checked on its own and put in its canonical form (floats, tuples)."""
        return {
            "kernel": _kernel(self.kernel),
            "eos": _eos(self.eos),
            "gamma": _axis("gamma", self.gamma, strict=True),
            "rho0": check_number("rho0", self.rho0, low=0.0, strict_low=True),
            "c0": check_number("c0", self.c0, low=0.0, strict_low=True),
            "h_mode": check_choice("h_mode", self.h_mode, H_MODES),
            "density": check_choice("density", self.density, DENSITIES, allow_none=True),
            "dp_follows_h": check_flag("dp_follows_h", self.dp_follows_h),
            "dp_f": check_number("dp_f", self.dp_f, low=0.0, strict_low=True),
            "eps": _axis("eps", self.eps, strict=False),
            "n": _axis("n", self.n, strict=False),
            "positive_term": None if self.positive_term is None
            else check_flag("positive_term", self.positive_term),
            "local_R": check_flag("local_R", self.local_R),
            "stress_rule": check_choice("stress_rule", self.stress_rule, STRESS_RULES,
                                        allow_none=True),
            "switch_slope": check_number("switch_slope", self.switch_slope, low=0.0, high=1.0),
            "xsph": check_number("xsph", self.xsph, low=0.0),
            "mu": check_number("mu", self.mu, low=0.0),
            "stress": _stress(self.stress),
            "trace_factor": check_number("trace_factor", self.trace_factor, low=0.0, high=1.0),
        }

    @property
    def solid(self):
        """An elastic solid (4.6)–(4.14): μ > 0, a non-zero prestress or a stress rule."""
        return (self.mu > 0 or (self.stress is not None and bool(np.any(np.array(self.stress))))
                or self.stress_rule is not None)

    @property
    def density_rule(self):
        """The density rule used: ``density``, or its default for this physics."""
        if self.density is not None:
            return self.density
        return ("summation" if self.h_mode == "grad_h" or (self.h_mode == "fixed"
                                                            and not self.solid)
                else "continuity")

    def resolve(self, dim) -> Resolved:
        """The options of the operator of a ``dim``-D lattice (defaults filled in; the
        stress shape checked against ``dim``)."""
        if self.stress is not None and np.shape(self.stress) != (dim, dim):
            raise ValueError(f"stress must be a {dim}x{dim} array (the deviatoric prestress "
                             f"S̄ in rho0*c0^2) for a {dim}D lattice, got shape "
                             f"{np.shape(self.stress)}")
        solid = self.solid
        S = np.zeros((dim, dim)) if self.stress is None else np.array(self.stress)
        return Resolved(dim=dim, h_mode=self.h_mode, density=self.density_rule,
                        dp_follows_h=self.dp_follows_h, dp_f=self.dp_f, solid=solid,
                        mu=self.mu, stress=0.5 * (S + S.T) if self.stress is not None else S,
                        stress_rule=(self.stress_rule or "component") if solid else "",
                        trace_factor=self.trace_factor, switch_slope=self.switch_slope,
                        positive_term=(True if self.positive_term is None
                                       else self.positive_term) and not solid,
                        xsph=self.xsph)


#: The fields of :class:`Physics`, in order: the physics keywords of every entry point.
FIELDS = tuple(f.name for f in dataclasses.fields(Physics))


def merge(physics, given):
    """The :class:`Physics` of a call: ``physics`` itself, or one built from the keyword
    values ``given`` (name -> value; names of :data:`FIELDS`).  With ``physics``, a
    keyword left at its default is ignored and one that differs from both its default and
    ``physics``' value is an error (ValueError naming it)."""
    unknown = sorted(set(given) - set(FIELDS))
    if unknown:
        raise ValueError(f"unknown physics option(s) {unknown}")
    if physics is None:
        return Physics(**given)
    if not isinstance(physics, Physics):
        raise ValueError(f"physics must be a dispersion.Physics, got {physics!r}")
    base = _canonical_defaults()
    for name, value in given.items():
        v = getattr(Physics(**{name: value}), name)       # checked, in canonical form
        mine = getattr(physics, name)
        if v == getattr(base, name) or v == mine:
            continue
        raise ValueError(f"{name}={value!r} conflicts with physics.{name}={mine!r}: give the "
                         "option in the Physics or as a keyword, not both")
    return physics


def _canonical_defaults():
    global _BASE
    if _BASE is None:
        _BASE = Physics()
    return _BASE


_BASE = None


@dataclass(frozen=True)
class Resolved:
    """The options the operator models read (:meth:`Physics.resolve`): defaults filled in
    for one lattice dimension (internal)."""

    dim: int
    h_mode: str
    density: str                # "continuity" or "summation"
    dp_follows_h: bool
    dp_f: float
    solid: bool
    mu: float
    stress: np.ndarray          # (d, d) S̄ (zeros for a fluid)
    stress_rule: str            # "" for a fluid
    trace_factor: float
    switch_slope: float
    positive_term: bool
    xsph: float

    @property
    def uniform_xsph(self):
        """χ multiplies the whole D: summation density and no stress-driven terms (a
        fluid), so every term follows the positions."""
        return self.density == "summation" and not self.solid
