"""Rescoring: the metrics of finished runs computed again from what they wrote, with the
scene's metrics as this version of lagbench defines them, without running anything.

A scene's metrics read two things a run folder keeps: its time series (timeseries.csv) and
the particles at the end of the run (the last snapshot of particles.pvd, written at t_end or
at the step that failed). The configuration is rebuilt from the summary's parameters and
must resolve to every value the summary states (a parameter this version adds, at its
default, is no difference), or the folder is refused: a summary whose scene or strategies
this version no longer knows, or resolves otherwise, cannot be rescored honestly. Only
``metrics`` and ``metrics_error`` of summary.json change (written atomically, with
``rescored_with`` giving this version); the time series, the snapshots and the figures stay
as the run wrote them.

``lagbench rescore DIR`` takes a run folder or a study folder (then every finished case in
it); ``lagbench report DIR`` then rebuilds a study's results.csv and reports from the new
summaries.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config import build_config
from ..errors import LagbenchError
from ..output.atomic import atomic_write_text
from ..output.folder import COLLECTION, SUMMARY, TIMESERIES
from ..output.snapshots import read_collection
from ..output.summary import json_safe, versions, warnings_of
from ..output.timeseries import read_timeseries
from ..particles import FLUID, ParticleSet
from ..scenes import SCENES
from ..simulation import run_metrics


class RescoreError(LagbenchError):
    """A folder that cannot be rescored: what is missing or inconsistent in it."""


def run_folders(path: Path) -> list[Path]:
    """The finished run folders at ``path``: itself, or the cases and peer results of a
    study folder."""
    path = Path(path)
    if (path / SUMMARY).is_file():
        return [path]
    found = sorted(p.parent for p in path.glob(f"cases/*/{SUMMARY}"))
    found += sorted(p.parent for p in path.glob(f"peers/*/{SUMMARY}"))
    if not found:
        raise RescoreError(f"{path} holds no finished run ({SUMMARY}) and no study cases "
                           f"(cases/*/{SUMMARY}); give a run folder or a study folder")
    return found


def rebuild_config(summary: dict[str, Any], folder: Path):
    """The run's configuration from its summary's parameters, checked to resolve back to
    them (values a scene derives from its own parameters are left for it to derive)."""
    parameters = dict(summary.get("parameters") or {})
    scene = parameters.pop("scene", None)
    if scene not in SCENES.names():
        raise RescoreError(f"{folder}: summary names scene {scene!r}, which this version does "
                           f"not have; scenes: {', '.join(SCENES.names())}")
    scene_params = parameters.pop("scene_params", {})
    scene_obj = SCENES.resolve((scene, scene_params))
    derived = scene_obj.run_values() if hasattr(scene_obj, "run_values") else {}
    overrides = {k: v for k, v in parameters.items() if k not in derived}
    # A scene parameter named like a run parameter (the drop's radius) cannot be set by
    # name; it is at its default, or the check below says the configuration differs.
    scene_only = {k: v for k, v in scene_params.items() if k not in parameters}
    try:
        config = build_config(scene, {**overrides, **scene_only}, check_support=False)
    except LagbenchError as exc:
        raise RescoreError(f"{folder}: its parameters no longer resolve: {exc}") from exc
    if not _states(json_safe(config.as_dict()), json_safe(summary["parameters"])):
        raise RescoreError(f"{folder}: its parameters resolve to another configuration in this "
                           "version (a default or a strategy changed); run it again instead")
    return config


def _states(rebuilt: Any, written: Any) -> bool:
    """Whether ``rebuilt`` has every value ``written`` states, nested: a parameter that this
    version adds to a strategy (at its default) is no difference, a changed one is."""
    if isinstance(written, dict):
        return isinstance(rebuilt, dict) and all(
            key in rebuilt and _states(rebuilt[key], value) for key, value in written.items())
    return rebuilt == written


def final_particles(folder: Path, summary: dict[str, Any]) -> ParticleSet:
    """The particles of the run's last snapshot, which must be the state its metrics saw:
    at the t_end asked for (interpolated there) when the run got to it, else at the last
    step it reached."""
    try:
        last = read_collection(folder / COLLECTION)[-1]
    except (OSError, IndexError, KeyError, ValueError) as exc:
        raise RescoreError(f"{folder}: cannot read its final snapshot: {exc}") from exc
    asked, reached = float(summary["parameters"]["t_end"]), float(summary["t_end"])
    final = asked if reached >= asked else reached
    if not np.isclose(last.t, final, rtol=1e-9, atol=1e-12):
        raise RescoreError(f"{folder}: the last snapshot is at t = {last.t:.6g} s, the run's "
                           f"final state at {final:.6g} s; the final state is not on disk")
    kind = np.asarray(last.kind)
    return ParticleSet(position=last.position, velocity=last.velocity, kind=kind,
                       layer=np.where(kind == FLUID, -1, 0), pressure=last.pressure)


def read_summary(folder: Path) -> dict[str, Any]:
    try:
        return json.loads((folder / SUMMARY).read_text())
    except (OSError, ValueError) as exc:
        raise RescoreError(f"{folder}: cannot read its {SUMMARY}: {exc}") from exc


def rescored_external(folder: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """Another code's result (lagbench.peers.score) scored again from the files it keeps:
    the time series it was scored from and, where given, its particles."""
    from ..peers.score import PARTICLES, external_of, score_config

    # Its name stands where a method would; the scene's own parameters resolve as a run's.
    parameters = {k: v for k, v in summary["parameters"].items() if k != "method"}
    config = rebuild_config({**summary, "parameters": parameters}, folder)
    particles = folder / PARTICLES
    try:
        new = score_config(config, folder / TIMESERIES, external_of(summary),
                           particles if particles.is_file() else None)
    except LagbenchError as exc:
        raise RescoreError(f"{folder}: {exc}") from None
    # The files it was scored from are the input's, by their hashes then.
    new["external"]["files"] = summary["external"].get("files", {})
    return {**new, "rescored_with": versions()}


def rescored(folder: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """``summary`` with its metrics recomputed from the folder's files (nothing written)."""
    if "external" in summary:
        return rescored_external(folder, summary)
    try:
        series = read_timeseries(folder / TIMESERIES)
    except (OSError, ValueError) as exc:
        raise RescoreError(f"{folder}: cannot read its {TIMESERIES}: {exc}") from exc
    config = rebuild_config(summary, folder)
    setup = config.scene_object().build(config)
    particles = final_particles(folder, summary)
    metrics, error = run_metrics(config, setup, series, particles, summary["status"])
    return {**summary, "metrics": metrics, "metrics_error": error,
            "warnings": warnings_of(metrics), "rescored_with": versions()}


def rescore(path: Path) -> tuple[list[Path], list[Path]]:
    """Rescore every finished run at ``path``: (rescored, skipped) folders. A run with no
    time step (refused, or a static solve such as poisson_mms) has no time series to score
    and is skipped. Every folder's new metrics are computed before any summary is written,
    so one that cannot be rescored leaves all of them as they were."""
    new, skipped = {}, []
    for folder in run_folders(path):
        summary = read_summary(folder)
        if summary.get("steps"):
            new[folder] = rescored(folder, summary)
        else:
            skipped.append(folder)
    for folder, summary in new.items():
        atomic_write_text(folder / SUMMARY,
                          json.dumps(json_safe(summary), indent=2, allow_nan=False) + "\n")
    return list(new), skipped
