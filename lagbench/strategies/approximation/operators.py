"""Discrete operators on a cloud, as coefficients over neighbour pairs.

For particle i with neighbours j (pairs of a :class:`NeighborList`)

    value:      f(x_i)  ~ value_self_i f_i + sum_j value_ij f_j
    gradient:   grad f_i ~ sum_j grad_ij (f_j - f_ref_i)
    Laplacian:  lap f_i  ~ sum_j lap_ij (f_j - f_i)

Writing the derivatives on differences makes them exact for constants by construction.
For least squares f_ref_i = f_i; the MPS gradient uses a reference of its own. The sums run
in compiled/operators.py, each particle's in pair order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...compiled.operators import divergence_rows, gradient_rows, laplacian_rows, value_rows
from ...neighbors import NeighborList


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
        return value_rows(self.pairs.indptr, self.pairs.j, self.value, self.value_self,
                          _field(f))

    def apply_gradient(self, f: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        f = _field(f)
        ref = f if reference is None else _field(reference)
        return gradient_rows(self.pairs.indptr, self.pairs.j, self.grad, f, ref)

    def apply_laplacian(self, f: np.ndarray) -> np.ndarray:
        return laplacian_rows(self.pairs.indptr, self.pairs.j, self.lap, _field(f))

    def apply_divergence(self, v: np.ndarray) -> np.ndarray:
        return divergence_rows(self.pairs.indptr, self.pairs.j, self.grad, _field(v))


def _field(f: np.ndarray) -> np.ndarray:
    """A field as the compiled loops read it: float, contiguous."""
    return np.ascontiguousarray(f, dtype=float)
