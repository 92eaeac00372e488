"""The seed paper's dam break (Section 9; Koshizuka & Oka 1996 geometry).

A water column L x 2L, L = 0.146 m, at the left of a tank 4L wide, released at t = 0.
Defaults are the paper's: l0 = 0.73 cm gives 20 x 40 = 800 fluid and 498 solid particles.

Observables, in metres from the wall faces (see tank.py for where the faces are):
``front_x``: the leading edge, the largest x of a fluid particle attached to the bulk
(at least 3 fluid neighbours within the radius, so a lone splash particle cannot move it),
plus half a spacing for the particle's own extent; ``column_height``: the same for y over
the particles of the first column at the left wall. Martin & Moyce's variables:
Z = front_x / L against T = t sqrt(2g/L), H = column_height / (2L) against tau = t sqrt(g/L).

Wall-pressure sensors (lagbench.scenes.sensors), by default two on the right wall at the bottom:
``s1`` over 0-2 l0 and ``s3`` over 2-4 l0 of the seed's spacing (centred 1 l0 and 3 l0 above
the floor, fixed in metres so that a finer run reads the same segment); each step writes
``sensor_s1`` and ``sensor_s3`` (Pa).

Metrics (``dam_break_metrics``) are computed only where Martin & Moyce's tables apply: a
column of n^2 = 2 (height twice the width, within 2 %); the front only at the points of
Table 2 inside the tank (Z < tank width / L: in the seed's 4L tank the last point,
Z = 4.11, is beyond the wall and is counted in ``front_points_beyond_tank``), and the
height only in a tank at least as wide as the seed's, 4 column widths, and only at the
points of Table 6 before a wave reflected from the right wall can be back at the column
(``wave_return_tau``; in the seed's tank tau <= 5.1, 15 of the 17 points, the others counted
in ``height_points_after_return``): Martin & Moyce's surge ran free along the plane, so
their residual height has no returning wave in it. Outside these conditions the metric is
left out and ``martin_moyce_not_applicable`` says why. Beside the experiment, the front at
T = 1.98 is compared with the front that converged models agree on (``front_Z_at_T_1_98``,
``front_error_converged``; lagbench.data.reference.CONVERGED_FRONT_Z): inviscid models run
12-14 % ahead of Martin & Moyce, so the experiment alone rewards numerical dissipation.

References
----------
.. [1] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve
   free surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics
   and Engineering 191, 583-593 (Section 9).
.. [2] Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for
   fragmentation of incompressible fluid. Nuclear Science and Engineering 123, 421-434.
.. [3] Martin, J. C. & Moyce, W. J. (1952). An experimental study of the collapse of liquid
   columns on a rigid horizontal plane. Philosophical Transactions of the Royal Society A
   244, 312-324 (Tables 2 and 6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.reference import (
    CONVERGED_FRONT_T,
    CONVERGED_FRONT_Z,
    martin_moyce,
    mean_relative_error,
)
from ..errors import ConfigError
from .base import SCENES, ResultsLayout, Setup
from .sensors import SAMPLES, Reading, SensorArray, parse_sensors, tank_walls
from .tank import TankGeometry, fluid_neighbour_filter

FIGURE2_TIMES = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
SEED_SENSORS = "s1:right:0.0073:0.0146;s3:right:0.0219:0.0146"
PAPER_PEAK_PA = 21492.0
PAPER_PEAK_WINDOW = (0.75, 0.85)
"""The seed paper's second pressure top, 'when the wave falls down' near t = 0.8 s."""
PAPER_PEAK_NOTE = (
    "21,492 Pa is read from the colour scale of the seed paper's pressure figure near "
    "t = 0.8 s; the paper does not say where in the tank it is"
)
N2_TOLERANCE = 0.02
SURGE_ROOM = 4.0
"""Tank width, in column widths, that the height comparison needs (the seed paper's)."""


def wave_return_tau(tank_width: float, L: float, g: float) -> float:
    """The earliest tau = t sqrt(g/L) at which a wave reflected from the right wall can be
    back at the column's wall: the time Martin & Moyce's front reaches the wall (Table 2,
    extrapolated at its last speed beyond its last point) plus the wall-to-wall crossing at
    sqrt(2 g L), the celerity of a long wave in the undisturbed column's depth 2L, which no
    wave in the thinner water behind the surge exceeds. An estimate from the reference and
    the geometry alone, the same for every method; it errs early (the water first runs up
    the wall and falls back), so no point after a possible return is scored.
    """
    front = martin_moyce()["front"]
    Z, T = front["Z"].to_numpy(), front["T"].to_numpy()
    wall = tank_width / L
    if wall <= Z[-1]:
        T_wall = float(np.interp(wall, Z, T))
    else:
        T_wall = T[-1] + (wall - Z[-1]) * (T[-1] - T[-2]) / (Z[-1] - Z[-2])
    t_return = T_wall / np.sqrt(2 * g / L) + tank_width / np.sqrt(2 * g * L)
    return float(t_return * np.sqrt(g / L))


@SCENES.register("dam_break")
@dataclass(frozen=True)
class DamBreak:
    column_width: float = 0.146
    column_height: float = 0.292
    tank_width: float = 0.584
    wall_height: float = 0.292
    wall_layers: int = 3
    sensors: str = SEED_SENSORS
    """Wall-pressure sensors, ``name:wall:centre:length;...`` (see lagbench.scenes.sensors)."""

    run_defaults = {"t_end": 1.0}
    results_layout = ResultsLayout(
        required=("t", "front_x", "column_height"),
        optional={"p_max": ("p_max_overall", "t_p_max_overall"),
                  "sensor_*": ("sensor_peak_075_085", "sensor_*_max")},
        headline=("front_error_converged", "front_error_mean_rel", "height_error_mean_rel"),
        conventions=(
            "t in s from the release; front_x (m): the leading edge, from the left wall's "
            "face, the largest x of a fluid particle attached to the bulk (at least 3 fluid "
            "neighbours within 2.1 l0) plus l0/2; column_height (m): from the floor's face, "
            "the largest y plus l0/2 of the same particles within l0 of the left wall; "
            "p_max (Pa): the largest fluid pressure; sensor_<name> (Pa): wall sensors"),
    )

    def geometry(self, l0: float) -> TankGeometry:
        counts = {}
        for key in ("column_width", "column_height", "tank_width", "wall_height"):
            value = getattr(self, key)
            count = int(round(value / l0))
            if count < 2:
                raise ConfigError(f"{key} = {value} m holds fewer than 2 spacings of l0 = {l0} m")
            counts[key] = count
        if self.wall_layers < 1:
            raise ConfigError(f"wall_layers must be >= 1, got {self.wall_layers}")
        if counts["tank_width"] < counts["column_width"]:
            raise ConfigError("tank_width must be at least column_width")
        parse_sensors(self.sensors)  # refuse a malformed list before anything is built
        return TankGeometry(
            l0,
            counts["column_width"],
            counts["column_height"],
            counts["tank_width"],
            counts["wall_height"],
            self.wall_layers,
        )

    def particle_count(self, config) -> int:
        return self.geometry(config.l0).particle_count

    def build(self, config) -> Setup:
        geom = self.geometry(config.l0)
        L = geom.nx_fluid * geom.l0
        H = geom.ny_fluid * geom.l0
        ps = geom.particles()
        l0 = geom.l0

        def observe(particles, fluid_neighbours):
            fluid = particles.fluid & fluid_neighbour_filter(fluid_neighbours)
            # Columns first, then the mask: 1-D boolean indexing is the fast one.
            x, y = particles.position[:, 0][fluid], particles.position[:, 1][fluid]
            front = x.max() + 0.5 * l0 - geom.left_face if len(x) else np.nan
            first_column = x < geom.left_face + l0
            top = y[first_column].max() + 0.5 * l0 - geom.floor if first_column.any() else 0.0
            return {"front_x": float(front), "column_height": float(top)}

        def metrics(series, particles):
            return dam_break_metrics(
                series, L, config.g, column_height=H, tank_width=geom.nx_tank * l0
            )

        sensors = self.sensor_array(geom, config)
        return Setup(
            particles=ps,
            gravity=np.array([0.0, -config.g]),
            pressure_scale=config.rho * config.g * H,
            fluid_lower=np.array([geom.left_face - 0.5 * l0, geom.floor - 0.5 * l0]),
            fluid_upper=np.array([geom.right_face + 0.5 * l0, np.inf]),
            overflow_height=geom.floor + geom.wall_rows * l0,
            snapshot_times=FIGURE2_TIMES,
            observe=sensors.observing(observe),
            metrics=metrics,
            info={"L": L, "H": H, "hydrostatic_bottom_pressure": config.rho * config.g * H},
        )

    def sensor_array(self, geom: TankGeometry, config) -> SensorArray:
        """This scene's sensors on the faces of ``geom``; refuses one off every wall."""
        walls = tank_walls(geom.left_face, geom.right_face, geom.floor, geom.wall_rows * geom.l0)
        return SensorArray(parse_sensors(self.sensors), walls, geom.l0,
                           Reading("linear_fit", config.radius, SAMPLES))


def dam_break_metrics(
    series, L: float, g: float, column_height: float | None = None,
    tank_width: float | None = None,
) -> dict[str, float | str]:
    """Errors against Martin & Moyce (1952), with no time shift, where their tables apply
    (see the module docstring), and the sensors' peak near the seed paper's 0.8 s.

    ``height_error_mean_rel`` covers every Table 6 point up to where the run stopped, but
    for those after a reflected wave can return (``height_points_after_return``),
    ``height_error_tau_le_2_5`` the first eleven (tau <= 2.5); ``front_error_mean_rel``
    every Table 2 point inside the tank (NaN when the run ends before the last of them);
    ``front_error_converged`` the front at T = 1.98 against the converged models' (see
    :func:`converged_front`). Without a ``p_max`` column (another code's results), the
    largest pressure is NaN.
    """
    column_height = 2 * L if column_height is None else column_height
    tank_width = SURGE_ROOM * L if tank_width is None else tank_width
    ref = martin_moyce()
    t = series["t"].to_numpy()
    T = t * np.sqrt(2 * g / L)
    tau = t * np.sqrt(g / L)
    front, height = ref["front"], ref["height"]
    out: dict[str, float | str] = {}
    why = []
    n2 = column_height / L
    if abs(n2 / 2 - 1) > N2_TOLERANCE:
        why.append(f"the column has n^2 = {n2:.3g}, the tables are for n^2 = 2")
    inside = front[front["Z"] < tank_width / L]
    if not why and len(inside):
        out["front_error_mean_rel"] = mean_relative_error(
            T, series["front_x"] / L, inside["T"], inside["Z"]
        )
        out["front_points_scored"] = len(inside)
        out["front_points_beyond_tank"] = len(front) - len(inside)
    elif not why:
        why.append(f"the tank (Z < {tank_width / L:.3g}) holds none of Table 2's fronts")
    if not why and tank_width < SURGE_ROOM * L * (1 - 1e-9):
        why.append(f"the tank is {tank_width / L:.3g} column widths wide; the residual height "
                   f"is compared in one of at least {SURGE_ROOM:g}, where the surge runs free")
    elif not why:
        H_model = series["column_height"] / column_height
        free = height[height["tau"] < wave_return_tau(tank_width, L, g)]
        reached = free[free["tau"] <= tau.max()] if len(tau) else free.iloc[:0]
        early = height[height["tau"] <= 2.5]
        out["height_error_mean_rel"] = (
            mean_relative_error(tau, H_model, reached["tau"], reached["H"])
            if len(reached) else float("nan")
        )
        out["height_points_scored"] = len(reached)
        out["height_points_after_return"] = len(height) - len(free)
        out["height_error_tau_le_2_5"] = mean_relative_error(
            tau, H_model, early["tau"], early["H"]
        )
    if not why:
        out.update(converged_front(T, series["front_x"].to_numpy() / L))
    if why:
        out["martin_moyce_not_applicable"] = "; ".join(why)
    if "p_max" in series:
        out["p_max_overall"] = float(series["p_max"].max())
        out["t_p_max_overall"] = float(series["t"][series["p_max"].idxmax()])
    else:
        out["p_max_overall"] = out["t_p_max_overall"] = float("nan")
    out.update(sensor_peak(series))
    return out


def converged_front(T: np.ndarray, Z: np.ndarray) -> dict[str, float]:
    """The front Z at CONVERGED_FRONT_T (linear in T) and its signed relative difference
    from the converged front CONVERGED_FRONT_Z (NaN for a run that ends before that time)."""
    if not len(T) or T[-1] < CONVERGED_FRONT_T or T[0] > CONVERGED_FRONT_T:
        z = float("nan")
    else:
        z = float(np.interp(CONVERGED_FRONT_T, T, Z))
    return {"front_Z_at_T_1_98": z, "front_error_converged": z / CONVERGED_FRONT_Z - 1.0}


def sensor_peak(series) -> dict[str, float | str]:
    """The largest sensor reading in PAPER_PEAK_WINDOW, beside the seed paper's value (NaN
    for a run that stopped before the window's end: its largest so far is not the peak)."""
    columns = [c for c in series.columns if c.startswith("sensor_")]
    if not columns:
        return {}
    low, high = PAPER_PEAK_WINDOW
    window = series[(series["t"] >= low) & (series["t"] <= high)]
    out: dict[str, float | str] = {}
    for column in columns:
        out[f"{column}_max"] = float(series[column].max())
    if len(window) and series["t"].iloc[-1] >= high:
        readings = window[columns].to_numpy()
        step, sensor = np.unravel_index(np.nanargmax(readings), readings.shape)
        out["sensor_peak_075_085"] = float(readings[step, sensor])
        out["t_sensor_peak_075_085"] = float(window["t"].iloc[step])
        out["sensor_peak_075_085_at"] = columns[sensor]
    else:
        out["sensor_peak_075_085"] = float("nan")
    out["paper_peak_pa"] = PAPER_PEAK_PA
    out["paper_peak_note"] = PAPER_PEAK_NOTE
    return out
