"""A dam break with a measured wall pressure: Buchner's (2002) experiment as set up by
Marrone et al. (2011).

A water column H = 0.6 m high and 2H wide stands at the left of a tank 5.366 H long, with
side walls ``wall_height`` H tall (3 H by default: nothing leaves the tank, and a particle
that did would be counted in ``particles_removed``). Sensor P1 sits on the right wall,
8.4 mm tall and centred 6 mm above the floor (De Courcy et al. 2024), read as the references
read it: the mean of ``sensor_points`` = 10 points along it, each a Wendland C2 kernel
interpolation of the fluid pressure of support ``sensor_support`` = 4 l0, each particle's
pressure clipped at zero (``sensor_reading = "kernel"``; ``linear_fit`` is the reading of the
other scenes; lagbench.scenes.sensors). The resolution is set
in particles per height, ``particles_per_height`` (40: l0 = H/40, 80 x 40 = 3,200 fluid
particles); l0 follows from it and may not be set directly. The run ends at
t sqrt(g/H) = 7.

Metrics (``pressure_metrics``), in Buchner's variables t sqrt(g/H) and p / (rho g H), each
beside the same figure of the experiment (``experiment_*``):

- ``p1_arrival``: the first time p/(rho g H) exceeds 0.1;
- ``p1_first_peak``: the largest p/(rho g H) within 1 of the arrival (the impact);
- ``p1_impact_impulse``: the integral of p/(rho g H) over t sqrt(g/H) in that same span,
  the impact's pressure impulse. An incompressible model's impact peak grows without bound
  as the resolution refines, while its pressure impulse stays finite (Cooker & Peregrine
  1995); the impulse is the figure of the impact that two models, or a model and an
  experiment whose sensor and air cushion spread the peak, can agree on;
- ``p1_mean_3_5``: the time average over [3, 5] (the plateau after the impact);
- ``p1_second_peak``, ``p1_second_peak_t``: the largest value in [5.5, 6.5] and its time
  (the breaking wave closing on the wall);
- ``p1_noise_3_5``: the RMS over [3, 5] of p minus its centred running mean of width 0.1
  (the mean of the piecewise-linear curve over [t - 0.05, t + 0.05]), at the curve's own
  samples: the step-to-step swing a time filter would hide;
- ``p1_period_3_5``: the period of that swing, twice the lag of the first minimum of its
  autocorrelation (the residual from the running mean on a uniform grid of GRID_POINTS
  over [3, 5]), NaN when that minimum is above -PERIOD_MINIMUM (no oscillation): a period
  that stays put as the spacing, the step or a parameter changes names what sets it;
- ``p1_mad_2_7``: the mean absolute difference from the experiment over [2, 7], in units of
  rho g H, both curves linearly interpolated on a uniform grid of 1,001 points;
- ``p1_mad_converged``: the same difference over [2.4, 6.4] from the converged curve, the
  EDAC simulation of TrixiParticles.jl at 400 particles per height (reference_data/README.md),
  whose figures are given as ``converged_*`` beside the experiment's.

Every other sensor of the scene gets the same figures of its own curve, named after it
(``<name>_mean_3_5``, ``<name>_mad_converged``, ...): a run that also reads P1's segment
with other supports or the linear fit (``--set sensors=...``) says at once how much the
figures depend on the reading.

References
----------
B. Buchner (2002), Green water on ship-type offshore structures, PhD thesis, TU Delft.
S. Marrone, M. Antuono, A. Colagrossi, G. Colicchio, D. Le Touzé, G. Graziani (2011),
delta-SPH model for simulating violent impact flows, CMAME 200, 1526-1542.
A. De Courcy et al. (2024), CMAME 420, 116700 (the sensor's position and size).
M. J. Cooker, D. H. Peregrine (1995), Pressure-impulse theory for liquid impact problems,
J. Fluid Mech. 297, 193-214.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..data.reference import CONVERGED_P1, buchner_p1, converged_p1, peer_p1
from ..errors import ConfigError
from .base import SCENES, ResultsLayout, Setup
from .sensors import Reading, SensorArray, parse_sensors, tank_walls
from .tank import TankGeometry

G = 9.81
T_END_ND = 7.0
TANK_LENGTH = 5.366
"""Tank length in units of H (Marrone et al. 2011)."""
P1 = "p1:right:0.006:0.0084"
ARRIVAL_LEVEL = 0.1
FIRST_PEAK_SPAN = 1.0
PLATEAU = (3.0, 5.0)
SECOND_PEAK = (5.5, 6.5)
COMPARED = (2.0, 7.0)
COMPARED_CONVERGED = (2.4, 6.4)
NOISE_WIDTH = 0.1
GRID_POINTS = 1001
PERIOD_MINIMUM = 0.2
"""How far below zero the autocorrelation's first minimum must reach to count as a period."""


@SCENES.register("dam_break_pressure")
@dataclass(frozen=True)
class DamBreakPressure:
    height: float = 0.6
    """H (m), the column's height; the column is 2H wide."""
    particles_per_height: int = 40
    wall_height: float = 3.0
    """Side wall height in units of H."""
    wall_layers: int = 3
    sensors: str = P1
    """``name:wall:centre:length[:reading[:support[:points]]];...`` (lagbench.scenes.sensors)."""
    sensor_reading: str = "kernel"
    """How a sensor reads unless it says: ``kernel`` (the references') or ``linear_fit``."""
    sensor_support: float = 4.0
    """The reading's kernel support, in l0."""
    sensor_points: int = 10
    """Points along a sensor's segment."""

    run_defaults = {"t_end": T_END_ND / math.sqrt(G / 0.6)}
    results_layout = ResultsLayout(
        required=("t", "sensor_p1"),
        optional={"n_removed": ("particles_removed",)},
        headline=("p1_mad_converged", "p1_arrival", "p1_mean_3_5", "p1_mad_2_7"),
        conventions=(
            "t in s from the release (the curve is taken to start at p = 0 at t = 0); "
            "sensor_p1 (Pa): the pressure on the right wall's segment 1.8-10.2 mm above the "
            "floor's face, the sensor's own average (lagbench and TrixiParticles: the mean "
            "of 10 kernel interpolations of the fluid pressure, clipped at zero, along it); "
            "n_removed: fluid particles that left the tank"),
    )

    def run_values(self) -> dict[str, float]:
        """l0 = height / particles_per_height"""
        if self.particles_per_height < 4 or self.height <= 0:
            raise ConfigError(
                f"particles_per_height must be a whole number >= 4 and height > 0 m, got "
                f"{self.particles_per_height} and {self.height}"
            )
        return {"l0": self.height / self.particles_per_height}

    def geometry(self) -> TankGeometry:
        n = self.particles_per_height
        if self.wall_height < 1.0 or self.wall_layers < 1:
            raise ConfigError(f"wall_height must be >= 1 (H) and wall_layers >= 1, got "
                              f"{self.wall_height} and {self.wall_layers}")
        return TankGeometry(self.height / n, 2 * n, n, int(round(TANK_LENGTH * n)),
                            int(round(self.wall_height * n)), self.wall_layers)

    def particle_count(self, config) -> int:
        return self.geometry().particle_count

    def build(self, config) -> Setup:
        geom = self.geometry()
        l0, H = geom.l0, self.height
        walls = tank_walls(geom.left_face, geom.right_face, geom.floor, geom.wall_rows * l0)
        reading = Reading(self.sensor_reading, self.sensor_support, self.sensor_points)
        sensors = SensorArray(parse_sensors(self.sensors), walls, l0, reading)
        rho_g_H = config.rho * config.g * H
        names = [s.name for s in sensors.sensors]

        def metrics(series, particles):
            out = {}
            # Another code's results (lagbench score) may carry P1 alone.
            for name in (n for n in names if f"sensor_{n}" in series):
                figures = pressure_metrics(series["t"], series[f"sensor_{name}"], H, config.g,
                                           config.rho)
                if name == "p1":
                    out.update(figures)
                else:
                    out.update({f"{name}_{k[3:]}": v for k, v in figures.items()
                                if k.startswith("p1_")})
            out["particles_removed"] = (int(series["n_removed"].iloc[-1])
                                        if "n_removed" in series else float("nan"))
            return out

        return Setup(
            particles=geom.particles(),
            gravity=np.array([0.0, -config.g]),
            pressure_scale=rho_g_H,
            fluid_lower=np.array([geom.left_face - 0.5 * l0, geom.floor - 0.5 * l0]),
            fluid_upper=np.array([geom.right_face + 0.5 * l0, np.inf]),
            overflow_height=geom.floor + geom.wall_rows * l0,
            snapshot_times=tuple(k / math.sqrt(config.g / H) for k in range(1, 7)),
            observe=sensors.observing(None),
            metrics=metrics,
            info={"H": H, "tank_length": geom.nx_tank * l0, "rho_g_H": rho_g_H,
                  "pressure_reference": "buchner_2002_p1"},
        )


def curve_metrics(t_nd: np.ndarray, p_nd: np.ndarray) -> dict[str, float]:
    """The figures of one P1 curve (t sqrt(g/H), p / (rho g H)); see the module docstring."""
    t_nd, p_nd = np.asarray(t_nd, float), np.asarray(p_nd, float)
    nan = float("nan")
    above = np.flatnonzero(p_nd > ARRIVAL_LEVEL)
    arrival = float(t_nd[above[0]]) if len(above) else nan
    end = arrival + FIRST_PEAK_SPAN
    # Both need the whole span: a run that stopped inside it has not seen all of the impact.
    spanned = bool(len(t_nd)) and t_nd[-1] >= end
    impact = (t_nd >= arrival) & (t_nd <= end)
    first = float(p_nd[impact].max()) if spanned and impact.any() else nan
    impulse = _integral(t_nd, p_nd, arrival, end) if spanned else nan
    plateau = np.linspace(*PLATEAU, GRID_POINTS)
    covers = len(t_nd) and t_nd[0] <= PLATEAU[0] and t_nd[-1] >= PLATEAU[1]
    mean = float(np.interp(plateau, t_nd, p_nd).mean()) if covers else nan
    late = (t_nd >= SECOND_PEAK[0]) & (t_nd <= SECOND_PEAK[1])
    if late.any() and t_nd[-1] >= SECOND_PEAK[1]:
        k = int(np.argmax(np.where(late, p_nd, -np.inf)))
        second, second_t = float(p_nd[k]), float(t_nd[k])
    else:
        second = second_t = nan
    return {"arrival": arrival, "first_peak": first, "impact_impulse": impulse,
            "mean_3_5": mean, "noise_3_5": noise(t_nd, p_nd, *PLATEAU) if covers else nan,
            "period_3_5": period(t_nd, p_nd, *PLATEAU) if covers else nan,
            "second_peak": second, "second_peak_t": second_t}


def residual(t: np.ndarray, p: np.ndarray, at: np.ndarray,
             width: float = NOISE_WIDTH) -> np.ndarray:
    """p at the times ``at`` minus its centred running mean of ``width`` there (the mean of
    the piecewise-linear curve over [t - width/2, t + width/2])."""
    integral = np.r_[0.0, np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))]
    lower, upper = at - 0.5 * width, at + 0.5 * width
    running = (np.interp(upper, t, integral) - np.interp(lower, t, integral)) / width
    return np.interp(at, t, p) - running


def noise(t: np.ndarray, p: np.ndarray, start: float, end: float,
          width: float = NOISE_WIDTH) -> float:
    """The RMS, over the samples in [start, end], of p minus its centred running mean of
    ``width``."""
    inside = (t >= start) & (t <= end)
    return float(np.sqrt(np.mean(residual(t, p, t[inside], width) ** 2)))


def period(t: np.ndarray, p: np.ndarray, start: float, end: float) -> float:
    """Twice the lag of the first minimum of the autocorrelation of p's residual from its
    running mean over [start, end] (module docstring); NaN without one below
    -PERIOD_MINIMUM."""
    grid = np.linspace(start, end, GRID_POINTS)
    r = residual(t, p, grid)
    r = r - r.mean()
    power = float(r @ r)
    if not power > 0:
        return float("nan")
    lags = np.arange(1, GRID_POINTS // 2)
    acf = np.array([float(r[:-k] @ r[k:]) / power for k in lags])
    falling = np.flatnonzero((acf[1:-1] < acf[:-2]) & (acf[1:-1] <= acf[2:])) + 1
    if not len(falling) or acf[falling[0]] > -PERIOD_MINIMUM:
        return float("nan")
    return float(2 * lags[falling[0]] * (grid[1] - grid[0]))


def mean_abs_difference(t_a, p_a, t_b, p_b, span: tuple[float, float]) -> float:
    """The mean |a - b| over ``span``, both curves interpolated linearly on a uniform grid
    of GRID_POINTS (held at their first value before it); NaN unless both reach its end."""
    t_a, t_b = np.asarray(t_a, float), np.asarray(t_b, float)
    if not (len(t_a) and len(t_b)) or min(t_a[-1], t_b[-1]) < span[1]:
        return float("nan")
    grid = np.linspace(*span, GRID_POINTS)
    return float(np.abs(np.interp(grid, t_a, p_a) - np.interp(grid, t_b, p_b)).mean())


def _integral(t: np.ndarray, p: np.ndarray, start: float, end: float) -> float:
    """The trapezoidal integral of the piecewise-linear curve (t, p) from start to end."""
    inside = (t > start) & (t < end)
    times = np.r_[start, t[inside], end]
    values = np.r_[np.interp(start, t, p), p[inside], np.interp(end, t, p)]
    return float(np.trapezoid(values, times))


def pressure_metrics(t, p, H: float, g: float, rho: float) -> dict[str, float]:
    """P1's figures for the run and for Buchner's experiment, and their mean absolute
    difference over COMPARED (NaN when the run does not cover it)."""
    t_nd = np.asarray(t, float) * math.sqrt(g / H)
    p_nd = np.asarray(p, float) / (rho * g * H)
    # The run starts at t = 0 with a dry sensor: the curve begins at (0, 0).
    t_nd, p_nd = np.r_[0.0, t_nd], np.r_[0.0, p_nd]
    ref, converged = buchner_p1(), converged_p1()
    out = {f"p1_{k}": v for k, v in curve_metrics(t_nd, p_nd).items()}
    out |= {f"experiment_{k}": v for k, v in curve_metrics(ref["t_nd"], ref["p_nd"]).items()}
    out |= {f"converged_{k}": v
            for k, v in curve_metrics(converged["t_nd"], converged["p_nd"]).items()}
    out["p1_mad_2_7"] = mean_abs_difference(t_nd, p_nd, ref["t_nd"], ref["p_nd"], COMPARED)
    out["p1_mad_converged"] = mean_abs_difference(
        t_nd, p_nd, converged["t_nd"], converged["p_nd"], COMPARED_CONVERGED)
    return out


def peer_metrics(scheme: str, particles_per_height: int) -> dict[str, float] | None:
    """The figures of a TrixiParticles P1 curve (``scheme`` edac or wcsph) as a run's are
    named (``p1_*``, with ``p1_mad_2_7`` and ``p1_mad_converged``), or None where it
    published no curve at that resolution."""
    try:
        peer = peer_p1(scheme, int(particles_per_height))
    except KeyError:
        return None
    ref, converged = buchner_p1(), converged_p1()
    t, p = peer["t_nd"], peer["p_nd"]
    out = {f"p1_{k}": v for k, v in curve_metrics(t, p).items()}
    out["p1_mad_2_7"] = mean_abs_difference(t, p, ref["t_nd"], ref["p_nd"], COMPARED)
    out["p1_mad_converged"] = mean_abs_difference(
        t, p, converged["t_nd"], converged["p_nd"], COMPARED_CONVERGED)
    return out


def peer_mad_converged(particles_per_height: int) -> float:
    """``p1_mad_converged`` of the converged curve's own scheme at ``particles_per_height``
    (TrixiParticles' EDAC: 0.117 at 40, 0.049 at 80): how close a converging peer comes at
    that resolution. NaN where it published no curve."""
    metrics = peer_metrics(CONVERGED_P1[0], particles_per_height)
    return float("nan") if metrics is None else metrics["p1_mad_converged"]
