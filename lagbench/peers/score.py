"""``lagbench score``: another code's results scored by the scene's own metrics.

The input is a CSV in the columns of lagbench's ``timeseries.csv`` that the scene's metrics
read (its :class:`~lagbench.scenes.base.ResultsLayout`), in SI units, a row per output time;
other columns are ignored, and lines starting with ``#`` before the header are comments.
Optionally a second CSV holds the fluid particles at the end of the run (``x``, ``y``,
``p``; ``u``, ``v``), for the metrics that read them; without it those are NaN.

The scene is built from the same configuration a run would use (``--set`` as for
``lagbench run``), and its metrics function is called exactly as at the end of a run
(lagbench.simulation.scene_metrics), so a lagbench run's own ``timeseries.csv`` scores what
the run scored. A metric that cannot be computed is NaN and ``not_computed`` gives its
reason; a file from which none of the scene's headline figures can be computed is refused.

The run folder written holds ``summary.json`` (``external``: the name, version, machine and
wall time given, the input files' SHA-256; ``status`` ``ok``), ``timeseries.csv`` (the
columns read, as numbers) and ``particles.csv`` (a copy) when given. Bad input raises
:class:`ScoreError`, one line naming the file and the column or row.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..config import STRATEGY_FAMILIES, build_config
from ..errors import ConfigError
from ..output.atomic import atomic_write_text
from ..output.folder import SUMMARY, TIMESERIES, RunFolder
from ..output.summary import json_safe, machine, versions
from ..output.timeseries import write_timeseries
from ..particles import FLUID, ParticleSet
from ..scenes import SCENES
from ..scenes.base import ResultsLayout
from ..simulation import scene_metrics

PARTICLES = "particles.csv"
PARTICLE_COLUMNS = ("x", "y", "p")


class ScoreError(ConfigError):
    """Input that cannot be scored: the file, and the column or row that is wrong."""


@dataclass(frozen=True)
class External:
    """What a scored result says about the code that produced it."""

    name: str
    code_version: str = ""
    machine: str = ""
    wall_time_s: float | None = None
    """The code's own run time (s) on ``machine``; None when not given."""


def layout_of(scene: str) -> ResultsLayout:
    """The scene's results layout; refuses an unknown scene or a static one."""
    layout = getattr(SCENES.get_class(scene), "results_layout", None)
    if layout is None:
        raise ScoreError(f"scene {scene!r} has no time series to score (a static scene); "
                         f"scored scenes: {', '.join(scored_scenes())}")
    return layout


def scored_scenes() -> list[str]:
    return [n for n in SCENES.names()
            if getattr(SCENES.get_class(n), "results_layout", None) is not None]


def _read_csv(path: Path, what: str) -> tuple[pd.DataFrame, int]:
    """The table and the number of comment lines before its header."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else "not a text file"
        raise ScoreError(f"cannot read the {what} {path}: {reason}") from None
    skipped = next((k for k, line in enumerate(lines) if not line.startswith("#")), len(lines))
    try:
        table = pd.read_csv(path, skiprows=skipped, dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise ScoreError(f"{path}: the {what} is empty (no header line)") from None
    except pd.errors.ParserError as exc:
        detail = str(exc).strip().splitlines()[-1]
        raise ScoreError(f"{path}: not a CSV {what}: {detail}") from None
    table.columns = [str(c).strip() for c in table.columns]
    if table.empty:
        raise ScoreError(f"{path}: the {what} has a header and no rows")
    return table, skipped


def _numbers(table: pd.DataFrame, column: str, path: Path, first_line: int) -> np.ndarray:
    """A column as floats: an empty cell or ``nan`` is NaN, any other text is refused."""
    text = table[column].str.strip()
    values = pd.to_numeric(text.where(text != "", "nan"), errors="coerce")
    bad = values.isna() & ~text.str.lower().isin(["", "nan"])
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise ScoreError(f"{path}: row {row + 1} (line {first_line + row}), column "
                         f"{column!r}: {text.iloc[row]!r} is not a number")
    return values.to_numpy(float)


def read_series(path: Path, scene: str) -> pd.DataFrame:
    """The time series of ``path`` for ``scene``, checked: every required column present
    and numeric, t finite, >= 0 and strictly increasing."""
    path = Path(path)
    layout = layout_of(scene)
    table, skipped = _read_csv(path, "results file")
    first_line = skipped + 2  # the header's line, plus one: the first row's
    for column in layout.required:
        if column not in table.columns:
            raise ScoreError(f"{path}: no column {column!r}; {scene} reads "
                             f"{', '.join(layout.required)} (SI units)")
    read = list(layout.required) + [c for c in table.columns if c not in layout.required
                                    and _is_optional(c, layout)]
    series = pd.DataFrame({c: _numbers(table, c, path, first_line) for c in read})
    t = series["t"].to_numpy()
    for row, value in enumerate(t):
        where = f"{path}: row {row + 1} (line {first_line + row}), column 't'"
        if not math.isfinite(value):
            shown = "empty or NaN" if math.isnan(value) else value
            raise ScoreError(f"{where}: the time is {shown}")
        if value < 0:
            raise ScoreError(f"{where}: the time {value:g} s is negative")
        if row and value <= t[row - 1]:
            raise ScoreError(f"{where}: t = {value:.9g} s does not increase on the row "
                             f"before ({t[row - 1]:.9g} s)")
    return series


def _matches(column: str, key: str) -> bool:
    """Whether ``column`` is the layout's ``key`` (a name, or a prefix ending in ``*``)."""
    return column == key or (key.endswith("*") and column.startswith(key[:-1]))


def _is_optional(column: str, layout: ResultsLayout) -> bool:
    return any(_matches(column, key) for key in layout.optional)


def read_particles(path: Path, expected: int | None) -> ParticleSet:
    """The fluid particles of ``path`` (columns x, y, p; u, v optional); ``expected``: the
    number the scene starts with, when its metrics follow particles by their order."""
    path = Path(path)
    table, skipped = _read_csv(path, "particles file")
    for column in PARTICLE_COLUMNS:
        if column not in table.columns:
            raise ScoreError(f"{path}: no column {column!r}; a particles file has x, y, p "
                             "(u, v optional), one row per fluid particle")
    values = {c: _numbers(table, c, path, skipped + 2)
              for c in ("x", "y", "p", "u", "v") if c in table.columns}
    n = len(table)
    if expected is not None and n != expected:
        raise ScoreError(f"{path}: {n} particles; the scene starts with {expected} fluid "
                         "particles, and its metrics follow each by its place in that order")
    velocity = np.column_stack([values.get("u", np.zeros(n)), values.get("v", np.zeros(n))])
    return ParticleSet(position=np.column_stack([values["x"], values["y"]]), velocity=velocity,
                       kind=np.full(n, FLUID), layer=np.full(n, -1), pressure=values["p"])


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def not_computed(metrics: dict[str, Any], layout: ResultsLayout, series: pd.DataFrame,
                 particles: ParticleSet | None) -> dict[str, str]:
    """Why each NaN metric is NaN: the particles or a column it needs, or the span the
    series covers."""
    missing = {m: f"needs column {key!r}" for key, names in layout.optional.items()
               if not any(_matches(c, key) for c in series.columns) for m in names}
    end = float(series["t"].iloc[-1])
    reasons = {}
    for name, value in metrics.items():
        if not (isinstance(value, float) and math.isnan(value)):
            continue
        if name in layout.particle_metrics and particles is None:
            reasons[name] = "needs the particles at the end (a particles file)"
        else:
            reasons[name] = missing.get(name, f"not computable from this series (t from "
                                              f"{float(series['t'].iloc[0]):.4g} to {end:.4g} s)")
    return reasons


def score(scene: str, results: Path, external: External, sets: dict[str, Any] | None = None,
          particles: Path | None = None) -> dict[str, Any]:
    """The summary of ``results`` scored as ``scene`` with ``sets`` (nothing written)."""
    layout_of(scene)  # an unknown or static scene is refused before its configuration
    config = build_config(scene, dict(sets or {}), check_support=False)
    return score_config(config, results, external, particles)


def score_config(config, results: Path, external: External,
                 particles: Path | None = None) -> dict[str, Any]:
    """:func:`score` for a configuration already built (lagbench rescore's)."""
    scene = config.scene
    layout = layout_of(scene)
    setup = config.scene_object().build(config)
    series = read_series(results, scene)
    final = None
    if particles is not None:
        expected = int(setup.particles.fluid.sum()) if layout.particle_metrics else None
        final = read_particles(particles, expected)
    metrics, error = scene_metrics(setup, series, final, "external")
    if error is not None:
        raise ScoreError(f"{results}: the {scene} metrics cannot be computed from it: {error}")
    reasons = not_computed(metrics, layout, series, final)
    if layout.headline and all(name in reasons or name not in metrics
                               for name in layout.headline):
        raise ScoreError(
            f"{results}: none of {scene}'s figures ({', '.join(layout.headline)}) can be "
            f"computed from it: t covers {float(series['t'].iloc[0]):.4g} to "
            f"{float(series['t'].iloc[-1]):.4g} s ({reasons.get(layout.headline[0], '')})")
    parameters = {k: v for k, v in config.as_dict().items() if k not in STRATEGY_FAMILIES}
    # The row a study's table shows this result in: its name stands where a method would.
    parameters["method"] = external.name
    files = {"results": {"name": Path(results).name, "sha256": _sha256(results)}}
    if particles is not None:
        files["particles"] = {"name": Path(particles).name, "sha256": _sha256(particles)}
    return json_safe({
        "scene": scene, "status": "ok", "reason": None, "parameters": parameters,
        "n_fluid": None if final is None else final.n, "n_solid": None,
        "steps": len(series), "t_end": float(series["t"].iloc[-1]),
        "wall_time_s": external.wall_time_s, "metrics": metrics, "metrics_error": None,
        "stage_seconds": {}, "resumed_at": [],
        "external": {"name": external.name, "code_version": external.code_version,
                     "machine": external.machine, "wall_time_s": external.wall_time_s,
                     "files": files, "not_computed": reasons},
        "versions": versions(), "machine": machine(),
        "finished_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    })


def write_scored(out: Path, summary: dict[str, Any], results: Path,
                 particles: Path | None = None, force: bool = False) -> None:
    """Write the run folder: the input files as given, then ``summary.json``, last."""
    folder = RunFolder(out)
    if folder.is_result() and not force:
        raise ScoreError(f"{out} already holds a finished run ({SUMMARY}); use --force to "
                         "replace it, or choose another --out")
    folder.check_writable(overwrite=True)
    folder.clear()
    folder.path.mkdir(parents=True, exist_ok=True)
    write_timeseries(folder.path / TIMESERIES, read_series(results, summary["scene"]))
    if particles is not None:
        atomic_write_text(folder.path / PARTICLES, Path(particles).read_text(encoding="utf-8"))
    else:
        (folder.path / PARTICLES).unlink(missing_ok=True)
    atomic_write_text(folder.summary_path,
                      json.dumps(summary, indent=2, allow_nan=False) + "\n")


def score_into(out: Path, scene: str, results: Path, external: External,
               sets: dict[str, Any] | None = None, particles: Path | None = None,
               force: bool = False) -> dict[str, Any]:
    """:func:`score` and :func:`write_scored`; the folder is checked before any work."""
    if RunFolder(out).is_result() and not force:
        raise ScoreError(f"{out} already holds a finished run ({SUMMARY}); use --force to "
                         "replace it, or choose another --out")
    summary = score(scene, results, external, sets, particles)
    write_scored(out, summary, results, particles, force=True)
    return summary


def external_of(summary: dict[str, Any]) -> External:
    told = summary["external"]
    return External(told["name"], told.get("code_version", ""), told.get("machine", ""),
                    told.get("wall_time_s"))


def layout_table() -> str:
    """Every scored scene's layout as a Markdown table (studies/README.md shows it)."""
    lines = ["| scene | columns it needs | optional columns (what they give) | from the final "
             "particles | conventions |", "|---|---|---|---|---|"]
    for scene in scored_scenes():
        layout = layout_of(scene)
        optional = "; ".join(f"`{k}` ({', '.join(v)})" for k, v in layout.optional.items())
        lines.append(f"| `{scene}` | {', '.join(f'`{c}`' for c in layout.required)} | "
                     f"{optional or '-'} | {', '.join(layout.particle_metrics) or '-'} | "
                     f"{layout.conventions} |")
    return "\n".join(lines)
