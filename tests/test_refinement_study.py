"""The refinement study's machinery on a small, fast variant of
studies/dam_break_refinement.toml: the study runs, and its report has the solution
verification section (table, figures, one sentence per series) and the P1 section."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lagbench.data.reference import martin_moyce
from lagbench.study import load_study, run_study
from lagbench.study.executors import run_case
from lagbench.study.refinement import refinement_section, triplets

ROOT = Path(__file__).resolve().parents[1]

# The shipped study's sweeps at coarse spacings and short times (a few seconds in all).
SMALL = """
[study]
name = "refinement_small"
scenes = ["dam_break"]
[base]
t_end = 0.18
[[sweep]]
name = "seed"
grid = { l0 = [0.073, 0.0365, 0.01825] }
zip = { approximation = ["mls2", "kernel"], laplacian = ["collocation", "collocation"] }
[[sweep]]
name = "pressure"
scenes = ["dam_break_pressure"]
set = { t_end = 0.02 }
grid = { particles_per_height = [4, 8, 16] }
"""


class InProcess:
    """Runs each case in this process, one after the other: no worker start-up to wait for
    (the executors themselves are tested in test_study_run.py)."""

    slots = 1
    description = "in process"

    def check(self) -> None:
        """Nothing to refuse: the cases run here."""

    def run(self, tasks):
        for task in tasks:
            yield task, run_case(task)


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """Slow only because of the machine it shares: about 8 s of cases and 4 s of report
    on an idle core."""
    tmp = tmp_path_factory.mktemp("refinement")
    path = tmp / "study.toml"
    path.write_text(SMALL)
    out = tmp / "out"
    outcome = run_study(load_study(path), out, InProcess(), progress=False)
    return out, outcome


def test_shipped_study_expands_to_the_asked_cases():
    from lagbench.study import expand

    cases = expand(load_study(ROOT / "studies" / "dam_break_refinement.toml"))
    seed = [c for c in cases if c.scene == "dam_break"]
    pressure = [c for c in cases if c.scene == "dam_break_pressure"]
    assert len(seed) == 9 and len(pressure) == 6
    assert {c.overrides["l0"] for c in seed} == {0.0073, 0.00365, 0.001825}
    assert {c.overrides["approximation"] for c in seed} == {"mls2", "kernel", "mls1"}
    from lagbench.methods import DEFAULT_METHOD

    for method in (DEFAULT_METHOD, "sph_surface_ls"):
        assert {c.config.l0 for c in pressure if c.config.method == method} == {
            0.6 / 40, 0.6 / 80, 0.6 / 160}


@pytest.mark.slow
def test_small_study_reports_orders_and_gci(small_study):
    out, outcome = small_study
    assert outcome.errors == 0
    html = (out / "report.html").read_text()
    assert "Solution verification" in html and "Wall pressure against Buchner" in html
    for header in ("Observed order", "GCI fine (%)", "class", "extrapolated"):
        assert header in html
    # One sentence per series: the two seed discretisations and the pressure series.
    for series in ("dam_break, approximation=mls2", "dam_break, approximation=kernel",
                   "dam_break_pressure, default"):
        assert series in html


@pytest.mark.slow
def test_triplets_are_formed_per_series_and_quantity(small_study):
    out, _ = small_study
    table = pd.read_csv(out / "results.csv")
    result = triplets(table, out)
    seed = result[result["scene"] == "dam_break"]
    assert set(seed["series"]) == {"approximation=mls2", "approximation=kernel"}
    front = seed[seed["quantity"] == "front Z at T = 1.98"]
    assert len(front) == 2
    assert all(len(h) == 3 and h[0] == 0.01825 for h in front["h"])
    assert set(result["class"]) <= {"monotonic", "oscillatory", "divergent", "converged",
                                    "undefined"}
    # Beyond the run's end a quantity is NaN and its triplet says so, it is not dropped.
    late = seed[seed["quantity"] == "height H at tau = 4.20"]
    assert (late["class"] == "undefined").all()


def synthetic_study(tmp_path: Path, order: float) -> pd.DataFrame:
    """Case folders holding only a time series whose front is Martin & Moyce's times
    (1 + 3 l0^order): the results table of three resolutions of two series."""
    rows = []
    t = np.linspace(0.0, 1.0, 1001)
    T = t * np.sqrt(2 * 9.81 / 0.146)
    ref = martin_moyce()["front"]
    for approximation in ("mls2", "kernel"):
        for l0 in (0.0073, 0.00365, 0.001825):
            folder = f"cases/{approximation}-{l0}"
            (tmp_path / folder).mkdir(parents=True)
            front = np.interp(T, ref["T"], ref["Z"]) * 0.146 * (1 + 3 * l0**order)
            pd.DataFrame({"t": t, "front_x": front, "column_height": 0.292 + 0 * t,
                          "p_max": 0 * t}).to_csv(tmp_path / folder / "timeseries.csv",
                                                  index=False)
            rows.append({"case": folder, "groups": "seed", "scene": "dam_break", "l0": l0,
                         "approximation": approximation, "status": "ok", "reason": "ok",
                         "particles": 1, "folder": folder})
    return pd.DataFrame(rows)


def test_known_order_from_case_folders(tmp_path):
    table = synthetic_study(tmp_path, order=1.0)
    result = triplets(table, tmp_path)
    front = result[result["quantity"] == "front Z at T = 1.98"]
    assert list(front["series"]) == ["approximation=mls2", "approximation=kernel"]
    assert (front["class"] == "monotonic").all()
    np.testing.assert_allclose(front["order"], 1.0, rtol=1e-6)
    # The limit is the table interpolated on the series' 1,001 times: 2.33 to 1e-3.
    np.testing.assert_allclose(front["extrapolated"], 2.33, rtol=1e-3)
    assert (front["experiment"] == 2.33).all() and (front["experiment_scatter"] == 0.04).all()
    # The sensor quantities have no column here: their triplets are there, marked undefined.
    assert (result[result["quantity"].str.startswith("sensor")]["class"] == "undefined").all()


def test_section_has_table_figures_and_one_sentence_per_series(tmp_path):
    section = refinement_section(synthetic_study(tmp_path, order=2.0), tmp_path)
    assert section["title"] == "Solution verification"
    assert len(section["figures"]) == 2
    (caption, frame), = section["tables"]
    assert "GCI fine (%)" in frame.columns and caption.startswith("Every triplet")
    sentences = [s for s in section["text"].split("\n") if s.startswith("dam_break, ")]
    assert len(sentences) == 2
    assert "front Z at T = 1.98 tends to 2.329" in sentences[0]
    # The converged answer first, the experiment beside it: 2.329 is 12.7 % behind 2.667.
    assert ("-12.7 % from the converged 2.667 (Richardson limit, kernel series), -0.0 % from "
            "the experiment's 2.33 (scatter ±4 %)") in sentences[0]


def test_orders_figure_without_any_positive_gci_draws_a_linear_axis(tmp_path):
    import warnings

    from lagbench.study.refinement import orders_figure

    result = triplets(synthetic_study(tmp_path, order=1.0), tmp_path)
    result["gci_fine_pct"] = np.nan  # every triplet oscillatory or divergent
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figure = orders_figure(result)
    assert figure.axes[1].get_xscale() == "linear"
    result["gci_fine_pct"] = 3.0
    assert orders_figure(result).axes[1].get_xscale() == "log"


def test_p1_table_puts_each_case_beside_the_experiment_and_says_by_how_much():
    from lagbench.study.wall_pressure import comparison_table, difference_text

    experiment = {"experiment_arrival": 2.5, "experiment_first_peak": 0.7,
                  "experiment_impact_impulse": 0.5, "experiment_mean_3_5": 0.55,
                  "experiment_second_peak": 0.9, "experiment_second_peak_t": 5.8}
    converged = {"converged_arrival": 2.37, "converged_first_peak": 2.5,
                 "converged_impact_impulse": 1.6, "converged_mean_3_5": 1.0,
                 "converged_second_peak": 1.4, "converged_second_peak_t": 6.5}
    cases = pd.DataFrame([
        {"l0": 0.6 / n, "p1_arrival": 2.4, "p1_first_peak": 1.4 * k, "p1_impact_impulse": 0.6,
         "p1_mean_3_5": 0.66, "p1_second_peak": 1.8, "p1_second_peak_t": 6.0,
         "p1_mad_2_7": 0.2, "p1_mad_converged": 0.3 / k} | experiment | converged
        for k, n in enumerate((40, 80), start=1)
    ])
    table = comparison_table([("mls2", cases)])
    assert list(table["resolution"]) == ["H/40", "H/80", "H/40", "H/40", "H/80", "H/80",
                                         "experiment", "H/400"]
    assert list(table["strategy"][2:6]) == ["TrixiParticles EDAC", "TrixiParticles WCSPH"] * 2
    assert table["first peak"].iloc[[0, 1, -2, -1]].tolist() == [1.4, 2.8, 0.7, 2.5]
    distance = table["mean |diff| from converged [2.4, 6.4]"]
    assert distance.tolist()[:2] == [0.3, 0.15]
    # The peer's own distances, computed from its curves like a run's: EDAC 0.117 at H/40
    # and 0.049 at H/80, the bound the scorecard sets at each resolution.
    np.testing.assert_allclose(distance.iloc[[2, 4]], [0.117, 0.049], atol=5e-4)
    assert table["strategy"].iloc[-1] == "TrixiParticles EDAC"
    text = difference_text(table)
    assert text.startswith("mls2 at H/80: arrival -0.10")
    assert "first peak 4.0 times" in text and "impact impulse 1.20 times" in text
    assert "plateau 1.20 times" in text and "second peak 2.0 times at +0.20" in text


def test_a_failed_finest_case_counts_up_to_its_failure(tmp_path):
    """The finest mls2 case stops at t = 0.4 s: the front (T = 1.98, t = 0.17 s) keeps its
    triplet, the height at tau = 4.20 (t = 0.51 s) is undefined, and both name the case."""
    table = synthetic_study(tmp_path, order=1.0)
    finest = (table["approximation"] == "mls2") & (table["l0"] == 0.001825)
    series = tmp_path / table.loc[finest, "folder"].iloc[0] / "timeseries.csv"
    frame = pd.read_csv(series)
    frame[frame["t"] <= 0.4].to_csv(series, index=False)
    table.loc[finest, ["status", "reason", "t_reached"]] = [
        "failed: pressure_blowup: ...", "pressure_blowup", 0.4]
    result = triplets(table, tmp_path)
    mls2 = result[result["series"] == "approximation=mls2"].set_index("quantity")
    assert mls2.loc["front Z at T = 1.98", "class"] == "monotonic"
    np.testing.assert_allclose(mls2.loc["front Z at T = 1.98", "order"], 1.0, rtol=1e-6)
    assert mls2.loc["height H at tau = 4.20", "class"] == "undefined"
    assert (mls2["stopped"] == "l0 = 0.001825: pressure_blowup at t = 0.4 s").all()
    kernel = result[result["series"] == "approximation=kernel"]
    assert (kernel["stopped"] == "").all()
    from lagbench.study.refinement import verdicts
    text = verdicts(result)
    assert "with a case that failed (l0 = 0.001825: pressure_blowup at t = 0.4 s)" in text


def test_series_are_named_by_what_differs_between_the_refined_ones():
    """One factor at a time (the seed study's design): the l0 sweep's two series are named
    by their approximation alone, not by the beta another sweep varies at one l0."""
    from lagbench.study.refinement import series_of

    rows = [{"scene": "dam_break", "approximation": a, "beta": 0.95, "l0": l0,
             "status": "ok"} for a in ("kernel", "mls2") for l0 in (0.0073, 0.00365, 0.001825)]
    rows += [{"scene": "dam_break", "approximation": "kernel", "beta": b, "l0": 0.0073,
              "status": "ok"} for b in (0.90, 0.97)]
    series = series_of(pd.DataFrame(rows))
    refined = [label for _, label, group in series if len(group) == 3]
    assert refined == ["approximation=kernel", "approximation=mls2"]
    # A case at one resolution is named by all that differs among the scene's cases.
    assert [label for _, label, group in series if len(group) == 1] == [
        "approximation=kernel, beta=0.9", "approximation=kernel, beta=0.97"]


def test_a_parameter_another_scene_sets_leaves_every_case_in_a_series():
    """In a scorecard the dam_break_pressure cases have no jitter (NaN, poisson_mms's): each
    is still a series of its own."""
    from lagbench.study.refinement import series_of

    rows = [{"scene": "dam_break_pressure", "method": m, "jitter": float("nan"), "l0": 0.015,
             "status": "ok"} for m in ("at_rest", "paper")]
    assert [label for _, label, _ in series_of(pd.DataFrame(rows))] == [
        "method=at_rest", "method=paper"]


def test_a_study_of_one_method_names_its_series_by_the_method():
    from lagbench.study.refinement import series_of

    rows = [{"scene": "dam_break_pressure", "method": "sph_surface_ls", "l0": 0.6 / n,
             "status": "ok"} for n in (40, 80, 160)]
    assert [label for _, label, _ in series_of(pd.DataFrame(rows))] == ["sph_surface_ls"]
    rows = [{"scene": "dam_break", "l0": l0, "status": "ok"} for l0 in (0.0073, 0.00365)]
    assert [label for _, label, _ in series_of(pd.DataFrame(rows))] == ["default"]


def test_the_distance_figure_draws_each_strategy_and_each_peer_scheme_over_resolution():
    from lagbench.study.wall_pressure import CONVERGED_DIFF, distance_figure

    table = pd.DataFrame([
        {"strategy": s, "resolution": r, CONVERGED_DIFF: d} for s, r, d in (
            ("mls2", "H/40", 0.3), ("mls2", "H/80", 0.15), ("TrixiParticles EDAC", "H/40", 0.12),
            ("TrixiParticles EDAC", "H/80", 0.05), ("Buchner (2002)", "experiment", math.nan),
            ("TrixiParticles EDAC", "H/400", math.nan))])
    ax = distance_figure(table).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"mls2", "TrixiParticles EDAC"}
    assert list(lines["mls2"].get_xdata()) == [40, 80]
    assert list(lines["TrixiParticles EDAC"].get_ydata()) == [0.12, 0.05]
    assert ax.get_xscale() == ax.get_yscale() == "log"
