"""Time integrators of Monaghan (2000), appendix: predictor–corrector leapfrog and midpoint.

Both advance every state field that has a rate (``v``, ``rho`` under the
continuity equation, and whatever later terms add, e.g. a stress tensor);
``x`` advances with the rate ``x`` (v, or the XSPH velocity 4.14).  Each step
takes the rates at its start (``ctx0``) and makes one more evaluation.
"""
from __future__ import annotations

__all__ = ["leapfrog", "midpoint", "INTEGRATORS"]


def _integrated(ctx):
    return [k for k in ctx.rates if k != "x"]


def leapfrog(model, state, dt, ctx0):
    """Predictor–corrector leapfrog, eqs. (A4)–(A8).

    v̂ = v⁰ + Δt F⁰, r̂ = r⁰ + Δt ṙ⁰ + ½Δt² F⁰, ρ̂ = ρ⁰ + Δt D⁰; new F, D at the
    predicted state; v = v̂ + ½Δt (F − F⁰), ρ = ρ̂ + ½Δt (D − D⁰); r is not
    corrected.  For a purely mechanical problem this is the leapfrog.

    Returns the new state.
    """
    s = state
    F0 = ctx0.rates["v"]
    pred = {k: s.fields[k] + dt * ctx0.rates[k] for k in _integrated(ctx0)}
    pred["x"] = s.x + dt * ctx0.rates["x"] + 0.5 * dt * dt * F0
    sp = s.replace(t=s.t + dt, **pred)
    ctx1 = model.rates(sp)
    corr = {k: pred[k] + 0.5 * dt * (ctx1.rates[k] - ctx0.rates[k]) for k in _integrated(ctx0)}
    corr.update(ctx1.derived)
    return sp.replace(**corr)


def midpoint(model, state, dt, ctx0):
    """Midpoint predictor–corrector: y½ = y⁰ + ½Δt f(y⁰), y¹ = y⁰ + Δt f(y½).

    Returns the new state.
    """
    s = state
    keys = _integrated(ctx0) + ["x"]
    half = {k: s.fields[k] + 0.5 * dt * ctx0.rates[k] for k in keys}
    sh = s.replace(t=s.t + 0.5 * dt, **half)
    ctx1 = model.rates(sh)
    sh = sh.replace(**ctx1.derived)
    new = {k: s.fields[k] + dt * ctx1.rates[k] for k in keys}
    return sh.replace(t=s.t + dt, **new)


INTEGRATORS = {"leapfrog": leapfrog, "midpoint": midpoint}
