"""Viscosity: a diffusion of the predictor velocity, u* += dt nu lap u, before the pressure
solve.

The flows of lagbench are inviscid, and ``none`` (every preset but ``sph_viscous`` and
``sph_viscous_mach``) adds nothing. ``laminar`` is a physical kinematic viscosity nu
(m^2/s). ``artificial`` is a viscosity that vanishes with the particle spacing,

    nu = epsilon r_e U,   U = sqrt(2 P / rho),

r_e the weighting radius and P the scene's pressure scale (Setup.pressure_scale: rho g H
for the tanks, so U = sqrt(2 g H), the free-fall speed from the column's height): the
flow it converges to as l0 -> 0 is the inviscid one, and at each resolution it damps the
motions at the particle scale, whose Reynolds number U r_e / nu = 1 / epsilon does not
change with l0. It plays the part of the artificial viscosity of weakly compressible SPH,
whose continuum equivalent is nu = alpha h c / (2 (d + 2)) (Monaghan 2005): the converged
TrixiParticles dam-break curves that lagbench scores P1 against were computed with one,
alpha = 0.01 with c = 20 sqrt(g H) (WCSPH) and 50 sqrt(g H) (EDAC) (reference_data/README.md),
nu = 0.025 and 0.0625 h sqrt(g H) in 2-D, h their smoothing length. In 2-D at radius 3 l0,
nu = epsilon r_e U is 4.24 epsilon l0 sqrt(g H): epsilon = 0.01-0.03 is the references'
level for h between l0 and 2 l0.

Both use the Laplacian of Morris et al. (1997) over the fluid's own pairs,

    (nu lap u)_i = sum_j 2 nu V0 (u_i - u_j) F_ij,   F_ij = (dW/dr)(r_ij) r_ij / (r_ij^2 + eta^2),

W the normalised Wendland C2 kernel of support r_e (2-D: 7 / (pi r_e^2) (1 - q)^4 (1 + 4q);
3-D: 21 / (2 pi r_e^3) (1 - q)^4 (1 + 4q)), V0 = l0^d and eta = 0.05 r_e (0.1 h, Morris'
guard against r -> 0). F_ij is symmetric and never positive, so the pair forces are equal and
opposite (momentum is kept exactly) and the rate of change of kinetic energy,
(1/2) sum_ij 2 nu V0 F_ij |u_i - u_j|^2, is never positive: the term only dissipates. It
is zero for a uniform velocity anywhere and for a linear one wherever the cloud is
point-symmetric (tests/test_viscosity.py). Walls are free-slip, the inviscid wall
condition: a wall particle's velocity does not enter.

The term is evaluated on u* at r*, with the step's neighbour search, so it costs one pass
over the pairs; r* itself was predicted without it (it only sets the number density of
the source), and the positions of the step follow from u^{n+1}, which has it. The explicit
step is held below Morris' limit 0.125 h^2 / nu (h = r_e / 2) by the stepper
(Stepper.next_dt); at epsilon = 0.1 that is r_e / (3.2 U), which the Courant step
C l0 / |u|max stays far below wherever |u|max is of order U.

References
----------
Morris, J. P., Fox, P. J. & Zhu, Y. (1997). Modeling low Reynolds number incompressible
flows using SPH. J. Comput. Phys. 136, 214-226.
Monaghan, J. J. (2005). Smoothed particle hydrodynamics. Rep. Prog. Phys. 68, 1703-1759
(the viscosity that the artificial viscosity term is equivalent to).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..compiled.viscosity import morris_sums
from ..errors import ConfigError
from ..neighbors import NeighborList
from ..registry import Registry

ETA = 0.05
"""Morris' eta, in units of the weighting radius."""
STEP_LIMIT = 0.125
"""Morris' stable step, dt <= STEP_LIMIT h^2 / nu, h half the weighting radius."""


class Viscosity(Protocol):
    """The viscous acceleration of the fluid particles.

    ``acceleration(velocity, pairs, fluid, l0, velocity_scale)``: (n, d) accelerations (zero
    on solid rows), or None where the strategy adds nothing; ``velocity_scale`` is the
    scene's U = sqrt(2 P / rho). ``step_limit(radius, velocity_scale)``: the largest stable
    step (s), inf for none."""

    name: str

    def acceleration(self, velocity: np.ndarray, pairs: NeighborList, fluid: np.ndarray,
                     l0: float, velocity_scale: float) -> np.ndarray | None: ...

    def step_limit(self, radius: float, velocity_scale: float) -> float: ...


VISCOSITY = Registry("viscosity", Viscosity)


@VISCOSITY.register("none")
@dataclass(frozen=True)
class Inviscid:
    """No viscosity: the Euler equations of the seed method."""

    def acceleration(self, velocity, pairs, fluid, l0, velocity_scale):
        return None

    def step_limit(self, radius, velocity_scale):
        return math.inf


def kernel_normalisation(dim: int, radius: float) -> float:
    """The factor that makes the Wendland C2 function integrate to one over its support."""
    if dim == 2:
        return 7.0 / (math.pi * radius**2)
    if dim == 3:
        return 21.0 / (2.0 * math.pi * radius**3)
    raise ValueError(f"the viscosity's kernel is defined in 2-D and 3-D, not {dim}-D")


def morris_laplacian(velocity: np.ndarray, pairs: NeighborList, fluid: np.ndarray,
                     l0: float) -> np.ndarray:
    """sum_j 2 V0 (u_i - u_j) F_ij over the fluid pairs of fluid particles (module
    docstring): lap u as the viscous term reads it, zero on solid rows (compiled/viscosity.py;
    each particle sums its own pairs in pair order, so the result does not depend on the
    thread count)."""
    dim = velocity.shape[1]
    radius = pairs.radius
    scale = 2.0 * l0**dim * kernel_normalisation(dim, radius)
    return morris_sums(pairs.indptr, pairs.j, np.ascontiguousarray(velocity, dtype=float),
                       np.asarray(fluid, dtype=bool), pairs.dist, radius, scale, ETA * radius)


class MorrisViscosity:
    """The Morris term of the module docstring; a subclass gives its kinematic viscosity,
    ``kinematic_viscosity(radius, velocity_scale)`` (m^2/s)."""

    def acceleration(self, velocity, pairs, fluid, l0, velocity_scale):
        nu = self.kinematic_viscosity(pairs.radius, velocity_scale)
        return nu * morris_laplacian(velocity, pairs, fluid, l0)

    def step_limit(self, radius, velocity_scale):
        """STEP_LIMIT h^2 / nu with h = radius / 2."""
        return STEP_LIMIT * (radius / 2.0) ** 2 / self.kinematic_viscosity(radius, velocity_scale)


@VISCOSITY.register("laminar")
@dataclass(frozen=True)
class Laminar(MorrisViscosity):
    """A physical kinematic viscosity.

    Parameters
    ----------
    nu : float
        m^2/s (water at 20 C: 1.0e-6).
    """

    nu: float = 1.0e-6

    def __post_init__(self) -> None:
        if not self.nu > 0:
            raise ConfigError(f"laminar viscosity: nu must be > 0 m^2/s, got {self.nu}")

    def kinematic_viscosity(self, radius, velocity_scale):
        return self.nu


@VISCOSITY.register("artificial")
@dataclass(frozen=True)
class Artificial(MorrisViscosity):
    """nu = epsilon r_e U, vanishing with the spacing (module docstring).

    Parameters
    ----------
    epsilon : float
        The inverse of the particle-scale Reynolds number U r_e / nu.
    """

    epsilon: float = 0.1

    def __post_init__(self) -> None:
        if not self.epsilon > 0:
            raise ConfigError(f"artificial viscosity: epsilon must be > 0, got {self.epsilon}")

    def kinematic_viscosity(self, radius, velocity_scale):
        """epsilon r_e U (m^2/s); a scene without a velocity scale has no such viscosity."""
        if not velocity_scale > 0:
            raise ConfigError("artificial viscosity needs a scene with a positive pressure "
                              "scale (its velocity scale U = sqrt(2 P / rho))")
        return self.epsilon * radius * velocity_scale
