"""Pressure equations (paper eqs. 19 and 43) assembled as one sparse system.

Both are written K p = b with, on each Laplacian row i,

    K = -(dt^2 / rho) lap + alpha I,     b_i = (n*_i - n0) / n0      (see volumes.py)

``incompressible`` is alpha = 0 (eq. 19 with 37); ``alpha`` is the weakly compressible
eq. 43, alpha in 1/Pa; ``alpha_on_impact`` switches eq. 43 on only while the pressure is
high (the paper introduces alpha for the wall impact). The stepper asks each equation for
``compressibility_for(previous_pressure, scale)``: the pressure of the previous step is the
only state a switch needs, and the stepper holds it already, so strategies stay frozen.
Free-surface particles are Dirichlet, p = 0, and leave the system.
Rows the wall model adds (extrapolated wall pressures) are scaled to the size of a
Laplacian row so that iterative solvers see a balanced matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from ...compiled.sparse import anchored, pressure_matrix
from ...errors import ConfigError
from ...registry import Registry
from ..laplacian.base import Stencil


class PressureEquation(Protocol):
    """The pressure equation K p = b, K = -(dt^2 / rho) lap + alpha I.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    clip_negative : bool
        Set p = max(p, 0) after the solve (a liquid that cannot sustain tension).
    """

    name: str
    clip_negative: bool

    def compressibility_for(self, previous_pressure: np.ndarray, scale: float) -> float:
        """alpha (1/Pa) on K's diagonal this step.

        Parameters
        ----------
        previous_pressure : numpy.ndarray
            The pressure of the previous step (Pa).
        scale : float
            The scene's hydrostatic pressure scale (Pa).
        """
        ...


PRESSURE_EQUATIONS = Registry("pressure", PressureEquation)


@PRESSURE_EQUATIONS.register("incompressible")
@dataclass(frozen=True)
class Incompressible:
    """dt^2 lap p = rho (Omega* - Omega0) / Omega*  (eqs. 19, 37): alpha = 0.

    Parameters
    ----------
    clip_negative : bool
        Set p = max(p, 0) after the solve, as Koshizuka & Oka (1996) do: a liquid that
        cannot sustain tension.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    .. [2] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation
       of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
    """

    clip_negative: bool = True

    @property
    def compressibility(self) -> float:
        return 0.0

    def compressibility_for(self, previous_pressure: np.ndarray, scale: float) -> float:
        return 0.0


@PRESSURE_EQUATIONS.register("alpha", shared=("alpha",))
@dataclass(frozen=True)
class AlphaCompressible:
    """dt^2 lap p - rho alpha p = rho (Omega* - Omega0) / Omega*  (eq. 43).

    Parameters
    ----------
    alpha : float
        Compressibility (1/Pa); RunConfig.alpha unless the spec sets it.
    clip_negative : bool
        Set p = max(p, 0) after the solve.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    alpha: float = 1e-6
    clip_negative: bool = True

    def __post_init__(self) -> None:
        if self.alpha < 0:
            raise ConfigError(f"alpha must be >= 0 (1/Pa), got {self.alpha}")

    @property
    def compressibility(self) -> float:
        return self.alpha

    def compressibility_for(self, previous_pressure: np.ndarray, scale: float) -> float:
        return self.alpha


@PRESSURE_EQUATIONS.register("alpha_on_impact", shared=("alpha",))
@dataclass(frozen=True)
class AlphaOnImpact:
    """Eq. 19 until an impact, eq. 43 while it lasts.

    alpha is on in a step when the previous step's largest pressure exceeded ``threshold``
    times the scene's hydrostatic pressure scale (rho g H): a falling or spreading column
    stays near hydrostatic, so the incompressible equation holds there, and a wall impact
    turns on the compressibility that the paper added to keep the impact pressure bounded
    (Section 9, eq. 43).

    Parameters
    ----------
    alpha : float
        Compressibility (1/Pa) during an impact; RunConfig.alpha unless the spec sets it.
    threshold : float
        The impact criterion, in units of the scene's pressure scale.
    clip_negative : bool
        Set p = max(p, 0) after the solve.

    References
    ----------
    .. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    alpha: float = 1e-6
    threshold: float = 1.5
    clip_negative: bool = True

    def __post_init__(self) -> None:
        if self.alpha < 0:
            raise ConfigError(f"alpha must be >= 0 (1/Pa), got {self.alpha}")
        if not self.threshold > 0:
            raise ConfigError(
                f"alpha_on_impact threshold must be > 0 (in units of rho g H), "
                f"got {self.threshold}"
            )

    def impact(self, previous_pressure: np.ndarray, scale: float) -> bool:
        return bool(len(previous_pressure)) and previous_pressure.max() > self.threshold * scale

    def compressibility_for(self, previous_pressure: np.ndarray, scale: float) -> float:
        return self.alpha if self.impact(previous_pressure, scale) else 0.0


@dataclass
class ExtraRows:
    """Rows p_r - sum_k coef_k p_{col_k} = rhs_r that a wall model adds."""

    rows: np.ndarray
    col_row: np.ndarray
    col: np.ndarray
    coef: np.ndarray
    rhs: np.ndarray


@dataclass
class PressureSystem:
    matrix: sp.csr_matrix
    rhs: np.ndarray
    unknowns: np.ndarray
    """Particle index of each unknown."""


def assemble(
    stencil: Stencil,
    laplacian_rows: np.ndarray,
    extra: ExtraRows | None,
    source: np.ndarray,
    dt: float,
    rho: float,
    alpha: float,
    l0: float,
    zero_mean: bool = False,
) -> PressureSystem:
    """K p = b over the particles with a Laplacian row or a wall-model row.

    ``zero_mean``: there is no Dirichlet particle (a periodic flow with no free surface), so
    K is singular with the constants in its null space; the system is bordered to fix the
    constant (see :func:`with_zero_mean`)."""
    scale = dt**2 / rho
    # Wall-model rows: the same order of magnitude as a Laplacian row's diagonal,
    # 2d dt^2 / (rho l0^2).
    empty_int, empty = np.empty(0, dtype=np.int64), np.empty(0)
    has_extra = extra is not None and len(extra.rows) > 0
    indptr, indices, data, rhs, unknowns = pressure_matrix(
        stencil.row, stencil.col, stencil.offdiag, stencil.diag, laplacian_rows,
        *((extra.rows, extra.col_row, extra.col, extra.coef, extra.rhs) if has_extra
          else (empty_int, empty_int, empty_int, empty, empty)),
        source, scale, alpha, 2 * scale / l0**2,
    )
    matrix = sp.csr_matrix((data, indices, indptr), shape=(len(unknowns), len(unknowns)))
    matrix.has_sorted_indices = True  # csr_from_triplets sorts them: spare SciPy the scan
    system = PressureSystem(matrix, rhs, unknowns)
    if not zero_mean:
        system = _without_floating_islands(system, alpha)
    if stencil.row_scale is not None:
        # A weak form's rows times their test-function weights: symmetric (dt^2/rho) K + alpha M.
        weak = laplacian_rows[system.unknowns]
        weight = np.where(weak, stencil.row_scale[system.unknowns], 1.0)
        system.matrix = sp.diags(weight) @ system.matrix
        system.rhs = weight * system.rhs
    if zero_mean:
        system = with_zero_mean(system)
    return system


def with_zero_mean(system: PressureSystem) -> PressureSystem:
    """The bordered system [[K, s 1], [s e_0^T, 0]] [p; lam] = [b; 0] for a K whose null
    space is the constants (no Dirichlet particle).

    The row p_0 = 0 fixes the constant (the caller then shifts p to zero mean), and the
    multiplier lam adds one uniform source s lam that absorbs the part of b that K cannot
    reach (b's component along K's left null vector, which is not the constant vector for a
    non-symmetric collocation K). Pinning one particle without the multiplier puts that
    defect into a point source at the pin, which grows without bound in the periodic
    Taylor-Green vortex. The border row is sparse on purpose: a dense row sum_i p_i = 0
    slows the direct solve several-fold. ``s``, the mean |diagonal|, keeps the border the
    size of the rows. The solution has len(unknowns) + 1 entries, the last one lam."""
    n = len(system.rhs)
    s = float(np.abs(system.matrix.diagonal()).mean()) if n else 1.0
    column = sp.csr_matrix(np.full((n, 1), s))
    row = sp.csr_matrix(([s], ([0], [0])), shape=(1, n))
    matrix = sp.bmat([[system.matrix, column], [row, None]], format="csr")
    return PressureSystem(matrix, np.append(system.rhs, 0.0), system.unknowns)


def _without_floating_islands(system: PressureSystem, alpha: float) -> PressureSystem:
    """Drop groups of unknowns that no Dirichlet (free-surface) particle reaches.

    A blob of particles that all pass the free-surface test as interior (a splash whose
    close pairs inflate n) forms a block of K whose rows sum to alpha: singular when
    alpha = 0, and with alpha > 0 it sets p ~ b / alpha, a spurious spike of 1e5 Pa. Such a
    blob is surrounded by air, so its particles are free surface: p = 0.
    """
    if len(system.rhs) == 0:
        return system
    m = system.matrix
    keep = anchored(m.indptr, m.indices, m.data, alpha)
    if keep.all():
        return system
    index = np.flatnonzero(keep)
    return PressureSystem(
        system.matrix[index][:, index].tocsr(), system.rhs[index], system.unknowns[index]
    )
