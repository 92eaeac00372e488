"""Wall-pressure sensors: a segment of a tank wall, read the way an experiment reads one.

A sensor is declared by a name, the wall it sits on (``left``, ``right`` or ``floor``), the
position of its centre along that wall (m: height above the floor face for a side wall,
distance from the left wall face for the floor) and its length (m). Written as text (a
scene parameter, ``--set sensors=...``)::

    name:wall:centre:length[;name:wall:centre:length...]

It reads the mean, over ``SAMPLES`` points spread evenly along the segment, of the pressure
reconstructed at each point of the wall face from the fluid particles within ``radius``
of it. Every step it is one column ``sensor_<name>`` (Pa) of the time series.

The reconstruction is a kernel interpolation corrected to first order: a weighted linear
least-squares fit p(x) = a + b . (x - x_s) through the fluid particles' pressures, with the
Wendland C2 weight of the distance, read at the point (a). It is the same for every
strategy, so that a sensor compares the strategies' pressure fields and not their
reconstructions; the run's own approximation would make the probe part of what is
compared. The first-order correction matters because a point on a wall sees fluid on one
side only: the plain (Shepard) kernel average then reads the pressure at the weighted
centre of its neighbours, away from the point. On the hydrostatic tank (40 spacings deep)
a point 0.1 spacing above the floor at a side wall reads 1.1 % low that way, the segment
0-2 spacings 0.3 % low; the linear fit reproduces the hydrostatic field exactly. Where the
fit is ill-conditioned (fewer than three neighbours, or all on one line) the point falls
back to the Shepard average; a point with no fluid within the radius is dry and reads 0
(the free surface's gauge pressure).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled.wall_probes import reconstruct_at
from ..errors import ConfigError

WALLS = ("left", "right", "floor")
SAMPLES = 9
"""Points along a sensor's segment at which the pressure is reconstructed and averaged."""
CONDITION_LIMIT = 1e8
"""Largest condition number of the fit's normal matrix for the linear reconstruction."""


@dataclass(frozen=True)
class Sensor:
    name: str
    wall: str
    centre: float
    """Position of the centre along the wall (m), from the floor face or the left face."""
    length: float
    """Length of the segment (m)."""


@dataclass(frozen=True)
class Wall:
    """A wall face as a segment: from ``start`` along the unit ``direction`` for ``extent``
    metres."""

    start: np.ndarray
    direction: np.ndarray
    extent: float


def parse_sensors(text: str) -> tuple[Sensor, ...]:
    """Sensors from ``name:wall:centre:length;...`` (empty text: none)."""
    sensors = []
    for item in filter(None, (part.strip() for part in str(text).split(";"))):
        fields = [f.strip() for f in item.split(":")]
        if len(fields) != 4 or not fields[0]:
            raise ConfigError(
                f"sensor {item!r} must be written name:wall:centre:length (metres), e.g. "
                "p1:right:0.006:0.0084"
            )
        name, wall, centre, length = fields
        if wall not in WALLS:
            raise ConfigError(f"sensor {name!r}: unknown wall {wall!r}; accepted: "
                              f"{', '.join(WALLS)}")
        try:
            centre_m, length_m = float(centre), float(length)
        except ValueError:
            raise ConfigError(
                f"sensor {name!r}: centre and length must be numbers (m), got {centre!r}, "
                f"{length!r}"
            ) from None
        sensors.append(Sensor(name, wall, centre_m, length_m))
    names = [s.name for s in sensors]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ConfigError(f"sensor names must differ; {duplicated[0]!r} is used twice")
    return tuple(sensors)


def format_sensors(sensors: tuple[Sensor, ...]) -> str:
    """The text :func:`parse_sensors` reads back into ``sensors``."""
    return ";".join(f"{s.name}:{s.wall}:{s.centre:g}:{s.length:g}" for s in sensors)


def tank_walls(left_face: float, right_face: float, floor: float, wall_height: float,
               ) -> dict[str, Wall]:
    """The three faces of a rectangular tank (see scenes/tank.py for where they are)."""
    up, across = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    return {
        "left": Wall(np.array([left_face, floor]), up, wall_height),
        "right": Wall(np.array([right_face, floor]), up, wall_height),
        "floor": Wall(np.array([left_face, floor]), across, right_face - left_face),
    }


def check_sensors(sensors: tuple[Sensor, ...], walls: dict[str, Wall]) -> None:
    """Refuse a sensor of no length or one not wholly on its wall."""
    for s in sensors:
        if not (np.isfinite(s.length) and s.length > 0):
            raise ConfigError(f"sensor {s.name!r}: length must be positive (m), got {s.length:g}")
        extent = walls[s.wall].extent
        low, high = s.centre - 0.5 * s.length, s.centre + 0.5 * s.length
        if not (np.isfinite(s.centre) and low >= -1e-12 and high <= extent + 1e-12):
            raise ConfigError(
                f"sensor {s.name!r}: the segment {low:g}..{high:g} m is not on the {s.wall} "
                f"wall, which runs 0..{extent:g} m"
            )


def sample_points(sensor: Sensor, wall: Wall) -> np.ndarray:
    """``SAMPLES`` points at the centres of equal parts of the segment, on the wall face."""
    offsets = sensor.centre + sensor.length * ((np.arange(SAMPLES) + 0.5) / SAMPLES - 0.5)
    return wall.start + offsets[:, None] * wall.direction


def reconstruct(points: np.ndarray, position: np.ndarray, pressure: np.ndarray,
                radius: float, fluid: np.ndarray | None = None) -> np.ndarray:
    """The pressure at each of ``points`` from the particles at ``position`` (those of
    ``fluid``, or all; see the module docstring: a weighted linear fit, Shepard where it
    cannot be made, 0 when dry)."""
    fluid = np.ones(len(position), dtype=bool) if fluid is None else fluid
    return reconstruct_at(
        np.ascontiguousarray(points, dtype=float), np.ascontiguousarray(position, dtype=float),
        np.ascontiguousarray(pressure, dtype=float), np.asarray(fluid, dtype=bool),
        float(radius), CONDITION_LIMIT,
    )


class SensorArray:
    """The sensors of one scene, with their sample points fixed on the walls."""

    def __init__(self, sensors: tuple[Sensor, ...], walls: dict[str, Wall], radius: float):
        check_sensors(sensors, walls)
        self.sensors = sensors
        self.radius = radius
        self.points = {s.name: sample_points(s, walls[s.wall]) for s in sensors}

    def columns(self) -> list[str]:
        return [f"sensor_{s.name}" for s in self.sensors]

    def read(self, particles) -> dict[str, float]:
        """``{"sensor_<name>": Pa}`` for every sensor, from the fluid particles."""
        if not self.sensors:
            return {}
        return {
            f"sensor_{name}": float(reconstruct(
                points, particles.position, particles.pressure, self.radius,
                particles.fluid).mean())
            for name, points in self.points.items()
        }

    def observing(self, observe):
        """``observe`` (a Setup's) with the sensor readings added to what it returns."""

        def observe_with_sensors(particles, fluid_neighbours):
            values = observe(particles, fluid_neighbours) if observe is not None else {}
            return {**values, **self.read(particles)}

        return observe_with_sensors
