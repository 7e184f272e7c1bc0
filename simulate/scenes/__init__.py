"""The scenes: one module each with a frozen ``Params`` and ``build(params)``.

``build`` returns a :class:`Built`: the initial :class:`~simulate.state.State`,
the :class:`~simulate.model.Model` (kernel + the terms the scene needs) and
how to run it.  :func:`make_params` layers defaults → ``Params`` →
overrides and rejects unknown keys.
"""
from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field

__all__ = ["SCENES", "Built", "get_scene", "make_params", "param", "check_positive",
           "check_choice", "check_nonneg", "check_optional_positive"]

SCENES = ("lattice_mode", "disk", "expansion_1d")


def param(default, help, *, type=None):
    """A Params field with its help text (units, meaning) for the command line.

    ``type`` is the command-line type of an optional field whose default is None.
    """
    meta = {"help": help}
    if type is not None:
        meta["type"] = type
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Built:
    """What a scene's ``build`` returns.

    ``run`` holds the integrate() options (integrator, dt, steps / t_end,
    snapshot_times, cfl…); ``diagnostics`` is ``f(state, ctx) -> dict`` of
    per-step scalars; ``finish`` is ``f(dataset) -> dataset`` (fits, attrs).
    """

    state: object
    model: object
    run: dict
    diagnostics: object = None
    finish: object = None
    attrs: dict = field(default_factory=dict)


def get_scene(name):
    """The scene module by name.

    Examples
    --------
    >>> get_scene("disk").__name__
    'simulate.scenes.disk'
    >>> get_scene("box")
    Traceback (most recent call last):
    ...
    ValueError: unknown scene 'box'; choose one of ('lattice_mode', 'disk', 'expansion_1d')
    """
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; choose one of {SCENES}")
    return importlib.import_module(f"{__name__}.{name}")


def make_params(scene, **overrides):
    """``Params`` of a scene with overrides; unknown keys raise ValueError."""
    mod = get_scene(scene) if isinstance(scene, str) else scene
    names = {f.name for f in dataclasses.fields(mod.Params)}
    bad = sorted(set(overrides) - names)
    if bad:
        raise ValueError(f"unknown parameter(s) {bad} for scene {mod.__name__.split('.')[-1]!r}; "
                         f"known: {sorted(names)}")
    return dataclasses.replace(mod.Params(), **overrides)


def check_positive(p, *names):
    for n in names:
        v = getattr(p, n)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or v != v \
                or v == float("inf"):
            raise ValueError(f"{n} must be a positive finite number, got {v!r}")


def check_nonneg(p, *names):
    for n in names:
        v = getattr(p, n)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0 \
                or v == float("inf"):
            raise ValueError(f"{n} must be a finite number >= 0, got {v!r}")


def check_optional_positive(p, *names):
    """None, or a positive finite number."""
    check_positive(p, *[n for n in names if getattr(p, n) is not None])


def check_choice(p, name, choices):
    v = getattr(p, name)
    if v not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {v!r}")
