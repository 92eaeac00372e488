"""The Laplacian family: its interface, the sparse stencil it produces, and the one place
where a Laplacian strategy turns an approximation's operators into pressure rows.

A stencil is lap p_i = diag_i p_i + sum_k offdiag_k p_{col_k}. The strategies are
``collocation`` (collocation.py, the strong form at each particle) and ``galerkin``
(galerkin.py, the weak form on a background triangulation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from ...compiled.sparse import merged_entries
from ...context import StepContext
from ...neighbors import NeighborList
from ...registry import Registry
from ..approximation import KernelMPS, Operators


class Laplacian(Protocol):
    """How a pressure Laplacian's rows are built from an approximation's operators.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    rowwise : bool
        Row i depends on the fit of i's own cloud alone (collocation), so only the rows in
        use need fitting; False for a Laplacian built from the whole cloud at once.
    periodic : bool
        Whether it supports a scene's periodic box.
    """

    name: str
    rowwise: bool
    periodic: bool

    def check(self, approximation) -> None:
        """Raise ConfigError when ``approximation`` cannot serve this Laplacian."""
        ...

    def kernel_rows(
        self, cloud: NeighborList, lattice_count: int, forced: np.ndarray | None, l0: float,
    ) -> np.ndarray | None:
        """Per particle, the rows handed to the MPS kernel Laplacian: ``forced`` ones (the
        wall model's) and the Laplacian's own choice; None when no row is.

        Parameters
        ----------
        cloud : NeighborList
            The step's cloud.
        lattice_count : int
            Neighbours of a lattice particle at this radius.
        forced : numpy.ndarray or None
            Rows the wall model hands to the kernel.
        l0 : float
            The particle spacing (a test relative to a lattice cloud needs it).
        """
        ...

    def stencil(self, ops: Operators, l0: float) -> Stencil:
        """The Laplacian rows of every particle of ``ops.pairs``."""
        ...


class WeakForm(Laplacian, Protocol):
    """A Laplacian that is the weak form of an assembled stiffness matrix."""

    def stiffness(self, pairs: NeighborList, l0: float) -> tuple[sp.csr_matrix, np.ndarray]:
        """The stiffness K_ab = int grad N_a . grad N_b (symmetric) and the lumped masses."""
        ...


LAPLACIANS = Registry("laplacian", Laplacian)


@dataclass
class Stencil:
    """A Laplacian as sparse rows. ``row``/``col``/``offdiag``: off-diagonal entries.

    ``row_scale``: weights a weak form's rows are tested with (the lumped mass of the
    Galerkin Laplacian); the assembly multiplies each Laplacian row and its right-hand side
    by it, which makes the system symmetric. None for collocated (strong-form) rows."""

    n: int
    row: np.ndarray
    col: np.ndarray
    offdiag: np.ndarray
    diag: np.ndarray
    row_scale: np.ndarray | None = None

    def apply(self, f: np.ndarray) -> np.ndarray:
        return self.diag * f + np.bincount(
            self.row, weights=self.offdiag * f[self.col], minlength=self.n
        )


def pressure_stencil(
    approximation, laplacian, context: StepContext
) -> tuple[Operators, Stencil, np.ndarray | None]:
    """The Laplacian rows of a pressure problem on ``context.cloud``: the one place where a
    Laplacian strategy turns an approximation's operators into a stencil.

    The time stepper and the static verification scenes (poisson_mms) both call this, so
    what the verification measures is what the runs use.

    Parameters
    ----------
    approximation, laplacian
        The strategies of the run.
    context : StepContext
        The step's cloud, the rows the caller uses (``rows``), the wall model's kernel rows
        (``forced_kernel_rows``) and whether every row must be fitted (``fit_every_row``).
        The approximation is fitted only on the rows that keep its Laplacian row, unless
        ``fit_every_row``: the free surface, the wall layer and the sparse clouds are
        about half the particles of a dam break, and the least-squares fit is the costliest
        part of a step. The MPS kernel operators come from the context's cache.

    Returns
    -------
    ops : Operators
        The approximation's operators (for the source term).
    stencil : Stencil
        The Laplacian rows.
    kernel_rows : numpy.ndarray or None
        The rows handed to the MPS kernel (the forced ones plus the Laplacian's own choice;
        None when no row is), so the caller can count them.
    """
    cloud, l0 = context.cloud, context.l0
    if approximation.order == 0:
        # A kernel family's own rows are M-matrix rows on any cloud: nothing to hand over.
        ops = context.operators(approximation)
        return ops, laplacian.stencil(ops, l0), None
    kernel_rows = laplacian.kernel_rows(cloud, context.lattice_count, context.forced_kernel_rows,
                                        l0)
    fitted = np.ones(cloud.n, dtype=bool)
    if laplacian.rowwise:
        # Row i of a collocated Laplacian depends on the fit of i's cloud alone.
        if context.rows is not None:
            fitted &= context.rows
        if kernel_rows is not None and not context.fit_every_row:
            fitted &= ~kernel_rows
    ops = approximation.operators(cloud if fitted.all() else cloud.subset(fitted[cloud.i]), l0)
    stencil = laplacian.stencil(ops, l0)
    if kernel_rows is not None:
        kernel_stencil = laplacian.stencil(context.operators(KernelMPS()), l0)
        stencil = merge_rows(stencil, kernel_stencil, kernel_rows)
    return ops, stencil, kernel_rows


def merge_rows(base: Stencil, other: Stencil, use_other: np.ndarray) -> Stencil:
    """Rows of ``other`` where ``use_other`` (per particle) is true, of ``base`` elsewhere."""
    if base.row_scale is not None or other.row_scale is not None:
        raise ValueError("weak-form (row-scaled) stencils are not merged with other rows")
    row, col, offdiag = merged_entries(
        base.row, base.col, base.offdiag, other.row, other.col, other.offdiag, use_other
    )
    return Stencil(base.n, row, col, offdiag, np.where(use_other, other.diag, base.diag))

