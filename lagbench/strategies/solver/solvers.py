"""Linear solvers for the pressure system, each returning the residual it reached.

``direct``: SciPy SuperLU. ``ilu_bicgstab``: compiled BiCGStab preconditioned by ILU(0)
(compiled/krylov.py), started from a first guess (the stepper passes the previous step's
pressure). ``amg``: a pyamg hierarchy (Ruge-Stueben, or smoothed aggregation for symmetric
systems) as preconditioner of BiCGStab, GMRES or CG, kept across a run's steps while it pays
(kept_hierarchy.py). ``auto``: ilu_bicgstab, warm-started; when it fails, SuperLU below
``direct_below`` unknowns, else amg (smoothed aggregation + CG for a symmetric matrix, the
Galerkin and kernel Laplacians; Ruge-Stueben + BiCGStab otherwise, collocation), which also
takes over, above that size, a system ilu_bicgstab does not solve in ``ilu_limit``
iterations.

Why auto chooses so, on the dam break's collocation matrices. Once the flow is under way the
Courant step scales with the particle spacing, so the dt^2-scaled Laplacian of the pressure
matrix keeps its conditioning under refinement, and the previous pressure is a close first
guess: ILU(0)-BiCGStab then takes about as few iterations at twenty thousand unknowns as at
fourteen thousand, each costing well under half a Ruge-Stueben iteration and no setup, and
it beats AMG, with its hierarchy kept or not, by a wide margin at every size measured. From
rest the step is dt_max, not the Courant step, the matrix is far worse conditioned, and the
ILU(0) iterations grow with the size, while AMG's stay at a handful and a kept hierarchy
serves step after step: there AMG wins, increasingly so from ten thousand unknowns on. Hence
ILU(0) first, handing over to AMG when it needs more iterations than a new hierarchy and its
solve cost, and back when the hierarchy stops paying. Ruge-Stueben beats smoothed
aggregation and root-node aggregation (with BiCGStab or GMRES) on these non-symmetric
matrices in setup and in iterations alike. SuperLU's factorisation costs more than the
iterative solves from ten thousand unknowns on and grows faster than both, so it is only
the fallback of the small systems.

Every ``solve(matrix, rhs, x0=None, kept=None, ids=None)`` takes an optional first guess
(the direct solver ignores it) and the run's kept preconditioner with the unknowns' stable
ids (only amg uses them). A solve whose relative residual misses the tolerance raises
``unconverged_solve``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ...compiled.krylov import bicgstab_ilu0
from ...errors import ConfigError, FailureReason, SimulationFailure
from ...registry import Registry
from .kept_hierarchy import KeptHierarchy


@dataclass
class SolveInfo:
    iterations: int
    residual: float


class Solver(Protocol):
    """A linear solver of the pressure system."""

    name: str
    bordered: bool
    """Whether it solves a bordered system, one with a zero on its diagonal (a zero-mean
    pressure's multiplier row, pressure.with_zero_mean)."""

    def solve(
        self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
        kept: KeptHierarchy | None = None, ids: np.ndarray | None = None,
    ) -> tuple[np.ndarray, SolveInfo]:
        """x with matrix @ x = rhs, and the iterations and relative residual it took.
        ``x0``: a first guess (an iterative solver starts from it; None: zero). ``kept``:
        the run's preconditioner kept across steps, and ``ids``: the unknowns' stable ids
        (kept_hierarchy.unknown_ids); a solver that keeps nothing ignores both.

        Raises SimulationFailure (``unconverged_solve``) when the residual misses the
        solver's tolerance.
        """
        ...


SOLVERS = Registry("solver", Solver)


def _relative_residual(matrix, x, rhs) -> float:
    norm = np.linalg.norm(rhs)
    return float(np.linalg.norm(rhs - matrix @ x) / (norm if norm > 0 else 1.0))


def _checked(matrix, x, rhs, iterations, tol, name) -> tuple[np.ndarray, SolveInfo]:
    residual = _relative_residual(matrix, x, rhs) if np.all(np.isfinite(x)) else float("inf")
    if not residual <= tol:
        failure = SimulationFailure(
            FailureReason.UNCONVERGED_SOLVE,
            f"{name} reached relative residual {residual:.3g} > tol {tol:g} "
            f"after {iterations} iterations on {len(rhs)} unknowns",
        )
        failure.iterations = iterations
        raise failure
    return x, SolveInfo(iterations, residual)


@SOLVERS.register("direct")
@dataclass(frozen=True)
class DirectSolver:
    """SciPy's SuperLU, in its symmetric mode first (see ``solve``), then with partial
    pivoting.

    Parameters
    ----------
    tol : float
        Largest accepted relative residual.

    References
    ----------
    .. [1] Li, X. S. (2005). An overview of SuperLU: algorithms, implementation, and user
       interface. ACM Transactions on Mathematical Software 31, 302-325.
    """

    bordered: ClassVar[bool] = True
    tol: float = 1e-8

    def solve(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
              kept: KeptHierarchy | None = None, ids: np.ndarray | None = None):
        if len(rhs) == 0:
            return rhs.copy(), SolveInfo(0, 0.0)
        csc = matrix.tocsc()
        try:
            # The pressure matrices have a symmetric pattern and a strong diagonal: SuperLU's
            # symmetric mode (ordering of A + A^T, diagonal pivots) factorises them about
            # 30 % faster than the general mode; if its residual misses, pivot as usual.
            x = spla.splu(
                csc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            ).solve(rhs)
            residual = _relative_residual(matrix, x, rhs)
            if residual <= self.tol:
                return x, SolveInfo(1, residual)
        except RuntimeError:
            pass
        try:
            x = spla.splu(csc).solve(rhs)
        except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
            raise SimulationFailure(
                FailureReason.UNCONVERGED_SOLVE, f"direct solve failed: {exc}"
            ) from None
        return _checked(matrix, x, rhs, 1, self.tol, "direct solve")


HIERARCHY_SEED = 0
"""Seed of the random start vectors an AMG setup draws (AMGSolver.build)."""


@SOLVERS.register("amg")
@dataclass(frozen=True)
class AMGSolver:
    """A pyamg hierarchy as the preconditioner of a Krylov method, started from ``x0``.

    Given a run's :class:`~lagbench.strategies.solver.kept_hierarchy.KeptHierarchy`
    (``kept``) and the unknowns' stable ids (``ids``), the hierarchy of an earlier step
    preconditions this one's matrix while it pays. Its cost per solve so far, in iterations,
    is its setup (``setup_cost`` iterations' worth) plus the iterations of every solve with
    it, divided by those solves; while a solve takes no more iterations than that average the
    hierarchy is kept, and once one takes more, the next solve builds a new one (the rule that keeps
    the average cost per solve lowest when the iterations rise with the hierarchy's age).
    So a hierarchy lives long while the flow changes slowly and is rebuilt every other step
    or so through a splash; the decision rests on iteration counts alone, so a run's results
    never depend on timing. A solve with the kept hierarchy that misses the tolerance is
    done again with a new one.

    Parameters
    ----------
    method : str
        ``ruge_stuben`` (classical AMG) or ``smoothed_aggregation``.
    krylov : str
        ``bicgstab``, ``gmres`` or ``cg`` (symmetric matrices only).
    tol : float
        Relative tolerance of the Krylov method; the true residual may reach 10 tol.
    maxiter : int
        Most Krylov iterations.
    setup_cost : float
        The cost of a setup in Krylov iterations (0: a new hierarchy every solve).

    References
    ----------
    .. [1] Bell, N., Olson, L. N. & Schroder, J. (2022). PyAMG: algebraic multigrid solvers in
       Python. Journal of Open Source Software 7(72), 4142.
    .. [2] Ruge, J. W. & Stüben, K. (1987). Algebraic multigrid. In S. F. McCormick (ed.),
       Multigrid Methods, SIAM, 73-130.
    .. [3] Vaněk, P., Mandel, J. & Brezina, M. (1996). Algebraic multigrid by smoothed aggregation
       for second and fourth order elliptic problems. Computing 56, 179-196.
    .. [4] van der Vorst, H. A. (1992). Bi-CGSTAB: a fast and smoothly converging variant of Bi-CG
       for the solution of nonsymmetric linear systems. SIAM Journal on Scientific and Statistical
       Computing 13, 631-644.
    """

    bordered: ClassVar[bool] = True
    method: str = "ruge_stuben"
    krylov: str = "bicgstab"
    tol: float = 1e-8
    maxiter: int = 200
    setup_cost: float = 5.0

    def __post_init__(self) -> None:
        if self.method not in ("ruge_stuben", "smoothed_aggregation"):
            raise ConfigError(
                f"amg method must be ruge_stuben or smoothed_aggregation, got {self.method!r}"
            )
        if self.krylov not in ("bicgstab", "gmres", "cg"):
            raise ConfigError(f"amg krylov must be bicgstab, gmres or cg, got {self.krylov!r}")
        if not self.setup_cost >= 0:
            raise ConfigError(f"amg setup_cost must be >= 0, got {self.setup_cost}")

    def build(self, matrix: sp.csr_matrix):
        import pyamg  # here: most runs never build a hierarchy, and it slows start-up

        # Smoothed aggregation estimates the spectral radius of D^-1 A for its prolongation
        # smoother from a start vector drawn from NumPy's legacy global generator (pyamg's
        # jacobi_prolongation_smoother says so): unseeded, every run built another
        # hierarchy, and the same case solved to other round-off from run to run. Seeding
        # that generator makes the hierarchy a function of the matrix; the caller's draws
        # go on from where they were.
        state = np.random.get_state()  # noqa: NPY002
        np.random.seed(HIERARCHY_SEED)  # noqa: NPY002
        try:
            if self.method == "ruge_stuben":
                return pyamg.ruge_stuben_solver(matrix)
            return pyamg.smoothed_aggregation_solver(matrix)
        finally:
            np.random.set_state(state)  # noqa: NPY002

    def solve(
        self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
        kept: KeptHierarchy | None = None, ids: np.ndarray | None = None,
    ):
        if len(rhs) == 0:
            return rhs.copy(), SolveInfo(0, 0.0)
        matrix = matrix.tocsr()
        reuse = kept is not None and ids is not None and self.setup_cost > 0
        spent = 0
        if reuse and kept.holds(self.method):
            M = kept.preconditioner(matrix, ids, self.build)
            if M is not None:
                x, iterations, converged = self._iterate(matrix, rhs, x0, M)
                if converged:
                    if iterations > kept.average_cost():
                        kept.drop()
                    else:
                        kept.count(iterations)
                    return _checked(matrix, x, rhs, iterations, 10 * self.tol,
                                    f"amg+{self.krylov}")
                spent = iterations
        hierarchy = self.build(matrix)
        x, iterations, _ = self._iterate(matrix, rhs, x0, hierarchy.aspreconditioner(cycle="V"))
        if reuse:
            kept.keep(self.method, matrix, np.asarray(ids), hierarchy, self.setup_cost)
            kept.count(iterations)
        return _checked(matrix, x, rhs, spent + iterations, 10 * self.tol, f"amg+{self.krylov}")

    def _iterate(self, matrix, rhs, x0, M) -> tuple[np.ndarray, int, bool]:
        """The Krylov method's x and iterations, and whether the true residual is within
        the accepted 10 tol (the method's own test is on the preconditioned or recursive
        residual)."""
        count = [0]

        def tick(_):
            count[0] += 1

        krylov = {"bicgstab": spla.bicgstab, "gmres": spla.gmres, "cg": spla.cg}[self.krylov]
        options = {"callback_type": "legacy"} if self.krylov == "gmres" else {}
        x, _ = krylov(
            matrix, rhs, x0=x0, rtol=self.tol, maxiter=self.maxiter, M=M, callback=tick, **options
        )
        converged = bool(np.all(np.isfinite(x))) and (
            _relative_residual(matrix, x, rhs) <= 10 * self.tol
        )
        return x, count[0], converged


@SOLVERS.register("ilu_bicgstab")
@dataclass(frozen=True)
class ILUBiCGStab:
    """BiCGStab preconditioned by an incomplete LU factorisation without fill, both
    compiled (compiled/krylov.py), started from ``x0``. No factorisation is kept between
    steps: the ILU(0) of a step costs less than one iteration, and the unknowns change
    from step to step.

    Parameters
    ----------
    tol : float
        Largest accepted relative residual (the true one, checked after the iterations).
    maxiter : int
        Most BiCGStab iterations, restarts included.

    References
    ----------
    .. [1] van der Vorst, H. A. (1992). Bi-CGSTAB: a fast and smoothly converging variant of Bi-CG
       for the solution of nonsymmetric linear systems. SIAM Journal on Scientific and Statistical
       Computing 13, 631-644.
    .. [2] Saad, Y. (2003). Iterative Methods for Sparse Linear Systems, 2nd ed., SIAM,
       Sections 10.3 (ILU(0)) and 9.3 (right preconditioning).
    """

    bordered: ClassVar[bool] = False  # ILU(0) meets the zero pivot and breaks down
    tol: float = 1e-8
    maxiter: int = 1000

    def solve(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
              kept: KeptHierarchy | None = None, ids: np.ndarray | None = None):
        if len(rhs) == 0:
            return rhs.copy(), SolveInfo(0, 0.0)
        matrix = matrix.tocsr()
        if not matrix.has_sorted_indices:
            matrix = matrix.sorted_indices()
        guess = np.zeros(len(rhs)) if x0 is None else np.asarray(x0, dtype=float)
        x, iterations, _ = bicgstab_ilu0(
            matrix.indptr, matrix.indices, np.asarray(matrix.data, dtype=float),
            np.asarray(rhs, dtype=float), guess, self.tol, self.maxiter,
        )
        return _checked(matrix, x, rhs, iterations, self.tol, "ilu0+bicgstab")


@SOLVERS.register("auto")
@dataclass(frozen=True)
class AutoSolver:
    """ILU(0)-BiCGStab first; when it fails, SuperLU below ``direct_below`` unknowns and
    AMG (smoothed aggregation + CG for a symmetric matrix, Ruge-Stueben + BiCGStab
    otherwise) from there on, but for a matrix with a zero on its diagonal (SuperLU).
    Once AMG misses its tolerance in a run, SuperLU takes its place for the rest of it.
    From ``direct_below`` unknowns on, ILU(0)-BiCGStab gets at
    most ``ilu_limit`` iterations, about what a new AMG hierarchy and its solve cost, and a
    system that needs more goes to AMG; while the run keeps that hierarchy (``kept``, see
    AMGSolver), the next systems go straight to it, and once AMG drops it they try ILU(0)
    again, after twice as many AMG solves as before each time ILU(0) failed
    (kept_hierarchy.ILU_WAIT_MOST at most). The switch rests on iteration counts alone.

    Parameters
    ----------
    direct_below : int
        Unknowns below which no AMG hierarchy is built (ILU(0)-BiCGStab, then SuperLU).
    ilu_limit : int
        From ``direct_below`` unknowns on, the ILU(0)-BiCGStab iterations after which AMG
        takes over.
    tol : float
        Largest accepted relative residual.

    References
    ----------
    .. [1] Li, X. S. (2005). An overview of SuperLU: algorithms, implementation, and user
       interface. ACM Transactions on Mathematical Software 31, 302-325.
    .. [2] Bell, N., Olson, L. N. & Schroder, J. (2022). PyAMG: algebraic multigrid solvers in
       Python. Journal of Open Source Software 7(72), 4142.
    .. [3] Ruge, J. W. & Stüben, K. (1987). Algebraic multigrid. In S. F. McCormick (ed.),
       Multigrid Methods, SIAM, 73-130.
    .. [4] Vaněk, P., Mandel, J. & Brezina, M. (1996). Algebraic multigrid by smoothed aggregation
       for second and fourth order elliptic problems. Computing 56, 179-196.
    .. [5] van der Vorst, H. A. (1992). Bi-CGSTAB: a fast and smoothly converging variant of Bi-CG
       for the solution of nonsymmetric linear systems. SIAM Journal on Scientific and Statistical
       Computing 13, 631-644.
    """

    bordered: ClassVar[bool] = True  # it hands such a matrix to SuperLU
    direct_below: int = 10000
    ilu_limit: int = 30
    tol: float = 1e-8

    def solve(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray | None = None,
              kept: KeptHierarchy | None = None, ids: np.ndarray | None = None):
        # The iterations reported are the whole solve's: ILU(0)'s that failed included.
        spent = 0
        direct = DirectSolver(tol=self.tol)
        if len(rhs) < self.direct_below:
            try:
                return ILUBiCGStab(tol=self.tol).solve(matrix, rhs, x0)
            except SimulationFailure as failure:
                return _plus(failure.iterations, direct.solve(matrix, rhs))
        amg_failed = kept is not None and kept.amg_failed
        if kept is None or kept.ilu_due() or amg_failed:
            try:
                solved = ILUBiCGStab(tol=self.tol, maxiter=self.ilu_limit).solve(matrix, rhs, x0)
            except SimulationFailure as failure:
                solved, spent = None, failure.iterations
            if kept is not None:
                kept.ilu_tried(solved is not None)
            if solved is not None:
                return solved
        if amg_failed or not matrix.diagonal().all():
            # A bordered system (a zero-mean pressure's multiplier row) has a zero on its
            # diagonal: SuperLU, whose pivoting does not depend on it.
            return _plus(spent, direct.solve(matrix, rhs))
        amg = (
            AMGSolver("smoothed_aggregation", "cg", tol=self.tol) if is_symmetric(matrix)
            else AMGSolver(tol=self.tol)
        )
        if kept is not None:
            kept.amg_solves += 1
        try:
            return _plus(spent, amg.solve(matrix, rhs, x0, kept, ids))
        except SimulationFailure as failure:
            # A matrix AMG's coarsening does not suit (the Galerkin Laplacian on a fine
            # irregular cloud): SuperLU, for this system and, within the run, for every
            # later one ILU(0) does not solve (a run without ``kept`` retries AMG).
            if kept is not None:
                kept.drop()
                kept.amg_failed = True
            return _plus(spent + failure.iterations, direct.solve(matrix, rhs))


def _plus(iterations: int, solved: tuple[np.ndarray, SolveInfo]) -> tuple[np.ndarray, SolveInfo]:
    """A solve's result with ``iterations`` more counted (a failed first attempt's)."""
    x, info = solved
    return x, SolveInfo(info.iterations + iterations, info.residual)


def is_symmetric(matrix: sp.spmatrix, rtol: float = 1e-12) -> bool:
    """Symmetric up to the round-off of a row scaling (see pressure.assemble)."""
    size = abs(matrix).max() if matrix.nnz else 0.0
    return matrix.nnz == 0 or abs(matrix - matrix.T).max() <= rtol * size
