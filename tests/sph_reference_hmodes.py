"""A naive, self-contained SPH rate function for a periodic lattice, for every h mode.

Written from the equations (docs/variable_h.md), independent of ``simulate`` and of the
dispersion engine: its own cubic spline (Monaghan 2000 sec. 2, 1D and 2D
normalisations), its own EOS ((2.2) Tait, (4.1) linear) and artificial-pressure rule
((2.7)–(2.9)), every pair (a, b ≠ a) by minimum image on dense (N, N) arrays, and
∂W/∂h by the complex step (exact for the piecewise polynomial spline).  Accelerations:

* ``fixed``:    −Σ_b m (A_a + A_b + R_ab f_ab^n) ∇_a W(r_ab, h̄)                  (2.1), (2.4)
* ``variable``: h_a = η (m/ρ_a^state)^{1/d}, h_ab = (h_a + h_b)/2, the same with
  W(r_ab, h_ab) and f_ab = W(r_ab, h_ab)/W(Δp_ab, h_ab), Δp_ab = h_ab/η_f or Δp_f;
  density: the state's (continuity), or m W(0, h_a) + Σ_b m W(r_ab, h_ab) (summation,
  with h from the state's density as given; :func:`solve_variable_summation` iterates
  it to the self-consistent pair);
* ``grad_h``:   ρ_a = Σ_{all b} m W(r_ab, h_a) and h_a = η(m/ρ_a)^{1/d} solved together
  per particle (Newton), Ω_a = 1 − (∂h_a/∂ρ_a) Σ_b m ∂W_ab(h_a)/∂h_a,
  −Σ_b m [A_a/Ω_a ∇_aW_ab(h_a) + A_b/Ω_b ∇_aW_ab(h_b)
          + ½R_ab (f_ab^n(h_a) ∇_aW_ab(h_a) + f_ab^n(h_b) ∇_aW_ab(h_b))],
  f_ab(h) = W(r_ab, h)/W(Δp(h), h), Δp(h) = h/η_f or Δp_f
  (Springel & Hernquist 2002; Price 2012).

A_a = P_a/ρ_a²; R_ab from the local (P, ρ) or from frozen ``R_state = (P_R, ρ_R)``.
"""
from __future__ import annotations

import numpy as np

SIGMA = {1: 2.0 / 3.0, 2: 10.0 / (7.0 * np.pi)}


def cubic_W(r, h, dim):
    """Cubic spline W(r, h) (Monaghan 2000 sec. 2); r real, h real or complex."""
    q = r / h
    qr = np.real(q)
    w = np.where(qr < 1, 1 - 1.5 * q**2 + 0.75 * q**3,
                 np.where(qr < 2, 0.25 * (2 - q) ** 3, 0.0 * q))
    return SIGMA[dim] * w / h**dim


def cubic_dW(r, h, dim):
    """∂W/∂r."""
    q = r / h
    qr = np.real(q)
    w1 = np.where(qr < 1, -3 * q + 2.25 * q**2, np.where(qr < 2, -0.75 * (2 - q) ** 2, 0.0 * q))
    return SIGMA[dim] * w1 / h ** (dim + 1)


def dh(fun, r, h, dim, step=1e-30):
    """∂fun(r, h)/∂h by the complex step (exact to round-off for polynomial pieces)."""
    return np.imag(fun(r, h + 1j * step, dim)) / step


def pressure(rho, eos, gamma):
    """(2.2) Tait or (4.1) linear, ρ₀ = c₀ = 1."""
    if eos == "tait":
        return (rho**gamma - 1.0) / gamma
    return rho - 1.0


def pair_R(P, rho, eps, positive_term):
    """R_ab (N, N): R_a + R_b, R_a = ε|P_a|/ρ_a² for P_a < 0 (2.7)–(2.8); 0.01(A_a + A_b)
    when both are positive (2.9)."""
    Ra = np.where(P < 0, eps * np.abs(P) / rho**2, 0.0)
    R = Ra[:, None] + Ra[None, :]
    if positive_term:
        A = P / rho**2
        both = (P[:, None] > 0) & (P[None, :] > 0)
        R = np.where(both, 0.01 * (A[:, None] + A[None, :]), R)
    return R


def geometry(x, box):
    """dx_ab = x_a − x_b (minimum image), r_ab, and the mask b ≠ a."""
    dx = x[:, None, :] - x[None, :, :]
    box = np.asarray(box, float)
    dx -= box * np.round(dx / box)
    r = np.sqrt(np.sum(dx**2, axis=-1))
    off = ~np.eye(x.shape[0], dtype=bool)
    return dx, r, off


def _f(r, h, dim, eta_f, dp_f, follows):
    dp = h / eta_f if follows else dp_f
    return cubic_W(r, h, dim) / cubic_W(dp, h, dim)


def _gradW(dx, r, h, dim, off):
    """∇_a W(r_ab, h) (N, N, d), zero on the diagonal."""
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where(off, cubic_dW(r, h, dim) / np.where(off, r, 1.0), 0.0)
    return g[..., None] * dx


def rates(x, rho_state, *, m, box, h_mode, eta=None, h_fixed=None, density="continuity",
          eta_f=1.0, dp_f=1.0, dp_follows_h=True, eps=0.2, n=4.0, eos="tait", gamma=7.0,
          positive_term=True, R_state=None):
    """Accelerations (N, d) and the density and h used.

    ``rho_state`` is the state's density field (continuity; for ``variable`` it sets h).
    ``R_state`` = (P_R, ρ_R) per particle freezes R (else R from the local P, ρ).
    """
    N, dim = x.shape
    dx, r, off = geometry(x, box)
    if h_mode == "grad_h":
        rho, h = solve_grad_h(r, m=m, eta=eta, dim=dim, h_start=eta * (m / rho_state) ** (1 / dim))
    elif h_mode == "variable":
        h = eta * (m / rho_state) ** (1.0 / dim)
    else:
        h = np.full(N, float(h_fixed))
    if h_mode == "variable":
        hp = 0.5 * (h[:, None] + h[None, :])
        if density == "summation":
            rho = m * cubic_W(0.0, h, dim) + np.sum(np.where(off, m * cubic_W(r, hp, dim), 0), 1)
        else:
            rho = rho_state
    elif h_mode == "fixed":
        hp = np.full((N, N), float(h_fixed))
        rho = rho_state if density == "continuity" else m * np.sum(cubic_W(r, hp, dim), 1)
    P = pressure(rho, eos, gamma)
    A = P / rho**2
    if R_state is None:
        R = pair_R(P, rho, eps, positive_term)
    else:
        R = pair_R(R_state[0], R_state[1], eps, positive_term)
    if h_mode != "grad_h":
        g = _gradW(dx, r, hp, dim, off)
        fn = _f(r, hp, dim, eta_f, dp_f, dp_follows_h) ** n
        coef = A[:, None] + A[None, :] + R * fn
        acc = -m * np.sum(coef[..., None] * g, axis=1)
        return acc, rho, h
    Om = omega(r, h, rho, m=m, dim=dim)
    ha, hb = h[:, None] * np.ones((1, N)), np.ones((N, 1)) * h[None, :]
    ga, gb = _gradW(dx, r, ha, dim, off), _gradW(dx, r, hb, dim, off)
    fa = _f(r, ha, dim, eta_f, dp_f, dp_follows_h) ** n
    fb = _f(r, hb, dim, eta_f, dp_f, dp_follows_h) ** n
    At = A / Om
    acc = -m * np.sum(At[:, None, None] * ga + At[None, :, None] * gb
                      + 0.5 * R[..., None] * (fa[..., None] * ga + fb[..., None] * gb), axis=1)
    return acc, rho, h


def density_grad_h(r, h, m, dim):
    """ρ_a(h_a) = Σ_{all b} m W(r_ab, h_a) and ∂ρ_a/∂h_a."""
    H = h[:, None] * np.ones_like(r)
    return (m * np.sum(cubic_W(r, H, dim), axis=1),
            m * np.sum(dh(cubic_W, r, H, dim), axis=1))


def omega(r, h, rho, *, m, dim):
    """Ω_a = 1 − (∂h_a/∂ρ_a) Σ_b m ∂W_ab(h_a)/∂h_a, ∂h/∂ρ = −h/(dρ)."""
    _, drho_dh = density_grad_h(r, h, m, dim)
    return 1.0 + h / (dim * rho) * drho_dh


def solve_grad_h(r, *, m, eta, dim, h_start, tol=1e-15, max_iter=100):
    """Newton on F(h_a) = ρ_a(h_a) − m (η/h_a)^d = 0 per particle (every particle at
    once); converged when the step is below ``tol`` relative."""
    h = np.array(h_start, dtype=float)
    for _ in range(max_iter):
        rho, drho = density_grad_h(r, h, m, dim)
        F = rho - m * (eta / h) ** dim
        dF = drho + dim * m * eta**dim / h ** (dim + 1)
        step = F / dF
        h = h - step
        if np.max(np.abs(step / h)) < tol:
            break
    else:                                             # pragma: no cover
        raise RuntimeError("grad-h Newton did not converge")
    rho, _ = density_grad_h(r, h, m, dim)
    return rho, h


def solve_variable_summation(x, rho_start, *, m, box, eta, tol=1e-15, max_iter=400):
    """The self-consistent (h, ρ) of ``variable`` + summation: iterate the solver's lagged
    rule ρ ← m W(0, h_a) + Σ_b m W(r_ab, h_ab), h = η(m/ρ)^{1/d} to a fixed point."""
    N, dim = x.shape
    _, r, off = geometry(x, box)
    rho = np.array(rho_start, dtype=float)
    for _ in range(max_iter):
        h = eta * (m / rho) ** (1.0 / dim)
        hp = 0.5 * (h[:, None] + h[None, :])
        new = m * cubic_W(0.0, h, dim) + np.sum(np.where(off, m * cubic_W(r, hp, dim), 0), 1)
        done = np.max(np.abs(new - rho) / rho) < tol
        rho = new
        if done:
            return rho
    raise RuntimeError("variable-h summation iteration did not converge")  # pragma: no cover


def continuity_density(x0, xi, rho_bar, *, m, box, h):
    """ρ̄ + Σ_b m (ξ_a − ξ_b)·∇_aW(r̄_ab, h̄): what (3.2) integrates to, to first order,
    from the perfect lattice at rest (second-order terms cancel in central differences)."""
    dx, r, off = geometry(x0, box)
    g = _gradW(dx, r, np.full(r.shape, float(h)), x0.shape[1], off)
    dxi = xi[:, None, :] - xi[None, :, :]
    return rho_bar + m * np.sum(np.sum(dxi * g, axis=-1), axis=1)


def continuity_rate(x, v, h, *, m, box):
    """dρ_a/dt = Σ_b m (v_a − v_b)·∇_aW(r_ab, h_ab), h_ab = (h_a + h_b)/2 (3.2)."""
    dx, r, off = geometry(x, box)
    hp = 0.5 * (h[:, None] + h[None, :])
    g = _gradW(dx, r, hp, x.shape[1], off)
    return m * np.sum(np.sum((v[:, None, :] - v[None, :, :]) * g, axis=-1), axis=1)
