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

    python -m lagbench.peers.pysph_runner dam_break sisph --out out/dam_break_sisph.csv --threads 2
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time

import numpy as np

from .pysph_cases import (
    KERNEL,
    RHO0,
    SCHEMES,
    Case,
    G,
    Observer,
    make_case,
)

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
