"""Hydrostatic tank: the dam-break column at rest, the gate never opened.

The column (L x 2L at l0 = 0.73 cm: 800 particles) stands in a tank exactly as wide as
itself, so it should stay at rest with p = rho g (H - y). This is the test that decides
whether a wall model is right. Metrics:

``bottom_pressure``: the pressure at the floor face, from a least-squares line p(y)
through the fluid particles of the lowest ``probe_rows`` rows, time-averaged over the last
``average_over`` seconds; ``bottom_pressure_exact`` = rho g H; ``max_drift``: the largest
displacement of a fluid particle from where it started, in units of l0;
``pressure_error_l2`` = ||p - rho g (H - y)|| / ||rho g (H - y)|| over all fluid particles at
the end of the run (not time-averaged), y measured from the floor face and H the column
height, so a particle of the free-surface row (held at p = 0 at y = H - l0/2) counts too;
for each wall sensor (the dam break's by default, see lagbench.scenes.sensors),
``sensor_<name>_rel_error``: its reading averaged like ``bottom_pressure``, relative to
rho g (H - y) at its centre (rho g H on the floor).

The method matters here more than anywhere: the seed dam break's (``paper_remedied``)
develops a convection cell from the column's top corners and drifts by several l0 within a
second; the ``at_rest`` preset (methods.py) was built on this scene and holds the column at
rest. The scene sets no method choice of its own.

References
----------
.. [1] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for
   fragmentation of incompressible fluid. Nuclear Science and Engineering 123, 421-434
   (the tank layout of tank.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..particles import largest_norm
from .base import SCENES, ResultsLayout, Setup
from .dam_break import FIGURE2_TIMES, SEED_SENSORS, DamBreak
from .sensors import parse_sensors


@SCENES.register("hydrostatic")
@dataclass(frozen=True)
class HydrostaticTank:
    column_width: float = 0.146
    column_height: float = 0.292
    wall_layers: int = 3
    probe_rows: int = 3
    average_over: float = 0.2
    sensors: str = SEED_SENSORS

    run_defaults = {"t_end": 1.0}
    results_layout = ResultsLayout(
        required=("t", "bottom_pressure", "max_drift_l0"),
        optional={"sensor_*": ("sensor_*_rel_error",)},
        particle_metrics=("pressure_error_l2",),
        headline=("bottom_pressure_rel_error", "max_drift_l0"),
        conventions=(
            "t in s; bottom_pressure (Pa): the pressure at the floor's face, the intercept of "
            "a least-squares line p(y) through the fluid of the lowest 3 rows; max_drift_l0: "
            "the largest displacement of a fluid particle from its start, in spacings; "
            "sensor_<name> (Pa): wall sensors. Particles (x, y, p) at the end, with x, y on "
            "lagbench's lattice (the left and floor faces at l0/2), give pressure_error_l2"),
    )

    def tank(self, l0: float) -> DamBreak:
        return DamBreak(
            column_width=self.column_width,
            column_height=self.column_height,
            tank_width=self.column_width,
            # Walls stand 4 l0 above the water so that no surface particle slides over them.
            wall_height=self.column_height + 4 * l0,
            wall_layers=self.wall_layers,
            sensors=self.sensors,
        )

    def particle_count(self, config) -> int:
        return self.tank(config.l0).particle_count(config)

    def build(self, config) -> Setup:
        tank = self.tank(config.l0)
        setup = tank.build(config)
        geom = tank.geometry(config.l0)
        l0, H = geom.l0, geom.ny_fluid * geom.l0
        start = setup.particles.position.copy()
        probe_top = geom.floor + self.probe_rows * l0

        def observe(particles, fluid_neighbours):
            fluid = particles.fluid
            y = particles.position[fluid, 1]
            p = particles.pressure[fluid]
            band = y < probe_top
            intercept = np.nan  # a floor no particle is near has no pressure to read
            if np.unique(y[band]).size >= 2:
                _, intercept = np.polyfit(y[band] - geom.floor, p[band], 1)
            # Followed by origin: a particle over a side wall is taken out of the set.
            moved = particles.position[fluid] - start[particles.origin[fluid]]
            drift = largest_norm(moved)
            return {"bottom_pressure": float(intercept), "max_drift_l0": float(drift / l0)}

        def metrics(series, particles):
            late = series[series["t"] >= series["t"].iloc[-1] - self.average_over]
            exact = config.rho * config.g * H
            sensor_errors = {
                f"sensor_{s.name}_rel_error": float(
                    late[f"sensor_{s.name}"].mean()
                    / (exact if s.wall == "floor" else config.rho * config.g * (H - s.centre))
                    - 1
                )
                for s in parse_sensors(self.sensors) if f"sensor_{s.name}" in series
            }
            if particles is None:  # a time series alone (another code's results)
                error_l2 = float("nan")
            else:
                fluid = particles.fluid
                depth = geom.floor + H - particles.position[fluid, 1]
                p_exact = config.rho * config.g * depth
                error_l2 = float(np.linalg.norm(particles.pressure[fluid] - p_exact)
                                 / np.linalg.norm(p_exact))
            return {
                "bottom_pressure": float(late["bottom_pressure"].mean()),
                "bottom_pressure_exact": exact,
                "bottom_pressure_rel_error": float(late["bottom_pressure"].mean() / exact - 1),
                "max_drift_l0": float(series["max_drift_l0"].max()),
                "pressure_error_l2": error_l2,
                **sensor_errors,
            }

        setup.observe = tank.sensor_array(geom, config).observing(observe)
        setup.metrics = metrics
        setup.snapshot_times = tuple(t for t in FIGURE2_TIMES if t <= config.t_end)
        return setup
