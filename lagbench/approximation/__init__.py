"""Approximation strategies: how a field and its derivatives are built from a particle cloud.

Each strategy turns a neighbour list into :class:`~lagbench.approximation.operators.Operators`
(pair coefficients of value, gradient and Laplacian). ``kernel`` (MPS, constant base) and
``mls1`` / ``mls2`` (weighted least squares with centred, scaled monomials) are registered.
"""

from .base import APPROXIMATIONS, Calibration
from .kernel import KernelMPS
from .mls import LeastSquares, LinearLeastSquares, QuadraticLeastSquares
from .operators import Operators

__all__ = [
    "APPROXIMATIONS",
    "Calibration",
    "KernelMPS",
    "LeastSquares",
    "LinearLeastSquares",
    "Operators",
    "QuadraticLeastSquares",
]
