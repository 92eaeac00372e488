"""Elliptical drop (Monaghan 1994, "Simulating free surface flows with SPH", J. Comput. Phys.
110, 399-406): a free drop with a linear velocity field, no gravity, no walls.

A circle of radius R = 1 m starts with u = -A x, v = A y, A(0) = 100 1/s. The flow stays
linear, u = -A(t) x, v = A(t) y, and the drop an ellipse with semi-axes a (along x) and
b = R^2 / a (along y, area conserved), where (Euler's equations with p = 0 on the ellipse)

    dA/dt = A^2 (a^4 - 1) / (a^4 + 1),    da/dt = -a A       (a, b in units of R),
    p = p0 (1 - x^2 / a^2 - y^2 / b^2),    p0 = rho A^2 a^2 / (a^4 + 1)  (R = 1).

The ODE is integrated with scipy's solve_ivp (rtol 1e-12): at t = 0.0076 s, b = 1.9445 m.

Measured from the particles (all fluid particles have the same volume):

``semi_major_axis``: b = R sqrt(sum (y - ybar)^2 / sum (y0 - ybar0)^2), the ratio of the
second moments now and at t = 0. The exact flow maps every particle linearly,
y -> (b / R) y, so this ratio is exactly b for the exact motion of any initial cloud, and the
lattice's own stair-cased circle does not enter; ``semi_major_axis_exact``, and
``semi_major_axis_rel_error`` = measured / exact - 1 (signed);
``centre_pressure``: c0 of a least-squares fit p = c0 + c1 x^2 + c2 y^2 + c3 xy over the
particles inside half the measured ellipse (x^2/a^2 + y^2/b^2 < 1/4), against p0:
``centre_pressure_rel_error``; ``pressure_error_l2``: ||p - p_exact(x)|| / ||p_exact(x)|| over
all fluid particles, the exact field taken at the particles' positions.

Run defaults: g = 0; l0 = 1/20 m (1,264 particles); dt_max = 1e-4 s (the Courant step at
|u| = 100 m/s). The scene sets no method choice. What the method meets here: pressures of
MPa (alpha p of eq. 43 is then as large as the Laplacian term), a lattice strained to
(0.51, 1/0.51) whose MPS number density grows although its area does not, and neighbours
closer than 0.8 l0 by design; the ``divergence_quartic`` preset (methods.py) answers each.

References
----------
.. [1] Monaghan, J. J. (1994). Simulating free surface flows with SPH. Journal of
   Computational Physics 110, 399-406.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import ConfigError
from ..particles import FLUID, ParticleSet, lattice
from .base import SCENES, ResultsLayout, Setup


@lru_cache(maxsize=32)
def exact_axes(t: float, A0: float = 100.0) -> tuple[float, float]:
    """(A, a) at time t from Monaghan's ODE, with a(0) = 1 (lengths in units of R)."""

    def rhs(_t, y):
        A, a = y
        return [A * A * (a**4 - 1) / (a**4 + 1), -a * A]

    if t == 0:
        return A0, 1.0
    from scipy.integrate import solve_ivp  # here: it slows every start-up

    sol = solve_ivp(rhs, (0.0, t), [A0, 1.0], rtol=1e-12, atol=1e-12)
    A, a = sol.y[:, -1]
    return float(A), float(a)


def exact_pressure(x: np.ndarray, rho: float, A: float, a: float, R: float) -> np.ndarray:
    """p = p0 (1 - x^2/a^2 - y^2/b^2) with a, b in metres (a R, R / a) and p0 of the ODE."""
    p0 = rho * A**2 * (a * R) ** 2 / (a**4 + 1)
    return p0 * (1.0 - (x[:, 0] / (a * R)) ** 2 - (x[:, 1] * a / R) ** 2)


def second_moment_axis(y: np.ndarray, y0: np.ndarray, R: float) -> float:
    return float(R * np.sqrt(((y - y.mean()) ** 2).sum() / ((y0 - y0.mean()) ** 2).sum()))


@SCENES.register("elliptical_drop")
@dataclass(frozen=True)
class EllipticalDrop:
    radius: float = 1.0
    """Initial drop radius R (m). The ODE is written in units of R: A(0) sets the time scale."""
    strain_rate: float = 100.0
    """A(0) (1/s)."""

    run_defaults = {"t_end": 0.0076, "g": 0.0, "l0": 0.05, "dt_max": 1e-4}
    results_layout = ResultsLayout(
        required=("t", "semi_major_axis"),
        particle_metrics=("semi_minor_axis", "centre_pressure", "centre_pressure_rel_error",
                          "pressure_error_l2"),
        headline=("semi_major_axis_rel_error",),
        conventions=(
            "t in s; semi_major_axis (m): R sqrt(sum (y - ybar)^2 / sum (y0 - ybar0)^2), the "
            "ratio of second moments now and at t = 0 (from a time series alone, b is this "
            "column interpolated at t_end). Particles (x, y, p) at t_end, in the order of "
            "lagbench's lattice (round(2R/l0) nodes a side centred on 0, those inside R), "
            "give the rest"),
    )

    def columns(self, l0: float) -> int:
        count = int(round(2 * self.radius / l0))
        if count < 6:
            raise ConfigError(f"elliptical_drop: l0 = {l0} m gives fewer than 6 particles across")
        return count

    def particle_count(self, config) -> int:
        """The lattice nodes inside the circle, to the circle's area (counting them exactly
        costs one pass per column, too long for the spacings this must refuse)."""
        return int(np.ceil(np.pi / 4 * self.columns(config.l0) ** 2))

    def particles(self, l0: float, rho: float) -> ParticleSet:
        count = self.columns(l0)
        nodes = lattice((count, count), l0, (-(count - 1) * l0 / 2,) * 2)
        ps = ParticleSet.block(nodes[(nodes**2).sum(axis=1) < self.radius**2], FLUID)
        A = self.strain_rate
        ps.velocity[:, 0] = -A * ps.position[:, 0]
        ps.velocity[:, 1] = A * ps.position[:, 1]
        # The exact initial pressure: only the snapshot at t = 0 shows it, since every step
        # solves its own pressure from the predicted positions.
        ps.pressure = exact_pressure(ps.position, rho, A, 1.0, self.radius)
        return ps

    def build(self, config) -> Setup:
        R, A0, rho = self.radius, self.strain_rate, config.rho
        ps = self.particles(config.l0, rho)
        y0 = ps.position[:, 1].copy()
        x0 = ps.position[:, 0].copy()

        def observe(particles, fluid_neighbours):
            return {"semi_major_axis": second_moment_axis(particles.position[:, 1], y0, R)}

        def metrics(series, particles):
            # The final particles are at t_end (interpolated) when the run got there, where
            # the series' last step may have passed it.
            t_final = min(float(series["t"].iloc[-1]), config.t_end)
            A, a = exact_axes(t_final, A0)
            if particles is None:  # a time series alone (another code's results)
                b = float(np.interp(t_final, series["t"], series["semi_major_axis"]))
                nan = float("nan")
                return {"semi_major_axis": b, "semi_major_axis_exact": R / a,
                        "semi_major_axis_rel_error": b / (R / a) - 1.0,
                        "semi_minor_axis": nan, "semi_minor_axis_exact": a * R,
                        "centre_pressure": nan,
                        "centre_pressure_exact": rho * A**2 * (a * R) ** 2 / (a**4 + 1),
                        "centre_pressure_rel_error": nan, "pressure_error_l2": nan}
            x = particles.position - particles.position.mean(axis=0)
            b = second_moment_axis(x[:, 1], y0, R)
            a_measured = second_moment_axis(x[:, 0], x0, R)
            p, p_exact = particles.pressure, exact_pressure(x, rho, A, a, R)
            inner = (x[:, 0] / a_measured) ** 2 + (x[:, 1] / b) ** 2 < 0.25
            design = np.stack([np.ones(inner.sum()), x[inner, 0] ** 2, x[inner, 1] ** 2,
                               x[inner, 0] * x[inner, 1]], axis=1)
            centre = float(np.linalg.lstsq(design, p[inner], rcond=None)[0][0])
            p0 = rho * A**2 * (a * R) ** 2 / (a**4 + 1)
            return {
                "semi_major_axis": b,
                "semi_major_axis_exact": R / a,
                "semi_major_axis_rel_error": b / (R / a) - 1.0,
                "semi_minor_axis": a_measured,
                "semi_minor_axis_exact": a * R,
                "centre_pressure": centre,
                "centre_pressure_exact": p0,
                "centre_pressure_rel_error": centre / p0 - 1.0,
                "pressure_error_l2": float(
                    np.linalg.norm(p - p_exact) / np.linalg.norm(p_exact)
                ),
            }

        t_end = config.t_end
        return Setup(
            particles=ps,
            gravity=np.zeros(2),
            pressure_scale=rho * A0**2 * R**2 / 2,
            fluid_lower=np.full(2, -np.inf),
            fluid_upper=np.full(2, np.inf),
            snapshot_times=tuple(t_end * k / 4 for k in (1, 2, 3)),
            observe=observe,
            metrics=metrics,
            info={"exact_semi_major_axis_at_t_end": R / exact_axes(t_end, A0)[1]},
        )
