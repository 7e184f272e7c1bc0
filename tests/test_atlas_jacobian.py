"""The engine's D(k) for the positive-pressure EOS and the new kernels equals the
finite-difference Jacobian of the solver's acceleration, on 2D and 3D lattices.

``simulate.Model`` with summation density (mass from :func:`dispersion.summation_mass`),
the polytropic (ideal gas, γ = 5/3) or isothermal EOS, momentum (2.1) with artificial
pressure (ε = 0.3, n = 4, the 0.01 term (2.9) on — active, since P̄ > 0 — or off), the
quartic M5, Wendland C2/C4/C6 and the Gaussian, h fixed or grad-h
(:class:`simulate.smoothing.GradH`), on square, hexagonal, simple-cubic and bcc periodic
supercells.  Central differences (δ = 1e-5) of the accelerations of the displacements
δ e_c cos(k·r_a), δ e_c sin(k·r_a) give (J_cos + i J_sin) e^{−ik·r_a} = −D(k) e_c at
every particle: asserted to 1e-6 of max|D| for every polarisation column (as
tests/test_jacobian.py does for Tait and the cubic spline).
"""
import numpy as np
import pytest

import dispersion
from dispersion.variable_h import eta_of
from simulate.model import Model
from simulate.scenes.lattice_mode import wavevector
from simulate.smoothing import GradH
from simulate.state import State
from simulate.terms import EquationOfState, Momentum, SummationDensity

DELTA, TOL, EPS, N_EXP, H = 1e-5, 1e-6, 0.3, 4.0, 1.2
GAMMA = {"polytropic": 5.0 / 3.0, "isothermal": 1.0}

# lattice, cells, mode, kernel, eos, rho_ratio, h_mode, R_from, positive_term
CASES = [
    ("square", 8, (2, 1), "quartic", "polytropic", 1.0, "fixed", "frozen", False),
    ("square", 8, (3, 1), "gaussian", "polytropic", 0.9, "fixed", "local", True),
    ("hexagonal", 8, (2, 1), "wendland_c4", "isothermal", 1.1, "fixed", "local", True),
    ("square", 8, (2, 2), "wendland_c2", "isothermal", 1.0, "grad_h", "local", True),
    ("hexagonal", 8, (1, 3), "quartic", "polytropic", 1.05, "grad_h", "frozen", False),
    ("cubic", 7, (2, 1, 0), "quartic", "polytropic", 1.0, "fixed", "local", True),
    ("cubic", 6, (1, 1, 1), "wendland_c6", "isothermal", 0.95, "grad_h", "local", True),
    pytest.param(("bcc", 10, (1, 2, 1), "wendland_c2", "polytropic", 1.0, "fixed", "frozen",
                  False), marks=pytest.mark.slow, id="bcc-wendland_c2-polytropic"),  # N = 1000
]


def _run(lattice, cells, mode, kernel, eos, rho, h_mode, R_from, positive_term):
    lat = dispersion.get_lattice(lattice)
    r0, box = lat.supercell(cells)
    N, d = r0.shape
    gamma = GAMMA[eos]
    m = dispersion.summation_mass(kernel=kernel, lattice=lattice, h_over_dp=H, rho_ratio=rho)
    P = float(dispersion.get_eos(eos).pressure(rho, gamma=gamma))
    rule = GradH(float(eta_of(H, m, rho, d))) if h_mode == "grad_h" else None
    model = Model(kernel=kernel, dim=d, smoothing=rule, terms=(
        SummationDensity(), EquationOfState(eos=eos, gamma=gamma),
        Momentum(eps=EPS, n=N_EXP, h_over_dp=H, positive_term=positive_term, R_from=R_from)))
    fields = {"v": np.zeros_like(r0), "rho": np.full(N, rho), "m": np.full(N, m),
              "h": np.full(N, H), "P_R": np.full(N, P), "rho_R": np.full(N, rho)}

    def accel(xi):
        return model.rates(State(dict(fields, x=r0 + xi), box=box)).rates["v"]

    assert np.max(np.abs(accel(np.zeros_like(r0)))) < 1e-12      # the lattice is at rest
    kvec = wavevector(mode, box)
    direction = kvec / np.linalg.norm(kvec) if d == 3 else float(np.arctan2(kvec[1], kvec[0]))
    hopt = dict(h_mode="grad_h", density="summation") if h_mode == "grad_h" else {}
    D = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=direction,
                                    kernel=kernel, lattice=lattice, h_over_dp=H, n=N_EXP,
                                    eps=EPS, rho_ratio=rho, gamma=gamma, eos=eos, mass=m,
                                    positive_term=positive_term,
                                    local_R=R_from == "local", **hopt).values
    phase = r0 @ kvec
    worst = 0.0
    for c in range(d):
        e = np.eye(d)[c]
        J = [(accel(DELTA * s[:, None] * e) - accel(-DELTA * s[:, None] * e)) / (2 * DELTA)
             for s in (np.cos(phase), np.sin(phase))]
        Z = (J[0] + 1j * J[1]) * np.exp(-1j * phase)[:, None]
        worst = max(worst, float(np.max(np.abs(Z + D[:, c][None, :])) / np.max(np.abs(D))))
    return worst, D


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[3]}-{c[4]}-{c[6]}")
def test_D_equals_the_solver_jacobian(case):
    err, _ = _run(*case)
    assert err < TOL, err


def test_jacobian_tells_the_eos_apart():
    """Negative control: the isothermal D does not fit the polytropic solver (same ρ̄)."""
    lattice, cells, mode, kernel = "square", 8, (2, 1), "quartic"
    _, D_iso = _run(lattice, cells, mode, kernel, "isothermal", 1.0, "fixed", "frozen", False)
    _, D_pol = _run(lattice, cells, mode, kernel, "polytropic", 1.0, "fixed", "frozen", False)
    assert np.max(np.abs(D_iso - D_pol)) / np.max(np.abs(D_pol)) > 1e-2
