"""Inviscid Taylor-Green vortex on the periodic unit square: a steady solution of Euler's
equations (Taylor & Green 1937), the standard test of a particle method's pressure
gradient with no free surface and no walls:

    u = -U cos(2 pi x) sin(2 pi y),   v = U sin(2 pi x) cos(2 pi y),
    p = -(rho U^2 / 4) (cos(4 pi x) + cos(4 pi y)).

The particles move along the closed streamlines while the Eulerian field stays put, so the
exact velocity of a particle is the field at its current position. Particles start on the
nodes ((i + 1/2) l0, (j + 1/2) l0) of the box [0, 1)^2; neighbours are found with the
periodic search of neighbors.py (minimum-image displacements, positions wrapped each step).

No free surface: no particle is a surface particle, whatever free-surface test the method
uses (``Setup.zero_mean_pressure``), so the pressure is fixed only up to a constant, and
the scene fixes it explicitly (``Setup.zero_mean_pressure``): the pressure system is bordered
by the row p_0 = 0 and a uniform multiplier source (pressure.with_zero_mean), and p is then
shifted to zero mean, as the exact p has over the square. Pinning one particle to p = 0
without the multiplier is not enough: with the non-symmetric collocation matrix the pin's
dropped equation acts as a point source that grows without bound.
Errors are taken about the mean all the same.

Observables per step and metrics at t_end (over all particles, exact fields at the particle
positions):
``velocity_error_l2`` = ||u - u_exact|| / ||u_exact||; ``pressure_error_l2`` =
||(p - mean p) - (p_exact - mean p_exact)|| / ||p_exact - mean p_exact||;
``t_disorder``: the first time the velocity error exceeds ``disorder_threshold``
(NaN if it never does within the run; when only the state that failed a step's checks
exceeds it, the time of the last recorded step): the time until the particles spoil the
vortex.

Run defaults: g = 0; dt_max = 0.01 s so that the Courant number sets the step (dt = C l0 /
U, proportional to l0, as the order study needs); l0 = 1/32; t_end = 0.1 s. The scene sets no
method choice; it refuses a method that clips negative pressures (``clip_negative``), since
its pressure has both signs about its gauge. What the method meets here: the shearing
lattice changes the MPS number density by more than the physical O(dt^2) source of a step
(the density source swings the pressure), the MPS gradient is O(1) wrong on the strained
cloud, and the flow squeezes the lattice at its hyperbolic stagnation points by
exp(-2 pi U t), bringing neighbours within 0.8 l0 at t = ln(1.25) / (2 pi U) = 0.036 s by
design (collisions then spoil the vortex); the ``divergence`` preset (methods.py) answers
each.

What ends the run: the same stretching. Along the other axis the spacing grows as
l0 exp(2 pi U t); once it exceeds the radius, a cloud has no neighbours left along that
axis, the quadratic fit degenerates and the pressure blows up, at
t ~ ln(radius / l0) / (2 pi U) whatever l0 (about 0.12 s for radius 2.1 and 0.18 s for
radius 3.1 at the default U = 1 m/s), unless the method regularises the particles.

References
----------
.. [1] Taylor, G. I. & Green, A. E. (1937). Mechanism of the production of small eddies
   from large ones. Proceedings of the Royal Society A 158, 499-521.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, UnsupportedConfiguration
from ..particles import FLUID, ParticleSet, lattice
from .base import SCENES, ResultsLayout, Setup


def vortex_velocity(x: np.ndarray, U: float) -> np.ndarray:
    a, b = 2 * np.pi * x[:, 0], 2 * np.pi * x[:, 1]
    return np.stack([-U * np.cos(a) * np.sin(b), U * np.sin(a) * np.cos(b)], axis=1)


def vortex_pressure(x: np.ndarray, U: float, rho: float) -> np.ndarray:
    return -(rho * U**2 / 4) * (np.cos(4 * np.pi * x[:, 0]) + np.cos(4 * np.pi * x[:, 1]))


def vortex_errors(ps: ParticleSet, U: float, rho: float) -> dict[str, float]:
    u_exact = vortex_velocity(ps.position, U)
    p_exact = vortex_pressure(ps.position, U, rho)
    p_exact = p_exact - p_exact.mean()
    p = ps.pressure - ps.pressure.mean()
    return {
        "velocity_error_l2": float(
            np.linalg.norm(ps.velocity - u_exact) / np.linalg.norm(u_exact)
        ),
        "pressure_error_l2": float(np.linalg.norm(p - p_exact) / np.linalg.norm(p_exact)),
    }


@SCENES.register("taylor_green")
@dataclass(frozen=True)
class TaylorGreen:
    velocity: float = 1.0
    """U (m/s)."""
    disorder_threshold: float = 0.1
    """The velocity error (relative L2) that counts as spoilt, for ``t_disorder``."""

    run_defaults = {"t_end": 0.1, "g": 0.0, "l0": 1 / 32, "dt_max": 0.01}
    results_layout = ResultsLayout(
        required=("t", "velocity_error_l2"),
        optional={"pressure_error_l2": ("pressure_error_l2",)},
        headline=("velocity_error_l2", "t_disorder"),
        conventions=(
            "t in s; velocity_error_l2, pressure_error_l2: the relative L2 errors against "
            "the exact vortex over all particles (pressure of zero mean) at each row; from a "
            "time series alone the final errors are its last row's"),
    )

    def refuse(self, config) -> None:
        """Refuse a method this scene cannot carry: clipping a pressure of zero mean."""
        if config.strategy("pressure").clip_negative:
            raise UnsupportedConfiguration(
                f"taylor_green cannot carry method {config.method!r} with negative pressures "
                "clipped: its pressure has zero mean and both signs; choose a method without "
                "clipping (divergence, at_rest) or --set pressure.clip_negative=false"
            )

    def columns(self, l0: float) -> int:
        count = int(round(1.0 / l0))
        if abs(count * l0 - 1.0) > 1e-9 or count < 8:
            raise ConfigError(f"taylor_green needs l0 = 1/N with N >= 8, got l0 = {l0}")
        return count

    def particle_count(self, config) -> int:
        return self.columns(config.l0) ** 2

    def build(self, config) -> Setup:
        count = self.columns(config.l0)
        U, rho = self.velocity, config.rho
        ps = ParticleSet.block(lattice((count, count), config.l0, (config.l0 / 2,) * 2), FLUID)
        ps.velocity = vortex_velocity(ps.position, U)
        ps.pressure = vortex_pressure(ps.position, U, rho)

        def observe(particles, fluid_neighbours):
            return vortex_errors(particles, U, rho)

        def metrics(series, particles):
            if particles is None:  # a time series alone: the errors at its last row
                errors = {k: float(series[k].iloc[-1]) if k in series else float("nan")
                          for k in ("velocity_error_l2", "pressure_error_l2")}
            else:
                errors = vortex_errors(particles, U, rho)
            spoilt = series["t"][series["velocity_error_l2"] > self.disorder_threshold]
            t_disorder = float(spoilt.iloc[0]) if len(spoilt) else float("nan")
            if not len(spoilt) and errors["velocity_error_l2"] > self.disorder_threshold:
                # The final state is past the threshold but not in the series: the step that
                # failed its checks (a blow-up). It came right after the last recorded one.
                t_disorder = float(series["t"].iloc[-1])
            return {**errors, "t_disorder": t_disorder}

        return Setup(
            particles=ps,
            gravity=np.zeros(2),
            pressure_scale=rho * U**2 / 2,
            fluid_lower=np.full(2, -np.inf),
            fluid_upper=np.full(2, np.inf),
            box=np.ones(2),
            observe=observe,
            metrics=metrics,
            zero_mean_pressure=True,
        )
