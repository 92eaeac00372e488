"""dam_break_pressure (Buchner 2002 after Marrone et al. 2011): geometry, resolution in
particles per height, sensor P1 and its metrics against the experiment."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from lagbench.config import build_config
from lagbench.data.reference import buchner_p1, converged_p1, peer_p1
from lagbench.errors import ConfigError
from lagbench.scenes.dam_break_pressure import (
    curve_metrics,
    mean_abs_difference,
    noise,
    period,
    pressure_metrics,
)
from lagbench.simulation import build_stepper, simulate


def test_geometry_at_the_default_resolution():
    config = build_config("dam_break_pressure")
    assert config.l0 == pytest.approx(0.6 / 40)
    assert config.t_end * math.sqrt(9.81 / 0.6) == pytest.approx(7.0)
    setup = build_stepper(config).setup
    ps = setup.particles
    assert int(ps.fluid.sum()) == 3200
    fluid = ps.position[ps.fluid]
    # The column is 2H wide and H high; the tank 5.366 H long (to a spacing).
    assert np.ptp(fluid[:, 0]) + config.l0 == pytest.approx(1.2)
    assert np.ptp(fluid[:, 1]) + config.l0 == pytest.approx(0.6)
    assert setup.info["tank_length"] == pytest.approx(5.366 * 0.6, abs=config.l0 / 2)


def test_resolution_is_set_in_particles_per_height_only():
    assert build_config("dam_break_pressure", {"particles_per_height": 80}).l0 == 0.0075
    with pytest.raises(ConfigError, match="sets l0 from its own parameters"):
        build_config("dam_break_pressure", {"l0": 0.01})
    with pytest.raises(ConfigError, match="particles_per_height"):
        build_config("dam_break_pressure", {"particles_per_height": 2})


def test_experiment_scored_against_itself():
    ref = buchner_p1()
    rho, g, H = 1000.0, 9.81, 0.6
    t = ref["t_nd"] / math.sqrt(g / H)
    metrics = pressure_metrics(t, ref["p_nd"] * rho * g * H, H, g, rho)
    # Zero but for [2, 2.03], before its first point, where the run's curve starts from (0, 0).
    assert metrics["p1_mad_2_7"] == pytest.approx(0.0, abs=1e-5)
    for key in ("arrival", "first_peak", "impact_impulse", "mean_3_5", "second_peak",
                "second_peak_t"):
        assert metrics[f"p1_{key}"] == pytest.approx(metrics[f"experiment_{key}"])
    # The experiment's figures, as read off its 98 points.
    assert metrics["experiment_arrival"] == pytest.approx(2.491, abs=1e-3)
    assert metrics["experiment_first_peak"] == pytest.approx(0.687, abs=1e-3)
    assert metrics["experiment_second_peak_t"] == pytest.approx(5.833, abs=1e-3)


def test_curve_metrics_of_a_known_curve():
    t = np.linspace(0, 7, 7001)
    p = np.where(t > 2.5, 0.5, 0.0) + np.where(np.abs(t - 2.6) < 0.05, 0.3, 0.0)
    p = p + np.where(np.abs(t - 6.0) < 0.05, 0.4, 0.0)
    m = curve_metrics(t, p)
    assert m["arrival"] == pytest.approx(2.501, abs=1e-3)
    assert m["first_peak"] == pytest.approx(0.8)
    # 0.5 over the span of 1 after the arrival, and the 0.1-wide step of 0.3 in it.
    assert m["impact_impulse"] == pytest.approx(0.5 + 0.03, abs=1e-3)
    assert m["mean_3_5"] == pytest.approx(0.5)
    assert m["second_peak"] == pytest.approx(0.9) and abs(m["second_peak_t"] - 6.0) < 0.05
    short = curve_metrics(t[t < 4], p[t < 4])
    assert np.isnan(short["mean_3_5"]) and np.isnan(short["second_peak"])
    # Stopped inside the unit after the arrival: the impact's peak and impulse are unknown.
    inside = curve_metrics(t[t < 3.0], p[t < 3.0])
    assert inside["arrival"] == m["arrival"]
    assert np.isnan(inside["first_peak"]) and np.isnan(inside["impact_impulse"])


def test_noise_is_the_swing_about_the_running_mean():
    t = np.linspace(0.0, 7.0, 70_001)
    # A smooth curve has no noise; a swing of amplitude a about it has RMS a / sqrt(2).
    smooth = 1.0 + 0.2 * np.sin(t)
    assert noise(t, smooth, 3.0, 5.0) == pytest.approx(0.0, abs=2e-4)
    swing = smooth + 0.5 * np.sin(2 * np.pi * t / 0.01)
    assert noise(t, swing, 3.0, 5.0) == pytest.approx(0.5 / math.sqrt(2), rel=1e-2)
    # Step-to-step alternation (+a, -a), as a pressure that flips every step.
    steps = np.linspace(0.0, 7.0, 7001)
    flipping = 0.8 + 0.3 * (-1.0) ** np.arange(len(steps))
    assert noise(steps, flipping, 3.0, 5.0) == pytest.approx(0.3, rel=2e-2)


@pytest.mark.parametrize("length", [0.03, 0.075, 0.13])
def test_the_period_is_that_of_the_swing(length):
    t = np.linspace(0.0, 7.0, 20_001)
    rng = np.random.default_rng(4)
    swing = 1.0 + 0.2 * np.sin(t) + 0.1 * np.sin(2 * np.pi * t / length + 0.3)
    swing += 0.01 * rng.normal(size=len(t))
    assert period(t, swing, 3.0, 5.0) == pytest.approx(length, abs=0.004)
    # A curve with no swing about its running mean has no period.
    assert math.isnan(period(t, 1.0 + 0.2 * np.sin(t), 3.0, 5.0))


def test_converged_curve_scored_against_itself_and_the_peers():
    rho, g, H = 1000.0, 9.81, 0.6
    def score(curve):
        return pressure_metrics(curve["t_nd"] / math.sqrt(g / H), curve["p_nd"] * rho * g * H,
                                H, g, rho)
    itself = score(converged_p1())
    assert itself["p1_mad_converged"] == pytest.approx(0.0, abs=1e-12)
    for key in ("arrival", "impact_impulse", "mean_3_5", "noise_3_5"):
        assert itself[f"p1_{key}"] == pytest.approx(itself[f"converged_{key}"])
    # The peer's figures as published (TrixiParticles EDAC, 40 and 80 particles per height).
    coarse, fine = score(peer_p1("edac", 40)), score(peer_p1("edac", 80))
    assert coarse["p1_mad_converged"] == pytest.approx(0.117, abs=2e-3)
    assert fine["p1_mad_converged"] == pytest.approx(0.049, abs=2e-3)
    assert itself["converged_mean_3_5"] == pytest.approx(1.013, abs=2e-3)
    assert itself["converged_impact_impulse"] == pytest.approx(1.593, abs=2e-3)
    assert fine["p1_noise_3_5"] < coarse["p1_noise_3_5"]


def test_short_run_writes_the_sensor_and_keeps_every_particle():
    result = simulate(build_config("dam_break_pressure",
                                   {"particles_per_height": 10, "t_end": 0.05}))
    assert result.ok, result.status
    assert "sensor_p1" in result.timeseries
    assert (result.timeseries["sensor_p1"] == 0.0).all()  # the wave has not arrived
    assert result.metrics["particles_removed"] == 0
    assert np.isnan(result.metrics["p1_mad_2_7"])


def test_every_sensor_gets_its_own_figures():
    """A second reading of P1's segment is scored like P1, under its own name."""
    config = build_config("dam_break_pressure", {
        "sensors": "p1:right:0.006:0.0084;fit:right:0.006:0.0084:linear_fit:2.1:9"})
    setup = build_stepper(config).setup
    ref = converged_p1()
    rho_g_H = config.rho * config.g * 0.6
    series = pd.DataFrame({"t": ref["t_nd"] / math.sqrt(config.g / 0.6),
                           "sensor_p1": ref["p_nd"] * rho_g_H,
                           "sensor_fit": 0.5 * ref["p_nd"] * rho_g_H, "n_removed": 0})
    metrics = setup.metrics(series, setup.particles)
    assert metrics["p1_mad_converged"] == pytest.approx(0.0, abs=1e-12)
    assert metrics["fit_mean_3_5"] == pytest.approx(0.5 * metrics["p1_mean_3_5"])
    half = mean_abs_difference(ref["t_nd"], 0.5 * ref["p_nd"], ref["t_nd"], ref["p_nd"],
                               (2.4, 6.4))
    assert metrics["fit_mad_converged"] == pytest.approx(half, rel=1e-9)
    assert "fit_experiment_arrival" not in metrics and "fit_arrival" in metrics
