"""ancf.band: the boom's banded matrices and their Cholesky (ancf/band.c), against numpy's dense algebra."""
import subprocess
import sys

import numpy as np
import pytest

from ancf import band


def _banded_spd(n=40, kd=5, seed=3):
    """A random symmetric matrix of half-bandwidth kd, made positive definite by its diagonal."""
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for d in range(kd + 1):
        values = rng.standard_normal(n - d)
        A[np.arange(d, n), np.arange(n - d)] = values
        A[np.arange(n - d), np.arange(d, n)] = values
    return A + 2.0 * kd * np.eye(n)


def test_a_band_holds_the_matrix_and_its_parts():
    A = _banded_spd()
    B = band.of(A)
    assert B.kd == 5 and B.n == 40
    assert np.array_equal(B.toarray(), A)
    assert np.array_equal(B.tocsc().toarray(), A)
    rows = np.array([0, 3, 7, 8, 20])
    assert np.array_equal(B.entries(rows, np.arange(40)), A[rows])
    kept = np.setdiff1d(np.arange(40), [0, 4, 5, 30])
    assert np.array_equal(B.principal(kept).toarray(), A[np.ix_(kept, kept)])
    assert np.array_equal(B.kron_identity(3).toarray(), np.kron(A, np.eye(3)))
    assert np.array_equal((B + band.of(np.diag(np.arange(40.0)))).toarray(), A + np.diag(np.arange(40.0)))
    indptr, indices, data = band.csr(B)
    dense = np.zeros_like(A)
    for i in range(40):
        assert np.all(np.diff(indices[indptr[i]:indptr[i + 1]]) > 0)      # ascending columns
        dense[i, indices[indptr[i]:indptr[i + 1]]] = data[indptr[i]:indptr[i + 1]]
    assert np.array_equal(dense, A)


def test_product_solve_and_factor_agree_with_numpy():
    A = _banded_spd()
    B = band.of(A)
    x = np.random.default_rng(4).standard_normal((40, 3))
    assert np.allclose(B @ x, A @ x, rtol=0, atol=1e-13 * np.abs(A).max())
    assert np.allclose(B @ x[:, 0], A @ x[:, 0], rtol=0, atol=1e-13 * np.abs(A).max())
    c = band.cholesky(B)
    assert np.allclose(c.solve(x), np.linalg.solve(A, x), rtol=0, atol=1e-12)
    L = np.linalg.cholesky(A)
    assert np.allclose(c.factor.toarray()[np.tril_indices(40)], L[np.tril_indices(40)], rtol=0, atol=1e-13)
    for triple, part in ((c.strictly_lower(), np.tril(L, -1)), (c.strictly_upper(), np.triu(L.T, 1))):
        indptr, indices, data = triple
        dense = np.zeros_like(A)
        for i in range(40):
            dense[i, indices[indptr[i]:indptr[i + 1]]] = data[indptr[i]:indptr[i + 1]]
        assert np.allclose(dense, part, rtol=0, atol=1e-13)


def test_element_blocks_overlap_at_their_shared_node():
    """Two 1-dof-per-node elements [[1, -1], [-1, 1]] on three nodes: the middle diagonal entry is 2."""
    k = np.array([[1.0, -1.0], [-1.0, 1.0]])
    assert np.array_equal(band.from_blocks([k, 2 * k], 3, 1).toarray(),
                          [[1.0, -1.0, 0.0], [-1.0, 3.0, -2.0], [0.0, -2.0, 2.0]])


def test_a_matrix_that_is_not_positive_definite_is_named():
    A = _banded_spd()
    A[7, 7] = -100.0
    with pytest.raises(band.NotPositiveDefinite, match="the test matrix is not positive definite: Cholesky pivot 7"):
        band.cholesky(band.of(A), "the test matrix")


def test_a_simulation_and_newtons_statics_import_no_scipy(tmp_path):
    """What keeps a whole 10 s run at a tenth of Exudyn's time: scipy's import is a good part of it."""
    script = ("import sys, math\n"
              "from ancf import dynamics, statics\n"
              "from ancf.assembly import assemble\n"
              "from problem.boom import PAPER\n"
              "m = assemble(PAPER.with_(tip_mass=50.0), 10)\n"
              "statics.static_newton(m, math.radians(30.0))\n"
              "statics.split_iteration(m, math.radians(30.0))\n"
              "dynamics.simulate(m, t_end=5.2)\n"
              "dynamics.simulate(m, t_end=0.01, second_order=True)\n"
              "print(sorted(name for name in sys.modules if name.split('.')[0] == 'scipy'))\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"
