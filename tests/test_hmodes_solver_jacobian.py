"""The solver's h modes are what the variable-h D(k) linearises: FD Jacobian of the real rates.

``simulate.Model`` on a periodic lattice (chain: linear EOS, h̄ = 1.4, ρ̄ = 0.5; square and
hexagonal: Tait γ = 7, h̄ = 1.3, ρ̄ = 0.95 and one compression case ρ̄ = 1.02), ε = 0.3,
n = 4, in every h mode —

* ``fixed`` (the state's h, summation and continuity density: chain only here, the 2D
  lattices are ``tests/test_jacobian.py``);
* ``variable`` (:class:`simulate.smoothing.VariableH`: h_a = η(m/ρ_a)^{1/d}, pair mean
  h_ab), continuity density (3.2) and summation density (h and ρ iterated to the fixed
  point in each evaluation);
* ``grad_h`` (:class:`simulate.smoothing.GradH` + the grad-h momentum equation) —

with Δp of f following h (``dp_follows_h=True``, Δp_ab = h_ab/h̄) or fixed at the lattice
spacing (``False``, ``dp=1``), R frozen and local.  The lattice is displaced by
ξ_a = δ e_c cos(k·r_a) and δ e_c sin(k·r_a); central differences in δ = 1e-5 (truncation
O(δ²) ≈ 1e-10, round-off ≈ 1e-11 relative; the h solves converge to 1e-14 / below
round-off) give J, and (J_cos + i J_sin) e^{−ik·r_a} = −D(k) e_c at every particle,
asserted to 1e-6 relative to max|D|, D from the public engine
(:func:`dispersion.dynamical_matrix` with the same ``h_mode``).  For continuity density
the state's ρ is what (3.2) integrates to at first order from the lattice at rest: ρ̄ + the solver's own
continuity rate with velocities ξ (exactly linear in ξ).  Negative control: the fixed-h
D fails the variable-h Jacobians (> 5e-2).  ``python tests/test_hmodes_solver_jacobian.py``
prints the worst error per lattice and mode.
"""
import numpy as np
import pytest

import dispersion
from dispersion.variable_h import eta_of
from simulate.model import Model
from simulate.scenes.lattice_mode import lattice_positions, wavevector
from simulate.smoothing import GradH, VariableH
from simulate.state import State
from simulate.terms import ContinuityDensity, EquationOfState, Momentum, SummationDensity

DELTA, TOL, EPS, N_EXP, GAMMA = 1e-5, 1e-6, 0.3, 4.0, 7.0
# lattice: cells, h̄, eos, ρ̄, mode
LATTICES = {"chain": (16, 1.4, "linear", 0.5, (4,)),
            "square": (8, 1.3, "tait", 0.95, (2, 1)),
            "hexagonal": (8, 1.3, "tait", 0.95, (2, 1))}
MODES = [("variable", "continuity"), ("variable", "summation"), ("grad_h", "summation")]


class Lattice:
    """One lattice in one h mode: the solver's accelerations a(ξ) and the engine's D."""

    def __init__(self, lattice, h_mode, density, follows, R_from, *, rho=None, cells=None):
        c0, self.h, self.eos, r0_, self.mode = LATTICES[lattice]
        self.lattice, self.rho = lattice, r0_ if rho is None else rho
        self.h_mode, self.density, self.follows, self.R_from = h_mode, density, follows, R_from
        self.r0, self.box = lattice_positions(lattice, cells or c0)
        N, d = self.r0.shape
        self.d = d
        self.m = dispersion.summation_mass(lattice=lattice, h_over_dp=self.h,
                                           rho_ratio=self.rho)
        eta = float(eta_of(self.h, self.m, self.rho, d))
        rule = {"fixed": None, "variable": VariableH(eta), "grad_h": GradH(eta)}[h_mode]
        eos = EquationOfState(eos=self.eos, gamma=GAMMA)
        mom = Momentum(eps=EPS, n=N_EXP, h_over_dp=self.h, dp_follows_h=follows,
                       dp=None if follows else 1.0, R_from=R_from)
        dens = ContinuityDensity() if density == "continuity" else SummationDensity()
        self.model = Model(kernel="cubic_spline", dim=d, smoothing=rule, terms=(dens, eos, mom))
        P = float(dispersion.get_eos(self.eos).pressure(self.rho, gamma=GAMMA))
        self.fields = {"v": np.zeros_like(self.r0), "rho": np.full(N, self.rho),
                       "m": np.full(N, self.m), "h": np.full(N, self.h),
                       "P_R": np.full(N, P), "rho_R": np.full(N, self.rho)}
        if density == "continuity":            # dρ/dt at the lattice with v = ξ, ξ = e_0
            lin = Model(kernel="cubic_spline", dim=d, terms=(ContinuityDensity(), eos, mom))
            self._cont = lambda xi: lin.rates(State(
                {**self.fields, "x": self.r0, "v": xi}, box=self.box)).rates["rho"]

    def state(self, xi):
        f = dict(self.fields, x=self.r0 + xi)
        if self.density == "continuity":
            f["rho"] = self.rho + self._cont(xi)
        return State(f, box=self.box)

    def accel(self, xi):
        return self.model.rates(self.state(xi)).rates["v"]

    def response(self, kvec):
        """(N, d, d): column c is (J_cos + i J_sin) e^{−ik·r} for polarisation e_c."""
        phase = self.r0 @ kvec
        Z = np.empty((self.r0.shape[0], self.d, self.d), complex)
        for c in range(self.d):
            e = np.eye(self.d)[c]
            J = [(self.accel(DELTA * s[:, None] * e) - self.accel(-DELTA * s[:, None] * e))
                 / (2 * DELTA) for s in (np.cos(phase), np.sin(phase))]
            Z[:, :, c] = (J[0] + 1j * J[1]) * np.exp(-1j * phase)[:, None]
        return Z

    def engine(self, kvec, h_mode=None):
        d = kvec.size
        direction = 0.0 if d == 1 else float(np.arctan2(kvec[1], kvec[0]))
        return dispersion.dynamical_matrix(
            float(np.linalg.norm(kvec)), direction=direction,
            h_mode=h_mode or self.h_mode, density=self.density, dp_follows_h=self.follows,
            local_R=self.R_from == "local", lattice=self.lattice, h_over_dp=self.h,
            n=N_EXP, eps=EPS, rho_ratio=self.rho, gamma=GAMMA, eos=self.eos,
            mass=self.m).values


def relative_error(Z, D):
    return float(np.max(np.abs(Z + D[None, :, :])) / np.max(np.abs(D)))


def _check(case, kvec=None):
    a0 = case.accel(np.zeros_like(case.r0))
    assert np.max(np.abs(a0)) < 1e-12                  # the perfect lattice is at rest
    kvec = wavevector(case.mode, case.box) if kvec is None else kvec
    return relative_error(case.response(kvec), case.engine(kvec))


@pytest.mark.parametrize("R_from", ["frozen", "local"])
@pytest.mark.parametrize("follows", [True, False])
@pytest.mark.parametrize("h_mode,density", MODES)
@pytest.mark.parametrize("lattice", list(LATTICES))
def test_solver_jacobian_equals_hmode_D(lattice, h_mode, density, follows, R_from):
    err = _check(Lattice(lattice, h_mode, density, follows, R_from))
    assert err < TOL, err


@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_fixed_h_chain_jacobian_equals_todays_D(density):
    assert _check(Lattice("chain", "fixed", density, True, "local")) < TOL


@pytest.mark.parametrize("h_mode,density", MODES)
def test_compression_and_second_k(h_mode, density):
    """Hexagonal lattice in compression (ρ̄ = 1.02, the (2.9) branch of R), k = (1, 3)."""
    case = Lattice("hexagonal", h_mode, density, True, "local", rho=1.02)
    assert _check(case, wavevector((1, 3), case.box)) < TOL


@pytest.mark.parametrize("lattice", ["chain", "square"])
def test_fixed_h_D_fails_the_variable_h_jacobian(lattice):
    """Negative control (the test can fail): the solver's variable-h Jacobian is not the
    fixed-h D."""
    case = Lattice(lattice, "variable", "continuity", True, "local")
    kvec = wavevector(case.mode, case.box)
    Z = case.response(kvec)
    assert relative_error(Z, case.engine(kvec)) < TOL
    assert relative_error(Z, case.engine(kvec, h_mode="fixed")) > 5e-2


def agreement_table():
    """Worst relative error per lattice and mode over Δp rule and R rule (for the docs)."""
    rows = []
    for lattice in LATTICES:
        for h_mode, density in [("fixed", "summation")] + MODES:
            worst = max(_check(Lattice(lattice, h_mode, density, fol, R))
                        for fol in (True, False) for R in ("frozen", "local")
                        if h_mode != "fixed" or fol)
            rows.append((lattice, h_mode, density, worst))
    return rows


if __name__ == "__main__":              # python tests/test_hmodes_solver_jacobian.py
    for row in agreement_table():
        print("{:10s} {:9s} {:11s} max rel. error {:.2e}".format(*row))
