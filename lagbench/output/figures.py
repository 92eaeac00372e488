"""Run figures (PNG): the paper's Figure 2 and the Martin & Moyce (1952) comparison.

Figures are drawn on ``matplotlib.figure.Figure`` objects, never through pyplot, so they
render with the Agg canvas without changing the process's backend or keeping figures alive
(a user calling :func:`lagbench.simulation.run` from a notebook keeps their own backend).

Their margins are set in inches rather than by matplotlib's constrained layout, and their
labels are plain Unicode rather than mathtext: the layout engine measures every tick label
of every panel several times, and the first mathtext label loads its parser, which together
cost several times the drawing itself (so does placing axes titles automatically: see
TITLE_Y).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..data.reference import martin_moyce
from ..particles import FLUID
from .atomic import atomic_open
from .snapshots import Snapshot

DPI = 150
PANEL_AREA = 6.0
"""Square inches per snapshot panel; its shape follows the domain's."""
SOLID_COLOUR = "0.6"
PRESSURE_CMAP = "viridis"
TITLE_Y = 1.0
"""Axes titles just above the axes, placed so rather than by matplotlib, which would
measure every tick label to find the top of the axes' decorations."""


def save_png(fig: Figure, path: Path) -> None:
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=DPI)


def time_label(t: float, digits: int = 3) -> str:
    """``0.05`` -> ``t = 0.05 s``, ``1.0`` -> ``t = 1.0 s``, ``0.13621`` -> ``t = 0.136 s``."""
    text = f"{t:.{digits}g}"
    return f"t = {text if '.' in text or 'e' in text else text + '.0'} s"


def _extent(snapshots: Sequence[Snapshot]) -> tuple[np.ndarray, np.ndarray]:
    """The drawn box: the container if there is one, else everything.

    With walls, the box is the solid particles' (plus a band above them, where a wave
    rises along a wall): a few splash particles thrown high would otherwise shrink the tank
    to a strip. Particles beyond it are clipped.
    """
    solid = np.concatenate([s.position[s.kind != FLUID, :2] for s in snapshots])
    solid = solid[np.isfinite(solid).all(axis=1)]
    if len(solid):
        lo, hi = solid.min(axis=0), solid.max(axis=0)
        hi[1] += 0.15 * (hi[1] - lo[1])
        return lo, hi
    points = np.concatenate([s.position[:, :2] for s in snapshots])
    points = points[np.isfinite(points).all(axis=1)]
    return points.min(axis=0), points.max(axis=0)


def _grid(n: int, aspect: float, target: float = 1.4) -> int:
    """Columns of a panel grid whose overall width/height is closest to ``target``."""
    return min(range(1, n + 1), key=lambda c: abs(c * aspect / math.ceil(n / c) - target))


def _colour_limits(snapshots: Sequence[Snapshot]) -> tuple[float, float]:
    # The 1st and 99th percentiles, not the extremes: a few spiking particles (an impact,
    # the state that failed a run) would otherwise wash the whole field out to one colour.
    p = np.concatenate([s.pressure[s.kind == FLUID] for s in snapshots])
    p = p[np.isfinite(p)]
    if len(p) == 0:
        return -1.0, 1.0
    lo, hi = (float(v) for v in np.percentile(p, [1, 99]))
    return (lo - 1.0, hi + 1.0) if hi - lo < 1e-9 else (lo, hi)


def pressure_snapshots_figure(
    snapshots: Sequence[Snapshot], spacing: float, title: str, failed_last: bool = False
) -> Figure:
    """One panel per snapshot: fluid particles coloured by pressure, solid ones grey.

    ``spacing`` (l0) sizes the dots so neighbours just touch; ``failed_last`` marks the last
    panel as the state at which the run failed.
    """
    lo, hi = _extent(snapshots)
    margin = 0.02 * (hi - lo).max()
    lo, hi = lo - margin, hi + margin
    width, height = hi - lo
    aspect = width / height
    n = len(snapshots)
    ncols = _grid(n, aspect)
    nrows = math.ceil(n / ncols)
    panel_w, panel_h = math.sqrt(PANEL_AREA * aspect), math.sqrt(PANEL_AREA / aspect)
    fig_w, fig_h = ncols * panel_w + 1.2, nrows * panel_h + 0.6
    fig = Figure(figsize=(fig_w, fig_h))
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True).ravel()
    for ax in axes[n:]:
        ax.remove()
    # Inches: tick labels and axis label on the left and bottom edge only, a panel title
    # above each row, the suptitle on top, the colour bar's labels on the right.
    grid_w, grid_h = fig_w - 0.55 - 0.95, fig_h - 0.45 - 0.55
    fig.subplots_adjust(left=0.55 / fig_w, right=1 - 0.95 / fig_w, bottom=0.45 / fig_h,
                        top=1 - 0.55 / fig_h, wspace=0.08 * ncols / grid_w * panel_w,
                        hspace=0.3 * nrows / grid_h * panel_h)
    vmin, vmax = _colour_limits(snapshots)
    dot = 0.9 * spacing / width * panel_w * 72  # dot diameter in points
    mappable = None
    for k, (ax, snap) in enumerate(zip(axes, snapshots, strict=False)):
        fluid = snap.kind == FLUID
        xy = snap.position[:, :2]
        ax.scatter(*xy[~fluid].T, s=dot**2, c=SOLID_COLOUR, marker="s", linewidths=0)
        mappable = ax.scatter(
            *xy[fluid].T, s=dot**2, c=snap.pressure[fluid], cmap=PRESSURE_CMAP,
            vmin=vmin, vmax=vmax, linewidths=0,
        )
        failed = failed_last and k == n - 1
        # A failure time is not a round number; show enough of it to tell it apart.
        label = time_label(snap.t, 4) + " (failed)" if failed else time_label(snap.t)
        ax.set_title(label, fontsize=9, color="tab:red" if failed else "black", y=TITLE_Y)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        left, bottom = k % ncols == 0, k + ncols >= n
        ax.tick_params(labelsize=7, labelleft=left, labelbottom=bottom)
        if left:
            ax.set_ylabel("y (m)", fontsize=8)
        if bottom:
            ax.set_xlabel("x (m)", fontsize=8)
    fig.colorbar(mappable, ax=list(axes[:n]), label="pressure (Pa)", extend="both", shrink=0.8,
                 fraction=0.04, pad=0.02)
    fig.suptitle(title)
    return fig


def _error_label(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "mean rel. error n/a: the run ends before the data"
    return f"mean rel. error {100 * value:.1f} %"


def martin_moyce_figure(
    series: pd.DataFrame, L: float, g: float, metrics: Mapping[str, float | None]
) -> Figure:
    """Front Z = x/L against T = t sqrt(2g/L) and height H = h/(2L) against
    tau = t sqrt(g/L), the model against Martin & Moyce's n^2 = 2 column."""
    ref = martin_moyce()
    t = series["t"].to_numpy()
    fig = Figure(figsize=(10, 4.2))
    front_ax, height_ax = fig.subplots(1, 2)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.86, wspace=0.22)
    panels = (
        (front_ax, t * math.sqrt(2 * g / L), series["front_x"] / L, ref["front"], ("T", "Z"),
         "front_error_mean_rel", "T = t √(2g/L)", "Z = x/L"),
        (height_ax, t * math.sqrt(g / L), series["column_height"] / (2 * L), ref["height"],
         ("tau", "H"), "height_error_mean_rel", "τ = t √(g/L)", "H = h/(2L)"),
    )
    for ax, x, y, table, (rx, ry), metric, xlabel, ylabel in panels:
        label = f"lagbench ({_error_label(metrics.get(metric))})"
        ax.plot(x, y, "-", color="tab:blue", label=label)
        ax.plot(table[rx], table[ry], "o", mfc="none", color="black",
                label="Martin & Moyce (1952), n² = 2")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    front_ax.set_title("Surge front", y=TITLE_Y)
    height_ax.set_title("Residual column height", y=TITLE_Y)
    fig.suptitle(f"Dam break against Martin & Moyce (1952), L = {L:g} m")
    return fig
