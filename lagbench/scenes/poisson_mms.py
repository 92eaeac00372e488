"""Poisson problem with a manufactured solution: the pressure operator alone, no time loop.

    lap p = f  in the unit square,   p = p_exact  on a Dirichlet band around it,

with the smooth exact field (a trigonometric product with phases, so that no symmetry of
the lattice or of the square makes errors cancel)

    p_exact = sin(k1 x + phi1) sin(k2 y + phi2),   k1 = pi, k2 = 2 pi, phi1 = 0.3, phi2 = 0.7,
    f = lap p_exact = -(k1^2 + k2^2) p_exact.

The method of manufactured solutions (Roache 2002, "Code verification by the method of
manufactured solutions", J. Fluids Eng. 124) gives the discretisation error of the operator
alone. Particles are the nodes ((i + 1/2) l0, (j + 1/2) l0), each displaced by up to
``jitter`` l0 per axis (uniform, seeded by ``seed``). Nodes inside the square are unknowns
(kind FLUID); ``ceil(radius)`` rows of nodes outside it form the band (kind WALL: values
given, not solved), so every unknown has a complete cloud and the error measured is that of
the interior stencil, not of one-sided boundary clouds.

The Laplacian rows come from :func:`lagbench.strategies.laplacian.pressure_stencil`, the
same call the time stepper makes (kernel rows included, where the Laplacian strategy asks
for them), and the system from :func:`lagbench.strategies.pressure.equations.assemble` with
dt = rho = 1 and alpha = 0, solved by the configured solver. Metrics, over the unknowns
(relative to the exact field's size):

``error_max`` = max|p - p_exact| / max|p_exact|, ``error_l2`` = ||p - p_exact|| / ||p_exact||;
``grad_error_max``, ``grad_error_l2``: the same for the configured gradient strategy applied
to the computed p (vector 2-norm per particle); ``laplacian_error_max``, ``laplacian_error_l2``:
the consistency error of the stencil applied to p_exact, against f; ``n_kernel_rows``: rows
handed to the MPS kernel by the Laplacian strategy.

References
----------
.. [1] Roache, P. J. (2002). Code verification by the method of manufactured solutions.
   Journal of Fluids Engineering 124, 4-10.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..context import StepContext
from ..errors import ConfigError
from ..neighbors import find_neighbors
from ..particles import FLUID, WALL, ParticleSet, lattice
from ..strategies.approximation import Calibration
from ..strategies.laplacian import pressure_stencil
from ..strategies.pressure.equations import assemble
from .base import SCENES, Setup


@dataclass(frozen=True)
class TrigProduct:
    """p = sin(k1 x + phi1) sin(k2 y + phi2), with its gradient and Laplacian."""

    k1: float = np.pi
    k2: float = 2 * np.pi
    phi1: float = 0.3
    phi2: float = 0.7

    def value(self, x: np.ndarray) -> np.ndarray:
        return np.sin(self.k1 * x[:, 0] + self.phi1) * np.sin(self.k2 * x[:, 1] + self.phi2)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        a, b = self.k1 * x[:, 0] + self.phi1, self.k2 * x[:, 1] + self.phi2
        return np.stack(
            [self.k1 * np.cos(a) * np.sin(b), self.k2 * np.sin(a) * np.cos(b)], axis=1
        )

    def laplacian(self, x: np.ndarray) -> np.ndarray:
        return -(self.k1**2 + self.k2**2) * self.value(x)


def relative_errors(computed: np.ndarray, exact: np.ndarray) -> tuple[float, float]:
    """(max-norm, L2) errors relative to the exact field; rows of vectors use their 2-norm."""
    diff = np.abs(computed - exact) if computed.ndim == 1 else np.linalg.norm(computed - exact,
                                                                               axis=1)
    size = np.abs(exact) if exact.ndim == 1 else np.linalg.norm(exact, axis=1)
    return float(diff.max() / size.max()), float(np.linalg.norm(diff) / np.linalg.norm(size))


@SCENES.register("poisson_mms")
@dataclass(frozen=True)
class PoissonMMS:
    jitter: float = 0.0
    """Each particle is displaced by up to this many l0 along each axis."""
    seed: int = 0

    run_defaults = {"l0": 1 / 32, "t_end": 1e-3}
    """No time loop: t_end is unused (steps = 0 and t_end reached = 0 in summary.json)."""

    def columns(self, l0: float, radius: float) -> int:
        """Nodes along each axis: the square's and a Dirichlet band of the radius each side."""
        count = int(round(1.0 / l0))
        if abs(count * l0 - 1.0) > 1e-9 or count < 4:
            raise ConfigError(f"poisson_mms needs l0 = 1/N with N >= 4, got l0 = {l0}")
        return count + 2 * int(np.ceil(radius))

    def particle_count(self, config) -> int:
        return self.columns(config.l0, config.radius) ** 2

    def particles(self, l0: float, radius: float) -> ParticleSet:
        columns = self.columns(l0, radius)
        if not 0.0 <= self.jitter < 0.5:
            raise ConfigError(f"jitter must lie in [0, 0.5) (l0), got {self.jitter}")
        band = int(np.ceil(radius))
        nodes = lattice((columns,) * 2, l0, ((0.5 - band) * l0,) * 2)
        inside = np.all((nodes > 0.0) & (nodes < 1.0), axis=1)
        if self.jitter:
            rng = np.random.default_rng(self.seed)
            nodes = nodes + self.jitter * l0 * rng.uniform(-1.0, 1.0, size=nodes.shape)
        ps = ParticleSet.block(nodes, FLUID)
        ps.kind[~inside] = WALL
        ps.layer[~inside] = 0
        return ps

    def build(self, config) -> Setup:
        ps = self.particles(config.l0, config.radius)
        field = TrigProduct()
        setup = Setup(
            particles=ps,
            gravity=np.zeros(2),
            pressure_scale=1.0,
            fluid_lower=np.full(2, -np.inf),
            fluid_upper=np.full(2, np.inf),
            info={"n_unknowns": int(ps.count(FLUID)), "n_band": int(ps.count(WALL))},
        )
        setup.solve = lambda timer: solve_mms(config, ps, field, timer)
        return setup


def solve_mms(config, ps: ParticleSet, field: TrigProduct, timer) -> dict[str, float]:
    """Solve lap p = f for the unknowns of ``ps`` with the configured strategies; set
    ``ps.pressure`` and return the metrics (see the module docstring)."""
    l0, re = config.l0, config.radius * config.l0
    unknown = ps.kind == FLUID
    pairs = find_neighbors(ps.position, re)
    timer.lap("neighbours")
    # Rows only for the unknowns; band particles are in every cloud (they carry values).
    cloud = pairs.subset(unknown[pairs.i])
    calib = Calibration.cached(ps.dim, l0, re, config.strategy("density_weight"))
    context = StepContext(cloud, l0, calib.neighbours)
    _, stencil, kernel_rows = pressure_stencil(
        config.strategy("approximation"), config.strategy("laplacian"), context
    )
    exact = field.value(ps.position)
    f = field.laplacian(ps.position)
    known = np.where(unknown, 0.0, exact)
    # assemble writes K p = b with K = -lap (dt = rho = 1, alpha = 0); the band's known
    # values move to the right-hand side: -L_uu p_u = L_ub p_b - f.
    source = stencil.apply(known) - f
    system = assemble(stencil, unknown, None, source, 1.0, 1.0, 0.0, l0)
    if len(system.unknowns) != int(unknown.sum()):
        raise ConfigError("poisson_mms: some unknowns are not connected to the Dirichlet band")
    timer.lap("assembly")
    solution, info = config.strategy("solver").solve(system.matrix, system.rhs)
    timer.lap("solve")
    p = known.copy()
    p[system.unknowns] = solution
    ps.pressure = p
    grad = config.strategy("gradient")(context, p)
    error_max, error_l2 = relative_errors(p[unknown], exact[unknown])
    grad_max, grad_l2 = relative_errors(grad[unknown], field.gradient(ps.position[unknown]))
    lap_max, lap_l2 = relative_errors(stencil.apply(exact)[unknown], f[unknown])
    timer.lap("rest")
    return {
        "error_max": error_max,
        "error_l2": error_l2,
        "grad_error_max": grad_max,
        "grad_error_l2": grad_l2,
        "laplacian_error_max": lap_max,
        "laplacian_error_l2": lap_l2,
        "n_kernel_rows": int(np.count_nonzero(kernel_rows[unknown]))
        if kernel_rows is not None else 0,
        "solver_residual": info.residual,
    }
