"""What a scene hands the stepper."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..particles import ParticleSet
from ..registry import Registry


@dataclass(frozen=True)
class ResultsLayout:
    """The columns of ``timeseries.csv`` that a scene's metrics read, so that another code's
    results in the same columns are scored by the same metrics (``lagbench score``).

    Attributes
    ----------
    required : tuple of str
        Columns without which no metric can be computed (``t`` first, in seconds).
    optional : dict
        A column (or a prefix ending in ``*``) to the metrics that need it; without it those
        metrics are NaN, with the reason.
    particle_metrics : tuple of str
        Metrics computed from the particles at the end of the run: NaN from a time series
        alone.
    headline : tuple of str
        The scene's figures: a file from which none of them can be computed is refused. The
        first is its error against the converged or exact answer, the one a comparison
        with other codes draws.
    conventions : str
        What each column means: units, where x is measured from, what the front is.
    """

    required: tuple[str, ...]
    optional: dict[str, tuple[str, ...]] = field(default_factory=dict)
    particle_metrics: tuple[str, ...] = ()
    headline: tuple[str, ...] = ()
    conventions: str = ""


class Scene(Protocol):
    """A scene: its parameters (dataclass fields) and the Setup it builds.

    Attributes
    ----------
    name : str
        The registered name (set by the registry).
    run_defaults : dict
        RunConfig values the scene changes (``{}``: the paper's Section 9 values).
    results_layout : ResultsLayout or None
        The time-series columns its metrics read (None: a static scene, nothing to score).
    """

    name: str
    run_defaults: dict

    def build(self, config) -> Setup:
        """The particles and the parts of the method the scene needs, for ``config``."""
        ...


SCENES = Registry("scene", Scene)


@dataclass
class Setup:
    particles: ParticleSet
    gravity: np.ndarray
    pressure_scale: float
    """A hydrostatic pressure of the scene (Pa): the unit of the blow-up bound."""
    fluid_lower: np.ndarray
    fluid_upper: np.ndarray
    """A fluid particle outside this box has escaped through a wall..."""
    overflow_height: float = np.inf
    """...unless it is above this height: then it went over the top of a side wall, and it
    is taken out of the simulation and counted (the paper's tank is only 2L high)."""
    snapshot_times: tuple[float, ...] = ()
    box: np.ndarray | None = None
    observe: Callable[[ParticleSet, np.ndarray], dict[str, float]] | None = None
    """Per-step observables, from the particles and each one's fluid-neighbour count."""
    metrics: Callable[..., dict[str, float]] | None = None
    """Scene metrics from the time series (a pandas DataFrame) and the final particles."""
    zero_mean_pressure: bool = False
    """No free surface: no particle is a surface particle whatever the method's detection,
    and the pressure's constant is fixed explicitly, p shifted to zero mean after a
    bordered solve (pressure.with_zero_mean)."""
    solve: Callable[..., dict[str, float]] | None = None
    """A static scene's whole computation, with no time loop: ``solve(timer)`` fills
    ``particles`` (their pressure) and returns the metrics, timing its stages on the
    stepper's StageTimer. A Setup with a solve is never stepped (``Stepper.static``,
    simulation.simulate_static)."""
    info: dict = field(default_factory=dict)
