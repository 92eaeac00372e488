"""Running one configuration: in memory (:func:`simulate`) or into a run folder (:func:`run`).

A numerical failure is a result, not an error: the run stops, its status says why
(``failed: <reason>: <detail>``), and everything computed up to that point is kept and, with
:func:`run`, written. Only a configuration that cannot be built raises (``ConfigError``),
and that happens before anything is written.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import checkpoint
from .budgets import Budget, budget_metrics
from .config import RunConfig
from .errors import ConfigError, FailureReason, SimulationFailure
from .output import RunFolder, Snapshot, records_to_frame
from .output.folder import OutputExistsError
from .output.progress import ProgressLine
from .particles import FLUID, ParticleSet
from .result import RunResult, StepRecord
from .runtime.memory import check_memory
from .scenes.base import Setup
from .stepper import STAGES, StageTimer, Stepper, run_steps

if TYPE_CHECKING:
    from .checkpoint import Checkpoints

NUMERICAL_ERRORS = (np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError)
"""Errors that mean the numbers went bad, not the code: the stepper should turn them into
SimulationFailures itself, and any that slip through are recorded as ``numerical_error``."""


def build_stepper(config: RunConfig, memory_guard: bool = True) -> Stepper:
    """The scene's particles and method parts, and a stepper for them.

    A static scene (its Setup has a ``solve``) gets a Stepper too, with ``static`` true:
    :func:`simulate` solves it once and never steps it. Raises ConfigError when the scene
    cannot be built with these parameters, and TooLarge before building particles the
    machine's memory cannot hold, unless not ``memory_guard`` (see lagbench.runtime.memory).
    """
    scene = config.scene_object()
    if memory_guard:
        check_memory(config, scene)
    return Stepper(config, scene.build(config))


def simulate(
    config: RunConfig,
    progress: bool = False,
    on_snapshot: Callable[[Snapshot], None] | None = None,
    stepper: Stepper | None = None,
    checkpoints: Checkpoints | None = None,
) -> RunResult:
    """Run ``config`` to its t_end, or to the step that fails.

    Snapshots are taken at t = 0, at the scene's snapshot times and at t_end (each
    interpolated between the steps around it, see stepper.run_steps) or, after a failure,
    of the state that failed; ``on_snapshot`` sees each as it is taken. ``progress`` draws a
    status line on stderr. ``stepper`` is one from :func:`build_stepper`, when the caller
    wanted configuration errors before committing to the run. ``checkpoints`` writes the
    run's checkpoints, and carries the checkpoint it resumes from, if any.
    """
    stepper = stepper if stepper is not None else build_stepper(config)
    if stepper.static:
        return simulate_static(config, stepper.setup, on_snapshot)
    resumed = checkpoints.resumed if checkpoints is not None else None
    records: list[StepRecord] = list(resumed.records) if resumed else []
    snapshots: list[Snapshot] = list(resumed.snapshots) if resumed else []

    def keep(snapshot: Snapshot) -> None:
        snapshots.append(snapshot)
        if on_snapshot is not None:
            on_snapshot(snapshot)

    meter = ProgressLine(config.t_end) if progress else None

    def on_step(record: StepRecord) -> None:
        records.append(record)
        if meter is not None:
            meter.update(record, len(records))

    scheduled = set(stepper.setup.snapshot_times)

    end_state: list[ParticleSet] = []

    def at_snapshot_time(t: float, particles: ParticleSet) -> None:
        if t == config.t_end:
            end_state.append(particles)  # interpolated at t_end: what the metrics see
        if t not in taken:  # a resumed run passes the snapshot times it has already
            keep(Snapshot.of(t, particles, "scheduled" if t in scheduled else "final"))

    start = time.perf_counter()
    if resumed is None:
        keep(Snapshot.of(stepper.t, stepper.ps, "initial"))
    taken = {s.t for s in snapshots}
    reason = detail = None
    try:
        run_steps(
            stepper, config.t_end, on_step=on_step, on_snapshot=at_snapshot_time,
            before_step=checkpoints and (lambda: checkpoints.due(stepper, records)),
        )
    except SimulationFailure as failure:
        reason, detail = failure.reason, failure.detail
    except NUMERICAL_ERRORS as exc:
        reason = FailureReason.NUMERICAL_ERROR
        detail = f"{type(exc).__name__}: {exc} at t = {stepper.t:.4f} s"
    finally:
        if meter is not None:
            meter.close()
    if reason is not None and stepper.t > snapshots[-1].t + 1e-12:
        keep(Snapshot.of(stepper.t, stepper.ps, "final"))  # the state that failed
    wall_time = time.perf_counter() - start + (resumed.wall_time_s if resumed else 0.0)

    timeseries = records_to_frame(records)
    status = "ok" if reason is None else f"failed: {reason}: {detail}"
    # A run that reached t_end is judged at t_end, not at the step that passed it.
    particles = end_state[-1] if reason is None and end_state else stepper.ps
    metrics, metrics_error = run_metrics(config, stepper.setup, timeseries, particles, status,
                                         stepper.budget)
    # Counts at t = 0: the size of the problem (particles that overtop a wall are removed).
    initial_kind = snapshots[0].kind
    return RunResult(
        config=config, status=status, reason=reason, detail=detail, timeseries=timeseries,
        particles=particles, snapshots=snapshots, metrics=metrics, metrics_error=metrics_error,
        stage_seconds=dict(stepper.timer.seconds), steps=len(records),
        t_reached=float(stepper.t), wall_time_s=wall_time,
        n_fluid=int(np.count_nonzero(initial_kind == FLUID)),
        n_solid=int(np.count_nonzero(initial_kind != FLUID)),
        info=dict(stepper.setup.info),
        resumed_at=checkpoints.resumed_at if checkpoints is not None else (),
    )


def simulate_static(
    config: RunConfig, setup: Setup, on_snapshot: Callable[[Snapshot], None] | None = None
) -> RunResult:
    """A static scene: its ``solve`` once, no time loop. The result has steps = 0, an empty
    time series (with its columns) and one snapshot, the solution at t = 0, labelled final."""
    start = time.perf_counter()
    reason = detail = metrics_error = None
    metrics: dict = {}
    timer = StageTimer()
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            timer.start()
            metrics = dict(setup.solve(timer))
    except SimulationFailure as failure:
        reason, detail = failure.reason, failure.detail
    except NUMERICAL_ERRORS as exc:
        reason, detail = FailureReason.NUMERICAL_ERROR, f"{type(exc).__name__}: {exc}"
    if reason is not None:
        metrics_error = "the static solve failed"
    wall_time = time.perf_counter() - start
    snapshot = Snapshot.of(0.0, setup.particles, "final")
    if on_snapshot is not None:
        on_snapshot(snapshot)
    kind = setup.particles.kind
    return RunResult(
        config=config, status="ok" if reason is None else f"failed: {reason}: {detail}",
        reason=reason, detail=detail, timeseries=records_to_frame([]),
        particles=setup.particles, snapshots=[snapshot], metrics=metrics,
        metrics_error=metrics_error, stage_seconds=dict(timer.seconds), steps=0,
        t_reached=0.0, wall_time_s=wall_time,
        n_fluid=int(np.count_nonzero(kind == FLUID)),
        n_solid=int(np.count_nonzero(kind != FLUID)), info=dict(setup.info),
    )


def refused(config: RunConfig, error: ConfigError) -> RunResult:
    """The result of a configuration the method cannot carry (UnsupportedConfiguration):
    failed before its first step, reason ``unsupported``, nothing computed."""
    detail = str(error)
    return RunResult(
        config=config, status=f"failed: {FailureReason.UNSUPPORTED}: {detail}",
        reason=FailureReason.UNSUPPORTED,
        detail=detail, timeseries=records_to_frame([]), particles=None, snapshots=[],
        metrics={}, metrics_error="not run: unsupported configuration",
        stage_seconds=dict.fromkeys(STAGES, 0.0), steps=0, t_reached=0.0, wall_time_s=0.0,
        n_fluid=0, n_solid=0,
    )


def scene_metrics(
    setup: Setup, series: pd.DataFrame, particles: ParticleSet, status: str
) -> tuple[dict, str | None]:
    """The scene's metrics, and why there are none when they cannot be computed.

    A metric the data cannot support is NaN (written as null); a run that failed before
    its first step has no metrics at all, and ``metrics_error`` says so.
    """
    if setup.metrics is None:
        return {}, None
    if series.empty:
        return {}, "no step completed"
    # Metrics of a short or failed run average empty windows and the like; the NaN they give
    # is the answer, and the RuntimeWarnings would only be noise on the terminal.
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            return dict(setup.metrics(series, particles)), None
        except Exception as exc:  # the run's data must still be written
            error = f"{type(exc).__name__}: {exc}"
    if status == "ok":
        # A run that finished should have metrics: this is a bug in the scene's metrics.
        warnings.warn(f"scene metrics failed: {error}", stacklevel=2)
    return {}, error


def run_metrics(
    config: RunConfig, setup: Setup, series: pd.DataFrame, particles: ParticleSet, status: str,
    budget: Budget | None = None,
) -> tuple[dict, str | None]:
    """The scene's metrics (:func:`scene_metrics`) and the budgets' (lagbench.budgets), for a
    run with a time series; ``budget``: the run's, else one made from the scene's initial
    particles (a rescore: the same reference, since the scene builds the same start)."""
    metrics, error = scene_metrics(setup, series, particles, status)
    if not series.empty and particles is not None:
        if budget is None:
            budget = Budget(setup.particles, setup.gravity, config.rho, config.l0, setup.box)
        metrics |= budget_metrics(series, budget, particles, config.volume_limit)
    return metrics, error


def run(
    config: RunConfig, out_dir: Path, progress: bool = False, overwrite: bool = False,
    resume: bool = False, memory_guard: bool = True,
) -> RunResult:
    """:func:`simulate` and write the results into ``out_dir`` (see lagbench.output.folder),
    with a checkpoint every ``config.checkpoint_every`` seconds (lagbench.checkpoint).

    Refuses (OutputExistsError) a folder that already holds a finished run unless
    ``overwrite``; configuration errors are raised before the folder is touched. ``resume``
    goes on from the folder's checkpoint, and refuses (CheckpointError) a folder without
    one or with one of another configuration or code, before anything is written.
    """
    folder = RunFolder(out_dir)
    resumed = checkpoint.load(folder.path, config) if resume else None
    folder.check_writable(overwrite)
    stepper = build_stepper(config, memory_guard)
    if resumed is not None:
        stepper.restore(resumed.state)
        folder.entries = list(resumed.entries)
        folder.remove_partial()
    else:
        folder.clear()
    checkpoints = checkpoint.Checkpoints(folder, config, resumed)
    try:
        result = simulate(config, progress, on_snapshot=folder.write_snapshot, stepper=stepper,
                          checkpoints=checkpoints)
    except ConfigError:
        # A parameter that is only checked once stepping starts: still a bad input, so leave
        # the folder as a bad input leaves it, with nothing of this run in it.
        if resumed is None:
            folder.remove()
        raise
    folder.write(result)
    checkpoints.discard()
    return result


__all__ = [
    "OutputExistsError", "RunResult", "build_stepper", "refused", "run", "run_metrics",
    "scene_metrics",
    "simulate", "simulate_static",
]
