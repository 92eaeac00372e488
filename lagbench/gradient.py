"""Pressure gradients for step V, u^{n+1} = u* - (dt / rho) grad p  (eq. 20).

``mps``: the MPS gradient with p_ref_i = min(p_i, min_j p_j) (Koshizuka & Oka 1996): every
pair term pushes particles apart, which keeps the particle distribution from clumping
(the tensile instability of a plain consistent gradient).
``mls``: the gradient of the linear (or quadratic) weighted least-squares fit; exact for
linear fields, no repulsion term.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .approximation import KernelMPS, LeastSquares, Operators
from .approximation.mls import least_squares_operators
from .errors import ConfigError
from .neighbors import NeighborList
from .registry import Registry
from .weights import WEIGHTS

GRADIENTS = Registry("gradient")


@GRADIENTS.register("mps")
@dataclass(frozen=True)
class MPSGradient:
    weight: str = "mps"

    def __post_init__(self) -> None:
        WEIGHTS.get_class(self.weight)

    def __call__(
        self, pairs: NeighborList, p: np.ndarray, l0: float, kernel_ops: Operators | None = None
    ) -> np.ndarray:
        """``kernel_ops``: the MPS kernel operators of ``pairs`` with the MPS weight, when the
        caller has them already (the stepper builds them for the kernel Laplacian rows)."""
        same = kernel_ops is not None and self.weight == "mps" and kernel_ops.pairs is pairs
        ops = kernel_ops if same else KernelMPS(weight=self.weight).operators(pairs, l0)
        p_ref = np.minimum(p, pairs.min(p[pairs.j]))
        return ops.apply_gradient(p, reference=p_ref)


@GRADIENTS.register("mls")
@dataclass(frozen=True)
class LeastSquaresGradient:
    order: int = 1
    weight: str = "wendland"

    def __post_init__(self) -> None:
        WEIGHTS.get_class(self.weight)
        if self.order not in (1, 2):
            raise ConfigError(f"mls gradient order must be 1 or 2, got {self.order}")

    def __call__(
        self, pairs: NeighborList, p: np.ndarray, l0: float, kernel_ops: Operators | None = None
    ) -> np.ndarray:
        ops = least_squares_operators(
            pairs, self.order, WEIGHTS.resolve(self.weight), LeastSquares.rcond
        )
        return ops.apply_gradient(p)
