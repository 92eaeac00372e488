"""The hydrostatic tank: the column at rest stays at rest, and the mixed source's rate form
has the column at rest as its fixed point."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.neighbors import find_neighbors
from lagbench.particles import lattice
from lagbench.simulation import build_stepper, simulate
from lagbench.strategies.source import SOURCES

from .helpers import step_context


def test_mixed_source_keeps_a_column_at_rest_in_alpha_equilibrium():
    """div u* = 0 and a volume error e = alpha p^n: b = alpha p^n, so K p = b with K =
    -(dt^2/rho) lap + alpha I is solved by p = p^n wherever lap p^n = 0 (a linear field)."""
    rng = np.random.default_rng(7)
    l0, alpha, gamma = 0.01, 1e-6, 0.05
    x = lattice((12, 12), l0, (0.0, 0.0))
    pairs = find_neighbors(x, 2.1 * l0, None)
    ops = build_config("dam_break").strategy("approximation").operators(pairs, l0)
    p_previous = 1000 * 9.81 * (0.2 - x[:, 1]) + rng.uniform(0, 1)  # linear, any offset
    n0 = 6.5
    n_star = n0 * (1 + alpha * p_previous)
    u_star = np.tile([0.3, -0.2], (len(x), 1))  # uniform: divergence free
    mixed = SOURCES.resolve(f"mixed:gamma={gamma}")
    b = mixed.rhs(step_context(pairs, l0, 1e-3), n_star, n0, ops, u_star, alpha, p_previous)
    np.testing.assert_allclose(b, alpha * p_previous, rtol=1e-9, atol=1e-12)


def test_mixed_source_without_compressibility_is_divergence_plus_volume_error():
    l0 = 0.01
    x = lattice((10, 10), l0, (0.0, 0.0))
    pairs = find_neighbors(x, 2.1 * l0, None)
    ops = build_config("dam_break").strategy("approximation").operators(pairs, l0)
    u_star = np.c_[x[:, 0], np.zeros(len(x))]  # div u* = 1 where the fit is exact
    n_star = np.full(len(x), 6.0)
    b = SOURCES.resolve("mixed:gamma=0.5").rhs(
        step_context(pairs, l0, 1e-3), n_star, 6.0, ops, u_star, 0.0, x[:, 0]
    )
    bulk = ops.valid
    np.testing.assert_allclose(b[bulk], -1e-3, rtol=1e-8)


def test_drift_follows_particles_after_one_is_taken_out():
    stepper = build_stepper(build_config("hydrostatic", {"method": "at_rest", "l0": "0.0146"}))
    n, fluid = stepper.ps.n, np.flatnonzero(stepper.ps.fluid)
    stepper.ps.position[fluid[1]] += [0.0, 0.5 * stepper.l0]
    stepper.remove(fluid[:1])
    np.testing.assert_array_equal(stepper.ps.origin, np.delete(np.arange(n), fluid[0]))
    observed = stepper.setup.observe(stepper.ps, np.zeros(stepper.ps.n))
    assert observed["max_drift_l0"] == pytest.approx(0.5)


@pytest.mark.slow
def test_the_column_stays_at_rest_for_one_second():
    result = simulate(build_config("hydrostatic", {"method": "at_rest"}))
    assert result.ok, result.status
    m = result.metrics
    assert abs(m["bottom_pressure_rel_error"]) <= 0.03
    # The wall sensors (1 l0 and 3 l0 above the floor) read rho g (H - y) within 2 %.
    assert abs(m["sensor_s1_rel_error"]) <= 0.02
    assert abs(m["sensor_s3_rel_error"]) <= 0.02
    assert m["max_drift_l0"] <= 1.0
    # At rest, not sloshing: the failing variants reach 0.05-0.25 m/s.
    assert result.timeseries["u_max"].iloc[-200:].max() < 0.02


@pytest.mark.slow
def test_the_tanks_method_also_runs_the_seed_dam_break():
    """One method for both tests: the tank's choices on the paper's dam break reach t = 1 s
    within 12 % of Martin & Moyce (measured: front 10.8 % over the 14 points inside the
    tank; height 5.0 % over all 17 points, 1.0 % over tau <= 2.5)."""
    result = simulate(build_config("dam_break", {"method": "at_rest"}))
    assert result.ok, result.status
    assert result.metrics["front_error_mean_rel"] <= 0.12
    assert result.metrics["height_error_mean_rel"] <= 0.10
    assert result.metrics["height_error_tau_le_2_5"] <= 0.05
