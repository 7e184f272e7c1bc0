"""The full dynamical matrix D(k) equals the finite-difference Jacobian of the solver.

The solver's own terms (summation density with the mass of
``dispersion.summation_mass``, Tait EOS, momentum 2.1 with artificial pressure
2.3–2.9, R frozen at the unperturbed pressures or from the local pressure)
give the acceleration of a periodic lattice displaced by
ξ_a = δ e_c cos(k·r_a) and δ e_c sin(k·r_a).  Central differences in δ give the
linear response J; by linearity (J_cos + i J_sin) e^{−ik·r_a} = −D(k) e_c at
every particle a.  Asserted to 1e-6 relative to max|D|, for both
polarisations (every column e_c), several commensurate k and directions, on
square, hexagonal and simple-cubic lattices.
"""
import numpy as np
import pytest

import dispersion
from simulate.model import Model
from simulate.scenes.lattice_mode import lattice_positions, wavevector
from simulate.state import State
from simulate.terms import EquationOfState, Momentum, SummationDensity

H, N_EXP, GAMMA = 1.3, 4.0, 7.0
DELTA = 1e-5
TOL = 1e-6


def _setup(lattice, cells, rho_ratio, eps, R_from, positive_term=True):
    r0, box = lattice_positions(lattice, cells)
    mass = dispersion.summation_mass(kernel="cubic_spline", lattice=lattice, h_over_dp=H,
                                     rho_ratio=rho_ratio)
    P_bar = float(dispersion.get_eos("tait").pressure(rho_ratio, gamma=GAMMA))
    N, d = r0.shape
    model = Model(kernel="cubic_spline", dim=d, terms=(
        SummationDensity(), EquationOfState(eos="tait", gamma=GAMMA),
        Momentum(eps=eps, n=N_EXP, h_over_dp=H, positive_term=positive_term, R_from=R_from)))
    state = State({"x": r0, "v": np.zeros_like(r0), "rho": np.full(N, rho_ratio),
                   "m": np.full(N, mass), "h": np.full(N, H), "P_R": np.full(N, P_bar),
                   "rho_R": np.full(N, rho_ratio)}, box=box)
    return r0, box, mass, model, state


def _accel(model, state, r0, xi):
    return model.rates(state.replace(x=r0 + xi)).rates["v"]


def _direction(kvec):
    if kvec.size == 2:
        return float(np.arctan2(kvec[1], kvec[0]))
    if kvec.size == 1:
        return 0.0
    return kvec / np.linalg.norm(kvec)


CASES = [
    ("square", 8, (1, 0)), ("square", 8, (2, 1)), ("square", 8, (3, 3)), ("square", 8, (4, 0)),
    ("hexagonal", 8, (1, 0)), ("hexagonal", 8, (2, 1)), ("hexagonal", 8, (3, 4)),
    ("cubic", 6, (1, 0, 0)), ("cubic", 6, (2, 1, 1)),
]


@pytest.mark.parametrize("R_from", ["frozen", "local"])
@pytest.mark.parametrize("lattice,cells,mode", CASES)
def test_full_D_equals_solver_jacobian(lattice, cells, mode, R_from):
    rho_ratio, eps = 0.95, 0.3
    r0, box, mass, model, state = _setup(lattice, cells, rho_ratio, eps, R_from)
    # the perfect lattice: summation density is rho_bar, forces vanish
    ctx = model.rates(state)
    np.testing.assert_allclose(ctx.rho, rho_ratio, rtol=1e-12)
    assert np.max(np.abs(ctx.rates["v"])) < 1e-12
    kvec = wavevector(mode, box)
    kk = float(np.linalg.norm(kvec))
    D = dispersion.dynamical_matrix(kk, direction=_direction(kvec), local_R=(R_from == "local"),
                                    kernel="cubic_spline", lattice=lattice, h_over_dp=H,
                                    n=N_EXP, eps=eps, rho_ratio=rho_ratio, gamma=GAMMA,
                                    mass=mass).values
    d = r0.shape[1]
    phase = r0 @ kvec
    scale = np.max(np.abs(D))
    for c in range(d):                          # every polarisation column
        e = np.zeros(d)
        e[c] = 1.0
        J = []
        for shape in (np.cos(phase), np.sin(phase)):
            xi = DELTA * shape[:, None] * e[None, :]
            J.append((_accel(model, state, r0, xi) - _accel(model, state, r0, -xi))
                     / (2 * DELTA))
        Z = (J[0] + 1j * J[1]) * np.exp(-1j * phase)[:, None]       # (N, d), each = −D e_c
        err = np.max(np.abs(Z + D[:, c][None, :])) / scale
        assert err < TOL, (lattice, mode, R_from, c, err, D[:, c], Z[0])


def test_jacobian_detects_a_wrong_mass():
    """The comparison is sensitive: D built with m = ρ̄V instead of the summation mass
    disagrees with the solver by far more than the tolerance."""
    rho_ratio, eps = 0.95, 0.3
    r0, box, mass, model, state = _setup("square", 8, rho_ratio, eps, "frozen")
    kvec = wavevector((2, 1), box)
    D_wrong = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=_direction(kvec),
                                          local_R=False, lattice="square", h_over_dp=H, n=N_EXP,
                                          eps=eps, rho_ratio=rho_ratio, gamma=GAMMA).values
    phase = r0 @ kvec
    xi = DELTA * np.cos(phase)[:, None] * np.array([1.0, 0.0])
    Jc = (_accel(model, state, r0, xi) - _accel(model, state, r0, -xi)) / (2 * DELTA)
    xi = DELTA * np.sin(phase)[:, None] * np.array([1.0, 0.0])
    Js = (_accel(model, state, r0, xi) - _accel(model, state, r0, -xi)) / (2 * DELTA)
    Z = (Jc + 1j * Js) * np.exp(-1j * phase)[:, None]
    assert np.max(np.abs(Z[0] + D_wrong[:, 0])) / np.max(np.abs(D_wrong)) > 1e-4


@pytest.mark.parametrize("R_from", ["frozen", "local"])
@pytest.mark.parametrize("lattice,mode", [("square", (2, 1)), ("hexagonal", (2, 1))])
def test_full_D_equals_solver_jacobian_in_compression(lattice, mode, R_from):
    """ρ̄ > ρ₀: the 0.01 positive-pressure term (2.9) is the active branch of R."""
    rho_ratio, eps = 1.02, 0.2
    r0, box, mass, model, state = _setup(lattice, 8, rho_ratio, eps, R_from)
    kvec = wavevector(mode, box)
    D = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=_direction(kvec),
                                    local_R=(R_from == "local"), lattice=lattice, h_over_dp=H,
                                    n=N_EXP, eps=eps, rho_ratio=rho_ratio, gamma=GAMMA,
                                    mass=mass).values
    phase = r0 @ kvec
    for c in range(2):
        e = np.eye(2)[c]
        J = [(_accel(model, state, r0, DELTA * s[:, None] * e)
              - _accel(model, state, r0, -DELTA * s[:, None] * e)) / (2 * DELTA)
             for s in (np.cos(phase), np.sin(phase))]
        Z = (J[0] + 1j * J[1]) * np.exp(-1j * phase)[:, None]
        assert np.max(np.abs(Z + D[:, c][None, :])) / np.max(np.abs(D)) < TOL
