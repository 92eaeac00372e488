"""The six-step Lagrangian fractional-step scheme (paper Section 3, eqs. 17-21).

    I    u*      = u^n + dt f
    II   r*      = r^n + dt u*
    I'   u*     += dt nu lap u* at r*, where the method has a viscosity      (viscosity.py)
    III  n*      = number density at r*; source (n* - n0) / n0            (eq. 37)
    IV   K p     = b: the pressure equation, free surface p = 0           (eqs. 19/43, 38)
    V    u^{n+1} = u* - (dt / rho) grad p                                  (eq. 20)
    VI   r^{n+1} = r^n + dt u^{n+1}                                        (eq. 21)

One neighbour search per step, at r*; steps III-V reuse it. The time step follows the
Courant number, dt = min(dt_max, C l0 / |u|max), within the viscosity's stable step where
there is one, and nothing else: an output time (a
snapshot, t_end) never shortens a step. The state at an output time is interpolated
linearly between the two steps around it (:func:`run_steps`), and the run ends with the
step that reaches t_end. Every failure is raised as a SimulationFailure with a named reason.

Why interpolate rather than approach an output time gradually: with the density source
(eq. 37) the right-hand side does not scale with dt while the Laplacian term scales with
dt^2, so the pressure of a step goes like 1/dt^2 and a step cut to half its length
quadruples it. A gradual approach bounds the change of dt from one step to the next only
while the Courant step does not fall faster than the approach's margin, which it does as the
flow speeds up (the seed dam break's front accelerates up to the first impact) or as a
splash collides; and since the flow after the impact is chaotic, any change of the steps
changes the run. With interpolation the steps are those of a run without output times, so
output times cannot change the answer at all; the price is that a snapshot is an
interpolation of two computed states (the scheme is first order in time, so it is as
accurate as either) and that the time series ends up to one step after t_end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .budgets import Budget
from .context import StepContext
from .errors import FailureReason, SimulationFailure, UnsupportedConfiguration
from .neighbors import find_neighbors, wrap
from .particles import FLUID, ParticleSet, largest_norm, rows_where
from .result import STAGES, StepRecord
from .scenes.base import Setup
from .strategies.approximation import Calibration
from .strategies.collisions import collide, collision_candidates, reflect_at_faces
from .strategies.density_weight import number_density
from .strategies.laplacian import pressure_stencil
from .strategies.pressure.equations import assemble
from .strategies.solver.kept_hierarchy import KeptHierarchy, unknown_ids
from .strategies.source import Source

PARTICLE_ARRAYS = ("position", "velocity", "kind", "layer", "pressure", "origin")
"""The ParticleSet fields, in its constructor's order."""
KEPT = "kept_"
"""Prefix of the kept hierarchy's arrays among a state's arrays."""


@dataclass
class StageTimer:
    seconds: dict = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    _last: float = 0.0

    def start(self) -> None:
        self._last = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] += now - self._last
        self._last = now


class Stepper:
    """Advances a Setup in time with the strategies of a RunConfig.

    ``static``: the Setup is a static scene's (it has a ``solve``); such a stepper holds
    the scene and its particles, and is solved once by simulation.simulate, never stepped.
    """

    def __init__(self, config, setup: Setup):
        self.config = config
        self.setup = setup
        self.ps: ParticleSet = setup.particles
        self.static = setup.solve is not None
        self.t = 0.0
        self.l0 = config.l0
        self.re = config.radius * config.l0
        self.dim = self.ps.dim
        self.approximation = config.strategy("approximation")
        self.laplacian = config.strategy("laplacian")
        self.gradient = config.strategy("gradient")
        self.pressure_eq = config.strategy("pressure")
        self.free_surface = config.strategy("free_surface")
        self.walls = config.strategy("walls")
        self.solver = config.strategy("solver")
        self.kept = KeptHierarchy()  # the solver's preconditioner, kept across steps
        self.source: Source = config.strategy("source")
        self.density_weight = config.strategy("density_weight")
        self.shifting = config.strategy("shifting")
        self.viscosity = config.strategy("viscosity")
        # The scene's velocity scale U = sqrt(2 P / rho), P its pressure scale.
        self.velocity_scale = float(np.sqrt(2.0 * max(setup.pressure_scale, 0.0) / config.rho))
        calib = Calibration.cached(self.dim, self.l0, self.re, self.density_weight)
        self.calib, self.n0, self.lattice_count = calib, calib.n0, calib.neighbours
        self.timer = StageTimer()
        self.n_removed = 0
        if setup.box is not None and not self.laplacian.periodic:
            raise UnsupportedConfiguration(
                f"laplacian {self.laplacian.name!r} does not support the periodic box of scene "
                f"{config.scene!r}; use collocation"
            )
        if setup.zero_mean_pressure and not self.solver.bordered:
            raise UnsupportedConfiguration(
                f"solver {self.solver.name!r} cannot solve the bordered pressure system of scene "
                f"{config.scene!r} (a zero on its diagonal); use auto, direct or amg"
            )
        self._masks()
        self.viscous_limit = self.viscosity.step_limit(self.re, self.velocity_scale)
        self.fallback_total = 0
        kinetic0, potential0 = self.fluid_energy()
        self.energy0 = kinetic0 + potential0
        heights = -(self.ps.position[self.fluid_rows] @ self.setup.gravity)
        spread = float(np.ptp(heights)) if len(heights) else 0.0
        self.energy_scale = max(kinetic0, len(heights) * spread)
        # The volume and energy budgets (budgets.py), measured beside the method, never fed back.
        self.budget = None if self.static else Budget(self.ps, setup.gravity, config.rho,
                                                      self.l0, setup.box)

    def _masks(self) -> None:
        self.fluid = self.ps.kind == FLUID
        self.fluid_rows = rows_where(self.fluid)  # for indexing (n, d) arrays: see rows_where
        self.carriers = self.walls.carriers(self.ps)
        self.kernel_rows = self.walls.kernel_rows(self.ps)
        # Particles that may get a Laplacian row or a gradient: only their clouds are fitted.
        self.has_row = self.walls.laplacian_rows(self.ps, np.zeros(self.ps.n, bool)) | self.fluid

    def next_dt(self) -> float:
        """The Courant step, within dt_max and the viscosity's stable step, checked
        against dt_min."""
        u = self.ps.velocity[self.fluid_rows]
        u_max = largest_norm(u)
        dt = min(self.config.dt_max, self.viscous_limit)
        if u_max > 0:
            dt = min(dt, self.config.courant * self.l0 / u_max)
        if dt < self.config.dt_min:
            raise SimulationFailure(
                FailureReason.TIMESTEP_COLLAPSE,
                f"Courant step {dt:.3g} s < dt_min {self.config.dt_min:g} s at t = {self.t:.4f} s "
                f"(|u|max = {u_max:.3g} m/s)",
            )
        return dt

    def step(self, dt: float) -> StepRecord:
        ps, fluid, rows_f, timer = self.ps, self.fluid, self.fluid_rows, self.timer
        cfg = self.config
        timer.start()
        # I, II
        u_star = ps.velocity.copy()
        u_star[rows_f] += dt * self.setup.gravity
        r_star = ps.position.copy()
        r_star[rows_f] += dt * u_star[rows_f]
        pairs = find_neighbors(r_star, self.re, self.setup.box)
        timer.lap("neighbours")
        # I': the viscous term, on u* at r* (strategies/viscosity.py).
        viscous = self.viscosity.acceleration(u_star, pairs, fluid, self.l0, self.velocity_scale)
        viscosity = 0.0
        if viscous is not None:
            before = self.budget.kinetic(u_star, rows_f)
            u_star[rows_f] += dt * viscous[rows_f]
            viscosity = self.budget.kinetic(u_star, rows_f) - before
        # III
        n_star = number_density(pairs, self.density_weight)
        surface = (  # a scene with no free surface has none to detect (Setup)
            np.zeros(ps.n, dtype=bool) if self.setup.zero_mean_pressure
            else self.free_surface.detect(n_star, pairs, self.calib)
        )
        # IV
        cloud = pairs.subset(self.carriers[pairs.j] & self.has_row[pairs.i])
        rows = self.walls.laplacian_rows(ps, surface)
        context = StepContext(
            cloud, self.l0, self.lattice_count, dt=dt, dt_max=cfg.dt_max, rows=rows,
            forced_kernel_rows=self.kernel_rows, fit_every_row=self.source.uses_operators,
            surface=surface,
        )
        ops, stencil, kernel_rows = pressure_stencil(self.approximation, self.laplacian, context)
        alpha = self.pressure_eq.compressibility_for(ps.pressure, self.setup.pressure_scale)
        source = self.source.rhs(context, n_star, self.n0, ops, u_star, alpha, ps.pressure)
        poor = ~ops.valid if kernel_rows is None else (~ops.valid | kernel_rows)
        n_fallback = int(np.count_nonzero(rows & poor & fluid))
        extra = self.walls.extra_rows(ps, pairs, cfg.rho, self.setup.gravity)
        system = assemble(
            stencil, rows, extra, source, dt, cfg.rho, alpha, self.l0,
            zero_mean=self.setup.zero_mean_pressure,
        )
        timer.lap("assembly")
        # The previous pressure is the first guess (a zero-mean system's multiplier: 0).
        guess = np.zeros(len(system.rhs))
        guess[: len(system.unknowns)] = ps.pressure[system.unknowns]
        ids = unknown_ids(ps.origin, system.unknowns, len(system.rhs))
        p_unknown, info = self.solver.solve(system.matrix, system.rhs, guess, self.kept, ids)
        timer.lap("solve")
        p = np.zeros(ps.n)
        # A zero-mean system has one more entry, its multiplier (pressure.with_zero_mean).
        p[system.unknowns] = p_unknown[: len(system.unknowns)]
        if self.setup.zero_mean_pressure:
            p[system.unknowns] -= p[system.unknowns].mean()
        raw = None  # the pressure as solved, kept when the clipping changes it (budgets)
        if self.pressure_eq.clip_negative:
            raw = p.copy() if (p < 0).any() else None
            # Koshizuka & Oka (1996): a liquid that cannot sustain tension.
            np.maximum(p, 0.0, out=p)
        # V, VI
        grad = self.gradient(context, p)
        velocity = u_star
        velocity[rows_f] -= (dt / cfg.rho) * grad[rows_f]
        clipping = 0.0 if raw is None else self.budget.clipping(
            velocity, velocity + (dt / cfg.rho) * (grad - self.gradient(context, raw)), dt, rows_f)
        ps.position[rows_f] += dt * velocity[rows_f]
        ps.velocity = velocity
        ps.pressure = p
        # The pairs found at r* hold every pair now closer than the collision distance as
        # long as no particle moved more than half the gap to the search radius since r*.
        shift = largest_norm(ps.position - r_star)
        candidates = collision_candidates(pairs, shift, cfg.collision_distance * self.l0)
        energy_before = self.budget.energy(ps)
        collide(
            ps, self.l0, dt, cfg.collision_distance, cfg.collision_restitution, self.setup.box,
            candidates, walls_only=cfg.collision_pairs == "wall",
        )
        reflected = 0 if not cfg.wall_reflection else reflect_at_faces(
            ps, self.setup.fluid_lower, self.setup.fluid_upper, self.setup.overflow_height)
        if self.setup.box is not None:
            ps.position[rows_f] = wrap(ps.position[rows_f], self.setup.box)
        energy_collided = self.budget.energy(ps)
        self.shifting.shift(ps, pairs, surface, fluid, self.l0, self.setup.box)
        budget = self.budget.record(ps, energy_before, energy_collided, clipping, viscosity)
        self.t += dt
        self.fallback_total += n_fallback
        fluid_pairs = fluid[pairs.j]
        fluid_neighbours = np.bincount(pairs.i[fluid_pairs], minlength=ps.n)
        observables = self.setup.observe(ps, fluid_neighbours) if self.setup.observe else {}
        record = StepRecord(
            t=self.t,
            dt=dt,
            p_max=float(p[rows_f].max()),
            p_min=float(p[rows_f].min()),
            u_max=largest_norm(velocity[rows_f]),
            iterations=info.iterations,
            residual=info.residual,
            n_unknowns=len(system.unknowns),
            n_surface=int(np.count_nonzero(surface & fluid)),
            n_fallback=n_fallback,
            n_removed=self.n_removed,
            n_reflected=reflected,
            **budget,
            observables=observables,
        )
        try:
            self.check(record)
        except SimulationFailure as failure:
            failure.record = record  # the failing step belongs in the time series too
            raise
        timer.lap("rest")
        return record

    def fluid_energy(self) -> tuple[float, float]:
        """Kinetic and potential energy of the fluid per unit particle mass,
        sum_i |u_i|^2 / 2 and -sum_i g . x_i."""
        u, x = self.ps.velocity[self.fluid_rows], self.ps.position[self.fluid_rows]
        return float(0.5 * (u**2).sum()), float(-(x @ self.setup.gravity).sum())

    def check(self, record: StepRecord) -> None:
        ps = self.ps
        if not (
            np.isfinite(ps.pressure).all()
            and np.isfinite(ps.velocity).all()
            and np.isfinite(ps.position).all()
        ):
            raise SimulationFailure(
                FailureReason.NAN,
                f"non-finite pressure, velocity or position at t = {self.t:.4f} s",
            )
        limit = self.config.p_limit * self.setup.pressure_scale
        worst = max(abs(record.p_max), abs(record.p_min))
        if worst > limit:
            raise SimulationFailure(
                FailureReason.PRESSURE_BLOWUP,
                f"|p| reached {worst:.4g} Pa > p_limit {self.config.p_limit:g} x "
                f"{self.setup.pressure_scale:.4g} Pa at t = {self.t:.4f} s",
            )
        growth = sum(self.fluid_energy()) - self.energy0
        if self.energy_scale > 0 and growth > self.config.energy_limit * self.energy_scale:
            raise SimulationFailure(
                FailureReason.ENERGY_GROWTH,
                f"the fluid's energy grew by {growth / self.energy_scale:.3g} x its scale "
                f"(> energy_limit {self.config.energy_limit:g}) by t = {self.t:.4f} s",
            )
        x = ps.position[self.fluid_rows]
        out = np.any((x < self.setup.fluid_lower) | (x > self.setup.fluid_upper), axis=1)
        over = out & (x[:, 1] > self.setup.overflow_height)
        if over.any():
            leaving = np.flatnonzero(self.fluid)[over]
            if self.budget is not None:
                record.energy_outflow = self.budget.carried_out(ps, leaving)
            self.remove(leaving)
            record.n_removed = self.n_removed
            out = out[~over]
            x = x[~over]
        if out.any():
            k = int(np.flatnonzero(out)[0])
            raise SimulationFailure(
                FailureReason.PARTICLE_ESCAPED,
                f"{int(out.sum())} fluid particle(s) crossed a wall by t = {self.t:.4f} s "
                f"(first at x = {np.array2string(x[k], precision=4)})",
            )

    def remove(self, indices: np.ndarray) -> None:
        """Take particles out of the simulation (they left the tank over a wall)."""
        keep = np.ones(self.ps.n, dtype=bool)
        keep[indices] = False
        ps = self.ps
        self.ps = ParticleSet(
            ps.position[keep], ps.velocity[keep], ps.kind[keep], ps.layer[keep], ps.pressure[keep],
            ps.origin[keep],
        )
        self.setup.particles = self.ps
        self.n_removed += len(indices)
        self._masks()

    def state(self) -> dict:
        """What the next step reads beyond the scene and the configuration: the particles
        (without those taken out; the pressure is the previous step's, which
        ``alpha_on_impact`` and the rate sources read), t, the counters, the energy
        reference and the solver's kept hierarchy (as the matrix it was built from, its
        arrays prefixed with KEPT). lagbench.checkpoint writes it; :meth:`restore` takes it back."""
        ps = self.ps
        kept_arrays, kept = self.kept.state()
        return {
            "arrays": {name: getattr(ps, name) for name in PARTICLE_ARRAYS}
            | {KEPT + name: value for name, value in kept_arrays.items()},
            "kept": kept, "t": self.t, "n_removed": self.n_removed,
            "fallback_total": self.fallback_total,
            "energy0": self.energy0, "energy_scale": self.energy_scale,
            "budget_steps": self.budget.steps, "stage_seconds": dict(self.timer.seconds),
        }

    def restore(self, state: dict) -> None:
        """Continue from a :meth:`state` of a stepper of the same configuration (its arrays
        are copied: the step updates its particles in place)."""
        self.ps = ParticleSet(*(np.array(state["arrays"][name]) for name in PARTICLE_ARRAYS))
        self.setup.particles = self.ps
        self.t, self.n_removed = state["t"], state["n_removed"]
        self.fallback_total = state["fallback_total"]
        self.energy0, self.energy_scale = state["energy0"], state["energy_scale"]
        self.budget.steps = state["budget_steps"]
        self.timer.seconds.update(state["stage_seconds"])
        arrays = state["arrays"]
        self.kept.restore(
            {name[len(KEPT):]: arrays[name] for name in arrays if name.startswith(KEPT)},
            state.get("kept", {}),
        )
        self._masks()


def run_steps(
    stepper: Stepper,
    t_end: float,
    on_step: Callable[[StepRecord], None] | None = None,
    on_snapshot: Callable[[float, ParticleSet], None] | None = None,
    before_step: Callable[[], None] | None = None,
) -> list[StepRecord]:
    """Advance until t_end is reached, in Courant steps. ``on_snapshot`` gets the state at
    every snapshot time up to t_end and at t_end itself, each interpolated between the two
    steps around it. Failures propagate; the records gathered so far stay in the list given
    to the callbacks. ``before_step`` runs before each step, where the state is whole and
    every snapshot up to t is taken (checkpoints)."""
    records: list[StepRecord] = []
    outputs = sorted({s for s in stepper.setup.snapshot_times if s < t_end - 1e-12} | {t_end})
    outputs = [s for s in outputs if s > stepper.t + 1e-12]
    while outputs:
        if before_step:
            before_step()
        dt = stepper.next_dt()
        t_before = stepper.t
        before = _state(stepper.ps) if on_snapshot and outputs[0] <= t_before + dt else None
        try:
            record = stepper.step(dt)
        except SimulationFailure as failure:
            if failure.record is not None:
                _keep(failure.record, records, on_step)
            raise
        _keep(record, records, on_step)
        while outputs and outputs[0] <= stepper.t + 1e-12:
            t_out = outputs.pop(0)
            if on_snapshot:
                weight = (t_out - t_before) / (stepper.t - t_before)
                on_snapshot(t_out, interpolate(before, stepper.ps, weight, stepper.setup.box))
    return records


def _state(ps: ParticleSet) -> ParticleSet:
    return ParticleSet(ps.position.copy(), ps.velocity.copy(), ps.kind, ps.layer,
                       ps.pressure.copy(), ps.origin)


def interpolate(
    before: ParticleSet, after: ParticleSet, weight: float, box: np.ndarray | None = None
) -> ParticleSet:
    """(1 - weight) before + weight after, particle by particle. Particles taken out during
    the step (over a side wall) are left out; positions, velocities and pressures are
    interpolated, the rest is ``after``'s. In a periodic ``box`` a particle that crossed a
    side moves by its shortest image."""
    if weight >= 1.0:
        return after
    # Removal only ever takes particles out, in order, so after's origins index before's.
    rows = np.searchsorted(before.origin, after.origin)
    moved = after.position - before.position[rows]
    if box is not None:
        moved -= box * np.round(moved / box)
    position = before.position[rows] + weight * moved
    if box is not None:
        position = wrap(position, box)
    velocity = (1.0 - weight) * before.velocity[rows] + weight * after.velocity
    pressure = (1.0 - weight) * before.pressure[rows] + weight * after.pressure
    return ParticleSet(position, velocity, after.kind, after.layer, pressure, after.origin)


def _keep(record: StepRecord, records: list[StepRecord], on_step) -> None:
    records.append(record)
    if on_step:
        on_step(record)
