"""Input checks of :func:`dispersion.critical_eps` (every value, before any work)."""
from __future__ import annotations

import dataclasses
from numbers import Integral

import numpy as np

from .. import api
from ..kernels import get_kernel
from ..lattices import direction_vector, get_lattice
from ..physics import Physics, check_number, merge

_P = Physics()

__all__ = ["check_critical_args"]


def _check_names(name, value, valid):
    vals = [value] if isinstance(value, str) else list(value) if isinstance(
        value, (list, tuple, np.ndarray)) else None
    if vals is None or len(vals) == 0:
        raise ValueError(f"{name} must be a name or a non-empty list of names, got {value!r}")
    for v in vals:
        if not isinstance(v, str):
            raise ValueError(f"{name} entries must be names (str), got {v!r}")
        if v not in valid:
            raise ValueError(f"unknown {name} {v!r}; choose one of {sorted(valid)}")
    return vals, isinstance(value, str)


def _check_kernels(kernel):
    """Kernel names, :class:`~dispersion.kernels.Kernel` objects (``make_kernel``,
    ``gaussian(5)``) or sympy expressions, one or a list: the Kernel objects and whether a
    single one was given."""
    from ..kernels import Kernel
    single = not isinstance(kernel, (list, tuple, np.ndarray))
    vals = [kernel] if single else list(kernel)
    if len(vals) == 0:
        raise ValueError("kernel must be a kernel or a non-empty list of kernels, got []")
    kers = []
    for v in vals:
        if isinstance(v, (bool, np.bool_)) or v is None:
            raise ValueError(f"kernel must be a name, a Kernel or a sympy expression, got {v!r}")
        kers.append(v if isinstance(v, Kernel) else get_kernel(v))
    names = [k.name for k in kers]
    if len(set(names)) != len(names):
        raise ValueError(f"kernels must have distinct names (the 'kernel' coordinate), got "
                         f"{names}")
    return kers, single


def check_critical_args(*, physics=None, kernel=_P.kernel, lattice="square", h_over_dp=1.3,
                        rho_ratio=0.95, model="full", direction=None, k_points=64,
                        n_directions=None, refine_iters=20, growth_tol=0.0, n=_P.n,
                        gamma=_P.gamma, eps=_P.eps, eos=_P.eos,
                        positive_term=_P.positive_term, local_R=_P.local_R, xsph=_P.xsph,
                        h_mode=_P.h_mode, density=_P.density, dp_follows_h=_P.dp_follows_h,
                        dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress, stress_rule=_P.stress_rule,
                        trace_factor=_P.trace_factor, switch_slope=_P.switch_slope):
    """Validate every input of :func:`critical_eps` (cheaply, before any work; no lattice
    sum is computed).

    ``physics`` (a :class:`dispersion.Physics`) or the physics keywords, as for
    :func:`dispersion.omega2`; ``kernel`` may also be a list (a dim ``kernel``: each
    replaces the Physics' kernel).  Raises ValueError naming the offending value; returns
    the kernels (Kernel objects), lattices, models, the parameter arrays (name -> (array,
    scalar)), the scalar flags of kernel/lattice/model and the :class:`~dispersion.Physics`.

    Examples
    --------
    >>> check_critical_args(model="nope", k_points=8, n_directions=2, refine_iters=0)
    Traceback (most recent call last):
    ...
    ValueError: unknown model 'nope'; choose one of ['full', 'longitudinal', 'paper']
    """
    from .. import MODELS
    from ..lattices import LATTICES

    given = api._given(locals())
    sweep = isinstance(kernel, (list, tuple, np.ndarray))
    if sweep:
        given.pop("kernel")
    kernels, k_scalar = _check_kernels(kernel if sweep or physics is None
                                       else merge(physics, {"kernel": kernel}).kernel)
    lattices, l_scalar = _check_names("lattice", lattice, LATTICES)
    models, m_scalar = _check_names("model", model, MODELS)
    for name, v, lo in (("k_points", k_points, 2), ("n_directions", n_directions, 1),
                        ("refine_iters", refine_iters, 0)):
        if name == "n_directions" and v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, Integral) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    check_number("growth_tol", growth_tol, low=0.0)
    phys = merge(physics, given)
    if direction is not None:
        darr = np.asarray(direction, dtype=float)
        if darr.size == 0:
            raise ValueError(f"direction is empty: {direction!r}")
    # every (kernel, lattice) combination, before any work
    arrays = None
    for ker in kernels:
        for lat in lattices:
            lt = get_lattice(lat)
            if direction is not None:
                direction_vector(direction, lt.dim)
            *_, params, scalar, res = api.check_state(
                dataclasses.replace(phys, kernel=ker), lattice=lat, h_over_dp=h_over_dp,
                rho_ratio=rho_ratio)
            api.check_model(models, res)
            arrays = {name: (params[name], scalar[name])
                      for name in ("h_over_dp", "n", "rho_ratio", "gamma", "eps")}
    return kernels, lattices, models, arrays, (k_scalar, l_scalar, m_scalar), phys
