"""Sparse symmetric positive definite solves on a mesh: CG with a multigrid preconditioner.

Both surface-coordinate solves (the direction field's screened Poisson
smoothing and the patches' least-squares fit) are Laplacians on the mesh's
vertices.  Jacobi-preconditioned CG needs a number of iterations that grows
with the mesh's resolution (its condition number grows as 1 / h^2): at 1M
faces it stopped at its iteration cap unconverged, after most of a minute.

:class:`Multigrid` is a smoothed-aggregation V-cycle (Vanek, Mandel, Brezina
1996) whose aggregates are geometric: unknowns that fall in one voxel (of
the same group, e.g. the same patch) form one coarse unknown, the piecewise
constant prolongator is smoothed once with the l1-Jacobi operator, coarse
matrices are Galerkin products, and the coarsest level is factorised
directly.  Used as CG's preconditioner it makes the iteration count nearly
independent of the mesh size, so a solve costs a few dozen sparse products
at every size.  Everything is sequential sparse arithmetic in a fixed order:
the same system gives the same bits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

_COARSEST = 1000          # unknowns solved directly
_VOXEL_EDGES = 2.2        # a level's voxel, in its unknowns' typical spacing
_MAX_LEVELS = 12
_GROW_TRIES = 6           # voxel growths tried before a level counts as not coarsening
# SuperLU's solve slows down a hundredfold beyond a few right-hand sides at once
# (measured at 924 unknowns: 6 columns 0.4 ms, 15 columns 48 ms, 3 x 5 columns
# 1.2 ms), so the coarsest level is solved this many columns at a time.
_LU_COLUMNS = 6


def conjugate_gradient(matrix, rhs: np.ndarray, x0: np.ndarray, tol: float = 1e-6,
                       maxiter: int = 500,
                       precondition: Callable[[np.ndarray], np.ndarray] | None = None
                       ) -> np.ndarray:
    """Preconditioned CG for an SPD sparse matrix and several right-hand sides at once.

    Parameters
    ----------
    matrix : scipy.sparse matrix (n, n)
    rhs, x0 : ndarray (n, k)
        Right-hand sides and the starting guess, one column per system; not modified.
    tol : float
        Stop when every column's preconditioned residual norm has dropped by ``tol``
        relative to its right-hand side's.
    maxiter : int
    precondition : callable, optional
        A symmetric positive definite approximation of the inverse, applied to
        an (n, k) residual; Jacobi (the inverse diagonal) when omitted.
    """
    def dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->j", a, b)

    if precondition is None:
        inv_diag = 1.0 / np.maximum(matrix.diagonal(), 1e-300)[:, None]

        def precondition(r: np.ndarray) -> np.ndarray:
            return r * inv_diag

    x = x0.copy()
    r = rhs - matrix @ x
    z = precondition(r)
    p = z.copy()
    rz = dots(r, z)
    stop = tol * tol * np.maximum(dots(rhs, precondition(rhs)), 1e-300)
    for _ in range(maxiter):
        if np.all(rz <= stop):
            break
        ap = matrix @ p
        pap = dots(p, ap)
        alpha = rz / np.where(pap != 0, pap, 1.0)
        x += alpha * p
        r -= alpha * ap
        z = precondition(r)
        rz_new = dots(r, z)
        beta = rz_new / np.where(rz != 0, rz, 1.0)
        p *= beta
        p += z
        rz = rz_new
    return x


def voxel_aggregates(positions: np.ndarray, size: float,
                     group: np.ndarray | None = None) -> np.ndarray:
    """Aggregate labels (n,) 0..m-1: unknowns in one voxel of ``size`` (and one group)."""
    cell = np.floor(positions / size).astype(np.int64)
    cell -= cell.min(axis=0, initial=0)
    span = cell.max(axis=0, initial=0) + 1
    key = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    if group is not None:
        key = key + np.asarray(group, np.int64) * int(np.prod(span))
    return np.unique(key, return_inverse=True)[1].reshape(-1)


@dataclass
class _Level:
    matrix: Any
    inv_l1: np.ndarray        # (n, 1): 1 / l1 row sums, the smoother
    prolong: Any = None       # (n, n_coarse), None on the coarsest level
    restrict: Any = None
    factor: Any = None        # the coarsest level's factorisation


class Multigrid:
    """A smoothed-aggregation V-cycle for an SPD matrix of unknowns placed in space.

    Parameters
    ----------
    matrix : scipy.sparse matrix (n, n)
        Symmetric positive definite (a Laplacian plus a positive diagonal).
    positions : ndarray (n, 3)
        Where each unknown sits (model units).
    spacing : float
        Typical distance between neighbouring unknowns.
    group : ndarray (n,) of int, optional
        Unknowns of different groups are never aggregated together (e.g. the
        same vertex in two patches, which are independent systems).

    The instance is the preconditioner: call it on an (n, k) residual.
    """

    def __init__(self, matrix, positions: np.ndarray, spacing: float,
                 group: np.ndarray | None = None) -> None:
        import scipy.sparse as sp

        a = sp.csr_matrix(matrix)
        pos = np.asarray(positions, np.float64)
        grp = None if group is None else np.asarray(group, np.int64)
        size = _VOXEL_EDGES * max(float(spacing), 1e-12)
        self.levels: list[_Level] = []
        while True:
            n = a.shape[0]
            inv_l1 = 1.0 / np.maximum(np.asarray(abs(a).sum(axis=1)).ravel(), 1e-300)
            level = _Level(a, inv_l1[:, None])
            self.levels.append(level)
            if n <= _COARSEST or len(self.levels) >= _MAX_LEVELS:
                break
            label = voxel_aggregates(pos, size, grp)
            for _ in range(_GROW_TRIES):  # too few unknowns per voxel: grow them
                if int(label.max()) + 1 <= 0.5 * n:
                    break
                size *= 1.5
                label = voxel_aggregates(pos, size, grp)
            m = int(label.max()) + 1
            if m > 0.8 * n:
                # Nothing left to gather (every group down to an unknown or two, as with
                # many tiny patches): this level is solved directly.
                break
            tentative = sp.csr_matrix((np.ones(n), (np.arange(n), label)), shape=(n, m))
            # One l1-Jacobi step smooths the prolongator (rho(D_l1^-1 A) <= 1).
            prolong = (tentative - sp.diags(inv_l1 * (4.0 / 3.0)) @ (a @ tentative)).tocsr()
            prolong.eliminate_zeros()
            level.prolong, level.restrict = prolong, prolong.T.tocsr()
            a = (level.restrict @ (a @ prolong)).tocsr()
            count = np.bincount(label, minlength=m)[:, None]
            pos = np.stack([np.bincount(label, weights=pos[:, k], minlength=m)
                            for k in range(3)], axis=1) / count
            if grp is not None:
                coarse_grp = np.zeros(m, np.int64)
                coarse_grp[label] = grp
                grp = coarse_grp
            size *= _VOXEL_EDGES
        coarsest = self.levels[-1]
        from scipy.sparse.linalg import splu

        coarsest.factor = splu(sp.csc_matrix(coarsest.matrix))

    def __call__(self, residual: np.ndarray) -> np.ndarray:
        return self._cycle(0, residual)

    def _cycle(self, k: int, r: np.ndarray) -> np.ndarray:
        level = self.levels[k]
        if level.factor is not None:
            if r.ndim == 1 or r.shape[1] <= _LU_COLUMNS:
                return level.factor.solve(r)
            return np.concatenate([level.factor.solve(np.ascontiguousarray(r[:, a:a + _LU_COLUMNS]))
                                   for a in range(0, r.shape[1], _LU_COLUMNS)], axis=1)
        x = r * level.inv_l1
        coarse_r = level.restrict @ (r - level.matrix @ x)
        x += level.prolong @ self._cycle(k + 1, coarse_r)
        x += (r - level.matrix @ x) * level.inv_l1
        return x


__all__ = ["Multigrid", "conjugate_gradient", "voxel_aggregates"]
