"""The cases of the PySPH adapter (pysph_runner.py): lagbench's scene geometry
particle for particle, each scheme's settings, and the observables measured as
lagbench measures them. Nothing here imports PySPH."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

G = 9.81
RHO0 = 1000.0
NEIGHBOUR_RADIUS = 2.1
"""lagbench's default weighting radius in spacings (config.radius), used by its observables."""
LAGBENCH_SENSOR_SAMPLES = 9
CONDITION_LIMIT = 1e8
P1_LOW, P1_HIGH, P1_POINTS = 0.0018, 0.0102, 10

SCHEMES = {
    "dam_break": ("sisph", "edac", "wcsph"),
    "elliptical_drop": ("wcsph", "iisph"),
    "hydrostatic": ("edac", "wcsph"),
    "dam_break_pressure": ("wcsph", "edac"),
}
KERNEL = {"wcsph": ("CubicSpline", 1.3), "iisph": ("CubicSpline", 1.3),
          "edac": ("QuinticSpline", 1.0), "sisph": ("QuinticSpline", 1.3)}
KERNEL_RADIUS = {"CubicSpline": 2.0, "QuinticSpline": 3.0}


@dataclass
class Tank:
    """A lagbench tank (scenes/tank.py): counts of spacings and the spacing."""

    dx: float
    nx: int
    ny: int
    nx_tank: int
    wall_rows: int

    @property
    def left_face(self) -> float:
        return 0.5 * self.dx

    @property
    def floor(self) -> float:
        return 0.5 * self.dx

    @property
    def right_face(self) -> float:
        return (self.nx_tank + 0.5) * self.dx

    @property
    def water_height(self) -> float:
        return self.ny * self.dx

    def fluid(self) -> tuple[np.ndarray, np.ndarray]:
        i, j = np.meshgrid(np.arange(1, self.nx + 1), np.arange(1, self.ny + 1), indexing="ij")
        return i.ravel() * self.dx, j.ravel() * self.dx

    def walls(self, layers: int) -> tuple[np.ndarray, np.ndarray]:
        """Wall particles at the lattice nodes outside the faces, ``layers`` deep."""
        xs, ys = [], []
        columns = np.arange(-(layers - 1), self.nx_tank + 1 + layers)
        rows = np.arange(1, self.wall_rows + 1)
        for k in range(layers):
            xs.append(columns)
            ys.append(np.full(len(columns), -k))
            for column in (-k, self.nx_tank + 1 + k):
                xs.append(np.full(len(rows), column))
                ys.append(rows)
        return np.concatenate(xs) * self.dx, np.concatenate(ys) * self.dx


@dataclass
class Case:
    """One scene's set-up: what lagbench's scene fixes, and what this peer chose."""

    scene: str
    scheme: str
    dx: float
    t_end: float
    every: float
    velocity_scale: float
    """U (m/s): c0 = 10 U for the weakly compressible schemes (unless c0 is given)."""
    c0: float = 0.0
    tank: Tank | None = None
    radius: float = 1.0
    strain_rate: float = 100.0
    alpha: float = 0.1
    dt: float = 0.0
    hdx: float = 0.0
    kernel: str = ""
    layers: int = 0
    notes: list[str] = field(default_factory=list)

    def __post_init__(self):
        self.kernel, self.hdx = KERNEL[self.scheme]
        if not self.c0:
            self.c0 = 10.0 * self.velocity_scale
        h = self.h
        if not self.dt:
            if self.scheme in ("wcsph", "edac"):
                self.dt = 0.25 * h / self.c0
            elif self.scheme == "sisph":
                self.dt = 0.125 * h / self.velocity_scale
                self.alpha = 0.05
            else:
                self.dt = 0.1 * h / self.velocity_scale
        # Solid layers: the kernel's support in spacings, rounded up, and one more.
        self.layers = int(math.ceil(KERNEL_RADIUS[self.kernel] * self.hdx)) + 1

    @property
    def h(self) -> float:
        return self.hdx * self.dx


def make_case(scene: str, scheme: str, dx: float | None) -> Case:
    """The case for a lagbench scene, with lagbench's default geometry and end time."""
    if scheme not in SCHEMES[scene]:
        raise SystemExit(f"pysph_runner: scheme {scheme!r} is not set up for {scene!r}; "
                         f"choose one of {', '.join(SCHEMES[scene])}")
    if scene == "dam_break":
        # lagbench scene dam_break: column_width 0.146, column_height 0.292, tank_width 0.584,
        # l0 = 0.0073 (20 x 40 fluid), t_end 1.0. The side walls stand 2 x 0.292 m here
        # (lagbench: 0.292 m, removing what goes over them) so that the fluid stays in.
        dx = dx or 0.0073
        tank = Tank(dx, round(0.146 / dx), round(0.292 / dx), round(0.584 / dx),
                    round(0.584 / dx))
        return Case(scene, scheme, dx, 1.0, 0.01, math.sqrt(2 * G * 0.292), tank=tank)
    if scene == "hydrostatic":
        # lagbench scene hydrostatic: the dam break's column in a tank as wide as itself,
        # side walls 0.292 m + 4 l0, probe_rows 3, average_over 0.2 s, t_end 1.0.
        dx = dx or 0.0073
        ny = round(0.292 / dx)
        tank = Tank(dx, round(0.146 / dx), ny, round(0.146 / dx), ny + 4)
        return Case(scene, scheme, dx, 1.0, 0.01, math.sqrt(2 * G * 0.292), tank=tank)
    if scene == "dam_break_pressure":
        # lagbench scene dam_break_pressure: H = 0.6, column 2H x H, tank round(5.366 n)
        # spacings long, side walls 3H, n = 40 per height (dx = 0.015), t sqrt(g/H) = 7.
        H = 0.6
        n = round(H / (dx or H / 40))
        dx = H / n
        tank = Tank(dx, 2 * n, n, round(5.366 * n), 3 * n)
        case = Case(scene, scheme, dx, 7.0 / math.sqrt(G / H), 0.25 * 0.01 / math.sqrt(G / H),
                    math.sqrt(G * H), tank=tank,
                    c0=(20.0 if scheme == "wcsph" else 50.0) * math.sqrt(G * H))
        case.notes.append("c0 = 20 sqrt(gH) (wcsph) / 50 sqrt(gH) (edac), as the "
                          "TrixiParticles reference runs")
        return case
    # lagbench scene elliptical_drop: radius 1, strain_rate 100, l0 = 0.05, t_end 0.0076.
    dx = dx or 0.05
    case = Case(scene, scheme, dx, 0.0076, 0.0002, 100.0, c0=1400.0)
    if scheme == "iisph":
        case.dt = 1e-5
    return case


# Observables ------------------------------------------------------------------------------

def wendland_c2(q: np.ndarray) -> np.ndarray:
    """(1 - q)^4 (1 + 4 q) for q < 1, else 0 (unnormalised; every use here divides it out)."""
    a = np.clip(1.0 - q, 0.0, None)
    return a**4 * (1.0 + 4.0 * q)


def lagbench_sensor(points, xy, p, radius) -> float:
    """lagbench's sensor reading at ``points``: see the module docstring."""
    values = np.zeros(len(points))
    for k, point in enumerate(points):
        offset = xy - point
        distance = np.hypot(offset[:, 0], offset[:, 1])
        near = distance < radius
        if not near.any():
            continue
        w = wendland_c2(distance[near] / radius)
        values[k] = (w * p[near]).sum() / w.sum()
        if near.sum() >= 3:
            basis = np.column_stack([np.ones(near.sum()), offset[near] / radius])
            normal = basis.T @ (w[:, None] * basis)
            if np.linalg.cond(normal) < CONDITION_LIMIT:
                values[k] = np.linalg.solve(normal, basis.T @ (w * p[near]))[0]
    return float(values.mean())


def p1_sensor(points, xy, p, volume, h) -> float:
    """The P1 reading of De Courcy et al. (2024): see the module docstring."""
    support = 2.0 * (2.0 * h)
    values = np.zeros(len(points))
    for k, point in enumerate(points):
        distance = np.hypot(xy[:, 0] - point[0], xy[:, 1] - point[1])
        near = distance < support
        if near.any():
            w = wendland_c2(distance[near] / support) * volume[near]
            values[k] = max((w * p[near]).sum() / w.sum(), 0.0)
    return float(values.mean())


def segment_points(tank: Tank, centre: float, length: float, samples: int) -> np.ndarray:
    """lagbench's sample points of a right-wall segment (centre above the floor face)."""
    offsets = centre + length * ((np.arange(samples) + 0.5) / samples - 0.5)
    return np.column_stack([np.full(samples, tank.right_face), tank.floor + offsets])


class Observer:
    """What one scene measures from the fluid particles."""

    def __init__(self, case: Case, x0: np.ndarray, y0: np.ndarray):
        self.case = case
        self.x0, self.y0 = x0.copy(), y0.copy()
        tank = case.tank
        self.sensors = {}
        if case.scene in ("dam_break", "hydrostatic"):
            # lagbench SEED_SENSORS: s1 on the right wall centred 0.0073 m, s3 0.0219 m,
            # both 0.0146 m long.
            self.sensors = {
                "sensor_s1": segment_points(tank, 0.0073, 0.0146, LAGBENCH_SENSOR_SAMPLES),
                "sensor_s3": segment_points(tank, 0.0219, 0.0146, LAGBENCH_SENSOR_SAMPLES),
            }
        elif case.scene == "dam_break_pressure":
            heights = np.linspace(P1_LOW, P1_HIGH, P1_POINTS)
            self.sensors = {"sensor_p1": np.column_stack(
                [np.full(P1_POINTS, tank.right_face), tank.floor + heights])}

    def columns(self) -> list[str]:
        scene = self.case.scene
        if scene == "dam_break":
            return ["t", "front_x", "column_height", "p_max", "sensor_s1", "sensor_s3"]
        if scene == "hydrostatic":
            return ["t", "bottom_pressure", "max_drift_l0", "p_max", "sensor_s1", "sensor_s3"]
        if scene == "dam_break_pressure":
            return ["t", "sensor_p1", "p_max", "n_removed"]
        return ["t", "semi_major_axis", "p_max"]

    def observe(self, t: float, fluid) -> dict[str, float]:
        from scipy.spatial import cKDTree

        case, tank, dx = self.case, self.case.tank, self.case.dx
        x, y, p = fluid.x, fluid.y, fluid.p
        xy = np.column_stack([x, y])
        row = {"t": t, "p_max": float(p.max())}
        if case.scene == "elliptical_drop":
            row["semi_major_axis"] = case.radius * math.sqrt(
                ((y - y.mean()) ** 2).sum() / ((self.y0 - self.y0.mean()) ** 2).sum())
            return row
        if case.scene == "dam_break":
            tree = cKDTree(xy)
            others = tree.query_ball_point(xy, NEIGHBOUR_RADIUS * dx, return_length=True) - 1
            attached = others >= 3
            xa, ya = x[attached], y[attached]
            row["front_x"] = float(xa.max() + 0.5 * dx - tank.left_face) if len(xa) else np.nan
            first = xa < tank.left_face + dx
            row["column_height"] = (float(ya[first].max() + 0.5 * dx - tank.floor)
                                    if first.any() else 0.0)
        if case.scene == "hydrostatic":
            band = y < tank.floor + 3 * dx
            intercept = np.nan
            if np.unique(y[band]).size >= 2:
                intercept = float(np.polyfit(y[band] - tank.floor, p[band], 1)[1])
            row["bottom_pressure"] = intercept
            # Each particle's own start, carried with it (PySPH's serial gids are unset).
            moved = np.hypot(x - fluid.x_start, y - fluid.y_start)
            row["max_drift_l0"] = float(moved.max() / dx)
        if case.scene == "dam_break_pressure":
            outside = ((x < tank.left_face) | (x > tank.right_face) | (y < tank.floor)
                       | (y > tank.floor + tank.wall_rows * dx))
            row["n_removed"] = int(outside.sum())
            volume = fluid.m / fluid.rho
            row["sensor_p1"] = p1_sensor(self.sensors["sensor_p1"], xy, p, volume, case.h)
        else:
            for name, points in self.sensors.items():
                row[name] = lagbench_sensor(points, xy, p, NEIGHBOUR_RADIUS * dx)
        return row
