"""What a run produces: one record per step (:class:`StepRecord`) and the whole result in
memory (:class:`RunResult`).

Below both the stepper and simulation.py, which make them, and output/, which writes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

STAGES = ("neighbours", "assembly", "solve", "rest")
"""The stages a step's wall time is split into (StageTimer, summary.json, results.csv)."""

if TYPE_CHECKING:
    import pandas as pd

    from .config import RunConfig
    from .errors import FailureReason
    from .output.snapshots import Snapshot
    from .particles import ParticleSet


@dataclass
class StepRecord:
    t: float
    dt: float
    p_max: float
    p_min: float
    u_max: float
    iterations: int
    residual: float
    n_unknowns: int
    n_surface: int
    n_fallback: int
    """Laplacian rows that did not get the approximation's full-order row (ill-conditioned
    cloud, or handed to the kernel row because the cloud is sparse or one-sided)."""
    n_removed: int = 0
    """Particles taken out so far (over the top of a side wall)."""
    n_reflected: int = 0
    """Particles the step mirrored back into the tank (``wall_reflection``)."""
    volume: float = math.nan
    """The fluid's volume (m^2 in 2-D; lagbench.budgets), every VOLUME_EVERY steps."""
    energy_kinetic: float = math.nan
    energy_potential: float = math.nan
    """The fluid's energies (J/m in 2-D) at the end of the step."""
    energy_collisions: float = math.nan
    energy_shifting: float = math.nan
    energy_clipping: float = math.nan
    energy_viscosity: float = math.nan
    """The energy the step's collisions, shifting, pressure clipping and viscosity changed
    (J/m)."""
    energy_outflow: float = 0.0
    """The energy (J/m) the particles taken out at the end of the step carried out of the
    domain (lagbench.budgets)."""
    observables: dict = field(default_factory=dict)


@dataclass
class RunResult:
    """Everything a run produced, in memory."""

    config: RunConfig
    status: str
    """``ok`` or ``failed: <reason>: <detail>``."""
    reason: FailureReason | None
    detail: str | None
    timeseries: pd.DataFrame
    particles: ParticleSet | None
    """The final state (after a failure: the state that failed the checks; None for a
    configuration refused before it was built, see :func:`refused`)."""
    snapshots: list[Snapshot]
    metrics: dict
    metrics_error: str | None
    stage_seconds: dict
    steps: int
    t_reached: float
    wall_time_s: float
    """Seconds from the first step to the last, snapshots included, scene building excluded."""
    n_fluid: int
    n_solid: int
    """Particle counts at t = 0."""
    info: dict = field(default_factory=dict)
    """The scene's Setup.info (for example the dam break's L and H)."""
    resumed_at: tuple[float, ...] = ()
    """The times t at which the run went on from a checkpoint (``--resume``)."""

    @property
    def ok(self) -> bool:
        return self.status == "ok"
