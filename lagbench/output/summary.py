"""``summary.json``: everything needed to know what a run was and how it ended.

Keys:

``scene``, ``status`` (``ok`` or ``failed: <reason>: <detail>``), ``reason`` (the failure tag,
null when ok), ``parameters`` (every resolved run parameter, strategy and scene parameter),
``n_fluid``, ``n_solid``, ``steps``, ``t_end`` (the time *reached*; the requested one is
``parameters.t_end``), ``wall_time_s`` (seconds spent stepping), ``metrics`` (the scene's,
null where a value could not be computed), ``metrics_error`` (why the metrics are missing,
null normally), ``stage_seconds`` (``neighbours``, ``assembly``, ``solve``, ``rest``),
``resumed_at`` (the times t at which the run went on from a checkpoint, empty for a run
that was never interrupted), ``warnings`` (the text of every metric named ``*_warning``,
e.g. ``volume_warning``: the fluid's volume left ``volume_limit``; empty normally),
``versions``, ``machine``, ``finished_at`` (UTC, ISO 8601).

A static scene (poisson_mms: no time loop) has ``steps`` 0 and ``t_end`` 0.

The file is strict JSON: NaN and infinities are written as null.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import platform
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .atomic import atomic_write_text

if TYPE_CHECKING:
    from ..result import RunResult

VERSIONED_PACKAGES = ("numpy", "scipy", "pyamg", "pandas", "matplotlib", "lagbench")


def json_safe(value: Any) -> Any:
    """A copy of ``value`` made of JSON types only: numpy scalars and arrays become Python
    numbers and lists, non-finite floats become None, anything unknown its ``str``."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return json_safe(dataclasses.asdict(value))
    return str(value)


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in VERSIONED_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "python_implementation": platform.python_implementation(),
        "cpu_count": os.cpu_count(),
    }


def warnings_of(metrics: dict[str, Any]) -> list[str]:
    """The texts of the metrics named ``*_warning``, in their order."""
    return [str(v) for k, v in metrics.items() if k.endswith("_warning")]


def build_summary(result: RunResult) -> dict[str, Any]:
    return json_safe(
        {
            "scene": result.config.scene,
            "status": result.status,
            "reason": result.reason,
            "parameters": result.config.as_dict(),
            "n_fluid": result.n_fluid,
            "n_solid": result.n_solid,
            "steps": result.steps,
            "t_end": result.t_reached,
            "wall_time_s": result.wall_time_s,
            "metrics": result.metrics,
            "metrics_error": result.metrics_error,
            "stage_seconds": result.stage_seconds,
            "resumed_at": list(result.resumed_at),
            "warnings": warnings_of(result.metrics),
            "versions": versions(),
            "machine": machine(),
            "finished_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        }
    )


def write_summary(path: Path, result: RunResult) -> dict[str, Any]:
    summary = build_summary(result)
    # allow_nan=False: json_safe has replaced every NaN, so a NaN here is a bug, not output.
    atomic_write_text(path, json.dumps(summary, indent=2, allow_nan=False) + "\n")
    return summary
