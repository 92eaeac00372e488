"""Run configuration: the paper's defaults, the seed scene, and refusals that say what is
accepted."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from lagbench.config import STRATEGY_FAMILIES, RunConfig, accepted_keys, build_config
from lagbench.errors import ConfigError
from lagbench.particles import DUMMY, FLUID, WALL
from lagbench.strategies.approximation import APPROXIMATIONS, KernelMPS
from lagbench.strategies.pressure.equations import PRESSURE_EQUATIONS
from lagbench.strategies.weights import MPSWeight, TruncatedGaussianWeight, WendlandWeight


@pytest.fixture(scope="module")
def seed_config():
    return build_config("dam_break")


PAPER_DEFAULTS = dict(
    l0=0.0073, radius=2.1, courant=0.2, dt_max=1e-3, beta=0.95, alpha=1e-6, rho=1000.0, g=9.81,
    t_end=1.0,
)


@pytest.mark.parametrize("key", PAPER_DEFAULTS)
def test_dam_break_defaults_are_the_papers(seed_config, key):
    assert getattr(seed_config, key) == pytest.approx(PAPER_DEFAULTS[key], rel=1e-15)


def test_paper_scalars_reach_their_strategies(seed_config):
    assert seed_config.strategy("free_surface").beta == 0.95
    assert seed_config.strategy("pressure").compressibility == 1e-6


def test_seed_scene_has_800_fluid_and_498_solid_particles(seed_config):
    setup = seed_config.scene_object().build(seed_config)
    ps = setup.particles
    assert ps.count(FLUID) == 800
    assert ps.count(WALL) + ps.count(DUMMY) == 498
    assert ps.n == 1298
    # the fluid column is 20 x 40 spacings: L x 2L with L = 0.146 m
    fluid = ps.position[ps.fluid]
    extent = fluid.max(axis=0) - fluid.min(axis=0) + seed_config.l0
    np.testing.assert_allclose(extent, [0.146, 0.292], rtol=1e-12)
    assert setup.info["hydrostatic_bottom_pressure"] == pytest.approx(1000 * 9.81 * 0.292)


def test_solid_particles_lie_on_the_fluid_lattice(seed_config):
    ps = seed_config.scene_object().build(seed_config).particles
    nodes = ps.position / seed_config.l0
    np.testing.assert_allclose(nodes, np.rint(nodes), atol=1e-9)
    assert len(np.unique(np.rint(nodes), axis=0)) == ps.n  # no two particles coincide


@pytest.mark.parametrize(
    ("overrides", "names"),
    [
        ({"nope": 1}, ["unknown key 'nope'", "l0", "radius", "column_width"]),
        ({"approximation": "nope"}, ["unknown approximation 'nope'", *APPROXIMATIONS.names()]),
        ({"solver": "gauss"}, ["unknown solver", "direct", "amg"]),
        ({"approximation": "mls2:foo=1"}, ["no parameter 'foo'", "weight", "rcond"]),
        ({"approximation.foo": 1}, ["no parameter 'foo'", "weight", "rcond"]),
        ({"approximation": "mls2:rcond"}, ["key=value"]),
        ({"l0": "abc"}, ["l0", "must be a number"]),
        ({"approximation": "mls2:rcond=abc"}, ["rcond", "must be a number"]),
        ({"wall_layers": "many"}, ["wall_layers", "must be a number"]),
        ({"radius": "nan"}, ["radius", "finite"]),
        ({"l0": 0}, ["l0 must be a positive number"]),
        ({"l0": "-0.01"}, ["l0 must be a positive number"]),
        ({"courant": 0}, ["courant must be a positive number"]),
        ({"courant": -0.2}, ["courant must be a positive number"]),
        ({"checkpoint_every": 0}, ["checkpoint_every must be a positive number"]),
        ({"radius": 1.2}, ["too small", "'mls2'", "1.5"]),
        ({"approximation": "kernel", "radius": 1.0}, ["too small", "'kernel'", "1.1"]),
        ({"approximation": "mls1"}, ["collocation", "kernel or mls2"]),
        ({"dt_max": 1e-9}, ["dt_min", "dt_max"]),
        ({"collision_pairs": "fluid"}, ["collision_pairs", "all, wall", "'fluid'"]),
    ],
    ids=lambda v: "-".join(f"{k}={v[k]}" for k in v) if isinstance(v, dict) else None,
)
def test_refusals_name_what_is_accepted(overrides, names):
    with pytest.raises(ConfigError) as refusal:
        build_config("dam_break", overrides)
    for name in names:
        assert name in str(refusal.value)


def test_unknown_scene_refused():
    with pytest.raises(ConfigError, match="accepted: .*dam_break"):
        build_config("dam_brake")


def test_strategy_spec_with_parameters():
    config = build_config("dam_break", {"approximation": "mls2:weight=mps,rcond=1e-10"})
    approximation = config.strategy("approximation")
    assert approximation.name == "mls2"
    assert approximation.weight == MPSWeight()
    assert approximation.rcond == 1e-10


def test_dotted_key_sets_a_strategy_parameter():
    config = build_config("dam_break", {"approximation.weight": "mps"})
    assert config.approximation.weight == MPSWeight()
    config = build_config("dam_break", {"solver": "amg", "solver.krylov": "cg",
                                        "solver.method": "smoothed_aggregation"})
    solver = config.strategy("solver")
    assert (solver.name, solver.krylov, solver.method) == ("amg", "cg", "smoothed_aggregation")


def test_command_line_text_is_coerced():
    config = build_config("dam_break", {"l0": "0.01", "courant": "0.1", "wall_layers": "4",
                                        "solver": "amg:maxiter=50"})
    assert config.l0 == 0.01 and config.courant == 0.1
    assert config.scene_object().wall_layers == 4
    assert config.strategy("solver").maxiter == 50
    assert isinstance(config.strategy("solver").maxiter, int)


def test_as_dict_records_every_strategy(seed_config):
    record = seed_config.as_dict()
    for family in STRATEGY_FAMILIES:
        assert record[family]["name"] == seed_config.strategy(family).name
    assert record["scene_params"]["column_width"] == 0.146
    assert set(accepted_keys("dam_break")) >= set(PAPER_DEFAULTS)


@pytest.mark.parametrize(
    "overrides",
    [
        {"approximation": "mls2:weight=nope"},
        {"approximation.weight": "nope"},
        {"approximation": "kernel:weight=nope"},
        {"gradient": "mps:weight=nope"},
        {"gradient": "mls:weight=nope"},
        {"walls": "extrapolated:weight=nope"},
    ],
    ids=["mls2", "dotted", "kernel", "mps-gradient", "mls-gradient", "walls"],
)
def test_unknown_weight_inside_a_strategy_refused(overrides):
    """A weight named inside a strategy is refused when the run is configured, not inside
    its first time step."""
    with pytest.raises(ConfigError, match="accepted: gaussian, mps, quartic, wendland"):
        build_config("dam_break", overrides)


def test_a_replaced_config_keeps_its_strategies_and_scene():
    import dataclasses

    config = build_config("hydrostatic", {"alpha": "1e-5", "wall_layers": "4"})
    copy = dataclasses.replace(config, t_end=0.5)
    assert copy.strategy("pressure") == config.strategy("pressure")
    assert copy.strategy("pressure").alpha == 1e-5
    assert copy.strategy("source") == config.strategy("source")
    assert copy.scene_object() == config.scene_object()
    assert copy.scene_object().wall_layers == 4
    assert copy.as_dict() == {**config.as_dict(), "t_end": 0.5}


def test_strategy_fields_and_nested_strategies_hold_instances():
    config = build_config("dam_break", {"walls": "extrapolated:weight=gaussian:shape=0.3"})
    for family, registry in STRATEGY_FAMILIES.items():
        assert registry.holds(getattr(config, family)), family
    assert config.walls.weight == TruncatedGaussianWeight(shape=0.3)
    assert config.as_dict()["walls"] == {"name": "extrapolated", "weight": "gaussian:shape=0.3"}
    hand_made = RunConfig(approximation="kernel:weight=wendland")
    assert hand_made.approximation == KernelMPS(weight=WendlandWeight())


def test_shared_parameters_reach_only_the_strategies_that_declare_them():
    @dataclass(frozen=True)
    class AlphaNotShared:
        alpha: float = 1e-6
        clip_negative = True

        def compressibility_for(self, previous_pressure, scale):
            return self.alpha

    PRESSURE_EQUATIONS.register("alpha_not_shared_test_only")(AlphaNotShared)
    try:
        overrides = {"alpha": "3e-6", "beta": "0.9"}
        declared = build_config("dam_break", overrides)
        assert declared.pressure.alpha == 3e-6 and declared.free_surface.beta == 0.9
        undeclared = build_config(
            "dam_break", {**overrides, "pressure": "alpha_not_shared_test_only"}
        )
        assert undeclared.pressure.alpha == 1e-6
    finally:
        PRESSURE_EQUATIONS.unregister("alpha_not_shared_test_only")
