"""Scene: one eigenmode of a periodic lattice, measuring ω² against the dispersion engine.

A periodic chain, square, hexagonal or simple-cubic lattice at ρ̄ (Δp = ρ₀ =
c₀ = 1, Tait EOS) is displaced by ξ_a = A X cos(k·r̄_a), X the chosen
polarisation of D(k) from :func:`dispersion.dynamical_matrix`, and released
from rest: a standing wave.  No viscosity.  The mode amplitude
a(t) = Σ_a ξ_a·X cos(k·r̄_a) / Σ_a cos²(k·r̄_a) is recorded every step and
fitted (cos ωt or cosh γt) to give ``omega2_measured``; the predictions of
every dispersion model are stored beside it in attrs.

Box and wavevector: the box is rectangular and k = 2π (i/L_x, j/L_y[, l/L_z])
with ``mode`` = (i, j[, l]) (an integer i means (i, 0, …)).  For chain, square
and cubic L = ``cells`` Δp in every direction, so k = 2π·mode/(cells Δp).  The
hexagonal lattice (rows along x, alternate rows shifted by Δp/2) needs a
rectangular supercell: ``cells`` particles per row and ``cells`` rows (even),
L_x = cells Δp, L_y = cells (√3/2) Δp; its k = 2π (i/L_x, j/L_y) is
commensurate with that box (but note j indexes L_y, not a reciprocal vector).

Density: with ``density="summation"`` (default) ρ follows the positions, and
the mass from :func:`dispersion.summation_mass` makes the unperturbed
summation density exactly ρ̄; the same mass is passed to the dispersion
engine.  With ``continuity`` the initial ρ is the summation density of the
displaced lattice (consistent with the positions to all orders), then (3.2)
is integrated.

Run length ``periods`` is in periods 2π/ω (ω² > 0) or e-folding times 1/γ
(ω² < 0) of the predicted mode; dt = that time / ``steps_per_period``.  The
leapfrog's error in ω² is O(dt²).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import dispersion

from ..analysis import fit_omega2
from ..model import Model
from ..neighbours import minimum_image
from ..state import State
from ..terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity
from . import Built, check_choice, check_nonneg, check_positive, param

__all__ = ["Params", "build", "lattice_positions", "parse_mode", "wavevector"]

LATTICES = ("chain", "square", "hexagonal", "cubic")
SKIN = 0.05          # Verlet skin, fraction of the search radius


@dataclass(frozen=True)
class Params:
    """Parameters of the lattice-mode scene (units Δp = ρ₀ = c₀ = 1)."""

    lattice: str = param("square", "chain, square, hexagonal or cubic")
    kernel: str = param("cubic_spline", "kernel name (dispersion.get_kernel)")
    h_over_dp: float = param(1.3, "smoothing length h/dp")
    n: float = param(4.0, "artificial-pressure exponent n (2.4)")
    eps: float = param(0.0, "artificial-pressure coefficient epsilon (2.8)")
    rho_ratio: float = param(0.95, "lattice density rho_bar/rho0")
    gamma: float = param(7.0, "Tait exponent gamma (2.2)")
    local_R: bool = param(True, "R from the local pressure (the algorithm) or frozen")
    positive_term: bool = param(True, "0.01 positive-pressure term (2.9)")
    cells: int = param(16, "particles per side (hexagonal: per row and rows, even)")
    mode: str = param("4", "integer i or 'i,j[,l]': k = 2 pi (i/Lx, j/Ly, l/Lz)")
    branch: str = param("longitudinal", "longitudinal, transverse or a branch index")
    amplitude: float = param(1e-5, "mode amplitude A (units of dp)")
    periods: float = param(2.0, "run length in periods (or e-folding times) of the mode")
    steps_per_period: int = param(200, "time steps per period (or e-folding time)")
    density: str = param("summation", "summation or continuity (3.2)")
    integrator: str = param("leapfrog", "leapfrog (A4-A8), leapfrog1 (same, rates reused: 1 evaluation/step) or midpoint")
    snapshots: int = param(4, "number of snapshot intervals")


def parse_mode(mode, dim):
    """``mode`` as a tuple of ``dim`` integers (from int, tuple or 'i,j')."""
    if isinstance(mode, str):
        try:
            parts = tuple(int(s) for s in mode.replace(" ", "").strip("()").split(",") if s)
        except ValueError:
            raise ValueError(f"mode must be integers like '3' or '2,1', got {mode!r}") from None
    elif isinstance(mode, (int, np.integer)) and not isinstance(mode, bool):
        parts = (int(mode),)
    elif isinstance(mode, (tuple, list)) and all(isinstance(m, (int, np.integer)) for m in mode):
        parts = tuple(int(m) for m in mode)
    else:
        raise ValueError(f"mode must be an integer or a tuple of integers, got {mode!r}")
    if len(parts) == 0 or len(parts) > dim:
        raise ValueError(f"mode {mode!r} needs 1 to {dim} integers for a {dim}D lattice")
    parts = parts + (0,) * (dim - len(parts))
    if all(p == 0 for p in parts):
        raise ValueError(f"mode {mode!r} is k = 0 (no wave)")
    return parts


def lattice_positions(lattice, cells):
    """Perfect-lattice positions (N, d) and the periodic box lengths."""
    if lattice == "chain":
        return np.arange(cells, dtype=float)[:, None], (float(cells),)
    if lattice == "square":
        g = np.stack(np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"), -1)
        return g.reshape(-1, 2).astype(float), (float(cells), float(cells))
    if lattice == "cubic":
        g = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1)
        return g.reshape(-1, 3).astype(float), (float(cells),) * 3
    if lattice == "hexagonal":
        if cells % 2:
            raise ValueError(f"hexagonal cells must be even (rows pair up), got {cells!r}")
        i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
        x = i + 0.5 * (j % 2)
        y = j * np.sqrt(3) / 2
        return np.stack([x.ravel(), y.ravel()], -1).astype(float), (float(cells),
                                                                   cells * np.sqrt(3) / 2)
    raise ValueError(f"lattice must be one of {LATTICES}, got {lattice!r}")


def wavevector(mode, box):
    """k = 2π (i/L_x, j/L_y, …)."""
    return 2 * np.pi * np.asarray(mode, float) / np.asarray(box, float)


def _direction(kvec):
    d = kvec.size
    if d == 1:
        return 0.0 if kvec[0] > 0 else np.pi
    if d == 2:
        return float(np.arctan2(kvec[1], kvec[0]))
    return kvec / np.linalg.norm(kvec)


def validate(p: Params):
    check_choice(p, "lattice", LATTICES)
    check_choice(p, "density", ("summation", "continuity"))
    check_choice(p, "integrator", ("leapfrog", "leapfrog1", "midpoint"))
    check_positive(p, "h_over_dp", "rho_ratio", "gamma", "amplitude", "periods")
    check_nonneg(p, "eps", "n")
    for name in ("cells", "steps_per_period", "snapshots"):
        v = getattr(p, name)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    kern = dispersion.get_kernel(p.kernel)
    need = 2 * kern.radius * p.h_over_dp * (1 + SKIN)       # search radius incl. the skin
    if p.cells * (np.sqrt(3) / 2 if p.lattice == "hexagonal" else 1.0) <= need:
        raise ValueError(f"cells={p.cells!r} is too small: the periodic box must exceed twice "
                         f"the search radius {need / 2:g} dp (kernel support "
                         f"{kern.radius * p.h_over_dp:g} dp plus the Verlet skin)")


def _branch_index(p, pol, khat):
    nb = pol.shape[0]
    if p.branch in ("longitudinal", "transverse"):
        if nb == 1:
            return 0
        proj = np.abs(np.real(pol) @ khat)
        return int(np.argmax(proj) if p.branch == "longitudinal" else np.argmin(proj))
    try:
        b = int(p.branch)
    except (TypeError, ValueError):
        raise ValueError(f"branch must be 'longitudinal', 'transverse' or an index, "
                         f"got {p.branch!r}") from None
    if not 0 <= b < nb:
        raise ValueError(f"branch index {b} out of range 0..{nb - 1}")
    return b


def predictions(p: Params, kvec, mass):
    """ω² of the seeded mode from every dispersion model, and its polarisation."""
    kk = float(np.linalg.norm(kvec))
    direction = _direction(kvec)
    kw = dict(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp, n=p.n, eps=p.eps,
              rho_ratio=p.rho_ratio, direction=direction, gamma=p.gamma,
              positive_term=p.positive_term, mass=mass)
    khat = kvec / kk
    out = {}
    m_local = dispersion.modes(kk, local_R=True, **kw)
    m_frozen = dispersion.modes(kk, local_R=False, **kw)
    chosen = m_local if p.local_R else m_frozen
    pol = np.asarray(chosen.polarisation.values)
    b = _branch_index(p, pol, khat)
    X = np.real(pol[b])
    X = X / np.linalg.norm(X)
    for name, md in (("full_local", m_local), ("full_frozen", m_frozen)):
        pols = np.asarray(md.polarisation.values)
        bb = int(np.argmax(np.abs(np.real(pols) @ X)))           # same polarisation
        w = complex(np.asarray(md.omega2.values)[bb])
        out[f"omega2_{name}"] = w.real
        out[f"omega2_{name}_imag"] = w.imag
    for model in ("paper", "longitudinal"):
        out[f"omega2_{model}"] = float(dispersion.omega2(kk, model=model, **kw))
    return X, b, out, kk, direction


def build(p: Params) -> Built:
    """Displaced periodic lattice and the inviscid terms (density, Tait, momentum + AP)."""
    validate(p)
    lat = dispersion.get_lattice(p.lattice)
    dim = lat.dim
    mode = parse_mode(p.mode, dim)
    r0, box = lattice_positions(p.lattice, p.cells)
    kvec = wavevector(mode, box)
    mass = dispersion.summation_mass(kernel=p.kernel, lattice=p.lattice, h_over_dp=p.h_over_dp,
                                     rho_ratio=p.rho_ratio)
    X, b, pred, kk, direction = predictions(p, kvec, mass)
    w2 = pred["omega2_full_local" if p.local_R else "omega2_full_frozen"]
    T = 2 * np.pi / np.sqrt(w2) if w2 > 0 else 1.0 / np.sqrt(-w2)
    dt = T / p.steps_per_period
    t_end = p.periods * T
    phase = r0 @ kvec
    shape_fn = np.cos(phase)
    xi = p.amplitude * shape_fn[:, None] * X[None, :]
    x = r0 + xi
    N = r0.shape[0]
    eos = EquationOfState(eos="tait", rho0=1.0, c0=1.0, gamma=p.gamma)
    P_bar = float(dispersion.get_eos("tait").pressure(p.rho_ratio, gamma=p.gamma))
    fields = {"x": x, "v": np.zeros_like(x), "rho": np.full(N, p.rho_ratio),
              "m": np.full(N, mass), "h": np.full(N, p.h_over_dp),
              "P_R": np.full(N, P_bar), "rho_R": np.full(N, p.rho_ratio)}
    state = State(fields, box=box)
    mom = Momentum(eps=p.eps, n=p.n, h_over_dp=p.h_over_dp, positive_term=p.positive_term,
                   R_from="local" if p.local_R else "frozen")
    if p.density == "continuity":
        rho_init = Model(kernel=p.kernel, dim=dim, terms=(SummationDensity(),)).rates(state)
        state = state.replace(rho=rho_init.derived["rho"])
        dens = ContinuityDensity()
    else:
        dens = SummationDensity()
    model = Model(kernel=p.kernel, dim=dim, terms=(dens, eos, mom), skin=SKIN)
    norm = float(np.sum(shape_fn**2))

    def amplitude(state, ctx):
        disp = minimum_image(state.x - r0, box)
        return {"mode_amplitude": float(np.sum((disp @ X) * shape_fn) / norm)}

    run = {"integrator": p.integrator, "dt": dt, "t_end": t_end,
           "snapshot_times": np.linspace(0, t_end, p.snapshots + 1)}

    def finish(ds):
        t = ds.step_time.values
        a = ds.mode_amplitude.values
        fit = fit_omega2(t, a, omega2_guess=w2)
        ds.attrs.update({k: float(v) for k, v in pred.items()})
        ds.attrs.update({"omega2_measured": fit["omega2"], "omega2_measured_fd": fit["omega2_fd"],
                         "fit_residual": fit["residual"], "fit_form": fit["form"],
                         "k": kk, "kvec": kvec, "direction": np.atleast_1d(direction),
                         "polarisation": X, "branch_index": np.int32(b), "mass": mass,
                         "dt": dt, "t_end": t_end, "box": np.asarray(box)})
        E = ds.E_total.values
        scale = max(float(np.max(ds.E_kin.values)), 1e-300)
        ds.attrs["energy_drift_relative"] = float(np.max(np.abs(E - E[0])) / scale)
        Eb = ds.E_budget.values
        ds.attrs["energy_budget_relative"] = float(np.max(np.abs(Eb - Eb[0])) / scale)
        ds["r0"] = (("particle", "dim") if dim > 1 else ("particle",),
                    r0 if dim > 1 else r0[:, 0])
        return ds

    return Built(state, model, run, amplitude, finish,
                 {"n_particles": N, "mode_index": np.asarray(mode, np.int32)})
