"""Right-hand sides of the pressure system K p = b (K = -(dt^2/rho) lap + alpha I).

``density`` is the paper's eq. 37: b_i = (n*_i - n0) / n0, the volume error of the
predicted positions (see volumes.py for the reading of Omega as 1/n).

``mixed`` (Tanaka & Masunaga 2010): the velocity divergence of the predictor plus a
fraction gamma of the volume error. The divergence is smooth where the number density is
noisy at the particle scale, and the gamma term still corrects the drift of the volume over
many steps. With alpha > 0 it is written in rate form, so that it has the same equation of
state as eq. 43, e = alpha p (e the volume error):

    alpha (p^{n+1} - p^n) - (dt^2 / rho) lap p^{n+1} = -dt div u* + gamma (e* - alpha p^n)

i.e. b_i = -dt div u*_i + gamma e*_i + (1 - gamma) alpha p^n_i, since the pressure system
carries alpha p^{n+1} on its diagonal. The first two terms are the compressible continuity
equation over one step, the last one relaxes the equation-of-state residual at the rate
gamma. A column at rest (div u* = 0, e* = alpha p^n, lap p^n = 0 in the bulk) is then a
fixed point. Without the alpha p^n term the bulk would have to satisfy alpha p = gamma e*,
a fluid 1/gamma times more compressible than eq. 43 says.

``error_compensating`` (Khayyer & Gotoh 2011) keeps the divergence term and replaces the
constant gamma by two coefficients the step measures: the rate term is scaled by
(1 + |e|), and the volume error is added with the weight |s|, s = -dt div u*, so that it
corrects fast where the fluid is being compressed fast and not at all where it is at rest.
In the same rate form as ``mixed`` (e replaced by the equation-of-state residual
e* - alpha p^n):

    b_i = s_i (1 + |eps_i|) + |s_i| eps_i + alpha p^n_i,    eps = e* - alpha p^n.

At alpha = 0 this is their error-compensating source (ECS) on the divergence source.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..context import StepContext
from ..errors import ConfigError
from ..registry import Registry
from .approximation import Operators
from .density_weight import compression


class Source(Protocol):
    """The right-hand side b of K p = b on every particle.

    ``rhs(context, n_star, n0, ops, u_star, alpha, previous_pressure)``: the step's context
    (its ``dt``), number densities at r*, the lattice n0, the step's approximation operators
    (fitted on every row when ``uses_operators``), the predictor velocity, the
    compressibility on K's diagonal this step (1/Pa) and the pressure of the previous step."""

    name: str
    uses_operators: bool

    def rhs(
        self, context: StepContext, n_star: np.ndarray, n0: float, ops: Operators,
        u_star: np.ndarray, alpha: float, previous_pressure: np.ndarray,
    ) -> np.ndarray: ...


SOURCES = Registry("source", Source)


@SOURCES.register("density")
@dataclass(frozen=True)
class DensitySource:
    """b = (n* - n0) / n0 (eq. 37), the volume error of the predicted positions.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    .. [2] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    uses_operators = False

    def rhs(self, context, n_star, n0, ops, u_star, alpha, previous_pressure):
        return compression(n_star, n0)


@SOURCES.register("mixed")
@dataclass(frozen=True)
class MixedSource:
    """b = -dt div u* + gamma (n* - n0) / n0 + (1 - gamma) alpha p^n, in the rate form of the
    module docstring.

    Parameters
    ----------
    gamma : float
        Weight of the volume error, in [0, 1].
    fixed_rate : bool
        Weight it by gamma (dt / dt_max)^2 instead: a fixed gamma corrects a fraction gamma
        of the volume error every step, and the pressure that takes, gamma e* rho / dt^2 on
        the scale of the Laplacian term, grows as the step shrinks (a finer lattice, a
        smaller Courant number). With the weight (dt / dt_max)^2 the correction is gamma /
        dt_max^2 per unit time whatever the step: a relaxation time dt_max / sqrt(gamma),
        4.5 ms at the defaults, and its pressure vanishes like l0^2 as the lattice refines.

    References
    ----------
    .. [1] Tanaka, M. & Masunaga, T. (2010). Stabilization and smoothing of pressure in MPS method
       by quasi-compressibility. Journal of Computational Physics 229, 4279-4290.
    """

    gamma: float = 0.05
    fixed_rate: bool = False
    uses_operators = True

    def __post_init__(self) -> None:
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"mixed source gamma must lie in [0, 1], got {self.gamma}")

    def weight(self, context: StepContext) -> float:
        """The weight of the volume error this step (``fixed_rate``: gamma (dt/dt_max)^2;
        the step never exceeds dt_max, so the weight never exceeds gamma)."""
        if not self.fixed_rate or context.dt_max <= 0:
            return self.gamma
        return self.gamma * (context.dt / context.dt_max) ** 2

    def rhs(self, context, n_star, n0, ops, u_star, alpha, previous_pressure):
        gamma = self.weight(context)
        rate = -context.dt * ops.apply_divergence(u_star) + gamma * compression(n_star, n0)
        return rate + (1.0 - gamma) * alpha * previous_pressure


@SOURCES.register("error_compensating")
@dataclass(frozen=True)
class ErrorCompensatingSource:
    """b = s (1 + |eps|) + |s| eps + alpha p^n, s = -dt div u*, eps = e* - alpha p^n (the
    module docstring): the error-compensating source with no tuning parameter.

    Khayyer & Gotoh write the ECS on the particle number density at time step k,
    |(n^k - n0)/n0| (Dn/Dt)/n0 / dt + |(dt/n0) Dn/Dt| (n^k - n0)/(n0 dt^2), beside their
    higher-order source (Dn/Dt)/n0 / dt. Here the rate (dt/n0) Dn/Dt is the step's
    -dt div u* (the divergence the ``mixed`` source uses) and the error is read at r*,
    the positions the step's neighbour search saw: a column at rest, where s = 0 and
    e* = alpha p^n, is a fixed point as with ``mixed``.

    References
    ----------
    .. [1] Khayyer, A. & Gotoh, H. (2011). Enhancement of stability and accuracy of the
       moving particle semi-implicit method. Journal of Computational Physics 230,
       3093-3118 (the error-compensating source, ECS; written here with b > 0 where the
       fluid is compressed, as every source of this module).
    .. [2] Tanaka, M. & Masunaga, T. (2010). Stabilization and smoothing of pressure in MPS
       method by quasi-compressibility. Journal of Computational Physics 229, 4279-4290
       (the divergence plus volume-error source it refines).
    """

    uses_operators = True

    def rhs(self, context, n_star, n0, ops, u_star, alpha, previous_pressure):
        equilibrium = alpha * previous_pressure
        rate = -context.dt * ops.apply_divergence(u_star)
        residual = compression(n_star, n0) - equilibrium
        return rate * (1.0 + np.abs(residual)) + np.abs(rate) * residual + equilibrium
