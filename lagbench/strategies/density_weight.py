"""The number density n_i (with the density weight), the particle volumes and the source
term of the pressure equation (eq. 37).

With a constant base the volume of particle i is Omega_i = 1 / n_i up to a constant, n_i
being the MPS number density sum_j w(|r_ij|) over every particle, solid ones included
(paper Section 6). The reference Omega0_i = 1 / n0 is that of an interior lattice particle,
evaluated once. Then

    (Omega* - Omega0) / Omega* = 1 - n* / n0,

so with K = -(dt^2 / rho) lap + alpha I the pressure system reads  K p = (n* - n0) / n0.
A compressed particle (n* > n0) gets a positive right-hand side and so a local pressure
maximum, which pushes its neighbours away.
"""

from __future__ import annotations

import numpy as np

from ..neighbors import NeighborList


def number_density(pairs: NeighborList, weight) -> np.ndarray:
    return pairs.sum(weight(pairs.dist, pairs.radius))


def compression(number_density: np.ndarray, n0: float) -> np.ndarray:
    """(n* - n0) / n0 = -(Omega* - Omega0) / Omega*: positive where a particle is squeezed."""
    return (number_density - n0) / n0


def volume(number_density: np.ndarray, n0: float, l0: float, dim: int) -> np.ndarray:
    """Volume normalised so that an interior lattice particle has l0^dim."""
    return l0**dim * n0 / np.maximum(number_density, np.finfo(float).tiny)
