"""Pressure gradients for step V, u^{n+1} = u* - (dt / rho) grad p  (eq. 20).

``mps``: the MPS gradient with p_ref_i = min(p_i, min_j p_j) (Koshizuka & Oka 1996): every
pair term pushes particles apart, which keeps the particle distribution from clumping
(the tensile instability of a plain consistent gradient).
``mls``: the gradient of the linear (or quadratic) weighted least-squares fit; exact for
linear fields, no repulsion term.
``sph``: the symmetric SPH form grad p_i = sum_j V0 (p_i + p_j) grad_i W_ij (Monaghan
1992, uniform density): pair terms are antisymmetric, so momentum is conserved exactly, and
a positive pressure pushes every pair apart. It is not zero for a constant field near a
free surface (p = 0 there keeps that small). At a free-surface particle, where p_i = 0, it
is sum_j V0 p_j grad_i W_ij, the difference form over a cloud cut in half, which reads
about half the gradient of a hydrostatic field and pushes sideways wherever the row below
is not a perfect lattice (reports/wall_pressure_surface). ``sph:surface=least_squares``
gives the flagged particles the linear least-squares gradient instead (exact for linear
fields on a one-sided cloud) and keeps the symmetric form everywhere else.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..context import StepContext
from ..errors import ConfigError
from ..registry import Registry
from .approximation import KernelMPS, KernelSPH, LeastSquares
from .approximation.mls import least_squares_operators
from .weights import MPSWeight, Weight, Weighted, WendlandWeight


class Gradient(Protocol):
    """The pressure gradient of step V."""

    name: str

    def __call__(self, context: StepContext, p: np.ndarray) -> np.ndarray:
        """grad p at every particle of ``context.cloud``.

        Parameters
        ----------
        context : StepContext
            The step's cloud, spacing and shared operators.
        p : numpy.ndarray
            The pressure of every particle (Pa).

        Returns
        -------
        numpy.ndarray
            Shape (n, d).
        """
        ...


GRADIENTS = Registry("gradient", Gradient)

SURFACE_GRADIENTS = ("symmetric", "least_squares")
"""The gradients the ``sph`` strategy gives its free-surface particles (module docstring)."""


@GRADIENTS.register("mps")
@dataclass(frozen=True)
class MPSGradient(Weighted):
    """The MPS gradient with the reference p_ref_i = min(p_i, min_j p_j) (module docstring):
    every pair term pushes particles apart.

    Parameters
    ----------
    weight : Weight
        The weighting function (the MPS weight); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    weight: Weight = MPSWeight()

    def __call__(self, context: StepContext, p: np.ndarray) -> np.ndarray:
        # The context shares these operators with the kernel rows of the Laplacian.
        ops = context.operators(KernelMPS(weight=self.weight))
        pairs = context.cloud
        p_ref = np.minimum(p, pairs.min(p[pairs.j]))
        return ops.apply_gradient(p, reference=p_ref)


@GRADIENTS.register("mls")
@dataclass(frozen=True)
class LeastSquaresGradient(Weighted):
    """The gradient of the weighted least-squares fit of p: exact for the polynomials of its
    base, no repulsion term.

    Parameters
    ----------
    order : int
        Order of the base, 1 or 2.
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Oñate, E., Idelsohn, S., Zienkiewicz, O. C. & Taylor, R. L. (1996). A finite point
       method in computational mechanics. Applications to convective transport and fluid flow.
       International Journal for Numerical Methods in Engineering 39, 3839-3866.
    """

    order: int = 1
    weight: Weight = WendlandWeight()

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.order not in (1, 2):
            raise ConfigError(f"mls gradient order must be 1 or 2, got {self.order}")

    def __call__(self, context: StepContext, p: np.ndarray) -> np.ndarray:
        ops = least_squares_operators(
            context.cloud, self.order, self.weight, LeastSquares.rcond
        )
        return ops.apply_gradient(p)


@GRADIENTS.register("sph")
@dataclass(frozen=True)
class SPHSymmetricGradient(Weighted):
    """The symmetric SPH gradient grad p_i = sum_j V0 (p_i + p_j) grad_i W_ij: momentum is
    conserved exactly.

    Parameters
    ----------
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.
    surface : str
        The gradient of the particles the free-surface test flagged: ``symmetric`` (the
        same form) or ``least_squares`` (the linear least-squares fit, module docstring).

    References
    ----------
    .. [1] Monaghan, J. J. (1992). Smoothed particle hydrodynamics. Annual Review of Astronomy and
       Astrophysics 30, 543-574.
    """

    weight: Weight = WendlandWeight()
    surface: str = "symmetric"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.surface not in SURFACE_GRADIENTS:
            raise ConfigError(f"sph gradient surface must be one of "
                              f"{', '.join(SURFACE_GRADIENTS)}, got {self.surface!r}")

    def __call__(self, context: StepContext, p: np.ndarray) -> np.ndarray:
        # The SPH pair coefficients are V0 grad_i W_ij; a reference of -p_i turns the
        # difference p_j - p_ref_i into the symmetric sum p_j + p_i.
        ops = context.operators(KernelSPH(weight=self.weight))
        grad = ops.apply_gradient(p, reference=-p)
        flagged = context.surface
        if self.surface == "least_squares" and flagged is not None and flagged.any():
            cloud = context.cloud
            fit = least_squares_operators(
                cloud.subset(flagged[cloud.i]), 1, self.weight, LeastSquares.rcond
            )
            grad[flagged] = fit.apply_gradient(p)[flagged]
        return grad
