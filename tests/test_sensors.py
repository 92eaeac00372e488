"""Wall-pressure sensors: declaration, refusal of bad ones, and the reconstruction on the
hydrostatic field it must reproduce."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.cli import main
from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.particles import FLUID, ParticleSet, lattice
from lagbench.scenes.sensors import (
    Reading,
    Sensor,
    SensorArray,
    format_sensors,
    parse_sensors,
    reconstruct,
    tank_walls,
)
from lagbench.simulation import build_stepper

WALLS = tank_walls(0.0, 1.0, 0.0, 0.5)
KERNEL = Reading("kernel", 4.0, 10)


def test_text_round_trip():
    sensors = parse_sensors("a:right:0.006:0.0084; b:floor:0.5:0.1; c:left:0.1:0.01:kernel:3:7;"
                            "d:left:0.2:0.01::2.5")
    assert sensors == (Sensor("a", "right", 0.006, 0.0084), Sensor("b", "floor", 0.5, 0.1),
                       Sensor("c", "left", 0.1, 0.01, "kernel", 3.0, 7),
                       Sensor("d", "left", 0.2, 0.01, None, 2.5))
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
    ("a:right:0.1:0.01:kernel:0", "support must be positive"),
    ("a:right:0.1:0.01:kernel:-2", "support must be positive"),
    ("a:right:0.1:0.01:kernel:2:0", "points must be a positive whole number"),
    ("a:right:0.1:0.01:kernel:2:1.5", "points a whole number"),
    ("a:right:0.1:0.01:spline", "unknown reading"),
    ("a:right:0.1:0.01:kernel:2:3:4", "name:wall:centre:length"),
])
def test_bad_sensors_are_refused(text, message):
    with pytest.raises(ConfigError, match=message):
        SensorArray(parse_sensors(text), WALLS, 0.01, KERNEL)


@pytest.mark.parametrize("default, message", [
    (Reading("kernel", 0.0, 10), "support must be positive"),
    (Reading("kernel", 4.0, 0), "points must be a positive"),
    (Reading("nearest", 4.0, 10), "unknown reading"),
])
def test_bad_default_readings_are_refused(default, message):
    with pytest.raises(ConfigError, match=message):
        SensorArray(parse_sensors("a:right:0.1:0.01"), WALLS, 0.01, default)


@pytest.mark.parametrize("scene, settings", [
    ("dam_break", ["sensors=x:right:0.5:0.01"]),
    ("dam_break", ["sensors=x:left:0.01:0"]),
    ("dam_break_pressure", ["sensors=x:right:0.006:0.0084", "sensor_support=0"]),
    ("dam_break_pressure", ["sensors=x:right:0.006:0.0084:kernel:2:0"]),
])
def test_cli_refuses_a_bad_sensor_in_one_line(tmp_path, capsys, scene, settings):
    # In process: tests/test_cli.py runs `python -m lagbench` on bad input end to end.
    out = tmp_path / "run"
    sets = [arg for setting in settings for arg in ("--set", setting)]
    assert main(["run", scene, *sets, "--out", str(out)]) == 2
    stderr = capsys.readouterr().err
    assert len(stderr.strip().splitlines()) == 1 and "sensor 'x'" in stderr
    assert stderr.startswith("lagbench: error: ")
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


def lattice_tank(l0: float, depth: float = 0.6, width: float = 0.3) -> ParticleSet:
    """Fluid on the nodes (i + 1/2, j + 1/2) l0 of a tank whose left wall face is x = 0,
    right wall face x = width, floor y = 0, at p = rho g (depth - y)."""
    nodes = lattice((round(width / l0), round(depth / l0)), l0, (0.5 * l0, 0.5 * l0))
    ps = ParticleSet.block(nodes, FLUID)
    ps.pressure = 1000.0 * 9.81 * (depth - nodes[:, 1])
    return ps


def kernel_reading(ps: ParticleSet, l0: float, sensor: str, support: float = 4.0) -> float:
    walls = tank_walls(0.0, 0.3, 0.0, 1.0)
    array = SensorArray(parse_sensors(sensor), walls, l0, Reading("kernel", support, 10))
    return next(iter(array.read(ps).values()))


@pytest.mark.parametrize("support", [2.0, 3.0, 4.0])
def test_kernel_reading_of_the_hydrostatic_field_at_p1(support):
    """The references' reading of P1 (8.4 mm centred 6 mm above the floor) on the
    hydrostatic field, whose mean over the face is rho g (H - 6 mm). Next to the floor the
    kernel sees fluid above the point only and reads the pressure at its neighbours'
    weighted centre: low, by no more than rho g times the height of that centre, which is
    at most 0.2122 of the support (a point on the floor: 2 int r^2 W / (pi int r W) for the
    Wendland C2 kernel). Measured at H/40: 0.57, 1.07, 1.58 % of rho g H for supports 2, 3,
    4 l0. As l0 halves it falls by more than half (first order, and faster once the
    support no longer reaches the floor from the fixed segment)."""
    rho_g, H, sensor = 1000.0 * 9.81, 0.6, "p1:right:0.006:0.0084"
    exact = rho_g * (H - 0.006)
    errors = []
    for l0 in (H / 40, H / 80, H / 160):
        reading = kernel_reading(lattice_tank(l0), l0, sensor, support)
        assert 0 < exact - reading < 0.2122 * rho_g * support * l0
        errors.append(exact - reading)
    assert errors[1] < 0.6 * errors[0] and errors[2] < 0.6 * errors[1]


def test_kernel_reading_away_from_the_floor_is_the_field():
    """At mid-depth on a side wall the kernel is cut by the wall alone, which moves its
    weighted centre across the field's level lines only by the lattice's asymmetry."""
    rho_g, H, l0 = 1000.0 * 9.81, 0.6, 0.6 / 40
    reading = kernel_reading(lattice_tank(l0), l0, "m:right:0.3:0.0084")
    assert reading == pytest.approx(rho_g * (H - 0.3), rel=2e-3)


def test_kernel_reading_clips_negative_pressures_and_dry_reads_zero():
    l0 = 0.6 / 40
    ps = lattice_tank(l0)
    ps.pressure[:] = -500.0
    assert kernel_reading(ps, l0, "p1:right:0.006:0.0084") == 0.0
    # Half the particles in tension: the Shepard average of max(p, 0), point by point.
    ps = lattice_tank(l0)
    ps.pressure -= ps.pressure.mean()
    point = np.array([[0.3, 0.3]])
    r = np.sqrt(((ps.position - point) ** 2).sum(axis=1)) / (4 * l0)
    w = np.where(r < 1, (1 - np.minimum(r, 1)) ** 4 * (1 + 4 * r), 0.0)
    expected = (w @ np.maximum(ps.pressure, 0)) / w.sum()
    assert expected > 0 > (w @ ps.pressure) / w.sum() - expected
    assert kernel_reading(ps, l0, "m:right:0.3:1e-9:kernel:4:1") == pytest.approx(expected)
    # The column stands at the left wall: the right wall is dry and reads 0.
    dry = lattice_tank(l0, width=0.15)
    assert kernel_reading(dry, l0, "p1:right:0.006:0.0084") == 0.0


def test_dam_break_pressure_reads_p1_with_the_kernel():
    config = build_config("dam_break_pressure")
    assert config.scene_params["sensor_reading"] == "kernel"
    assert (config.scene_params["sensor_support"], config.scene_params["sensor_points"]) == (
        4.0, 10)
    stepper = build_stepper(config)
    readings = stepper.setup.observe(stepper.ps, np.zeros(stepper.ps.n))
    assert readings == {"sensor_p1": 0.0}  # dry at the start
