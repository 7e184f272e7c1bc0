"""The operator module: D(k) as a sum of named terms, the seam later terms slot into.

* the fused assembly equals the plain sum of every term's own contribution (1e-14);
* a new term (a generic object, or an outer term on a new lattice sum) adds exactly its
  contribution, so the variable-h and elastic terms can be written on top of it;
* D is affine in ε (the critical-ε search relies on it), for R frozen and R local;
* the lattice objects' supercells are the lattices (nearest neighbour 1, density 1/V).
"""
from __future__ import annotations

import numpy as np
import pytest

import dispersion
from dispersion import operator as op
from dispersion.lattice_sums import LATTICE_SUMS, lattice_sums, radial_tables


def _setup(lattice="square", **kw):
    kw = {"h_over_dp": [1.1, 1.4], "n": [2.0, 4.0], "eps": [0.0, 0.3, 1.0],
          "rho_ratio": [0.9, 1.03], "direction": 0.4 if lattice != "cubic" else [1, 2, 3],
          **kw}
    return dispersion.prepare(np.linspace(0.2, 3.0, 5), lattice=lattice, **kw)


@pytest.mark.parametrize("lattice", ["chain", "square", "hexagonal", "cubic"])
@pytest.mark.parametrize("local_R", [True, False])
def test_fused_assembly_is_the_sum_of_the_terms(lattice, local_R):
    st = _setup(lattice, direction=0.0 if lattice == "chain" else
                [1, 2, 3] if lattice == "cubic" else 0.4)
    c = op.fluid_coefficients(st.params, st.eos, st.mass, positive_term=True, local_R=local_R)
    terms = op.fluid_terms(local_R)
    D = op.assemble(st.sums, c, terms)
    ref = sum(t.contribution(st.sums, c) for t in terms)
    assert np.max(np.abs(D - ref)) <= 1e-14 * np.max(np.abs(ref))
    # and it is what the public D(k) returns (direction and γ are scalars: squeezed)
    pub = dispersion.dynamical_matrix(st.k, lattice=lattice, local_R=local_R,
                                      direction=0.0 if lattice == "chain" else
                                      [1, 2, 3] if lattice == "cubic" else 0.4,
                                      h_over_dp=[1.1, 1.4], n=[2.0, 4.0], eps=[0.0, 0.3, 1.0],
                                      rho_ratio=[0.9, 1.03])
    assert pub.dims == ("k", "h_over_dp", "n", "eps", "rho_ratio", "i", "j")
    assert np.array_equal(pub.values, D[0, ..., 0, :, :])


def test_a_new_term_adds_exactly_its_contribution():
    """A generic term (tensor coefficient, as the elastic operator will have) and an outer
    term on a new lattice sum (as the variable-h term will be)."""
    st = _setup()
    c = op.fluid_coefficients(st.params, st.eos, st.mass, positive_term=True, local_R=True)
    base = op.assemble(st.sums, c, op.fluid_terms(True))

    class Shear:                      # μ-like: coefficient × (G_W with a rotated tensor)
        name, needs = "shear", ("GW",)

        def contribution(self, sums, coef, layout=op.GRID):
            Q = np.array([[0.0, 1.0], [1.0, 0.0]])
            return layout.coef(coef.m, 2) * layout.sums(sums.GW @ Q, 2)

    D = op.assemble(st.sums, c, op.fluid_terms(True) + (Shear(),))
    np.testing.assert_allclose(D - base, Shear().contribution(st.sums, c), rtol=0,
                               atol=1e-14 * np.max(np.abs(base)))
    # a new odd lattice sum through the spec (here a copy of ∇W, so u = t)
    lat, ker = st.lattice, st.kernel
    hh, nn = np.meshgrid(st.params["h_over_dp"], st.params["n"], indexing="ij")
    off = lat.offsets(ker.radius * st.params["h_over_dp"].max())
    tab = radial_tables(ker, 2, off, hh.ravel(), nn.ravel())
    tab["dhW"] = tab["gW"].copy()
    kv = st.khat[:, None, :] * st.k[None, :, None]
    s = lattice_sums(kv.reshape(-1, 2), off, tab, spec={**LATTICE_SUMS, "u": ("dhW", "odd")})
    s = s.map(lambda a: a.reshape((1, st.k.size) + hh.shape + a.shape[2:]))
    assert np.array_equal(s.get("u"), s.get("t"))
    extra = op.OuterTerm("variable_h_like", "u", "t", lambda cc: 0.5 * cc.m**2 * cc.B)
    D2 = op.assemble(s, c, op.fluid_terms(True) + (extra,))
    np.testing.assert_allclose(D2 - base, extra.contribution(s, c), rtol=0,
                               atol=1e-14 * np.max(np.abs(base)))
    with pytest.raises(ValueError, match="no lattice sum 'nope'"):
        s.get("nope")


@pytest.mark.parametrize("local_R", [True, False])
def test_D_is_affine_in_eps(local_R):
    """D(ε) = D(0) + ε (D(1) − D(0)) to round-off, the premise of the critical-ε search;
    also in compression (the 0.01 positive-pressure term (2.9) is linear in P, not ε)."""
    for rho in (0.95, 1.02):
        D = dispersion.dynamical_matrix(np.linspace(0.1, 3.1, 7), direction=0.3, lattice="hexagonal",
                                        eps=[0.0, 1.0, 0.37, 2.5], rho_ratio=rho,
                                        local_R=local_R).values
        e = np.array([0.37, 2.5])[None, :, None, None]
        lin = D[:, :1] + e * (D[:, 1] - D[:, 0])[:, None]
        assert np.max(np.abs(D[:, 2:] - lin)) < 1e-13 * np.max(np.abs(D))


@pytest.mark.parametrize("lattice, cells", [("hexagonal", 6), ("bcc", 4), ("square", 5)])
def test_supercell_is_the_lattice(lattice, cells):
    """Every particle has the lattice's nearest-neighbour shell at distance 1 (minimum
    image), the box holds N = volume/V particles, and the commensurate plane waves are
    orthogonal on the sites (N distinct k modulo the reciprocal lattice)."""
    lat = dispersion.get_lattice(lattice)
    x, box = lat.supercell(cells)
    box = np.asarray(box)
    assert x.shape[0] * lat.volume == pytest.approx(np.prod(box), rel=1e-12)
    d = x[:, None, :] - x[None, :, :]
    d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=-1)
    r = np.where(r < 1e-9, np.inf, r)
    assert np.allclose(r.min(axis=1), 1.0, atol=1e-12)
    shell = len(lat.offsets(1.0 + 1e-6))
    assert np.all(np.sum(np.isclose(r, 1.0, atol=1e-9), axis=1) == shell)
    kv = np.vstack([np.zeros((1, lat.dim)), lat.commensurate_kvectors(cells)])
    F = np.exp(1j * x @ kv.T)
    np.testing.assert_allclose(F.conj().T @ F, x.shape[0] * np.eye(kv.shape[0]), atol=1e-8)


def test_supercell_errors():
    with pytest.raises(ValueError, match="even"):
        dispersion.get_lattice("hexagonal").supercell(5)
    with pytest.raises(ValueError, match="no rectangular supercell"):
        dispersion.get_lattice("fcc").supercell(4)
