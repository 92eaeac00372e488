"""Approximation strategies: how a field and its derivatives are built from a particle cloud.

Each strategy turns a neighbour list into
:class:`~lagbench.strategies.approximation.operators.Operators` (pair coefficients of value,
gradient and Laplacian). ``kernel`` (MPS) and ``sph`` (Morris 1997 / Cummins & Rudman 1999),
both constant-base kernel operators, and ``mls1`` / ``mls2`` (weighted least squares with
centred, scaled monomials) are registered.
"""

from .base import APPROXIMATIONS, Calibration
from .kernel import KernelMPS, KernelSPH
from .mls import LeastSquares, LinearLeastSquares, QuadraticLeastSquares
from .operators import Operators

__all__ = [
    "APPROXIMATIONS",
    "Calibration",
    "KernelMPS",
    "KernelSPH",
    "LeastSquares",
    "LinearLeastSquares",
    "Operators",
    "QuadraticLeastSquares",
]
