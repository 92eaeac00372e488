"""Pressure Laplacians: a sparse stencil lap p_i = diag_i p_i + sum_k offdiag_k p_{col_k}.

``collocation`` evaluates the approximation's Laplacian at each particle (paper Section 7:
"using a point collocation method, the interpolant base ... must be quadratic").

Its optional ``stabilisation`` sigma adds (sigma / l0^2) (fit_i - p_i), where fit_i is the
least-squares value of the cloud at x_i. That term vanishes for every field the base
reproduces (so a quadratic base stays exact for quadratics), and is large and negative for
particle-scale oscillations, which the wide quadratic fit hardly sees: it restores the
damping of short waves that the kernel Laplacian has by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .approximation import Operators
from .errors import ConfigError
from .registry import Registry

LAPLACIANS = Registry("laplacian")


@dataclass
class Stencil:
    """A Laplacian as sparse rows. ``row``/``col``/``offdiag``: off-diagonal entries."""

    n: int
    row: np.ndarray
    col: np.ndarray
    offdiag: np.ndarray
    diag: np.ndarray

    def apply(self, f: np.ndarray) -> np.ndarray:
        return self.diag * f + np.bincount(
            self.row, weights=self.offdiag * f[self.col], minlength=self.n
        )


@LAPLACIANS.register("collocation")
@dataclass(frozen=True)
class PointCollocation:
    """Collocation of the approximation's Laplacian; needs a base with second derivatives."""

    stabilisation: float = 0.0

    def __post_init__(self) -> None:
        if self.stabilisation < 0:
            raise ConfigError(f"collocation stabilisation must be >= 0, got {self.stabilisation}")

    def check(self, approximation) -> None:
        if approximation.order == 1:
            raise ConfigError(
                f"laplacian 'collocation' needs a base with second derivatives; "
                f"approximation {approximation.name!r} is linear (use kernel or mls2)"
            )

    def stencil(self, ops: Operators, l0: float) -> Stencil:
        pairs = ops.pairs
        offdiag = ops.lap.copy()
        diag = -pairs.sum(ops.lap)
        if self.stabilisation > 0:
            s = self.stabilisation / l0**2
            offdiag += s * ops.value
            diag += s * (ops.value_self - 1.0)
        return Stencil(pairs.n, pairs.i, pairs.j, offdiag, diag)
