"""Symmetric banded matrices: the boom's m, K and K_bar (eq. 62), whose element k joins nodes k and k + 1.

A `Band` is LAPACK's lower band storage, lower[d, j] = A[j + d, j] for d = 0 .. kd. It is assembled from
element blocks, multiplied, restricted, factorized (Cholesky) and solved in ancf's C (ancf/band.c), so
that the solvers need numpy and no scipy (a process that runs one dynamic simulation spends a good
part of its time importing scipy). `tocsc` gives the scipy matrix, imported then, to those that want one.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import compiled
from problem.boom import ProblemError


class NotPositiveDefinite(ProblemError):
    """A Cholesky factorization met a pivot that is not positive."""


@dataclass(frozen=True, eq=False)
class Band:
    """A symmetric n x n matrix of half-bandwidth kd by its lower band (module doc)."""

    lower: np.ndarray           # (kd + 1, n), float, C order; lower[d, n - d:] is 0

    @property
    def n(self) -> int:
        return self.lower.shape[1]

    @property
    def kd(self) -> int:
        return self.lower.shape[0] - 1

    @property
    def shape(self) -> tuple:
        return (self.n, self.n)

    def __matmul__(self, x):
        """A x for a vector or an n x m array."""
        x = np.ascontiguousarray(x, dtype=float)
        y = np.empty_like(x)
        compiled.library().band_multiply(self.n, self.kd, self.lower.ctypes.data, 1 if x.ndim == 1 else x.shape[1],
                                         x.ctypes.data, y.ctypes.data)
        return y

    def __abs__(self) -> "Band":
        return Band(np.abs(self.lower))

    def __truediv__(self, s: float) -> "Band":
        return Band(self.lower / float(s))

    def __add__(self, other: "Band") -> "Band":
        kd = max(self.kd, other.kd)
        lower = np.zeros((kd + 1, self.n))
        lower[:self.kd + 1] += self.lower
        lower[:other.kd + 1] += other.lower
        return Band(lower)

    def entries(self, rows, cols) -> np.ndarray:
        """The dense block A[rows][:, cols]."""
        rows, cols = np.asarray(rows)[:, None], np.asarray(cols)[None, :]
        d, j = np.abs(rows - cols), np.minimum(rows, cols)
        inside = d <= self.kd
        block = np.zeros(np.broadcast(rows, cols).shape)
        block[inside] = self.lower[d[inside], j[inside]]
        return block

    def principal(self, index) -> "Band":
        """A[index][:, index] for ascending indices: its band is no wider than A's."""
        index = np.asarray(index)
        n = index.size
        lower = np.zeros((self.kd + 1, n))
        for d in range(min(self.kd + 1, n)):
            rows, cols = index[d:], index[:n - d]
            inside = rows - cols <= self.kd
            lower[d, :n - d][inside] = self.lower[(rows - cols)[inside], cols[inside]]
        return Band(lower)

    def kron_identity(self, k: int) -> "Band":
        """A (x) I_k: entry (k i + a, k j + a) = A[i, j]."""
        lower = np.zeros((k * self.kd + 1, k * self.n))
        for a in range(k):
            lower[::k, a::k] = self.lower
        return Band(lower)

    def coordinates(self):
        """rows, columns and values of the nonzeros of the whole matrix (both triangles), by rows, each row's
        in ascending columns."""
        d, j = np.nonzero(self.lower)
        values = self.lower[d, j]
        rows, cols = np.concatenate([j + d, j[d > 0]]), np.concatenate([j, (j + d)[d > 0]])
        values = np.concatenate([values, values[d > 0]])
        order = np.lexsort((cols, rows))
        return rows[order], cols[order], values[order]

    def toarray(self) -> np.ndarray:
        dense = np.zeros(self.shape)
        rows, cols, values = self.coordinates()
        dense[rows, cols] = values
        return dense

    def tocsc(self):
        """The scipy matrix (scipy imported here)."""
        import scipy.sparse as sp
        rows, cols, values = self.coordinates()
        return sp.csc_matrix((values, (rows, cols)), shape=self.shape)


def from_blocks(blocks, n_nodes: int, size: int) -> Band:
    """Sum symmetric element blocks (2 size x 2 size; element k joins nodes k and k + 1) into a Band."""
    kd, n = 2 * size - 1, n_nodes * size
    i, j = np.tril_indices(2 * size)
    lower = np.zeros((kd + 1, n))
    for k, block in enumerate(blocks):
        np.add.at(lower, (i - j, k * size + j), np.asarray(block)[i, j])
    return Band(lower)


def of(matrix) -> Band:
    """The Band of a dense symmetric matrix (its lower triangle is read)."""
    matrix = np.asarray(matrix, dtype=float)
    rows, cols = np.nonzero(matrix)
    values = matrix[rows, cols]
    below = rows >= cols
    d, j = (rows - cols)[below], cols[below]
    lower = np.zeros((int(d.max(initial=0)) + 1, matrix.shape[0]))
    np.add.at(lower, (d, j), values[below])
    return Band(lower)


def csr(matrix) -> tuple:
    """(indptr, indices, data) of a matrix's nonzeros by rows, each row's in ascending columns: a Band (both
    triangles) or a dense array; int64 and float64, as ancf/newmark_loop.c reads them."""
    if isinstance(matrix, Band):
        rows, cols, values = matrix.coordinates()
        n_rows = matrix.n
    else:
        matrix = np.asarray(matrix, dtype=float)
        rows, cols = np.nonzero(matrix)
        values, n_rows = matrix[rows, cols], matrix.shape[0]
    return _triple(rows, cols, values, n_rows)


@dataclass(frozen=True, eq=False)
class Cholesky:
    """A = L L^T of a symmetric positive definite Band; L by its lower band (factor.lower[d, j] = L[j + d, j])."""

    factor: Band

    def solve(self, b) -> np.ndarray:
        """A^{-1} b for a vector or an n x m array."""
        x = np.array(b, dtype=float, order="C")
        compiled.library().band_solve(self.factor.n, self.factor.kd, self.factor.lower.ctypes.data,
                                      1 if x.ndim == 1 else x.shape[1], x.ctypes.data)
        return x

    def sweeps(self) -> tuple:
        """L as ancf/newmark_loop.c's cholesky_solve sweeps it: `strictly_lower`, `strictly_upper` and 1 / L_jj."""
        return self.strictly_lower(), self.strictly_upper(), 1.0 / self.factor.lower[0]

    def strictly_lower(self) -> tuple:
        """L's nonzeros below the diagonal by rows, each row's in ascending columns (csr's triple)."""
        L = self.factor.lower
        d, j = np.nonzero(L[1:])
        d += 1
        order = np.lexsort((j, j + d))
        rows, cols = (j + d)[order], j[order]
        return _triple(rows, cols, L[d[order], j[order]], self.factor.n)

    def strictly_upper(self) -> tuple:
        """L^T's nonzeros above the diagonal by rows (L's below it by columns), each row's in ascending columns."""
        L = self.factor.lower
        d, j = np.nonzero(L[1:])
        d += 1
        order = np.lexsort((d, j))
        return _triple(j[order], (j + d)[order], L[d[order], j[order]], self.factor.n)


def _triple(rows, cols, values, n_rows) -> tuple:
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n_rows), out=indptr[1:])
    return indptr, np.ascontiguousarray(cols, dtype=np.int64), np.ascontiguousarray(values, dtype=float)


def cholesky(A: Band, what: str = "the matrix") -> Cholesky:
    """A = L L^T (ancf/band.c); NotPositiveDefinite, naming `what`, at a pivot that is not positive."""
    lower = np.array(A.lower, dtype=float, order="C")
    failed = compiled.library().band_cholesky(A.n, A.kd, lower.ctypes.data)
    if failed:
        raise NotPositiveDefinite(f"{what} is not positive definite: Cholesky pivot {failed - 1} of {A.n} is not "
                                  "positive (a boom that is not held, or a modulus or a density that is not positive)")
    return Cholesky(Band(lower))
