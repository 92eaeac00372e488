"""Weighting functions w(r; re), each zero for r >= re.

Values are *unnormalised*: every operator built on them divides by a sum of weights (MPS
number density, MLS moment matrix), so a normalisation constant would cancel.
``derivative(r, re)`` is dw/dr, which the SPH operators and the divergence free-surface
test need (they scale it by a lattice sum of the same weight, so again no constant).
The smooth weights also give ``second_derivative(r, re)``, d2w/dr2, for the moving least
squares Laplacian (the MPS weight is singular at r = 0 and has none).

The formulas live in compiled/weights.py, where the compiled pair loops evaluate them in
place from a weight's ``kind`` and ``parameter``; the methods here run the same code over an
array.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..compiled import weights as compiled
from ..errors import ConfigError
from ..registry import Registry


class Weight(Protocol):
    """A weighting function w(r; re), zero for r >= re.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    smooth : bool
        Twice continuously differentiable at r = 0, as moving least squares needs.
    """

    name: str
    smooth: bool
    kind: int
    """The code of the formula in compiled/weights.py."""
    parameter: float
    """The formula's one parameter (the MPS floor, the Gaussian shape; 0 if none)."""

    def __call__(self, r: np.ndarray, re: float) -> np.ndarray:
        """w(r; re) for distances ``r`` and radius ``re``."""
        ...

    def derivative(self, r: np.ndarray, re: float) -> np.ndarray:
        """dw/dr."""
        ...

    def second_derivative(self, r: np.ndarray, re: float) -> np.ndarray:
        """d2w/dr2."""
        ...

    def self_weight(self, re: float) -> float:
        """w(0; re), the weight of a particle's own value."""
        ...


WEIGHTS = Registry("weight", Weight)


class _Compiled:
    """w, dw/dr and d2w/dr2 of a weight evaluated by compiled/weights.py from its ``kind``
    and ``parameter``, for an array (or a scalar) of distances."""

    kind: int
    parameter = 0.0

    def _table(self, r, re: float, order: int) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        flat = np.ascontiguousarray(r).reshape(-1)
        out = compiled.weight_table(flat, float(re), self.kind, float(self.parameter), order)
        return out.reshape(r.shape)

    def __call__(self, r: np.ndarray, re: float) -> np.ndarray:
        return self._table(r, re, 0)

    def derivative(self, r: np.ndarray, re: float) -> np.ndarray:
        return self._table(r, re, 1)

    def second_derivative(self, r: np.ndarray, re: float) -> np.ndarray:
        return self._table(r, re, 2)

    def self_weight(self, re: float) -> float:
        return float(compiled.weight_value(self.kind, float(self.parameter), 0.0, float(re)))


class Weighted:
    """Mixin of the strategies with a nested ``weight``: a Weight instance (the registry
    resolves a spec, "name" or "name:key=value", once, when the strategy is built)."""

    weight: Weight

    def __post_init__(self) -> None:
        if not WEIGHTS.holds(self.weight):
            raise ConfigError(
                f"{type(self).__name__}: weight must be a registered weight, got "
                f"{self.weight!r}; accepted: {', '.join(WEIGHTS.names())}"
            )


@WEIGHTS.register("mps")
@dataclass(frozen=True)
class MPSWeight(_Compiled):
    """Koshizuka & Oka's weight w = re/r - 1, singular at r = 0.

    r is floored at ``r_min`` re, so two particles on top of each other get a large but finite
    weight; ``smooth`` is false (moving least squares refuses it).

    Parameters
    ----------
    r_min : float
        The floor of r, in units of re.

    References
    ----------
    .. [1] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    r_min: float = 0.05
    smooth = False
    """w is singular at r = 0: its derivatives exist only through the floor r_min re."""
    kind = compiled.MPS

    @property
    def parameter(self) -> float:
        return self.r_min


@WEIGHTS.register("wendland")
@dataclass(frozen=True)
class WendlandWeight(_Compiled):
    """Wendland's C2 function w = (1 - q)^4 (1 + 4q), q = r/re.

    References
    ----------
    .. [1] Wendland, H. (1995). Piecewise polynomial, positive definite and compactly supported
       radial functions of minimal degree. Advances in Computational Mathematics 4, 389-396.
    """

    smooth = True
    kind = compiled.WENDLAND


@WEIGHTS.register("quartic")
@dataclass(frozen=True)
class QuarticSplineWeight(_Compiled):
    """The quartic spline w = 1 - 6q^2 + 8q^3 - 3q^4, q = r/re, C2 at q = 0 and q = 1.

    References
    ----------
    .. [1] Belytschko, T., Lu, Y. Y. & Gu, L. (1994). Element-free Galerkin methods. International
       Journal for Numerical Methods in Engineering 37, 229-256.
    """

    smooth = True
    kind = compiled.QUARTIC


@WEIGHTS.register("gaussian")
@dataclass(frozen=True)
class TruncatedGaussianWeight(_Compiled):
    """The Gaussian exp(-(q/shape)^2), shifted and scaled to vanish at q = 1 and be 1 at 0.

    Parameters
    ----------
    shape : float
        Width of the Gaussian, in units of re.

    References
    ----------
    .. [1] Oñate, E., Idelsohn, S., Zienkiewicz, O. C. & Taylor, R. L. (1996). A finite point
       method in computational mechanics. Applications to convective transport and fluid flow.
       International Journal for Numerical Methods in Engineering 39, 3839-3866.
    """

    smooth = True
    kind = compiled.GAUSSIAN

    shape: float = 0.4

    @property
    def parameter(self) -> float:
        return self.shape
