"""Wall-pressure sensors: declaration, refusal of bad ones, and the reconstruction on the
hydrostatic field it must reproduce."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.scenes.sensors import (
    Sensor,
    SensorArray,
    format_sensors,
    parse_sensors,
    reconstruct,
    tank_walls,
)
from lagbench.simulation import build_stepper

WALLS = tank_walls(0.0, 1.0, 0.0, 0.5)


def test_text_round_trip():
    sensors = parse_sensors("a:right:0.006:0.0084; b:floor:0.5:0.1")
    assert sensors == (Sensor("a", "right", 0.006, 0.0084), Sensor("b", "floor", 0.5, 0.1))
    assert parse_sensors(format_sensors(sensors)) == sensors
    assert parse_sensors("") == ()


@pytest.mark.parametrize("text, message", [
    ("a:right:0.6:0.01", "not on the right wall"),
    ("a:floor:-0.1:0.1", "not on the floor wall"),
    ("a:right:0.1:0", "length must be positive"),
    ("a:right:0.1:-0.01", "length must be positive"),
    ("a:roof:0.1:0.01", "unknown wall"),
    ("a:right:0.1", "name:wall:centre:length"),
    ("a:right:x:0.01", "must be numbers"),
    ("a:left:0.1:0.01;a:right:0.1:0.01", "used twice"),
])
def test_bad_sensors_are_refused(text, message):
    with pytest.raises(ConfigError, match=message):
        SensorArray(parse_sensors(text), WALLS, 0.02)


@pytest.mark.parametrize("sensors", ["x:right:0.5:0.01", "x:left:0.01:0"])
def test_cli_refuses_a_bad_sensor_in_one_line(tmp_path, sensors):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "lagbench", "run", "dam_break", "--set", f"sensors={sensors}",
         "--out", str(out)], capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "sensor 'x'" in proc.stderr
    assert not out.exists()


def hydrostatic_stepper(sensors):
    config = build_config("hydrostatic", {"sensors": sensors})
    stepper = build_stepper(config)
    ps = stepper.ps
    floor, H = 0.5 * config.l0, stepper.setup.info["H"]
    # The field the tank must hold at rest, on every fluid particle.
    ps.pressure[:] = np.where(ps.fluid, config.rho * config.g * (floor + H - ps.position[:, 1]),
                              0.0)
    return config, stepper, floor, H


def test_hydrostatic_field_is_read_exactly_on_walls_and_floor():
    sensors = "s1:right:0.0073:0.0146;s3:left:0.0219:0.0146;mid:right:0.15:0.02;f:floor:0.07:0.05"
    config, stepper, floor, H = hydrostatic_stepper(sensors)
    readings = stepper.setup.observe(stepper.ps, np.zeros(stepper.ps.n))
    rho_g = config.rho * config.g
    for s in parse_sensors(sensors):
        exact = rho_g * (H if s.wall == "floor" else H - s.centre)
        assert readings[f"sensor_{s.name}"] == pytest.approx(exact, rel=1e-9)


def test_shepard_average_is_biased_at_the_floor_corner():
    """Why the first-order correction: a plain kernel average 0.1 l0 above the floor reads
    the pressure at its neighbours' centre, inside the fluid (1.1 % low); the fit does not."""
    config, stepper, floor, H = hydrostatic_stepper("s1:right:0.0073:0.0001")
    ps, l0 = stepper.ps, config.l0
    point = np.array([[(20 + 0.5) * l0, floor + 0.1 * l0]])
    fluid = ps.fluid
    x, p = ps.position[fluid], ps.pressure[fluid]
    exact = config.rho * config.g * (H - 0.1 * l0)
    radius = config.radius * l0
    r = np.sqrt(((x - point) ** 2).sum(axis=1))
    w = np.clip(1 - r / radius, 0, None) ** 4 * (1 + 4 * np.clip(r / radius, 0, 1))
    shepard = (w @ p) / w.sum()
    assert shepard / exact - 1 < -0.005
    assert reconstruct(point, x, p, radius)[0] == pytest.approx(exact, rel=1e-9)


def test_dry_sensor_reads_zero_and_dam_break_writes_columns():
    config = build_config("dam_break", {"t_end": 0.01, "l0": 0.0146})
    stepper = build_stepper(config)
    readings = stepper.setup.observe(stepper.ps, np.zeros(stepper.ps.n))
    # The column stands at the left wall: the right wall is dry.
    assert readings["sensor_s1"] == 0.0 and readings["sensor_s3"] == 0.0
