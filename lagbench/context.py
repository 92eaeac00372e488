"""What the strategies of one step share: the step's clouds, its Laplacian rows and caches.

The stepper builds one :class:`StepContext` per step, after the neighbour search at r*, and
hands it to :func:`lagbench.strategies.laplacian.pressure_stencil`, to the source term and to the
pressure gradient. Operators that more than one of them needs (the MPS kernel operators
of the Laplacian's fallback rows and of the MPS gradient) are built on first use and kept
in the context, keyed by the strategy that builds them, so each is built at most once per
step and a strategy that does not need them costs nothing.

A static scene (poisson_mms) builds a context for its one solve in the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .neighbors import NeighborList

if TYPE_CHECKING:
    from .strategies.approximation.operators import Operators


@dataclass
class StepContext:
    """The quantities of one step that several strategies read.

    Parameters
    ----------
    cloud : NeighborList
        The pairs the operators are built on: every pair at r* whose neighbour carries
        pressure and whose particle may get a Laplacian row or a gradient.
    l0 : float
        Initial particle spacing (m).
    lattice_count : int
        Neighbours of a particle of a perfect lattice at this radius (the collocation
        Laplacian hands clouds with fewer than a fraction of it to the kernel row).
    dt : float
        The step (s); 0 for a static solve.
    dt_max : float
        The method's largest step (s, ``RunConfig.dt_max``); 0 for a static solve.
    rows : numpy.ndarray or None
        Per particle, whether the caller uses its Laplacian row (None: every row).
    forced_kernel_rows : numpy.ndarray or None
        Per particle, rows the wall model hands to the MPS kernel Laplacian (None: none).
    fit_every_row : bool
        Fit the approximation on every row of ``rows``, the kernel rows included (a source
        term that applies the fitted operators everywhere); otherwise only the rows that
        keep the approximation's Laplacian are fitted.
    surface : numpy.ndarray or None
        Per particle, whether the step's free-surface test flagged it (None: no test).
    """

    cloud: NeighborList
    l0: float
    lattice_count: int
    dt: float = 0.0
    dt_max: float = 0.0
    rows: np.ndarray | None = None
    forced_kernel_rows: np.ndarray | None = None
    fit_every_row: bool = False
    surface: np.ndarray | None = None
    _operators: dict = field(default_factory=dict, init=False, repr=False)

    def operators(self, approximation) -> Operators:
        """``approximation.operators(cloud, l0)`` on the whole cloud, built on the first call
        of this step and shared by every later caller that asks with an equal strategy
        (strategies are frozen values)."""
        ops = self._operators.get(approximation)
        if ops is None:
            ops = approximation.operators(self.cloud, self.l0)
            self._operators[approximation] = ops
        return ops
