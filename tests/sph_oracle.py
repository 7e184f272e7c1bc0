"""The numpy test oracle of the compiled operations (:mod:`simulate.ops`).

The same pair sums written with numpy array operations (gathers, ``np.bincount``) — the
solver's implementation before the pair loops were compiled — behind the same names and
signatures, so that ``Model(..., ops=sph_oracle)`` runs the same model and terms on it.
Nothing in ``simulate`` imports this module: it exists to check the compiled loops
(``tests/test_simulate_compiled.py``), not as a second solver.
"""
from __future__ import annotations

import numpy as np

from dispersion.artificial_pressure import _pair_rule
from dispersion.artificial_stress import particle_R_stress

__all__ = ["find_pairs", "pair_geometry", "summation_density", "continuity_rate",
           "pair_pass", "pair_acceleration", "tensor_pair_acceleration", "velocity_gradient",
           "particle_tensor_acceleration",
           "xsph_velocity", "pair_sum", "pair_power", "pair_powers", "pressure_coefficient",
           "viscosity_Pi", "scatter", "scatter_vec", "scatter_tensor", "gradh_density",
           "gradh_momentum", "boundary_force", "body_sums", "particle_stress", "stress_rate"]


# --------------------------------------------------------------------------- neighbours
def find_pairs(x, radius, *, box=None, backend=None):
    """All pairs i < j closer than ``radius`` (minimum image), sorted by (i, j): a
    vectorised numpy cell list (3^d stencil, pair blocks built with ``np.repeat``)."""
    x = np.asarray(x, float)
    n, d = x.shape
    if box is not None:
        box = np.asarray(box, float)
        xw = np.mod(x, box)
        ncell = np.maximum((box // radius).astype(int), 1)
        size = box / ncell
        lo = np.zeros(d)
    else:
        lo = x.min(axis=0)
        ncell = np.maximum(((x.max(axis=0) - lo) // radius).astype(int) + 1, 1)
        size = np.full(d, radius)
        xw = x
    c = np.minimum(((xw - lo) // size).astype(np.intp), ncell - 1)
    strides = np.cumprod(np.r_[1, ncell[:-1]])
    flat = c @ strides
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=int(np.prod(ncell)))
    start = np.r_[0, np.cumsum(counts)[:-1]]
    ii, jj = [], []
    stencil = np.stack(np.meshgrid(*([np.arange(-1, 2)] * d), indexing="ij"), -1).reshape(-1, d)
    for off in stencil:                                # at most 27 vectorised passes
        cn = c + off
        if box is not None:
            cn = np.mod(cn, ncell)
            valid = np.ones(n, bool)
        else:
            valid = np.all((cn >= 0) & (cn < ncell), axis=1)
        cf = np.where(valid, np.clip(cn, 0, ncell - 1) @ strides, 0)
        cnt = np.where(valid, counts[cf], 0)
        a = np.repeat(np.arange(n), cnt)
        base = np.repeat(start[cf] - np.r_[0, np.cumsum(cnt)[:-1]], cnt)
        b = order[np.arange(cnt.sum()) + base]
        keep = a < b
        ii.append(a[keep])
        jj.append(b[keep])
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    key = np.unique(i * n + j)                         # small periodic boxes revisit cells
    i, j = key // n, key % n
    dx = x[i] - x[j]
    if box is not None:
        dx -= box * np.round(dx / box)
    keep = np.einsum("ij,ij->i", dx, dx) < radius**2
    return i[keep].astype(np.intp), j[keep].astype(np.intp)


# --------------------------------------------------------------------------- geometry
def _dx(x, box, i, j):
    xt = np.ascontiguousarray(x.T)
    dx = np.take(xt, i, axis=1) - np.take(xt, j, axis=1)
    per = np.asarray(box) > 0
    if np.any(per):
        L = np.where(per, box, 1.0)[:, None]
        dx = np.where(per[:, None], dx - L * np.round(dx / L), dx)
    return dx


def _horner(c, s):
    out = c[0] * s if len(c) > 1 else c[0].copy()
    for p in range(1, len(c)):
        out += c[p]
        if p < len(c) - 1:
            out *= s
    return out


def kernel_values(kernel, r, h):
    """(W, dW/dr) from the kernel's piece table with numpy gathers and Horner's rule."""
    h = np.asarray(h, float)
    qq = np.asarray(r, float) / h
    d = kernel.dim
    if kernel.table is None:
        return kernel(r, h)
    breaks, uppers, C, dC = kernel.table
    idx = np.zeros(qq.shape, np.intp)
    for b in breaks:
        idx += qq >= b
    s = qq - uppers[idx]
    W = _horner([C[idx, p] for p in range(C.shape[1])], s)
    dW = _horner([dC[idx, p] for p in range(dC.shape[1])], s)
    return W / h**d, dW / h ** (d + 1)


def pair_geometry(kernel, x, box, i, j, h, uniform, out=None):
    dx = _dx(x, box, i, j)
    r = np.sqrt(np.einsum("kp,kp->p", dx, dx))
    hp = h[0] if uniform else 0.5 * (np.take(h, i) + np.take(h, j))
    W, dW = kernel_values(kernel, r, hp)
    with np.errstate(invalid="ignore", divide="ignore"):
        F = np.where(r > 0, dW / r, 0.0)
    return W, F, float(np.min(r, initial=np.inf))


def _gW(x, box, F, i, j):
    return _dx(x, box, i, j) * F


# --------------------------------------------------------------------------- pair sums
def scatter(i, j, w_i, w_j, n):
    return np.bincount(i, weights=w_i, minlength=n) + np.bincount(j, weights=w_j, minlength=n)


def scatter_vec(i, j, w_i, w_j, n):
    return np.stack([scatter(i, j, w_i[k], w_j[k], n) for k in range(w_i.shape[0])], axis=1)


def scatter_tensor(i, j, w_i, w_j, n):
    d = w_i.shape[0]
    out = np.empty((n, d, d))
    for k in range(d):
        for m in range(d):
            out[:, k, m] = scatter(i, j, w_i[k, m], w_j[k, m], n)
    return out


def summation_density(m, W, W0, i, j):
    return m * W0 + scatter(i, j, m[j] * W, m[i] * W, m.shape[0])


def _vgW(v, x, box, F, i, j):
    vt = np.ascontiguousarray(v.T)
    vij = np.take(vt, i, axis=1) - np.take(vt, j, axis=1)
    return np.einsum("kp,kp->p", vij, _gW(x, box, F, i, j))


def continuity_rate(m, v, x, box, F, i, j):
    w = _vgW(v, x, box, F, i, j)
    return scatter(i, j, m[j] * w, m[i] * w, m.shape[0])


def pair_acceleration(m, coef, x, box, F, i, j):
    gW = _gW(x, box, F, i, j)
    return scatter_vec(i, j, -(m[j] * coef) * gW, (m[i] * coef) * gW, m.shape[0])


def tensor_pair_acceleration(m, T, x, box, F, i, j):
    f = np.einsum("klp,lp->kp", T, _gW(x, box, F, i, j))
    return scatter_vec(i, j, m[j] * f, -m[i] * f, m.shape[0])


def particle_tensor_acceleration(m, A, x, box, F, i, j, *, B=None, wB=None):
    T = np.take(A, i, axis=0) + np.take(A, j, axis=0)                # (npair, d, d)
    if B is not None:
        T = T + wB[:, None, None] * (np.take(B, i, axis=0) + np.take(B, j, axis=0))
    return tensor_pair_acceleration(m, np.ascontiguousarray(T.transpose(1, 2, 0)), x, box, F,
                                    i, j)


def velocity_gradient(m, rho, v, x, box, F, i, j):
    gW = _gW(x, box, F, i, j)
    vt = np.ascontiguousarray(v.T)
    dv = np.take(vt, j, axis=1) - np.take(vt, i, axis=1)
    outer = dv[:, None, :] * gW[None, :, :]
    return scatter_tensor(i, j, (m[j] / rho[j]) * outer, (m[i] / rho[i]) * outer, m.shape[0])


def xsph_velocity(v, m, rho, W, i, j, *, eps_x=0.5):
    rbar = 0.5 * (rho[i] + rho[j])
    w = (eps_x * W / rbar)[None, :] * (v[j] - v[i]).T
    return v + scatter_vec(i, j, m[j][None, :] * w, -m[i][None, :] * w, m.shape[0])


def pair_sum(m, A, B, i, j):
    return float(np.sum(m[i] * m[j] * A * B))


def pair_power(m, coef, v, x, box, F, i, j):
    return float(-np.sum(m[i] * m[j] * coef * _vgW(v, x, box, F, i, j)))


def pair_powers(m, coefs, v, x, box, F, i, j):
    return np.array([pair_power(m, c, v, x, box, F, i, j) for c in coefs])


# --------------------------------------------------------------------------- fluid
def _ipow(f, n):
    if float(n).is_integer() and 0 <= n <= 16:
        n = int(n)
        if n == 0:
            return np.ones_like(f)
        out, base = None, f
        while n:
            if n & 1:
                out = base if out is None else out * base
            n >>= 1
            if n:
                base = base * base
        return out
    return f**n


def _kind_mask(mask, kind, i, j):
    if mask is None:
        return None
    k = np.zeros(i.size and (max(i.max(), j.max()) + 1), np.intp) if kind is None else kind
    return mask[k[i], k[j]]


def pressure_coefficient(src, W, i, j):
    """(coef, Rf) per pair of a PressureSource: A_i + A_j + R_ij f^n (2.1), (2.4), R_ij by
    dispersion's pair rule on gathered arrays."""
    A, Rp, AR, pos = src.pdata.T
    coef = np.take(A, i) + np.take(A, j)
    if not src.with_ap:
        return coef, np.zeros_like(coef)
    R = _pair_rule(np.take(Rp, i), np.take(Rp, j), (np.take(pos, i) > 0) & (np.take(pos, j) > 0),
                   lambda: np.take(AR, i) + np.take(AR, j), src.positive_term)
    W_dp = src.W_dp[0] if src.W_dp.size == 1 else src.W_dp
    Rf = R * _ipow(W / W_dp, src.n)
    return coef + Rf, Rf


def viscosity_Pi(src, v, x, box, F, i, j):
    """(Π, μ) per pair of a ViscositySource (Monaghan (1992) (4.1))."""
    c, rho, h = src.vdata.T
    dx = _dx(x, box, i, j)
    vt = np.ascontiguousarray(v.T)
    vij = np.take(vt, i, axis=1) - np.take(vt, j, axis=1)
    vr = np.einsum("kp,kp->p", vij, dx)
    r2 = np.einsum("kp,kp->p", dx, dx)
    hp = h[0] if src.uniform else 0.5 * (np.take(h, i) + np.take(h, j))
    mu = hp * vr / (r2 + 0.01 * hp**2)
    cbar = 0.5 * (np.take(c, i) + np.take(c, j))
    rbar = 0.5 * (np.take(rho, i) + np.take(rho, j))
    Pi = (-src.alpha * cbar * mu + src.beta * mu**2) / rbar
    if not src.always_on:
        approaching = vr < 0
        Pi = np.where(approaching, Pi, 0.0)
        mu = np.where(approaching, mu, 0.0)
    return Pi, mu


def pair_pass(m, x, v, box, i, j, W, F, *, coef=None, T=None, div=False, works=None,
              kind=None, pressure=None, viscosity=None, tensor=None, xsph=None, rho=None,
              div_mask=None, xsph_mask=None, grad_v=False, grad_v_mask=None):
    n, d = x.shape
    live = F != 0                                      # interacting pairs
    total = np.zeros(i.size) if coef is None else coef.copy()
    out = {"drho": None}
    if pressure is not None:
        pc, Rf = pressure_coefficient(pressure, W, i, j)
        mk = _kind_mask(pressure.mask, kind, i, j)
        if mk is not None:
            pc, Rf = np.where(mk, pc, 0.0), np.where(mk, Rf, 0.0)
        total = total + pc
        out["E_ap"] = pair_sum(m, Rf, W, i, j) / (pressure.n + 1)
        out["P_ap"] = pair_power(m, Rf, v, x, box, F, i, j)
    if viscosity is not None:
        Pi, mu = viscosity_Pi(viscosity, v, x, box, F, i, j)
        mk = _kind_mask(viscosity.mask, kind, i, j)
        if mk is not None:
            Pi, mu = np.where(mk, Pi, 0.0), np.where(mk, mu, 0.0)
        total = total + Pi
        out["P_visc"] = pair_power(m, Pi, v, x, box, F, i, j)
        out["mu_max"] = float(np.max(np.abs(mu[live]), initial=0.0))
    out["coef"] = total                                 # (for the tests' round-off scale)
    acc = pair_acceleration(m, total, x, box, F, i, j)
    if T is not None:
        acc = acc + tensor_pair_acceleration(m, T, x, box, F, i, j)
    if tensor is not None:
        TT = np.take(tensor.A, i, axis=0) + np.take(tensor.A, j, axis=0)
        TB = np.zeros_like(TT)
        if tensor.B is not None:
            W_dp = tensor.W_dp[0] if tensor.W_dp.size == 1 else tensor.W_dp
            TB = _ipow(W / W_dp, tensor.n)[:, None, None] * (np.take(tensor.B, i, axis=0)
                                                             + np.take(tensor.B, j, axis=0))
        mk = _kind_mask(tensor.mask, kind, i, j)
        if mk is not None:
            TT, TB = TT * mk[:, None, None], TB * mk[:, None, None]
        Tp = np.ascontiguousarray((TT + TB).transpose(1, 2, 0))
        out["tensor_norm"] = np.sqrt(np.einsum("pkl,pkl->p", TT + TB, TT + TB))  # (test scale)
        acc = acc + tensor_pair_acceleration(m, Tp, x, box, F, i, j)
        gW = _gW(x, box, F, i, j)
        vt = np.ascontiguousarray(v.T)
        vij = np.take(vt, i, axis=1) - np.take(vt, j, axis=1)
        mm = m[i] * m[j]
        out["P_stress"] = float(np.sum(mm * np.einsum("kp,klp,lp->p", vij, Tp, gW)))
        out["P_as"] = float(np.sum(mm * np.einsum("kp,klp,lp->p", vij,
                                                 np.ascontiguousarray(TB.transpose(1, 2, 0)),
                                                 gW)))
    out["acc"] = acc
    if div:
        mk = _kind_mask(div_mask, kind, i, j)
        out["drho"] = continuity_rate(m, v, x, box, F if mk is None else np.where(mk, F, 0.0),
                                      i, j)
    if xsph is not None:
        mk = _kind_mask(xsph_mask, kind, i, j)
        out["xsph"] = xsph_velocity(v, m, rho, W if mk is None else np.where(mk, W, 0.0), i, j,
                                    eps_x=xsph)
    if grad_v:
        mk = _kind_mask(grad_v_mask, kind, i, j)
        out["grad_v"] = velocity_gradient(m, rho, v, x, box,
                                          F if mk is None else np.where(mk, F, 0.0), i, j)
    out["works"] = np.array([pair_power(m, w, v, x, box, F, i, j)
                             for w in (works if works is not None else [])])
    return out


# --------------------------------------------------------------------------- grad-h
def gradh_density(kernel, m, x, box, i, j, h):
    """ρ_a = Σ_{all b} m_b W(r_ab, h_a) and ∂ρ_a/∂h_a = Σ m_b ∂_hW, ∂_hW = −(dW + rW′)/h."""
    dx = _dx(x, box, i, j)
    r = np.sqrt(np.einsum("kp,kp->p", dx, dx))
    d, n = kernel.dim, m.size
    hi, hj = np.take(h, i), np.take(h, j)
    Wi, dWi = kernel_values(kernel, r, hi)           # at the first particle's h
    Wj, dWj = kernel_values(kernel, r, hj)
    W0 = kernel_values(kernel, np.zeros(n), h)[0]
    rho = m * W0 + scatter(i, j, m[j] * Wi, m[i] * Wj, n)
    drho = -d * m * W0 / h + scatter(i, j, -m[j] * (d * Wi + r * dWi) / hi,
                                     -m[i] * (d * Wj + r * dWj) / hj, n)
    return rho, drho


def gradh_momentum(kernel, m, x, v, box, i, j, h, *, pdata, omega, wdp, n, positive_term,
                   with_ap, mask=None, kind=None):
    """−Σ_b m_b [(A_a/Ω_a + ½R f_a^n) ∇_aW(h_a) + (A_b/Ω_b + ½R f_b^n) ∇_aW(h_b)]."""
    dx = _dx(x, box, i, j)
    r = np.sqrt(np.einsum("kp,kp->p", dx, dx))
    hi, hj = np.take(h, i), np.take(h, j)
    Wi, dWi = kernel_values(kernel, r, hi)
    Wj, dWj = kernel_values(kernel, r, hj)
    with np.errstate(invalid="ignore", divide="ignore"):
        Fi = np.where(r > 0, dWi / r, 0.0)
        Fj = np.where(r > 0, dWj / r, 0.0)
    A, Rp, AR, pos = pdata.T
    ci = np.take(A / omega, i)
    cj = np.take(A / omega, j)
    ri = rj = np.zeros_like(r)
    if with_ap:
        R = _pair_rule(np.take(Rp, i), np.take(Rp, j),
                       (np.take(pos, i) > 0) & (np.take(pos, j) > 0),
                       lambda: np.take(AR, i) + np.take(AR, j), positive_term)
        ri = 0.5 * R * _ipow(Wi / np.take(wdp, i), n)
        rj = 0.5 * R * _ipow(Wj / np.take(wdp, j), n)
    mk = _kind_mask(mask, kind, i, j)
    if mk is not None:
        ci, cj, ri, rj = (np.where(mk, q, 0.0) for q in (ci, cj, ri, rj))
    s = (ci + ri) * Fi + (cj + rj) * Fj
    g = dx * s
    acc = scatter_vec(i, j, -m[j] * g, m[i] * g, m.size)
    vt = np.ascontiguousarray(v.T)
    vr = np.einsum("kp,kp->p", np.take(vt, i, axis=1) - np.take(vt, j, axis=1), dx)
    mm = m[i] * m[j]
    return {"acc": acc, "E_ap": float(np.sum(mm * (ri * Wi + rj * Wj))) / (float(n) + 1.0),
            "P_ap": float(-np.sum(mm * (ri * Fi + rj * Fj) * vr))}


# --------------------------------------------------------------------------- boundaries
def boundary_force(m, x, v, box, i, j, h, normal, kind, role, react, *, beta, spacing, reach):
    """Monaghan & Kos boundary forces with numpy gathers: the roles of the kind pairs
    orient each pair (moving a, boundary k), then f = n_k (β/ψ) G(ψ/h) (1 − |ξ|/Δb)."""
    r = role[kind[i], kind[j]]
    sel = r > 0
    a = np.where(r == 1, i, j)[sel]
    k = np.where(r == 1, j, i)[sel]
    d = _dx(x, box, a, k)                                  # x_a − x_k, (2, npair)
    hp = 0.5 * (h[a] + h[k])
    n = normal[k].T
    psi = np.einsum("kp,kp->p", d, n)
    xi = np.abs(d[1] * n[0] - d[0] * n[1])
    q = psi / hp
    G = np.where(q < 2.0 / 3.0, 2.0 / 3.0,
                 np.where(q < 1.0, 2.0 * q - 1.5 * q * q, 0.5 * (2.0 - q) ** 2))
    live = (np.einsum("kp,kp->p", d, d) < (reach * hp) ** 2) & (psi > 0) & (q < 2) & (
        xi < spacing)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(live, beta / psi * G * (1.0 - xi / spacing), 0.0)
    f = s * n                                              # (2, npair)
    N = x.shape[0]
    acc = np.stack([np.bincount(a, weights=f[c], minlength=N) for c in range(2)], axis=1)
    rk = react[kind[k]]
    w = np.where(rk, m[a] / m[k], 0.0)
    acc -= np.stack([np.bincount(k, weights=w * f[c], minlength=N) for c in range(2)], axis=1)
    power = np.sum(m[a] * np.einsum("kp,pk->p", f, v[a]))
    power -= np.sum(np.where(rk, m[a] * np.einsum("kp,pk->p", f, v[k]), 0.0))
    F_wall = -np.sum(np.where(rk, 0.0, m[a]) * f, axis=1)
    return acc, float(power), F_wall


def body_sums(body, m, a, x, body_x, n_bodies):
    """Force and torque on each rigid body from its particles (np.bincount)."""
    body = np.asarray(body)
    sel = body >= 0
    bs = body[sel]
    f = m[sel, None] * a[sel]
    F = np.stack([np.bincount(bs, weights=f[:, c], minlength=n_bodies) for c in range(2)],
                 axis=1)
    r = x[sel] - body_x[bs]
    tau = np.bincount(bs, weights=r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0], minlength=n_bodies)
    return F, tau


# --------------------------------------------------------------------------- elastic
def particle_stress(P, rho, S, eps, rule="component"):
    """A = σ/ρ², B = R_a (the rule of dispersion.artificial_stress itself), σ = −P I + S."""
    d = S.shape[1]
    sigma = S - P[:, None, None] * np.eye(d)
    A = sigma / rho[:, None, None] ** 2
    B = particle_R_stress(sigma, rho, eps, rule=rule) if eps != 0 else np.zeros_like(A)
    return A, B


def stress_rate(S, grad_v, mu, trace_factor):
    """(4.8)–(4.10) with numpy: 2μ(ε̇ − t_f tr ε̇ I) + S Ωᵀ + Ω S."""
    d = S.shape[1]
    edot = 0.5 * (grad_v + np.swapaxes(grad_v, 1, 2))
    om = 0.5 * (grad_v - np.swapaxes(grad_v, 1, 2))
    tr = np.trace(edot, axis1=1, axis2=2)
    return (2 * mu * (edot - trace_factor * tr[:, None, None] * np.eye(d))
            + S @ np.swapaxes(om, 1, 2) + om @ S)
