"""The study report's solution-verification section: observed order, extrapolated value
and grid convergence index (lagbench.verification.gci) per strategy and quantity, beside
the experiment.

A *series* is the cases of one scene that differ only in resolution (``l0``, or
``particles_per_height``); a series of three or more resolutions that ran gets a triplet
per quantity, from its three finest (a case that failed counts up to its failure; see
:func:`triplets`). The quantities are values, not errors, so that their
limit can be set beside the measurement:

- ``dam_break``: the front Z = x/L at two of Martin & Moyce's times (T = 1.98 and 2.83),
  the residual height H = h/2L at two (tau = 1.46 and 4.20), the mean of sensor s1 over
  0.4-0.7 s (the water piled against the right wall) and the largest sensor reading in
  0.75-0.85 s (beside the seed paper's 21,492 Pa, read from a colour scale);
- ``dam_break_pressure``: P1's arrival time, first peak, impact impulse, mean over
  t sqrt(g/H) in [3, 5] and second peak, against Buchner's (2002) experiment.

Martin & Moyce's two column sizes differ by about 4 % in the front position: that band is
drawn around their fronts as the experiment's scatter. Buchner's curve and the seed
paper's value carry no stated scatter. Beside the experiment stands the answer converged
models agree on, where one is known: the front at T = 1.98 (Z = 2.667,
lagbench.data.reference.CONVERGED_FRONT_Z) and P1's figures of TrixiParticles' EDAC at
H/400 (the ``converged_*`` metrics of dam_break_pressure).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..data.reference import CONVERGED_FRONT_T, CONVERGED_FRONT_Z, martin_moyce
from ..output.folder import TIMESERIES
from ..verification.gci import Triplet, verify_finest

RESOLUTION_KEYS = ("l0", "particles_per_height")
FRONT_SCATTER = 0.04
"""Martin & Moyce's two column sizes differ by about this fraction in Z."""
SENSOR_MEAN_WINDOW = (0.4, 0.7)
G, L = 9.81, 0.146


@dataclass(frozen=True)
class Quantity:
    name: str
    value: Callable[[pd.DataFrame, pd.Series], float]
    """From a case's time series and its results row."""
    experiment: float
    scatter: float = 0.0
    """The experiment's relative scatter (0: none stated)."""
    source: str = ""
    converged: float = math.nan
    """The answer converged models agree on (NaN: none known)."""
    converged_source: str = ""


CONVERGED_FRONT_SOURCE = "Richardson limit, kernel series"
CONVERGED_P1_SOURCE = "TrixiParticles EDAC H/400"


def _at(column: str, scale: Callable[[pd.Series], pd.Series], x: float, unit: float):
    def value(series: pd.DataFrame, row: pd.Series) -> float:
        t = scale(series["t"])
        return float(np.interp(x, t, series[column] / unit)) if t.iloc[-1] >= x else math.nan

    return value


def metric_value(row: pd.Series, name: str) -> float:
    """A results row's metric as a float (NaN where the row has none)."""
    value = pd.to_numeric(row.get(name), errors="coerce")
    return float(value) if value is not None and pd.notna(value) else math.nan


def _metric(name: str):
    return lambda series, row: metric_value(row, name)


def _sensor_mean(series: pd.DataFrame, row: pd.Series) -> float:
    low, high = SENSOR_MEAN_WINDOW
    if "sensor_s1" not in series or series["t"].iloc[-1] < high:
        return math.nan
    return float(series[(series["t"] >= low) & (series["t"] <= high)]["sensor_s1"].mean())


def _quantities() -> dict[str, list[Quantity]]:
    ref = martin_moyce()
    front, height = ref["front"], ref["height"]
    T = lambda t: t * math.sqrt(2 * G / L)  # noqa: E731
    tau = lambda t: t * math.sqrt(G / L)  # noqa: E731
    mm = "Martin & Moyce (1952)"
    dam = [Quantity(f"front Z at T = {T_:.2f}", _at("front_x", T, T_, L),
                    float(front[front["T"] == T_]["Z"].iloc[0]), FRONT_SCATTER, mm,
                    *((CONVERGED_FRONT_Z, CONVERGED_FRONT_SOURCE) if T_ == CONVERGED_FRONT_T
                      else ()))
           for T_ in (1.98, 2.83)]
    dam += [Quantity(f"height H at tau = {tau_:.2f}", _at("column_height", tau, tau_, 2 * L),
                     float(height[height["tau"] == tau_]["H"].iloc[0]), 0.0, mm)
            for tau_ in (1.46, 4.20)]
    dam += [Quantity("sensor s1 mean 0.4-0.7 s (Pa)", _sensor_mean, math.nan),
            Quantity("sensor peak 0.75-0.85 s (Pa)", _metric("sensor_peak_075_085"), 21492.0,
                     0.0, "seed paper, read from a colour scale")]
    # Buchner's figures are computed like the run's, by the scene (experiment_* metrics).
    pressure = [Quantity(f"P1 {key.replace('_', ' ')}", _metric(f"p1_{key}"), math.nan, 0.0,
                         "Buchner (2002)", math.nan, CONVERGED_P1_SOURCE)
                for key in ("arrival", "first_peak", "impact_impulse", "mean_3_5", "second_peak")]
    return {"dam_break": dam, "dam_break_pressure": pressure}


def _experiment_value(q: Quantity, table: pd.DataFrame, prefix: str = "experiment_") -> float:
    """The experiment's value (``prefix`` ``converged_``: the converged answer's), from the
    cases' own metrics where they carry it."""
    if q.name.startswith("P1 "):
        key = prefix + q.name[3:].replace(" ", "_")
        values = pd.to_numeric(table.get(key, pd.Series(dtype=float)), errors="coerce")
        return float(values.dropna().iloc[0]) if values.notna().any() else math.nan
    return q.experiment if prefix == "experiment_" else q.converged


def series_of(table: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    """(scene, label, rows) per series of finished cases, rows coarse to fine.

    A refined series (of more than one resolution) is named by the parameters in which the
    scene's refined series differ, any other by those in which all its cases differ: in a
    study of one factor at a time, the sweep over l0 is told apart by its own factor, not by
    every factor that some other sweep varies."""
    columns = list(table.columns)
    parameters = columns[columns.index("scene") + 1: columns.index("status")]
    fixed = [k for k in parameters if k not in RESOLUTION_KEYS]
    out = []
    for scene, rows in table.groupby("scene", sort=False):
        # dropna=False: a parameter the scene's cases leave unset (NaN, as another scene's
        # jitter in a scorecard) must not drop them from every series.
        groups = [group for _, group in rows.groupby(
            [rows[k].astype(str) for k in fixed] or [np.zeros(len(rows))], sort=False,
            dropna=False)]
        refined = [group for group in groups if group["l0"].nunique() > 1]
        varying = _varying(fixed, rows)
        varying_refined = _varying(fixed, pd.concat(refined)) if refined else varying
        for group in groups:
            first = group.iloc[0]
            named = varying_refined if group["l0"].nunique() > 1 else varying
            # A study of one method names its series by the method, not as the default.
            label = ", ".join(f"{k}={first[k]}" for k in named) or (
                str(first["method"]) if "method" in first and pd.notna(first["method"])
                else "default")
            out.append((scene, label, group.sort_values("l0", ascending=False)))
    return out


def _varying(parameters: list[str], rows: pd.DataFrame) -> list[str]:
    return [k for k in parameters if rows[k].astype(str).nunique() > 1]


NO_SERIES = ("not_run", "error", "unsupported")
"""Reasons of cases with no time series to read."""


def _stopped(case: pd.Series) -> str:
    """'l0 = ...: reason at t = ...' for a case that failed, '' for one that finished."""
    if case["reason"] == "ok":
        return ""
    return f"l0 = {float(case['l0']):.4g}: {case['reason']} at t = {float(case['t_reached']):.3g} s"


def triplets(table: pd.DataFrame, study_dir: Path) -> pd.DataFrame:
    """One row per (scene, series, quantity) with three or more resolutions that ran.

    A case that failed numerically counts with its time series up to the failure: a
    quantity it covers (a value at a time before it stopped, a window that ended before)
    is what the same run would have given had it gone on, and one it does not cover is
    NaN, which makes that triplet ``undefined``. The row's ``stopped`` names such cases.
    """
    quantities = _quantities()
    rows = []
    for scene, label, group in series_of(table):
        ran = group[~group["reason"].isin(NO_SERIES)]
        if scene not in quantities or ran["l0"].nunique() < 3:
            continue
        data = []
        for _, case in ran.iterrows():
            try:
                data.append((case, pd.read_csv(Path(study_dir) / case["folder"] / TIMESERIES)))
            except (OSError, pd.errors.EmptyDataError):
                continue
        finest = sorted(data, key=lambda item: float(item[0]["l0"]))[:3]
        stopped = "; ".join(filter(None, (_stopped(case) for case, _ in finest)))
        for q in quantities[scene]:
            h = [float(case["l0"]) for case, _ in data]
            phi = [q.value(series, case) for case, series in data]
            if len(set(h)) < 3:
                continue
            t: Triplet = verify_finest(h, phi)
            rows.append({
                "scene": scene, "series": label, "quantity": q.name,
                "h": t.h, "phi": t.phi, "R": t.ratio, "class": t.kind, "order": t.order,
                "extrapolated": t.extrapolated, "gci_fine_pct": 100 * t.gci_fine,
                "uncertainty": t.uncertainty, "experiment": _experiment_value(q, table),
                "experiment_scatter": q.scatter, "source": q.source,
                "converged": _experiment_value(q, table, "converged_"),
                "converged source": q.converged_source, "stopped": stopped,
            })
    return pd.DataFrame(rows)


def _shown(result: pd.DataFrame) -> pd.DataFrame:
    def fmt(values):
        return " / ".join(f"{v:.4g}" for v in values)

    if "stopped" in result and not result["stopped"].astype(bool).any():
        result = result.drop(columns=["stopped"])  # every case finished: nothing to name
    return result.assign(h=result["h"].map(fmt), phi=result["phi"].map(fmt)).rename(
        columns={"h": "l0 fine/medium/coarse", "phi": "value fine/medium/coarse",
                 "gci_fine_pct": "GCI fine (%)"}).drop(columns=["experiment_scatter"])


def values_figure(result: pd.DataFrame, scene: str) -> Figure:
    """Each quantity against l0 per series, the extrapolated value with its uncertainty at
    l0 = 0, and the experiment with its scatter."""
    rows = result[result["scene"] == scene]
    names = list(dict.fromkeys(rows["quantity"]))
    ncols = 2
    nrows = math.ceil(len(names) / ncols)
    fig = Figure(figsize=(11, 3.6 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[len(names):]:
        ax.remove()
    for ax, name in zip(axes, names, strict=False):
        for k, (_, r) in enumerate(rows[rows["quantity"] == name].iterrows()):
            colour = f"C{k % 10}"
            order = f"p = {r['order']:.2f}" if math.isfinite(r["order"]) else "no order"
            ax.plot(r["h"], r["phi"], "o-", color=colour,
                    label=f"{r['series']} ({r['class']}, {order})")
            ax.errorbar([r["h"][0]], [r["phi"][0]], yerr=[r["uncertainty"]], color=colour,
                        capsize=4, lw=2)
            if math.isfinite(r["extrapolated"]):
                ax.plot([0.0], [r["extrapolated"]], "D", color=colour, mfc="none")
        experiment, scatter, source = rows[rows["quantity"] == name].iloc[0][
            ["experiment", "experiment_scatter", "source"]]
        if math.isfinite(experiment):
            ax.axhline(experiment, color="black", lw=1.0, label=source or "experiment")
            if scatter:
                ax.axhspan(experiment * (1 - scatter), experiment * (1 + scatter),
                           color="0.85", label=f"experimental scatter ±{100 * scatter:.0f} %")
        ax.set(xlabel="l0 (m)", title=name)
        ax.set_xlim(left=-0.05 * max(max(h) for h in rows["h"]))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle(f"{scene}: solution verification (bar: GCI band or oscillation range on the "
                 "finest; diamond: extrapolated value)")
    return fig


def orders_figure(result: pd.DataFrame) -> Figure:
    """Observed order and GCI per series and quantity (bars; a divergent triplet is marked
    where its bar would be)."""
    labels = [f"{s}: {q}" for s, q in zip(result["scene"], result["quantity"], strict=True)]
    fig = Figure(figsize=(11, 0.25 * len(result) + 2.5), layout="constrained")
    order_ax, gci_ax = fig.subplots(1, 2, sharey=True)
    series = list(dict.fromkeys(result["series"]))
    y = np.arange(len(result))
    for k, name in enumerate(series):
        mine = (result["series"] == name).to_numpy()
        colour = f"C{k % 10}"
        order_ax.barh(y[mine], result["order"].fillna(0)[mine], color=colour, label=name)
        gci_ax.barh(y[mine], result["gci_fine_pct"].fillna(0)[mine], color=colour)
    for yk, kind in zip(y, result["class"], strict=True):
        if kind != "monotonic":
            order_ax.annotate(kind, (0, yk), fontsize=6, va="center")
    order_ax.set_yticks(y, labels, fontsize=6)
    order_ax.set(xlabel="observed order p", title="Observed order")
    gci_ax.set(xlabel="GCI of the finest (%)", title="Grid convergence index")
    if (result["gci_fine_pct"].fillna(0) > 0).any():
        gci_ax.set_xscale("log")  # a log axis with nothing positive on it has no range
    for ax in (order_ax, gci_ax):
        ax.grid(alpha=0.3, axis="x")
    order_ax.legend(fontsize=7)
    return fig


def verdicts(result: pd.DataFrame) -> str:
    """One sentence per series: does it converge, and to what, against the experiment."""
    sentences = []
    for (scene, name), rows in result.groupby(["scene", "series"], sort=False):
        counts = rows["class"].value_counts()
        told = ", ".join(f"{n} {kind}" for kind, n in counts.items())
        compared = rows[np.isfinite(rows["experiment"].astype(float))]
        lead = compared.iloc[0] if len(compared) else rows.iloc[0]
        if math.isfinite(lead["extrapolated"]):
            target = (f"{lead['quantity']} tends to {lead['extrapolated']:.4g} "
                      f"(GCI {lead['gci_fine_pct']:.2g} % on the finest)")
        else:
            target = (f"{lead['quantity']} has no limit from these grids (finest "
                      f"{lead['phi'][0]:.4g}, spread ±{lead['uncertainty']:.2g})")
        value = lead["extrapolated"] if math.isfinite(lead["extrapolated"]) else lead["phi"][0]
        if math.isfinite(lead.get("converged", math.nan)):
            target += (f", {100 * (value / lead['converged'] - 1):+.1f} % from the converged "
                       f"{lead['converged']:.4g} ({lead['converged source']})")
        if math.isfinite(lead["experiment"]):
            target += (f", {100 * (value / lead['experiment'] - 1):+.1f} % from the "
                       f"experiment's {lead['experiment']:.4g}")
            if lead["experiment_scatter"]:
                target += f" (scatter ±{100 * lead['experiment_scatter']:.0f} %)"
        stopped = rows["stopped"].iloc[0] if "stopped" in rows else ""
        if stopped:
            target += f"; with a case that failed ({stopped}), read up to its failure"
        sentences.append(f"{scene}, {name}: of {len(rows)} quantities {told}; {target}.")
    return "\n".join(sentences)


def refinement_section(table: pd.DataFrame, study_dir: Path) -> dict | None:
    """The report section (title, text, figures, tables), or None without a series of
    three resolutions."""
    result = triplets(table, study_dir)
    if result.empty:
        return None
    figures = [(f"{scene}: each quantity against l0 with its uncertainty and the experiment.",
                values_figure(result, scene)) for scene in result["scene"].unique()]
    figures.append(("Observed order and GCI per series and quantity.", orders_figure(result)))
    text = ("Solution verification after Roache (1998) and Celik et al. (2008), from the three "
            "finest resolutions of each series; every triplet is shown with its class "
            "(monotonic, oscillatory, divergent).\n" + verdicts(result))
    return {"title": "Solution verification", "text": text, "figures": figures,
            "tables": [("Every triplet, fine first.", _shown(result))]}
