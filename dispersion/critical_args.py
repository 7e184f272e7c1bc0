"""Input checks of :func:`dispersion.critical_eps` (every value, before any work)."""
from __future__ import annotations

from numbers import Integral

import numpy as np

from . import api
from .checks import check_param
from .kernels import get_kernel
from .lattices import direction_vector, get_lattice
from .models import check_number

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
    from .kernels import Kernel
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


def check_critical_args(*, kernel, lattice, h_over_dp, n, rho_ratio, model, direction,
                        gamma, eps, eos, positive_term, k_points, n_directions, refine_iters,
                        growth_tol=0.0, **options):
    """Validate every input of :func:`critical_eps` (cheaply, before any work).

    ``options``: the physics options of :func:`dispersion.models.physics` (``h_mode``,
    ``mu``, ``stress``, ``xsph``, …).  Raises ValueError naming the offending value;
    returns the normalised lists/arrays.

    Examples
    --------
    >>> check_critical_args(kernel="cubic_spline", lattice="square", h_over_dp=1.3, n=4,
    ...     rho_ratio=0.95, model="nope", direction=None, gamma=7.0, eps=0.2, eos="tait",
    ...     positive_term=True, k_points=8, n_directions=2, refine_iters=0)
    Traceback (most recent call last):
    ...
    ValueError: unknown model 'nope'; choose one of ['full', 'longitudinal', 'paper']
    """
    from . import MODELS
    from .lattices import LATTICES

    kernels, k_scalar = _check_kernels(kernel)
    lattices, l_scalar = _check_names("lattice", lattice, LATTICES)
    models, m_scalar = _check_names("model", model, MODELS)
    for name, v, lo in (("k_points", k_points, 2), ("n_directions", n_directions, 1),
                        ("refine_iters", refine_iters, 0)):
        if name == "n_directions" and v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, Integral) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    check_number("growth_tol", growth_tol, low=0.0)
    unknown = set(options) - set(api.PHYSICS_OPTIONS) - {"xsph"}
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)}")
    arrays = {}
    for name, val in (("h_over_dp", h_over_dp), ("n", n), ("rho_ratio", rho_ratio),
                      ("gamma", gamma), ("eps", eps)):
        arr, scalar = check_param(name, val, low=0.0, strict=name not in ("n", "eps"))
        arrays[name] = (arr, scalar)
    if direction is not None:
        darr = np.asarray(direction, dtype=float)
        if darr.size == 0:
            raise ValueError(f"direction is empty: {direction!r}")
    # validate every (kernel, lattice) combination before any work (prepare checks it all)
    for ker in kernels:
        for lat in lattices:
            lt = get_lattice(lat)
            if direction is not None:
                direction_vector(direction, lt.dim)
            st = api.prepare(1.0, kernel=ker, lattice=lat, h_over_dp=arrays["h_over_dp"][0],
                             n=arrays["n"][0], eps=arrays["eps"][0],
                             rho_ratio=arrays["rho_ratio"][0], gamma=arrays["gamma"][0],
                             eos=eos, positive_term=positive_term,
                             direction=0.0 if lt.dim < 3 else [1.0, 0.0, 0.0], **options)
            if not st.model.projected and any(m != "full" for m in models):
                raise ValueError(f"model {[m for m in models if m != 'full']} is defined for "
                                 "the fixed-h fluid only; use model='full' with "
                                 f"h_mode={st.phys.h_mode!r}"
                                 + (" and a solid" if st.phys.solid else ""))
    return kernels, lattices, models, arrays, (k_scalar, l_scalar, m_scalar)
