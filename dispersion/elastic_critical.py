"""Critical artificial-stress coefficient ε_c of a prestressed elastic SPH lattice.

PROTOTYPE — integration point for ``critical_eps`` of the operator engine (issue 13).

The elastic D(k; ε) = D₀(k) + εD₁(k) exactly (:mod:`dispersion.elastic`), so the exact
per-wavevector ε classification of :func:`dispersion.critical.eps_intervals` and the
whole-set window :func:`dispersion.critical.stable_window` apply unchanged (non-symmetric
mode: an eigenvalue turns complex only at a root of the discriminant).  A prestress breaks
the lattice's point symmetry, so the irreducible wedge of the fluid scans does not apply:
the search runs over a uniform grid of the whole reciprocal cell,
k = (i b₁ + j b₂ (+ l b₃))/N, i, j, l ∈ [−N/2, N/2), k ≠ 0 — every wavevector of the
Brillouin zone modulo a reciprocal-lattice vector (D(k + G) = D(k)) — and then refines
around the binding wavevector with ``refine_iters`` rounds of a shrinking local patch
(7^d points, half-width one grid step × 0.3^r), every point added to the set over which
the stable window is intersected (so refinement can only raise ε_c or close the window).

Units: Δp = ρ₀ = c₀ = 1; stresses and μ in ρ₀c₀², k in 1/Δp, growth rates in c₀/Δp.
"""
from __future__ import annotations

from numbers import Integral

import numpy as np
import xarray as xr

from .critical import stable_window
from .elastic import (
    _array,
    _attrs,
    _number,
    eigvals_sorted,
    elastic_D01,
    prepare_elastic,
    stress_state,
)

__all__ = ["zone_grid", "elastic_critical_eps"]

_PATCH = 7
_SHRINK = 0.3


def zone_grid(lattice, n_grid):
    """Uniform grid of the reciprocal cell without k = 0: (N^d − 1, d) wavevectors.

    Examples
    --------
    >>> from dispersion.lattices import get_lattice
    >>> zone_grid(get_lattice("square"), 4).shape
    (15, 2)
    """
    d = lattice.dim
    idx = np.arange(n_grid) - n_grid // 2
    g = np.stack(np.meshgrid(*([idx] * d), indexing="ij"), -1).reshape(-1, d)
    g = g[np.any(g != 0, axis=1)]
    return (g / n_grid) @ lattice.reciprocal


def _growth(D):
    """|Im √ω²| of every branch of D (..., d, d), zero below the round-off level that
    :func:`dispersion.critical.eps_intervals` also treats as stable (1e-10 max|D|)."""
    g = np.abs(np.sqrt(eigvals_sorted(D)).imag)
    scale = np.max(np.abs(D), axis=(-2, -1))[..., None]
    return np.where(g**2 <= 1e-10 * scale, 0.0, g)


def elastic_critical_eps(*, principal=None, angle=0.0, stress=None, rho_ratio=None,
                         mu=0.22, stress_rule="component", trace_factor=1 / 3, local_R=True,
                         xsph=0.0, kernel="cubic_spline", lattice="square", h_over_dp=1.5,
                         n=4, eos="linear", gamma=7.0, mass=None, density="continuity",
                         switch_slope=0.0, eps=(0.0, 0.1, 0.15, 0.2), k_grid=48,
                         refine_iters=4, eps_search=1.0, growth_tol=1e-3) -> xr.Dataset:
    """Exact critical ε of the elastic lattice over the whole Brillouin zone, per stress state.

    Give the stress state either as principal total stresses (``principal`` (d,) or (Ns, d),
    ``angle`` of σ₁ from the x axis; converted by :func:`dispersion.elastic.stress_state`),
    or explicitly as ``rho_ratio`` and the deviatoric ``stress`` S̄ ((d, d) or (Ns, d, d)).

    Parameters
    ----------
    mu, stress_rule, trace_factor, local_R, xsph, kernel, lattice, h_over_dp, n, eos, gamma,
    mass, density, switch_slope
        As in :func:`dispersion.elastic.elastic_omega2`.
    eps : float or 1-D array
        ε values at which the maximum growth rate over the zone grid and the most unstable
        wavevector are reported (dim ``eps``).
    k_grid : int
        Grid points per reciprocal axis (even, ≥ 4).
    refine_iters : int
        Rounds of local refinement around the binding wavevector (0: grid only).
    growth_tol : float
        Growth-rate floor γ in c₀/Δp: a real ω² ≥ −γ² counts as stable (a complex ω²
        always counts as unstable).  D + γ²I = (D₀ + γ²I) + εD₁ is still linear in ε, so
        the search stays exact.  Default 1e-3: a mode that slow e-folds less than once in
        the paper's 1000 μs ≈ 850 Δp/c₀; it removes the modes next to the zone boundary
        whose ω² → 0⁻ (growth → 0) for every ε, which make the strict (γ = 0) ε_c
        infinite (reported as ``eps_crit_strict``, grid only).
    eps_search : float
        Upper end of the ε interval searched for ``eps_opt``, the ε that minimises the
        maximum growth rate over the zone grid (201 grid values, then 40 golden-section
        steps around the best; meaningful where ``eps_crit`` is inf).

    Returns
    -------
    xarray.Dataset over ``state``: ``eps_crit`` (smallest ε ≥ 0 with every branch stable
    at every k tested; inf: none), ``eps_max`` (end of that stable window), ``kvec_crit``
    / ``k_crit`` / ``direction_crit`` (the binding wavevector), ``eps_crit_branch`` and
    ``eps_max_branch`` (per branch, ordered by the real part of ω²), ``growth_max`` (dims
    state, eps; max over the zone grid of |Im √ω²|), ``kvec_unstable`` (most unstable k),
    ``eps_opt`` and ``growth_opt`` (the ε in [0, ``eps_search``] with the smallest maximum
    growth rate, and that rate), the state
    (``rho_ratio``, ``P``, ``S``, principal total stresses ``sigma_principal`` and the
    angle ``sigma1_angle`` of the largest one).

    Examples
    --------
    Uniaxial tension 0.03 ρ₀c₀² along a lattice axis and at 45° (square lattice, R frozen):

    >>> ds = elastic_critical_eps(principal=[[0.03, 0.0]] * 2, angle=[0.0, np.pi / 4],
    ...                           local_R=False, refine_iters=2)
    >>> ds.eps_crit.values.round(3).tolist()
    [inf, 0.159]
    >>> ds.growth_max.sel(eps=[0.1, 0.2]).values.round(4).tolist()    # c₀/Δp
    [[0.0484, 0.0627], [0.0139, 0.0]]
    """
    if principal is not None and (stress is not None or rho_ratio is not None):
        raise ValueError("give either principal (+ angle) or stress and rho_ratio, not both")
    if isinstance(k_grid, bool) or not isinstance(k_grid, Integral) or k_grid < 4 \
            or k_grid % 2:
        raise ValueError(f"k_grid must be an even integer >= 4, got {k_grid!r}")
    if isinstance(refine_iters, bool) or not isinstance(refine_iters, Integral) \
            or refine_iters < 0:
        raise ValueError(f"refine_iters must be an integer >= 0, got {refine_iters!r}")
    e_user = _array("eps", eps, low=0.0)
    e_scalar = e_user.ndim == 0
    e_user = np.atleast_1d(e_user)
    if e_user.ndim > 1:
        raise ValueError(f"eps must be a number or a 1-D array, got shape {e_user.shape}")
    e_hi = _number("eps_search", eps_search, low=0.0, strict_low=True)
    g_tol = _number("growth_tol", growth_tol, low=0.0)
    if principal is not None:
        p = _array("principal", principal)
        mu_s = _number("mu", mu, low=0.0)
        rho_ratio, stress = stress_state(p, angle, mu=mu_s, trace_factor=trace_factor,
                                         eos=eos, gamma=gamma)
        if p.ndim == 1:
            rho_ratio, stress = rho_ratio[0], stress[0]
    elif rho_ratio is None:
        rho_ratio = 1.0
    st = prepare_elastic(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                         rho_ratio=rho_ratio, stress=stress, mu=mu, stress_rule=stress_rule,
                         trace_factor=trace_factor, local_R=local_R, xsph=xsph, eos=eos,
                         gamma=gamma, mass=mass, density=density, switch_slope=switch_slope)
    # --- work -------------------------------------------------------------------------
    d, ns = st.dim, st.rho.size
    kv = zone_grid(st.lattice, k_grid)
    D0, D1 = elastic_D01(st, kv)                                   # (K, Ns, d, d)
    D0s, D1s = np.moveaxis(D0, 1, 0), np.moveaxis(D1, 1, 0)        # (Ns, K, d, d)
    strict = stable_window(D0s, D1s, symmetric=False)["eps_crit"][:, -1]
    shift = g_tol**2 * np.eye(d)
    win = stable_window(D0s + shift, D1s, symmetric=False)
    e_c = win["eps_crit"][:, -1].copy()
    e_m = win["eps_max"][:, -1].copy()
    kstar = kv[win["i_crit"][:, -1]]
    step = np.linalg.norm(st.lattice.reciprocal, axis=1).max() / k_grid
    offs = np.stack(np.meshgrid(*([np.linspace(-1, 1, _PATCH)] * d), indexing="ij"),
                    -1).reshape(-1, d)
    for s in range(ns):                                 # loop over states, not over k
        if not (np.isfinite(e_c[s]) and e_c[s] > 0) or refine_iters == 0:
            continue
        sub = prepare_elastic(kernel=kernel, lattice=lattice, h_over_dp=h_over_dp, n=n,
                              rho_ratio=st.rho[s], stress=st.S[s], mu=st.mu[s],
                              stress_rule=stress_rule, trace_factor=trace_factor,
                              local_R=local_R, xsph=xsph, eos=eos, gamma=gamma, mass=mass,
                              density=density, switch_slope=switch_slope)
        A, B, K = D0s[s], D1s[s], kv
        for r in range(refine_iters):
            patch = kstar[s] + offs * step * _SHRINK**r
            a, b = elastic_D01(sub, patch)
            A, B, K = (np.concatenate([A, a[:, 0]]), np.concatenate([B, b[:, 0]]),
                       np.concatenate([K, patch]))
            w = stable_window(A + shift, B, symmetric=False)
            e_c[s], e_m[s] = w["eps_crit"][-1], w["eps_max"][-1]
            if not np.isfinite(e_c[s]):
                break
            kstar[s] = K[w["i_crit"][-1]]
    kstar = np.where((np.isfinite(e_c) & (e_c > 0))[:, None], kstar, np.nan)
    def gmax(e):                                        # e (Ns, ne) -> (Ns, ne), (Ns, ne)
        D = D0s[:, None] + e[:, :, None, None, None] * D1s[:, None]
        g = _growth(D).max(axis=-1)                                        # (Ns, ne, K)
        return g.max(axis=-1), np.argmax(g, axis=-1)

    gu, iu = gmax(np.broadcast_to(e_user, (ns, e_user.size)))
    kvu = np.where((gu > 0)[..., None], kv[iu], np.nan)
    grid = np.linspace(0.0, e_hi, 201)
    gg = np.concatenate([gmax(np.broadcast_to(grid[i:i + 25], (ns, grid[i:i + 25].size)))[0]
                         for i in range(0, grid.size, 25)], axis=1)        # (Ns, 201)
    ib = np.argmin(gg, axis=1)
    a = grid[np.maximum(ib - 1, 0)]
    b = grid[np.minimum(ib + 1, grid.size - 1)]
    g_a = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):                                 # lock-step golden section, all states
        x1, x2 = b - g_a * (b - a), a + g_a * (b - a)
        f = gmax(np.stack([x1, x2], axis=1))[0]
        left = f[:, 0] <= f[:, 1]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
    e_opt = 0.5 * (a + b)
    g_opt = gmax(e_opt[:, None])[0][:, 0]
    g_opt = np.minimum(g_opt, gg[np.arange(ns), ib])
    # a flat minimum (growth set by modes ε does not touch): report its smallest ε
    tie = gg <= g_opt[:, None] * (1 + 1e-6) + 1e-12
    first = np.where(tie.any(axis=1), grid[np.argmax(tie, axis=1)], np.inf)
    e_opt = np.where(first < e_opt, first, e_opt)
    lam, Q = np.linalg.eigh(st.sigma)
    i1 = np.argmax(lam, axis=-1)
    ang1 = np.arctan2(Q[np.arange(ns), 1, i1], Q[np.arange(ns), 0, i1]) if d == 2 \
        else np.zeros(ns)
    ang1 = np.mod(ang1, np.pi)
    dims = ("state",)
    xyz = np.array(["x", "y", "z"][:d])
    ds = xr.Dataset(
        {
            "eps_crit": (dims, e_c, {"long_name": "critical artificial-stress ε",
                                     "comment": "smallest ε ≥ 0 with every mode on the zone "
                                                "grid (+ refinement) growing slower than "
                                                "growth_tol; inf: none"}),
            "eps_crit_strict": (dims, strict, {
                "long_name": "critical ε with growth_tol = 0 (zone grid, no refinement)"}),
            "eps_max": (dims, np.where(np.isfinite(e_c), e_m, np.nan),
                        {"long_name": "upper end of the stable ε window"}),
            "kvec_crit": (dims + ("xyz",), kstar, {"units": "1/Δp"}),
            "k_crit": (dims, np.linalg.norm(kstar, axis=-1), {"units": "1/Δp"}),
            "direction_crit": (dims, np.arctan2(kstar[:, -1], kstar[:, 0]) if d > 1
                               else np.zeros(ns), {"units": "rad"}),
            "eps_crit_branch": (dims + ("branch",), win["eps_crit"][:, :d], {
                "long_name": "critical ε per branch at growth_tol (grid only)"}),
            "eps_max_branch": (dims + ("branch",), win["eps_max"][:, :d]),
            "growth_max": (dims + ("eps",), gu, {"units": "c0/Δp",
                                                 "long_name": "max growth rate on the grid"}),
            "kvec_unstable": (dims + ("eps", "xyz"), kvu, {"units": "1/Δp"}),
            "eps_opt": (dims, e_opt, {"long_name": "ε minimising the max growth rate",
                                      "search": f"[0, {e_hi}]"}),
            "growth_opt": (dims, g_opt, {"units": "c0/Δp"}),
            "rho_ratio": (dims, st.rho),
            "P": (dims, st.P, {"units": "rho0 c0^2"}),
            "mu": (dims, st.mu, {"units": "rho0 c0^2"}),
            "S": (dims + ("xyz", "xyz2"), st.S, {"units": "rho0 c0^2"}),
            "sigma_principal": (dims + ("xyz",), lam[:, ::-1], {
                "units": "rho0 c0^2", "long_name": "principal total stresses, descending"}),
            "sigma1_angle": (dims, ang1, {"units": "rad",
                                          "long_name": "axis of the largest principal "
                                                       "stress from x, in [0, π)"}),
        },
        coords={"xyz": xyz, "xyz2": xyz, "eps": e_user, "branch": np.arange(d)},
    )
    ds.attrs = {**_attrs(st, 0.0), "k_grid": int(k_grid), "refine_iters": int(refine_iters),
                "growth_tol": g_tol, "eps_search": e_hi,
                "title": "critical artificial-stress coefficient of a prestressed elastic "
                         "SPH lattice (issue 13 prototype)"}
    ds.attrs.pop("eps")
    if not st.batch:
        ds = ds.squeeze("state")
    if e_scalar:
        ds = ds.squeeze("eps")
    return ds
