"""The alpha of eq. 43 from a Mach number: a fluid as compressible as the flow allows.

Eq. 43, dt^2 lap p - rho alpha p = rho (Omega* - Omega0) / Omega*, is the pressure of a
fluid with sound speed c = 1 / sqrt(rho alpha): alpha = 1e-6 1/Pa is c = 31.6 m/s in
water. That is ten times the seed dam break's free-fall speed sqrt(2 g H) = 2.4 m/s, and a
third of the elliptical drop's 100 m/s, where the same alpha has the drop's MPa pressures
squeeze it by a volume error alpha p of order 1. A weakly compressible
fluid is held to density changes of order M^2 by a sound speed c = U / M, M = 0.1, ten
times the flow's speed scale U (Monaghan 1994): here

    alpha = 1 / (rho c^2) = M^2 / (rho U^2) = M^2 / (2 P),

with P = rho U^2 / 2 the scene's pressure scale (Setup.pressure_scale: rho g H for the
tanks, U^2 = 2 g H; rho A0^2 R^2 / 2 for the drop, U = A0 R; rho U^2 / 2 for the vortex).
With M = 0.1 the seed dam break gets alpha = 1.75e-6 1/Pa (c = 24 m/s), the drop 1e-9
1/Pa (c = 1000 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from .equations import PRESSURE_EQUATIONS


@PRESSURE_EQUATIONS.register("alpha_mach")
@dataclass(frozen=True)
class AlphaFromMach:
    """Eq. 43 with alpha = mach^2 / (2 P), P the scene's pressure scale (module docstring).

    Parameters
    ----------
    mach : float
        The Mach number of the flow's speed scale, c = U / mach; 0.1 is Monaghan's.
    clip_negative : bool
        Set p = max(p, 0) after the solve.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to
       solve free surface incompressible inviscid fluid flows. Computer Methods in Applied
       Mechanics and Engineering 191, 583-593 (eq. 43).
    .. [2] Monaghan, J. J. (1994). Simulating free surface flows with SPH. Journal of
       Computational Physics 110, 399-406 (the sound speed ten times the largest flow
       speed, density changes of order M^2).
    """

    mach: float = 0.1
    clip_negative: bool = False

    def __post_init__(self) -> None:
        if not 0.0 < self.mach < 1.0:
            raise ConfigError(f"alpha_mach mach must lie strictly between 0 and 1, "
                              f"got {self.mach}")

    def compressibility_for(self, previous_pressure: np.ndarray, scale: float) -> float:
        if not scale > 0:
            raise ConfigError(f"alpha_mach needs a positive pressure scale, got {scale} Pa")
        return self.mach**2 / (2.0 * scale)
