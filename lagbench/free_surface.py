"""Free-surface detection: which particles get the essential condition p = 0 (eq. 38).

The paper's test (eq. 40) reads "Omega*_i > beta Omega0_i is free surface" with beta < 1.
With a constant base the volume is the reciprocal of the MPS number density,
Omega_i ~ 1 / n_i (Section 6: "a sum of the weighting function"), and the test only makes
sense for the number density with the inequality reversed. lagbench reads it as

    free surface  <=>  n*_i < beta n0  <=>  Omega*_i > Omega0_i / beta,

the test of Koshizuka & Oka (1996) that the paper cites. A bulk lattice particle has
n = n0 and is never flagged; a particle of the outer row misses about a third of its
cloud and is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .registry import Registry

FREE_SURFACE = Registry("free_surface")


@FREE_SURFACE.register("beta")
@dataclass(frozen=True)
class BetaNumberDensity:
    """Free surface where the number density falls below beta n0 (eq. 40, see module doc)."""

    beta: float = 0.95
    min_neighbours: float = 0.0
    """Also flag particles with fewer neighbours than this fraction of a lattice cloud.
    0 is the paper's pure test. A close pair inflates n (the MPS weight grows like 1/r), so
    a particle on a thin jet can pass the beta test with half a cloud; a blob of such
    particles has no Dirichlet particle at all and its pressure is fixed by alpha alone."""

    def __post_init__(self) -> None:
        from .errors import ConfigError

        if not 0.0 < self.beta < 1.0:
            raise ConfigError(f"beta must lie strictly between 0 and 1, got {self.beta}")
        if not 0.0 <= self.min_neighbours <= 1.0:
            raise ConfigError(
                f"beta min_neighbours must be a fraction in [0, 1], got {self.min_neighbours}"
            )

    def detect(
        self, number_density: np.ndarray, n0: float, counts: np.ndarray, lattice_count: int
    ) -> np.ndarray:
        surface = number_density < self.beta * n0
        if self.min_neighbours > 0:
            surface |= counts < self.min_neighbours * lattice_count
        return surface


@FREE_SURFACE.register("none")
@dataclass(frozen=True)
class NoFreeSurface:
    """No particle is free surface: for flows that fill their (periodic) domain. With no
    Dirichlet particle the pressure is fixed only up to a constant, so a scene that uses this
    must fix it explicitly (``Setup.pinned``), else the pressure system is singular."""

    def detect(
        self, number_density: np.ndarray, n0: float, counts: np.ndarray, lattice_count: int
    ) -> np.ndarray:
        return np.zeros(len(number_density), dtype=bool)
