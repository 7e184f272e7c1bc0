"""Shared checks of the particle-mode tests (fluid and solid)."""
import numpy as np


def assert_sparse_matches_dense(sparse, dense, n=20):
    """The sparse solve's fastest ``n`` modes are the dense solve's: growth rates and ω²
    to 1e-8, and the same displacement (|<u_sparse, u_dense>| = 1 to 1e-6) wherever the
    growth is not degenerate (at least 5 such modes)."""
    np.testing.assert_allclose(sparse.growth, dense.growth[:n], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(sparse.omega2, dense.omega2[:n], atol=1e-8)
    g = dense.growth.values[:n + 1]
    single = [k for k in range(n) if min(abs(g[k] - g[k - 1]) if k else 1,
                                         abs(g[k + 1] - g[k])) > 1e-6]
    assert len(single) >= 5
    for k in single:
        ov = abs(float((sparse.displacement[k] * dense.displacement[k]).sum()))
        assert ov > 1 - 1e-6, (k, ov)
