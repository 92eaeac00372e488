"""Scoring against Martin & Moyce (1952): every measured point, windows named, and only
where the tables apply (dam_break_metrics)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from lagbench.data.reference import martin_moyce
from lagbench.scenes.dam_break import PAPER_PEAK_PA, dam_break_metrics

L, G = 0.146, 9.81


def perfect_series(t_stop: float = 1.0, scale: float = 1.0) -> pd.DataFrame:
    """A model that follows the tables (times ``scale``): front and height interpolated
    from the tables at its own 2,001 times, so it matches them to the sampling (1e-4)."""
    ref = martin_moyce()
    t = np.linspace(0.0, t_stop, 2001)
    T, tau = t * math.sqrt(2 * G / L), t * math.sqrt(G / L)
    front = scale * np.interp(T, ref["front"]["T"], ref["front"]["Z"]) * L
    height = scale * np.interp(tau, ref["height"]["tau"], ref["height"]["H"]) * 2 * L
    p = np.where(np.abs(t - 0.8) < 0.01, 5000.0, 100.0)
    return pd.DataFrame({"t": t, "front_x": front, "column_height": height, "p_max": p,
                         "sensor_s1": p / 2, "sensor_s3": p / 4})


def test_every_point_scored_and_the_window_named():
    m = dam_break_metrics(perfect_series(scale=1.1), L, G)
    assert m["front_error_mean_rel"] == pytest.approx(0.1, abs=1e-3)
    assert m["height_error_mean_rel"] == pytest.approx(0.1, abs=1e-3)
    assert m["height_error_tau_le_2_5"] == pytest.approx(0.1, abs=1e-3)
    assert m["front_points_scored"] == 14 and m["front_points_beyond_tank"] == 1
    # Table 6 up to tau = 4.2: its last two points (5.25, 7.4) come after tau = 5.1, when a
    # wave reflected from the seed tank's wall may be back at the column.
    assert m["height_points_scored"] == 15 and m["height_points_after_return"] == 2
    assert "martin_moyce_not_applicable" not in m


def test_full_range_and_window_differ_where_the_late_points_do():
    series = perfect_series()
    tau = series["t"] * math.sqrt(G / L)
    series.loc[tau > 2.5, "column_height"] *= 1.5  # wrong only after tau = 2.5
    m = dam_break_metrics(series, L, G)
    assert m["height_error_tau_le_2_5"] == pytest.approx(0.0, abs=1e-3)
    assert m["height_error_mean_rel"] == pytest.approx(0.5 * 4 / 15, abs=1e-3)


def test_the_wave_return_follows_the_tank_width():
    from lagbench.scenes.dam_break import wave_return_tau

    # 4 L: the front reaches the wall at T = 3.22 (t = 0.278 s), the crossing takes
    # 4 L / sqrt(2 g L) = 0.345 s more: t = 0.623 s, tau = 5.11.
    assert wave_return_tau(4 * L, L, G) == pytest.approx(5.105, abs=2e-3)
    # Wider than Table 2 reaches: its last speed carries the front on; nothing returns
    # within the table in a 14 L tank, so every point is scored.
    assert wave_return_tau(14 * L, L, G) > 7.4
    wide = dam_break_metrics(perfect_series(scale=1.1), L, G, tank_width=14 * L)
    assert wide["height_points_scored"] == 17 and wide["height_points_after_return"] == 0
    assert wide["front_points_scored"] == 15


def test_height_scored_up_to_where_the_run_stopped():
    m = dam_break_metrics(perfect_series(t_stop=0.2, scale=1.2), L, G)
    tau_stop = 0.2 * math.sqrt(G / L)
    assert m["height_points_scored"] == int((martin_moyce()["height"]["tau"] <= tau_stop).sum())
    assert m["height_error_mean_rel"] == pytest.approx(0.2, abs=1e-3)
    assert math.isnan(m["front_error_mean_rel"])  # the front's last point is not reached


def test_not_applicable_outside_the_tables_conditions():
    tall = dam_break_metrics(perfect_series(), L, G, column_height=4 * L)
    assert "front_error_mean_rel" not in tall and "height_error_mean_rel" not in tall
    assert "n^2 = 4" in tall["martin_moyce_not_applicable"]
    narrow = dam_break_metrics(perfect_series(), L, G, tank_width=L)
    assert "front_error_mean_rel" not in narrow and "height_error_mean_rel" not in narrow
    assert "holds none" in narrow["martin_moyce_not_applicable"]
    three = dam_break_metrics(perfect_series(), L, G, tank_width=3 * L)
    assert three["front_points_scored"] == 9 and three["front_points_beyond_tank"] == 6  # Z < 3
    assert "height_error_mean_rel" not in three
    assert "at least 4" in three["martin_moyce_not_applicable"]


def test_sensor_peak_near_0_8_s_beside_the_paper():
    m = dam_break_metrics(perfect_series(), L, G)
    assert m["sensor_peak_075_085"] == 2500.0 and m["sensor_peak_075_085_at"] == "sensor_s1"
    assert abs(m["t_sensor_peak_075_085"] - 0.8) < 0.01
    assert m["paper_peak_pa"] == PAPER_PEAK_PA and "colour scale" in m["paper_peak_note"]


def test_sensor_peak_of_a_run_that_stopped_inside_the_window_is_left_out():
    series = perfect_series()
    stopped = series[series["t"] <= 0.8]
    m = dam_break_metrics(stopped, L, G)
    assert math.isnan(m["sensor_peak_075_085"]) and m["sensor_s1_max"] > 0
