"""Wall-pressure sensors: a segment of a tank wall, read the way an experiment reads one.

A sensor is declared by a name, the wall it sits on (``left``, ``right`` or ``floor``), the
position of its centre along that wall (m: height above the floor face for a side wall,
distance from the left wall face for the floor) and its length (m), and optionally how it
reads (below; by default the scene's :class:`Reading`). Written as text (a scene parameter,
``--set sensors=...``)::

    name:wall:centre:length[:reading[:support[:points]]][;...]

with ``reading`` ``linear_fit`` or ``kernel``, ``support`` in l0 and ``points`` a whole
number. It reads the mean, over its points spread evenly along the segment (at the centres
of equal parts), of the pressure reconstructed at each point of the wall face from the fluid
particles within the support of it. Every step it is one column ``sensor_<name>`` (Pa) of
the time series. Neither reading filters in time.

``kernel``, the references' reading (TrixiParticles.jl's validation of this dam break after
De Courcy et al. 2024; reference_data/README.md): at each point the Shepard-normalised kernel
interpolation sum_j max(p_j, 0) V_j W_j / sum_j V_j W_j over the fluid particles, W the
Wendland C2 kernel of support ``support`` l0 (V_j = l0^d for every particle: the volumes
cancel). Each particle's pressure is clipped at zero before the sum, as the reference's
interpolation does, so the reading is never negative. Its default on dam_break_pressure is
10 points and a support of 4 l0: a smoothing length twice the spacing, with the kernel's
support twice its smoothing length. Next to the floor the kernel sees the fluid above the
point only, and reads the pressure at its neighbours' weighted centre: on the hydrostatic
field it reads low by at most rho g times 0.2122 of the support (a point on the floor), an
error of first order in l0; at P1 and H/40 it reads 0.57, 1.07 and 1.58 % of rho g H low
with supports of 2, 3 and 4 l0 (tests/test_sensors.py).

``linear_fit`` (the default elsewhere): a kernel interpolation corrected to first order: a
weighted linear least-squares fit p(x) = a + b . (x - x_s) through the fluid particles'
pressures, with the Wendland C2 weight of the distance, read at the point (a), over the
run's weighting radius and 9 points unless the sensor says otherwise. The first-order
correction matters because a point on a wall sees fluid on one side only: the plain
(Shepard) kernel average then reads the pressure at the weighted centre of its neighbours,
away from the point. On the hydrostatic tank (40 spacings deep) a point 0.1 spacing above
the floor at a side wall reads 1.1 % low that way, the segment 0-2 spacings 0.3 % low; the
linear fit reproduces the hydrostatic field exactly. Where the fit is ill-conditioned (fewer
than three neighbours, or all on one line) the point falls back to the Shepard average.

Both are the same for every strategy, so that a sensor compares the strategies' pressure
fields and not their reconstructions; the run's own approximation would make the probe part
of what is compared. A point with no fluid within the support is dry and reads 0 (the free
surface's gauge pressure).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled.wall_probes import kernel_average_at, reconstruct_at
from ..errors import ConfigError

WALLS = ("left", "right", "floor")
READINGS = ("linear_fit", "kernel")
SAMPLES = 9
"""Points along a sensor's segment at which the linear fit is read and averaged."""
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
    reading: str | None = None
    support: float | None = None
    """In l0."""
    points: int | None = None
    """None: the scene's :class:`Reading` says."""


@dataclass(frozen=True)
class Reading:
    """How a sensor reads, where it does not say itself: ``method`` (one of READINGS), the
    ``support`` of its kernel in l0, the number of ``points`` along its segment."""

    method: str = "linear_fit"
    support: float = 2.1
    points: int = SAMPLES


@dataclass(frozen=True)
class Wall:
    """A wall face as a segment: from ``start`` along the unit ``direction`` for ``extent``
    metres."""

    start: np.ndarray
    direction: np.ndarray
    extent: float


def parse_sensors(text: str) -> tuple[Sensor, ...]:
    """Sensors from ``name:wall:centre:length[:reading[:support[:points]]];...`` (empty
    text: none)."""
    sensors = []
    for item in filter(None, (part.strip() for part in str(text).split(";"))):
        fields = [f.strip() for f in item.split(":")]
        if not 4 <= len(fields) <= 7 or not fields[0]:
            raise ConfigError(
                f"sensor {item!r} must be written name:wall:centre:length[:reading[:support"
                "[:points]]] (metres, l0), e.g. p1:right:0.006:0.0084 or "
                "p1:right:0.006:0.0084:kernel:4:10"
            )
        name, wall, centre, length = fields[:4]
        if wall not in WALLS:
            raise ConfigError(f"sensor {name!r}: unknown wall {wall!r}; accepted: "
                              f"{', '.join(WALLS)}")
        # An empty optional field leaves it to the scene's Reading (format_sensors writes one
        # before a field that is set).
        reading, support, points = (fields[4:] + ["", "", ""])[:3]
        try:
            centre_m, length_m = float(centre), float(length)
            support = float(support) if support else None
            points = int(points) if points else None
        except ValueError:
            raise ConfigError(
                f"sensor {name!r}: centre, length and support must be numbers, points a whole "
                f"number, got {':'.join(fields[2:])!r}"
            ) from None
        sensors.append(Sensor(name, wall, centre_m, length_m, reading or None, support, points))
    names = [s.name for s in sensors]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ConfigError(f"sensor names must differ; {duplicated[0]!r} is used twice")
    return tuple(sensors)


def format_sensors(sensors: tuple[Sensor, ...]) -> str:
    """The text :func:`parse_sensors` reads back into ``sensors``."""
    def text(s: Sensor) -> str:
        extra = [s.reading or "", "" if s.support is None else f"{s.support:g}",
                 "" if s.points is None else str(s.points)]
        while extra and not extra[-1]:
            extra.pop()
        return ":".join([s.name, s.wall, f"{s.centre:g}", f"{s.length:g}", *extra])

    return ";".join(text(s) for s in sensors)


def resolved(sensor: Sensor, default: Reading) -> Sensor:
    """``sensor`` with every reading field set, from ``default`` where it sets none."""
    return Sensor(sensor.name, sensor.wall, sensor.centre, sensor.length,
                  sensor.reading or default.method,
                  default.support if sensor.support is None else sensor.support,
                  default.points if sensor.points is None else sensor.points)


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
    """Refuse a sensor of no length, one not wholly on its wall, and (once resolved) one
    whose reading is unknown or whose support or point count is not positive."""
    for s in sensors:
        if not (np.isfinite(s.length) and s.length > 0):
            raise ConfigError(f"sensor {s.name!r}: length must be positive (m), got {s.length:g}")
        if s.reading is not None and s.reading not in READINGS:
            raise ConfigError(f"sensor {s.name!r}: unknown reading {s.reading!r}; accepted: "
                              f"{', '.join(READINGS)}")
        if s.support is not None and not (np.isfinite(s.support) and s.support > 0):
            raise ConfigError(f"sensor {s.name!r}: support must be positive (l0), got "
                              f"{s.support:g}")
        if s.points is not None and not s.points > 0:
            raise ConfigError(f"sensor {s.name!r}: points must be a positive whole number, "
                              f"got {s.points}")
        extent = walls[s.wall].extent
        low, high = s.centre - 0.5 * s.length, s.centre + 0.5 * s.length
        if not (np.isfinite(s.centre) and low >= -1e-12 and high <= extent + 1e-12):
            raise ConfigError(
                f"sensor {s.name!r}: the segment {low:g}..{high:g} m is not on the {s.wall} "
                f"wall, which runs 0..{extent:g} m"
            )


def sample_points(sensor: Sensor, wall: Wall, count: int = SAMPLES) -> np.ndarray:
    """``count`` points at the centres of equal parts of the segment, on the wall face."""
    offsets = sensor.centre + sensor.length * ((np.arange(count) + 0.5) / count - 0.5)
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
    """The sensors of one scene, with their sample points fixed on the walls and their
    readings resolved against ``default`` (supports in l0 of ``l0``)."""

    def __init__(self, sensors: tuple[Sensor, ...], walls: dict[str, Wall], l0: float,
                 default: Reading):
        check_sensors(sensors, walls)
        self.sensors = tuple(resolved(s, default) for s in sensors)
        check_sensors(self.sensors, walls)
        self.l0 = l0
        self.points = {s.name: sample_points(s, walls[s.wall], s.points) for s in self.sensors}

    def columns(self) -> list[str]:
        return [f"sensor_{s.name}" for s in self.sensors]

    def read(self, particles) -> dict[str, float]:
        """``{"sensor_<name>": Pa}`` for every sensor, from the fluid particles."""
        out = {}
        for s in self.sensors:
            points, support = self.points[s.name], s.support * self.l0
            if s.reading == "kernel":
                values = kernel_average_at(
                    points, np.ascontiguousarray(particles.position, dtype=float),
                    np.ascontiguousarray(particles.pressure, dtype=float),
                    np.asarray(particles.fluid, dtype=bool), float(support))
            else:
                values = reconstruct(points, particles.position, particles.pressure, support,
                                     particles.fluid)
            out[f"sensor_{s.name}"] = float(values.mean())
        return out

    def observing(self, observe):
        """``observe`` (a Setup's) with the sensor readings added to what it returns."""

        def observe_with_sensors(particles, fluid_neighbours):
            values = observe(particles, fluid_neighbours) if observe is not None else {}
            return {**values, **self.read(particles)}

        return observe_with_sensors
