"""Run figures of wall pressure (PNG): the sensors beside the largest particle pressure, and
sensor P1 against Buchner's (2002) experiment."""

from __future__ import annotations

import math
from collections.abc import Mapping

import pandas as pd
from matplotlib.figure import Figure

from ..data.reference import buchner_p1, converged_p1
from .figures import TITLE_Y

PAPER_MARK = "seed paper: 21,492 Pa near t = 0.8 s\n(read from a colour scale; place not given)"


def sensor_columns(series: pd.DataFrame) -> list[str]:
    return [c for c in series.columns if c.startswith("sensor_")]


def sensor_history_figure(series: pd.DataFrame, title: str,
                          paper_peak: tuple[float, float] | None = None) -> Figure:
    """Each sensor's reading (Pa) against t, the largest fluid-particle pressure thin and
    grey behind them; ``paper_peak`` (t, Pa) is drawn as a star with its caveat."""
    fig = Figure(figsize=(8, 4.2))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.12, top=0.92)
    ax.plot(series["t"], series["p_max"], color="0.7", lw=0.6, label="p_max (any particle)")
    for column in sensor_columns(series):
        ax.plot(series["t"], series[column], lw=1.0, label=column)
    if paper_peak is not None:
        ax.plot([paper_peak[0]], [paper_peak[1]], "k*", ms=13, label=PAPER_MARK)
    ax.set(xlabel="t (s)", ylabel="pressure (Pa)")
    ax.set_title(title, y=TITLE_Y)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def p1_axes(ax, label_experiment: bool = True) -> None:
    """Buchner's P1, the converged curve (TrixiParticles EDAC, H/400) and the axis labels of
    the nondimensional pressure figure."""
    ref, converged = buchner_p1(), converged_p1()
    ax.plot(ref["t_nd"], ref["p_nd"], "o", ms=3, mfc="none", color="black",
            label="Buchner (2002), P1" if label_experiment else None)
    ax.plot(converged["t_nd"], converged["p_nd"], color="0.45", lw=1.0, ls="--",
            label="TrixiParticles EDAC, H/400" if label_experiment else None)
    ax.set(xlabel="t √(g/H)", ylabel="p / (ρ g H)", xlim=(0, 7.5))
    ax.grid(alpha=0.3)


def p1_figure(series: pd.DataFrame, H: float, g: float, rho: float,
              metrics: Mapping[str, float | None]) -> Figure:
    """Sensor P1 against the experiment, nondimensional, with the mean absolute difference."""
    fig = Figure(figsize=(9, 4.2))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.12, top=0.92)
    mad = metrics.get("p1_mad_2_7")
    text = f"mean |difference| over [2, 7] = {mad:.3f}" if mad is not None and math.isfinite(
        mad) else "the run does not cover [2, 7]"
    ax.plot(series["t"] * math.sqrt(g / H), series["sensor_p1"] / (rho * g * H), lw=1.0,
            color="tab:blue", label=f"lagbench ({text})")
    p1_axes(ax)
    ax.legend(fontsize=8)
    ax.set_title(f"Dam break, H = {H:g} m: wall pressure at P1 against Buchner (2002)",
                 y=TITLE_Y)
    return fig
