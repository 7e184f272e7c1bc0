"""Particle state: a dict of named arrays plus time, copied on update.

Fields every scene has: ``x`` (N, d) positions, ``v`` (N, d) velocities,
``rho`` (N,) density, ``m`` (N,) mass, ``h`` (N,) smoothing length.  Later
physics adds fields by name (``S`` for a deviatoric stress (N, d, d), a rigid
body's ``omega``…); the integrators advance every field that has a rate.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["State", "REQUIRED"]

REQUIRED = ("x", "v", "rho", "m", "h")


@dataclass(frozen=True)
class State:
    """Immutable container of particle arrays.

    Parameters
    ----------
    fields : dict of str -> ndarray
        At least ``x`` (N, d), ``v`` (N, d), ``rho``, ``m``, ``h`` (N,).
    t : float
        Time.
    box : tuple of float or None
        Periodic box lengths (origin at 0), None for open boundaries.

    Examples
    --------
    >>> s = State({"x": np.zeros((2, 1)), "v": np.zeros((2, 1)), "rho": np.ones(2),
    ...            "m": np.ones(2), "h": np.ones(2)})
    >>> s.n, s.dim
    (2, 1)
    >>> s.replace(t=1.0, rho=np.full(2, 2.0)).rho.tolist()
    [2.0, 2.0]
    """

    fields: dict
    t: float = 0.0
    box: tuple | None = None
    _: dict = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        missing = [k for k in REQUIRED if k not in self.fields]
        if missing:
            raise ValueError(f"state is missing fields {missing}")
        x = np.asarray(self.fields["x"])
        if x.ndim != 2 or x.shape[1] not in (1, 2, 3):
            raise ValueError(f"x must be (N, dim) with dim 1-3, got shape {x.shape}")
        n = x.shape[0]
        for k in ("v",):
            if np.shape(self.fields[k]) != x.shape:
                raise ValueError(f"{k} has shape {np.shape(self.fields[k])}, expected {x.shape}")
        for k in ("rho", "m", "h"):
            if np.shape(self.fields[k]) != (n,):
                raise ValueError(f"{k} has shape {np.shape(self.fields[k])}, expected ({n},)")
        if self.box is not None and len(self.box) != x.shape[1]:
            raise ValueError(f"box {self.box!r} does not match dim {x.shape[1]}")

    def __getattr__(self, name):
        try:
            return self.__dict__["fields"][name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def n(self) -> int:
        return self.fields["x"].shape[0]

    @property
    def dim(self) -> int:
        return self.fields["x"].shape[1]

    def replace(self, *, t=None, **arrays) -> State:
        """A new State with some fields (and/or t) replaced."""
        f = dict(self.fields)
        f.update(arrays)
        return State(f, self.t if t is None else float(t), self.box)
