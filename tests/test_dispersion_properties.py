"""Property tests of the dispersion engine: symmetries of D(k) and the continuum limit.

Symmetries (hypothesis): ω²(k) = ω²(−k), invariance under reciprocal-lattice shifts
k → k + G and under the lattice point group; D symmetric for frozen R.  Continuum
limit: ω/k → c_s (plus the artificial-pressure term ρ̄R̄∫ψ dV, computed here by
quadrature) as k → 0, with an error that tends to 0 as h/Δp grows.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

import dispersion
from dispersion import dynamical_matrix, get_lattice, omega2

FAST = settings(max_examples=25, deadline=None, derandomize=True)

kmag = st.floats(0.05, 6.0)
angle = st.floats(-math.pi, math.pi)
hdp = st.floats(1.0, 2.0)
eps_s = st.floats(0.0, 0.5)
rho_s = st.sampled_from([0.9, 0.95, 1.0, 1.05])
n_s = st.sampled_from([1.0, 2.5, 4.0, 6.0])
kernel_s = st.sampled_from(["cubic_spline", "wendland_c2", "quintic", "gaussian"])
vec3 = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.2)


def _D(k, direction, **kw):
    return dynamical_matrix(k, direction=direction, **kw).values


def _close(a, b, tol=1e-10):
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-3)
    np.testing.assert_allclose(a, b, rtol=0, atol=tol * scale)


def _eig_sorted(D):
    w = np.linalg.eigvals(D)
    return w[np.lexsort((w.imag, w.real))]


# ---------------------------------------------------------------- k → −k ----------

@FAST
@given(k=kmag, th=angle, h=hdp, eps=eps_s, rho=rho_s, kernel=kernel_s,
       model=st.sampled_from(dispersion.MODELS))
def test_even_in_k(k, th, h, eps, rho, kernel, model):
    """ω²(k) = ω²(−k), as −k and as the direction θ + π (every model)."""
    kw = dict(kernel=kernel, h_over_dp=h, eps=eps, rho_ratio=rho, model=model)
    a = omega2(k, direction=th, **kw).values
    b = omega2(-k, direction=th, **kw).values
    c = omega2(k, direction=th + math.pi, **kw).values
    _close(a, b)
    _close(a, c)


# ------------------------------------------------------ reciprocal-lattice shift ----

@FAST
@given(k=kmag, th=angle, h=hdp, eps=eps_s, rho=rho_s, local_R=st.booleans(),
       lattice=st.sampled_from(["square", "hexagonal"]),
       G=st.tuples(st.integers(-2, 2), st.integers(-2, 2)).filter(lambda g: g != (0, 0)))
def test_reciprocal_shift_2d(k, th, h, eps, rho, local_R, lattice, G):
    """D(k + G) = D(k) for any reciprocal vector G = n₁b₁ + n₂b₂ (k given as |k|, angle)."""
    lat = get_lattice(lattice)
    kv = k * np.array([math.cos(th), math.sin(th)])
    kg = kv + np.array(G) @ lat.reciprocal
    kw = dict(lattice=lattice, h_over_dp=h, eps=eps, rho_ratio=rho, local_R=local_R)
    a = _D(k, th, **kw)
    b = _D(float(np.linalg.norm(kg)), math.atan2(kg[1], kg[0]), **kw)
    _close(a, b, 1e-9)


@settings(max_examples=12, deadline=None, derandomize=True)
@given(k=st.floats(0.1, 4.0), v=vec3, lattice=st.sampled_from(["cubic", "bcc", "fcc"]),
       G=st.tuples(*[st.integers(-1, 1)] * 3).filter(lambda g: g != (0, 0, 0)))
def test_reciprocal_shift_3d(k, v, lattice, G):
    """D(k + G) = D(k) on the 3D lattices (direction given as a vector)."""
    lat = get_lattice(lattice)
    v = np.array(v) / np.linalg.norm(v)
    kg = k * v + np.array(G) @ lat.reciprocal
    kw = dict(lattice=lattice, h_over_dp=1.3, local_R=True)
    a = _D(k, v, **kw)
    b = _D(float(np.linalg.norm(kg)), kg, **kw)
    _close(a, b, 1e-9)


def test_reciprocal_shift_resolves_a_non_reciprocal_shift():
    """Control: shifting by half a reciprocal vector does change D (so the test can fail)."""
    a = _D(1.0, 0.0, local_R=False)
    b = _D(1.0 + math.pi, 0.0, local_R=False)
    assert np.max(np.abs(a - b)) > 1e-2


@pytest.mark.parametrize("model", ["paper", "longitudinal"])
def test_projected_models_are_not_periodic(model):
    """The paper and longitudinal models project on k̂ (S3 = Σ sin k̂·∇W, k̂·G·k̂), and k̂ of
    k + G is not k̂ of k: unlike the eigenvalues of D they are not periodic in the
    Brillouin zone (recorded: > 1 % change for k = 1 at 0.3 rad, G = (2π, 0))."""
    k, th = 1.0, 0.3
    kg = k * np.array([math.cos(th), math.sin(th)]) + np.array([2 * math.pi, 0.0])
    a = omega2(k, direction=th, model=model).item()
    b = omega2(float(np.linalg.norm(kg)), direction=math.atan2(kg[1], kg[0]), model=model).item()
    assert abs(b / a - 1) > 0.01
    # along a lattice axis with G parallel to k, k̂ is unchanged and periodicity returns
    c = omega2(k + 2 * math.pi, direction=0.0, model=model).item()
    assert abs(c / omega2(k, direction=0.0, model=model).item() - 1) < 1e-10


# --------------------------------------------------------------- point groups -------

def _spectrum(k, th, **kw):
    return omega2(k, direction=th, **kw).values


@FAST
@given(k=kmag, th=angle, h=hdp, eps=eps_s, rho=rho_s, n=n_s,
       model=st.sampled_from(dispersion.MODELS))
def test_square_point_group(k, th, h, eps, rho, n, model):
    """Square lattice (C4v): θ → θ + π/2, θ → −θ, θ → π/2 − θ leave ω² unchanged."""
    kw = dict(lattice="square", h_over_dp=h, eps=eps, rho_ratio=rho, n=n, model=model)
    a = _spectrum(k, th, **kw)
    for th2 in (th + math.pi / 2, -th, math.pi / 2 - th):
        _close(a, _spectrum(k, th2, **kw))


@FAST
@given(k=kmag, th=angle, h=hdp, eps=eps_s, rho=rho_s,
       model=st.sampled_from(dispersion.MODELS))
def test_hexagonal_point_group(k, th, h, eps, rho, model):
    """Hexagonal lattice (C6v): θ → θ + π/3 and θ → −θ leave ω² unchanged."""
    kw = dict(lattice="hexagonal", h_over_dp=h, eps=eps, rho_ratio=rho, model=model)
    a = _spectrum(k, th, **kw)
    for th2 in (th + math.pi / 3, -th):
        _close(a, _spectrum(k, th2, **kw))


def test_square_is_not_isotropic():
    """Control: 0 and π/8 differ on the square lattice at short wavelength."""
    a = _spectrum(3.0, 0.0)
    b = _spectrum(3.0, math.pi / 8)
    assert np.max(np.abs(a - b)) > 1e-3


@settings(max_examples=12, deadline=None, derandomize=True)
@given(k=st.floats(0.1, 4.0), v=vec3, lattice=st.sampled_from(["cubic", "bcc", "fcc"]),
       perm=st.permutations([0, 1, 2]), signs=st.tuples(*[st.sampled_from([-1, 1])] * 3))
def test_cubic_point_group(k, v, lattice, perm, signs):
    """Cubic lattices (O_h): permuting and sign-flipping the direction's components leaves
    every ω² unchanged (full model, R linearised)."""
    v = np.array(v)
    w = np.array(signs) * v[list(perm)]
    kw = dict(lattice=lattice, h_over_dp=1.3)
    _close(_spectrum(k, v, **kw), _spectrum(k, w, **kw))


# -------------------------------------------------------------- symmetric D --------

@FAST
@given(k=kmag, th=angle, h=hdp, eps=eps_s, rho=rho_s, kernel=kernel_s,
       lattice=st.sampled_from(["square", "hexagonal"]))
def test_D_symmetric_for_frozen_R(k, th, h, eps, rho, kernel, lattice):
    """Frozen R: D is a Hessian of a potential, hence symmetric with real ω²."""
    D = _D(k, th, kernel=kernel, lattice=lattice, h_over_dp=h, eps=eps, rho_ratio=rho,
           local_R=False)
    _close(D, D.T, 1e-13)
    w = omega2(k, direction=th, kernel=kernel, lattice=lattice, h_over_dp=h, eps=eps,
               rho_ratio=rho, local_R=False)
    assert not np.iscomplexobj(w.values)


@pytest.mark.parametrize("lattice,direction", [("square", 0.3), ("cubic", [1.0, 0.4, 0.2])])
def test_D_not_symmetric_with_local_R(lattice, direction):
    """With R from the local pressure (P̄ < 0, ε > 0) the m²κ t_f tᵀ term breaks the symmetry."""
    D = _D(2.0, direction, lattice=lattice, local_R=True, eps=0.2, rho_ratio=0.95)
    assert np.max(np.abs(D - D.T)) > 1e-4 * np.max(np.abs(D))
    w = omega2(2.0, direction=direction, lattice=lattice, local_R=True)
    assert w.dtype == complex
    # eigenvalues equal those of the matrix itself
    np.testing.assert_allclose(w.values, _eig_sorted(D), rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------ continuum limit --------

def _psi_integral(kernel, h, n, dim):
    """∫ ψ dV with ψ = W^{n+1} / ((n+1) W(Δp)^n), by quadrature (Δp = 1)."""
    ker = dispersion.get_kernel(kernel)
    Wdp = float(ker.W(1.0, h, dim=dim))
    S = {1: 2.0, 2: 2 * math.pi, 3: 4 * math.pi}[dim]

    def f(r):
        return float(ker.W(r, h, dim=dim)) ** (n + 1) / ((n + 1) * Wdp**n) * S * r ** (dim - 1)

    return quad(f, 0, ker.radius * h, limit=200, epsabs=1e-14, points=[h, 2 * h])[0]


def _continuum_speed2(kernel, h, n, eps, rho, dim=2):
    """Long-wavelength ω²/k² of the continuum: c_s² + ρ̄ R̄ ∫ψ dV (paper 3.20 with W̃ = 1)."""
    eos = dispersion.get_eos("tait")
    P = float(eos.pressure(rho))
    cs2 = float(eos.sound_speed2(rho))
    R = 2 * eps * abs(P) / rho**2 if P < 0 else 0.0
    return cs2 + rho * R * (_psi_integral(kernel, h, n, dim) if R else 0.0)


HS = [1.3, 1.5, 2.0, 2.5, 3.0, 4.0]
# stated tolerance at the largest h (4Δp) and required drop from h = 1.3 to h = 4
CONTINUUM = {"wendland_c4": 5e-5, "quintic": 5e-6, "gaussian_5": 5e-6}


def _kernel(name):
    return dispersion.gaussian(5) if name == "gaussian_5" else name


@pytest.mark.parametrize("eps,rho", [(0.0, 1.05), (0.2, 0.95)])
@pytest.mark.parametrize("name", sorted(CONTINUUM))
def test_continuum_limit_error_tends_to_zero(name, eps, rho):
    """ω/k at k = 1e-6 (where the O(k²h²) dispersion is < 1e-11) against the continuum
    speed, for h/Δp = 1.3 … 4.

    Gaussian truncated at 5h (not the registry's 3h, whose edge jump leaves a ~1e-3 floor,
    see test_kernels.test_first_moment).  The error at the largest h is below the stated
    tolerance and at least 100× smaller than at h = 1.3, and the worst error over h ≥ 3
    is below the best over h ≤ 1.5.
    """
    k = 1e-6
    kern = _kernel(name)
    errs = []
    for h in HS:
        w2 = omega2(k, kernel=kern, h_over_dp=h, eps=eps, rho_ratio=rho, n=4,
                    model="longitudinal", positive_term=False)
        target = _continuum_speed2(kern, h, 4, eps, rho)
        errs.append(abs(math.sqrt(float(w2) / target) / k - 1.0))
    print(f"\n{name} eps={eps} rho={rho}: " +
          ", ".join(f"h={h}: {e:.2e}" for h, e in zip(HS, errs)))
    assert errs[-1] < CONTINUUM[name]
    assert errs[-1] < errs[0] / 100
    assert max(errs[HS.index(3.0):]) < min(errs[:HS.index(1.5) + 1])


def test_full_longitudinal_branch_matches_continuum():
    """The full model's upper branch (R linearised) also tends to the continuum speed."""
    k = 1e-4
    w2 = omega2(k, kernel="wendland_c4", h_over_dp=4.0, eps=0.0, rho_ratio=1.05,
                positive_term=False, model="full")
    ratio = math.sqrt(float(w2.real.isel(branch=1)) / float(w2.c_s) ** 2) / k
    assert abs(ratio - 1) < 5e-5


def test_small_k_has_no_cancellation():
    """ω²/k² is the same at k = 1e-5 and k = 1e-8 (to 1e-9): the (1 − cos k·r) factor is
    computed without cancellation."""
    kw = dict(kernel="wendland_c4", h_over_dp=3.0, eps=0.2, rho_ratio=0.95, model="longitudinal")
    a = float(omega2(1e-5, **kw)) / 1e-10
    b = float(omega2(1e-8, **kw)) / 1e-16
    assert abs(a / b - 1) < 1e-9


@pytest.mark.parametrize("lattice", ["cubic", "bcc", "fcc"])
def test_3d_continuum_and_isotropy(lattice):
    """3D lattices: omega2 returns one row per direction vector, and at long wavelength
    the upper branch gives c_s (h = 2.5Δp, Wendland C4, pure SPH) in every direction."""
    dirs = np.array([[1.0, 0, 0], [1, 1, 0], [1, 1, 1], [0.3, -0.5, 0.8]])
    k = 1e-4
    w2 = omega2(k, lattice=lattice, kernel="wendland_c4", h_over_dp=2.5, eps=0.0,
                rho_ratio=1.05, positive_term=False, direction=dirs)
    assert w2.dims == ("direction", "branch")
    np.testing.assert_allclose(w2.direction_x, dirs[:, 0] / np.linalg.norm(dirs, axis=1))
    ratio = np.sqrt(w2.real.isel(branch=-1).values) / k / float(w2.c_s)
    assert np.all(np.abs(ratio - 1) < 2e-3)
