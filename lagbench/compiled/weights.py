"""The weighting functions inside compiled loops (strategies/weights.py holds their definitions).

A weight is passed to a compiled loop as its ``kind`` (one of the codes below) and its one
``parameter`` (the MPS floor r_min, the Gaussian shape; unused by the others), so the pair
loops of the operators evaluate it in place instead of reading a precomputed array.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import per_particle

MPS, WENDLAND, QUARTIC, GAUSSIAN = 0, 1, 2, 3
"""The ``kind`` codes of the registered weights."""


@njit(cache=True, inline="always")
def _gaussian_edge(shape):
    return np.exp(-((1.0 / shape) ** 2))


@njit(cache=True, inline="always")
def weight_value(kind, parameter, r, re):
    """w(r; re) of the weight ``kind`` (zero for r >= re)."""
    if kind == MPS:
        r = max(r, parameter * re)
        return re / r - 1.0 if r < re else 0.0
    q = min(r / re, 1.0)
    if kind == WENDLAND:
        a = 1.0 - q
        return a * a * a * a * (1.0 + 4.0 * q)
    if kind == QUARTIC:
        # 1 - 6q^2 + 8q^3 - 3q^4 in factored form, free of cancellation near q = 1.
        a = 1.0 - q
        return a * a * a * (1.0 + 3.0 * q)
    edge = _gaussian_edge(parameter)
    return (np.exp(-((q / parameter) ** 2)) - edge) / (1.0 - edge)


@njit(cache=True, inline="always")
def weight_slope(kind, parameter, r, re):
    """dw/dr of the weight ``kind`` (zero for r >= re)."""
    if kind == MPS:
        r = max(r, parameter * re)
        return -re / (r * r) if r < re else 0.0
    if kind == GAUSSIAN:
        q = r / re
        if not q < 1.0:
            return 0.0
        s2 = parameter * parameter
        return -2.0 * q / s2 * np.exp(-(q * q) / s2) / (1.0 - _gaussian_edge(parameter)) / re
    q = min(r / re, 1.0)
    a = 1.0 - q
    if kind == WENDLAND:
        return -20.0 * q * a * a * a / re
    return -12.0 * q * a * a / re


@njit(cache=True, inline="always")
def weight_curvature(kind, parameter, r, re):
    """d2w/dr2 of the weight ``kind`` (zero for r >= re)."""
    if kind == MPS:
        r = max(r, parameter * re)
        return 2.0 * re / (r * r * r) if r < re else 0.0
    if kind == GAUSSIAN:
        q = r / re
        if not q < 1.0:
            return 0.0
        s2 = parameter * parameter
        edge = _gaussian_edge(parameter)
        return (4.0 * q * q / s2 - 2.0) / s2 * np.exp(-(q * q) / s2) / (1.0 - edge) / (re * re)
    q = min(r / re, 1.0)
    a = 1.0 - q
    if kind == WENDLAND:
        return -20.0 * a * a * (1.0 - 4.0 * q) / (re * re)
    return -12.0 * a * (1.0 - 3.0 * q) / (re * re)


@per_particle
def weight_table(r, re, kind, parameter, order):
    """w (``order`` 0), dw/dr (1) or d2w/dr2 (2) at every entry of the flat array r."""
    out = np.empty(len(r))
    for k in prange(len(r)):
        if order == 0:
            out[k] = weight_value(kind, parameter, r[k], re)
        elif order == 1:
            out[k] = weight_slope(kind, parameter, r[k], re)
        else:
            out[k] = weight_curvature(kind, parameter, r[k], re)
    return out
