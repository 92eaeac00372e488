"""Particle shifting: after each step, move fluid particles a little down the gradient of
their concentration, so that the cloud stays close to isotropic where the flow strains it.

``none`` leaves the particles where the flow put them (the seed method). ``lind`` is the
Fickian shifting of Lind et al. (2012), in their velocity-independent form

    delta r_i = -D grad C_i,   D = coefficient h^2,   C_i = sum_j V_j W(|x_j - x_i|, h),

with the normalised 2-D Wendland C2 kernel of support 2h = the weighting radius and
V_j = l0^d, followed by their free-surface correction: at a particle of the free surface,
or with one among its neighbours, only the part of delta r tangential to the surface is
kept (the normal is grad C / |grad C|), so the surface is not pushed outwards where the
concentration falls. The velocity is carried to the new position by a first-order Taylor
step, u_i += (delta r_i . grad) u_i, with the linear least-squares gradient over the
particle's fluid neighbours (exact for a linear field; Lind et al. correct the
hydrodynamic variables the same way). A shift is at most ``max_shift`` l0, a guard of
lagbench's own against a particle with a one-sided cloud that the surface test missed.

The shift, the gradient fit and the velocity correction run in one compiled loop over the
particles (compiled/shifting.py), each reading the velocities from before the shift.

Why the velocity-independent form: the Taylor-Green vortex strains its lattice fastest at
its stagnation points, where |u| = 0, and shifting proportional to |u| dt (Skillen et al.
2013) does nothing there.

References
----------
Lind, S. J., Xu, R., Stansby, P. K. & Rogers, B. D. (2012). Incompressible smoothed
particle hydrodynamics for free-surface flows: a generalised diffusion-based algorithm for
stability and validations for impulsive flows and propagating waves. J. Comput. Phys. 231,
1499-1523.
Skillen, A., Lind, S., Stansby, P. K. & Rogers, B. D. (2013). Incompressible smoothed
particle hydrodynamics (SPH) with reduced temporal noise and generalised Fickian smoothing
applied to body-water slam and efficient wave-body interaction. CMAME 265, 163-173.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..compiled.shifting import lind_shift, velocity_gradients
from ..errors import ConfigError
from ..neighbors import NeighborList, periodic_lengths, wrap
from ..particles import ParticleSet
from ..registry import Registry


class Shifting(Protocol):
    """Moves fluid particles after a step, carrying their velocity along.

    ``shift(ps, pairs, surface, fluid, l0, box)``: the particles (changed in place), the
    step's neighbour pairs (their separations are recomputed at the current positions), the
    free-surface flags of the step, the fluid mask, the spacing and the periodic box or
    None."""

    name: str

    def shift(self, ps: ParticleSet, pairs: NeighborList, surface: np.ndarray,
              fluid: np.ndarray, l0: float, box: np.ndarray | None) -> None: ...


SHIFTING = Registry("shifting", Shifting)


@SHIFTING.register("none")
@dataclass(frozen=True)
class NoShifting:
    """Particles stay where the flow moved them (the seed method)."""

    def shift(self, ps: ParticleSet, pairs: NeighborList, surface: np.ndarray,
              fluid: np.ndarray, l0: float, box: np.ndarray | None) -> None:
        return None


@SHIFTING.register("lind")
@dataclass(frozen=True)
class LindShifting:
    """Fickian shifting with the free-surface correction (module docstring).

    Parameters
    ----------
    coefficient : float
        A in D = A h^2, h half the weighting radius.
    max_shift : float
        The largest shift of a step, in l0.

    References
    ----------
    .. [1] Lind, S. J., Xu, R., Stansby, P. K. & Rogers, B. D. (2012). Incompressible smoothed
       particle hydrodynamics for free-surface flows: a generalised diffusion-based algorithm
       for stability and validations for impulsive flows and propagating waves. Journal of
       Computational Physics 231, 1499-1523.
    """

    coefficient: float = 0.5
    max_shift: float = 0.2

    def __post_init__(self) -> None:
        if not self.coefficient > 0 or not self.max_shift > 0:
            raise ConfigError(
                f"lind shifting: coefficient and max_shift must be > 0, got "
                f"{self.coefficient} and {self.max_shift}"
            )

    def shift(self, ps: ParticleSet, pairs: NeighborList, surface: np.ndarray,
              fluid: np.ndarray, l0: float, box: np.ndarray | None) -> None:
        delta, ps.velocity = lind_shift(
            pairs.indptr, pairs.j, ps.position, ps.velocity, surface, fluid, periodic_lengths(box),
            pairs.radius, l0, self.coefficient, self.max_shift * l0,
        )
        ps.position = ps.position + delta
        if box is not None:
            ps.position[fluid] = wrap(ps.position[fluid], box)


def velocity_gradient(position, velocity, pairs: NeighborList, fluid: np.ndarray,
                      box) -> np.ndarray:
    """grad u per particle, (n, d, d) with [i, k, d] = du_k/dx_d: the linear least-squares
    fit over the fluid neighbours with the Wendland weight, at the current positions; zero
    where the moment matrix is singular (a cloud with no extent in some direction). The
    shift evaluates the same fit inside its own loop."""
    return velocity_gradients(
        pairs.indptr, pairs.j, np.ascontiguousarray(position, dtype=float),
        np.ascontiguousarray(velocity, dtype=float), np.asarray(fluid, dtype=bool),
        periodic_lengths(box), pairs.radius,
    )
