"""The term interface: the evaluation :class:`Context` and the :class:`Term` base class.

A term is a frozen dataclass with a ``stage`` and ``__call__(ctx)``; it declares

* ``needs`` — context quantities it reads (``"P"``, ``"c"``, ``"grad_v"``, ``"sigma"``…)
  that an earlier term (or the model: :data:`MODEL_PROVIDES`) must provide;
* ``provides`` — context quantities it writes (into ``ctx.aux``);
* ``reads`` — state fields it reads beyond x, v, rho, m, h (checked against the state at
  the start of a run);
* ``rates`` — state fields it gives a rate (``"v"``, ``"rho"``, ``"S"``, ``"body_v"``…);
* ``potential`` — the name of the potential energy of its forces (a deferred diagnostic,
  ``ctx.deferred[name]``), and/or ``work`` = (name of the time integral, name of the
  rate) of the work its forces do: the solver's energy budgets (:mod:`simulate.solver`);
* ``outputs`` — per-particle quantities of ``ctx.aux`` saved with every snapshot
  (``"P"`` of the EOS);
* ``on`` — the particle kinds (``on_kind = "particles"``) or unordered kind pairs
  (``on_kind = "pairs"``) it acts on; None: all (a term with ``on_kind = None`` takes no
  ``on``).

:class:`~simulate.model.Model` checks the chain when it is built: a term that needs a
quantity no earlier term provides raises ValueError naming the terms that provide it.
Stages run in the order of :data:`STAGES`: ``density`` → ``eos`` → ``field``
(per-particle quantities from pair sums: ∇v, σ, R^ij) → ``pair`` (the scalar
coefficient and tensor channels of the pair force) → [the model applies the pair forces,
providing ``"accel"``] → ``body`` (forces per particle or per body, e.g. gravity, a rigid
body's summed force) → ``position`` (dx/dt, e.g. XSPH).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["STAGES", "MODEL_PROVIDES", "Context", "Term", "TERMS", "register", "producers",
           "check_num"]

STAGES = ("density", "eos", "field", "pair", "body", "position")

#: What the model itself puts into every evaluation: pair geometry, current density and h,
#: and (after the ``pair`` stage) the pair-force acceleration ``accel``.
MODEL_PROVIDES = ("pairs", "rho", "h")

#: Registry of the package's terms, name -> class (filled by :func:`register`).
TERMS: dict = {}


def register(cls):
    """Class decorator: add a term class to :data:`TERMS` under its ``name``."""
    if cls.name in TERMS and TERMS[cls.name] is not cls:
        raise ValueError(f"two terms named {cls.name!r}: {TERMS[cls.name]} and {cls}")
    TERMS[cls.name] = cls
    return cls


def producers(quantity):
    """Names of the registered terms whose ``provides`` contains ``quantity``.

    Examples
    --------
    >>> import simulate.terms
    >>> producers("P")
    ['eos']
    """
    out = []
    for name, cls in sorted(TERMS.items()):
        prov = cls.__dict__.get("provides", getattr(cls, "provides", ()))
        if isinstance(prov, tuple) and quantity in prov:
            out.append(name)
    return out


def check_num(name, value, *, low=None, strict=False):
    """ValueError unless ``value`` is a finite real number (not a bool) >= / > ``low``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (value <= low if strict else value < low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low}, got {value!r}")


# --------------------------------------------------------------------------- context
@dataclass
class Context:
    """Everything one rate evaluation shares: state arrays, pair geometry, results.

    ``rates`` maps a state field to its time derivative; ``derived`` holds fields
    recomputed from positions (summation density, h) that replace the state's;
    ``pair_coef`` accumulates the symmetric scalar coefficient of (2.1)/(2.4), applied as
    dv_a/dt = −Σ_b m_b coef_ab ∇_a W_ab; ``pair_tensor`` (d, d, npair) the symmetric
    tensor coefficient of (4.11), applied as dv_a/dt = Σ_b m_b T_ab · ∇_a W_ab;
    ``aux`` holds the quantities terms provide (P, c, μ, ∇v, σ…); ``deferred`` maps a
    scalar diagnostic name to a function computing it, evaluated only if the solver asks
    for it (:meth:`diagnostic`), not at the predictor stages whose diagnostics are dropped.
    ``kind`` is the per-particle kind code (None: all kind 0) and ``kinds`` their names.
    ``recorded`` is the state the solver's diagnostic row describes: ``state`` with the
    derived fields, or — for ``leapfrog1``, whose context is the corrector stage's — the
    corrected state; a potential that depends on the state alone reads it from there.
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
    pair_tensor: np.ndarray | None = None
    aux: dict = field(default_factory=dict)
    uniform_h: bool = False  # every h equal: h_pair is h_pair[0] everywhere
    deferred: dict = field(default_factory=dict)
    kind: np.ndarray | None = None
    kinds: tuple = ("fluid",)
    recorded: object = None  # the state a diagnostic row describes (set by the solver)
    _masks: dict = field(default_factory=dict, repr=False)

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

    def kind_code(self, name):
        """Integer code of kind ``name``; ValueError naming the known kinds."""
        try:
            return self.kinds.index(name)
        except ValueError:
            raise ValueError(f"unknown particle kind {name!r}; this model has kinds "
                             f"{self.kinds}") from None

    def particle_mask(self, on):
        """Boolean (N,) mask of the particles whose kind is in ``on`` (None: all → None)."""
        if on is None:
            return None
        key = ("p", tuple(on))
        if key not in self._masks:
            codes = [self.kind_code(k) for k in on]
            kind = np.zeros(self.n, np.int8) if self.kind is None else self.kind
            self._masks[key] = np.isin(kind, codes)
        return self._masks[key]

    def pair_mask(self, on):
        """Boolean (npair,) mask of the pairs whose unordered kind pair is in ``on``
        (a sequence of (kind, kind)); None → None (every pair)."""
        if on is None:
            return None
        key = ("pair", tuple(tuple(p) for p in on))
        if key not in self._masks:
            K = len(self.kinds)
            M = np.zeros((K, K), bool)
            for a, b in on:
                ca, cb = self.kind_code(a), self.kind_code(b)
                M[ca, cb] = M[cb, ca] = True
            kind = np.zeros(self.n, np.int8) if self.kind is None else self.kind
            self._masks[key] = M[np.take(kind, self.i), np.take(kind, self.j)]
        return self._masks[key]

    def add_pair_coef(self, c):
        self.pair_coef = c if self.pair_coef is None else self.pair_coef + c

    def add_pair_tensor(self, T):
        """Add a symmetric (T_ab = T_ba) per-pair tensor coefficient, (d, d, npair)."""
        d, npair = self.dx.shape
        if np.shape(T) != (d, d, npair):
            raise ValueError(f"pair tensor has shape {np.shape(T)}, expected {(d, d, npair)}")
        self.pair_tensor = T if self.pair_tensor is None else self.pair_tensor + T

    def add_rate(self, name, value):
        self.rates[name] = value if name not in self.rates else self.rates[name] + value


@dataclass(frozen=True)
class Term:
    """Base of the pluggable physics terms: ``stage``, declarations and ``__call__(ctx)``.

    Subclasses are frozen dataclasses (options as fields, checked in ``__post_init__``)
    decorated with :func:`register`.
    """

    on: tuple | None = field(default=None, kw_only=True)   # kinds / kind pairs (None: all)
    stage = "pair"
    name = "term"
    needs = ()
    provides = ()
    reads = ()
    rates = ()
    potential = None
    work = None
    outputs = ()                # per-particle aux quantities saved with every snapshot
    on_kind = None              # what ``on`` selects: "pairs", "particles" or None (no ``on``)

    def __call__(self, ctx: Context) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def attrs(self) -> dict:
        """netCDF-safe description of this term and its options."""
        out = {}
        for k, v in self.__dict__.items():
            if k == "on":
                if v is not None:
                    out[f"{self.name}.on"] = ",".join(
                        "-".join(p) if isinstance(p, (tuple, list)) else str(p) for p in v)
                continue
            out[f"{self.name}.{k}"] = int(v) if isinstance(v, bool) else v
        return out
