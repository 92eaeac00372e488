"""A run folder: which files a run writes, in which order, and what makes it a result.

Layout::

    summary.json            written last: its presence marks a finished run
    timeseries.csv          one row per step
    particles.pvd           ParaView collection of the snapshots, with their times
    snapshots/particles_NNNN.vtp
    figure2.png             pressure snapshots (the seed paper's Figure 2)
    martin_moyce.png        dam break only: front and height against Martin & Moyce (1952)
    pressure.png            scenes with wall sensors: their readings beside p_max
    p1.png                  dam_break_pressure: sensor P1 against Buchner (2002)
    budgets.png             stepped scenes: volume, energy and what changed it (budgets.py)
    checkpoint.npz          while the run goes on: its state, for --resume (lagbench.checkpoint)

Every file is written atomically, and ``summary.json`` is removed first when a folder is
reused and written last, so a folder whose run was interrupted is never taken for a result.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import LagbenchError
from .atomic import TEMP_SUFFIX
from .budget_figures import budget_figure
from .figures import martin_moyce_figure, pressure_snapshots_figure, save_png
from .pressure_figures import p1_figure, sensor_columns, sensor_history_figure
from .snapshots import Snapshot, write_pvd, write_vtp
from .summary import write_summary
from .timeseries import write_timeseries

if TYPE_CHECKING:
    from ..result import RunResult

SUMMARY = "summary.json"
TIMESERIES = "timeseries.csv"
COLLECTION = "particles.pvd"
SNAPSHOT_DIR = "snapshots"
SNAPSHOT_PATTERN = "particles_*.vtp"
FIGURE2 = "figure2.png"
MARTIN_MOYCE = "martin_moyce.png"
PRESSURE = "pressure.png"
P1 = "p1.png"
BUDGETS = "budgets.png"
CHECKPOINT = "checkpoint.npz"


class OutputExistsError(LagbenchError):
    """The output folder already holds a finished run."""


class RunFolder:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.entries: list[tuple[float, str]] = []
        """(time, file relative to the folder) of the snapshots written so far."""
        # The folders this run will create, deepest first, so that remove() can undo them.
        candidates = [self.path / SNAPSHOT_DIR, self.path, *self.path.parents]
        self._new_dirs = [d for d in candidates if not d.exists()]

    @property
    def summary_path(self) -> Path:
        return self.path / SUMMARY

    def is_result(self) -> bool:
        return self.summary_path.exists()

    def check_writable(self, overwrite: bool) -> None:
        if self.path.exists() and not self.path.is_dir():
            raise OutputExistsError(f"output folder {self.path} exists and is not a folder")
        if self.is_result() and not overwrite:
            raise OutputExistsError(
                f"{self.path} already holds a finished run ({SUMMARY}); "
                "pass overwrite=True to replace it"
            )

    def clear(self) -> None:
        """Remove what an earlier run wrote here (only lagbench's own files, so an
        ``--out`` pointing at a folder with other things in it loses nothing else)."""
        # The summary goes first: from here on the folder is not a result.
        self.summary_path.unlink(missing_ok=True)
        names = (TIMESERIES, COLLECTION, FIGURE2, MARTIN_MOYCE, PRESSURE, P1, BUDGETS,
                 CHECKPOINT)
        owned = [self.path / name for name in names]
        owned += list((self.path / SNAPSHOT_DIR).glob(SNAPSHOT_PATTERN))
        for path in owned:
            path.unlink(missing_ok=True)
        self.remove_partial()
        self.entries = []

    def remove_partial(self) -> None:
        """Remove the temporary files of writes that were cut short (a killed run's)."""
        for folder in (self.path, self.path / SNAPSHOT_DIR):
            for path in folder.glob(f".*{TEMP_SUFFIX}"):
                path.unlink(missing_ok=True)

    def remove(self) -> None:
        """Undo this run: its files, and the folders it created if nothing else is in them."""
        self.clear()
        for directory in self._new_dirs:
            with contextlib.suppress(OSError):  # not empty, or already gone
                directory.rmdir()

    def write_snapshot(self, snapshot: Snapshot) -> None:
        """Write one snapshot and refresh the collection, so ParaView can follow a run that
        is still going."""
        relative = f"{SNAPSHOT_DIR}/particles_{len(self.entries):04d}.vtp"
        write_vtp(self.path / relative, snapshot)
        self.entries.append((snapshot.t, relative))
        write_pvd(self.path / COLLECTION, self.entries)

    def write(self, result: RunResult) -> dict:
        """Write every output of ``result`` not yet written; the summary last. Returns it."""
        self.path.mkdir(parents=True, exist_ok=True)
        for snapshot in result.snapshots[len(self.entries):]:
            self.write_snapshot(snapshot)
        write_timeseries(self.path / TIMESERIES, result.timeseries)
        for name, draw in _figures(result).items():
            _save_figure(self.path / name, draw)
        return write_summary(self.summary_path, result)


def _figures(result: RunResult) -> dict[str, Callable]:
    """The figures whose data this run produced, each as a function drawing it."""
    figures: dict[str, Callable] = {}
    panels = [s for s in result.snapshots if s.label != "initial"]
    if panels:
        title = (f"{result.config.scene}: pressure, {result.n_fluid} fluid and "
                 f"{result.n_solid} solid particles")
        failed_last = not result.ok and panels[-1].label == "final"
        figures[FIGURE2] = lambda: pressure_snapshots_figure(
            panels, result.config.l0, title, failed_last
        )
    series = result.timeseries
    if {"front_x", "column_height"} <= set(series.columns) and len(series) and "L" in result.info:
        figures[MARTIN_MOYCE] = lambda: martin_moyce_figure(
            series, result.info["L"], result.config.g, result.metrics
        )
    if sensor_columns(series) and len(series):
        peak = result.metrics.get("paper_peak_pa")
        figures[PRESSURE] = lambda: sensor_history_figure(
            series, f"{result.config.scene}: wall sensors and the largest particle pressure",
            (0.8, peak) if peak else None,
        )
    if result.info.get("pressure_reference") == "buchner_2002_p1" and "sensor_p1" in series:
        figures[P1] = lambda: p1_figure(series, result.info["H"], result.config.g,
                                        result.config.rho, result.metrics)
    if "energy_initial" in result.metrics and len(series):
        shown = {**result.metrics, "volume_limit": result.config.volume_limit}
        figures[BUDGETS] = lambda: budget_figure(
            series, shown, f"{result.config.scene}: budgets ({result.n_fluid} fluid particles)")
    return figures


def _save_figure(path: Path, draw: Callable) -> None:
    # A figure is a view of data already on disk; a plotting problem (say, a failed run whose
    # particles are all NaN) must not cost the run its summary.
    try:
        save_png(draw(), path)
    except Exception as exc:  # reported, and the data files stand
        warnings.warn(f"{path.name} not written: {type(exc).__name__}: {exc}", stacklevel=2)
