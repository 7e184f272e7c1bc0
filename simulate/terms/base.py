"""The term interface: the evaluation :class:`Context` and the :class:`Term` base class.

A term is a frozen dataclass with a ``stage`` and ``__call__(ctx)``; it declares

* ``needs`` — context quantities it reads (``"P"``, ``"c"``, ``"grad_v"``, ``"sigma"``…)
  that an earlier term (or the model: :data:`MODEL_PROVIDES`) must provide;
* ``provides`` — context quantities it writes (into ``ctx.aux``); ``pass_provides`` —
  those the model's pair pass computes at its request (available from the ``body`` stage
  on, e.g. ``"grad_v"``);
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
(per-particle quantities the pair forces need: σ, R^ij) → ``pair`` (the scalar
coefficient and tensor channels of the pair force and the sums asked of the pair pass:
continuity, XSPH, ∇v) → [the model's pair pass applies the pair forces, providing
``"accel"`` and the requested sums] → ``body`` (forces per particle or per body, e.g.
gravity, a rigid body's summed force; rates from the pass's sums, e.g. the stress rate
from ∇v) → ``position`` (dx/dt).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["STAGES", "MODEL_PROVIDES", "Context", "PairPassRequest", "Term", "TERMS",
           "register", "producers", "check_num", "R_SOURCES", "check_R_from"]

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
        prov = [getattr(cls, k, ()) for k in ("provides", "pass_provides")]
        if any(isinstance(q, tuple) and quantity in q for q in prov):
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


#: Where a momentum term takes the artificial pressure/stress R_a from: the local state
#: (the algorithm, (2.8), (4.13)) or reference state fields (R frozen: the linearisation
#: with R̄ constant).
R_SOURCES = ("local", "frozen")


def check_R_from(value):
    """ValueError unless ``value`` is one of :data:`R_SOURCES`."""
    if not isinstance(value, str) or value not in R_SOURCES:
        raise ValueError(f"R_from must be one of {R_SOURCES}, got {value!r}")


# --------------------------------------------------------------------------- pair pass
@dataclass
class PairPassRequest:
    """What the terms of one evaluation ask of the model's pair pass
    (:func:`simulate.terms.pairpass.pair_pass`), which runs after the ``pair`` stage.

    Terms fill it through :meth:`Context.add_source`, :meth:`Context.request_xsph`,
    :meth:`Context.request_continuity` and :meth:`Context.add_pair_work`;
    :class:`~simulate.model.Model` reads it and hands it to the pass with the scalar and
    tensor channels (:attr:`Context.pair_coef`, :attr:`Context.pair_tensor`).

    Attributes
    ----------
    pressure, viscosity, tensor : PressureSource, ViscositySource, TensorSource or None
        The sources evaluated inside the loop (:mod:`simulate.terms.pairpass`): pressure +
        artificial pressure (2.1)–(2.9), Monaghan's viscosity, the stress form of (4.11).
    xsph : float or None
        ε_X of the XSPH velocity (4.14), which becomes the rate of x; None: no XSPH.
    xsph_mask : (K, K) bool array or None
        Kind pairs of the XSPH sum (None: every pair).
    continuity : bool
        Add the continuity rate (3.2) to the rate of rho.
    continuity_mask : (K, K) bool array or None
        Kind pairs of the continuity sum (None: every pair).
    grad_v : bool
        Sum the SPH velocity gradient (4.10) into ``aux["grad_v"]``.
    grad_v_mask : (K, K) bool array or None
        Kind pairs of the ∇v sum (None: every pair).
    works : dict
        Diagnostic name -> per-pair coefficient of a scalar-channel force whose rate of
        work the pass sums into ``aux[name]``.
    """

    #: The source slots, one of each per evaluation.
    SOURCES = ("pressure", "viscosity", "tensor")

    pressure: object = None
    viscosity: object = None
    tensor: object = None
    xsph: float | None = None
    xsph_mask: np.ndarray | None = None
    continuity: bool = False
    continuity_mask: np.ndarray | None = None
    grad_v: bool = False
    grad_v_mask: np.ndarray | None = None
    works: dict = field(default_factory=dict)

    def add_source(self, name, source):
        """Put ``source`` into slot ``name`` (ValueError for an unknown or taken slot)."""
        if name not in self.SOURCES:
            raise ValueError(f"unknown pair-pass source {name!r}; choose one of {self.SOURCES}")
        if getattr(self, name) is not None:
            raise ValueError(f"two {name!r} sources in one model: the pair pass takes one")
        setattr(self, name, source)


# --------------------------------------------------------------------------- context
@dataclass
class Context:
    """Everything one rate evaluation shares: state arrays, pair geometry, results.

    The pair geometry is ``i < j`` (sorted by i), ``W`` = W(r_ij, h_ij) and
    ``F`` = (dW/dr)/r per pair (so ∇_i W_ij = F (x_i − x_j); computed on first use, or
    by the model's pair pass when no term asked for them before it), with the periodic ``box``
    (d,) (0 along open axes) for the minimum image; ``dx``, ``r``, ``dW``, ``gW`` and
    ``h_pair`` are computed from them on first use (numpy, for terms written in numpy).
    ``ops`` is the namespace of compiled operations (:mod:`simulate.ops`; the tests
    substitute the numpy oracle).

    ``rates`` maps a state field to its time derivative; ``derived`` holds fields
    recomputed from positions (summation density, h) that replace the state's;
    ``pair_coef`` accumulates the symmetric scalar coefficient of (2.1)/(2.4), applied as
    dv_a/dt = −Σ_b m_b coef_ab ∇_a W_ab; ``pair_tensor`` (d, d, npair) the symmetric
    tensor coefficient of (4.11), applied as dv_a/dt = Σ_b m_b T_ab · ∇_a W_ab;
    ``aux`` holds the quantities terms provide (P, c, μ, ∇v, σ…); ``deferred`` maps a
    scalar diagnostic name to a function computing it, evaluated only if the solver asks
    for it (:meth:`diagnostic`), not at the predictor stages whose diagnostics are dropped.
    ``kind`` is the per-particle kind code (None: all kind 0) and ``kinds`` their names.
    ``pair_request`` is what the terms ask of the model's pair pass
    (:class:`PairPassRequest`) and ``pair_result`` what the pass returned (the dict of
    :func:`~simulate.terms.pairpass.pair_pass`; None before it ran).
    ``recorded`` is the state the solver's diagnostic row describes: ``state`` with the
    derived fields, or — for ``leapfrog1``, whose context is the corrector stage's — the
    corrected state; a potential that depends on the state alone reads it from there.
    """

    state: object
    i: np.ndarray
    j: np.ndarray
    h: np.ndarray          # per particle
    kernel: object         # PairKernel
    rho: np.ndarray        # current density (state's, or summation result)
    box: np.ndarray        # (d,) periodic lengths, 0 along open axes
    ops: object = None
    rates: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    pair_coef: np.ndarray | None = None
    pair_tensor: np.ndarray | None = None
    aux: dict = field(default_factory=dict)
    uniform_h: bool = False  # every h equal: h_ij = h[0]
    deferred: dict = field(default_factory=dict)
    kind: np.ndarray | None = None
    kinds: tuple = ("fluid",)
    recorded: object = None  # the state a diagnostic row describes (set by the solver)
    pair_request: PairPassRequest = field(default_factory=PairPassRequest)
    pair_result: dict | None = None
    _memo: dict = field(default_factory=dict, repr=False)   # see :meth:`cached`
    _W: np.ndarray | None = field(default=None, repr=False)
    _F: np.ndarray | None = field(default=None, repr=False)
    _geometry: object = field(default=None, repr=False)     # () -> (W, F, r_min)

    @property
    def W(self):
        """W(r_ij, h_ij) per pair (computed on first use if the model deferred it)."""
        if self._W is None:
            self.set_geometry(*self._geometry())
        return self._W

    @property
    def F(self):
        """(dW/dr)/r per pair (computed on first use if the model deferred it)."""
        if self._F is None:
            self.set_geometry(*self._geometry())
        return self._F

    @property
    def geometry_pending(self) -> bool:
        """True while W, F are not computed yet: the model's pair pass then computes them
        in its own loop (:func:`~simulate.terms.pairpass.pair_pass` with ``geometry``)."""
        return self._W is None

    def set_geometry(self, W, F, r_min):
        """Set W, F and ``aux["r_min"]`` (the minimum pair distance)."""
        self._W, self._F = W, F
        self.aux["r_min"] = float(r_min)

    def diagnostic(self, name, default=0.0):
        """``aux[name]``, computing (once) a :attr:`deferred` diagnostic; ``default``
        if neither holds it.  A deferred function may return a dict of several values
        (e.g. the work rates of every pair term from one pass)."""
        if name not in self.aux and name in self.deferred:
            out = self.deferred.pop(name)()
            if isinstance(out, dict):
                self.aux.update(out)
                for k in out:
                    self.deferred.pop(k, None)
            else:
                self.aux[name] = out
        return self.aux.get(name, default)

    def kind_pair_matrix(self, on):
        """K×K boolean matrix of the unordered kind pairs ``on`` (None → None)."""
        if on is None:
            return None
        K = len(self.kinds)
        M = np.zeros((K, K), np.bool_)
        for a, b in on:
            ca, cb = self.kind_code(a), self.kind_code(b)
            M[ca, cb] = M[cb, ca] = True
        return M

    def add_source(self, name, source):
        """Hand a source (``"pressure"``, ``"viscosity"``, ``"tensor"``: the classes of
        :mod:`simulate.terms.pairpass`) to the model's pair pass; one of each per model."""
        self.pair_request.add_source(name, source)

    def request_xsph(self, eps_x, mask=None):
        """Have the model's pair pass set the rate of x to the XSPH velocity (4.14), summed
        over the kind pairs of the K×K ``mask`` (None: every pair)."""
        self.pair_request.xsph = float(eps_x)
        self.pair_request.xsph_mask = mask

    def request_continuity(self, mask=None):
        """Have the model's pair pass add the continuity rate (3.2) to the rate of rho,
        summed over the kind pairs of the K×K ``mask`` (None: every pair)."""
        self.pair_request.continuity = True
        self.pair_request.continuity_mask = mask

    def request_grad_v(self, mask=None):
        """Have the model's pair pass sum the SPH velocity gradient (4.10) into
        ``aux["grad_v"]`` (N, d, d), over the kind pairs of the K×K ``mask`` (None: every
        pair); it is there for the terms of the ``body`` stage on."""
        self.pair_request.grad_v = True
        self.pair_request.grad_v_mask = mask

    def add_pair_work(self, name, coef):
        """Declare the diagnostic ``name`` = rate of work of the scalar-channel pair force
        with coefficient ``coef``, −Σ_pairs m_i m_j coef (v_i − v_j)·∇_i W_ij: the model's
        pair pass computes it (nearly free) into ``aux[name]``.  Pair-stage terms only."""
        self.pair_request.works[name] = coef

    def cached(self, key, fn):
        """``fn()``, computed once per evaluation under the hashable ``key`` (pair
        geometry in numpy form, kind masks, a term's lookup tables)."""
        if key not in self._memo:
            self._memo[key] = fn()
        return self._memo[key]

    @property
    def n(self):
        return self.state.n

    @property
    def dx(self):
        """x_i − x_j per pair, (d, npair), minimum image (computed on first use)."""
        def f():
            xt = np.ascontiguousarray(self.state.x.T)
            dx = np.take(xt, self.i, axis=1) - np.take(xt, self.j, axis=1)
            per = self.box > 0
            if np.any(per):
                L = np.where(per, self.box, 1.0)[:, None]
                dx = np.where(per[:, None], dx - L * np.round(dx / L), dx)
            return dx
        return self.cached("dx", f)

    @property
    def r(self):
        return self.cached("r", lambda: np.sqrt(np.einsum("kp,kp->p", self.dx, self.dx)))

    @property
    def gW(self):
        """∇_i W_ij per pair, (d, npair)."""
        return self.cached("gW", lambda: self.dx * self.F)

    @property
    def dW(self):
        """dW/dr per pair."""
        return self.cached("dW", lambda: self.F * self.r)

    @property
    def h_pair(self):
        """h_ij per pair: h[0] (uniform) or (h_i + h_j)/2."""
        return self.cached("h_pair", lambda: np.full(self.i.shape, self.h[0]) if self.uniform_h
                          else 0.5 * (np.take(self.h, self.i) + np.take(self.h, self.j)))

    @property
    def vij(self):
        """v_i − v_j per pair, (d, npair)."""
        def f():
            vt = np.ascontiguousarray(self.state.v.T)
            return np.take(vt, self.i, axis=1) - np.take(vt, self.j, axis=1)
        return self.cached("vij", f)

    @property
    def vij_dot_gW(self):
        """(v_i − v_j)·∇_i W_ij per pair."""
        return self.cached("vgW", lambda: np.einsum("kp,kp->p", self.vij, self.gW))

    @property
    def m_i(self):
        """m_i per pair."""
        return self.cached("m_i", lambda: np.take(self.state.m, self.i))

    @property
    def m_j(self):
        """m_j per pair."""
        return self.cached("m_j", lambda: np.take(self.state.m, self.j))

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
        def f():
            codes = [self.kind_code(k) for k in on]
            kind = np.zeros(self.n, np.int8) if self.kind is None else self.kind
            return np.isin(kind, codes)
        return self.cached(("p", tuple(on)), f)

    def pair_mask(self, on):
        """Boolean (npair,) mask of the pairs whose unordered kind pair is in ``on``
        (a sequence of (kind, kind)); None → None (every pair)."""
        if on is None:
            return None
        def f():
            M = self.kind_pair_matrix(on)
            kind = np.zeros(self.n, np.int8) if self.kind is None else self.kind
            return M[np.take(kind, self.i), np.take(kind, self.j)]
        return self.cached(("pair", tuple(tuple(p) for p in on)), f)

    def add_pair_coef(self, c, *, owned=False):
        """Add a per-pair coefficient to the scalar channel; ``owned``: the caller hands
        the array over (it may be added to in place)."""
        if self.pair_coef is None:
            self.pair_coef = c
            self._memo["coef_owned"] = owned
        elif self._memo.get("coef_owned"):
            self.pair_coef += c
        else:
            self.pair_coef = self.pair_coef + c
            self._memo["coef_owned"] = True

    def add_pair_tensor(self, T):
        """Add a symmetric (T_ab = T_ba) per-pair tensor coefficient, (d, d, npair)."""
        d, npair = self.state.dim, self.i.size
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
    pass_provides = ()          # computed by the model's pair pass at this term's request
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
