"""The lattice sums behind every dispersion model, vectorised over k and parameters.

For particle a at the origin of a perfect lattice with offsets r_b (|r_b| < support·h),
displacement ξ_a = X e^{ik·r_a} and frozen R, the linearised SPH equations
(Monaghan 2000 (3.1)–(3.3); :mod:`dispersion.operator`) give

    D(k) = m [2Ā G_W + R̄ G_R] + m² (B t + κ t_f) tᵀ,

    G_W = Σ_b (1 − cos k·r_b) Hess W(r_b),
    G_R = Σ_b (1 − cos k·r_b) Hess ψ(r_b),   ψ = W^{n+1} / ((n+1) W(Δp)^n),
    t   = Σ_b sin(k·r_b) ∇W(r_b),
    t_f = Σ_b sin(k·r_b) f^n(r_b) ∇W(r_b),   f = W / W(Δp),

with Ā = P̄/ρ̄², B = d(P/ρ²)/dρ, R̄ and κ = ∂R/∂ρ_b from the artificial-pressure
rule.  D is linear in (Ā, R̄, B, κ): the critical-ε search relies on that.

The radial tables depend only on (h, n); the trigonometric factors only on k.
The sums are therefore matrix products over the offsets (``(1−cos) @ table``),
with no Python loop over k or lattice points.

Which table is contracted with which factor is the spec :data:`LATTICE_SUMS` (sum name →
(table name, ``"even"`` for 1 − cos or ``"odd"`` for sin)).  A new operator term that needs
another sum (e.g. ∂_h of ∇W for variable h) adds its radial table to the dict of tables
and its entry to a copy of the spec; :class:`LatticeSums` keeps it under ``extra`` and
:meth:`LatticeSums.get` finds it by name.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LatticeSums", "lattice_sums", "radial_tables", "LATTICE_SUMS"]

#: Sum name -> (radial table, trigonometric factor): ``even`` = 1 − cos(k·r), ``odd`` = sin(k·r).
LATTICE_SUMS = {
    "GW": ("HW", "even"),     # Σ (1 − cos) Hess W
    "GR": ("HR", "even"),     # Σ (1 − cos) Hess ψ
    "t": ("gW", "odd"),       # Σ sin ∇W
    "tf": ("gWf", "odd"),     # Σ sin f^n ∇W
    "SW": ("W", "even"),      # Σ (1 − cos) W  (XSPH)
}
_FIELDS = ("GW", "GR", "t", "tf", "SW")


@dataclass(frozen=True)
class LatticeSums:
    """Lattice sums on a grid (kvec, param); arrays have shape (Nk, Np, ...).

    ``GW``, ``GR``: (Nk, Np, d, d); ``t``, ``tf``: (Nk, Np, d); ``SW`` = Σ(1−cos)W:
    (Nk, Np) (for the XSPH factor).
    """

    GW: np.ndarray
    GR: np.ndarray
    t: np.ndarray
    tf: np.ndarray
    SW: np.ndarray
    extra: dict = field(default_factory=dict)

    def get(self, name):
        """The sum called ``name`` (a field, or one of ``extra``)."""
        if name in _FIELDS:
            return getattr(self, name)
        try:
            return self.extra[name]
        except KeyError:
            raise ValueError(f"no lattice sum {name!r}; have {list(_FIELDS) + list(self.extra)}"
                             ) from None

    def map(self, fn):
        """The same sums with ``fn`` applied to every array (e.g. a reshape)."""
        return LatticeSums(**{f: fn(getattr(self, f)) for f in _FIELDS},
                           extra={k: fn(v) for k, v in self.extra.items()})


def radial_tables(kernel, dim, offsets, h, n):
    """Per-offset tables for each (h, n) pair.

    Parameters
    ----------
    kernel : Kernel
    dim : int
    offsets : (M, d) array
    h, n : (Np,) arrays (h in units of Δp; the reference spacing Δp is 1)

    Returns
    -------
    dict of arrays with leading shape (Np, M): ``W``, ``HW`` (Np, M, d, d), ``HR``,
    ``gW`` = ∇W (Np, M, d), ``gWf`` = f^n ∇W.
    """
    h = np.asarray(h, dtype=float)[:, None]
    n = np.asarray(n, dtype=float)[:, None]
    r = np.linalg.norm(offsets, axis=1)[None, :]
    rhat = offsets / r[0][:, None]
    W, W1, W2 = kernel.all_derivatives(r, h, dim=dim)
    Wdp = kernel.W(1.0, h, dim=dim)
    f = W / Wdp
    fn = f**n
    # n f^{n-1} W'^2 / W(Δp), written so that it is finite (0) where W = 0
    fnm1 = np.where(f > 0, f ** np.where(f > 0, n - 1, 0.0), 0.0)
    psi1 = fn * W1
    psi2 = n * fnm1 * W1**2 / Wdp + fn * W2
    outer = rhat[:, :, None] * rhat[:, None, :]            # (M, d, d)
    eye = np.eye(dim)

    def hess(p1, p2):
        # Hessian of a radial function: p'' r̂r̂ᵀ + (p'/r)(I − r̂r̂ᵀ)
        return (p2 - p1 / r)[..., None, None] * outer + (p1 / r)[..., None, None] * eye

    return {
        "W": W,
        "HW": hess(W1, W2),
        "HR": hess(psi1, psi2),
        "gW": W1[..., None] * rhat,
        "gWf": psi1[..., None] * rhat,
    }


def h_tables(kernel, dim, offsets, h, n, *, dp_f=1.0, dp_follows_h=True):
    """Per-offset h-derivative tables on the (h, n) × offsets layout of
    :func:`dispersion.lattice_sums.radial_tables`.

    With W = σ h^{-d} w(r/h) and W′ = ∂W/∂r:
    ∂_hW = −(dW + rW′)/h, ∂_hW′ = −((d+1)W′ + rW″)/h,
    ∂²_hW = [d(d+1)W + 2(d+1) rW′ + r²W″]/h², and for f = W(r, h)/W(Δp(h), h)
    ∂_h f = [∂_hW(r) − f (∂_hW(Δp) + W′(Δp) dΔp/dh)]/W(Δp), dΔp/dh = Δp/h if Δp follows
    h (then ∂_h f = −rW′/(h W(Δp))), else 0.

    Parameters
    ----------
    kernel : Kernel
    dim : int
    offsets : (M, d) array
    h, n : (Np,) arrays
        Unperturbed smoothing length h̄ (units of the lattice spacing) and exponent n.
    dp_f : float
        Δp of f at the unperturbed lattice, in lattice spacings (1: today's f̄).
    dp_follows_h : bool

    Returns
    -------
    dict: ``Wh``, ``Whh`` (Np, M); ``W0h``, ``W0hh`` (Np,) (the r = 0 self terms);
    ``gWh`` = ∂_h∇W, ``gWfh`` = ∂_h(f^n∇W) (Np, M, d); and the base tables with this
    ``dp_f``: ``HR`` (Np, M, d, d) = Hess[W^{n+1}/((n+1)W(Δp)^n)], ``gWf`` = f^n∇W.

    Examples
    --------
    >>> from dispersion.kernels import get_kernel
    >>> ker = get_kernel("cubic_spline")
    >>> tab = h_tables(ker, 1, np.array([[1.0], [-1.0]]), np.array([1.5]), np.array([4.0]))
    >>> e = 1e-6                      # ∂_hW at r = 1 against a central difference in h
    >>> fd = (ker.W(1.0, 1.5 + e, dim=1) - ker.W(1.0, 1.5 - e, dim=1)) / (2 * e)
    >>> bool(abs(tab["Wh"][0, 0] - fd) < 1e-8)
    True
    """
    h = np.asarray(h, dtype=float)[:, None]
    n = np.asarray(n, dtype=float)[:, None]
    d = float(dim)
    r = np.linalg.norm(offsets, axis=1)[None, :]
    rhat = offsets / r[0][:, None]
    W, W1, W2 = kernel.all_derivatives(r, h, dim=dim)
    W0 = kernel.W(0.0, h[:, 0], dim=dim)
    Wdp, Wdp1, _ = kernel.all_derivatives(float(dp_f), h, dim=dim)
    f = W / Wdp
    fn = f**n
    fnm1 = np.where(f > 0, f ** np.where(f > 0, n - 1, 0.0), 0.0)
    Wh = -(d * W + r * W1) / h
    W1h = -((d + 1) * W1 + r * W2) / h
    Whh = (d * (d + 1) * W + 2 * (d + 1) * r * W1 + r**2 * W2) / h**2
    Wdp_h = -(d * Wdp + dp_f * Wdp1) / h + (Wdp1 * dp_f / h if dp_follows_h else 0.0)
    fh = (Wh - f * Wdp_h) / Wdp
    psi1 = fn * W1                                   # f^n W′
    psi1h = n * fnm1 * fh * W1 + fn * W1h            # ∂_h (f^n W′)
    psi2 = n * fnm1 * W1**2 / Wdp + fn * W2          # (f^n W′)′ = ψ″
    outer = rhat[:, :, None] * rhat[:, None, :]
    eye = np.eye(dim)
    HR = (psi2 - psi1 / r)[..., None, None] * outer + (psi1 / r)[..., None, None] * eye
    return {"Wh": Wh, "Whh": Whh, "W0h": -d * W0 / h[:, 0],
            "W0hh": d * (d + 1) * W0 / h[:, 0] ** 2,
            "gWh": W1h[..., None] * rhat, "gWfh": psi1h[..., None] * rhat,
            "HR": HR, "gWf": psi1[..., None] * rhat}



def lattice_sums(kvec, offsets, tables, spec=None) -> LatticeSums:
    """Contract trigonometric factors (Nk, M) with radial tables (Np, M, ...).

    ``spec`` (default :data:`LATTICE_SUMS`) says which table goes with which factor; a
    sum whose table is missing from ``tables`` is skipped if it is not one of the five
    fluid sums.

    Examples
    --------
    >>> from dispersion.kernels import get_kernel
    >>> off = np.array([[1.0], [-1.0]])
    >>> tab = radial_tables(get_kernel("cubic_spline"), 1, off, np.array([1.0]), np.array([4.0]))
    >>> s = lattice_sums(np.array([[np.pi]]), off, tab)
    >>> round(float(s.GW[0, 0, 0, 0]), 12)     # 2 neighbours x (1 - cos pi) x W''(1) = 4 x 1
    4.0
    """
    spec = LATTICE_SUMS if spec is None else spec
    phase = np.asarray(kvec, dtype=float) @ offsets.T        # (Nk, M)
    trig = {"even": 2.0 * np.sin(0.5 * phase) ** 2,  # = 1 − cos, without cancellation at small k
            "odd": np.sin(phase)}
    Np, M = tables["W"].shape

    def contract(factor, tab):
        flat = tab.reshape(Np, M, -1)
        out = np.einsum("km,pmx->kpx", factor, flat, optimize=True)
        return out.reshape((factor.shape[0], Np) + tab.shape[2:])

    out, extra = {}, {}
    for name, (table, kind) in spec.items():
        if name not in _FIELDS and table not in tables:
            continue
        tab = tables[table]
        scalar = tab.ndim == 2                    # (Np, M): one number per offset
        val = contract(trig[kind], tab[..., None] if scalar else tab)
        if scalar:
            val = val[..., 0]
        (out if name in _FIELDS else extra)[name] = val
    return LatticeSums(**out, extra=extra)
