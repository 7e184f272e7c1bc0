"""Equations of state, each written once as a sympy expression P(ρ).

* ``tait`` — Monaghan (2000) (2.2): P = ρ₀c₀²/γ [(ρ/ρ₀)^γ − 1].
* ``linear`` — (4.1): P = c₀²(ρ − ρ₀).
* ``polytropic`` (alias ``ideal_gas``) — P = K ρ^γ with K = (ρ₀c₀²/γ)/ρ₀^γ, i.e.
  P = ρ₀c₀²/γ (ρ/ρ₀)^γ: the Tait law without its background subtraction, so the
  pressure is positive at every density (P(ρ₀) = ρ₀c₀²/γ) and the sound speed is the
  same as Tait's, c_s² = c₀²(ρ/ρ₀)^(γ−1) (c_s = c₀ at ρ₀).  No new constant: K is fixed
  by ρ₀, c₀ and γ.  An isentropic ideal gas with adiabatic index γ (γ = 5/3 monatomic).
* ``isothermal`` — P = c₀²ρ: the ideal gas at constant temperature, c_s = c₀ at every
  density, P(ρ₀) = ρ₀c₀² > 0 (γ is ignored).

The last two are the positive-pressure states of the pairing instability (Dehnen & Aly
2012, MNRAS 425, 1068, sec. 5, where P = Kρ^γ).

From the expression come, vectorised: P, the sound speed c_s² = dP/dρ and
B = d(P/ρ²)/dρ ((3.8)–(3.11) for Tait; the paper's B, not the Tait stiffness ρ₀c₀²/γ).  Both the dispersion engine and the
solver use these functions.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

__all__ = ["EOS", "get_eos", "EOSES", "ALIASES", "rho", "rho0", "c0", "gamma"]

rho, rho0, c0, gamma = sp.symbols("rho rho0 c0 gamma", positive=True)


@dataclass(frozen=True, eq=False)
class EOS:
    """A barotropic equation of state P(ρ; ρ₀, c₀, γ) given as one sympy expression.

    Examples
    --------
    >>> tait = get_eos("tait")
    >>> float(tait.pressure(1.0, rho0=1.0, c0=1.0, gamma=7.0))
    0.0
    >>> round(float(tait.sound_speed2(0.95, gamma=7.0)), 6)      # (0.95)^6, (3.10)
    0.735092
    """

    name: str
    expr: sp.Expr
    reference: str = ""

    @functools.cached_property
    def _fns(self):
        P = self.expr
        dP = sp.diff(P, rho)
        Bx = sp.diff(P / rho**2, rho)
        args = (rho, rho0, c0, gamma)
        return tuple(sp.lambdify(args, e, "numpy") for e in (P, dP, Bx))

    def _call(self, i, r, rho0_, c0_, gamma_):
        r = np.asarray(r, dtype=float)
        out = self._fns[i](r, np.asarray(rho0_, float), np.asarray(c0_, float),
                           np.asarray(gamma_, float))
        return np.broadcast_to(out, np.broadcast_shapes(r.shape, np.shape(rho0_),
                                                        np.shape(c0_), np.shape(gamma_))) * 1.0

    def pressure(self, rho_, *, rho0=1.0, c0=1.0, gamma=7.0):
        """P(ρ)."""
        return self._call(0, rho_, rho0, c0, gamma)

    def sound_speed2(self, rho_, *, rho0=1.0, c0=1.0, gamma=7.0):
        """c_s² = dP/dρ."""
        return self._call(1, rho_, rho0, c0, gamma)

    def B(self, rho_, *, rho0=1.0, c0=1.0, gamma=7.0):
        """B = d(P/ρ²)/dρ, the coefficient of δρ in P/ρ² (the paper's symbol, (3.8)–(3.9));
        not the Tait stiffness ρ₀c₀²/γ of (2.2), which this module calls ρ₀c₀²/γ."""
        return self._call(2, rho_, rho0, c0, gamma)

    def symbolic(self, **values):
        """The expression with some parameters substituted, e.g. ``symbolic(gamma=7)``."""
        subs = {sp.Symbol(k, positive=True): sp.nsimplify(v) for k, v in values.items()}
        return self.expr.subs(subs)


EOSES = {
    "tait": EOS("tait", rho0 * c0**2 / gamma * ((rho / rho0) ** gamma - 1),
                "Monaghan 2000 (2.2)"),
    "linear": EOS("linear", c0**2 * (rho - rho0), "Monaghan 2000 (4.1)"),
    "polytropic": EOS("polytropic", rho0 * c0**2 / gamma * (rho / rho0) ** gamma,
                      "P = K rho^gamma, K = rho0 c0^2/gamma / rho0^gamma (Dehnen & Aly 2012 "
                      "sec. 5)"),
    "isothermal": EOS("isothermal", c0**2 * rho, "P = c0^2 rho (isothermal ideal gas)"),
}

#: Other names of the same expressions (one EOS object each, so results name the EOS once).
ALIASES = {"ideal_gas": "polytropic"}


def get_eos(eos) -> EOS:
    """Return an :class:`EOS` by name (``"tait"``, ``"linear"``, ``"polytropic"`` or its
    alias ``"ideal_gas"``, ``"isothermal"``) or pass one through.

    Examples
    --------
    >>> get_eos("linear").name
    'linear'
    >>> get_eos("ideal_gas").name, float(get_eos("ideal_gas").pressure(1.0, gamma=5 / 3))
    ('polytropic', 0.6)
    """
    if isinstance(eos, EOS):
        return eos
    if isinstance(eos, str) and eos in EOSES:
        return EOSES[eos]
    if isinstance(eos, str) and eos in ALIASES:
        return EOSES[ALIASES[eos]]
    raise ValueError(f"unknown equation of state {eos!r}; choose one of "
                     f"{sorted(EOSES) + sorted(ALIASES)}")
