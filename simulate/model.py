"""An SPH model: kernel + ordered terms + smoothing-length rule; evaluates the rates.

:meth:`Model.rates` builds the pair geometry once (neighbour search, minimum
image, W, dW/dr, ∇W), runs the terms by stage, applies the accumulated
symmetric pair coefficient as the force of (2.1), and returns the
:class:`~simulate.terms.Context` holding rates, derived fields and diagnostics.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kernel_eval import PairKernel
from .neighbours import VerletList
from .terms import STAGES, Context, Term, pair_acceleration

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


@dataclass(frozen=True)
class Model:
    """Kernel, physics terms and the smoothing-length rule of a scene.

    Parameters
    ----------
    kernel : str
        Kernel name (:func:`dispersion.get_kernel`).
    dim : int
    terms : tuple of Term
        Run in stage order (``density``, ``eos``, ``pair``, ``body``, ``position``),
        list order within a stage.
    h_factor : float or None
        None: h is the state's field (fixed).  A number η: h_a = η (m_a/ρ_a)^{1/d}
        (variable h), with the symmetric pair kernel W(r_ab, (h_a + h_b)/2).
    skin : float
        Verlet-list skin as a fraction of the kernel support κ h_max (0: search every
        evaluation); the search radius is :func:`search_radius`.
    backend : {"kdtree", "cells"}
    """

    kernel: str
    dim: int
    terms: tuple
    h_factor: float | None = None
    skin: float = 0.0
    backend: str = "kdtree"
    _cache: dict = field(default_factory=dict, repr=False, compare=False, hash=False)

    def __post_init__(self):
        object.__setattr__(self, "terms", tuple(self.terms))
        for t in self.terms:
            if not isinstance(t, Term):
                raise ValueError(f"{t!r} is not a physics term (see simulate.terms.get_term)")
            if t.stage not in STAGES:
                raise ValueError(f"term {t.name!r} has unknown stage {t.stage!r}")
        dens = [t.name for t in self.terms if t.stage == "density"]
        if len(dens) != 1:
            raise ValueError(f"a model needs exactly one density term, got {dens}")
        if self.h_factor is not None and (not np.isfinite(self.h_factor) or self.h_factor <= 0):
            raise ValueError(f"h_factor must be positive, got {self.h_factor!r}")
        if not np.isfinite(self.skin) or self.skin < 0:
            raise ValueError(f"skin must be >= 0, got {self.skin!r}")
        self._cache["kernel"] = PairKernel(self.kernel, dim=self.dim)
        self._cache["verlet"] = None
        order = {s: k for k, s in enumerate(STAGES)}
        self._cache["ordered"] = sorted(self.terms, key=lambda t: order[t.stage])

    @property
    def pair_kernel(self) -> PairKernel:
        return self._cache["kernel"]

    @property
    def continuity(self) -> bool:
        return any(t.name == "continuity_density" for t in self.terms)

    def smoothing_length(self, state):
        """Per-particle h: the state's field, or η (m/ρ)^{1/d} for variable h."""
        if self.h_factor is None:
            return state.h
        return self.h_factor * (state.m / state.rho) ** (1.0 / self.dim)

    def reset(self):
        """Forget the Verlet list (call before reusing the model on a new run)."""
        self._cache["verlet"] = None

    def search_radius(self, h_max):
        """Neighbour-search radius at largest smoothing length ``h_max`` (support + skin)."""
        return search_radius(self.pair_kernel.radius * float(h_max), self.skin)

    def pairs(self, x, radius, box):
        vl = self._cache["verlet"]
        if vl is None:
            # searches at radius + skin × radius = search_radius(radius, self.skin)
            vl = VerletList(skin=self.skin * radius, backend=self.backend)
            self._cache["verlet"] = vl
        return vl.pairs(x, radius, box=box)

    def rates(self, state) -> Context:
        """Evaluate every term at ``state``; returns the filled Context."""
        pk = self.pair_kernel
        h = self.smoothing_length(state)
        x = state.x
        uniform = bool(h.min() == h.max())
        radius = pk.radius * float(h.max())
        i, j = self.pairs(x, radius, state.box)
        xt = np.ascontiguousarray(x.T)                  # (d, N): contiguous gathers
        dx = np.take(xt, i, axis=1) - np.take(xt, j, axis=1)     # np.take: ~10x fancy idx
        if state.box is not None:
            box = np.asarray(state.box, float)[:, None]
            dx -= box * np.round(dx / box)
        r2 = np.einsum("kp,kp->p", dx, dx)
        # pairs of the Verlet skin beyond the support stay: W = dW = 0 there
        hp = np.full(i.shape, h[0]) if uniform else 0.5 * (np.take(h, i) + np.take(h, j))
        r = np.sqrt(r2)
        W, dW = pk(r, h[0] if uniform else hp)
        with np.errstate(invalid="ignore", divide="ignore"):
            gW = dx * np.where(r > 0, dW / r, 0.0)
        ctx = Context(state=state, i=i, j=j, dx=dx, r=r, W=W, dW=dW, gW=gW, h=h, h_pair=hp,
                      kernel=pk, rho=state.rho, uniform_h=uniform)
        ctx.aux["r_min"] = float(np.min(r, initial=np.inf))
        m = state.m
        if m.size and m.min() == m.max():
            # equal masses: the scalar gives the same products as the gathered array
            ctx.aux["m_i"] = ctx.aux["m_j"] = m[0]
        applied = False
        for t in self._cache["ordered"]:
            if t.stage in ("body", "position") and not applied:
                self._apply_pairs(ctx)
                applied = True
            t(ctx)
        if not applied:
            self._apply_pairs(ctx)
        ctx.rates.setdefault("x", state.v)
        if self.h_factor is not None:
            ctx.derived["h"] = h
        return ctx

    @staticmethod
    def _apply_pairs(ctx):
        if ctx.pair_coef is not None:
            ctx.add_rate("v", pair_acceleration(ctx.state.m, ctx.pair_coef, ctx.gW, ctx.i, ctx.j,
                                                m_i=ctx.m_i, m_j=ctx.m_j))
        else:
            ctx.add_rate("v", np.zeros_like(ctx.state.v))
