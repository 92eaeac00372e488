"""Right-hand sides of the pressure system (strategies/source.py) and the Mach-number alpha
(strategies/pressure/mach.py): every registered source on the fields it must get exactly."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.neighbors import find_neighbors
from lagbench.particles import lattice
from lagbench.strategies.pressure.equations import PRESSURE_EQUATIONS
from lagbench.strategies.source import SOURCES

from .helpers import step_context

L0, DT, N0 = 0.01, 1e-3, 6.5


@pytest.fixture(scope="module")
def cloud():
    """A 12 x 12 lattice, its pairs at 2.1 l0 and the seed's quadratic operators."""
    x = lattice((12, 12), L0, (0.0, 0.0))
    pairs = find_neighbors(x, 2.1 * L0, None)
    ops = build_config("dam_break").strategy("approximation").operators(pairs, L0)
    return x, pairs, ops


def source_of(name, cloud, n_star, u_star, alpha=0.0, previous=None):
    x, pairs, ops = cloud
    previous = np.zeros(len(x)) if previous is None else previous
    return SOURCES.resolve(name).rhs(step_context(pairs, L0, DT), n_star, N0, ops, u_star,
                                     alpha, previous)


@pytest.mark.parametrize("name", SOURCES.names())
def test_every_source_vanishes_on_a_lattice_at_rest(name, cloud):
    x = cloud[0]
    b = source_of(name, cloud, np.full(len(x), N0), np.zeros_like(x))
    np.testing.assert_allclose(b, 0.0, rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", SOURCES.names())
def test_every_source_is_positive_where_the_fluid_is_compressed(name, cloud):
    """A uniform contraction u* = -c x, seen at a number density above n0: every source
    asks for a pressure maximum (b > 0) on the rows whose fit is exact."""
    x, _, ops = cloud
    b = source_of(name, cloud, np.full(len(x), 1.01 * N0), -50.0 * (x - x.mean(axis=0)))
    assert np.all(b[ops.valid] > 0)


def test_error_compensating_source_is_exact_on_a_linear_field(cloud):
    """u* = c x + const has div u* = 2 c on every row fitted exactly, so b is Khayyer &
    Gotoh's s (1 + |eps|) + |s| eps + alpha p^n with s = -2 c dt, to round-off, for any
    number density and previous pressure."""
    x, _, ops = cloud
    rng = np.random.default_rng(11)
    c, alpha = 40.0, 1e-6
    n_star = N0 * (1 + rng.uniform(-0.05, 0.05, len(x)))
    previous = rng.uniform(0.0, 3000.0, len(x))
    b = source_of("error_compensating", cloud, n_star, c * x + [0.2, -0.1], alpha, previous)
    s = -2 * c * DT
    eps = (n_star - N0) / N0 - alpha * previous
    expected = s * (1 + np.abs(eps)) + abs(s) * eps + alpha * previous
    np.testing.assert_allclose(b[ops.valid], expected[ops.valid], rtol=1e-9, atol=1e-14)
    assert ops.valid.sum() > 50


def test_error_compensating_source_leaves_a_fluid_at_rest_alone(cloud):
    """Where nothing moves (div u* = 0) the volume error gets no weight: b = alpha p^n for
    any number density, so a column at rest in alpha equilibrium is a fixed point."""
    x, _, ops = cloud
    rng = np.random.default_rng(3)
    alpha, previous = 1e-6, rng.uniform(0.0, 3000.0, len(x))
    n_star = N0 * (1 + rng.uniform(-0.05, 0.05, len(x)))
    b = source_of("error_compensating", cloud, n_star, np.tile([0.3, -0.2], (len(x), 1)),
                  alpha, previous)
    np.testing.assert_allclose(b[ops.valid], alpha * previous[ops.valid], rtol=1e-9,
                               atol=1e-15)


def test_mach_alpha_is_a_sound_speed_ten_times_the_speed_scale():
    """On the seed tank (P = rho g H, U = sqrt(2 g H)) alpha = 1 / (rho c^2), c = U / 0.1."""
    rho, g, H = 1000.0, 9.81, 0.292
    alpha = PRESSURE_EQUATIONS.resolve("alpha_mach").compressibility_for(
        np.zeros(3), rho * g * H
    )
    assert 1 / np.sqrt(rho * alpha) == pytest.approx(10 * np.sqrt(2 * g * H), rel=1e-12)
    half = PRESSURE_EQUATIONS.resolve("alpha_mach:mach=0.05")
    assert half.compressibility_for(np.zeros(3), rho * g * H) == pytest.approx(alpha / 4)


@pytest.mark.parametrize("spec", ["alpha_mach:mach=0", "alpha_mach:mach=1.5"])
def test_mach_alpha_refuses_a_mach_number_outside_zero_one(spec):
    with pytest.raises(ConfigError, match="mach must lie strictly between 0 and 1"):
        PRESSURE_EQUATIONS.resolve(spec)


def test_mach_alpha_refuses_a_scene_without_a_pressure_scale():
    with pytest.raises(ConfigError, match="positive pressure scale"):
        PRESSURE_EQUATIONS.resolve("alpha_mach").compressibility_for(np.zeros(3), 0.0)


@pytest.mark.parametrize("ratio", [1.0, 0.5, 0.1])
def test_fixed_rate_mixed_source_weights_the_volume_error_by_the_step_squared(cloud, ratio):
    """With ``fixed_rate`` the volume error enters with gamma (dt / dt_max)^2, so that
    gamma e / dt^2, the correction per unit time, is gamma e / dt_max^2 whatever the
    step; the divergence and equation-of-state terms are those of a mixed source with that
    weight, to round-off."""
    x, pairs, ops = cloud
    rng = np.random.default_rng(5)
    n_star = N0 * (1 + rng.uniform(-0.05, 0.05, len(x)))
    u_star = rng.normal(0.0, 1.0, size=x.shape)
    previous = rng.uniform(0.0, 1e3, len(x))
    dt, alpha, gamma = DT * ratio, 1e-6, 0.05
    fixed = SOURCES.resolve(f"mixed:gamma={gamma},fixed_rate=true")
    context = step_context(pairs, L0, dt, dt_max=DT)
    assert fixed.weight(context) == pytest.approx(gamma * ratio**2, rel=1e-15)
    plain = SOURCES.resolve(f"mixed:gamma={gamma * ratio**2}")
    np.testing.assert_allclose(
        fixed.rhs(context, n_star, N0, ops, u_star, alpha, previous),
        plain.rhs(context, n_star, N0, ops, u_star, alpha, previous), rtol=1e-13, atol=1e-16)
    # The weight per unit time, gamma (dt/dt_max)^2 / dt^2, does not depend on the step.
    assert fixed.weight(context) / dt**2 == pytest.approx(gamma / DT**2, rel=1e-13)


def test_fixed_rate_is_the_plain_weight_in_a_static_solve(cloud):
    _, pairs, _ = cloud
    fixed = SOURCES.resolve("mixed:gamma=0.05,fixed_rate=true")
    assert fixed.weight(step_context(pairs, L0, 0.0)) == 0.05
