"""Input checks shared by the dispersion entry points and the solver's scenes (ValueError
naming the bad value).

A switch must be a bool (a string such as "no" is not), a number is never a bool
(:func:`has_bool`: neither a bool scalar nor a list or array holding one).
"""
from __future__ import annotations

import os
from numbers import Real

import numpy as np

__all__ = ["MAX_BYTES", "check_choice", "check_flag", "check_number", "check_memory", "check_param", "has_bool", "max_bytes",
           "reject_bool"]

#: Default ceiling of one call's estimated working memory (bytes); the environment
#: variable ``TENSILE_MAX_BYTES`` overrides it.
MAX_BYTES = 2 * 2**30


def check_flag(name, value):
    """A switch must be a bool (or 0/1, as stored in netCDF attrs): a string such as "no"
    would otherwise count as True.

    Examples
    --------
    >>> check_flag("local_R", 1)
    True
    >>> check_flag("local_R", "no")
    Traceback (most recent call last):
    ...
    ValueError: local_R must be True or False, got 'no'
    """
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer))
                                               and value in (0, 1)):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def check_number(name, value, *, low=None, high=None, strict_low=False):
    """A finite real number (never a bool or a string) within the bounds.

    Examples
    --------
    >>> check_number("mu", 0.22, low=0.0)
    0.22
    >>> check_number("mu", True, low=0.0)
    Traceback (most recent call last):
    ...
    ValueError: mu must be a number, got True
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Real, np.number)) \
            or isinstance(value, complex):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (v <= low if strict_low else v < low):
        raise ValueError(f"{name} must be {'>' if strict_low else '>='} {low}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high}, got {value!r}")
    return v


def check_choice(name, value, options, *, allow_none=False):
    """``value`` one of ``options`` (names; a registry's keys), else a one-line ValueError."""
    if allow_none and value is None:
        return None
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; choose one of {list(options)}")
    return value


def has_bool(value):
    """Whether ``value`` is a bool or a sequence/array holding one (where a number is meant).

    Examples
    --------
    >>> has_bool(True), has_bool([1.0, True]), has_bool(np.array([0, 1])), has_bool(1.3)
    (True, True, False, False)
    """
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype == bool or (value.dtype == object
                                       and any(has_bool(v) for v in value.ravel()))
    if isinstance(value, (list, tuple)):
        return any(has_bool(v) for v in value)
    dtype = getattr(value, "dtype", None)                  # xarray / pandas objects
    return dtype is not None and np.dtype(dtype) == bool


def reject_bool(name, value):
    """ValueError naming ``name`` if ``value`` is (or holds) a bool where a number is meant:
    ``h_over_dp=True`` would otherwise be read as 1.0.

    Examples
    --------
    >>> reject_bool("h_over_dp", True)
    Traceback (most recent call last):
    ...
    ValueError: h_over_dp must be a number, not a bool: got True
    """
    if has_bool(value):
        raise ValueError(f"{name} must be a number, not a bool: got {value!r}")


def check_param(name, value, *, low=None, strict=True):
    """A number or 1-D array of finite numbers (> low, or >= low if not ``strict``).

    Returns the values as a 1-D array and whether the input was a scalar.

    Examples
    --------
    >>> check_param("h_over_dp", 1.3, low=0.0)
    (array([1.3]), True)
    >>> check_param("eps", [-0.1], low=0.0, strict=False)
    Traceback (most recent call last):
    ...
    ValueError: eps must be >= 0.0, got -0.1
    """
    reject_bool(name, value)
    try:
        arr = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim > 1:
        raise ValueError(f"{name} must be a number or a 1-D array of numbers, got {value!r}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None:
        bad = arr <= low if strict else arr < low
        if np.any(bad):
            op = ">" if strict else ">="
            raise ValueError(f"{name} must be {op} {low}, got {float(arr[bad][0])!r}")
    return np.atleast_1d(arr), arr.ndim == 0


def max_bytes():
    """The memory ceiling: ``TENSILE_MAX_BYTES`` if set (a number of bytes), else
    :data:`MAX_BYTES`."""
    env = os.environ.get("TENSILE_MAX_BYTES", "").strip()
    if not env:
        return MAX_BYTES
    try:
        return float(env)
    except ValueError:
        raise ValueError(f"TENSILE_MAX_BYTES must be a number of bytes, got {env!r}") from None


def check_memory(nbytes, what, hint=""):
    """ValueError before allocating if the estimated ``nbytes`` exceed :func:`max_bytes`,
    with the estimate, what needs it and how to lower it.

    Examples
    --------
    >>> check_memory(1e3, "a small table")
    >>> check_memory(5e13, "the lattice sums", "lower h_over_dp")
    Traceback (most recent call last):
    ...
    ValueError: the lattice sums would need about 45.5 TiB (limit 2 GiB, TENSILE_MAX_BYTES): lower h_over_dp
    """
    limit = max_bytes()
    if nbytes > limit:
        raise ValueError(f"{what} would need about {_size(nbytes)} (limit {_size(limit)}, "
                         f"TENSILE_MAX_BYTES)" + (f": {hint}" if hint else ""))


def _size(n):
    for unit, f in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("kiB", 2**10)):
        if n >= f:
            v = n / f
            return f"{v:.3g} {unit}" if v != int(v) else f"{int(v)} {unit}"
    return f"{int(n)} B"
