"""Particle state: a dict of named arrays plus time, copied on update.

Fields every scene has: ``x`` (N, d) positions, ``v`` (N, d) velocities,
``rho`` (N,) density, ``m`` (N,) mass, ``h`` (N,) smoothing length.  Physics adds
fields by name: ``kind`` (N,) integer particle kind (an index into the Model's
``kinds``, e.g. fluid = 0, wall = 1; absent: every particle is kind 0), ``S`` (N, d, d)
for a deviatoric stress, reference positions of fixed walls…  Every field whose name
starts with ``body_`` is **per body** (leading dimension the number of rigid bodies,
e.g. ``body_x`` (B, d), ``body_omega`` (B,)); every other field is per particle
(leading dimension N).  The integrators advance every field, per particle or per
body, that has a rate.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["State", "REQUIRED", "BODY_PREFIX", "is_body_field"]

REQUIRED = ("x", "v", "rho", "m", "h")
BODY_PREFIX = "body_"


def is_body_field(name) -> bool:
    """True for per-body fields (named ``body_*``).

    Examples
    --------
    >>> is_body_field("body_x"), is_body_field("body"), is_body_field("x")
    (True, False, False)
    """
    return name.startswith(BODY_PREFIX)


@dataclass(frozen=True)
class State:
    """Immutable container of particle (and rigid-body) arrays.

    Parameters
    ----------
    fields : dict of str -> ndarray
        At least ``x`` (N, d), ``v`` (N, d), ``rho``, ``m``, ``h`` (N,); any other
        per-particle field with leading dimension N, and per-body fields ``body_*``
        with a common leading dimension B.
    t : float
        Time.
    box : tuple of float or None
        Periodic box lengths (origin at 0), None for open boundaries.

    Examples
    --------
    >>> s = State({"x": np.zeros((2, 1)), "v": np.zeros((2, 1)), "rho": np.ones(2),
    ...            "m": np.ones(2), "h": np.ones(2)})
    >>> s.n, s.dim, s.n_bodies
    (2, 1, 0)
    >>> s.replace(t=1.0, rho=np.full(2, 2.0)).rho.tolist()
    [2.0, 2.0]
    >>> State({**s.fields, "S": np.zeros((3, 1, 1))})
    Traceback (most recent call last):
    ...
    ValueError: per-particle field 'S' has leading dimension 3, expected N = 2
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
        if self.box is not None and len(self.box) != x.shape[1]:
            raise ValueError(f"box {self.box!r} does not match dim {x.shape[1]}")
        self._check(self.fields)

    def _check(self, arrays):
        x = self.fields["x"]
        n = x.shape[0]
        nb = None
        # the body fields agree with each other (checked again only if one is replaced)
        for k, a in (self.fields.items() if any(map(is_body_field, arrays)) else ()):
            if is_body_field(k):
                s = np.shape(a)
                if not s:
                    raise ValueError(f"per-body field {k!r} must be an array (B, ...), got a "
                                     "scalar")
                if nb is None:
                    nb = s[0]
                elif s[0] != nb:
                    raise ValueError(f"per-body field {k!r} has leading dimension {s[0]}, "
                                     f"other body fields {nb}")
        for k in arrays:
            a = self.fields[k]
            if k == "v" and np.shape(a) != x.shape:
                raise ValueError(f"v has shape {np.shape(a)}, expected {x.shape}")
            if k in ("rho", "m", "h") and np.shape(a) != (n,):
                raise ValueError(f"{k} has shape {np.shape(a)}, expected ({n},)")
            if not is_body_field(k) and (np.ndim(a) == 0 or np.shape(a)[0] != n):
                raise ValueError(f"per-particle field {k!r} has leading dimension "
                                 f"{np.shape(a)[0] if np.ndim(a) else 'none'}, expected N = {n}")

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

    @property
    def n_bodies(self) -> int:
        """Number of rigid bodies (leading dimension of the ``body_*`` fields; 0 if none)."""
        for k, a in self.fields.items():
            if is_body_field(k):
                return int(np.shape(a)[0])
        return 0

    def replace(self, *, t=None, **arrays) -> State:
        """A new State with some fields (and/or t) replaced (only those are re-checked)."""
        f = dict(self.fields)
        f.update(arrays)
        new = object.__new__(State)
        object.__setattr__(new, "fields", f)
        object.__setattr__(new, "t", self.t if t is None else float(t))
        object.__setattr__(new, "box", self.box)
        object.__setattr__(new, "_", None)
        if arrays:
            new._check(arrays)
        return new
