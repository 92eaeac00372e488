"""Budgets of a run: the fluid's volume and mechanical energy, and the energy that the
collisions, the particle shifting, the clipping of negative pressures and a viscosity change.

Volume
------
The fluid occupies the region where the particles' concentration reaches one half,

    Omega = {x : c(x) >= 1/2},   c(x) = sum_j V0 W(|x - x_j|, h),

with V0 = l0^d the volume each particle was given at the start, W the Wendland C2 kernel of
support 2h and h = SMOOTHING l0, plus V0 for each fluid particle outside Omega (a droplet
too small to raise c to one half on its own):

    V = |Omega| + V0 #{i : c(x_i) < 1/2}.

Only the positions and the initial spacing enter, so the measure is the same for every
method. Why this and not a sum over particles: in the interior of any cloud of the right
density c averages 1 whatever the arrangement, so the area does not depend on how the
particles are ordered, where the union of l0 x l0 squares around them loses the gaps a
disordered cloud leaves between its squares (on the 80 x 40 block below, rasterised at
l0/20: -6.3 % jittered by 0.1 l0, -17 % by 0.3 l0, -6.2 % rotated by 0.3 rad, against
-0.08 to -0.18 % here); at a flat free surface or wall the level 1/2 of a symmetric kernel
lies half a spacing beyond the last row, where the fluid ends; and a cloud compressed to
spacing s occupies N s^d, which is what is measured, where a sum of volumes V0 never
changes (and a cloud spread beyond its spacing, with c still above 1/2, reads as a gain).
|Omega| is read on a grid of spacing GRID l0, each node counting the fraction of its cell
on the inner side of the level line from c and its gradient (exact for a level line along
an axis), with grad c summed analytically.
Measured (tests/test_budgets.py): an 80 x 40 lattice block reads N V0 within -0.08 % and a
10 x 20 one within -0.67 % (its edges read 0.007 l0 inside, each corner 0.23 l0^2 short: the
error is constant while the shape is, and V is compared with its own start); the same after
any translation to 1e-12 (the grid is laid from the particles' lowest corner); within -0.08
% after rotations of 0.1 to 1 rad; jittered by up to 0.3 l0, -0.03 to -0.18 % (four draws;
the rough edges); the elliptical drop's lattice under its exact, area-preserving flow to t =
0.0076 s, strained to (0.51, 1.94), -0.48 %. A uniform compression of 1 % or 2 % of the area
is read as 0.95 of itself on the 80 x 40 block: the level line moves out by about 0.016 l0
per 1 % as c rises inside. Splashes: a lone particle counts V0 exactly, a lone pair 1.34 V0
each (c is 0.49 at each, and their own area adds), a line of 20 particles 0.90 V0 each, a 3
x 3 cluster 0.88 and a film two particles thick 0.97: thin films and small clusters are
counted short by up to an eighth of their volume. On a splashing flow the measure's own
parameters show: the final state of dam_break_pressure (default method) reads +1.41 % at
H/40 and +1.18 % at H/80; with a grid of l0/4 +1.11 and +1.14 %, with h = l0 +0.77 and +0.95
%, with h = 1.5 l0 +1.69 and +1.26 %: an uncertainty of a few tenths of a percent that
shrinks with l0, on a gain the choices agree on. A measure costs about 30 ms at 3,200
particles, so it is taken every VOLUME_EVERY steps (the other rows are empty) and at the
run's end: about 2 % of dam_break_pressure at H/40, whose steps took 126 ms each on the same
(loaded) machine.
Two dimensions only (NaN otherwise), and not in a periodic box, which the fluid fills.

Energy
------
Per unit length in 2-D (J/m; J in 3-D), with every fluid particle of mass m = rho l0^d:
E_k = m sum_i |u_i|^2 / 2, E_p = m sum_i (-g . x_i) - N m (-g . x_base), the height measured
from the base: half a spacing below the lowest fluid particle at the start (a tank's floor
face). The energy scale of the relative figures is E_k + E_p at the start. Per step:

- ``energy_collisions``: E after the collision step minus E before it (the velocity
  change and the position change it makes);
- ``energy_shifting``: E after the shifting minus E before it (the shifted positions'
  potential energy and the carried velocities' kinetic energy);
- ``energy_viscosity``: E_k of the predictor u* with the viscous term minus without it
  (strategies/viscosity.py; zero without a viscosity);
- ``energy_clipping``: E at the end of step V-VI with the clipped pressure minus E with the
  pressure as solved, the same u* and the same gradient operator (a second gradient, taken
  only on a step that clipped anything):
  m sum_i [ (|u_i^c|^2 - |u_i^r|^2) / 2 - dt g . (u_i^c - u_i^r) ].
  With ``paper_remedied`` the seed dam break clips on 453 of its 455 steps to 0.3 s and
  the second gradient costs 0.5 % of the run; to 0.1 s the clipping changed its energy by
  -0.94 % of E0.

The semi-implicit step itself changes E by -m g^2 dt^2 / 2 per particle and step in free
fall (tests/test_budgets.py); the budgets do not attribute that part.

Outflow
-------
A particle that leaves a tank over the top of a side wall is taken out of the run
(Stepper.check). The volume and the energy above are those of the fluid left in the
domain; what left is measured beside them, so that a run whose jet overtops a wall is not
read as one that compressed its fluid or dissipated its energy: ``outflow_volume``, V0
per particle taken out (a lone droplet's own measure), and ``outflow_energy``, the
E_k + E_p each carried at the step it left (``energy_outflow`` per step), both as
fractions of the same references as the figures they stand beside, with
``outflow_particles`` the count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compiled.occupied import at_points, concentration_grid, occupied_area
from .particles import FLUID, ParticleSet, rows_where

SMOOTHING = 1.2
"""h of the concentration, in l0: above 1.06 l0 a lone particle's peak stays below 1/2."""
GRID = 0.5
"""Node spacing of the concentration grid, in l0."""
LEVEL = 0.5
VOLUME_EVERY = 10
"""Steps between two measures of the volume."""
MAX_NODES = 50_000_000
"""Largest grid (a splash thrown far from the tank): beyond it the volume is NaN."""
BUDGET_COLUMNS = ("volume", "energy_kinetic", "energy_potential", "energy_collisions",
                  "energy_shifting", "energy_clipping", "energy_viscosity")
"""The budget columns of the time series (StepRecord fields)."""


def fluid_volume(position: np.ndarray, l0: float) -> float:
    """V of the module docstring for the fluid particles at ``position`` (m^2 in 2-D)."""
    if position.ndim != 2 or position.shape[1] != 2:
        return float("nan")
    if len(position) == 0:
        return 0.0
    h, spacing = SMOOTHING * l0, GRID * l0
    lower = position.min(axis=0) - 2 * h - spacing
    counts = np.ceil((position.max(axis=0) + 2 * h + spacing - lower) / spacing).astype(int) + 1
    if not np.isfinite(lower).all() or counts.prod() > MAX_NODES:
        return float("nan")
    position = np.ascontiguousarray(position, dtype=float)
    c, cx, cy = concentration_grid(position, l0**2, h, spacing, lower, int(counts[0]),
                                   int(counts[1]))
    droplets = np.count_nonzero(at_points(c, spacing, lower, position) < LEVEL)
    return float(occupied_area(c, cx, cy, spacing, LEVEL) + droplets * l0**2)


@dataclass(frozen=True)
class Reference:
    """The start of a run: volume (m^d), energy and its scale (J/m)."""

    volume: float
    energy: float
    scale: float


class Budget:
    """The budgets of one run: its reference state and the per-step measures."""

    def __init__(self, particles: ParticleSet, gravity: np.ndarray, rho: float, l0: float,
                 box: np.ndarray | None):
        self.gravity, self.l0 = np.asarray(gravity, float), l0
        self.mass = rho * l0**particles.dim
        self.periodic = box is not None
        x = particles.position[particles.kind == FLUID]
        self.base = float((-(x @ self.gravity)).min()) if len(x) else 0.0
        if len(x) and np.any(self.gravity):
            self.base -= 0.5 * l0 * float(np.linalg.norm(self.gravity))
        kinetic, potential = self.energies(particles)
        self.reference = Reference(self.volume(particles), kinetic + potential,
                                   kinetic + potential)
        self.steps = 0
        """Steps measured so far (the volume is taken every VOLUME_EVERY)."""

    def energies(self, particles: ParticleSet) -> tuple[float, float]:
        """(E_k, E_p) of the fluid (J/m in 2-D)."""
        rows = rows_where(particles.kind == FLUID)
        x = particles.position[rows]
        kinetic = self.kinetic(particles.velocity, rows)
        potential = self.mass * (float(-(x @ self.gravity).sum()) - len(x) * self.base)
        return kinetic, potential

    def energy(self, particles: ParticleSet) -> float:
        return sum(self.energies(particles))

    def volume(self, particles: ParticleSet) -> float:
        if self.periodic:
            return float("nan")
        return fluid_volume(particles.position[particles.kind == FLUID], self.l0)

    def carried_out(self, particles: ParticleSet, indices: np.ndarray) -> float:
        """E_k + E_p (J/m in 2-D) of the particles ``indices``, as they leave the domain."""
        x, u = particles.position[indices], particles.velocity[indices]
        return self.mass * (0.5 * float((u**2).sum())
                            + float(-(x @ self.gravity).sum()) - len(x) * self.base)

    def clipping(self, clipped: np.ndarray, raw: np.ndarray, dt: float, rows) -> float:
        """E with the clipped velocities minus E with the unclipped ones (module
        docstring), from the fluid rows of both."""
        uc, ur = clipped[rows], raw[rows]
        kinetic = 0.5 * float((uc**2).sum() - (ur**2).sum())
        return self.mass * (kinetic - dt * float(((uc - ur) @ self.gravity).sum()))

    def kinetic(self, velocity: np.ndarray, rows) -> float:
        """E_k of ``velocity`` over the fluid ``rows`` (J/m in 2-D)."""
        return 0.5 * self.mass * float((velocity[rows] ** 2).sum())

    def record(self, particles: ParticleSet, before_collisions: float,
               after_collisions: float, clipping: float,
               viscosity: float = 0.0) -> dict[str, float]:
        """The budget fields of a StepRecord for the state at the end of a step, from E
        before and after its collisions (the shifting came after them), its clipping's
        change and its viscosity's."""
        self.steps += 1
        kinetic, potential = self.energies(particles)
        due = self.steps % VOLUME_EVERY == 0
        return {"volume": self.volume(particles) if due else float("nan"),
                "energy_kinetic": kinetic, "energy_potential": potential,
                "energy_collisions": after_collisions - before_collisions,
                "energy_shifting": kinetic + potential - after_collisions,
                "energy_clipping": clipping, "energy_viscosity": viscosity}


def signed_largest(values: np.ndarray) -> float:
    """The entry of largest magnitude, with its sign (NaN for none)."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(values[np.argmax(np.abs(values))]) if len(values) else float("nan")


def budget_metrics(series, budget: Budget, particles: ParticleSet,
                   volume_limit: float) -> dict[str, float | str]:
    """The summary's budget figures: volume and energy changes as signed fractions of the
    start (``*_end`` at the final state, ``*_max`` the largest in magnitude over the
    measured steps and the end), and the collisions', shifting's and clipping's total
    change of the energy as fractions of the energy scale (``collision_energy_removed``
    positive for energy removed); the outflow over the walls (module docstring) and the
    particles the wall reflection mirrored back (``wall_reflections``, whose energy change
    is the collisions'); ``volume_warning`` when |volume_rel_error_max| exceeds
    ``volume_limit``."""
    ref = budget.reference
    if not set(BUDGET_COLUMNS) <= set(series.columns):
        return {}
    volume_end = budget.volume(particles)
    volume = np.r_[series["volume"].to_numpy(float), volume_end] / ref.volume - 1.0
    energy = (series["energy_kinetic"] + series["energy_potential"]).to_numpy(float)
    scale = ref.scale if ref.scale > 0 else float("nan")
    relative = np.r_[energy, budget.energy(particles)] / scale - ref.energy / scale
    out: dict[str, float | str] = {
        "volume_initial": ref.volume,
        "volume_rel_error_end": float(volume[-1]),
        "volume_rel_error_max": signed_largest(volume),
        "energy_initial": ref.energy,
        "energy_rel_change_end": float(relative[-1]),
        "energy_rel_change_max": signed_largest(relative),
        "collision_energy_removed": float(-series["energy_collisions"].sum() / scale),
        "shifting_energy_change": float(series["energy_shifting"].sum() / scale),
        "clipping_energy_change": float(series["energy_clipping"].sum() / scale),
        "viscous_energy_change": float(series["energy_viscosity"].sum() / scale),
    }
    if "n_reflected" in series.columns:
        out["wall_reflections"] = float(series["n_reflected"].sum())
    if "n_removed" in series.columns and not budget.periodic:
        taken = int(series["n_removed"].iloc[-1]) if len(series) else 0
        carried = series["energy_outflow"].sum() if "energy_outflow" in series.columns else 0.0
        out |= {"outflow_particles": float(taken),
                "outflow_volume": taken * budget.l0**particles.dim / ref.volume,
                "outflow_energy": float(carried / scale)}
    worst = out["volume_rel_error_max"]
    if np.isfinite(worst) and abs(worst) > volume_limit:
        out["volume_warning"] = (f"the fluid's volume changed by {100 * worst:+.2f} % of its "
                                 f"initial value (volume_limit {100 * volume_limit:g} %)")
        if out.get("outflow_particles"):
            out["volume_warning"] += (f"; {100 * out['outflow_volume']:.2f} % left the domain "
                                      f"over its walls")
    return out
