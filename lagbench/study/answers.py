"""The tables a study report opens with: what the study answers, before how.

* :func:`orders_table`: the observed order of each convergence series (error against l0),
  with the confidence interval of the fit and, where the study file bounds it, pass or fail.
  Where a scene reports its error against the answer converged models agree on
  (:data:`CONVERGED_ERRORS`), that is the error whose order is given, so that the order
  measures convergence, and the finest case's error against the experiment stands beside
  it: an order of the error against an experiment that the converged answer itself misses
  (the front runs 14 % ahead of Martin & Moyce) reads as divergence;
* :func:`dam_break_table`: each dam-break case's errors against Martin & Moyce (1952).

A *series* is the cases of one sweep that differ only in l0 (and the repeat seed, whose
errors are averaged per l0), as in the report's figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from .studyfile import OrderBound, StudySpec

CONFIDENCE = 0.95
MIN_SPACINGS = 3
"""A series needs this many spacings for an order with a confidence interval."""


@dataclass(frozen=True)
class OrderFit:
    """Least-squares slope of log error against log l0, with its confidence interval
    (Student's t on the slope's standard error, n - 2 degrees of freedom)."""

    order: float
    low: float
    high: float
    spacings: int


def fit_order(l0: np.ndarray, error: np.ndarray, confidence: float = CONFIDENCE) -> OrderFit:
    good = np.isfinite(error) & (error > 0) & np.isfinite(l0) & (l0 > 0)
    x, y = np.log(l0[good]), np.log(error[good])
    if np.unique(x).size < 2:
        return OrderFit(math.nan, math.nan, math.nan, int(np.unique(x).size))
    fit = stats.linregress(x, y)
    if len(x) < 3:
        return OrderFit(float(fit.slope), math.nan, math.nan, len(x))
    half = stats.t.ppf(0.5 + confidence / 2, len(x) - 2) * fit.stderr
    return OrderFit(float(fit.slope), float(fit.slope - half), float(fit.slope + half), len(x))


def _same(cell, value) -> bool:
    """A results-table cell against a study-file value: numbers by value, the rest by
    text without case (``mls2:moving=True`` is ``mls2:moving=true``)."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        try:
            return math.isclose(float(cell), float(value), rel_tol=1e-12)
        except (TypeError, ValueError):
            return False
    return str(cell).strip().lower() == str(value).strip().lower()


def bound_for(bounds: tuple[OrderBound, ...], metric: str, row: pd.Series) -> float | None:
    """The strictest bound on ``metric`` whose ``where`` the series' first case meets."""
    found = [b.min_order for b in bounds if b.metric == metric
             and all(k in row.index and _same(row[k], v) for k, v in b.where.items())]
    return max(found) if found else None


CONVERGED_ERRORS = {
    "front_error_converged": "front_error_mean_rel",
    "p1_mad_converged": "p1_mad_2_7",
}
"""An error against the converged answer, and the same figure's error against the
experiment (lagbench.scenes.dam_break, dam_break_pressure)."""


def primary_metrics(names: list[str], bounds: tuple[OrderBound, ...]) -> list[str]:
    """The metrics a sweep's orders are tabulated for: the bounded ones, else its errors
    against a converged answer, else its first L2 error, else its first error."""
    bounded = [n for n in names if any(b.metric == n for b in bounds)]
    if bounded:
        return bounded
    converged = [n for n in names if n in CONVERGED_ERRORS]
    if converged:
        return converged
    l2 = [n for n in names if n.endswith("error_l2")]
    return l2[:1] or names[:1]


BESIDE = "against the experiment, finest"


def experiment_beside(series: pd.DataFrame, metric: str) -> str:
    """The finest case's error against the experiment, for a metric of CONVERGED_ERRORS."""
    partner = CONVERGED_ERRORS.get(metric)
    if partner is None or partner not in series:
        return ""
    finest = series.loc[pd.to_numeric(series["l0"]).idxmin()]
    value = pd.to_numeric(finest.get(partner), errors="coerce")
    return "" if pd.isna(value) else f"{partner} {float(value):.4g} at l0 = {finest['l0']:g}"


def orders_table(series_by_group, spec: StudySpec | None, errors_of) -> pd.DataFrame:
    """One row per series and tabulated metric.

    ``series_by_group``: ``[(scene, group, [series DataFrame, ...], metric names)]`` as the
    convergence figures use them; ``errors_of(rows, metric)`` the errors as positive
    numbers."""
    sweeps = {s.name: s for s in spec.sweeps} if spec is not None else {}
    rows = []
    for scene, group, series, names in series_by_group:
        bounds = sweeps[group].bounds if group in sweeps else ()
        for metric in primary_metrics(names, bounds):
            for s in series:
                mean = s.assign(e=errors_of(s, metric)).groupby("l0")["e"].mean()
                fit = fit_order(mean.index.to_numpy(float), mean.to_numpy(float))
                bound = bound_for(bounds, metric, s.iloc[0])
                verdict = "" if bound is None else (
                    "pass" if fit.order >= bound else "fail")
                rows.append({
                    "scene": scene, "sweep": group,
                    "series": s["label"].iloc[0].replace("\n", " "),
                    "metric": metric, "spacings": fit.spacings, "order": fit.order,
                    "95% interval": "" if math.isnan(fit.low)
                    else f"{fit.low:.2f} to {fit.high:.2f}",
                    "bound": "" if bound is None else f">= {bound:g}", "verdict": verdict,
                    BESIDE: experiment_beside(s, metric),
                })
    table = pd.DataFrame(rows)
    if BESIDE in table and not table[BESIDE].astype(bool).any():
        table = table.drop(columns=[BESIDE])  # no series has an error against a converged answer
    return table


def dam_break_table(table: pd.DataFrame) -> pd.DataFrame:
    """Each dam-break case that ran, best front first: mean relative errors of the surge
    front and the residual height against Martin & Moyce, the largest fluid pressure."""
    dam = table[(table["scene"] == "dam_break") & ~table["reason"].isin(["not_run", "error"])]
    if dam.empty or "front_error_mean_rel" not in dam:
        return pd.DataFrame()

    def percent(name):
        return 100 * pd.to_numeric(dam.get(name), errors="coerce")

    out = pd.DataFrame({
        "case": [next(iter(points.values())) for points in dam["group_points"]],
        "status": dam["status"].str.slice(0, 60),
        "front error (%)": percent("front_error_mean_rel"),
        "height error, Table 6 up to the wave's return (%)": percent("height_error_mean_rel"),
        "height error, tau <= 2.5 (%)": percent("height_error_tau_le_2_5"),
        "peak pressure (Pa)": pd.to_numeric(dam.get("p_max_overall"), errors="coerce"),
        "sensor peak 0.75-0.85 s (Pa)": pd.to_numeric(dam.get("sensor_peak_075_085"),
                                                       errors="coerce"),
        "t reached (s)": pd.to_numeric(dam["t_reached"], errors="coerce"),
        "wall time (s)": pd.to_numeric(dam["wall_time_s"], errors="coerce"),
    })
    return out.sort_values("front error (%)", kind="stable", na_position="last")
