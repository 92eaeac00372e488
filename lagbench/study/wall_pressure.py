"""The study report's wall-pressure section: sensor P1 of every dam_break_pressure case
against Buchner's (2002) experiment, one panel per strategy (the cases of a series drawn
at each of their resolutions) and one per resolution (every strategy beside the peer's
curves at that resolution: TrixiParticles' EDAC and WCSPH, reference_data/README.md), the
mean absolute difference from the converged curve against the resolution, and a table of
P1's figures beside the peer's and the experiment's with what the difference is, in the
terms the literature gives for it.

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

from ..data.reference import peer_p1
from ..output.folder import TIMESERIES
from ..output.pressure_figures import p1_axes
from ..scenes.dam_break_pressure import peer_metrics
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
PEERS = (("edac", "TrixiParticles EDAC"), ("wcsph", "TrixiParticles WCSPH"))
"""The peer's schemes (lagbench.data.reference.peer_p1) set beside each resolution the
cases ran at, where it published one, and their names in the table."""
PEER_NAMES = tuple(name for _, name in PEERS)


def comparison_table(groups: list[tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """P1's figures per case; the peer's at each resolution the cases ran at, where it
    published a curve; then the experiment's and the converged curve's (from the cases' own
    ``experiment_*`` and ``converged_*`` metrics, computed like the run's)."""
    rows, references, resolutions = [], {}, set()
    for label, group in groups:
        for _, case in group.iterrows():
            resolutions.add(_resolution(case))
            rows.append({"strategy": label, "resolution": f"H/{_resolution(case)}"}
                        | _figures(lambda key, case=case: metric_value(case, key)))
            for name, prefix, resolution in REFERENCES:
                if name not in references and math.isfinite(
                        metric_value(case, f"{prefix}_arrival")):
                    references[name] = {"strategy": name, "resolution": resolution} | {
                        head: metric_value(case, f"{prefix}_{key}")
                        for key, head in FIGURES.items()}
    for n in sorted(resolutions):
        for scheme, name in PEERS:
            metrics = peer_metrics(scheme, n)
            if metrics is not None:
                rows.append({"strategy": name, "resolution": f"H/{n}"}
                            | _figures(lambda key, m=metrics: m.get(key, math.nan)))
    rows += [references[name] for name, _, _ in REFERENCES if name in references]
    return pd.DataFrame(rows)


def _figures(value) -> dict[str, float]:
    """The table's figures of one curve, ``value(metric name)`` giving each."""
    out = {head: value(f"p1_{key}") for key, head in FIGURES.items()}
    out["mean |diff| [2, 7]"] = value("p1_mad_2_7")
    out[CONVERGED_DIFF] = value("p1_mad_converged")
    return out


def _is_reference(strategy: pd.Series) -> pd.Series:
    return strategy.isin([name for name, _, _ in REFERENCES] + list(PEER_NAMES))


Curves = dict[str, tuple[pd.Series, pd.Series]]
"""P1 per case folder, as (t sqrt(g/H), p / (rho g H))."""


def p1_curves(groups: list[tuple[str, pd.DataFrame]], study_dir: Path, g: float,
              rho: float) -> Curves:
    """Every case's P1, nondimensional, read once from its time series (a case without
    one is left out)."""
    curves: Curves = {}
    for _, group in groups:
        for _, case in group.iterrows():
            try:
                series = pd.read_csv(Path(study_dir) / case["folder"] / TIMESERIES)
            except (OSError, pd.errors.EmptyDataError):
                continue
            H = _height(case)
            curves[case["folder"]] = (series["t"] * math.sqrt(g / H),
                                      series["sensor_p1"] / (rho * g * H))
    return curves


def resolution_figure(groups: list[tuple[str, pd.DataFrame]], curves: Curves) -> Figure:
    """One panel per resolution: every strategy's P1 there, beside the peer's curves at the
    same resolution (where it published them), the converged curve and the experiment."""
    by_resolution: dict[int, list[tuple[str, pd.Series]]] = {}
    for label, group in groups:
        for _, case in group.iterrows():
            by_resolution.setdefault(_resolution(case), []).append((label, case))
    fig = Figure(figsize=(10, 3.8 * len(by_resolution)), layout="constrained")
    axes = fig.subplots(len(by_resolution), 1, squeeze=False).ravel()
    for ax, (n, cases) in zip(axes, sorted(by_resolution.items()), strict=True):
        for label, case in cases:
            if case["folder"] in curves:
                ax.plot(*curves[case["folder"]], lw=0.8, label=label)
        for (scheme, name), style in zip(PEERS, (":", "-."), strict=True):
            try:
                peer = peer_p1(scheme, n)
            except KeyError:
                continue
            ax.plot(peer["t_nd"], peer["p_nd"], ls=style, lw=0.9, color="0.25",
                    label=f"{name}, H/{n}")
        p1_axes(ax)
        ax.set_title(f"P1 at H/{n}", fontsize=9)
        ax.legend(fontsize=7)
    return fig


def distance_figure(comparison: pd.DataFrame) -> Figure:
    """The mean absolute difference from the converged curve against the particles per
    height, per strategy run at two resolutions or more and for the peer's schemes, on
    logarithmic axes."""
    fig = Figure(figsize=(9.5, 4.2), layout="constrained")
    ax = fig.subplots()
    rows = comparison[comparison["resolution"].str.startswith("H/")
                      & (comparison[CONVERGED_DIFF] > 0)]
    rows = rows[rows.groupby("strategy")["resolution"].transform("nunique") > 1]
    for strategy, group in rows.groupby("strategy", sort=False):
        n = group["resolution"].str[2:].astype(int)
        peer = strategy in PEER_NAMES
        ax.plot(n, group[CONVERGED_DIFF], ls="--" if peer else "-", marker="o", ms=4,
                color="0.35" if peer else None, mfc="none" if peer else None, label=strategy)
    if rows.empty:
        ax.text(0.5, 0.5, "no series of two resolutions covers [2.4, 6.4]", ha="center",
                transform=ax.transAxes)
        return fig
    ax.set(xscale="log", yscale="log", xlabel="particles per column height H/l0",
           ylabel="mean |p - p_converged| / (ρ g H), [2.4, 6.4]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return fig


def difference_text(table: pd.DataFrame) -> str:
    """How far each strategy's finest case is from the experiment, in one sentence each."""
    measured = table[table["resolution"] == "experiment"]
    if measured.empty:
        return ""
    exp = measured.iloc[0]
    sentences = []
    cases = table[~_is_reference(table["strategy"])]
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
    curves = p1_curves(groups, study_dir, g, rho)
    fig = Figure(figsize=(10, 3.8 * len(groups)), layout="constrained")
    axes = fig.subplots(len(groups), 1, squeeze=False).ravel()
    for ax, (label, group) in zip(axes, groups, strict=True):
        for _, case in group.iterrows():
            if case["folder"] not in curves:
                continue
            mad = metric_value(case, "p1_mad_2_7")
            note = f", |diff| {mad:.3f}" if math.isfinite(mad) else ""
            status = "" if case["reason"] == "ok" else " (failed)"
            ax.plot(*curves[case["folder"]], lw=0.8,
                    label=f"H/{_resolution(case)}{status}{note}")
        p1_axes(ax)
        ax.set_title(f"P1, {label}", fontsize=9)
        ax.legend(fontsize=7)
    comparison = comparison_table(groups)
    text = ("Sensor P1 (8.4 mm, centred 6 mm above the floor on the right wall) of "
            "dam_break_pressure against the experiment, in units of rho g H and t sqrt(g/H); "
            "|diff| is the mean absolute difference over t sqrt(g/H) in [2, 7]; beside it, "
            "the peer's (TrixiParticles) EDAC and WCSPH curves at the same resolution and "
            "the mean absolute difference of every curve from the converged one (EDAC at "
            f"H/400) over [2.4, 6.4]. {difference_text(comparison)} {LITERATURE}")
    return {"title": "Wall pressure against Buchner (2002)", "text": text,
            "figures": [("P1 against Buchner (2002), per strategy and resolution.", fig),
                        ("P1 per resolution, beside the peer's curves at that resolution.",
                         resolution_figure(groups, curves)),
                        ("P1's mean absolute difference from the converged curve against "
                         "the resolution, lagbench's strategies and the peer's schemes.",
                         distance_figure(comparison))],
            "tables": [("P1's figures per case, coarse to fine, the peer's at the same "
                        "resolutions, and the experiment's.", comparison)]}
