"""The solvers' low-level pieces: scipy's compiled sparse kernels, raw CSR, dot, dtypes.

This is the one module of the solvers that reaches scipy's private API
(``scipy.sparse._sparsetools``; numpy's huge-page switch, which the setup
uses, is in :mod:`fluidplan.core.pages`).  Each use is probed once, on a tiny case, at
import; whatever does not load or does not give the expected numbers is
``None`` and the public fallback runs instead.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..indexing import index_dtype as _index_dtype

__all__ = ["SPARSETOOLS", "COO_MATVEC", "Csr", "dot", "index_dtype", "entry_rows",
           "node_priority"]


def _csr_kernels_work(st) -> bool:
    """``coo_tocsr`` (a linear counting sort), ``csr_sort_indices`` and
    ``csr_sum_duplicates`` (merge parallel entries) and ``csr_matvec``
    (``y += A x`` in place, no temporary, no Python-level checks)."""
    r = np.array([1, 0, 1, 1], dtype=np.int32)
    c = np.array([1, 1, 0, 1], dtype=np.int32)
    v = np.array([1.0, 2.0, 3.0, 4.0])
    ip, ix, dx = np.empty(3, np.int32), np.empty(4, np.int32), np.empty(4)
    st.coo_tocsr(2, 2, 4, r, c, v, ip, ix, dx)
    st.csr_sort_indices(2, ip, ix, dx)
    st.csr_sum_duplicates(2, 2, ip, ix, dx)
    y = np.ones(2)
    st.csr_matvec(2, 2, ip, ix, dx, np.array([10.0, 100.0]), y)
    return list(ip) == [0, 1, 3] and y[0] == 201.0 and y[1] == 531.0


def _coo_matvec_works(st) -> bool:
    """``coo_matvec``: ``y += A x`` for a COO matrix (the residual check's ``W x``)."""
    y = np.zeros(2)
    st.coo_matvec(3, np.array([0, 1, 1], dtype=np.int32), np.array([1, 0, 1], dtype=np.int32),
                  np.ones(3), np.array([2.0, 5.0]), y)
    return y[0] == 5.0 and y[1] == 7.0


def _works(probe, st) -> bool:
    try:
        return bool(probe(st))
    except Exception:  # pragma: no cover - a changed private API
        return False


def _load_sparsetools():
    """scipy's compiled kernels, each checked once: ``(csr module or None, coo_matvec or None)``."""
    try:
        from scipy.sparse import _sparsetools as st
    except ImportError:  # pragma: no cover - a changed private API
        return None, None
    csr = st if _works(_csr_kernels_work, st) else None
    coo = st.coo_matvec if _works(_coo_matvec_works, st) else None
    return csr, coo


#: The CSR kernels (``coo_tocsr``, ``csr_sort_indices``, ``csr_sum_duplicates``,
#: ``csr_matvec``), or ``None``: :class:`Csr` then falls back to scipy matrices.
#: ``COO_MATVEC``: scipy's ``y += A x`` for COO, or ``None`` (weighted bincounts).
SPARSETOOLS, COO_MATVEC = _load_sparsetools()


def dot(x: np.ndarray, y: np.ndarray) -> float:
    """``x · y`` without multithreaded BLAS.

    A threaded ``ddot`` on vectors of this length loses more to waking threads
    (and to other processes on a shared machine) than it gains.
    """
    return float(np.einsum("i,i->", x, y))


def index_dtype(size: int):
    """The index dtype for arrays indexing ``size`` things (int32 unless too many)."""
    return _index_dtype(size)


def entry_rows(indptr: np.ndarray, dtype) -> np.ndarray:
    """The row of every stored entry of a CSR matrix with this ``indptr``."""
    return np.repeat(np.arange(indptr.size - 1, dtype=dtype), np.diff(indptr))


def node_priority(n: int) -> np.ndarray:
    """A fixed pseudo-random priority per node (deterministic, no RNG state)."""
    i = np.arange(n, dtype=np.uint64)
    return (i * np.uint64(2654435761) + np.uint64(12345)) % np.uint64(4294967291)


class Csr:
    """A CSR matrix kept as raw arrays; :meth:`addmul` is ``y += A @ x`` in place."""

    __slots__ = ("m", "k", "indptr", "indices", "data", "_mat")

    def __init__(self, m: int, k: int, indptr, indices, data):
        self.m, self.k = int(m), int(k)
        idx = index_dtype(max(int(indices.size), self.m, self.k))
        self.indptr = np.ascontiguousarray(indptr, dtype=idx)
        self.indices = np.ascontiguousarray(indices, dtype=idx)
        self.data = np.ascontiguousarray(data, dtype=np.float64)
        self._mat = None
        if SPARSETOOLS is None:  # pragma: no cover - fallback
            self._mat = self.scipy()

    @classmethod
    def from_coo(cls, m: int, k: int, rows, cols, vals, *, merge: bool = False) -> Csr:
        """The ``m x k`` matrix with entries ``(rows, cols, vals)``.

        Parallel entries stay separate unless ``merge`` (they add up either
        way in a product; merging only saves work).
        """
        nnz = int(rows.size)
        idx = index_dtype(max(nnz, m, k))
        vals = np.asarray(vals, dtype=np.float64)
        st = SPARSETOOLS
        if st is None:  # pragma: no cover - fallback
            mat = sp.coo_matrix((vals, (rows, cols)), shape=(m, k)).tocsr()
            return cls(m, k, mat.indptr, mat.indices, mat.data)
        indptr = np.empty(m + 1, dtype=idx)
        indices = np.empty(nnz, dtype=idx)
        data = np.empty(nnz)
        st.coo_tocsr(m, k, nnz, np.asarray(rows, dtype=idx), np.asarray(cols, dtype=idx),
                     vals, indptr, indices, data)
        if merge:
            st.csr_sort_indices(m, indptr, indices, data)
            st.csr_sum_duplicates(m, k, indptr, indices, data)
            nnz = int(indptr[-1])
            indices, data = indices[:nnz].copy(), data[:nnz].copy()
        return cls(m, k, indptr, indices, data)

    @classmethod
    def from_scipy(cls, m: sp.spmatrix, factor: float = 1.0) -> Csr:
        """A scipy sparse matrix as raw CSR, its entries times ``factor``."""
        m = m.tocsr()
        return cls(m.shape[0], m.shape[1], m.indptr, m.indices, m.data * factor)

    @property
    def nnz(self) -> int:
        return int(self.data.size)

    def rows(self) -> np.ndarray:
        """The row of every stored entry."""
        return entry_rows(self.indptr, self.indices.dtype)

    def remap_columns(self, inv: np.ndarray) -> None:
        """Renumber the columns: column ``j`` becomes ``inv[j]``."""
        self.indices = np.ascontiguousarray(inv[self.indices], dtype=self.indices.dtype)
        if self._mat is not None:  # pragma: no cover - fallback
            self._mat = self.scipy()

    def scale(self, factor: float) -> None:
        self.data *= factor
        if self._mat is not None:  # pragma: no cover - fallback
            self._mat = self.scipy()

    def row_slice(self, lo: int, hi: int) -> Csr:
        s, e = int(self.indptr[lo]), int(self.indptr[hi])
        return Csr(hi - lo, self.k, self.indptr[lo:hi + 1] - s, self.indices[s:e],
                   self.data[s:e])

    def addmul(self, x: np.ndarray, y: np.ndarray) -> None:
        if self._mat is None:
            SPARSETOOLS.csr_matvec(self.m, self.k, self.indptr, self.indices, self.data, x, y)
        else:  # pragma: no cover - fallback
            y += self._mat @ x

    def matmul(self, x: np.ndarray) -> np.ndarray:
        y = np.zeros(self.m)
        self.addmul(x, y)
        return y

    def scipy(self) -> sp.csr_matrix:
        return sp.csr_matrix((self.data, self.indices, self.indptr), shape=(self.m, self.k))
