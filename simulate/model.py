"""An SPH model: kernel + particle kinds + ordered terms + smoothing-length rule +
constraints; evaluates the rates.

:meth:`Model.rates` builds the pair geometry once (neighbour search, pairs of excluded
kind pairs dropped, minimum image, W, dW/dr, ∇W), lets the smoothing rule finish, runs
the terms by stage, applies the accumulated pair forces — the symmetric scalar
coefficient of (2.1) and the symmetric tensor coefficient of (4.11) — and returns the
:class:`~simulate.terms.Context` holding rates, derived fields and diagnostics.  W and
dW/dr are computed by the pair pass itself (one loop over the pairs instead of two)
unless the smoothing rule or a term reads them before it, or ∇v comes out of the
geometry loop; then by the geometry loop, on first use.  The
term chain (every quantity a term needs provided by an earlier one) is checked when the
Model is built; the state fields terms and constraints read by :meth:`Model.check_state`
before a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import ops as compiled_ops
from .constraints import Constraint
from .kernel_eval import PairKernel
from .neighbours import DEFAULT_BACKEND, VerletList
from .smoothing import get_smoothing
from .terms import MODEL_PROVIDES, STAGES, Context, Term, producers

__all__ = ["Model", "search_radius"]


def search_radius(support, skin):
    """Radius of a :class:`Model`'s neighbour search: the kernel support κ h_max plus the
    Verlet skin ``skin`` × support (the same arithmetic as :meth:`Model.pairs`).

    A periodic box must be longer than twice this in every direction
    (:func:`~simulate.neighbours.find_pairs` rejects an ambiguous minimum image).

    Examples
    --------
    >>> round(search_radius(3.0 * 1.3, 0.05), 12)      # quintic at h/Δp = 1.3
    4.095
    """
    return support + skin * support


def _check_chain(ordered, smoothing):
    """ValueError naming the producer when a term needs what no earlier term provides."""
    available = set(MODEL_PROVIDES) | set(smoothing.provides)
    from_pass = {"accel"}                                # the pair forces, and requested sums
    applied = False
    for t in ordered:
        if t.stage in ("body", "position") and not applied:
            available |= from_pass                       # the pair pass runs here
            applied = True
        for q in t.needs:
            if q not in available:
                prod = [p for p in producers(q) if p != t.name]
                hint = (f"add a term that provides it before {t.name!r} (provided by: "
                        f"{', '.join(repr(p) for p in prod)})" if prod else
                        "no registered term provides it")
                raise ValueError(f"term {t.name!r} needs {q!r}, which no earlier term of the "
                                 f"model provides; {hint}")
        available |= set(t.provides)
        from_pass |= set(t.pass_provides)


@dataclass(frozen=True)
class Model:
    """Kernel, particle kinds, physics terms, smoothing-length rule and constraints.

    Parameters
    ----------
    kernel : str
        Kernel name (:func:`dispersion.get_kernel`).
    dim : int
    terms : tuple of Term
        Run in stage order (:data:`~simulate.terms.STAGES`), list order within a stage.
    h_factor : float or None
        Shorthand for ``smoothing="variable"`` with η = ``h_factor``: h_a = η (m_a/ρ_a)^{1/d},
        with the symmetric pair kernel W(r_ab, (h_a + h_b)/2).  None: h is the state's field.
    skin : float
        Verlet-list skin as a fraction of the kernel support κ h_max (0: search every
        evaluation); the search radius is :func:`search_radius`.
    backend : {"cells", "kdtree"}
        Neighbour search (:mod:`simulate.neighbours`).
    smoothing : str or SmoothingRule, optional
        ``"fixed"``, ``"variable"`` or a :class:`~simulate.smoothing.SmoothingRule`
        (default from ``h_factor``).
    kinds : tuple of str
        Names of the particle kinds; the state's integer field ``kind`` indexes them
        (absent: every particle is ``kinds[0]``).
    no_pairs : tuple of (str, str)
        Kind pairs that do not interact at all (e.g. ``(("wall", "wall"),)``): dropped
        from the pair list, for every term.
    constraints : tuple of Constraint
        Applied by the integrators to every new state (:mod:`simulate.constraints`).
    ops : module, optional
        The operations the model and terms call (default :mod:`simulate.ops`, compiled);
        the tests pass the numpy oracle.

    Examples
    --------
    >>> from simulate.terms import SummationDensity, Viscosity
    >>> Model(kernel="cubic_spline", dim=2, terms=(SummationDensity(), Viscosity()))
    Traceback (most recent call last):
    ...
    ValueError: term 'viscosity' needs 'c', which no earlier term of the model provides; add a term that provides it before 'viscosity' (provided by: 'eos')
    """

    kernel: str
    dim: int
    terms: tuple
    h_factor: float | None = None
    skin: float = 0.0
    backend: str = DEFAULT_BACKEND
    smoothing: object = None
    kinds: tuple = ("fluid",)
    no_pairs: tuple = ()
    constraints: tuple = ()
    ops: object = field(default=None, compare=False)
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False,
                         hash=False)

    def __post_init__(self):
        object.__setattr__(self, "terms", tuple(self.terms))
        object.__setattr__(self, "kinds", tuple(self.kinds))
        object.__setattr__(self, "no_pairs", tuple(tuple(p) for p in self.no_pairs))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        for t in self.terms:
            if not isinstance(t, Term):
                raise ValueError(f"{t!r} is not a physics term (see simulate.terms.get_term)")
            if t.stage not in STAGES:
                raise ValueError(f"term {t.name!r} has unknown stage {t.stage!r}")
        dens = [t.name for t in self.terms if t.stage == "density"]
        if len(dens) != 1:
            raise ValueError(f"a model needs exactly one density term, got {dens}")
        if self.h_factor is not None and (isinstance(self.h_factor, bool)
                                          or not np.isfinite(self.h_factor)
                                          or self.h_factor <= 0):
            raise ValueError(f"h_factor must be positive, got {self.h_factor!r}")
        rule = get_smoothing(self.smoothing, h_factor=self.h_factor)
        if self.h_factor is not None and getattr(rule, "eta", self.h_factor) != self.h_factor:
            raise ValueError(f"h_factor={self.h_factor!r} contradicts smoothing={rule!r}")
        if not np.isfinite(self.skin) or self.skin < 0:
            raise ValueError(f"skin must be >= 0, got {self.skin!r}")
        self._check_kinds()
        for c in self.constraints:
            if not isinstance(c, Constraint):
                raise ValueError(f"{c!r} is not a constraint (see simulate.constraints)")
            c.check(self)
        self._cache["smoothing"] = rule
        self._cache["ops"] = compiled_ops if self.ops is None else self.ops
        self._cache["kernel"] = PairKernel(self.kernel, dim=self.dim)
        self._cache["verlet"] = None
        self._cache["kept"] = None
        order = {s: k for k, s in enumerate(STAGES)}
        self._cache["ordered"] = sorted(self.terms, key=lambda t: order[t.stage])
        _check_chain(self._cache["ordered"], rule)
        rule.check(self)
        self._cache["solves_h"] = rule.solves(self)     # h solved with ρ (grad-h, ...)
        # W, F left to the pair pass (one loop over the pairs instead of two) unless a
        # term or the smoothing rule reads them before it (then computed on first use)
        self._cache["fuse_geometry"] = (self.ops is None
                                        and self._cache["kernel"].table is not None)

    def _check_kinds(self):
        if not self.kinds or not all(isinstance(k, str) and k for k in self.kinds) \
                or len(set(self.kinds)) != len(self.kinds):
            raise ValueError(f"kinds must be distinct non-empty names, got {self.kinds!r}")

        def known(name, where):
            if name not in self.kinds:
                raise ValueError(f"{where}: unknown particle kind {name!r}; the model's kinds "
                                 f"are {self.kinds}")

        for p in self.no_pairs:
            if len(p) != 2:
                raise ValueError(f"no_pairs entries are (kind, kind), got {p!r}")
            for k in p:
                known(k, "no_pairs")
        for t in self.terms:
            if t.on is None:
                continue
            if t.on_kind is None:
                raise ValueError(f"term {t.name!r} does not take 'on' (it acts on every "
                                 f"particle), got on={t.on!r}")
            for entry in t.on:
                if t.on_kind == "pairs":
                    if isinstance(entry, str) or len(entry) != 2:
                        raise ValueError(f"term {t.name!r}: 'on' takes kind pairs like "
                                         f"('fluid', 'wall'), got {entry!r}")
                    for k in entry:
                        known(k, f"term {t.name!r}")
                else:
                    known(entry, f"term {t.name!r}")

    @property
    def pair_kernel(self) -> PairKernel:
        return self._cache["kernel"]

    @property
    def smoothing_rule(self):
        return self._cache["smoothing"]

    @property
    def ordered_terms(self) -> tuple:
        """The terms in the order :meth:`rates` runs them (stage order, list order within
        a stage)."""
        return self._cache["ordered"]

    @property
    def potentials(self) -> tuple:
        """Names of the potential energies of the terms' forces (deferred diagnostics),
        in run order."""
        return tuple(t.potential for t in self.ordered_terms if t.potential)

    @property
    def works(self) -> dict:
        """Name of the time integral of a term's work -> name of its rate, in run order."""
        return {t.work[0]: t.work[1] for t in self.ordered_terms if t.work}

    @property
    def outputs(self) -> tuple:
        """Per-particle quantities of ``ctx.aux`` the terms save with every snapshot."""
        return tuple(q for t in self.ordered_terms for q in t.outputs)

    @property
    def neighbour_list(self):
        """The :class:`~simulate.neighbours.VerletList` of the current run (None before the
        first evaluation after :meth:`reset`): its ``searches``, ``radius``, ``n_pairs``."""
        return self._cache["verlet"]

    @property
    def continuity(self) -> bool:
        return any(t.name == "continuity_density" for t in self.terms)

    @property
    def second_order(self) -> tuple:
        """(position, velocity) field pairs the leapfrog advances like (x, v)."""
        so = self._cache.get("second_order")
        if so is None:
            out = [("x", "v")]
            for c in self.constraints:
                out.extend(p for p in c.positions if p not in out)
            so = self._cache["second_order"] = tuple(out)
        return so

    def smoothing_length(self, state):
        """Per-particle h from the smoothing rule (the state's field, or η (m/ρ)^{1/d})."""
        return self.smoothing_rule.smoothing_length(state, self)

    def check_state(self, state):
        """ValueError (before any work) if a field a term or constraint reads, or gives a
        rate to, is missing from ``state``, or its ``kind`` field is out of range."""
        for who, names in ([(f"term {t.name!r}", tuple(t.reads) + tuple(t.rates))
                            for t in self.terms]
                           + [(f"constraint {c.name!r}", tuple(c.reads))
                              for c in self.constraints]):
            for f in names:
                if f != "x" and f not in state.fields:
                    raise ValueError(f"{who} needs the state field {f!r}, which the state "
                                     f"does not have (fields: {sorted(state.fields)})")
        if "kind" in state.fields:
            k = np.asarray(state.kind)
            if k.dtype.kind not in "iu" or (k.size and (k.min() < 0 or k.max() >= len(self.kinds))):
                raise ValueError(f"state field 'kind' must hold integers 0..{len(self.kinds) - 1}"
                                 f" (kinds {self.kinds}), got values {np.unique(k)[:8].tolist()}")
        if state.dim != self.dim:
            raise ValueError(f"state is {state.dim}D, the model {self.dim}D")

    def constrain(self, state):
        """``state`` with every constraint applied (itself if there are none)."""
        for c in self.constraints:
            state = state.replace(**c.apply(state, self))
        return state

    def reset(self):
        """Forget the Verlet list (call before reusing the model on a new run)."""
        self._cache["verlet"] = None
        self._cache["kept"] = None

    def search_radius(self, h_max):
        """Neighbour-search radius at largest smoothing length ``h_max`` (support + skin)."""
        return search_radius(self.pair_kernel.radius * float(h_max), self.skin)

    def pairs(self, x, radius, box, kind=None):
        vl = self._cache["verlet"]
        if vl is None:
            # searches at radius + skin × radius = search_radius(radius, self.skin)
            vl = VerletList(skin=self.skin * radius, backend=self.backend,
                            search=self._cache["ops"].find_pairs)
            self._cache["verlet"] = vl
        i, j = vl.pairs(x, radius, box=box)
        if not self.no_pairs:
            return i, j
        kept = self._cache["kept"]
        if kept is None or kept[0] is not i:            # a new search: filter once
            K = len(self.kinds)
            drop = np.zeros((K, K), bool)
            for a, b in self.no_pairs:
                ca, cb = self.kinds.index(a), self.kinds.index(b)
                drop[ca, cb] = drop[cb, ca] = True
            k = np.zeros(x.shape[0], np.intp) if kind is None else np.asarray(kind)
            keep = ~drop[k[i], k[j]]
            kept = (i, i[keep], j[keep])
            self._cache["kept"] = kept
        return kept[1], kept[2]

    def rates(self, state) -> Context:
        """Evaluate every term at ``state``; returns the filled Context."""
        ops = self._cache["ops"]
        pk = self.pair_kernel
        h = self.smoothing_length(state)
        x = state.x
        kind = state.fields.get("kind")
        h_max, uniform = self._h_range(h)
        radius = pk.radius * h_max
        i, j = self.pairs(x, radius, state.box, kind)
        box = self._cache.get("box")
        if box is None or box[0] is not state.box:
            box = (state.box, np.zeros(self.dim) if state.box is None
                   else np.asarray(state.box, float))
            self._cache["box"] = box
        solved = None
        if self._cache["solves_h"]:                     # the rule converges h with ρ
            solved = self.smoothing_rule.solve(
                self, state, h, i, j, box[1],
                lambda hh: self.pairs(x, pk.radius * float(hh.max()), state.box, kind), ops)
            h, i, j = solved.h, solved.i, solved.j
            uniform = bool(h.min() == h.max())
        # pairs of the Verlet skin beyond the support stay: W = F = 0 there
        buffers = self._pair_buffers(i.size)
        ctx = Context(state=state, i=i, j=j, h=h, kernel=pk, rho=state.rho,
                      box=box[1], ops=ops, uniform_h=uniform, kind=kind, kinds=self.kinds)
        if self._cache["fuse_geometry"]:
            ctx._geometry = lambda: ops.pair_geometry(pk, x, box[1], i, j, h, uniform,
                                                      out=buffers)[:3]
            self._cache["pass_buffers"] = buffers
        else:
            ctx.set_geometry(*ops.pair_geometry(pk, x, box[1], i, j, h, uniform, out=buffers))
        if solved is not None:
            ctx.aux.update(solved.aux)
            ctx.aux["h_iterations"] = solved.iterations
        self.smoothing_rule.finish(ctx)
        applied = False
        for t in self._cache["ordered"]:
            if t.stage in ("body", "position") and not applied:
                self._apply_pairs(ctx)
                applied = True
            t(ctx)
        if not applied:
            self._apply_pairs(ctx)
        ctx.rates.setdefault("x", state.v)
        for p, vel in self.second_order[1:]:
            if p in state.fields and vel in ctx.rates:
                ctx.rates.setdefault(p, state.fields[vel])
        return ctx

    def _h_range(self, h):
        """(max h, every h equal) of the array ``h``, computed once per distinct array (a
        fixed h is the same array every evaluation; arrays are never changed in place)."""
        hr = self._cache.get("h_range")
        if hr is None or hr[0] is not h:
            hr = (h, float(h.max()), bool(h.min() == h.max()))
            self._cache["h_range"] = hr
        return hr[1], hr[2]

    def _apply_pairs(self, ctx):
        """The pair pass (:func:`simulate.terms.pairpass.pair_pass`) of what the terms asked
        for in ``ctx.pair_request`` (:class:`~simulate.terms.PairPassRequest`): scalar
        channel with the fluid sources, tensor channel, continuity rate, XSPH velocity
        and velocity gradient (if asked for) and the rates of work of the declared pair forces, in one loop over
        the pairs; its output is ``ctx.pair_result``."""
        ops, s, req = ctx.ops, ctx.state, ctx.pair_request
        works = req.works
        fused = ctx.geometry_pending
        buffers = self._cache.pop("pass_buffers", None)
        if fused:
            W, F = buffers or (None, None)
            extra = {"geometry": (ctx.kernel, ctx.h, ctx.uniform_h)}
        else:
            W, F, extra = ctx.W, ctx.F, {}
        out = ops.pair_pass(s.m, s.x, s.v, ctx.box, ctx.i, ctx.j, W, F, **extra,
                            coef=ctx.pair_coef, T=ctx.pair_tensor, div=req.continuity,
                            works=np.stack(list(works.values())) if works else None,
                            kind=self._kind_codes(ctx.kind), pressure=req.pressure,
                            viscosity=req.viscosity, tensor=req.tensor,
                            xsph=req.xsph, rho=ctx.rho,
                            div_mask=req.continuity_mask, xsph_mask=req.xsph_mask,
                            grad_v=req.grad_v, grad_v_mask=req.grad_v_mask)
        if fused:
            ctx.set_geometry(out["W"], out["F"], out["r_min"])
        ctx.add_rate("v", out["acc"])
        if req.continuity:
            ctx.add_rate("rho", out["drho"])
        if req.xsph is not None:
            ctx.rates["x"] = out["xsph"]
        if req.grad_v:
            ctx.aux["grad_v"] = out["grad_v"]
        for name, value in zip(works, out["works"]):
            ctx.aux[name] = float(value)
        for key in ("E_ap", "P_ap", "P_visc", "mu_max", "P_stress", "P_as"):
            if key in out:
                ctx.aux[key] = out[key]
        ctx.aux["accel"] = ctx.rates["v"]
        ctx.pair_result = out

    #: Pair arrays above this many bytes are recycled between evaluations (two sets,
    #: alternating): fresh allocations that large are mmapped and page-faulted each time
    #: (≈ 10 % of a 10⁶-particle step).  ctx.W, ctx.F stay valid until the model's
    #: next-but-one evaluation.
    RECYCLE_BYTES = 16 * 2**20

    def _pair_buffers(self, npair):
        if npair * 8 < self.RECYCLE_BYTES:
            return None
        pool = self._cache.setdefault("pair_buffers", [None, None])
        k = self._cache["pair_buffer_turn"] = 1 - self._cache.get("pair_buffer_turn", 1)
        buf = pool[k]
        if buf is None or buf[0].size != npair:
            buf = pool[k] = (np.empty(npair), np.empty(npair))
        return buf

    def _kind_codes(self, kind):
        """The state's kind field as np.intp (converted once per distinct array)."""
        if kind is None:
            return None
        kc = self._cache.get("kind")
        if kc is None or kc[0] is not kind:
            kc = (kind, np.ascontiguousarray(kind, dtype=np.intp))
            self._cache["kind"] = kc
        return kc[1]
