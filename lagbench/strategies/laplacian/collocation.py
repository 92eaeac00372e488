"""Point collocation of the approximation's Laplacian (paper Section 7: "using a point
collocation method, the interpolant base ... must be quadratic").

Its optional ``stabilisation`` sigma adds (sigma / l0^2) (fit_i - p_i), where fit_i is the
least-squares value of the cloud at x_i. That term vanishes for every field the base
reproduces (so a quadratic base stays exact for quadratics), and is large and negative for
particle-scale oscillations, which the wide quadratic fit hardly sees: it restores the
damping of short waves that the kernel Laplacian has by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from ...neighbors import NeighborList
from ..approximation import Operators
from .base import LAPLACIANS, Stencil


@LAPLACIANS.register("collocation")
@dataclass(frozen=True)
class PointCollocation:
    """Collocation of the approximation's Laplacian at each particle (module docstring); needs a
    base with second derivatives.

    Parameters
    ----------
    stabilisation : float
        sigma of the term (sigma / l0^2) (fit_i - p_i) (module docstring); 0 is off.
    kernel_below : float
        Rows whose cloud holds fewer than this fraction of a lattice cloud's neighbours get
        the MPS kernel row instead (0 turns this off); see ``kernel_rows``.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    .. [2] Oñate, E., Idelsohn, S., Zienkiewicz, O. C. & Taylor, R. L. (1996). A finite point
       method in computational mechanics. Applications to convective transport and fluid flow.
       International Journal for Numerical Methods in Engineering 39, 3839-3866.
    """

    stabilisation: float = 0.0
    kernel_below: float = 0.85
    rowwise = True
    """Each row is built from its own cloud's operators alone (see pressure_stencil)."""
    periodic = True
    """Each row is a fit over its own minimum-image cloud, which a periodic box gives."""

    def __post_init__(self) -> None:
        if self.stabilisation < 0:
            raise ConfigError(f"collocation stabilisation must be >= 0, got {self.stabilisation}")
        if not 0.0 <= self.kernel_below <= 1.0:
            raise ConfigError(
                f"collocation kernel_below must be a fraction in [0, 1], got {self.kernel_below}"
            )

    def check(self, approximation) -> None:
        if approximation.order == 1:
            raise ConfigError(
                f"laplacian {self.name!r} needs a base with second derivatives; "
                f"approximation {approximation.name!r} is linear (use kernel or mls2)"
            )

    def kernel_rows(
        self, cloud: NeighborList, lattice_count: int, forced: np.ndarray | None, l0: float,
    ) -> np.ndarray | None:
        """Particles whose row is the kernel's: ``forced`` ones (the wall model's) and those
        with a sparse cloud. A quadratic fit over a thin jet or a front a few particles deep
        is an extrapolation: its collocation row has large positive off-diagonals and no
        discrete maximum principle, and sets off pressure spikes. The kernel row is an
        M-matrix row."""
        if self.kernel_below <= 0:
            return forced
        sparse = self.sparse(cloud, lattice_count, l0)
        return sparse if forced is None else (forced | sparse)

    def sparse(self, cloud: NeighborList, lattice_count: int, l0: float) -> np.ndarray:
        """Clouds holding fewer than ``kernel_below`` of a lattice cloud's neighbours."""
        return cloud.counts < self.kernel_below * lattice_count

    def stencil(self, ops: Operators, l0: float) -> Stencil:
        pairs = ops.pairs
        offdiag = ops.lap.copy()
        diag = -pairs.sum(ops.lap)
        if self.stabilisation > 0:
            s = self.stabilisation / l0**2
            offdiag += s * ops.value
            diag += s * (ops.value_self - 1.0)
        return Stencil(pairs.n, pairs.i, pairs.j, offdiag, diag)
