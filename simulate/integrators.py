"""Time integrators of Monaghan (2000), appendix: predictor–corrector leapfrog and midpoint.

All advance every state field that has a rate (``v``, ``rho`` under the
continuity equation, and whatever later terms add, e.g. a stress tensor or a rigid
body's ``body_v``); the position fields of ``model.second_order`` (``x`` with rate
``x`` = v or the XSPH velocity (4.14), and e.g. ``body_x``/``body_theta`` of a rigid
body) are advanced like r in (A4)–(A8).  After the predictor and after the corrector the
model's constraints are applied (:meth:`~simulate.model.Model.constrain`: fixed walls,
rigid-body particles placed from the body state), so every rate is evaluated on a
constrained state.  Each step takes the rates at its start (``ctx0``) and makes one more
evaluation; a step returns ``(new_state, ctx)`` where ``ctx`` is None (the solver
evaluates the rates of the new state: two evaluations per step) or, for ``leapfrog1``,
the corrector-stage rates reused as the next step's F⁰, D⁰ (one evaluation per step).
``leapfrog1`` is exact leapfrog where the rates depend on positions only (summation
density, no viscosity: the lattice mode); otherwise F⁰ lags the velocity/density
correction by O(Δt) in those terms.
"""
from __future__ import annotations

import numpy as np

from .parallel import jit

__all__ = ["leapfrog", "leapfrog1", "midpoint", "INTEGRATORS", "axpy"]


@jit
def _axpy(y, a, x, out):
    for k in range(y.size):
        out[k] = y[k] + a * x[k]
    return out


@jit
def _axpy2(y, a, x, b, z, out):
    for k in range(y.size):
        out[k] = y[k] + a * x[k] + b * z[k]
    return out


@jit
def _add_diff(y, a, x, z, out):
    for k in range(y.size):
        out[k] = y[k] + a * (x[k] - z[k])
    return out


#: Fewest elements for the compiled update: below, numpy's temporaries cost less than the
#: compiled call (its dispatch and checks, ~5 µs); above, they cost more (at 10⁶
#: particles they are memory traffic).
MIN_COMPILED = 2**14


def _flat(arrays):
    """The arrays as flat views if all are C-contiguous float64 arrays of one shape with
    at least :data:`MIN_COMPILED` elements, else None (then numpy does the update)."""
    shape = arrays[0].shape
    if arrays[0].size < MIN_COMPILED:
        return None
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype.char != "d" or a.shape != shape \
                or not a.flags.c_contiguous:
            return None
    return [a.reshape(-1) for a in arrays]


def axpy(y, a, x, b=None, z=None, *, diff=False):
    """One compiled pass for the integrators' updates, with numpy's operations in
    numpy's order (so the same values): ``y + a x`` (``b`` None), ``y + a x + b z``, or
    with ``diff`` ``y + a (x − z)``; a numpy expression where the arrays are small
    (:data:`MIN_COMPILED`) or not contiguous float64 arrays of one shape.

    Examples
    --------
    >>> y, x, z = np.ones(3), np.arange(3.0), np.full(3, 2.0)      # (numpy: small)
    >>> axpy(y, 0.5, x).tolist(), axpy(y, 0.5, x, 2.0, z).tolist()
    ([1.0, 1.5, 2.0], [5.0, 5.5, 6.0])
    >>> axpy(y, 0.5, x, z=z, diff=True).tolist()
    [0.0, 0.5, 1.0]
    """
    flat = _flat((y, x) if b is None and not diff else (y, x, z))
    if flat is None:
        if diff:
            return y + a * (x - z)
        return y + a * x if b is None else y + a * x + b * z
    out = np.empty(y.shape)
    o = out.reshape(-1)
    if diff:
        _add_diff(flat[0], float(a), flat[1], flat[2], o)
    elif b is None:
        _axpy(flat[0], float(a), flat[1], o)
    else:
        _axpy2(flat[0], float(a), flat[1], float(b), flat[2], o)
    return out


def _split(model, ctx):
    """(first-order fields, [(position, velocity)]) among the fields with a rate."""
    pairs = [(p, v) for p, v in model.second_order if p in ctx.rates]
    pos = {p for p, _ in pairs}
    return [k for k in ctx.rates if k not in pos], pairs


def leapfrog(model, state, dt, ctx0):
    """Predictor–corrector leapfrog, (A4)–(A8).

    v̂ = v⁰ + Δt F⁰, r̂ = r⁰ + Δt ṙ⁰ + ½Δt² F⁰, ρ̂ = ρ⁰ + Δt D⁰; new F, D at the
    predicted state; v = v̂ + ½Δt (F − F⁰), ρ = ρ̂ + ½Δt (D − D⁰); r is not
    corrected.  For a purely mechanical problem this is the leapfrog.

    Returns the new state.
    """
    sp, pred, corr, _ = _predict_correct(model, state, dt, ctx0)
    return model.constrain(sp.replace(**corr)), None


def _predict_correct(model, state, dt, ctx0):
    """The (A4)–(A8) predictor and corrector shared by both leapfrog forms:
    returns the (constrained) predicted state, the predicted and corrected fields and the
    rates at the predicted state."""
    s = state
    first, pairs = _split(model, ctx0)
    pred = {k: axpy(s.fields[k], dt, ctx0.rates[k]) for k in first}
    for p, v in pairs:
        pred[p] = axpy(s.fields[p], dt, ctx0.rates[p], 0.5 * dt * dt, ctx0.rates[v])
    sp = model.constrain(s.replace(t=s.t + dt, **pred))
    ctx1 = model.rates(sp)
    corr = {k: axpy(pred[k], 0.5 * dt, ctx1.rates[k], z=ctx0.rates[k], diff=True)
            for k in first}
    corr.update(ctx1.derived)
    return sp, pred, corr, ctx1


def leapfrog1(model, state, dt, ctx0):
    """:func:`leapfrog` whose corrector-stage rates (at r̂, v̂, ρ̂; r̂ is the final
    position) are reused as F⁰, D⁰ of the next step: one evaluation per step."""
    sp, pred, corr, ctx1 = _predict_correct(model, state, dt, ctx0)
    # the position rate must use the corrected velocity (exact for dx/dt = v; XSPH's
    # smoothing of the correction is neglected)
    for p, v in _split(model, ctx1)[1]:
        if v in corr:
            ctx1.rates[p] = axpy(ctx1.rates[p], 1.0, corr[v], z=pred[v], diff=True)
    return model.constrain(sp.replace(**corr)), ctx1


def midpoint(model, state, dt, ctx0):
    """Midpoint predictor–corrector: y½ = y⁰ + ½Δt f(y⁰), y¹ = y⁰ + Δt f(y½).

    Returns the new state.
    """
    s = state
    first, pairs = _split(model, ctx0)
    keys = first + [p for p, _ in pairs]
    half = {k: axpy(s.fields[k], 0.5 * dt, ctx0.rates[k]) for k in keys}
    sh = model.constrain(s.replace(t=s.t + 0.5 * dt, **half))
    ctx1 = model.rates(sh)
    sh = sh.replace(**ctx1.derived)
    new = {k: axpy(s.fields[k], dt, ctx1.rates[k]) for k in keys}
    return model.constrain(sh.replace(t=s.t + dt, **new)), None


INTEGRATORS = {"leapfrog": leapfrog, "leapfrog1": leapfrog1, "midpoint": midpoint}
