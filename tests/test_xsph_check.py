"""The solver's XSPH sign check: the compiled χ(k) sums against the definition.

χ_a(k) = 1 − ε_X Σ_b (m_b/ρ_b)(1 − cos k·r_ab) W_ab of (4.14), at the sampled particles
and wavevectors of :mod:`simulate.xsph_check`, is summed here pair by pair with numpy
(a cosine per pair and wavevector, scattered with ``np.add.at``) and compared with the
compiled loop, which gets its cosines from the angle-addition recurrence.
"""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from dispersion import get_kernel
from simulate import xsph_check


def _reference(x, m, rho, i, j, W, eps_x, box):
    """min over the sampled rows and wavevectors of χ, by the definition."""
    n, dim = x.shape
    keep = W > 0
    i, j, W = i[keep], j[keep], W[keep]
    stride = max(1, int(np.ceil(n / xsph_check.SAMPLE)))
    r = x[i] - x[j]
    per = box > 0
    r[:, per] -= box[per] * np.round(r[:, per] / box[per])
    r_min = float(np.min(np.linalg.norm(r, axis=1)))
    mags = (xsph_check.K_FIRST + xsph_check.K_STEP * np.arange(xsph_check.K_COUNT)) \
        * np.pi / r_min
    dirs = xsph_check._directions(dim)
    k = (dirs[:, None, :] * mags[None, :, None]).reshape(-1, dim)
    vol = m / rho
    omc = 1.0 - np.cos(r @ k.T)
    s = np.zeros((n, k.shape[0]))
    np.add.at(s, i, (vol[j] * W)[:, None] * omc)
    np.add.at(s, j, (vol[i] * W)[:, None] * omc)
    return float(np.min(1.0 - eps_x * s[np.arange(0, n, stride)]))


def _cloud(dim, n_side, periodic, seed):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(n_side, dtype=float)] * dim, indexing="ij"),
                 -1).reshape(-1, dim)
    x = g + 0.15 * rng.standard_normal(g.shape)
    box = np.full(dim, float(n_side)) if periodic else np.zeros(dim)
    if periodic:
        x %= n_side
    h = 1.3
    tree = cKDTree(x, boxsize=box if periodic else None)
    pairs = tree.query_pairs(2 * h * 1.1, output_type="ndarray")   # with a Verlet skin
    i, j = pairs[:, 0], pairs[:, 1]
    r = x[i] - x[j]
    per = box > 0
    r[:, per] -= box[per] * np.round(r[:, per] / box[per])
    W = get_kernel("cubic_spline").W(np.linalg.norm(r, axis=1), h, dim=dim)
    m = 0.9 + 0.2 * rng.random(len(x))
    rho = 0.95 + 0.1 * rng.random(len(x))
    return x, m, rho, i, j, W, box


@pytest.mark.parametrize("dim,n_side,periodic", [(1, 300, False), (2, 40, False),
                                                 (2, 70, True), (3, 9, True)])
def test_compiled_chi_equals_the_definition(dim, n_side, periodic):
    """Every sampled row and wavevector, 1D–3D, open and periodic, with more particles
    than the sample in 2D (70² = 4900: every third particle): to 1e-12."""
    x, m, rho, i, j, W, box = _cloud(dim, n_side, periodic, seed=dim)
    for eps_x in (0.5, 3.0):
        ref = _reference(x, m, rho, i, j, W, eps_x, box)
        got = xsph_check.xsph_factor_min(x, m, rho, i, j, W, eps_x,
                                         box=box if periodic else None)
        assert got == pytest.approx(ref, abs=1e-12)
