"""PySPH peer runs of lagbench's scenes, written in lagbench's results layout.

One run builds one of lagbench's scenes in PySPH (version 1.0b2) through PySPH's own API, an
:class:`pysph.solver.application.Application` with one of PySPH's schemes, and writes a CSV
whose columns are those of lagbench's ``timeseries.csv`` that the scene's metrics read (SI
units, first column ``t``, strictly increasing), plus the fluid particles at the end of the
run for the metrics that read them. Nothing of lagbench is imported: the geometry is written
out here, and each function names the lagbench scene and parameters it reproduces.

Geometry (lagbench ``scenes/tank.py``): one lattice of spacing ``dx`` whose nodes are at
integer multiples of ``dx``. Fluid occupies the nodes ``1..nx`` by ``1..ny``; the left wall
face is at x = dx/2, the floor face at y = dx/2, the right face at x = (nx_tank + 1/2) dx.
Wall particles fill the nodes outside the faces in ``layers`` rows and columns (enough for
the kernel's support), the floor rows spanning the whole outer width.

Observables, measured every ``--every`` seconds of simulated time (at the end of the first
step that reaches each multiple; ``t`` is the solver's time there), with lagbench's
conventions:

``front_x`` (dam break)
    The largest x of a fluid particle with at least 3 other fluid particles within
    2.1 dx (lagbench's radius, 2.1 l0), plus dx/2, minus the left face.
``column_height`` (dam break)
    Over the same particles, those of the first column (x < left face + dx): the largest y
    plus dx/2 minus the floor face (0 when none is there).
``p_max``
    The largest fluid pressure (Pa).
``sensor_<name>`` (dam break, hydrostatic tank)
    lagbench's wall sensors (``lagbench/scenes/sensors.py``): the mean over 9 points at the
    centres of 9 equal parts of the segment on the wall face of a Wendland C2 weighted
    linear least-squares fit p = a + b . (x - x_s) / r through the fluid pressures within
    r = 2.1 dx, read at the point (a); the Shepard average where fewer than 3 particles are
    near or the normal matrix's condition number is 1e8 or more; 0 where none is near.
``sensor_p1`` (dam_break_pressure)
    De Courcy et al. (2024) / TrixiParticles.jl's reading (reference_data/README.md): the
    mean over 10 points evenly spaced from 1.8 mm to 10.2 mm above the floor on the right
    wall face, each the Shepard-normalised kernel interpolation
    sum_j p_j V_j W(x - x_j, 2 h) / sum_j V_j W(x - x_j, 2 h) over the fluid particles,
    V_j = m_j / rho_j, W the Wendland C2 kernel (support 2 (2 h)), h the fluid's smoothing
    length; each point's value clipped below at 0, a point with no fluid in reach reads 0.
    (lagbench's own ``sensor_p1`` is its linear fit above, over 9 points of the same
    segment.)
``bottom_pressure``, ``max_drift_l0`` (hydrostatic tank)
    The intercept at the floor face of a least-squares line p(y - floor) through the fluid
    particles below floor + 3 dx; the largest displacement of a fluid particle from its
    start, in units of dx.
``semi_major_axis`` (elliptical drop)
    R sqrt(sum (y - ybar)^2 / sum (y0 - ybar0)^2), the ratio of second moments now and at
    t = 0 (exactly b for the exact linear motion of any initial cloud).
``n_removed`` (dam_break_pressure)
    Fluid particles outside the tank's faces (lagbench removes such particles; none is
    removed here, they are only counted).

Scheme set-up (explicit here, nothing taken from PySPH's example scripts): h = hdx dx,
mass = rho0 dx^2, a fixed time step, set once in ``configure_scheme``:

- ``wcsph``: PySPH's WCSPHScheme (Tait, gamma 7, Monaghan artificial viscosity alpha 0.1,
  XSPH, continuity density, dynamic wall particles with the Hughes & Graham correction; no
  delta-SPH, no tensile correction), cubic spline, hdx 1.3, dt = 0.25 h / c0,
  c0 = 10 U (1400 m/s in the drop).
- ``edac``: EDACScheme without background pressure (free-surface form), clamped wall
  pressure, artificial viscosity alpha 0.1, quintic spline, hdx 1.0, dt = 0.25 h / c0,
  c0 = 10 U.
- ``sisph``: SISPHScheme (Muta et al. 2020) with its GTVF, the symmetric pressure gradient
  and the Hughes-Graham wall pressure (without them and without artificial viscosity the
  dam break blew up near t = 0.15 s), artificial viscosity alpha 0.05, pressure iterations
  to a tolerance of 0.01, quintic spline, hdx 1.3, dt = 0.125 h / U, U the scene's velocity
  scale (sqrt(2 g 0.292) for the seed dam break).
- ``iisph``: IISPHScheme (Ihmsen et al. 2014), cubic spline, hdx 1.3, a fixed dt.

The weakly compressible schemes start from the scene's initial pressure (hydrostatic in a
tank, Monaghan's in the drop): EDAC's pressure directly, WCSPH's through the inverse Tait
equation for the density. Usage::

    python pysph_runner.py dam_break sisph --out out/dam_break_sisph.csv --threads 2
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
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


# The PySPH application --------------------------------------------------------------------

def build_application(case: Case, output_dir: str):
    """A PySPH Application for ``case`` (imports PySPH)."""
    from pysph.base.utils import get_particle_array
    from pysph.solver.application import Application

    class LagbenchScene(Application):
        """lagbench's scene ``case.scene`` with PySPH's scheme ``case.scheme``."""

        def __init__(self, case: Case):
            self.case = case
            self.rows: list[dict[str, float]] = []
            self.next_sample = case.every
            self.observer: Observer | None = None
            super().__init__(fname=f"{case.scene}_{case.scheme}", output_dir=output_dir)

        def create_scheme(self):
            c = self.case
            gy = 0.0 if c.scene == "elliptical_drop" else -G
            solids = [] if c.tank is None else ["solid"]
            if c.scheme == "wcsph":
                from pysph.sph.scheme import WCSPHScheme

                return WCSPHScheme(["fluid"], solids, dim=2, rho0=RHO0, c0=c.c0, h0=c.h,
                                   hdx=c.hdx, gamma=7.0, gy=gy, alpha=c.alpha, beta=0.0,
                                   hg_correction=bool(solids))
            if c.scheme == "edac":
                from pysph.sph.wc.edac import EDACScheme

                return EDACScheme(["fluid"], solids, dim=2, c0=c.c0, nu=0.0, rho0=RHO0,
                                  pb=0.0, gy=gy, h=c.h, alpha=c.alpha, clamp_p=True)
            if c.scheme == "sisph":
                from pysph.sph.isph.sisph import SISPHScheme

                # GTVF with the symmetric pressure gradient, Hughes-Graham wall pressure.
                return SISPHScheme(["fluid"], solids, dim=2, nu=0.0, rho0=RHO0, c0=c.c0,
                                   alpha=c.alpha, gy=gy, tolerance=0.01, gtvf=True,
                                   symmetric=True, hg_correction=True,
                                   pref=RHO0 * c.c0**2, internal_flow=False)
            from pysph.sph.iisph import IISPHScheme

            return IISPHScheme(["fluid"], solids, dim=2, rho0=RHO0, nu=0.0, gy=gy)

        def configure_scheme(self):
            from pysph.base import kernels

            c = self.case
            kernel = getattr(kernels, c.kernel)(dim=2)
            # Set once, here: dt, tf and the kernel are not touched by anything later.
            self.scheme.configure_solver(kernel=kernel, dt=c.dt, tf=c.t_end,
                                         adaptive_timestep=False, pfreq=10**9)

        def create_particles(self):
            c = self.case
            if c.tank is None:
                xf, yf = self.drop_lattice()
            else:
                xf, yf = c.tank.fluid()
            m = RHO0 * c.dx**2
            fluid = get_particle_array(name="fluid", x=xf, y=yf, m=np.full(len(xf), m),
                                       h=np.full(len(xf), c.h), rho=np.full(len(xf), RHO0))
            arrays = [fluid]
            if c.tank is None:
                A = c.strain_rate
                fluid.u[:] = -A * xf
                fluid.v[:] = A * yf
                p = RHO0 * A**2 * c.radius**2 / 2 * (1 - (xf**2 + yf**2) / c.radius**2)
            else:
                p = RHO0 * G * (c.tank.floor + c.tank.water_height - yf)
                xs, ys = c.tank.walls(c.layers)
                solid = get_particle_array(name="solid", x=xs, y=ys, m=np.full(len(xs), m),
                                           h=np.full(len(xs), c.h),
                                           rho=np.full(len(xs), RHO0))
                arrays.append(solid)
            self.scheme.setup_properties(arrays)
            # Added after the scheme's clean-up of properties, which would drop them.
            fluid.add_property("x_start", data=fluid.x.copy())
            fluid.add_property("y_start", data=fluid.y.copy())
            self.initial_pressure(arrays, p)
            self.observer = Observer(c, fluid.x, fluid.y)
            return arrays

        def drop_lattice(self) -> tuple[np.ndarray, np.ndarray]:
            # lagbench's drop lattice: round(2R/dx) nodes a side centred on 0, r < R kept.
            c = self.case
            count = round(2 * c.radius / c.dx)
            axis = -(count - 1) * c.dx / 2 + c.dx * np.arange(count)
            x, y = (v.ravel() for v in np.meshgrid(axis, axis, indexing="ij"))
            keep = x**2 + y**2 < c.radius**2
            return x[keep], y[keep]

        def initial_pressure(self, arrays, p_fluid):
            c = self.case
            fluid = arrays[0]
            if c.scheme == "edac":
                fluid.p[:] = p_fluid
            elif c.scheme == "wcsph":
                B = RHO0 * c.c0**2 / 7.0
                fluid.p[:] = p_fluid
                fluid.rho[:] = RHO0 * (1.0 + p_fluid / B) ** (1.0 / 7.0)
                if len(arrays) > 1:
                    solid = arrays[1]
                    depth = c.tank.floor + c.tank.water_height - solid.y
                    p_solid = np.clip(RHO0 * G * depth, 0.0, None)
                    solid.p[:] = p_solid
                    solid.rho[:] = RHO0 * (1.0 + p_solid / B) ** (1.0 / 7.0)

        def post_step(self, solver):
            # Called after the step's integration and before the solver adds dt to t.
            t = solver.t + solver.dt
            end = t >= self.case.t_end - 1e-12
            if self.case.every > 0 and t < self.next_sample - 1e-12 and not end:
                return
            while self.next_sample <= t + 1e-12:
                self.next_sample += self.case.every
            self.rows.append(self.observer.observe(t, self.particles[0]))

    return LagbenchScene(case)


def write_csv(path: str, columns: list[str], rows: list[dict[str, float]]) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([repr(float(row[c])) if c != "n_removed" else int(row[c])
                             for c in columns])


def write_particles(path: str, fluid) -> None:
    """The fluid particles at the end; ``x_start``, ``y_start`` are each one's start."""
    names = ["x_start", "y_start", "x", "y", "u", "v", "p", "rho", "m"]
    data = np.column_stack([getattr(fluid, n) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="")


def main(argv: list[str] | None = None) -> int:
    """Run one case; arguments after ``--`` go to PySPH's Application unchanged."""
    argv = sys.argv[1:] if argv is None else list(argv)
    pysph_args: list[str] = []
    if "--" in argv:
        cut = argv.index("--")
        argv, pysph_args = argv[:cut], argv[cut + 1:]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", choices=sorted(SCHEMES))
    parser.add_argument("scheme", choices=sorted(KERNEL))
    parser.add_argument("--out", required=True, help="CSV to write")
    parser.add_argument("--dx", type=float, default=None, help="spacing (m)")
    parser.add_argument("--every", type=float, default=None,
                        help="sampling interval (s); 0 samples every step")
    parser.add_argument("--t-end", type=float, default=None, help="end time (s)")
    parser.add_argument("--dt", type=float, default=None, help="time step (s)")
    parser.add_argument("--alpha", type=float, default=None,
                        help="artificial viscosity coefficient (Monaghan's alpha)")
    parser.add_argument("--threads", type=int, default=0,
                        help="OpenMP threads (0: PySPH serial, without --openmp)")
    parser.add_argument("--work", default="/tmp/pysph_runner", help="PySPH's output folder")
    args = parser.parse_args(argv)

    case = make_case(args.scene, args.scheme, args.dx)
    if args.every is not None:
        case.every = args.every
    if args.t_end is not None:
        case.t_end = args.t_end
    if args.dt is not None:
        case.dt = args.dt
    if args.alpha is not None:
        case.alpha = args.alpha
    if args.threads > 0:
        os.environ["OMP_NUM_THREADS"] = str(args.threads)
        pysph_args = ["--openmp", *pysph_args]
    work = os.path.join(args.work, f"{case.scene}_{case.scheme}")
    app = build_application(case, work)
    start = time.perf_counter()
    app.run(["--disable-output", "-q", *pysph_args])
    wall = time.perf_counter() - start
    write_csv(args.out, app.observer.columns(), app.rows)
    write_particles(os.path.splitext(args.out)[0] + "_particles.csv", app.particles[0])
    n_solid = len(app.particles[1].x) if len(app.particles) > 1 else 0
    print(f"pysph_runner: {case.scene} {case.scheme} dx={case.dx:g} h={case.h:g} "
          f"dt={case.dt:.4g} c0={case.c0:.4g} layers={case.layers} "
          f"fluid={len(app.particles[0].x)} solid={n_solid} steps={app.solver.count} "
          f"t={app.solver.t:.6g} wall_s={wall:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
