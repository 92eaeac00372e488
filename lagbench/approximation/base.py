"""The approximation registry and the lattice calibration shared by kernel operators."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..particles import lattice
from ..registry import Registry

APPROXIMATIONS = Registry("approximation")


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
