"""Variable-h and grad-h D(k) equal the finite-difference Jacobian of an independent SPH code.

The reference (``tests/sph_reference_hmodes.py``, written from the equations, no import of
``simulate`` or of the engine) gives the acceleration of a periodic lattice displaced by
ξ_a = δ e_c cos(k·r_a) and δ e_c sin(k·r_a); central differences in δ (δ = 1e-5 Δp: the
truncation error is O(δ²) ≈ 1e-10 relative, the round-off ≈ 1e-16/δ ≈ 1e-11; the
h and ρ solves converge to 1e-15) give J, and (J_cos + i J_sin) e^{−ik·r_a} = −D(k) e_c
at every particle a.  Asserted to 1e-6 relative to max|D| for both polarisations on
chain (linear EOS, h = 1.5), square and hexagonal lattices (Tait, h = 1.3), R frozen and
local, in tension and compression, for ``variable`` (continuity and summation density,
Δp of f following h or fixed) and ``grad_h`` (both Δp rules), at two k each.  The
fixed-h D fails the same Jacobians by a wide margin (negative control).
"""
import numpy as np
import pytest
import sph_reference_hmodes as ref

import dispersion

DELTA = 1e-5
TOL = 1e-6
GAMMA, N_EXP, EPS = 7.0, 4.0, 0.3

# lattice: (cells, h/Δp, eos, (tension ρ̄, compression ρ̄), two commensurate modes)
LATTICES = {
    "chain": (16, 1.4, "linear", (0.5, 1.2), ((4,), (7,))),
    "square": (8, 1.3, "tait", (0.95, 1.02), ((2, 1), (3, 3))),
    "hexagonal": (8, 1.3, "tait", (0.95, 1.02), ((2, 1), (1, 3))),
}
MODES = [("variable", "continuity", True), ("variable", "continuity", False),
         ("variable", "summation", True), ("variable", "summation", False),
         ("grad_h", "summation", True), ("grad_h", "summation", False)]


def positions(lattice, cells):
    """Perfect lattice with nearest-neighbour spacing 1 and its periodic box."""
    if lattice == "chain":
        return np.arange(cells, dtype=float)[:, None], np.array([float(cells)])
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    if lattice == "square":
        return np.stack([i.ravel(), j.ravel()], -1).astype(float), np.array([cells, cells], float)
    x, y = i + 0.5 * (j % 2), j * np.sqrt(3) / 2
    return np.stack([x.ravel(), y.ravel()], -1), np.array([cells, cells * np.sqrt(3) / 2])


def _direction(kvec):
    return 0.0 if kvec.size == 1 else float(np.arctan2(kvec[1], kvec[0]))


class Case:
    """One lattice at one ρ̄ for one h mode: the reference's accelerations a(ξ)."""

    def __init__(self, lattice, rho, h_mode, density, follows, R_from, eps=EPS):
        cells, h, eos, _, _ = LATTICES[lattice]
        self.lattice, self.h, self.eos, self.rho = lattice, h, eos, rho
        self.h_mode, self.density, self.follows, self.R_from, self.eps = (
            h_mode, density, follows, R_from, eps)
        self.x0, self.box = positions(lattice, cells)
        N, d = self.x0.shape
        self.d = d
        _, r, _ = ref.geometry(self.x0, self.box)
        if density == "summation":         # the unperturbed summation density is ρ̄
            self.m = rho / np.sum(ref.cubic_W(r[0], h, d))
        else:
            self.m = rho * (np.sqrt(3) / 2 if lattice == "hexagonal" else 1.0)
        self.eta = h * (rho / self.m) ** (1.0 / d)
        P = float(ref.pressure(rho, eos, GAMMA))
        self.R_state = None if R_from == "local" else (np.full(N, P), np.full(N, rho))

    def accel(self, xi):
        x = self.x0 + xi
        N = x.shape[0]
        kw = dict(m=self.m, box=self.box, h_mode=self.h_mode, eta=self.eta, h_fixed=self.h,
                  density=self.density, eta_f=self.h, dp_f=1.0, dp_follows_h=self.follows,
                  eps=self.eps, n=N_EXP, eos=self.eos, gamma=GAMMA, R_state=self.R_state)
        if self.h_mode == "variable" and self.density == "summation":
            rho_s = ref.solve_variable_summation(x, np.full(N, self.rho), m=self.m,
                                                 box=self.box, eta=self.eta)
        elif self.density == "continuity":
            rho_s = ref.continuity_density(self.x0, xi, self.rho, m=self.m, box=self.box,
                                           h=self.h)
        else:
            rho_s = np.full(N, self.rho)
        a, rho, _ = ref.rates(x, rho_s, **kw)
        return a, rho

    def response(self, kvec):
        """Z (N, d, d): column c is (J_cos + i J_sin) e^{−ik·r} for polarisation e_c."""
        phase = self.x0 @ kvec
        Z = np.empty((self.x0.shape[0], self.d, self.d), complex)
        for c in range(self.d):
            e = np.eye(self.d)[c]
            J = [(self.accel(DELTA * s[:, None] * e)[0] - self.accel(-DELTA * s[:, None] * e)[0])
                 / (2 * DELTA) for s in (np.cos(phase), np.sin(phase))]
            Z[:, :, c] = (J[0] + 1j * J[1]) * np.exp(-1j * phase)[:, None]
        return Z

    def engine(self, kvec, h_mode=None, density=None):
        hm = self.h_mode if h_mode is None else h_mode
        return dispersion.dynamical_matrix(
            float(np.linalg.norm(kvec)), direction=_direction(kvec), h_mode=hm,
            density=self.density if density is None else density, dp_follows_h=self.follows,
            local_R=self.R_from == "local", lattice=self.lattice, h_over_dp=self.h, n=N_EXP,
            eps=self.eps, rho_ratio=self.rho, gamma=GAMMA, eos=self.eos,
            mass=self.m if hm == "fixed" else None).values


def relative_error(Z, D):
    return float(np.max(np.abs(Z + D[None, :, :])) / np.max(np.abs(D)))


@pytest.mark.parametrize("R_from", ["frozen", "local"])
@pytest.mark.parametrize("h_mode,density,follows", MODES)
@pytest.mark.parametrize("lattice", list(LATTICES))
def test_hmode_D_equals_reference_jacobian(lattice, h_mode, density, follows, R_from):
    _, _, _, rhos, kmodes = LATTICES[lattice]
    for rho in rhos:                                         # tension and compression
        case = Case(lattice, rho, h_mode, density, follows, R_from)
        a0, rho0 = case.accel(np.zeros_like(case.x0))
        assert np.max(np.abs(a0)) < 1e-12                    # the perfect lattice is at rest
        np.testing.assert_allclose(rho0, rho, rtol=1e-13)    # ... at density ρ̄
        for mode in kmodes:
            kvec = 2 * np.pi * np.asarray(mode, float) / case.box
            D = case.engine(kvec)
            err = relative_error(case.response(kvec), D)
            assert err < TOL, (lattice, rho, mode, err, D)


@pytest.mark.parametrize("lattice", list(LATTICES))
def test_fixed_h_D_fails_the_variable_h_jacobian(lattice):
    """Negative control: the variable-h Jacobian (continuity, R local, tension) differs from
    today's fixed-h D by more than 5e-2 relative, and from the summation-density D too
    (measured 0.096 / 0.11 / 0.96 and 0.20 / 0.18 / 1.35 on square / hexagonal / chain)."""
    _, _, _, (rho, _), (mode, _) = LATTICES[lattice]
    case = Case(lattice, rho, "variable", "continuity", True, "local")
    kvec = 2 * np.pi * np.asarray(mode, float) / case.box
    Z = case.response(kvec)
    assert relative_error(Z, case.engine(kvec)) < TOL
    assert relative_error(Z, case.engine(kvec, h_mode="fixed")) > 5e-2
    assert relative_error(Z, case.engine(kvec, density="summation")) > 5e-2


def test_fixed_h_reference_matches_todays_engine():
    """The reference with h fixed reproduces today's D (tying it to the tested engine)."""
    case = Case("square", 0.95, "fixed", "continuity", True, "local")
    kvec = 2 * np.pi * np.array([2.0, 1.0]) / case.box
    D = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=_direction(kvec),
                                    lattice="square", h_over_dp=case.h, n=N_EXP, eps=EPS,
                                    rho_ratio=0.95, gamma=GAMMA).values
    assert relative_error(case.response(kvec), D) < TOL


@pytest.mark.parametrize("h_mode,density", [("variable", "continuity"), ("grad_h", "summation")])
def test_chain_at_h_1_5_support_edge(h_mode, density):
    """The reported chain, h = 1.5 m/ρ_a: the third neighbour sits on the support edge r = 2h,
    where the pair force ∝ (2 − q)² has a jump in its second derivative, so central
    differences are only O(δ) there (measured 5e-5 at δ = 1e-5, 6e-7 at 1e-7; round-off
    stops the decrease below): δ = 1e-7 and 2e-6 here; the clean 1e-6 tests use h = 1.4."""
    global DELTA
    saved, DELTA = DELTA, 1e-7
    try:
        for R_from in ("frozen", "local"):
            case = Case("chain", 0.5, h_mode, density, True, R_from)
            case.h = 1.5
            _, r, _ = ref.geometry(case.x0, case.box)
            if density == "summation":
                case.m = 0.5 / np.sum(ref.cubic_W(r[0], 1.5, 1))
            case.eta = 1.5 * (0.5 / case.m)
            kvec = 2 * np.pi * np.array([4.0]) / case.box          # k = π/2
            assert relative_error(case.response(kvec), case.engine(kvec)) < 2e-6
    finally:
        DELTA = saved


@pytest.mark.parametrize("h_mode,density", [("variable", "continuity"), ("grad_h", "summation")])
def test_hexagonal_dp_of_f_is_h_over_eta(h_mode, density):
    """Δp_ab = h_ab/η literally (η_f = η, the solver's h_factor): on the hexagonal lattice
    that is the mean spacing (m/ρ̄)^{1/2} ≠ the nearest-neighbour distance, i.e. the
    engine's ``dp_f`` = h̄/η ≈ 0.93 (continuity) — the f̄ of the base sums changes too."""
    case = Case("hexagonal", 0.95, h_mode, density, True, "local")
    dp_f = case.h / case.eta
    kvec = 2 * np.pi * np.array([2.0, 1.0]) / case.box
    N = case.x0.shape[0]

    def accel(xi):
        x = case.x0 + xi
        rho_s = (ref.continuity_density(case.x0, xi, case.rho, m=case.m, box=case.box, h=case.h)
                 if density == "continuity" else np.full(N, case.rho))
        return ref.rates(x, rho_s, m=case.m, box=case.box, h_mode=h_mode, eta=case.eta,
                         density=density, eta_f=case.eta, dp_follows_h=True, eps=EPS, n=N_EXP,
                         eos="tait", gamma=GAMMA)[0]

    case.accel = lambda xi: (accel(xi), None)
    D = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=_direction(kvec),
                                    h_mode=h_mode, density=density, dp_f=dp_f,
                                    lattice="hexagonal", h_over_dp=case.h, n=N_EXP, eps=EPS,
                                    rho_ratio=case.rho, gamma=GAMMA).values
    assert abs(dp_f - 1) > 0.05
    assert relative_error(case.response(kvec), D) < TOL
    D1 = dispersion.dynamical_matrix(float(np.linalg.norm(kvec)), direction=_direction(kvec),
                                     h_mode=h_mode, density=density, lattice="hexagonal",
                                     h_over_dp=case.h, n=N_EXP, eps=EPS, rho_ratio=case.rho,
                                     gamma=GAMMA).values
    assert relative_error(case.response(kvec), D1) > 1e-3         # dp_f = 1 is another model


def agreement_table():
    """Largest relative error per lattice and h mode over ρ̄, k, R rule (for the report)."""
    rows = []
    for lattice, (_, _, _, rhos, kmodes) in LATTICES.items():
        for h_mode, density, follows in MODES:
            worst = 0.0
            for R_from in ("frozen", "local"):
                for rho in rhos:
                    case = Case(lattice, rho, h_mode, density, follows, R_from)
                    for mode in kmodes:
                        kvec = 2 * np.pi * np.asarray(mode, float) / case.box
                        worst = max(worst, relative_error(case.response(kvec), case.engine(kvec)))
            rows.append((lattice, h_mode, density, follows, worst))
    return rows


if __name__ == "__main__":                    # python tests/test_variable_h_jacobian.py
    for row in agreement_table():
        print("{:10s} {:9s} {:11s} dp_follows_h={!s:5s} max rel. error {:.2e}".format(*row))
