"""The approximation registry and the lattice calibration shared by kernel operators."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import numpy as np

from ...neighbors import NeighborList
from ...particles import lattice
from ...registry import Registry
from .operators import Operators


class Approximation(Protocol):
    """How a field and its derivatives are built from a particle cloud.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    order : int
        The polynomial order the operators reproduce exactly: 0 for the kernel family
        (constants), 1 or 2 for least squares.
    min_radius : float
        The smallest weighting radius, in l0, whose lattice cloud supports the base.
    """

    name: str
    order: int
    min_radius: float

    def operators(self, pairs: NeighborList, l0: float) -> Operators:
        """The value, gradient and Laplacian coefficients of every pair of ``pairs``.

        Parameters
        ----------
        pairs : NeighborList
            The clouds: the neighbours of each particle.
        l0 : float
            Initial particle spacing (m), for the lattice calibration.

        Returns
        -------
        Operators
            Pair coefficients, and per particle the order actually reproduced.
        """
        ...


APPROXIMATIONS = Registry("approximation", Approximation)


@dataclass(frozen=True)
class Calibration:
    """Reference quantities of a perfect lattice of spacing l0 in d dimensions.

    ``n0`` is the MPS number density sum_j w(|r_j|) of an interior lattice particle,
    ``lam`` the MPS Laplacian constant sum_j w r^2 / sum_j w (Koshizuka & Oka 1996) and
    ``slope`` the sum_j -|r_j| w'(|r_j|), the kernel divergence of the position up to a
    constant (free_surface.DivergenceOfPosition scales by it).
    """

    dim: int
    l0: float
    radius: float
    n0: float
    lam: float
    neighbours: int
    slope: float

    @classmethod
    def of_lattice(cls, dim: int, l0: float, radius: float, weight) -> Calibration:
        reach = int(np.ceil(radius / l0)) + 1
        pts = lattice((2 * reach + 1,) * dim, l0, (-reach * l0,) * dim)
        r = np.sqrt((pts**2).sum(axis=1))
        r = r[(r > 0) & (r < radius)]
        w = weight(r, radius)
        return cls(
            dim=dim,
            l0=l0,
            radius=radius,
            n0=float(w.sum()),
            lam=float((w * r**2).sum() / w.sum()),
            neighbours=len(r),
            slope=float(-(r * weight.derivative(r, radius)).sum()),
        )

    @staticmethod
    @lru_cache(maxsize=64)
    def cached(dim: int, l0: float, radius: float, weight) -> Calibration:
        """Calibrations are reused across steps: the weight must be a frozen strategy."""
        return Calibration.of_lattice(dim, l0, radius, weight)
