"""Budgets (lagbench.budgets): the volume measure on lattices where the area is known, and
the volume and energy budgets of runs where they are known: a tank at rest, free fall."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from lagbench.budgets import VOLUME_EVERY, Budget, budget_metrics, fluid_volume
from lagbench.config import build_config
from lagbench.particles import FLUID, ParticleSet, lattice
from lagbench.scenes.base import Setup
from lagbench.simulation import run, simulate
from lagbench.stepper import Stepper, run_steps

L0 = 0.015
BLOCK = lattice((80, 40), L0, (0.0, 0.0))
AREA = len(BLOCK) * L0**2


def rotation(angle: float) -> np.ndarray:
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def test_lattice_block_reads_its_area():
    # Edges 0.007 l0 inside and corners 0.23 l0^2 short: -0.08 % of 3,200 l0^2.
    assert fluid_volume(BLOCK, L0) / AREA - 1 == pytest.approx(-8e-4, abs=2e-4)


@pytest.mark.parametrize("offset", [(0.37, 0.11), (-12.5, 3.999), (1e3, -7.25)])
def test_translation_changes_nothing(offset):
    # The grid is laid from the particles' lowest corner: only round-off can differ.
    moved = BLOCK + np.array(offset) * L0
    assert fluid_volume(moved, L0) == pytest.approx(fluid_volume(BLOCK, L0), rel=1e-9)


@pytest.mark.parametrize("angle", [0.1, 0.3, np.pi / 4, 1.0])
def test_rotation_keeps_the_area(angle):
    assert fluid_volume(BLOCK @ rotation(angle).T, L0) / AREA - 1 == pytest.approx(
        -8e-4, abs=3e-4)


@pytest.mark.parametrize("seed", range(4))
def test_disorder_does_not_change_the_area(seed):
    # Measured over these four draws: -0.03 to -0.18 % (the rough edges).
    rng = np.random.default_rng(seed)
    jittered = BLOCK + rng.uniform(-0.3, 0.3, BLOCK.shape) * L0
    assert abs(fluid_volume(jittered, L0) / AREA - 1) < 2e-3


def test_compression_is_measured():
    # A cloud compressed to spacing s occupies N s^2; the edges give back a little of it.
    for s in (0.99, 0.98):
        change = fluid_volume(BLOCK * s, L0) / fluid_volume(BLOCK, L0) - 1
        # Measured: 0.947 and 0.950; the level line moves out as c rises inside.
        assert 0.93 < change / (s * s - 1) < 0.97


def test_droplets_count_their_own_volume():
    apart = np.array([[0.0, 0.0], [10 * L0, 0.0], [0.0, 10 * L0]])
    assert fluid_volume(apart, L0) == pytest.approx(3 * L0**2, rel=1e-12)
    assert fluid_volume(np.empty((0, 2)), L0) == 0.0
    assert np.isnan(fluid_volume(np.zeros((4, 3)), L0))  # two dimensions only


def test_tank_at_rest_keeps_volume_and_energy():
    """The hydrostatic tank: alpha = 1e-6 1/Pa lets the column compress by alpha p, at most
    alpha rho g H = 0.29 % at the floor; the measure adds its own 0.1 %. The energy (all
    potential) changes by twice the mean compression at most, 0.29 %, plus 0.1 %."""
    config = build_config("hydrostatic", {"l0": 0.0146, "t_end": 0.2})
    result = simulate(config)
    assert result.ok
    bound = config.alpha * config.rho * config.g * 0.292
    m = result.metrics
    assert abs(m["volume_rel_error_max"]) < bound + 1e-3
    assert abs(m["volume_rel_error_end"]) < bound + 1e-3
    assert abs(m["energy_rel_change_max"]) < bound + 1e-3
    series = result.timeseries
    assert series["volume"].notna().sum() == len(series) // VOLUME_EVERY
    assert "volume_warning" not in m and m["collision_energy_removed"] == 0.0


def free_fall_stepper() -> Stepper:
    """A 12 x 12 patch of fluid particles 3 l0 apart, no walls, released at rest in gravity:
    no particle has a neighbour, so every one is a free-surface particle and p = 0; no
    collisions, no shifting (the drop's scene supplies the rest of the method)."""
    config = build_config("elliptical_drop", {
        "g": 9.81, "l0": 0.05, "collision_distance": 0, "shifting": "none", "t_end": 0.05,
        "dt_max": 2e-3})
    ps = ParticleSet.block(lattice((12, 12), 0.15, (0.0, 1.0)), FLUID)
    setup = Setup(particles=ps, gravity=np.array([0.0, -9.81]), pressure_scale=1e3,
                  fluid_lower=np.full(2, -np.inf), fluid_upper=np.full(2, np.inf))
    return Stepper(config, setup)


def test_free_fall_exchanges_energy_exactly():
    """With p = 0 the step gives u += g dt and x += dt u: the kinetic energy gains
    m (g . u dt + g^2 dt^2 / 2) per particle, the potential loses m (g . u dt + g^2 dt^2),
    so the total falls by m g^2 dt^2 / 2 per particle and step, to round-off."""
    stepper = free_fall_stepper()
    budget = stepper.budget
    records = run_steps(stepper, 0.05)
    kinetic = records[-1].energy_kinetic
    potential = records[-1].energy_potential - budget.energies(free_fall_stepper().ps)[1]
    n, g = 144, 9.81
    integrator = -0.5 * budget.mass * n * g**2 * sum(r.dt**2 for r in records)
    assert kinetic > 0 and potential < 0
    assert kinetic + potential == pytest.approx(integrator, rel=1e-9)
    assert max(abs(r.p_max) + abs(r.p_min) for r in records) == 0.0
    for r in records:
        assert r.energy_collisions == 0.0 and r.energy_shifting == 0.0
        assert r.energy_clipping == 0.0


def test_clipping_energy_is_recorded_only_when_clipping():
    clipped = simulate(build_config("dam_break", {"method": "paper_remedied", "t_end": 0.02}))
    unclipped = simulate(build_config("dam_break", {
        "method": "paper_remedied", "t_end": 0.02, "pressure.clip_negative": "false"}))
    assert (unclipped.timeseries["energy_clipping"] == 0.0).all()
    changes = clipped.timeseries["energy_clipping"]
    assert np.isfinite(changes).all() and (changes != 0.0).any()
    total = clipped.metrics["clipping_energy_change"]
    assert total == pytest.approx(changes.sum() / clipped.metrics["energy_initial"])


def test_budget_reference_is_the_initial_state():
    config = build_config("dam_break", {"l0": 0.0146})
    stepper = Stepper(config, config.scene_object().build(config))
    ref = stepper.budget.reference
    # The column stands on the floor face: E_p = m g sum (y - floor) = rho g W H^2 / 2.
    W, H = 10 * 0.0146, 20 * 0.0146
    assert ref.energy == pytest.approx(config.rho * config.g * W * H**2 / 2, rel=1e-12)
    # The measure's own error on a 10 x 20 block: edges 0.007 l0 in, corners 0.23 l0^2 off.
    assert ref.volume / (W * H) - 1 == pytest.approx(-6.7e-3, abs=5e-4)
    assert ref.scale == ref.energy


def test_summary_warns_past_the_volume_limit(tmp_path):
    config = build_config("hydrostatic", {"l0": 0.0146, "t_end": 0.03, "volume_limit": 1e-9})
    run(config, tmp_path / "run")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["warnings"] == [summary["metrics"]["volume_warning"]]
    assert (tmp_path / "run" / "budgets.png").exists()
    quiet = dataclasses.replace(config, volume_limit=0.5)
    run(quiet, tmp_path / "quiet")
    assert json.loads((tmp_path / "quiet" / "summary.json").read_text())["warnings"] == []


def test_budget_of_a_periodic_box_has_no_volume():
    ps = ParticleSet.block(lattice((4, 4), 0.1, (0.05, 0.05)), FLUID)
    budget = Budget(ps, np.zeros(2), 1000.0, 0.1, np.array([0.4, 0.4]))
    assert np.isnan(budget.reference.volume)


def test_a_strained_lattice_keeps_its_area():
    """The elliptical drop's lattice under the exact, area-preserving flow to t = 0.0076 s,
    strained to (0.51, 1.94): its rows along y are then almost 2 l0 apart, and it reads
    -0.48 % (-0.09 % strained to (0.6, 1.67))."""
    from lagbench.scenes.elliptical_drop import EllipticalDrop, exact_axes

    x = EllipticalDrop().particles(0.05, 1000.0).position
    start = fluid_volume(x, 0.05)
    for stretch, bound in ((0.6, 1.5e-3), (exact_axes(0.0076)[1], 6e-3)):
        strained = x * np.array([stretch, 1 / stretch])
        assert abs(fluid_volume(strained, 0.05) / start - 1) < bound


def test_particles_leaving_over_a_wall_carry_their_volume_and_energy():
    """A particle above the right wall's top and beyond it is taken out at the end of the
    step: the step's record holds the E_k + E_p it carried, the count, and the summary
    its V0 = l0^2 as a fraction of the initial volume, beside the fluid left in the tank."""
    config = build_config("dam_break", {"l0": 0.0146, "t_end": 0.01})
    stepper = Stepper(config, config.scene_object().build(config))
    records = run_steps(stepper, 0.005)
    ps, setup, budget = stepper.ps, stepper.setup, stepper.budget
    leaving = int(np.flatnonzero(ps.kind == FLUID)[0])
    ps.position[leaving] = [setup.fluid_upper[0] + config.l0, setup.overflow_height + 0.05]
    ps.velocity[leaving] = [1.5, 2.0]
    # Budget.base is the base's -g . x (the potential per unit mass there).
    potential = config.g * ps.position[leaving, 1] - budget.base
    expected = budget.mass * (0.5 * (1.5**2 + 2.0**2) + potential)
    n_fluid = ps.count(FLUID)
    stepper.check(records[-1])
    assert records[-1].energy_outflow == pytest.approx(expected, rel=1e-12)
    assert records[-1].n_removed == 1 and stepper.ps.count(FLUID) == n_fluid - 1
    records += run_steps(stepper, 0.01)
    result_series = pd.DataFrame([dataclasses.asdict(r) for r in records])
    metrics = budget_metrics(result_series, budget, stepper.ps, config.volume_limit)
    assert metrics["outflow_particles"] == 1
    assert metrics["outflow_volume"] == pytest.approx(config.l0**2 / budget.reference.volume,
                                                      rel=1e-12)
    assert metrics["outflow_energy"] == pytest.approx(expected / budget.reference.scale,
                                                      rel=1e-12)


def test_a_run_with_no_outflow_says_so():
    config = build_config("hydrostatic", {"l0": 0.0146, "t_end": 0.02})
    m = simulate(config).metrics
    assert m["outflow_particles"] == 0 and m["outflow_volume"] == 0.0
    assert m["outflow_energy"] == 0.0
