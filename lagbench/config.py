"""Run configuration: one frozen record of every parameter and strategy of a run.

The field defaults are the seed paper's Section 9 with its four remedies (the
``paper_remedied`` preset of methods.py). ``build_config`` applies a method preset (the
``method`` key, default :data:`~lagbench.methods.DEFAULT_METHOD`), then the scene's
``run_defaults`` (scene-only keys: end time, gravity, resolution), then ``--set``-style
overrides; it coerces their types and validates the whole, refusing anything it cannot use
with a message that says what is wrong and what is accepted.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, get_type_hints

from .errors import ConfigError, UnsupportedConfiguration
from .methods import DEFAULT_METHOD, method_named
from .registry import coerce_value, parse_spec_string, spec_of
from .scenes import SCENES
from .strategies.approximation import APPROXIMATIONS, QuadraticLeastSquares
from .strategies.approximation.base import Approximation
from .strategies.free_surface import FREE_SURFACE, BetaNumberDensity, FreeSurface
from .strategies.gradient import GRADIENTS, Gradient, MPSGradient
from .strategies.laplacian import LAPLACIANS, Laplacian, PointCollocation
from .strategies.pressure.equations import PRESSURE_EQUATIONS, AlphaCompressible, PressureEquation
from .strategies.pressure.mach import AlphaFromMach  # noqa: F401  (registers alpha_mach)
from .strategies.shifting import SHIFTING, NoShifting, Shifting
from .strategies.solver.solvers import SOLVERS, AutoSolver, Solver
from .strategies.source import SOURCES, DensitySource, Source
from .strategies.viscosity import VISCOSITY, Inviscid, Viscosity
from .strategies.walls import WALL_MODELS, MPSWalls, WallModel
from .strategies.weights import WEIGHTS, MPSWeight, Weight

STRATEGY_FAMILIES = {
    "approximation": APPROXIMATIONS,
    "laplacian": LAPLACIANS,
    "gradient": GRADIENTS,
    "pressure": PRESSURE_EQUATIONS,
    "free_surface": FREE_SURFACE,
    "walls": WALL_MODELS,
    "solver": SOLVERS,
    "source": SOURCES,
    "density_weight": WEIGHTS,
    "shifting": SHIFTING,
    "viscosity": VISCOSITY,
}


@dataclass(frozen=True)
class RunConfig:
    scene: str = "dam_break"
    method: str = "paper_remedied"
    """The method preset the choices came from (methods.py); --set may override some."""
    l0: float = 0.0073
    """Initial particle spacing (m)."""
    radius: float = 2.1
    """Weighting radius in units of l0."""
    courant: float = 0.2
    """C = dt |u|max / l0."""
    dt_max: float = 1e-3
    dt_min: float = 1e-8
    """A step below this is a failure (``timestep_collapse``)."""
    t_end: float = 1.0
    beta: float = 0.95
    alpha: float = 1e-6
    rho: float = 1000.0
    g: float = 9.81
    p_limit: float = 50.0
    """Pressure blow-up bound, in units of the scene's hydrostatic pressure scale."""
    energy_limit: float = 0.5
    """Energy growth bound: the fluid's kinetic plus potential energy may not rise above its
    initial value by more than this times the scene's energy scale (the larger of the
    initial kinetic energy and the potential energy of the column's height); an inviscid
    run can only lose energy, so growth is an instability (``energy_growth``)."""
    volume_limit: float = 0.01
    """The fraction of its initial volume the fluid may gain or lose (lagbench.budgets)
    before the run's summary warns (``volume_warning``); a warning, not a failure."""
    wall_reflection: bool = False
    """Mirror a fluid particle that crossed a tank's wall-particle line back into the tank,
    its normal velocity reversed (strategies/collisions.reflect_at_faces), where it would
    otherwise end the run as ``particle_escaped``."""
    collision_distance: float = 0.8
    """Pairs closer than this (in l0) collide inelastically after each step; 0 is off."""
    collision_restitution: float = 0.2
    collision_pairs: str = "all"
    """Which close pairs collide: ``all`` (fluid-fluid and fluid-wall) or ``wall`` (a fluid
    particle and a wall particle only: a guard against wall penetration that leaves the
    fluid's own dynamics to the pressure)."""
    checkpoint_every: float = 60.0
    """Seconds of wall time between the checkpoints a run into a folder writes (for
    ``--resume``); it changes when files are written, never a number of the run."""
    approximation: Approximation = QuadraticLeastSquares()
    laplacian: Laplacian = PointCollocation()
    gradient: Gradient = MPSGradient()
    pressure: PressureEquation = AlphaCompressible()
    free_surface: FreeSurface = BetaNumberDensity()
    walls: WallModel = MPSWalls()
    solver: Solver = AutoSolver()
    source: Source = DensitySource()
    density_weight: Weight = MPSWeight()
    shifting: Shifting = NoShifting()
    viscosity: Viscosity = Inviscid()
    scene_params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        # A spec in a hand-made RunConfig (or a dataclasses.replace) is resolved once, here,
        # with the strategy's own defaults; build_config passes instances, resolved with
        # the config's shared parameters (alpha, beta).
        for family, registry in STRATEGY_FAMILIES.items():
            value = getattr(self, family)
            if not registry.holds(value):
                object.__setattr__(self, family, registry.resolve(value))

    def strategy(self, family: str):
        """The strategy instance of a family (the field of that name)."""
        return getattr(self, family)

    def scene_object(self):
        """The scene with this config's scene parameters (``scene_params`` holds them all)."""
        return SCENES.resolve((self.scene, dict(self.scene_params)))

    def as_dict(self, operational: bool = True) -> dict[str, Any]:
        """Every parameter, strategies as their specs; ``operational=False`` leaves out the
        OPERATIONAL_KEYS, for identities of what a run computes (a case's folder, a
        checkpoint's fingerprint)."""
        out = {}
        for f in dataclasses.fields(self):
            if f.name == "scene_params" or (not operational and f.name in OPERATIONAL_KEYS):
                continue
            out[f.name] = (
                spec_of(self.strategy(f.name))
                if f.name in STRATEGY_FAMILIES
                else getattr(self, f.name)
            )
        out["scene_params"] = dict(self.scene_params)
        return out


OPERATIONAL_KEYS = ("checkpoint_every", "volume_limit")
"""Run parameters that change how a run is carried out or reported, never what it computes
(``volume_limit`` only sets when the summary warns)."""

COLLISION_PAIRS = ("all", "wall")
"""The accepted values of ``collision_pairs``."""

POSITIVE_KEYS = (
    "l0", "radius", "courant", "dt_max", "dt_min", "t_end", "rho", "p_limit", "energy_limit",
    "checkpoint_every", "volume_limit",
)


def accepted_keys(scene: str) -> list[str]:
    skip = ("scene", "scene_params")  # method is a key too: --method NAME, method = "NAME"
    base = [f.name for f in dataclasses.fields(RunConfig) if f.name not in skip]
    return base + list(SCENES.parameters(scene))


def build_config(
    scene: str, overrides: dict[str, Any] | None = None, check_support: bool = True
) -> RunConfig:
    """Resolve a scene's configuration with overrides (values may be command-line text).

    ``check_support=False`` skips the checks that raise UnsupportedConfiguration, for a
    study that records such a case as failed instead of refusing its file."""
    scene_cls = SCENES.get_class(scene)
    hints = get_type_hints(RunConfig)
    run_fields = {f.name for f in dataclasses.fields(RunConfig)} - {"scene", "scene_params"}
    overrides = dict(overrides or {})
    method = method_named(str(overrides.pop("method", DEFAULT_METHOD)))
    values: dict[str, Any] = {
        **method.choices, **scene_cls.run_defaults, "method": method.name,
    }
    scene_values: dict[str, Any] = {}
    strategy_params: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        family, dot, param = key.partition(".")
        if dot and family in STRATEGY_FAMILIES:
            strategy_params.setdefault(family, {})[param] = value
        elif key in run_fields:
            target = hints[key] if key not in STRATEGY_FAMILIES else Any
            values[key] = coerce_value(value, target, key)
        elif key in SCENES.parameters(scene):
            scene_values[key] = value
        else:
            accepted = ", ".join(accepted_keys(scene))
            raise ConfigError(f"unknown key {key!r} for scene {scene!r}; accepted: {accepted}")
    specs = {family: values.pop(family) for family in STRATEGY_FAMILIES if family in values}
    config = RunConfig(scene=scene, scene_params={}, **values)
    _validate_numbers(config)
    resolved = _resolve_strategies(config, specs, strategy_params)
    scene_obj = SCENES.resolve((scene, scene_values))
    # A scene may fix run parameters from its own (dam_break_pressure: l0 = H / particles
    # per height); setting one of those directly would be a second, conflicting answer.
    derived = scene_obj.run_values() if hasattr(scene_obj, "run_values") else {}
    clash = sorted(set(derived) & set(overrides or {}))
    if clash:
        raise ConfigError(f"scene {scene!r} sets {clash[0]} from its own parameters "
                          f"({scene_obj.run_values.__doc__.strip()}); do not set it")
    config = dataclasses.replace(
        config, scene_params=dataclasses.asdict(scene_obj), **resolved, **derived
    )
    _validate_combination(config, check_support)
    refuse = getattr(scene_obj, "refuse", None)
    if check_support and refuse is not None:
        refuse(config)  # a scene that cannot carry the method says so (UnsupportedConfiguration)
    return config


def _validate_numbers(config: RunConfig) -> None:
    for key in POSITIVE_KEYS:
        value = getattr(config, key)
        if not value > 0:
            raise ConfigError(f"{key} must be a positive number, got {value!r}")
    if config.dt_min >= config.dt_max:
        raise ConfigError(f"dt_min ({config.dt_min}) must be below dt_max ({config.dt_max})")
    if config.g < 0:
        raise ConfigError(f"g must be >= 0 (m/s^2), got {config.g}")
    if config.collision_pairs not in COLLISION_PAIRS:
        raise ConfigError(f"collision_pairs must be one of {', '.join(COLLISION_PAIRS)}, "
                          f"got {config.collision_pairs!r}")


def _resolve_strategies(
    config: RunConfig, specs: dict[str, Any], extra: dict[str, dict[str, Any]]
) -> dict[str, Any]:
    """The strategy of every family from its spec (default: the field's default strategy,
    by name), with ``extra`` parameters (``--set family.key=value``) and the config's
    values of the parameters each strategy shares (``Registry.shared_parameters``)."""
    resolved = {}
    for family, registry in STRATEGY_FAMILIES.items():
        spec = specs.get(family, getattr(config, family).name)
        if isinstance(spec, str):
            name, params = parse_spec_string(spec)
        elif isinstance(spec, tuple | list):
            name, params = spec[0], dict(spec[1])
        else:
            resolved[family] = registry.resolve(spec)
            continue
        params.update(extra.get(family, {}))
        # The paper's scalar parameters reach the strategies that declare them.
        for shared in registry.shared_parameters(name):
            if shared not in params:
                params[shared] = getattr(config, shared)
        resolved[family] = registry.resolve((name, params))
    unknown_families = set(extra) - set(STRATEGY_FAMILIES)
    if unknown_families:
        raise ConfigError(f"unknown strategy family {sorted(unknown_families)}")
    return resolved


def _validate_combination(config: RunConfig, check_support: bool) -> None:
    approximation = config.strategy("approximation")
    laplacian = config.strategy("laplacian")
    laplacian.check(approximation)
    if check_support and config.radius < approximation.min_radius:
        raise UnsupportedConfiguration(
            f"radius {config.radius} l0 is too small for approximation {approximation.name!r}: "
            f"its lattice cloud needs radius >= {approximation.min_radius} l0"
        )
