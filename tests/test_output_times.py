"""Output times do not change the physics: snapshots and t_end are interpolated between
the steps around them, never reached by a shortened step (stepper.run_steps)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lagbench.config import build_config
from lagbench.particles import FLUID, ParticleSet
from lagbench.simulation import build_stepper, simulate
from lagbench.stepper import interpolate


def run(overrides, snapshots=True):
    config = build_config("dam_break", overrides)
    stepper = build_stepper(config)
    if not snapshots:
        stepper.setup.snapshot_times = ()
    return simulate(config, stepper=stepper)


def test_interpolation_follows_origin_and_periodic_images():
    before = ParticleSet(np.array([[0.1, 0.0], [0.95, 0.0], [0.5, 0.5]]), np.zeros((3, 2)),
                         np.full(3, FLUID), np.full(3, -1), np.array([0.0, 2.0, 4.0]))
    # Particle 0 was taken out; particle 1 crossed the periodic side at x = 1.
    after = ParticleSet(np.array([[0.05, 0.0], [0.7, 0.5]]), np.ones((2, 2)),
                        np.full(2, FLUID), np.full(2, -1), np.array([4.0, 8.0]),
                        origin=np.array([1, 2]))
    mid = interpolate(before, after, 0.5, box=np.array([1.0, 1.0]))
    np.testing.assert_allclose(mid.position, [[0.0, 0.0], [0.6, 0.5]], atol=1e-12)
    np.testing.assert_allclose(mid.velocity, 0.5)
    np.testing.assert_allclose(mid.pressure, [3.0, 6.0])
    assert list(mid.origin) == [1, 2]
    assert interpolate(before, after, 1.0) is after


def test_snapshot_times_leave_the_steps_alone():
    overrides = {"l0": 0.0146, "t_end": 0.12}
    with_times, without = run(overrides), run(overrides, snapshots=False)
    pd.testing.assert_frame_equal(with_times.timeseries, without.timeseries)
    assert [s.t for s in with_times.snapshots] == [0.0, 0.05, 0.1, 0.12]
    assert [s.t for s in without.snapshots] == [0.0, 0.12]
    assert [s.label for s in with_times.snapshots][-1] == "final"
    # The 0.05 s snapshot lies between the two steps around it.
    series, snap = with_times.timeseries, with_times.snapshots[1]
    k = int(np.searchsorted(series["t"], 0.05))
    assert series["t"][k - 1] < 0.05 <= series["t"][k]
    # Every step is the Courant step: none is cut short to land (the step before the
    # first one had u = 0, so its step is dt_max).
    courant = np.minimum(1e-3, 0.2 * 0.0146 / series["u_max"].shift(1).fillna(0.0))
    np.testing.assert_allclose(series["dt"], np.where(series["u_max"].shift(1).isna(), 1e-3,
                                                      courant), rtol=1e-12)
    assert np.isfinite(snap.position).all()


@pytest.mark.slow
def test_seed_dam_break_with_and_without_figure2_times():
    """The seed run with the Figure 2 snapshot times and without: the same front and height
    errors (within 0.2 percentage points), and the sensors show no jump at an output time
    that the steps around it do not also show."""
    with_times, without = run({}), run({}, snapshots=False)
    assert with_times.ok and without.ok
    for key in ("front_error_mean_rel", "height_error_mean_rel", "height_error_tau_le_2_5"):
        assert abs(with_times.metrics[key] - without.metrics[key]) <= 0.002, key
    series = with_times.timeseries
    pd.testing.assert_frame_equal(series, without.timeseries)
    t = series["t"].to_numpy()
    # With the density source p ~ 1/dt^2, so a step cut to land would jump by far more than
    # its neighbours; an ordinary step's jump can be the largest of its neighbourhood, but
    # it is not twice the largest of the 40 steps around it.
    for column in ("sensor_s1", "sensor_s3"):
        jumps = np.abs(np.diff(series[column].to_numpy()))
        for output in with_times.config.scene_object().build(with_times.config).snapshot_times:
            k = int(np.searchsorted(t, output)) - 1  # jumps[k]: the step reaching the output
            around = np.r_[jumps[max(0, k - 20):k], jumps[k + 1:k + 21]]
            assert jumps[k] <= 2 * around.max() + 1e-9, (column, output)
