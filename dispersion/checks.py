"""Input checks shared by the dispersion entry points (ValueError naming the bad value).

A switch must be a bool (a string such as "no" is not), a number is never a bool.
"""
from __future__ import annotations

import numpy as np

__all__ = ["check_flag", "check_param"]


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
    arr = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else None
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
