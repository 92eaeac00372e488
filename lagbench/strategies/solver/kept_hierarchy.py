"""An AMG hierarchy kept from one pressure solve to the next within a run.

The pressure matrix changes every step: its entries move with the particles, and the set
of unknowns changes as particles join or leave the free surface. A hierarchy built on an
earlier matrix remains a good preconditioner of the next one for a while, and its setup
costs several Krylov iterations, so a run keeps it (:class:`KeptHierarchy`, held by the
stepper) and builds a new one when a solve with it costs more iterations than its average
per solve, setup included (linsolve.AMGSolver decides that, from iteration counts alone,
so a run's results never depend on timing).

The kept hierarchy is applied to the current matrix through the unknowns' stable ids (the
particles' ``origin``): the unknowns it was built on and still has (the common block, C)
go through one V-cycle, the new ones (N, particles that left the free surface since) through
their diagonal, in one symmetric block Gauss-Seidel sweep:

    z_N' = D_N^-1 r_N,   z_C = V(r_C - A_CN z_N'),   z_N = D_N^-1 (r_N - A_NC z_C).

Unknowns the hierarchy had and the matrix no longer has get a zero residual. The operator
is fixed for the solve, as BiCGStab and GMRES require.

A checkpoint keeps the matrix the hierarchy was built from (:meth:`KeptHierarchy.state`),
and a resumed run builds the same hierarchy from it, so that it goes on bitwise as the
uninterrupted run would.

References
----------
.. [1] Saad, Y. (2003). Iterative Methods for Sparse Linear Systems, 2nd ed., SIAM,
   Section 1.13 (block relaxation) and Chapter 13 (multigrid as preconditioner).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

MULTIPLIER_ID = np.iinfo(np.int64).max
"""The id of a zero-mean system's multiplier (its last unknown): above every particle's."""

ILU_WAIT_MOST = 64
"""Most AMG solves between two tries of ILU(0) (linsolve.AutoSolver): from rest, where
ILU(0) fails try after try, the tries cost a few per cent of the solves."""

NEW_SHARE_LIMIT = 0.05
"""Largest share of new unknowns the kept hierarchy is applied to; above it, a new one."""


def unknown_ids(origin: np.ndarray, unknowns: np.ndarray, size: int) -> np.ndarray:
    """The stable ids of a system's ``size`` unknowns: the particles' origins, then the
    multiplier's id if the system has one more unknown than particles (zero mean)."""
    ids = np.asarray(origin, dtype=np.int64)[unknowns]
    return np.append(ids, MULTIPLIER_ID) if size > len(ids) else ids


@dataclass
class KeptHierarchy:
    """What a run keeps of its last AMG setup: the hierarchy, the matrix and unknown ids it
    was built on, and its cost so far in Krylov iterations (``cost``: the setup's worth and
    the iterations of the ``solves`` made with it). For linsolve.AutoSolver, which tries
    ILU(0) before AMG, also how many AMG solves to make before trying ILU(0) again
    (``ilu_wait``) and how many were made since it last tried (``amg_solves``)."""

    method: str = ""
    source: sp.csr_matrix | None = None
    ids: np.ndarray | None = None
    cost: float = 0.0
    solves: int = 0
    hierarchy: object = None
    ilu_wait: int = 0
    amg_solves: int = 0
    amg_failed: bool = False
    """AMG missed its tolerance in this run: AutoSolver gives SuperLU what ILU(0) does not
    solve from then on."""

    def keep(self, method: str, matrix: sp.csr_matrix, ids: np.ndarray, hierarchy,
             setup_cost: float) -> None:
        self.method, self.source, self.ids, self.hierarchy = method, matrix, ids, hierarchy
        self.cost, self.solves = setup_cost, 0

    def drop(self) -> None:
        self.keep("", None, None, None, 0.0)

    def count(self, iterations: int) -> None:
        """A solve with the hierarchy took ``iterations``."""
        self.cost += iterations
        self.solves += 1

    def average_cost(self) -> float:
        """Iterations per solve so far, the setup's worth included."""
        return self.cost / max(self.solves, 1)

    def holds(self, method: str) -> bool:
        return self.source is not None and self.method == method

    def preconditioner(self, matrix: sp.csr_matrix, ids: np.ndarray, build):
        """The kept hierarchy as a preconditioner of ``matrix`` (unknowns ``ids``,
        ascending), or None when too many unknowns are new to it. ``build(matrix)`` makes
        the hierarchy when only its source matrix is kept (after a resume)."""
        if self.hierarchy is None:
            self.hierarchy = build(self.source)
        cycle = self.hierarchy.aspreconditioner(cycle="V")
        if len(ids) == len(self.ids) and np.array_equal(ids, self.ids):
            return cycle
        where = np.minimum(np.searchsorted(self.ids, ids), len(self.ids) - 1)
        common = self.ids[where] == ids
        new = ~common
        if new.sum() > NEW_SHARE_LIMIT * len(ids):
            return None
        at = where[common]
        inverse_diagonal = 1.0 / matrix.diagonal()[new]
        from_new = matrix[common][:, new].tocsr()
        to_new = matrix[new][:, common].tocsr()
        size = len(self.ids)

        def apply(residual):
            residual = np.asarray(residual, dtype=float).ravel()
            z = np.empty_like(residual)
            z_new = inverse_diagonal * residual[new]
            kept_residual = np.zeros(size)
            kept_residual[at] = residual[common] - from_new @ z_new
            z_common = cycle(kept_residual)[at]
            z[common] = z_common
            z[new] = inverse_diagonal * (residual[new] - to_new @ z_common)
            return z

        return spla.LinearOperator(matrix.shape, matvec=apply, dtype=float)

    def state(self) -> tuple[dict, dict]:
        """The arrays and the scalars a checkpoint keeps (both empty: nothing kept)."""
        waits = {"ilu_wait": self.ilu_wait, "amg_solves": self.amg_solves,
                 "amg_failed": self.amg_failed}
        if self.source is None:
            return {}, waits
        source = self.source
        arrays = {"indptr": source.indptr, "indices": source.indices, "data": source.data,
                  "ids": self.ids}
        return arrays, {"method": self.method, "cost": self.cost, "solves": self.solves, **waits}

    def ilu_due(self) -> bool:
        """Whether AutoSolver tries ILU(0) first: no hierarchy is kept, and enough AMG
        solves were made since ILU(0) last failed."""
        return self.source is None and self.amg_solves >= self.ilu_wait

    def ilu_tried(self, converged: bool) -> None:
        """ILU(0) converged (try it first again next time) or not (wait twice as many AMG
        solves as last time, at most ILU_WAIT_MOST, before the next try)."""
        self.ilu_wait = 0 if converged else min(max(2 * self.ilu_wait, 2), ILU_WAIT_MOST)
        self.amg_solves = 0

    def restore(self, arrays: dict, scalars: dict) -> None:
        """Take back a :meth:`state`; the hierarchy itself is built again on first use."""
        self.ilu_wait = int(scalars.get("ilu_wait", 0))
        self.amg_solves = int(scalars.get("amg_solves", 0))
        self.amg_failed = bool(scalars.get("amg_failed", False))
        if not arrays:
            self.drop()
            return
        n = len(arrays["indptr"]) - 1
        matrix = sp.csr_matrix(
            (np.array(arrays["data"]), np.array(arrays["indices"]), np.array(arrays["indptr"])),
            shape=(n, n),
        )
        self.keep(scalars["method"], matrix, np.array(arrays["ids"]), None, 0.0)
        self.cost, self.solves = float(scalars["cost"]), int(scalars["solves"])
