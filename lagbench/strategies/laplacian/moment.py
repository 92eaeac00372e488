"""Collocation with the MPS kernel row where the cloud is thin or one-sided in the sense of
its weighted moment matrix, not of its neighbour count.

M_i = sum_j w(r_ij) r_ij r_ij^T with the MPS weight (w r^2 = r (re - r): bounded, and zero
at the radius). Its smallest eigenvalue over a lattice cloud's (n0 lam / d, the same sum on
the lattice per axis) says how well the cloud spans the plane in its thinnest direction:
1 on a lattice; on a lattice jittered by 0.2 l0 it stays near 1, since a neighbour that
crosses the radius carries almost no weight, where it changes the count by a whole
neighbour; about 0.5 at a free surface; near 0 across a jet one particle wide. Marrone et
al. (2010) find the free surface with the smallest eigenvalue of the SPH renormalisation
matrix, the same matrix with the weight -w'(r)/r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...compiled.moments import smallest_moment_eigenvalues
from ...neighbors import NeighborList
from ..approximation import Calibration
from ..weights import MPSWeight
from .base import LAPLACIANS
from .collocation import PointCollocation


@LAPLACIANS.register("collocation_moment")
@dataclass(frozen=True)
class MomentCollocation(PointCollocation):
    """Point collocation whose kernel rows are the clouds with a degenerate moment matrix
    (module docstring).

    Parameters
    ----------
    stabilisation : float
        As for ``collocation``.
    kernel_below : float
        Rows whose moment ratio (smallest eigenvalue of M_i over the lattice's) is below
        this get the MPS kernel row (0 turns this off).

    References
    ----------
    .. [1] Marrone, S., Colagrossi, A., Le Touzé, D. & Graziani, G. (2010). Fast free-surface
       detection and level-set function definition in SPH solvers. Journal of Computational
       Physics 229, 3652-3663.
    """

    kernel_below: float = 0.7

    def sparse(self, cloud: NeighborList, lattice_count: int, l0: float) -> np.ndarray:
        return moment_ratio(cloud, l0) < self.kernel_below


def moment_ratio(cloud: NeighborList, l0: float) -> np.ndarray:
    """lambda_min(sum_j w r_ij r_ij^T) over its lattice value, per particle (the smallest
    eigenvalue in closed form, compiled/moments.py; 2-D and 3-D clouds)."""
    weight = MPSWeight()
    dim = cloud.rij.shape[1]
    smallest = smallest_moment_eigenvalues(
        cloud.indptr, cloud.rij, cloud.dist, cloud.radius, weight.kind, weight.parameter
    )
    lattice = Calibration.cached(dim, l0, cloud.radius, weight)
    return smallest / (lattice.n0 * lattice.lam / dim)
