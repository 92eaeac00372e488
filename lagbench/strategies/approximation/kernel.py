"""Constant-base kernel operators: the MPS and SPH members of the family.

``kernel`` (MPS, Koshizuka & Oka 1996):

    number density  n_i = sum_j w_ij
    Laplacian       lap f_i = 2d / (lam n0) sum_j (f_j - f_i) w_ij
    gradient        grad f_i = d / n0 sum_j (f_j - f_ref_i) r_ij / |r_ij|^2 w_ij

``sph`` (smoothed particle hydrodynamics), with r_ij = x_j - x_i, r = |r_ij| and the
reference particle volume V0 = 1 / (n0 + w(0)), which makes sum_j V0 w_ij = 1 on a full
lattice cloud (the self term included) whatever the normalisation of w:

    Laplacian (Morris, Fox & Zhu 1997; Cummins & Rudman 1999)
                    lap f_i = sum_j 2 V0 (f_i - f_j) (x_i - x_j) . grad_i W_ij / r^2
                            = sum_j (-2 V0 w'(r) / r) (f_j - f_i)
    gradient (difference form, Cummins & Rudman 1999)
                    grad f_i = sum_j V0 (f_j - f_i) grad_i W_ij
                             = sum_j (-V0 w'(r) / r) r_ij (f_j - f_i)
    value           Shepard's interpolant sum_j w_ij f_j / sum_j w_ij, self term included.

The paper's "constant base" (m = 1) is this family: the fitted value is Shepard's
interpolant, and only constants are reproduced (order 0). Unlike MPS, the SPH Laplacian is
not calibrated on the lattice: on a perfect lattice it reproduces lap |x|^2 = 2d only to
the accuracy of the kernel sum (the property suite does not ask more than order 0).

The coefficients are computed pair by pair in compiled/operators.py, the weight evaluated
in the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...compiled.operators import mps_coefficients, sph_coefficients
from ...neighbors import NeighborList
from ..weights import MPSWeight, Weight, Weighted, WendlandWeight
from .base import APPROXIMATIONS, Calibration
from .operators import Operators


class _Kernel(Weighted):
    """What the kernel members share: order 0 and the lattice calibration of the weight."""

    order = 0
    min_radius = 1.1
    """Smallest radius (in l0) whose lattice cloud holds the nearest neighbours."""

    def _calibration(self, pairs: NeighborList, l0: float) -> Calibration:
        return Calibration.cached(pairs.rij.shape[1], l0, pairs.radius, self.weight)


@APPROXIMATIONS.register("kernel")
@dataclass(frozen=True)
class KernelMPS(_Kernel):
    """The MPS kernel operators (module docstring): number density, Laplacian and gradient
    calibrated on the lattice; exact for constants only (order 0).

    Parameters
    ----------
    weight : Weight
        The weighting function (the MPS weight); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    weight: Weight = MPSWeight()

    def operators(self, pairs: NeighborList, l0: float) -> Operators:
        calib = self._calibration(pairs, l0)
        # r is floored at 1e-12 radius in the gradient's 1 / r^2.
        value, value_self, grad, lap, total = mps_coefficients(
            pairs.indptr, pairs.rij, pairs.dist, pairs.radius, self.weight.kind,
            float(self.weight.parameter), calib.n0, calib.lam,
        )
        return Operators(
            pairs=pairs, value=value, value_self=value_self, grad=grad, lap=lap,
            valid=total > 0, order=np.where(total > 0, 0, -1).astype(np.int8),
        )


@APPROXIMATIONS.register("sph")
@dataclass(frozen=True)
class KernelSPH(_Kernel):
    """The SPH kernel Laplacian and difference gradient (module docstring); exact for
    constants only (order 0).

    Parameters
    ----------
    weight : Weight
        The weighting function (Wendland; a smooth kernel, as the operators use w'(r) and the
        MPS weight's is singular); a spec is resolved when the strategy is built.

    References
    ----------
    .. [1] Morris, J. P., Fox, P. J. & Zhu, Y. (1997). Modeling low Reynolds number incompressible
       flows using SPH. Journal of Computational Physics 136, 214-226.
    .. [2] Cummins, S. J. & Rudman, M. (1999). An SPH projection method. Journal of Computational
       Physics 152, 584-607.
    """

    weight: Weight = WendlandWeight()

    def operators(self, pairs: NeighborList, l0: float) -> Operators:
        calib = self._calibration(pairs, l0)
        w0 = self.weight.self_weight(pairs.radius)
        # r is floored at 1e-12 radius in -w'(r) / r.
        value, value_self, grad, lap = sph_coefficients(
            pairs.indptr, pairs.rij, pairs.dist, pairs.radius, self.weight.kind,
            float(self.weight.parameter), 1.0 / (calib.n0 + w0), w0,
        )
        has = pairs.counts > 0
        return Operators(
            pairs=pairs, value=value, value_self=value_self, grad=grad, lap=lap,
            valid=has, order=np.where(has, 0, -1).astype(np.int8),
        )
