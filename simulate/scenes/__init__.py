"""The scenes: one module each with a frozen ``Params``, ``build(params)`` and ``SMOKE``.

Scenes are found by discovery: every module of this package whose name does not start
with ``_`` is a scene (:data:`SCENES`), so a new scene is one new file.  ``build``
returns a :class:`Built`: the initial :class:`~simulate.state.State`, the
:class:`~simulate.model.Model` (kernel + the groups and terms the scene needs) and how to
run it.  ``SMOKE`` is a tuple of tiny parameter sets (a second or less each) that one
test runs for every scene.  :func:`make_params` layers defaults → ``Params`` →
overrides, rejects unknown keys and checks every shared field (:data:`SHARED`).

Fields that several scenes have (``eps``, ``n``, ``kernel``, ``integrator``, ``dt``,
``cfl``, ``seed`` …) are declared once, in :data:`SHARED` (help text and check), and
used in a scene's ``Params`` as ``eps: float = shared("eps", 0.2)`` (the default is the
scene's).  The physics fields take their choices from the one declaration of each
(:data:`dispersion.H_MODES`, :data:`dispersion.DENSITIES`,
:data:`dispersion.STRESS_RULES`), and the rules between them are checked by
:class:`dispersion.Physics` (:func:`check_physics`).  :func:`check_shared` and a scene's
``validate`` run once per Params value (:func:`checked_once`): :func:`make_params`,
:func:`simulate.run` and ``build`` share the one check.
"""
from __future__ import annotations

import dataclasses
import functools
import importlib
import numbers
import pkgutil
import weakref
from dataclasses import dataclass, field

import numpy as np

from dispersion.artificial_stress import STRESS_RULES
from dispersion.checks import check_flag, reject_bool
from dispersion.physics import DENSITIES, H_MODES, Physics

__all__ = ["SCENES", "SHARED", "Built", "get_scene", "make_params", "param", "preset", "shared",
           "check_shared", "check_physics", "prestress", "scene_physics", "checked_once", "check_types", "check_positive", "check_choice", "check_nonneg",
           "check_optional_positive", "check_positive_int", "check_h_over_dp",
           "check_run_size"]


def _discover():
    return tuple(sorted(m.name for m in pkgutil.iter_modules(__path__)
                        if not m.name.startswith("_")))


#: Names of the scene modules of this package, found by discovery.
SCENES = _discover()

INTEGRATOR_HELP = ("leapfrog (A4-A8), leapfrog1 (same, rates reused: 1 evaluation/step) "
                   "or midpoint")

#: The Params fields several scenes share: name -> (help, check).  A check is
#: "positive", "nonneg", "posint", "int", "bool", "kernel", "unit" (a number in [0, 1])
#: or a tuple of choices.
SHARED = {
    "eps": ("artificial-pressure coefficient epsilon (2.8)", "nonneg"),
    "n": ("artificial-pressure exponent n (2.4)", "nonneg"),
    "positive_term": ("0.01 positive-pressure term (2.9)", "bool"),
    "kernel": ("kernel name (dispersion.get_kernel)", "kernel"),
    "h_over_dp": ("smoothing length h/dp", "positive"),
    "rho0": ("reference density rho0", "positive"),
    "c0": ("sound speed c0 at rho0 (length/time)", "positive"),
    "gamma": ("Tait exponent gamma (2.2)", "positive"),
    "alpha": ("viscosity alpha", "nonneg"),
    "beta": ("viscosity beta", "nonneg"),
    "density": ("continuity (3.2) or summation density", DENSITIES),
    "xsph": ("XSPH coefficient (4.14); 0 = off", "nonneg"),
    "rho_ratio": ("lattice density rho_bar/rho0", "positive"),
    "local_R": ("R from the local pressure (stress), as the algorithm, or frozen", "bool"),
    "h_mode": ("fixed, variable (h_a = eta (m/rho_a)^(1/d), pair mean h) or grad_h (h, "
               "summation rho solved together, Omega terms)", H_MODES),
    "dp_follows_h": ("dp of f = W/W(dp) follows h (h modes; else the lattice spacing)",
                     "bool"),
    "mu": ("shear modulus mu (rho0 c0^2)", "nonneg"),
    "trace_factor": ("t_f of (4.8): 1/3 plane strain, 1/2 strictly 2D", "unit"),
    "stress_rule": ("artificial-stress rule: component (4.13) or principal",
                    tuple(STRESS_RULES)),
    "switch_slope": ("slope of the stress rule where a stress component (principal stress) "
                     "is exactly 0", "unit"),
    "integrator": (INTEGRATOR_HELP, ("leapfrog", "leapfrog1", "midpoint")),
    "dt": ("fixed time step (time); 0 = CFL step", "nonneg"),
    "cfl": ("Courant number of the CFL step (dt = 0)", "positive"),
    "steps": ("number of steps", "posint"),
    "t_end": ("end time (time)", "positive"),
    "snapshots": ("number of snapshot intervals", "posint"),
    "seed": ("random displacement amplitude (units of dp)", "nonneg"),
    "rng_seed": ("random seed of the displacement", "int"),
    "skin": ("Verlet skin (units of the search radius)", "nonneg"),
}


def param(default, help, *, type=None, choices=None):
    """A Params field with its help text (units, meaning) for the command line.

    ``type`` is the command-line type of an optional field whose default is None;
    ``choices`` the scene's own choice set of a field named in :data:`SHARED` (checked by
    :func:`check_shared` instead of the shared one).
    """
    meta = {"help": help}
    if type is not None:
        meta["type"] = type
    if choices is not None:
        meta["choices"] = tuple(choices)
    return field(default=default, metadata=meta)


def shared(name, default, help=None, *, type=None):
    """A Params field declared in :data:`SHARED` (its help text and check), with this
    scene's ``default`` (and optionally a more specific ``help``).

    Examples
    --------
    >>> f = shared("eps", 0.2)
    >>> f.default, f.metadata["help"]
    (0.2, 'artificial-pressure coefficient epsilon (2.8)')
    """
    if name not in SHARED:
        raise ValueError(f"{name!r} is not a shared field; shared: {sorted(SHARED)}")
    meta = {"help": help or SHARED[name][0], "shared": name}
    if type is not None:                # the command-line type of a field unset by default
        meta["type"] = type
    return field(default=default, metadata=meta)


def preset(params, **defaults):
    """``params`` (a scene's Params class) with other defaults: a named use of one scene
    (e.g. ``elastic_lattice_mode``, the lattice mode of the rings' solid), with the same
    fields, help texts and checks — nothing is declared twice.

    Examples
    --------
    >>> from simulate.scenes.lattice_mode import Params
    >>> Solid = preset(Params, mu=0.22)
    >>> Solid().mu, Solid(mu=0.1).mu, issubclass(Solid, Params)
    (0.22, 0.1, True)
    """
    names = {f.name for f in dataclasses.fields(params)}
    unknown = sorted(set(defaults) - names)
    if unknown:
        raise ValueError(f"preset: {params.__module__}.Params has no field(s) {unknown}")
    spec = [(f.name, f.type, field(default=defaults.get(f.name, f.default),
                                   metadata=f.metadata))
            for f in dataclasses.fields(params)]
    cls = dataclasses.make_dataclass("Params", spec, bases=(params,), frozen=True)
    cls.__doc__ = params.__doc__
    return cls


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
    >>> get_scene("box")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown scene 'box'; choose one of ('disk', 'elastic_lattice_mode', ...)
    """
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; choose one of {SCENES}")
    mod = importlib.import_module(f"{__name__}.{name}")
    missing = [a for a in ("Params", "build", "SMOKE") if not hasattr(mod, a)]
    if missing:
        raise ValueError(f"scene module {mod.__name__} lacks {missing}")
    return mod


def make_params(scene, *, physics=None, **overrides):
    """``Params`` of a scene with overrides; unknown keys and bad shared fields raise
    ValueError.

    ``physics`` (a :class:`dispersion.Physics`) sets every field of the scene's Params
    that it names — its units ``rho0``, ``c0`` too — (a prestress matrix as the ``stress``
    string; an unset ``density``, ``positive_term`` or ``stress_rule`` as the rule the
    Physics resolves it to where the scene needs a value); a field the scene does not have
    must be at its Physics default (a fluid scene cannot take ``mu``), and an override that
    differs from the Physics' value is an error naming it.

    Examples
    --------
    >>> import dispersion
    >>> p = make_params("lattice_mode", physics=dispersion.Physics(eps=0.3, kernel="quintic"))
    >>> p.eps, p.kernel, p.n
    (0.3, 'quintic', 4.0)
    >>> make_params("disk", physics=dispersion.Physics(mu=0.2))
    Traceback (most recent call last):
    ...
    ValueError: scene 'disk' has no field(s) mu: its Physics must leave them at their defaults
    """
    mod = get_scene(scene) if isinstance(scene, str) else scene
    name = mod.__name__.split(".")[-1]
    names = {f.name for f in dataclasses.fields(mod.Params)}
    bad = sorted(set(overrides) - names)
    if bad:
        raise ValueError(f"unknown parameter(s) {bad} for scene {name!r}; "
                         f"known: {sorted(names)}")
    if physics is not None:
        defaults = {f.name: f.default for f in dataclasses.fields(mod.Params)}
        overrides = {**_physics_fields(physics, defaults, name, overrides), **overrides}
    p = dataclasses.replace(mod.Params(), **overrides)
    check_shared(p)
    return p


def _physics_fields(physics, field_defaults, scene, overrides):
    """The Params values a Physics sets (make_params): every field of the scene it names."""
    from dispersion.physics import FIELDS, _canonical_defaults
    if not isinstance(physics, Physics):
        raise ValueError(f"physics must be a dispersion.Physics, got {physics!r}")
    base = _canonical_defaults()
    missing = [f for f in FIELDS
               if f not in field_defaults and getattr(physics, f) != getattr(base, f)]
    if missing:
        raise ValueError(f"scene {scene!r} has no field(s) {', '.join(missing)}: its Physics "
                         "must leave them at their defaults")
    out = {}
    for f in FIELDS:
        v = getattr(physics, f)
        if f not in field_defaults:
            continue
        if f == "stress":
            S = np.zeros((0, 0)) if v is None else np.asarray(v, float)
            v = ",".join(repr(float(x)) for x in S[np.triu_indices(len(S))]) or "0"
        elif isinstance(v, tuple) and f in ("eps", "n", "gamma"):
            if len(v) != 1:
                raise ValueError(f"{f}={v!r}: a scene runs one value, not an axis")
            v = v[0]
        elif f == "kernel" and not isinstance(v, str):
            raise ValueError("a scene runs a kernel of dispersion.KERNELS by name, got "
                             f"physics.kernel={v!r}")
        if v is None and field_defaults[f] is not None:   # unset: the physics' own choice
            v = {"density": physics.density_rule, "positive_term": not physics.solid,
                 "stress_rule": "component"}[f]
        if f in overrides and overrides[f] != v:
            raise ValueError(f"{f}={overrides[f]!r} conflicts with physics.{f}={v!r}: give the "
                             "option in the Physics or as a keyword, not both")
        out[f] = v
    return out


def checked_once(validate):
    """A scene's ``validate`` that runs its checks once per Params value: frozen Params
    that passed are remembered (weakly), so :func:`make_params`, :func:`simulate.run` and
    ``build`` share one check."""
    passed = weakref.WeakSet()

    @functools.wraps(validate)
    def checked(p):
        try:
            if p in passed:
                return
        except TypeError:                 # an unhashable field value: check every time
            validate(p)
            return
        validate(p)
        passed.add(p)
    return checked


@checked_once
def check_shared(p):
    """Check the type of every field (:func:`check_types`) and every field of ``p`` named
    in :data:`SHARED` by its rule (ValueError naming the field and value)."""
    check_types(p)
    for f in dataclasses.fields(p):
        if f.name not in SHARED:
            continue
        rule = f.metadata.get("choices", SHARED[f.name][1])
        v = getattr(p, f.name)
        if v is None and f.default is None:          # an optional field left unset
            continue
        if rule == "positive":
            check_positive(p, f.name)
        elif rule == "nonneg":
            check_nonneg(p, f.name)
        elif rule == "posint":
            check_positive_int(p, f.name)
        elif rule == "int":
            if not _is_int(v) or v < 0:
                raise ValueError(f"{f.name} must be a non-negative integer, got {v!r}")
        elif rule == "bool":
            check_flag(f.name, v)
        elif rule == "unit":
            check_nonneg(p, f.name)
            if v > 1:
                raise ValueError(f"{f.name} must be in [0, 1], got {v!r}")
        elif rule == "kernel":
            import dispersion
            dispersion.get_kernel(v)
        else:
            check_choice(p, f.name, rule)


def check_physics(p):
    """The rules between the physics fields of ``p`` (those it has of ``h_mode``,
    ``density``, ``mu``, ``stress_rule``, …), checked once by :class:`dispersion.Physics`
    (:func:`scene_physics`).  A solver-only smoothing rule (``global``) has no engine
    counterpart and is left to :mod:`simulate.smoothing`."""
    scene_physics(p)


def prestress(stress, dim):
    """The deviatoric prestress S̄ (d, d) from a scene's ``stress`` string: ``'0'``, or
    its upper triangle row by row (``'sxx,sxy,syy'`` in 2D; units ρ₀c₀²).

    Examples
    --------
    >>> prestress("0.01,0.005,-0.01", 2).tolist()
    [[0.01, 0.005], [0.005, -0.01]]
    """
    s = str(stress).replace(" ", "")
    if s in ("0", "", "0.0"):
        return np.zeros((dim, dim))
    try:
        vals = [float(v) for v in s.split(",")]
    except ValueError:
        raise ValueError(f"stress must be '0' or numbers 'sxx,sxy,...', got {stress!r}") \
            from None
    nsym = dim * (dim + 1) // 2
    if len(vals) != nsym or not np.all(np.isfinite(vals)):
        raise ValueError(f"stress needs {nsym} finite numbers (upper triangle, row by row) "
                         f"for a {dim}D lattice, got {stress!r}")
    S = np.zeros((dim, dim))
    S[np.triu_indices(dim)] = vals
    return S + np.triu(S, 1).T


def scene_physics(p, dim=None):
    """The :class:`dispersion.Physics` of a scene's Params ``p``: every field of ``p``
    named as a Physics field (:data:`dispersion.physics.FIELDS`), a ``stress`` string as its
    ``dim``-D matrix (:func:`prestress`; zero: none).  So the engine predicts exactly the
    run's physics, and every rule between the choices is checked there — once per Params
    value (the result is remembered).  A solver-only smoothing rule (``global``) has no
    engine counterpart and is left out.

    Examples
    --------
    >>> from simulate.scenes.elastic_lattice_mode import Params
    >>> ph = scene_physics(Params(stress="0.01,0,-0.01"), 2)
    >>> ph.solid, ph.eos, ph.density_rule, ph.stress
    (True, 'linear', 'continuity', ((0.01, 0.0), (0.0, -0.01)))
    """
    try:
        return _scene_physics(p, dim)
    except TypeError:                   # an unhashable field value: not remembered
        return _make_physics(p, dim)


def _make_physics(p, dim):
    from dispersion.physics import FIELDS
    kw = {f.name: getattr(p, f.name) for f in dataclasses.fields(p) if f.name in FIELDS}
    if kw.get("h_mode", "fixed") not in H_MODES:
        kw.pop("h_mode")
    if isinstance(kw.get("stress"), str):
        S = prestress(kw["stress"], dim)
        kw["stress"] = S if np.any(S) else None
    return Physics(**kw)


@functools.lru_cache(maxsize=512)
def _scene_physics(p, dim):
    return _make_physics(p, dim)


def _is_number(v):
    return not isinstance(v, bool) and isinstance(v, numbers.Real)


def _is_int(v):
    return not isinstance(v, bool) and isinstance(v, numbers.Integral)


def check_types(p):
    """Every field of ``p`` against the type of its default, with the checks the dispersion
    engine uses (:mod:`dispersion.checks`): a bool field takes a bool only (a string such
    as "no" or "False" is refused, not read as True), a number field never a bool or a
    string (an optional number, default None, likewise when set).  ValueError naming the
    field and value."""
    for f in dataclasses.fields(p):
        v = getattr(p, f.name)
        if isinstance(f.default, (bool, np.bool_)):
            check_flag(f.name, v)
        elif isinstance(f.default, numbers.Real) or (
                f.default is None and f.metadata.get("type") in (int, float)):
            if v is None and f.default is None:
                continue
            reject_bool(f.name, v)
            if not isinstance(v, numbers.Real):
                raise ValueError(f"{f.name} must be a number, got {v!r}")


def check_positive(p, *names):
    for n in names:
        v = getattr(p, n)
        if not _is_number(v) or not v > 0 or v != v or v == float("inf"):
            raise ValueError(f"{n} must be a positive finite number, got {v!r}")


def check_nonneg(p, *names):
    for n in names:
        v = getattr(p, n)
        if not _is_number(v) or not v >= 0 or v == float("inf"):
            raise ValueError(f"{n} must be a finite number >= 0, got {v!r}")


def check_positive_int(p, *names):
    for n in names:
        v = getattr(p, n)
        if not _is_int(v) or v < 1:
            raise ValueError(f"{n} must be a positive integer, got {v!r}")


def check_optional_positive(p, *names):
    """None, or a positive finite number."""
    check_positive(p, *[n for n in names if getattr(p, n) is not None])


def check_choice(p, name, choices):
    """``getattr(p, name)`` one of ``choices`` (names, or a registry's keys)."""
    v = getattr(p, name)
    if not isinstance(v, str) or v not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}, got {v!r}")


def check_h_over_dp(p):
    """``h_over_dp`` large enough that W(Δp) > 0 for the scene's kernel (h/Δp above
    1/support): otherwise f = W/W(Δp) of the artificial pressure (2.3) is 0/0 and the
    initial CFL bound is zero."""
    import dispersion
    ker = dispersion.get_kernel(p.kernel)
    if not p.h_over_dp * ker.radius > 1.0:
        raise ValueError(f"h_over_dp={p.h_over_dp!r} is too small for kernel {ker.name!r}: "
                         f"W(dp) = 0 unless h/dp > {1.0 / ker.radius:.6g} (support "
                         f"{ker.radius:g}h), so f = W/W(dp) (2.3) is undefined")


def check_run_size(p, n_particles, dim, snapshots):
    """The run's memory, estimated before any particle is placed (ValueError with the
    estimate above :func:`dispersion.checks.max_bytes`): about 1.2 kB a particle for the
    fields and temporaries, 100 bytes a pair (i, j, W, dW/r and the search, 3x for the
    Verlet list: the measured 2.2 kB a particle of the disk at h = 1.3Δp, README "Speed"),
    with half the neighbours inside the support κh, plus every snapshot's fields."""
    import dispersion
    from dispersion.checks import check_memory
    ker = dispersion.get_kernel(p.kernel)
    ball = {1: 2.0, 2: np.pi, 3: 4.0 * np.pi / 3.0}[dim] * (ker.radius * p.h_over_dp) ** dim
    n = float(n_particles)
    pairs = 0.5 * min(ball, n - 1.0)                  # a particle has at most n - 1 neighbours
    nbytes = n * (1.2e3 + 100.0 * pairs) + float(snapshots + 1) * n * (2 * dim + 3) * 8.0
    check_memory(nbytes, f"{n:.3g} particles ({pairs:.3g} pairs each at h_over_dp="
                 f"{p.h_over_dp!r}, {snapshots + 1} snapshots)",
                 "use fewer particles, a smaller h_over_dp or fewer snapshots")
