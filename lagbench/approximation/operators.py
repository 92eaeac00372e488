"""Discrete operators on a cloud, as coefficients over neighbour pairs.

For particle i with neighbours j (pairs of a :class:`NeighborList`)

    value:      f(x_i)  ~ value_self_i f_i + sum_j value_ij f_j
    gradient:   grad f_i ~ sum_j grad_ij (f_j - f_ref_i)
    Laplacian:  lap f_i  ~ sum_j lap_ij (f_j - f_i)

Writing the derivatives on differences makes them exact for constants by construction.
For least squares f_ref_i = f_i; the MPS gradient uses a reference of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..neighbors import NeighborList


@dataclass
class Operators:
    pairs: NeighborList
    value: np.ndarray
    value_self: np.ndarray
    grad: np.ndarray
    lap: np.ndarray
    valid: np.ndarray
    """Per particle: the cloud supports the strategy's full order (else it fell back)."""
    order: np.ndarray
    """Per particle: the polynomial order actually reproduced (-1: no operator at all)."""

    def apply_value(self, f: np.ndarray) -> np.ndarray:
        return self.value_self * f + self.pairs.sum(self.value * f[self.pairs.j])

    def apply_gradient(self, f: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        ref = f if reference is None else reference
        diff = f[self.pairs.j] - ref[self.pairs.i]
        return self.pairs.sum(self.grad * diff[:, None])

    def apply_laplacian(self, f: np.ndarray) -> np.ndarray:
        diff = f[self.pairs.j] - f[self.pairs.i]
        return self.pairs.sum(self.lap * diff)

    def apply_divergence(self, v: np.ndarray) -> np.ndarray:
        diff = v[self.pairs.j] - v[self.pairs.i]
        return self.pairs.sum(np.einsum("pd,pd->p", self.grad, diff))
