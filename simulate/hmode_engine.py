"""The variable-h dispersion engine, as the solver's scenes, studies and tests call it.

One adapter, :func:`hmode_engine`, is the only place that names the engine's functions
for the h modes (``fixed``, ``variable``, ``grad_h``; ``docs/variable_h.md``).  Today
they are the research prototypes of :mod:`dispersion.variable_h`; when the ``h_mode``
option of the public :func:`dispersion.dynamical_matrix`, :func:`dispersion.omega2` and
:func:`dispersion.critical_eps` lands, the switch is the one line marked below.
"""
from __future__ import annotations

__all__ = ["hmode_engine", "QUANTITIES"]

#: What the adapter gives: D(k), ω²(k) (every branch) and the critical ε of an h mode.
QUANTITIES = ("dynamical_matrix", "omega2", "critical_eps")


def _functions():
    from dispersion import variable_h as v
    # INTEGRATION POINT (one line): {q: getattr(dispersion, q) for q in QUANTITIES}
    return {"dynamical_matrix": v.dynamical_matrix_hmode, "omega2": v.omega2_hmode,
            "critical_eps": v.critical_eps_hmode}


def hmode_engine(quantity, *args, **kwargs):
    """``quantity`` of the variable-h engine with the engine's own options (``h_mode``,
    ``density``, ``dp_follows_h``, ``dp_f``, ``mass`` and every option of
    :func:`dispersion.dynamical_matrix` / :func:`dispersion.critical_eps`).

    Parameters
    ----------
    quantity : {"dynamical_matrix", "omega2", "critical_eps"}
    *args, **kwargs
        Passed to the engine (k first for ``dynamical_matrix`` and ``omega2``).

    Returns
    -------
    xarray.DataArray (D with dims ``…, i, j``; ω² with ``branch``) or xarray.Dataset
    (``eps_crit`` …).

    Examples
    --------
    The issue-10 chain (h = 1.5 m/ρ_a, ε = 0.2, ρ̄ = 0.5ρ₀) grows at k = π/2 with variable h:

    >>> import numpy as np
    >>> w2 = hmode_engine("omega2", np.pi / 2, h_mode="variable", lattice="chain",
    ...                   h_over_dp=1.5, n=4, eps=0.2, eos="linear", rho_ratio=0.5)
    >>> bool(w2.real < 0)
    True
    """
    fns = _functions()
    if quantity not in fns:
        raise ValueError(f"unknown quantity {quantity!r}; choose one of {QUANTITIES}")
    return fns[quantity](*args, **kwargs)
