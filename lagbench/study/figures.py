"""The study report's figures, each drawn from the results table and the case folders.

Every function returns ``[(caption, Figure), ...]``, empty when the study has no data for
it, so the report shows only sections with something in them. A *series* is the cases of
one sweep group that differ only in ``l0`` (and the repeat seed, averaged over): its
``label`` is the values its sweep chose other than those.
"""

from __future__ import annotations

import math
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..data.reference import martin_moyce
from ..output.figures import pressure_snapshots_figure
from ..output.folder import COLLECTION, TIMESERIES
from ..output.pressure_figures import PAPER_MARK, sensor_columns
from ..output.snapshots import read_collection
from .answers import CONVERGED_ERRORS

PAPER_PEAK_PA = 21492.0
PAPER_PEAK_T = 0.8
"""The seed paper's pressure peak (Section 9): 21,492 Pa near t = 0.8 s."""
MAX_PANELS = 4
WRAP = 30
LABELLED = 16
STATUS_COLOURS = {"ok": "tab:green", "error": "black", "not_run": "0.8"}
FAILURE_PALETTE = ("tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink",
                   "tab:olive", "tab:cyan", "tab:blue")


def error_metrics(rows: pd.DataFrame, metrics: list[str]) -> list[str]:
    """Metric columns that are errors (by name) with at least one positive finite value."""
    out = []
    for name in metrics:
        if "error" not in name and name not in CONVERGED_ERRORS:
            continue
        values = errors_of(rows, name)
        if ((values > 0) & np.isfinite(values)).any():
            out.append(name)
    return out


def fitted_order(l0: np.ndarray, error: np.ndarray) -> float:
    """Least-squares slope of log error against log l0."""
    good = np.isfinite(error) & (error > 0)
    if np.unique(l0[good]).size < 2:
        return float("nan")
    return float(np.polyfit(np.log(l0[good]), np.log(error[good]), 1)[0])


def _panels(n: int, title: str, width: float = 5.0, ncols: int = 2) -> tuple[Figure, list]:
    """``n`` axes, ``ncols`` a row (a legend below adds its own height)."""
    ncols = min(n, ncols)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(width * ncols, 3.6 * nrows + 0.9),
                 layout="constrained")
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.remove()
    fig.suptitle(title)
    return fig, axes[:n]


def _finish(ax, xlabel: str, ylabel: str, legend_size: float | None) -> None:
    """Labels and grid; a legend in the axes unless ``legend_size`` is None."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if legend_size is not None:
        ax.legend(fontsize=legend_size)


def _in_group(table: pd.DataFrame, group: str, full: bool = False) -> pd.DataFrame:
    """The group's rows, each ``label`` the one it has in this group: its series, or with
    ``full`` everything the group varied (l0 and seed included)."""
    rows = table[table["groups"].str.split(";").apply(lambda gs: group in gs)]
    column = "group_points" if full else "group_labels"
    # A sweep of several factors at once has long labels: wrapped, a legend stays readable.
    rows = rows.assign(label=[textwrap.fill(labels[group], 48, break_long_words=False)
                              for labels in rows[column]],
                       rank=[ranks.get(group, 0) for ranks in rows["group_ranks"]])
    return rows.sort_values("rank", kind="stable")


def errors_of(rows: pd.DataFrame, name: str) -> pd.Series:
    """An error metric as positive numbers: a signed relative error is drawn by size."""
    return pd.to_numeric(rows[name], errors="coerce").abs()


def groups_of(table: pd.DataFrame) -> list[str]:
    seen: list[str] = []
    for groups in table["groups"]:
        seen.extend(g for g in groups.split(";") if g not in seen)
    return seen


def convergence_series(table: pd.DataFrame, metrics: list[str]) -> list:
    """``[(scene, group, [series, ...], error metrics)]``: every sweep's series over at
    least three spacings, the series the convergence figures and the orders table show."""
    found = []
    ok = table[table["reason"] == "ok"]
    for scene in ok["scene"].unique():
        for group in groups_of(ok[ok["scene"] == scene]):
            rows = _in_group(ok[ok["scene"] == scene], group)
            series = [s for _, s in rows.groupby("label", sort=False)
                      if s["l0"].nunique() >= 3]
            names = error_metrics(pd.concat(series), metrics) if series else []
            if names:
                found.append((scene, group, series, names))
    return found


def _legend_below(fig: Figure, ax, columns: int = 3) -> None:
    """One legend for the figure, under its panels; the figure grows by the legend's
    height, so the axes keep their size however many entries it has."""
    handles, labels = ax.get_legend_handles_labels()
    if not labels:
        return
    ncols = max(1, min(columns, len(labels)))
    fig.legend(handles, labels, loc="outside lower center", fontsize=7, ncols=ncols)
    rows = math.ceil(len(labels) / ncols)
    lines = max(label.count("\n") + 1 for label in labels)
    width, height = fig.get_size_inches()
    fig.set_size_inches(width, height + 0.15 * rows * lines + 0.15)


def convergence_figures(table: pd.DataFrame, metrics: list[str]) -> list:
    """Error against l0 per series, with the fitted order in the legend."""
    figures = []
    for scene, group, series, names in convergence_series(table, metrics):
        names = names[:MAX_PANELS]
        fig, axes = _panels(len(names), f"{scene}, sweep {group!r}: error against l0",
                            width=5.5)
        for ax, name in zip(axes, names, strict=True):
            for k, s in enumerate(series):
                mean = s.assign(e=errors_of(s, name)).groupby("l0")["e"].mean()
                order = fitted_order(mean.index.to_numpy(float), mean.to_numpy(float))
                ax.loglog(mean.index, mean.values, f"{'osD^v'[k // 10 % 5]}-C{k % 10}",
                          label=s["label"].iloc[0].replace("\n", " "))
                ax.annotate(f"{order:.2f}", (mean.index[0], mean.values[0]), fontsize=6,
                            xytext=(3, 0), textcoords="offset points", color=f"C{k % 10}")
            ax.xaxis.set_minor_formatter(NullFormatter())
            _finish(ax, "l0 (m)", name, None)
        _legend_below(fig, axes[0])
        repeats = series[0]["seed"].nunique() if "seed" in series[0] else 1
        figures.append((
            f"{scene}, sweep {group!r}: each error metric against the particle spacing l0, "
            f"one line per series ({len(series)}), one point per spacing"
            + (f" (the mean over {repeats} seeds)" if repeats > 1 else "")
            + "; the number at the finest spacing is the series' observed order, the "
            "least-squares slope of log error against log l0 (the orders table gives its "
            "confidence interval).", fig))
    return figures


def work_precision_figures(table: pd.DataFrame, metrics: list[str]) -> list:
    """Error against run time: what accuracy each choice buys per second. A series over l0
    is one coloured line; every other case one point (drawn once, however many sweeps share
    it)."""
    figures = []
    ok = table[(table["reason"] == "ok") & np.isfinite(pd.to_numeric(
        table["wall_time_s"], errors="coerce"))]
    for scene in ok["scene"].unique():
        rows = ok[ok["scene"] == scene]
        names = error_metrics(rows, metrics)[:MAX_PANELS]
        if not names:
            continue
        groups = groups_of(rows)
        fig, axes = _panels(len(names), f"{scene}: error against run time", width=5.5)
        for ax, name in zip(axes, names, strict=True):
            drawn: set[str] = set()
            style = (f"{'osD^v<>ph*'[k // 10 % 10]}-C{k % 10}" for k in range(10**6))
            for group in groups:
                for label, s in _in_group(rows, group).groupby("label", sort=False):
                    if s["l0"].nunique() > 1:
                        # Repeats (seeds) at one l0 are one point: their mean.
                        mean = s.assign(e=errors_of(s, name)).groupby("l0")[
                            ["wall_time_s", "e"]].mean().sort_values("wall_time_s")
                        ax.plot(mean["wall_time_s"], mean["e"], next(style),
                                label=f"{group}: {label}" if len(groups) > 1 else label)
                        drawn.update(s["case"])
            for _, row in rows[~rows["case"].isin(drawn)].iterrows():
                ax.plot([row["wall_time_s"]], [abs(float(row[name]))], next(style),
                        label=textwrap.fill(next(iter(row["group_points"].values())), 48,
                                          break_long_words=False))
            # Log axes where the values span a decade or more; a narrower log axis only
            # labels crowded minor ticks.
            for values, scale in ((rows["wall_time_s"], ax.set_xscale),
                                  (errors_of(rows, name), ax.set_yscale)):
                values = pd.to_numeric(values, errors="coerce")
                values = values[values > 0]
                if len(values) and values.max() >= 10 * values.min():
                    scale("log")
            for axis in (ax.xaxis, ax.yaxis):
                if axis.get_scale() == "log":
                    # 1, 2, 5 per decade, written plainly: a run of a decade or two has
                    # labels at all.
                    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
                    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                axis.set_minor_formatter(NullFormatter())
            _finish(ax, "wall time (s)", name, None)
        _legend_below(fig, axes[0])
        figures.append((f"{scene}: each finished case's error against its wall time (the "
                        "whole run, on one worker); a line joins a series over l0 (the mean "
                        "over seeds at each), a point is any other case. Lower left is "
                        "better.", fig))
    return figures


def _series(study_dir: Path, row) -> pd.DataFrame | None:
    try:
        return pd.read_csv(Path(study_dir) / row["folder"] / TIMESERIES)
    except (OSError, pd.errors.EmptyDataError):
        return None


PRESSURE_WINDOW = 0.01
"""Seconds per sample of a drawn pressure history: the largest per-step value in each."""


def windowed_peak(t: np.ndarray, p: np.ndarray, window: float = PRESSURE_WINDOW):
    """The largest ``p`` in each ``window`` of ``t``: a pressure history without the
    step-to-step noise of one solve, keeping its peaks. Returns window centres, peaks."""
    if not len(t):
        return t, p
    index = np.floor(t / window).astype(int)
    bins, start = np.unique(index, return_index=True)
    return (bins + 0.5) * window, np.maximum.reduceat(p, start)


def _front_range(loaded, ref, g: float) -> float:
    """T up to which the surge-front panel is drawn: until the last series reaches 98 %
    of its largest front (the far wall), or the reference data ends, whichever is later.
    After that every front is a flat line at the wall."""
    reach = [ref["front"]["T"].max()]
    for row, s in loaded:
        L = float(row.get("column_width") or 0.146)
        front = s["front_x"].to_numpy()
        if len(front) and np.isfinite(front).any():
            arrived = np.flatnonzero(front >= 0.98 * np.nanmax(front))[0]
            reach.append(s["t"].iloc[arrived] * math.sqrt(2 * g / L))
    return 1.08 * max(reach)


def dam_break_figures(table: pd.DataFrame, study_dir: Path, g: float = 9.81) -> list:
    """Front and height against Martin & Moyce, and the pressure history, per sweep group."""
    figures = []
    dam = table[(table["scene"] == "dam_break") & (table["reason"] != "not_run")
                & (table["reason"] != "error")]
    ref = martin_moyce()
    for group in groups_of(dam):
        rows = _in_group(dam, group, full=True)
        loaded = [(row, _series(study_dir, row)) for _, row in rows.iterrows()]
        loaded = [(row, s) for row, s in loaded if s is not None and len(s)]
        if not loaded:
            continue
        fig = Figure(figsize=(11, 4.6), layout="constrained")
        front_ax, height_ax = fig.subplots(1, 2)
        hist = Figure(figsize=(11, 4.4), layout="constrained")
        p_ax = hist.subplots()
        ok_peak, reached = 0.0, 0.0
        for row, s in loaded:
            L = float(row.get("column_width") or 0.146)
            t = s["t"].to_numpy()
            front = row.get("front_error_mean_rel")
            label = row["label"] + ("" if row["reason"] == "ok" else " (failed)")
            if front is not None and np.isfinite(front):
                label += f", front {100 * front:.1f} %"
            height, window = row.get("height_error_mean_rel"), row.get("height_error_tau_le_2_5")
            if height is not None and np.isfinite(height):  # the full range first
                label += f", height {100 * height:.1f} % (τ ≤ 2.5: {100 * window:.1f} %)"
            front_ax.plot(t * math.sqrt(2 * g / L), s["front_x"] / L, label=label)
            height_ax.plot(t * math.sqrt(g / L), s["column_height"] / (2 * L), label=label)
            # Another code's results may carry no p_max (lagbench.peers.score).
            p_max = s["p_max"].to_numpy() if "p_max" in s else np.full(len(t), np.nan)
            centres, peaks = windowed_peak(t, p_max)
            line, = p_ax.step(centres, peaks, where="mid", lw=0.6, alpha=0.5,
                              label=f"{label}: p_max")
            for k, column in enumerate(sensor_columns(s)):  # the wall sensors, beside p_max
                sensor_centres, sensor_peaks = windowed_peak(t, s[column].to_numpy())
                p_ax.step(sensor_centres, sensor_peaks, where="mid", lw=1.0,
                          color=line.get_color(), ls="-" if k == 0 else "--",
                          label=f"{row['label']}: {column}")
            if row["reason"] == "ok" and np.isfinite(peaks).any():
                ok_peak = max(ok_peak, float(np.nanmax(peaks)))
            reached = max(reached, float(t[-1]) if len(t) else 0.0)
        for ax, table_ref, (x, y) in ((front_ax, ref["front"], ("T", "Z")),
                                      (height_ax, ref["height"], ("tau", "H"))):
            ax.plot(table_ref[x], table_ref[y], "o", mfc="none", color="black",
                    label="Martin & Moyce (1952)")
            ax.grid(alpha=0.3)
        front_ax.set_xlim(0.0, _front_range(loaded, ref, g))
        front_ax.set(xlabel=r"$T = t\sqrt{2g/L}$", ylabel=r"$Z = x/L$", title="Surge front")
        height_ax.set(xlabel=r"$\tau = t\sqrt{g/L}$", ylabel=r"$H = h/(2L)$",
                      title="Residual column height")
        _legend_below(fig, front_ax)
        fig.suptitle(f"Dam break, sweep {group!r}, against Martin & Moyce (1952)")
        if reached >= 0.9 * PAPER_PEAK_T:  # runs cut before the peak do not draw its time
            p_ax.plot([PAPER_PEAK_T], [PAPER_PEAK_PA], "k*", ms=14, label=PAPER_MARK)
        p_ax.axhline(PAPER_PEAK_PA, color="black", ls=":", lw=0.8,
                     label="paper's peak, 21,492 Pa")
        clipped = ok_peak > 0 and any(
            row["reason"] != "ok" and "p_max" in s
            and s["p_max"].max() > 1.3 * max(ok_peak, PAPER_PEAK_PA)
            for row, s in loaded)
        if clipped:
            # A blow-up would flatten every other history: the axis ends above the cases
            # that ran, and the failed ones leave it.
            p_ax.set_ylim(0.0, 1.15 * max(ok_peak, PAPER_PEAK_PA))
        p_ax.set(xlabel="t (s)", ylabel="pressure (Pa)",
                 title=f"Pressure history, sweep {group!r}")
        p_ax.grid(alpha=0.3)
        _legend_below(hist, p_ax)
        figures.append((
            f"Dam break, sweep {group!r}: surge front Z = x/L against T = t sqrt(2g/L) and "
            "residual column height H = h/(2L) against tau = t sqrt(g/L), every time step "
            "of each case, against the measurements of Martin & Moyce (1952, n² = 2); the "
            "front is drawn until every case has reached the far wall. The legend gives "
            "each case's mean relative front error.", fig))
        figures.append((
            f"Dam break, sweep {group!r}: the wall sensors (solid s1, dashed s3) and, faint, "
            f"the largest fluid pressure, each the largest in a {1000 * PRESSURE_WINDOW:.0f} "
            "ms window (every step is in the case's timeseries.csv); the dotted line is the "
            "paper's peak, 21,492 Pa near t = 0.8 s, read from a colour scale whose location "
            "the paper does not give"
            + ("; the axis ends above the cases that ran, and failed cases that blew up "
               "leave it" if clipped else "") + ".", hist))
    return figures


def snapshot_figures(table: pd.DataFrame, study_dir: Path) -> list:
    """The paper's Figure 2 panels for the study's baseline (the first finished dam-break
    case that sets nothing but [base]; else the first) and for the finished one with the
    smallest front error, when that is another."""
    dam = table[(table["scene"] == "dam_break") & table["reason"].isin(["ok"])]
    if dam.empty:
        return []
    base = dam[dam["is_base"]]
    chosen = [base.iloc[0] if len(base) else dam.iloc[0]]
    errors = pd.to_numeric(dam.get("front_error_mean_rel"), errors="coerce")
    if errors is not None and errors.notna().any():
        best = dam.loc[errors.idxmin()]
        if best["case"] != chosen[0]["case"]:
            chosen.append(best)
    figures = []
    for row in chosen:
        try:
            snaps = read_collection(Path(study_dir) / row["folder"] / COLLECTION)
        except (OSError, ET.ParseError):
            continue
        snaps = [s for s in snaps if s.label != "initial"]
        if snaps:
            title = textwrap.fill(f"Dam break {row['label']}: pressure", 80)
            times = ", ".join(f"{snap.t:.2g}" for snap in snaps)
            figures.append((f"Particles coloured by pressure ({row['label']}), as in the "
                            f"paper's Figure 2: the snapshots the run wrote, at t = {times} s.",
                            pressure_snapshots_figure(snaps, float(row["l0"]), title)))
    return figures


def stability_figure(table: pd.DataFrame) -> list:
    """Squares coloured by how each case ended, a block per sweep group. A group of more
    than ``LABELLED`` cases wraps at ``WRAP`` squares a row and goes unlabelled (the table
    under the figure names every case that did not finish)."""
    reasons = list(dict.fromkeys(table["reason"]))
    failures = [r for r in reasons if r not in STATUS_COLOURS]
    colours = dict(STATUS_COLOURS)
    colours.update({r: FAILURE_PALETTE[k % len(FAILURE_PALETTE)]
                    for k, r in enumerate(failures)})
    groups = groups_of(table)
    blocks = [_in_group(table, g, full=True) for g in groups]
    labelled = [len(rows) <= LABELLED for rows in blocks]
    lines = [math.ceil(len(rows) / WRAP) for rows in blocks]
    columns = min(max(len(rows) for rows in blocks), WRAP)
    width = 0.8 * columns + 2.5 if all(labelled) else 0.45 * columns + 2.0
    heights = [0.45 * n + (1.1 if named else 0.5) for n, named in zip(lines, labelled,
                                                                         strict=True)]
    fig = Figure(figsize=(min(max(7.0, width), 16.0), 1.4 + sum(heights)), layout="constrained")
    axes = fig.subplots(len(groups), 1, squeeze=False,
                        gridspec_kw={"height_ratios": heights}).ravel()
    for ax, group, rows, named in zip(axes, groups, blocks, labelled, strict=True):
        k = np.arange(len(rows))
        x, y = k % WRAP, -(k // WRAP)
        ax.scatter(x, y, s=220 if named else 90, marker="s",
                   c=[colours[r] for r in rows["reason"]])
        if named:
            for xk, (_, row) in zip(x, rows.iterrows(), strict=True):
                if row["reason"] not in ("ok", "not_run", "error") and pd.notna(row["t_reached"]):
                    ax.annotate(f"{row['t_reached']:.3g} s", (xk, 0), xytext=(0, 9),
                                textcoords="offset points", ha="center", fontsize=6)
            ax.set_xticks(x, rows["label"], rotation=30, ha="right", fontsize=6)
        else:
            ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlim(-0.7, columns - 0.3)
        ax.set_ylim(y.min() - 0.6, 0.9)  # room above a square for its failure time
        ax.set_title(f"sweep {group!r}" + ("" if named else f" ({len(rows)} cases)"),
                     fontsize=9, loc="left")
    for reason in reasons:
        axes[0].scatter([], [], marker="s", c=colours[reason], label=reason)
    fig.legend(loc="outside lower center", fontsize=7, ncols=min(len(reasons), 4))
    fig.suptitle("How each case ended (failed cases: the time they reached)")
    return [("Stability map: one square per case, a block per sweep; green ran to t_end, "
             "grey was not run, black raised an error, other colours name the numerical "
             "failure, with the time the case reached above its square.", fig)]
