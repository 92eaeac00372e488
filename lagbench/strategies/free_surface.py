"""Free-surface detection: which particles get the essential condition p = 0 (eq. 38).

The paper's test (eq. 40) reads "Omega*_i > beta Omega0_i is free surface" with beta < 1.
With a constant base the volume is the reciprocal of the MPS number density,
Omega_i ~ 1 / n_i (Section 6: "a sum of the weighting function"), and the test only makes
sense for the number density with the inequality reversed. lagbench reads it as

    free surface  <=>  n*_i < beta n0  <=>  Omega*_i > Omega0_i / beta,

the test of Koshizuka & Oka (1996) that the paper cites. A bulk lattice particle has
n = n0 and is never flagged; a particle of the outer row misses about a third of its
cloud and is.

Two other detectors read the cloud rather than its weight sum:

``neighbours``: free surface where the neighbour count falls below a fraction of a lattice
cloud's, counts_i < f N_lattice. At 2.1 l0 a 2D lattice cloud holds 12 neighbours, an
outer-row particle at most 8 (0.67), a second-row one at least 10 (0.83): f = 0.8 separates
them, and in 3D (32 neighbours; outer face at most 22, second layer at least 29) too. A
close pair, which inflates n, does not fool it.

``divergence``: free surface where the kernel divergence of the position,
div r_i = sum_j V0 (x_j - x_i) . grad_i W_ij = -V0 sum_j |r_ij| w'(|r_ij|), falls below a
threshold (Lee et al. 2008, who flag div r < 1.5 in 2D). lagbench scales it by its
lattice value so that a full cloud gives exactly d, and the threshold is a fraction of d:
0.75 is Lee et al.'s 1.5 in 2D. With the Wendland weight at 2.1 l0 a lattice's outer row
gives at most 0.67 d (3D: 0.73 d), its second row 0.999 d.

Every detector gets the number density n*, the pair list at r* and the lattice
:class:`~lagbench.strategies.approximation.Calibration` of the density weight (n0, the lattice
neighbour count, l0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import ConfigError
from ..neighbors import NeighborList
from ..registry import Registry
from .approximation import Calibration
from .weights import Weight, Weighted, WendlandWeight


class FreeSurface(Protocol):
    """Which particles get the free-surface condition p = 0.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    detects_surface : bool
        False for a detector that flags no particle by design (a flow that fills its
        domain), so that tests of detection skip it.
    """

    name: str
    detects_surface: bool

    def detect(
        self, number_density: np.ndarray, pairs: NeighborList, reference: Calibration
    ) -> np.ndarray:
        """Per particle, whether it is on the free surface.

        Parameters
        ----------
        number_density : numpy.ndarray
            n* at the predicted positions.
        pairs : NeighborList
            The pairs at r*.
        reference : Calibration
            The lattice calibration of the density weight (n0, neighbour count, l0).
        """
        ...


FREE_SURFACE = Registry("free_surface", FreeSurface)


@FREE_SURFACE.register("beta", shared=("beta",))
@dataclass(frozen=True)
class BetaNumberDensity:
    """Free surface where the number density falls below beta n0 (eq. 40, read as in the
    module docstring).

    Parameters
    ----------
    beta : float
        The threshold, strictly between 0 and 1; RunConfig.beta unless the spec sets it.
    min_neighbours : float
        Also flag particles with fewer neighbours than this fraction of a lattice cloud; 0 is
        the paper's pure test. A close pair inflates n (the MPS weight grows like 1/r), so a
        particle on a thin jet can pass the beta test with half a cloud; a blob of such
        particles has no Dirichlet particle at all and its pressure is fixed by alpha alone.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    .. [2] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    detects_surface = True

    beta: float = 0.95
    min_neighbours: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 < self.beta < 1.0:
            raise ConfigError(f"beta must lie strictly between 0 and 1, got {self.beta}")
        if not 0.0 <= self.min_neighbours <= 1.0:
            raise ConfigError(
                f"beta min_neighbours must be a fraction in [0, 1], got {self.min_neighbours}"
            )

    def detect(
        self, number_density: np.ndarray, pairs: NeighborList, reference: Calibration
    ) -> np.ndarray:
        surface = number_density < self.beta * reference.n0
        if self.min_neighbours > 0:
            surface |= pairs.counts < self.min_neighbours * reference.neighbours
        return surface


def _fraction(value: float, what: str) -> None:
    if not 0.0 < value < 1.0:
        raise ConfigError(f"{what} must be a fraction strictly between 0 and 1, got {value}")


@FREE_SURFACE.register("neighbours")
@dataclass(frozen=True)
class NeighbourCount:
    """Free surface where counts_i < fraction x the lattice neighbour count (module
    docstring): a close pair, which inflates n, does not fool it. The threshold is derived
    from lattice counts here, not taken from a paper; the condition it sets is the seed's.

    Parameters
    ----------
    fraction : float
        The threshold, a fraction of a lattice cloud's neighbour count.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    detects_surface = True

    fraction: float = 0.8

    def __post_init__(self) -> None:
        _fraction(self.fraction, "neighbours fraction")

    def detect(
        self, number_density: np.ndarray, pairs: NeighborList, reference: Calibration
    ) -> np.ndarray:
        return pairs.counts < self.fraction * reference.neighbours


@FREE_SURFACE.register("divergence")
@dataclass(frozen=True)
class DivergenceOfPosition(Weighted):
    """Free surface where the kernel divergence of the position, scaled so that a lattice
    cloud gives d, falls below threshold x d (module docstring).

    Parameters
    ----------
    threshold : float
        A fraction of d; 0.75 is Lee et al.'s 1.5 in 2D.
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Lee, E.-S., Moulinec, C., Xu, R., Violeau, D., Laurence, D. & Stansby, P. (2008).
       Comparisons of weakly compressible and truly incompressible algorithms for the SPH mesh free
       particle method. Journal of Computational Physics 227, 8417-8436.
    """

    detects_surface = True

    threshold: float = 0.75
    weight: Weight = WendlandWeight()

    def __post_init__(self) -> None:
        _fraction(self.threshold, "divergence threshold")
        super().__post_init__()

    def divergence(self, pairs: NeighborList, l0: float) -> np.ndarray:
        """div r_i, scaled so that a full lattice cloud gives exactly d."""
        w_fn = self.weight
        dim = pairs.rij.shape[1]
        calib = Calibration.cached(dim, l0, pairs.radius, w_fn)
        slope = -pairs.dist * w_fn.derivative(pairs.dist, pairs.radius)
        return dim * pairs.sum(slope) / calib.slope

    def detect(
        self, number_density: np.ndarray, pairs: NeighborList, reference: Calibration
    ) -> np.ndarray:
        return self.divergence(pairs, reference.l0) < self.threshold * reference.dim


@FREE_SURFACE.register("none")
@dataclass(frozen=True)
class NoFreeSurface:
    """No particle is free surface: for flows that fill their (periodic) domain.

    With no Dirichlet particle the pressure is fixed only up to a constant, so a scene that uses
    this must fix it explicitly (``Setup.zero_mean_pressure``), else the pressure system is
    singular. It drops the paper's free-surface condition (eq. 38) rather than implementing a
    method of its own.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    detects_surface = False

    def detect(
        self, number_density: np.ndarray, pairs: NeighborList, reference: Calibration
    ) -> np.ndarray:
        return np.zeros(len(number_density), dtype=bool)
