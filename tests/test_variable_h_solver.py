"""The naive reference equals the solver in every h mode it has (variable, grad-h).

``simulate.Model(h_factor=η)`` / ``Model(smoothing=VariableH(η))`` sets h_a = η(m/ρ_a)^{1/d},
the pair kernel W(r, (h_a + h_b)/2) and Δp_ab of f = h_ab/``Momentum.h_over_dp``
(``dp_follows_h=True``) or the fixed ``Momentum.dp`` (``False``); with summation density
it iterates h and ρ to the self-consistent pair in every evaluation (the reference's
``solve_variable_summation``); ``VariableH(η, lagged=True)`` keeps the one-pass form (h
from the state's density).  ``Model(smoothing=GradH(η))`` solves h_a and
ρ_a = Σ_b m W(r_ab, h_a) per particle and integrates the grad-h momentum equation.  At a
randomly perturbed, moving state (positions ±0.05Δp, density ±2 %, velocities ±0.1c₀)
the reference's accelerations, h, density and continuity rate equal the solver's to
1e-12 relative (measured ≤ 1e-13), so the FD-Jacobian proofs of
``test_variable_h_jacobian`` (the reference) and ``test_hmodes_solver_jacobian`` (the
solver) cover the same equations.  The lagged summation density maps, at fixed
positions, a density mode δρ e^{ik·r} to −λC(k) δρ e^{ik·r}, λ = h̄/(dρ̄),
C = m(S_h − ½C_h(k)), which the engine predicts (so the lag converges to the
self-consistent pair when |λC| < 1, and the iteration does).
"""
import numpy as np
import pytest
import sph_reference_hmodes as ref
from test_variable_h_jacobian import positions

from dispersion.kernels import get_kernel
from dispersion.lattices import get_lattice
from dispersion.variable_h import h_sums, h_tables, hmode_mass
from simulate.model import Model
from simulate.smoothing import GradH, VariableH
from simulate.state import State
from simulate.terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity

CASES = [("chain", 16, 1.5, "linear", 0.5), ("square", 8, 1.3, "tait", 0.95),
         ("hexagonal", 8, 1.3, "tait", 0.97)]


def _state_and_model(lattice, cells, h, eos, rho, density, R_from, seed=3, rule="variable",
                     follows=True):
    x0, box = positions(lattice, cells)
    N, d = x0.shape
    rng = np.random.default_rng(seed)
    m = rho * (np.sqrt(3) / 2 if lattice == "hexagonal" else 1.0)
    eta = h * (rho / m) ** (1 / d)
    x = np.mod(x0 + 0.05 * rng.uniform(-1, 1, x0.shape), box)
    v = 0.1 * rng.uniform(-1, 1, x0.shape)
    rho_s = rho * (1 + 0.02 * rng.uniform(-1, 1, N))
    P_R = ref.pressure(rho_s[::-1], eos, 7.0)
    state = State({"x": x, "v": v, "rho": rho_s, "m": np.full(N, m), "h": np.full(N, h),
                   "P_R": P_R, "rho_R": rho_s[::-1].copy()}, box=tuple(box))
    dens = ContinuityDensity() if density == "continuity" else SummationDensity()
    smoothing = {"variable": VariableH(eta), "lagged": VariableH(eta, lagged=True),
                 "grad_h": GradH(eta)}[rule]
    model = Model(kernel="cubic_spline", dim=d, smoothing=smoothing, terms=(
        dens, EquationOfState(eos=eos, gamma=7.0),
        Momentum(eps=0.3, n=4.0, h_over_dp=h, R_from=R_from, dp_follows_h=follows,
                 dp=None if follows else 1.0)))
    return state, model, m, eta, box


RULES = [("variable", "continuity"), ("variable", "summation"), ("lagged", "summation"),
         ("grad_h", "summation")]


@pytest.mark.parametrize("follows", [True, False])
@pytest.mark.parametrize("R_from", ["local", "frozen"])
@pytest.mark.parametrize("rule,density", RULES)
@pytest.mark.parametrize("lattice,cells,h,eos,rho", CASES)
def test_reference_equals_solver_rates(lattice, cells, h, eos, rho, rule, density, R_from,
                                       follows):
    state, model, m, eta, box = _state_and_model(lattice, cells, h, eos, rho, density, R_from,
                                                 rule=rule, follows=follows)
    ctx = model.rates(state)
    R_state = (state.P_R, state.rho_R) if R_from == "frozen" else None
    rho_in = state.rho
    if rule == "variable" and density == "summation":      # the self-consistent pair
        rho_in = ref.solve_variable_summation(state.x, state.rho, m=m, box=box, eta=eta)
    a, rho_used, h_used = ref.rates(state.x, rho_in, m=m, box=box,
                                    h_mode="grad_h" if rule == "grad_h" else "variable",
                                    eta=eta, density=density, eta_f=h, dp_f=1.0,
                                    dp_follows_h=follows, eps=0.3, n=4.0, eos=eos, gamma=7.0,
                                    R_state=R_state)
    np.testing.assert_allclose(ctx.h, h_used, rtol=1e-13)
    np.testing.assert_allclose(ctx.rho, rho_used, rtol=1e-13)
    scale = np.max(np.abs(a))
    assert np.max(np.abs(ctx.rates["v"] - a)) < 1e-12 * scale
    if density == "continuity":
        drho = ref.continuity_rate(state.x, state.v, h_used, m=m, box=box)
        assert np.max(np.abs(ctx.rates["rho"] - drho)) < 1e-12 * np.max(np.abs(drho))
    if rule == "grad_h":                                  # Ω_a of (G2)
        _, r, _ = ref.geometry(state.x, box)
        np.testing.assert_allclose(ctx.aux["omega"], ref.omega(r, h_used, rho_used, m=m,
                                                               dim=state.dim), rtol=1e-13)


@pytest.mark.parametrize("lattice,cells,h,eos,rho", CASES)
def test_lagged_summation_contracts_as_the_engine_predicts(lattice, cells, h, eos, rho):
    """One solver evaluation at fixed (perfect-lattice) positions maps a density mode of
    the state to −λC(k) times itself, C(k) = m(S_h − ½C_h(k)) from dispersion.variable_h."""
    x0, box = positions(lattice, cells)
    N, d = x0.shape
    ker, lat = get_kernel("cubic_spline"), get_lattice(lattice)
    m = float(hmode_mass(ker, lat, h, rho))
    eta = h * (rho / m) ** (1 / d)
    model = Model(kernel="cubic_spline", dim=d, smoothing=VariableH(eta, lagged=True),
                  terms=(SummationDensity(), EquationOfState(eos=eos, gamma=7.0),
                         Momentum(eps=0.3, n=4.0, h_over_dp=h)))
    mode = (3,) if d == 1 else (2, 1)
    kvec = 2 * np.pi * np.asarray(mode, float) / box
    off = lat.offsets(ker.radius * h)
    hs = h_sums(kvec[None], off, h_tables(ker, d, off, np.array([h]), np.array([4.0])))
    factor = -(h / (d * rho)) * m * (hs.Sh[0, 0] - 0.5 * hs.Ch[0, 0])
    amp = 1e-6
    out = []
    for s in (1, -1):
        rho_s = rho * (1 + s * amp * np.cos(x0 @ kvec))
        st = State({"x": x0, "v": np.zeros_like(x0), "rho": rho_s, "m": np.full(N, m),
                    "h": np.full(N, h)}, box=tuple(box))
        out.append(model.rates(st).rho)
    ratio = (out[0] - out[1]) / (2 * amp * rho * np.cos(x0 @ kvec))
    sel = np.abs(np.cos(x0 @ kvec)) > 0.3
    np.testing.assert_allclose(ratio[sel], factor, rtol=1e-6, atol=1e-9)
    assert abs(factor) < 1                  # the lag converges for this mode
