"""Public entry points of the dispersion engine: ω²(k), modes and D(k) as xarray objects.

Units: lengths in Δp (the nearest-neighbour spacing), k in 1/Δp, densities in ρ₀,
speeds in c₀, so ω² is in (c₀/Δp)².  ``rho_ratio`` is ρ̄/ρ₀.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import operator as op
from .checks import check_memory, reject_bool
from .checks import check_param as _param
from .elastic import SolidModel
from .eos import get_eos
from .kernels import get_kernel
from .lattice_sums import lattice_sums
from .lattices import direction_vector, get_lattice
from .models import FluidModel, check_dp_f
from .physics import FIELDS, Physics, Resolved, merge
from .variable_h import HModeModel

__all__ = ["omega2", "modes", "dynamical_matrix", "growth_rate", "summation_mass",
           "polarised_omega2", "MODELS", "Setup", "XsphSignWarning", "prepare", "build_model",
           "check_model"]

#: Dispersion models: ``paper`` ((3.12)–(3.15) as printed), ``longitudinal``
#: (k̂·D·k̂, R frozen) and ``full`` (every eigenvalue of D).
MODELS = ("paper", "longitudinal", "full")

_PARAM_DIMS = ("h_over_dp", "n", "eps", "rho_ratio", "gamma")
#: The defaults of the physics keywords (one declaration: :class:`dispersion.Physics`).
_P = Physics()


def build_model(phys: Resolved):
    """The operator model of the options: :class:`~dispersion.models.FluidModel`, an h mode
    (:class:`~dispersion.variable_h.HModeModel`) or a solid
    (:class:`~dispersion.elastic.SolidModel`)."""
    if phys.solid:
        return SolidModel(phys)
    if phys.h_mode != "fixed":
        return HModeModel(phys)
    return FluidModel(phys)


def check_model(models, phys: Resolved):
    """The one-branch models (``paper``, ``longitudinal``) describe the fixed-h fluid only:
    ValueError naming them otherwise."""
    bad = [m for m in ([models] if isinstance(models, str) else models) if m != "full"]
    if bad and (phys.solid or phys.h_mode != "fixed"):
        raise ValueError(f"model={bad[0]!r} is defined for the fixed-h fluid only; use "
                         f"model='full' with h_mode={phys.h_mode!r}"
                         + (" and a solid" if phys.solid else ""))


def _call(k, physics, loc):
    """The checked Setup of one call of :func:`dynamical_matrix`, :func:`modes` or
    :func:`polarised_omega2` from its locals, and its ``local_R``."""
    phys = merge(physics, _given(loc))
    st = setup(k, phys, lattice=loc["lattice"], h_over_dp=loc["h_over_dp"],
               rho_ratio=loc["rho_ratio"], direction=loc["direction"], mass=loc["mass"])
    _check_xsph(st)
    return st, phys.local_R


def _given(loc):
    """The physics keywords of a call (:data:`dispersion.physics.FIELDS`) from its locals."""
    return {name: loc[name] for name in FIELDS if name in loc}


@dataclass(frozen=True)
class Setup:
    """Validated inputs and the lattice sums for one call (internal, but stable enough
    for the critical-ε search and the solver's mode seeding)."""

    kernel: object
    lattice: object
    eos: object
    k: np.ndarray
    khat: np.ndarray            # (ndir, d)
    direction: np.ndarray       # angles (2D/1D) or vectors (3D)
    params: dict                # name -> 1-D array
    scalar: dict                # name -> bool (input was scalar)
    sums: object                # LatticeSums reshaped (ndir, nk, nh, nn, ...)
    mass: np.ndarray            # (nr,) or, for the h modes, (nh, nr)
    positive_term: bool
    xsph: float
    model: object = None        # the operator model (build_model)
    tables: dict = None         # the radial tables the sums were contracted from
    offsets: np.ndarray = None
    physics: Physics = None     # the description the call was given

    @property
    def dim(self):
        return self.lattice.dim

    @property
    def phys(self):
        return self.model.phys


def summation_mass(*, kernel="cubic_spline", lattice="square", h_over_dp=1.3, rho_ratio=1.0):
    """Particle mass for which the summation density of the perfect lattice is ρ̄.

    ``m = ρ̄ / Σ_b W(r_b)``, the sum over all lattice points including the particle
    itself (in units ρ₀Δp^d).  With the default ``mass=None`` the engine uses
    ``m = ρ̄ V`` (the paper's choice, natural for continuity density).

    Examples
    --------
    >>> m = summation_mass(kernel="cubic_spline", lattice="square", h_over_dp=1.3)
    >>> abs(m - 1.0) < 0.01          # ρ̄V = 1; the lattice sum of W is close to 1/V
    True
    """
    ker = get_kernel(kernel)
    lat = get_lattice(lattice)
    h = float(h_over_dp)
    off = lat.offsets(ker.radius * h)
    total = ker.W(0.0, h, dim=lat.dim) + np.sum(ker.W(np.linalg.norm(off, axis=1), h,
                                                      dim=lat.dim))
    return float(rho_ratio) / float(total)


def prepare(k, *, physics=None, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
            direction=0.0, mass=None, kernel=_P.kernel, n=_P.n, eps=_P.eps,
            local_R=_P.local_R, gamma=_P.gamma, eos=_P.eos, positive_term=_P.positive_term,
            xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density, dp_follows_h=_P.dp_follows_h,
            dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress, stress_rule=_P.stress_rule,
            trace_factor=_P.trace_factor, switch_slope=_P.switch_slope) -> Setup:
    """Validate every input (before any work) and compute the lattice sums.

    ``physics`` (a :class:`dispersion.Physics`) or the physics keywords (which build one);
    the lattice and its state (``lattice``, ``h_over_dp``, ``rho_ratio``, ``direction``,
    ``mass``) are arguments of the call.
    """
    return setup(k, merge(physics, _given(locals())), lattice=lattice, h_over_dp=h_over_dp,
                 rho_ratio=rho_ratio, direction=direction, mass=mass)


def check_state(phys: Physics, *, lattice, h_over_dp, rho_ratio):
    """The checks of one (physics, lattice, state) that need the lattice (cheap, no sums):
    the kernel's dimension, h/Δp > 1/support, Δp of f, the stress shape.  Returns the
    kernel, lattice, EOS, the parameter arrays, their scalar flags and the resolved
    options."""
    if phys.rho0 != 1.0 or phys.c0 != 1.0:
        raise ValueError(f"the engine works in units rho0 = c0 = dp = 1: got rho0={phys.rho0!r}"
                         f", c0={phys.c0!r}")
    ker = get_kernel(phys.kernel)
    lat = get_lattice(lattice)
    eo = get_eos(phys.eos)
    if lat.dim not in ker.dims:
        raise ValueError(f"kernel {ker.name!r} has no {lat.dim}D form for lattice {lat.name!r}")
    params, scalar = {}, {}
    for name in ("h_over_dp", "n", "eps", "rho_ratio", "gamma"):
        if name in ("h_over_dp", "rho_ratio"):      # the state: checked here
            val = h_over_dp if name == "h_over_dp" else rho_ratio
            params[name], scalar[name] = _param(name, val, low=0.0, strict=True)
        else:                                       # the physics' axes: checked by Physics
            val = getattr(phys, name)
            params[name], scalar[name] = np.atleast_1d(np.asarray(val, float)), \
                not isinstance(val, tuple)
    hmin = 1.0 / ker.radius
    if np.any(params["h_over_dp"] <= hmin):
        bad = float(params["h_over_dp"][params["h_over_dp"] <= hmin][0])
        raise ValueError(f"h_over_dp={bad!r} is too small for kernel {ker.name!r}: W(Δp) = 0 "
                         f"unless h/Δp > {hmin:.6g} (support {ker.radius:g}h), so f = W/W(Δp) "
                         "is undefined")
    res = phys.resolve(lat.dim)
    check_dp_f(ker, lat.dim, params["h_over_dp"], res.dp_f)
    return ker, lat, eo, params, scalar, res


def setup(k, phys: Physics, *, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
          direction=0.0, mass=None) -> Setup:
    """:func:`prepare` for a :class:`dispersion.Physics` already made (checked once)."""
    ker, lat, eo, params, scalar, res = check_state(phys, lattice=lattice,
                                                    h_over_dp=h_over_dp, rho_ratio=rho_ratio)
    reject_bool("k", k)
    try:
        karr = np.asarray(k, dtype=float) if not isinstance(k, (str, bytes)) else None
    except (TypeError, ValueError):
        karr = None
    if karr is None or karr.ndim > 1 or karr.size == 0:
        raise ValueError(f"k must be a number or a non-empty 1-D array (units 1/Δp), got {k!r}")
    if not np.all(np.isfinite(karr)):
        raise ValueError(f"k must be finite, got {k!r}")
    scalar["k"] = karr.ndim == 0
    if mass is not None:
        marr = np.asarray(mass, dtype=float) if not isinstance(
            mass, (str, bytes, bool, np.bool_)) else np.asarray(np.nan)
        if marr.ndim != 0 or not np.isfinite(marr) or marr <= 0:
            raise ValueError(f"mass must be a positive number (units ρ₀Δp^d) or None, got {mass!r}")
    if direction is None:
        raise ValueError("direction must be an angle in radians (2D), a vector (3D) or 0 (1D), "
                         "got None (the whole Brillouin zone, direction=None, is "
                         "dispersion.critical_eps's)")
    khat, scalar["direction"] = direction_vector(direction, lat.dim)
    model = build_model(res)
    _check_size(ker, lat, karr, khat, params)
    m = model.mass(ker, lat, params, mass)           # checks a summation mass (cheap)
    # --- work starts here -------------------------------------------------------------
    kv = (khat[:, None, :] * np.atleast_1d(karr)[None, :, None]).reshape(-1, lat.dim)
    hh, nn = np.meshgrid(params["h_over_dp"], params["n"], indexing="ij")
    offsets = lat.offsets(ker.radius * params["h_over_dp"].max())
    tables = model.tables(ker, lat.dim, offsets, hh.ravel(), nn.ravel())
    s = lattice_sums(kv, offsets, tables, model.spec)
    shp = (khat.shape[0], karr.size, hh.shape[0], hh.shape[1])
    sums = s.map(lambda a: a.reshape(shp + a.shape[2:]))
    return Setup(ker, lat, eo, np.atleast_1d(karr), khat,
                 np.asarray(direction, dtype=float), params, scalar, sums, m,
                 res.positive_term, res.xsph, model, tables, offsets, phys)


def _check_size(ker, lat, karr, khat, params):
    """The working memory of the lattice sums, estimated before any allocation: about
    M offsets within the support (ball / cell volume), each with a cos/sin factor per
    wavevector and ~(4 + 4d²) table entries per (h, n) pair, 8 bytes each."""
    radius = ker.radius * float(params["h_over_dp"].max())
    m = lat.offset_count(radius)
    nkv = khat.shape[0] * max(karr.size, 1)
    npar = params["h_over_dp"].size * params["n"].size
    d = lat.dim
    check_memory(8.0 * m * (3 * nkv + (4 + 4 * d * d) * npar),
                 f"the lattice sums ({m:.3g} neighbours within the support {ker.radius:g}h "
                 f"at h_over_dp={float(params['h_over_dp'].max()):g}, {nkv} wavevectors, "
                 f"{npar} (h, n) pairs)",
                 "lower h_over_dp (or the kernel support), or split k")


def _check_xsph(st: Setup):
    """Warn where the XSPH factor χ = 1 − ε_X Σ(m/ρ̄)(1 − cos k·r)W (4.14) is negative: the
    XSPH velocity then reverses the displacement it smooths, so ω² changes sign (a stable
    mode becomes a growing one); ε_X < 1/(2 Σ_{b≠a}(m/ρ̄)W_b) keeps χ > 0 at every k."""
    if st.xsph == 0.0:
        return
    chi = np.asarray(_xsph_factor(st), dtype=float)
    if np.any(chi < 0):
        total = float(np.max(np.sum(st.tables["W"], axis=-1)))     # Σ_{b≠a} W_b (max over h, n)
        v = float(np.max(np.ravel(st.mass) / st.params["rho_ratio"].min()))
        warnings.warn(f"xsph={st.xsph!r}: the XSPH factor chi = 1 - eps_X sum (m/rho)(1 - cos "
                      f"k.r) W reaches {float(chi.min()):.4g} < 0, so omega2 changes sign there "
                      "(the XSPH velocity overshoots the displacement it smooths and the "
                      f"scheme is unstable); xsph < "
                      f"{1.0 / (2.0 * v * total):.3g} keeps chi > 0 at every k (4.14)",
                      XsphSignWarning, stacklevel=_caller_level())


def _caller_level():
    """``stacklevel`` that points a warning at the first frame outside ``dispersion``."""
    import os
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(here):
        frame, level = frame.f_back, level + 1
    return level


class XsphSignWarning(UserWarning):
    """The XSPH factor χ (4.14) is negative at some k: ω² has changed sign there."""


def coefficients(st: Setup, local_R: bool):
    """The operator's coefficients on the (eps, rho_ratio, gamma) grid of ``st`` (the h
    modes: on the (h_over_dp, eps, rho_ratio, gamma) grid)."""
    return st.model.coefficients(st.params, st.eos, st.mass, st.tables, local_R=local_R)


def _matrix(st: Setup, local_R: bool, *, xsph=True):
    """D on the full grid: (ndir, nk, nh, nn, ne, nr, ng, d, d), with XSPH unless told."""
    return st.model.matrix(st.sums, coefficients(st, local_R), local_R, xsph=xsph)


def _xsph_factor(st: Setup):
    c = coefficients(st, False)
    chi = st.model.chi(st.sums, c)
    return 1.0 if chi is None else chi


def _coords(st: Setup):
    coords = {"k": ("k", st.k, {"units": "1/Δp", "long_name": "wavenumber"})}
    if st.dim == 3:
        coords["direction"] = ("direction", np.arange(st.khat.shape[0]))
        coords["direction_vector"] = (("direction", "dim"), st.khat)
        for i, ax in enumerate("xyz"):
            coords[f"direction_{ax}"] = ("direction", st.khat[:, i])
    else:
        ang = np.atleast_1d(st.direction).astype(float)
        coords["direction"] = ("direction", ang, {"units": "rad"})
    for name in _PARAM_DIMS:
        coords[name] = (name, st.params[name])
    rho, gam = st.params["rho_ratio"][None, :, None], st.params["gamma"][None, None, :]
    cs2 = st.eos.sound_speed2(rho, gamma=gam)
    cs2 = np.broadcast_to(cs2, np.broadcast_shapes(rho.shape, gam.shape))
    coords["c_s"] = (("rho_ratio", "gamma"), np.sqrt(cs2[0]),
                     {"units": "c0", "long_name": "sound speed at rho_ratio (3.10)"})
    return coords


def _finish(st, data, dims, attrs, name):
    # a coordinate may only use the array's own dims (direction_vector needs "dim")
    coords = {c: v for c, v in _coords(st).items() if set(np.atleast_1d(v[0])) <= set(dims)}
    da = xr.DataArray(data, dims=dims, coords=coords, name=name, attrs=attrs)
    squeeze = [d for d in ("direction", "k") + _PARAM_DIMS if st.scalar.get(d, False)]
    da = da.squeeze(squeeze)
    order = [d for d in ("k", "direction") + _PARAM_DIMS if d in da.dims]
    return da.transpose(*order, ...)


def _attrs(st, model, local_R):
    phys = st.phys
    if phys.h_mode != "fixed" and phys.density == "summation":
        mass = "rho_ratio/sum_b W(r_b, h)"
    elif np.allclose(st.mass, st.params["rho_ratio"] * st.lattice.volume):
        mass = "rho_ratio*V"
    else:
        mass = float(np.ravel(st.mass)[0])
    out = {
        "kernel": st.kernel.name, "lattice": st.lattice.name, "dim": st.dim,
        "model": model, "local_R": int(bool(local_R)) if model == "full" else 0,
        "eos": st.eos.name, "positive_term": int(st.positive_term), "xsph": st.xsph,
        "mass": mass, "particle_volume": st.lattice.volume,
        "units": "omega2 in (c0/dp)^2, k in 1/dp, rho0 = c0 = dp = 1",
        "reference": "Monaghan 2000, J. Comput. Phys. 159, (3.12)–(3.15) (paper); "
                     "dispersion/operator.py, docs/dispersion_models.md (D(k))",
    }
    extra = st.model.attrs()
    if extra.get("h_mode") != "fixed":
        out["reference"] += "; docs/variable_h.md (h modes)"
    out["operator"] = "solid" if phys.solid else "fluid"
    if phys.solid:
        out["units"] += "; stress and mu in rho0*c0^2"
        out["reference"] += "; (4.6)-(4.14), docs/elastic_dispersion.md (solids)"
    out.update(extra)
    return out


_DIMS7 = ("direction", "k") + _PARAM_DIMS


def omega2(k, *, physics=None, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
           direction=0.0, model="full", mass=None, kernel=_P.kernel, n=_P.n, eps=_P.eps,
           local_R=_P.local_R, gamma=_P.gamma, eos=_P.eos, positive_term=_P.positive_term,
           xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density, dp_follows_h=_P.dp_follows_h,
           dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress, stress_rule=_P.stress_rule,
           trace_factor=_P.trace_factor, switch_slope=_P.switch_slope) -> xr.DataArray:
    """ω²(k) of small oscillations of a perfect SPH lattice with artificial pressure.

    Parameters
    ----------
    k : float or 1-D array
        Wavenumber in units of 1/Δp (Δp = nearest-neighbour spacing).
    physics : Physics, optional
        The physics (:class:`dispersion.Physics`: kernel, EOS, smoothing, artificial
        pressure/stress, XSPH, material).  Without it the keywords below build one; with
        it a keyword that differs from both its default and the Physics is an error.
    kernel : str, Kernel or sympy expression
        A name of :data:`dispersion.KERNELS` (``cubic_spline``, ``quartic``, ``quintic``,
        ``wendland_c2``/``c4``/``c6``, ``gaussian``), a :class:`Kernel` or a sympy expression.
    lattice : str
        ``chain``, ``square``, ``hexagonal``, ``cubic``, ``bcc``, ``fcc``.
    h_over_dp, n, eps, rho_ratio, gamma : float or 1-D array
        Smoothing length h/Δp, artificial-pressure exponent n ≥ 0 and coefficient
        ε ≥ 0 ((2.3)–(2.8); (4.13) for a solid), ρ̄/ρ₀, Tait exponent γ.  An array gives
        a dim of that name.
    direction : float, 1-D array, 3-vector or (N, 3) array
        Propagation angle in **radians** from the x axis (2D: one angle or a 1-D array of
        distinct angles, never a vector — ``[1, 0, 0]`` is refused; 1D: 0 or π) or vector
        (3D) (:func:`dispersion.lattices.direction_vector`).  The command lines take
        degrees instead (``--direction 30``) and ``zone`` for the whole Brillouin zone,
        which in the API is :func:`dispersion.critical_eps`'s ``direction=None``.
    model : {"paper", "longitudinal", "full"}
        ``paper``: (3.12) as printed, i.e. the trace (Laplacian) sums S1, S2 and the
        longitudinal S3, R frozen.  ``longitudinal``: k̂·D·k̂ with R frozen.  ``full``:
        every eigenvalue of D (dim ``branch``, ordered by increasing real part).  The
        one-branch models are defined for the fixed-h fluid only.
    local_R : bool
        ``full`` only: R linearised from the local pressure (stress), as the algorithm
        computes it (D is then non-symmetric and ω² complex dtype).
    eos : {"tait", "linear", "polytropic" (alias "ideal_gas"), "isothermal"}
    positive_term : None or bool
        The 0.01 positive-pressure term (2.9) (None: on for a fluid; a solid's
        artificial-stress rules have no such term, so True is refused there).
    xsph : float
        XSPH coefficient ε_X of (4.14).  χ = 1 − ε_X Σ(m/ρ̄)(1 − cos)W multiplies the terms
        driven by the positions (with summation density every term, so ω²: the fixed-h
        fluid's default), not those driven by the density of continuity (3.2) or by the
        stress (docs/elastic_dispersion.md, sec. 2).  Where χ < 0 ω² changes sign (the scheme is unstable
        there) and a :class:`XsphSignWarning` says so: for the cubic spline at h = 1.3Δp
        on the square lattice from ε_X ≈ 0.9996 (at the zone corner); ε_X <
        1/(2Σ_{b≠a}(m/ρ̄)W_b) (0.684 there) keeps χ > 0 at every k.
    mass : float, optional
        Particle mass in ρ₀Δp^d; default ρ̄V (the summation mass ρ̄/ΣW(h̄) for the h modes
        with summation density).  Use :func:`summation_mass` to match a solver with
        summation density at fixed h.
    h_mode : {"fixed", "variable", "grad_h"}
        Fixed h; h_a = η(m/ρ_a)^{1/d} with the pair mean h_ab = (h_a + h_b)/2; or grad-h
        (h and ρ solved together, Ω_a terms; docs/variable_h.md).
    density : {None, "continuity", "summation"}
        None: ``summation`` for the fixed-h fluid and grad-h, ``continuity`` for
        ``variable`` and solids (:attr:`dispersion.Physics.density_rule`).
    dp_follows_h, dp_f : bool, float
        Δp of f = W/W(Δp) (2.3) follows h (h modes), and its value at the unperturbed
        lattice in lattice spacings (default 1).
    mu : float
        Shear modulus in ρ₀c₀² (0: the fluid).  ``mu > 0``, a non-zero ``stress`` or a
        ``stress_rule`` make the operator a solid's, (4.6)–(4.14).
    stress : (d, d) array, optional
        Deviatoric prestress S̄ in ρ₀c₀² (symmetric; default zero); σ̄ = −P̄I + S̄ with P̄
        from ``rho_ratio`` and the EOS.  :func:`dispersion.elastic.stress_state` converts
        principal total stresses (σ₁, σ₂, angle) into (ρ̄, S̄).
    stress_rule : {None, "component", "principal"}
        Artificial stress of a solid: (4.13) as printed (default) or principal axes.
    trace_factor : float
        t_f of (4.8): 1/3 as printed, 1/2 for a strictly 2D deviator.
    switch_slope : float in [0, 1]
        Slope of the stress rule where a component (principal stress) is exactly 0.

    Returns
    -------
    xarray.DataArray
        ω² in (c₀/Δp)² with dims ``k`` (and ``branch`` for ``full``, plus one dim per
        array-valued parameter or direction); coordinate ``c_s`` gives the sound speed.

    Examples
    --------
    >>> w2 = omega2([0.5, 3.0], model="full")
    >>> w2.dims
    ('k', 'branch')
    >>> bool((w2.real.isel(branch=1) > 0).all())    # longitudinal branch: stable
    True
    >>> bool((w2.real.isel(branch=0) < 0).all())    # transverse branch under tension: not
    True
    >>> w = omega2(0.01, eps=0.0, mu=0.22, h_over_dp=1.5, rho_ratio=1.0, eos="linear")
    >>> [round(float(x), 4) for x in w.real / 0.01**2]   # μ/ρ̄ and 1 + (4/3)μ, × lattice
    [0.223, 1.3107]
    """
    if not isinstance(model, str) or model not in MODELS:
        raise ValueError(f"unknown model {model!r}; choose one of {MODELS}")
    phys = merge(physics, _given(locals()))
    check_model(model, phys.resolve(get_lattice(lattice).dim))
    st = setup(k, phys, lattice=lattice, h_over_dp=h_over_dp, rho_ratio=rho_ratio,
               direction=direction, mass=mass)
    return _omega2(st, model, phys.local_R)


def _omega2(st: Setup, model: str, local_R: bool):
    _check_xsph(st)
    attrs = _attrs(st, model, local_R)
    if model == "full":
        if st.phys.uniform_xsph:               # χ multiplies D: ω² = χ × eig(D without it)
            w2 = op.eigvals(_matrix(st, local_R, xsph=False),
                            symmetric=st.model.symmetric(local_R))
            chi = _xsph_factor(st)
            if not np.isscalar(chi):
                w2 = w2 * chi[..., None]
        else:
            w2 = op.eigvals(_matrix(st, local_R), symmetric=st.model.symmetric(local_R))
        return _finish(st, w2, _DIMS7 + ("branch",), attrs, "omega2")
    chi = _xsph_factor(st)
    w2 = op.projected_omega2(st.sums, coefficients(st, False), st.khat, model)
    return _finish(st, w2 * chi, _DIMS7, attrs, "omega2")


def dynamical_matrix(k, *, physics=None, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
                     direction=0.0, mass=None, kernel=_P.kernel, n=_P.n, eps=_P.eps,
                     local_R=_P.local_R, gamma=_P.gamma, eos=_P.eos, positive_term=_P.positive_term,
                     xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density,
                     dp_follows_h=_P.dp_follows_h, dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress,
                     stress_rule=_P.stress_rule, trace_factor=_P.trace_factor,
                     switch_slope=_P.switch_slope) -> xr.DataArray:
    """D(k) itself (dims ``…, i, j``), so that ``ξ̈ = −D ξ``; same options as :func:`omega2`
    (for a solid, and with XSPH, ξ is ξ̃ = ∫δv dt: docs/elastic_dispersion.md).

    Examples
    --------
    >>> D = dynamical_matrix(1.0, direction=0.3, local_R=False)
    >>> bool(abs(D.sel(i=0, j=1) - D.sel(i=1, j=0)) < 1e-14)     # symmetric for frozen R
    True
    """
    st, local_R = _call(k, physics, locals())
    D = _matrix(st, local_R)
    attrs = _attrs(st, "full", local_R)
    return _finish(st, D, _DIMS7 + ("i", "j"), attrs, "D")


def modes(k, *, physics=None, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
          direction=0.0, mass=None, kernel=_P.kernel, n=_P.n, eps=_P.eps,
          local_R=_P.local_R, gamma=_P.gamma, eos=_P.eos, positive_term=_P.positive_term,
          xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density,
          dp_follows_h=_P.dp_follows_h, dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress,
          stress_rule=_P.stress_rule, trace_factor=_P.trace_factor,
          switch_slope=_P.switch_slope) -> xr.Dataset:
    """Eigenvalues ω² and polarisations of D(k) (the ``full`` model).

    Returns a Dataset with ``omega2`` (…, branch) and ``polarisation`` (…, branch, dim),
    unit vectors ordered as the branches (increasing real part of ω²).

    Examples
    --------
    >>> m = modes(np.pi, lattice="square", direction=0.0)
    >>> [round(abs(float(x)), 6) for x in m.polarisation.real.isel(branch=1)]
    [1.0, 0.0]
    """
    st, local_R = _call(k, physics, locals())
    D = _matrix(st, local_R)
    w, v = op.eig(D, symmetric=st.model.symmetric(local_R))
    v = np.swapaxes(v, -1, -2)                     # (..., branch, dim)
    attrs = _attrs(st, "full", local_R)
    da_w = _finish(st, w, _DIMS7 + ("branch",), attrs, "omega2")
    da_v = _finish(st, v, _DIMS7 + ("branch", "dim"), attrs, "polarisation")
    return xr.Dataset({"omega2": da_w, "polarisation": da_v}, attrs=attrs)


def polarised_omega2(k, *, physics=None, lattice="square", h_over_dp=1.3, rho_ratio=0.95,
                     direction=0.0, mass=None, kernel=_P.kernel, n=_P.n, eps=_P.eps,
                     local_R=_P.local_R, gamma=_P.gamma, eos=_P.eos, positive_term=_P.positive_term,
                     xsph=_P.xsph, h_mode=_P.h_mode, density=_P.density,
                     dp_follows_h=_P.dp_follows_h, dp_f=_P.dp_f, mu=_P.mu, stress=_P.stress,
                     stress_rule=_P.stress_rule, trace_factor=_P.trace_factor,
                     switch_slope=_P.switch_slope) -> xr.DataArray:
    """ω² of the ``full`` D(k) by polarisation: dim ``branch`` = ("transverse",
    "longitudinal") in 2D, ("transverse_1", "transverse_2", "longitudinal") in 3D, the
    longitudinal-like branch being the eigenvector with the largest overlap |X·k̂|²/|X|²
    (the labels of :func:`dispersion.critical_eps`); same options as :func:`omega2`.

    Unlike the order of Re ω² this does not swap where the branches cross.

    Examples
    --------
    >>> w = polarised_omega2([1.0, 3.0], direction=0.0, eps=0.2)   # square lattice, along x
    >>> w.branch.values.tolist()
    ['transverse', 'longitudinal']
    >>> bool((w.sel(branch="longitudinal").real > 0).all())
    True
    """
    from .critical.eps_window import polarisation_labels
    st, local_R = _call(k, physics, locals())
    D = _matrix(st, local_R)
    w, v = op.eig(D, symmetric=st.model.symmetric(local_R))
    w, v = np.asarray(w, complex), np.asarray(v, complex)         # columns: eigenvectors
    d = st.dim
    kh = _expand_khat(st)                                        # (ndir, 1, ..., d)
    ov = np.abs(np.einsum("...ib,...i->...b", v, kh)) ** 2
    ov = ov / np.maximum(np.sum(np.abs(v) ** 2, axis=-2), 1e-300)
    iL = np.argmax(ov, axis=-1)
    if d == 1:
        order = iL[..., None]
    else:
        rest = np.sort(np.where(np.arange(d) == iL[..., None], d, np.arange(d)),
                       axis=-1)[..., :d - 1]
        order = np.concatenate([rest, iL[..., None]], axis=-1)
    w = np.take_along_axis(w, order, -1)
    attrs = _attrs(st, "full", local_R)
    attrs["branches"] = "by polarisation: longitudinal = largest |X.khat|^2"
    da = _finish(st, w, _DIMS7 + ("branch",), attrs, "omega2")
    return da.assign_coords(branch=list(polarisation_labels(d)))


def _expand_khat(st):
    """k̂ (ndir, d) broadcast to D's leading axes (ndir, nk, nh, nn, ne, nr, ng, d)."""
    return st.khat.reshape(st.khat.shape[0], *(1,) * 6, st.dim)


def growth_rate(w2) -> xr.DataArray:
    """Growth rate |Im √ω²| in c₀/Δp (zero for stable real ω² ≥ 0).

    Examples
    --------
    >>> float(growth_rate(xr.DataArray(-4.0)))
    2.0
    """
    w = np.sqrt(xr.DataArray(w2).astype(complex))
    return np.abs(w.imag)
