"""The study report's wall-pressure section: sensor P1 of every dam_break_pressure case
against Buchner's (2002) experiment, one panel per strategy (the cases of a series drawn
at each of their resolutions), and a table of P1's figures beside the experiment's with
what the difference is, in the terms the literature gives for it.

References
----------
M. J. Cooker, D. H. Peregrine (1995), Pressure-impulse theory for liquid impact problems,
J. Fluid Mech. 297, 193-214.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from ..output.folder import TIMESERIES
from ..output.pressure_figures import p1_axes
from .refinement import NO_SERIES, metric_value, series_of

FIGURES = {"arrival": "arrival", "first_peak": "first peak", "impact_impulse": "impact impulse",
           "mean_3_5": "mean [3, 5]", "noise_3_5": "noise [3, 5]", "second_peak": "second peak",
           "second_peak_t": "second peak time"}
"""P1's figures (scenes/dam_break_pressure.py), as the table heads them."""

LITERATURE = (
    "What the difference is: the model is one incompressible phase, the experiment water "
    "under air, read by a sensor 8.4 mm tall. In the incompressible limit an impact is a "
    "pressure impulse, finite, whose peak grows without bound as its duration shrinks "
    "(Cooker & Peregrine 1995): a single-phase model's first peak is expected to exceed a "
    "cushioned measurement and to grow with the resolution, so the impact is compared by "
    "its impulse (the integral over the unit of time after the arrival), not its peak. "
    "The air the breaking wave traps is what sets the measured second peak; the plateau in "
    "between is the quasi-static load of the water piled against the wall, which the "
    "experiment's own provenance notes sits below what several incompressible simulations "
    "report at this height (reference_data/README.md)."
)


def _height(case: pd.Series) -> float:
    """The column height H (m): the scene's default where the table has no column."""
    return 0.6 if pd.isna(case.get("height")) else float(case["height"])


def _resolution(case: pd.Series) -> int:
    return int(round(_height(case) / float(case["l0"])))


CONVERGED_DIFF = "mean |diff| from converged [2.4, 6.4]"
REFERENCES = (("Buchner (2002)", "experiment", "experiment"),
              ("TrixiParticles EDAC", "converged", "H/400"))
"""The reference curves' rows: name, the metrics' prefix (scenes/dam_break_pressure.py) and
the resolution column's entry."""


def comparison_table(groups: list[tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """P1's figures per case, then the experiment's and the converged curve's (from the
    cases' own ``experiment_*`` and ``converged_*`` metrics, computed like the run's)."""
    rows, references = [], {}
    for label, group in groups:
        for _, case in group.iterrows():
            row = {"strategy": label, "resolution": f"H/{_resolution(case)}"}
            row |= {head: metric_value(case, f"p1_{key}") for key, head in FIGURES.items()}
            row["mean |diff| [2, 7]"] = metric_value(case, "p1_mad_2_7")
            row[CONVERGED_DIFF] = metric_value(case, "p1_mad_converged")
            rows.append(row)
            for name, prefix, resolution in REFERENCES:
                if name not in references and math.isfinite(
                        metric_value(case, f"{prefix}_arrival")):
                    references[name] = {"strategy": name, "resolution": resolution} | {
                        head: metric_value(case, f"{prefix}_{key}")
                        for key, head in FIGURES.items()}
    rows += [references[name] for name, _, _ in REFERENCES if name in references]
    return pd.DataFrame(rows)


def difference_text(table: pd.DataFrame) -> str:
    """How far each strategy's finest case is from the experiment, in one sentence each."""
    measured = table[table["resolution"] == "experiment"]
    if measured.empty:
        return ""
    exp = measured.iloc[0]
    sentences = []
    cases = table[~table["strategy"].isin([name for name, _, _ in REFERENCES])]
    for label, group in cases.groupby("strategy", sort=False):
        fine = group.iloc[-1]
        ratio = {head: fine[head] / exp[head]
                 for head in ("first peak", "impact impulse", "mean [3, 5]", "second peak")}
        sentences.append(
            f"{label} at {fine['resolution']}: arrival {fine['arrival'] - exp['arrival']:+.2f} "
            f"in t sqrt(g/H), first peak {ratio['first peak']:.1f} times the measured, impact "
            f"impulse {ratio['impact impulse']:.2f} times, plateau {ratio['mean [3, 5]']:.2f} "
            f"times, second peak {ratio['second peak']:.1f} times at "
            f"{fine['second peak time'] - exp['second peak time']:+.2f}."
        )
    return " ".join(sentences)


def p1_section(table: pd.DataFrame, study_dir: Path, g: float = 9.81,
               rho: float = 1000.0) -> dict | None:
    """The section (title, text, figures, tables), or None when the study has no such case."""
    rows = table[(table["scene"] == "dam_break_pressure")
                 & ~table["reason"].isin(NO_SERIES)]
    groups = [(label, group) for scene, label, group in series_of(rows)]
    if not groups:
        return None
    fig = Figure(figsize=(10, 3.8 * len(groups)), layout="constrained")
    axes = fig.subplots(len(groups), 1, squeeze=False).ravel()
    for ax, (label, group) in zip(axes, groups, strict=True):
        for _, case in group.iterrows():
            try:
                series = pd.read_csv(Path(study_dir) / case["folder"] / TIMESERIES)
            except (OSError, pd.errors.EmptyDataError):
                continue
            H = _height(case)
            mad = metric_value(case, "p1_mad_2_7")
            note = f", |diff| {mad:.3f}" if math.isfinite(mad) else ""
            status = "" if case["reason"] == "ok" else " (failed)"
            ax.plot(series["t"] * math.sqrt(g / H), series["sensor_p1"] / (rho * g * H),
                    lw=0.8, label=f"H/{_resolution(case)}{status}{note}")
        p1_axes(ax)
        ax.set_title(f"P1, {label}", fontsize=9)
        ax.legend(fontsize=7)
    comparison = comparison_table(groups)
    text = ("Sensor P1 (8.4 mm, centred 6 mm above the floor on the right wall) of "
            "dam_break_pressure against the experiment, in units of rho g H and t sqrt(g/H); "
            "|diff| is the mean absolute difference over t sqrt(g/H) in [2, 7]. "
            f"{difference_text(comparison)} {LITERATURE}")
    return {"title": "Wall pressure against Buchner (2002)", "text": text,
            "figures": [("P1 against Buchner (2002), per strategy and resolution.", fig)],
            "tables": [("P1's figures per case, coarse to fine, and the experiment's.",
                        comparison)]}
