"""The tables a study report opens with: observed orders with their confidence interval
and bound, and the dam-break errors per case."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lagbench.study import parse_study
from lagbench.study.answers import dam_break_table, fit_order, orders_table
from lagbench.study.figures import errors_of
from lagbench.study.typeset import Table, cell_text

L0 = np.array([0.1, 0.05, 0.025, 0.0125])


def test_an_exact_power_law_has_its_order_and_a_zero_width_interval():
    fit = fit_order(L0, 3.0 * L0**2)
    assert fit.order == pytest.approx(2.0) and fit.spacings == 4
    assert fit.low == pytest.approx(2.0) and fit.high == pytest.approx(2.0)


def test_the_interval_of_a_noisy_fit_holds_its_slope_and_widens_with_the_noise():
    rng = np.random.default_rng(3)
    widths = []
    for noise in (0.02, 0.2):
        error = L0**1.5 * np.exp(noise * rng.normal(size=len(L0)))
        fit = fit_order(L0, error)
        assert fit.low < fit.order < fit.high
        widths.append(fit.high - fit.low)
    assert widths[1] > widths[0] > 0


def test_two_spacings_give_an_order_without_interval_and_one_gives_none():
    two = fit_order(L0[:2], L0[:2] ** 2)
    assert two.order == pytest.approx(2.0) and np.isnan(two.low)
    assert np.isnan(fit_order(L0[:1], L0[:1]).order)


STUDY = parse_study("""
[study]
scenes = ["poisson_mms"]
[[sweep]]
name = "lattice"
grid = { l0 = [0.1, 0.05, 0.025], approximation = ["mls2", "kernel"] }
bounds = [{ metric = "error_l2", min_order = 1.8, where = { approximation = "mls2" } }]
""", Path("orders.toml"))


def series(approximation, order):
    return pd.DataFrame({"l0": L0[:3], "approximation": approximation,
                         "error_l2": L0[:3] ** order, "label": f"approximation={approximation}"})


@pytest.mark.parametrize("order, verdict", [(2.0, "pass"), (1.2, "fail")])
def test_a_bounded_series_passes_or_fails_and_an_unbounded_one_has_no_verdict(order, verdict):
    groups = [("poisson_mms", "lattice", [series("mls2", order), series("kernel", 0.9)],
               ["error_l2"])]
    table = orders_table(groups, STUDY, errors_of)
    rows = table.set_index("series")
    assert rows.loc["approximation=mls2", "verdict"] == verdict
    assert rows.loc["approximation=mls2", "bound"] == ">= 1.8"
    assert rows.loc["approximation=mls2", "order"] == pytest.approx(order)
    assert rows.loc["approximation=kernel", "verdict"] == ""
    # A pass or fail is the row's class in the HTML and the PDF.
    assert [r.css for r in Table("orders", table, highlight="verdict").rows] == [verdict, ""]


def test_dam_break_errors_come_best_front_first_in_percent():
    table = pd.DataFrame({
        "scene": ["dam_break", "dam_break", "hydrostatic"],
        "reason": ["ok", "pressure_blowup", "ok"],
        "status": ["ok", "failed: pressure_blowup: p", "ok"],
        "group_points": [{"g": "approximation=mls2"}, {"g": "approximation=kernel"},
                         {"g": "tank"}],
        "front_error_mean_rel": [0.12, 0.09, np.nan],
        "height_error_mean_rel": [0.03, 0.05, np.nan],
        "p_max_overall": [2.1e4, 9e6, np.nan], "t_reached": [1.0, 0.3, 1.0],
        "wall_time_s": [10.0, 3.0, 1.0]})
    errors = dam_break_table(table)
    assert list(errors["case"]) == ["approximation=kernel", "approximation=mls2"]
    assert list(errors["front error (%)"]) == pytest.approx([9.0, 12.0])


@pytest.mark.parametrize("value, text, number", [
    (21492.4, "21,492", True), (0.012345, "0.01235", True), (7, "7", True),
    (float("nan"), "", False), ("ok", "ok", False), (True, "True", False)])
def test_cells_are_formatted_once_for_both_forms(value, text, number):
    assert cell_text(value) == (text, number)


def test_orders_measure_convergence_to_the_converged_front_with_the_experiment_beside():
    """The refinement report's front at T = 1.98 (reports/dam_break_refinement: kernel 2.624,
    2.659, 2.665 and Galerkin 2.563, 2.602, 2.656 at l0, l0/2, l0/4) and its errors against
    Martin & Moyce, which grow as l0 shrinks: against the converged Z = 2.667 the orders
    are positive, where the slopes against the experiment were -0.08 and -0.18."""
    from lagbench.study.figures import convergence_series

    fronts = {"kernel": ((2.624, 2.659, 2.665), (0.1176, 0.1280, 0.1320)),
              "mls1": ((2.563, 2.602, 2.656), (0.0970, 0.1110, 0.1250))}
    rows = []
    for base, (z, mm) in fronts.items():
        for l0, zz, e in zip((0.0073, 0.00365, 0.001825), z, mm, strict=True):
            label = f"approximation={base}"
            rows.append({"case": f"{base}-{l0}", "groups": "seed", "scene": "dam_break",
                         "l0": l0, "reason": "ok", "front_error_mean_rel": e,
                         "front_error_converged": zz / 2.667 - 1, "label": label,
                         "group_labels": {"seed": label}, "group_ranks": {"seed": 0}})
    table = pd.DataFrame(rows)
    series = convergence_series(table, ["front_error_mean_rel", "front_error_converged"])
    orders = orders_table(series, None, errors_of).set_index("series")
    assert set(orders["metric"]) == {"front_error_converged"}
    np.testing.assert_allclose(orders["order"], [2.21, 1.62], atol=0.01)
    assert orders.loc["approximation=kernel", "against the experiment, finest"] == (
        "front_error_mean_rel 0.132 at l0 = 0.001825")
    against_experiment = [fit_order(table["l0"][k:k + 3].to_numpy(),
                                    table["front_error_mean_rel"][k:k + 3].to_numpy()).order
                          for k in (0, 3)]
    assert max(against_experiment) < 0
