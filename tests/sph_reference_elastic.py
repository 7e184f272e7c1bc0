"""Naive, self-contained elastic SPH rates: the oracle for the elastic D(k) and for the solver.

Written directly from the equations of Monaghan (2000) in the solver's conventions (docs/solver_core.md), with no
import from ``simulate`` or from the dispersion engine (only numpy): every pair of
particles is formed explicitly (O(N²) memory; meant for ≲ 500 particles).

Equations (a, b particles, ∇_a W_ab = W'(r_ab) x_ab/r_ab, x_ab = x_a − x_b minimum image):

* momentum (4.11) with the gradient ∇_a and σ = −P I + S (4.6):
  dv_a/dt = Σ_b m_b (σ_a/ρ_a² + σ_b/ρ_b² + (R_a + R_b) f_ab^n − Π_ab I)·∇_a W_ab,
  f_ab = W(r_ab)/W(Δp) (2.3), R by (4.12)–(4.13) (component rule, with 1/ρ_a²) or the
  principal-axis rule (Gray, Monaghan & Swift 2001), from the local σ_a, ρ_a or frozen
  at given (σ_R, ρ_R);
* continuity (3.2): dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab  (or summation density
  ρ_a = m_a W(0) + Σ_b m_b W_ab, then ``rho`` is not integrated);
* P = c₀²(ρ − ρ₀) (4.7) or Tait (2.2);
* velocity gradient (∂v^i/∂x^j)_a = Σ_b (m_b/ρ_b)(v_b^i − v_a^i) ∂W_ab/∂x_a^j,
  ε̇ = sym, Ω = antisym (4.9)–(4.10), and (4.8)
  dS/dt = 2μ(ε̇ − t_f I tr ε̇) + S Ωᵀ + Ω S;
* XSPH (4.14): dx_a/dt = v_a + ε_X Σ_b (m_b/ρ̄_ab)(v_b − v_a) W_ab, ρ̄_ab = (ρ_a + ρ_b)/2;
* Monaghan (1992) viscosity Π_ab = (−α c̄_ab μ_ab + β μ_ab²)/ρ̄_ab for approaching pairs,
  μ_ab = h v_ab·x_ab/(r_ab² + 0.01 h²) (off by default).

State layout (N particles in d = 1, 2, 3 dimensions), all float arrays:
``x`` (N, d) positions, ``v`` (N, d) velocities, ``rho`` (N,) densities, ``S`` (N, d, d)
deviatoric stress (symmetric, stored full); ``m`` (N,) masses.  :func:`rates` returns
the time derivatives under the same names.  Units: any consistent set; the tests use
Δp = ρ₀ = c₀ = 1 (lengths in Δp, stress and μ in ρ₀c₀², time in Δp/c₀).

The second half (:func:`lattice`, :func:`bloch_jacobian`, :func:`reduce_to_xi`) turns any
rate function with this layout into the Bloch-reduced Jacobian of a perfect periodic
lattice, and that into the dynamical matrix D of the ξ̃ = ∫δv dt system — the form the
dispersion engine predicts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIGMA_CUBIC = {1: 2.0 / 3.0, 2: 10.0 / (7.0 * np.pi), 3: 1.0 / np.pi}


def cubic_spline(r, h, d):
    """Cubic spline M4 kernel W(r, h) and dW/dr (Monaghan 2000, sec. 2), support 2h."""
    q = np.asarray(r, dtype=float) / h
    s = SIGMA_CUBIC[d] / h**d
    W = s * np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q)**3, 0.0))
    dW = (s / h) * np.where(q < 1, -3 * q + 2.25 * q**2, np.where(q < 2, -0.75 * (2 - q)**2, 0.0))
    return W, dW


@dataclass(frozen=True)
class ElasticParams:
    """Parameters of :func:`rates` (units as the state's)."""

    h: float = 1.5               # smoothing length
    dp: float = 1.0              # Δp of f = W(r)/W(Δp)
    mu: float = 0.22             # shear modulus
    trace_factor: float = 1 / 3  # t_f of (4.8)
    eps: float = 0.0             # artificial-stress coefficient ε
    n: float = 4.0               # exponent of f
    stress_rule: str = "component"   # "component" (4.13) or "principal"
    R_frozen: bool = False       # True: R from sigma_R, rho_R instead of the local state
    sigma_R: np.ndarray | None = None   # (N, d, d) total stress for the frozen R
    rho_R: np.ndarray | None = None     # (N,) density for the frozen R
    xsph: float = 0.0            # ε_X of (4.14)
    alpha: float = 0.0           # viscosity α
    beta: float = 0.0            # viscosity β
    eos: str = "linear"          # "linear" (4.7) or "tait" (2.2)
    rho0: float = 1.0
    c0: float = 1.0
    gamma: float = 7.0
    density: str = "continuity"  # or "summation"


def pressure(rho, p: ElasticParams):
    """P(ρ) and c² = dP/dρ."""
    if p.eos == "linear":
        return p.c0**2 * (rho - p.rho0), np.full_like(rho, p.c0**2)
    if p.eos == "tait":
        x = rho / p.rho0
        return (p.rho0 * p.c0**2 / p.gamma * (x**p.gamma - 1), p.c0**2 * x**(p.gamma - 1))
    raise ValueError(f"unknown eos {p.eos!r}")


def artificial_stress(sigma, rho, p: ElasticParams):
    """R_a (N, d, d): component rule (4.13) or principal-axis rule, from σ_a and ρ_a."""
    if p.stress_rule == "component":
        return -p.eps * np.where(sigma > 0, sigma, 0.0) / rho[:, None, None]**2
    if p.stress_rule == "principal":
        lam, Q = np.linalg.eigh(sigma)
        Rp = -p.eps * np.where(lam > 0, lam, 0.0) / rho[:, None]**2
        return np.einsum("aik,ak,ajk->aij", Q, Rp, Q)
    raise ValueError(f"unknown stress_rule {p.stress_rule!r}")


def pairs(x, box, h):
    """All-pairs geometry: x_ab (N, N, d) minimum image, r (N, N), W, ∇_a W (N, N, d)."""
    N, d = x.shape
    dx = x[:, None, :] - x[None, :, :]
    if box is not None:
        L = np.asarray(box, dtype=float)
        dx = dx - L * np.round(dx / L)
    r = np.sqrt(np.sum(dx**2, axis=-1))
    W, dW = cubic_spline(r, h, d)
    off = ~np.eye(N, dtype=bool)
    W = np.where(off, W, 0.0)
    gW = np.where(off[..., None], dW[..., None] * dx / np.where(r > 0, r, 1.0)[..., None], 0.0)
    return dx, r, W, gW


def rates(x, v, rho, S, m, p: ElasticParams, box=None):
    """Time derivatives of (x, v, rho, S); returns a dict with those keys (and ``rho_used``,
    the density the rates used: the state's, or the summation density)."""
    N, d = x.shape
    dx, r, W, gW = pairs(x, box, p.h)
    if p.density == "summation":
        W0, _ = cubic_spline(0.0, p.h, d)
        rho = m * W0 + W @ m
    elif p.density != "continuity":
        raise ValueError(f"unknown density {p.density!r}")
    P, c2 = pressure(rho, p)
    eye = np.eye(d)
    sigma = -P[:, None, None] * eye + S
    A = sigma / rho[:, None, None]**2                                  # σ_a/ρ_a²
    T = A[:, None] + A[None, :]                                        # (N, N, d, d)
    if p.eps != 0:
        if p.R_frozen:
            R = artificial_stress(np.asarray(p.sigma_R, float), np.asarray(p.rho_R, float), p)
        else:
            R = artificial_stress(sigma, rho, p)
        Wdp, _ = cubic_spline(p.dp, p.h, d)
        f_n = (W / Wdp) ** p.n
        T = T + (R[:, None] + R[None, :]) * f_n[..., None, None]
    vab = v[:, None, :] - v[None, :, :]                                # v_a − v_b
    if p.alpha != 0 or p.beta != 0:
        vr = np.sum(vab * dx, axis=-1)
        mu_ab = p.h * vr / (r**2 + 0.01 * p.h**2)
        c = np.sqrt(c2)
        cbar = 0.5 * (c[:, None] + c[None, :])
        rbar = 0.5 * (rho[:, None] + rho[None, :])
        Pi = np.where(vr < 0, (-p.alpha * cbar * mu_ab + p.beta * mu_ab**2) / rbar, 0.0)
        T = T - Pi[..., None, None] * eye
    acc = np.einsum("b,abij,abj->ai", m, T, gW)
    rho_dot = np.einsum("b,abi,abi->a", m, vab, gW)
    Lgrad = np.einsum("b,abi,abj->aij", m / rho, -vab, gW)             # Σ V_b (v_b − v_a) ⊗ ∇W
    edot = 0.5 * (Lgrad + np.swapaxes(Lgrad, 1, 2))
    Om = 0.5 * (Lgrad - np.swapaxes(Lgrad, 1, 2))
    tr = np.trace(edot, axis1=1, axis2=2)
    S_dot = (2 * p.mu * (edot - p.trace_factor * tr[:, None, None] * eye)
             + S @ np.swapaxes(Om, 1, 2) + Om @ S)
    x_dot = v.copy()
    if p.xsph != 0:
        rbar = 0.5 * (rho[:, None] + rho[None, :])
        x_dot = x_dot + p.xsph * np.einsum("b,ab,abi->ai", m, W / rbar, -vab)
    out = {"x": x_dot, "v": acc, "rho": rho_dot, "S": S_dot, "rho_used": rho}
    if p.density == "summation":
        out["rho"] = np.zeros(N)
    return out


# ------------------------------------------------------------------------ lattices, Bloch FD
def lattice(name, cells):
    """Perfect periodic lattice with nearest-neighbour spacing 1: positions (N, d), box (d,)
    and the particle volume.  ``hexagonal`` needs an even ``cells`` (rows shifted by ½)."""
    n = int(cells)
    if name == "chain":
        return np.arange(n, dtype=float)[:, None], np.array([float(n)]), 1.0
    if name == "square":
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        return np.stack([i.ravel(), j.ravel()], 1).astype(float), np.array([n, n], float), 1.0
    if name == "hexagonal":
        if n % 2:
            raise ValueError("hexagonal lattice needs an even number of rows")
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        xs = i.ravel() + 0.5 * (j.ravel() % 2)
        ys = j.ravel() * np.sqrt(3) / 2
        return np.stack([xs, ys], 1), np.array([n, n * np.sqrt(3) / 2]), np.sqrt(3) / 2
    if name == "cubic":
        g = np.meshgrid(*([np.arange(n)] * 3), indexing="ij")
        return np.stack([a.ravel() for a in g], 1).astype(float), np.full(3, float(n)), 1.0
    raise ValueError(f"unknown lattice {name!r}")


def sym_basis(d):
    """(p, q) index pairs p ≤ q of the symmetric stress components."""
    return [(p, q) for p in range(d) for q in range(p, d)]


def bloch_jacobian(rate_fn, x0, rho0, S0, kvec, *, delta=1e-5, tol=1e-7):
    """Bloch-reduced Jacobian of ``rate_fn(x, v, rho, S) -> dict`` at the uniform state
    (x0, v = 0, rho0, S0) for wavevector ``kvec`` (commensurate with the box).

    Each state component is perturbed by δ cos(k·x0) and δ sin(k·x0): central differences
    at δ and δ/2, Richardson-combined (2 J(δ/2) − J(δ)).  The combination is needed because
    lattice points can sit exactly on the kernel's support edge r = 2h (e.g. (3, 0) for
    h = 1.5Δp), where the cubic spline's W‴ jumps: there the plain central difference of
    the acceleration is only first order in δ (measured: error 1e-6 at δ = 1e-5 on the
    cubic lattice, ∝ δ), and the first-order term is exactly linear in δ > 0.
    the response Z_a = (J_cos + i J_sin) e^{−ik·x0_a} must be the same at every particle
    (checked to ``tol`` relative to max|J|; ValueError otherwise).  Returns the complex matrix J over
    the basis [x (d), v (d), rho (1), S (p ≤ q)] and the basis labels.
    """
    N, d = x0.shape
    v0 = np.zeros_like(x0)
    base = dict(x=x0, v=v0, rho=rho0, S=S0)
    labels = ([("x", i) for i in range(d)] + [("v", i) for i in range(d)] + [("rho", None)]
              + [("S", pq) for pq in sym_basis(d)])
    phase = x0 @ np.asarray(kvec, float)

    def perturbed(label, shape):
        f, c = label
        st = {k: np.array(v, dtype=float) for k, v in base.items()}
        if f in ("x", "v"):
            st[f][:, c] += shape
        elif f == "rho":
            st[f] += shape
        else:
            p, q = c
            st[f][:, p, q] += shape
            if p != q:
                st[f][:, q, p] += shape
        return st

    def read(out):
        cols = [out["x"][:, i] for i in range(d)] + [out["v"][:, i] for i in range(d)]
        cols += [out["rho"]] + [out["S"][:, p, q] for p, q in sym_basis(d)]
        return np.stack(cols, 1)                                        # (N, nbasis)

    nb = len(labels)
    J = np.zeros((nb, nb), dtype=complex)
    spread = np.zeros(nb)
    for col, lab in enumerate(labels):
        resp = []
        for shape in (np.cos(phase), np.sin(phase)):
            cd = []
            for dl in (delta, 0.5 * delta):
                hi = read(rate_fn(**perturbed(lab, dl * shape)))
                lo = read(rate_fn(**perturbed(lab, -dl * shape)))
                cd.append((hi - lo) / (2 * dl))
            resp.append(2 * cd[1] - cd[0])                             # Richardson
        Z = (resp[0] + 1j * resp[1]) * np.exp(-1j * phase)[:, None]      # (N, nb)
        J[:, col] = Z.mean(axis=0)
        spread[col] = np.max(np.abs(Z - J[:, col]))
    worst = float(np.max(spread) / np.max(np.abs(J)))
    if worst > tol:
        raise ValueError(f"the response is not a Bloch wave: spread {worst:.3g} of max|J| "
                         f"(column {labels[int(np.argmax(spread))]})")
    return J, labels


def reduce_to_xi(J, d):
    """D of ξ̃̈ = −D ξ̃ from the Bloch Jacobian at v = 0, using that only the rates of v
    depend on (x, ρ, S) and only the rates of (x, ρ, S) depend on v:
    X = C ξ̃, δρ = E_ρ ξ̃, δS = E_S ξ̃ with C = ∂ẋ/∂v, E = ∂(ρ̇, Ṡ)/∂v, and
    D = −(∂v̇/∂x C + ∂v̇/∂ρ E_ρ + ∂v̇/∂S E_S).  Also returns the largest |entry| of the blocks
    that must vanish (relative to max|J|)."""
    ix, iv = slice(0, d), slice(d, 2 * d)
    io = np.r_[0:d, 2 * d:J.shape[0]]                                   # x, rho, S
    C = J[ix, iv]
    E = J[2 * d:, iv]
    A_x = J[iv, ix]
    A_o = J[iv, 2 * d:]
    D = -(A_x @ C + A_o @ E)
    zero = max(np.max(np.abs(J[np.ix_(io, io)])), np.max(np.abs(J[iv, iv])))
    return D, zero / np.max(np.abs(J))
