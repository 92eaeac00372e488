"""Right-hand sides of the pressure system K p = b (K = -(dt^2/rho) lap + alpha I).

``density`` is the paper's eq. 37: b_i = (n*_i - n0) / n0, the volume error of the
predicted positions (see volumes.py for the reading of Omega as 1/n).

``mixed`` (Tanaka & Masunaga 2010): b_i = -dt div u*_i + gamma (n*_i - n0) / n0, the
velocity divergence of the predictor plus a fraction gamma of the volume error. The
divergence is smooth where the number density is noisy at the particle scale, and the
gamma term still corrects the drift of the volume over many steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .approximation import Operators
from .errors import ConfigError
from .registry import Registry
from .volumes import compression

SOURCES = Registry("source")


@SOURCES.register("density")
@dataclass(frozen=True)
class DensitySource:
    """b = (n* - n0) / n0 (eq. 37)."""

    uses_operators = False

    def rhs(self, n_star: np.ndarray, n0: float, ops: Operators, u_star, dt: float):
        return compression(n_star, n0)


@SOURCES.register("mixed")
@dataclass(frozen=True)
class MixedSource:
    """b = -dt div u* + gamma (n* - n0) / n0 (Tanaka & Masunaga 2010)."""

    gamma: float = 0.05
    uses_operators = True

    def __post_init__(self) -> None:
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"mixed source gamma must lie in [0, 1], got {self.gamma}")

    def rhs(self, n_star: np.ndarray, n0: float, ops: Operators, u_star, dt: float):
        return -dt * ops.apply_divergence(u_star) + self.gamma * compression(n_star, n0)
