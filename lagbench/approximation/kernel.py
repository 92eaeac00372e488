"""Constant-base kernel operators of the MPS method (Koshizuka & Oka 1996).

    number density  n_i = sum_j w_ij
    Laplacian       lap f_i = 2d / (lam n0) sum_j (f_j - f_i) w_ij
    gradient        grad f_i = d / n0 sum_j (f_j - f_ref_i) r_ij / |r_ij|^2 w_ij

The paper's "constant base" (m = 1) is this family: the fitted value is Shepard's
interpolant, and only constants are reproduced (order 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..neighbors import NeighborList
from ..registry import parse_spec_string
from ..weights import WEIGHTS
from .base import APPROXIMATIONS, Calibration
from .operators import Operators


@APPROXIMATIONS.register("kernel")
@dataclass(frozen=True)
class KernelMPS:
    """MPS kernel Laplacian and gradient; exact for constants only."""

    weight: str = "mps"

    def __post_init__(self) -> None:
        WEIGHTS.get_class(parse_spec_string(self.weight)[0])  # refuse unknown names now
    order = 0
    min_radius = 1.1
    """Smallest radius (in l0) whose lattice cloud holds the nearest neighbours."""

    def operators(self, pairs: NeighborList, l0: float) -> Operators:
        w_fn = WEIGHTS.resolve(self.weight)
        calib = Calibration.cached(pairs.rij.shape[1], l0, pairs.radius, w_fn)
        w = w_fn(pairs.dist, pairs.radius)
        d = calib.dim
        total = pairs.sum(w)
        safe_total = np.where(total > 0, total, 1.0)
        r2 = np.maximum(pairs.dist, 1e-12 * pairs.radius) ** 2
        return Operators(
            pairs=pairs,
            value=w / safe_total[pairs.i],
            value_self=np.where(total > 0, 0.0, 1.0),
            grad=(d / calib.n0) * (w / r2)[:, None] * pairs.rij,
            lap=(2.0 * d / (calib.lam * calib.n0)) * w,
            valid=total > 0,
            order=np.where(total > 0, 0, -1).astype(np.int8),
        )
