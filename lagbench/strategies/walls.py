"""Wall models: how solid particles enter the pressure problem (paper Section 8).

The container is made of particles that keep their velocity (zero here). Two models:

``mps`` (Koshizuka & Oka 1996, the paper's): the wall layer in contact with the fluid
(kind WALL) solves the same pressure equation as the fluid; the outer DUMMY layers only
complete the number density, carry no pressure and are left out of every operator.

``extrapolated``: every solid particle carries the pressure extrapolated from its fluid
neighbours with the hydrostatic correction (Adami, Hu & Adams 2012),

    p_s = [ sum_f w_sf p_f + rho g . sum_f w_sf (x_s - x_f) ] / sum_f w_sf,

a discrete dp/dn = rho g.n. Solids with no fluid neighbour get p = 0. It enters the system
as one extra row per solid, so fluid clouds near a wall are complete on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..neighbors import NeighborList
from ..particles import DUMMY, FLUID, WALL, ParticleSet
from ..registry import Registry
from .pressure.equations import ExtraRows
from .weights import Weight, Weighted, WendlandWeight


class WallModel(Protocol):
    """How solid particles enter the pressure problem."""

    name: str

    def carriers(self, ps: ParticleSet) -> np.ndarray:
        """Per particle, whether it carries pressure (may be a neighbour in an operator)."""
        ...

    def kernel_rows(self, ps: ParticleSet) -> np.ndarray | None:
        """Per particle, rows handed to the MPS kernel Laplacian (None: none)."""
        ...

    def laplacian_rows(self, ps: ParticleSet, surface: np.ndarray) -> np.ndarray:
        """Per particle, whether it gets a Laplacian row, given the free surface."""
        ...

    def extra_rows(
        self, ps: ParticleSet, pairs: NeighborList, rho: float, gravity: np.ndarray
    ) -> ExtraRows | None:
        """Rows the model adds to the pressure system (None: none)."""
        ...


WALL_MODELS = Registry("walls", WallModel)


@WALL_MODELS.register("mps")
@dataclass(frozen=True)
class MPSWalls:
    """Wall layer in the pressure system, dummy layers in the number density only.

    Parameters
    ----------
    wall_rows : str
        ``approximation`` gives wall particles the same Laplacian as the fluid; ``kernel``
        gives them the MPS kernel Laplacian. A wall particle sees the fluid from one side only,
        and a quadratic fit over a half cloud is an extrapolation whose collocation row is far
        from diagonally dominant; the kernel row is an M-matrix row whatever the cloud, and it
        is what pushes approaching fluid back.

    References
    ----------
    .. [1] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    .. [2] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    wall_rows: str = "kernel"

    def __post_init__(self) -> None:
        if self.wall_rows not in ("kernel", "approximation"):
            from ..errors import ConfigError

            raise ConfigError(
                f"mps walls: wall_rows must be kernel or approximation, got {self.wall_rows!r}"
            )

    def kernel_rows(self, ps: ParticleSet) -> np.ndarray | None:
        return ps.kind == WALL if self.wall_rows == "kernel" else None

    def carriers(self, ps: ParticleSet) -> np.ndarray:
        return ps.kind != DUMMY

    def laplacian_rows(self, ps: ParticleSet, surface: np.ndarray) -> np.ndarray:
        return (ps.kind != DUMMY) & ~surface

    def extra_rows(self, ps, pairs, rho, gravity) -> ExtraRows | None:
        return None


@WALL_MODELS.register("extrapolated")
@dataclass(frozen=True)
class ExtrapolatedWalls(Weighted):
    """All solid pressures extrapolated from the fluid with the hydrostatic correction
    (module docstring), one extra row per solid particle.

    Parameters
    ----------
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Adami, S., Hu, X. Y. & Adams, N. A. (2012). A generalized wall boundary condition for
       smoothed particle hydrodynamics. Journal of Computational Physics 231, 7057-7075.
    """

    weight: Weight = WendlandWeight()

    def kernel_rows(self, ps: ParticleSet) -> np.ndarray | None:
        return None

    def carriers(self, ps: ParticleSet) -> np.ndarray:
        return np.ones(ps.n, dtype=bool)

    def laplacian_rows(self, ps: ParticleSet, surface: np.ndarray) -> np.ndarray:
        return (ps.kind == FLUID) & ~surface

    def extra_rows(
        self, ps: ParticleSet, pairs: NeighborList, rho: float, gravity: np.ndarray
    ) -> ExtraRows:
        solid_fluid = (ps.kind[pairs.i] != FLUID) & (ps.kind[pairs.j] == FLUID)
        i, j = pairs.i[solid_fluid], pairs.j[solid_fluid]
        w = self.weight(pairs.dist[solid_fluid], pairs.radius)
        total = np.bincount(i, weights=w, minlength=ps.n)
        solids = np.flatnonzero(ps.kind != FLUID)
        coef = w / np.where(total > 0, total, 1.0)[i]
        # x_s - x_f = -r_sf, with r_sf = x_f - x_s stored in the pair list.
        head = -(pairs.rij[solid_fluid] @ gravity) * coef
        rhs = rho * np.bincount(i, weights=head, minlength=ps.n)
        return ExtraRows(rows=solids, col_row=i, col=j, coef=coef, rhs=rhs[solids])

