"""Method presets: apart from the scenes, applied by name, overridable, refused in one line."""

from __future__ import annotations

import dataclasses
import json

import pytest

from lagbench.cli import main
from lagbench.config import STRATEGY_FAMILIES, RunConfig, build_config
from lagbench.errors import ConfigError, UnsupportedConfiguration
from lagbench.methods import DEFAULT_METHOD, METHOD_KEYS, METHODS, STRATEGY_KEYS, Method
from lagbench.scenes import SCENES
from lagbench.study import expand, parse_study

from .test_cli import FAST, assert_one_line_error


@pytest.mark.parametrize("scene", SCENES.names())
def test_no_scene_holds_a_method_choice(scene):
    run_defaults = getattr(SCENES.get_class(scene), "run_defaults", {})
    assert not set(run_defaults) & set(METHOD_KEYS), sorted(set(run_defaults) & set(METHOD_KEYS))


def test_the_method_keys_cover_every_strategy_family():
    assert set(STRATEGY_KEYS) == set(STRATEGY_FAMILIES)


def test_a_preset_must_set_every_method_key():
    with pytest.raises(ValueError, match="missing"):
        Method("partial", "", {"radius": 2.1}, ())


def test_the_run_config_defaults_are_the_paper_remedied_preset():
    """RunConfig's field defaults and the seed case's preset are one method."""
    built = build_config("dam_break", {"method": "paper_remedied"}).as_dict()
    plain = RunConfig().as_dict()
    for key in METHOD_KEYS:
        assert built[key] == plain[key], key


@pytest.mark.parametrize("scene", SCENES.names())
def test_every_scene_runs_the_default_method_without_options(scene):
    config = build_config(scene)
    assert config.method == DEFAULT_METHOD
    preset = build_config("dam_break", {"method": DEFAULT_METHOD}).as_dict()
    resolved = config.as_dict()
    for key in METHOD_KEYS:
        assert resolved[key] == preset[key], key


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("scene", SCENES.names())
def test_every_preset_resolves_or_is_refused_on_every_scene(scene, method):
    try:
        config = build_config(scene, {"method": method})
    except UnsupportedConfiguration as exc:
        assert scene in str(exc) and method in str(exc)
        return
    assert config.method == method
    assert config.radius == METHODS[method].choices["radius"]


def test_set_overrides_one_choice_of_a_preset():
    config = build_config("dam_break", {"method": "at_rest", "gradient": "mps",
                                        "laplacian.kernel_below": 0.5})
    assert config.method == "at_rest"
    assert config.strategy("gradient").name == "mps"
    assert config.strategy("laplacian").kernel_below == 0.5
    assert config.strategy("walls").name == "extrapolated"  # the rest is the preset's


def test_unknown_preset_is_refused_with_the_accepted_names():
    with pytest.raises(ConfigError, match="unknown method 'fastest'; accepted: paper"):
        build_config("dam_break", {"method": "fastest"})


def test_a_periodic_box_refuses_a_clipping_method():
    with pytest.raises(UnsupportedConfiguration, match="clip"):
        build_config("taylor_green", {"method": "paper_remedied"})
    # Unclipped, the same preset is carried; and a study records the refusal as a failure.
    build_config("taylor_green", {"method": "paper_remedied", "pressure.clip_negative": False})
    build_config("taylor_green", {"method": "paper_remedied"}, check_support=False)


@pytest.mark.parametrize("argv", [
    ["run", "dam_break", "--method", "fastest"],
    ["run", "taylor_green", "--method", "paper_remedied"],
    ["run", "dam_break", "--set", "method=fastest"],
])
def test_bad_methods_exit_2_with_one_line(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert_one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_summary_records_the_preset_and_its_resolved_choices(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "hydrostatic", "--method", "paper_remedied", *FAST, "--quiet",
                 "--out", str(out)]) == 0
    parameters = json.loads((out / "summary.json").read_text())["parameters"]
    assert parameters["method"] == "paper_remedied"
    assert parameters["walls"] == {"name": "mps", "wall_rows": "kernel"}
    assert parameters["approximation"]["name"] == "kernel"  # --set on top of the preset


def test_list_shows_every_preset_with_its_choices(capsys):
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for name in METHODS:
        assert f"  {name}: " in text
    assert "source=mixed:gamma=0.05" in text and f"default {DEFAULT_METHOD}" in text


def test_a_study_sweeps_methods_and_refuses_an_unknown_one(tmp_path):
    text = """
[study]
scenes = ["hydrostatic"]
[base]
l0 = 0.0146
t_end = 0.02
[[sweep]]
name = "methods"
grid = { method = ["paper_remedied", "at_rest"] }
"""
    cases = expand(parse_study(text, tmp_path / "m.toml"))
    assert [c.config.method for c in cases] == ["paper_remedied", "at_rest"]
    assert [c.label() for c in cases] == ["method=paper_remedied", "method=at_rest"]
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"at_rest"', '"fastest"'))
    assert main(["study", str(bad), "--out", str(tmp_path / "out")]) == 2


def test_a_preset_is_a_frozen_record_of_choices():
    method = METHODS["at_rest"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        method.name = "other"
    assert method.references


@pytest.mark.slow
def test_the_shifted_preset_carries_taylor_green_to_half_a_second():
    """Without shifting every preset's vortex ends before 0.13 s (reports/scorecard)."""
    from lagbench.simulation import simulate

    result = simulate(build_config("taylor_green", {"method": "at_rest_shifted", "t_end": 0.5}))
    assert result.ok, result.status
    assert result.metrics["velocity_error_l2"] < 0.5


def test_alpha_from_the_mach_number_brings_the_sph_drop_to_its_exact_axis():
    """The seed's alpha = 1e-6 1/Pa is a sound speed of 31.6 m/s, below the drop's own
    speeds (A0 R = 100 m/s): with it sph_viscous's semi-major axis falls 4.6 % short at
    t = 0.0076 s; sph_viscous_mach, alpha from the drop's speed scale, is within 1 %."""
    from lagbench.simulation import simulate

    errors = {
        name: simulate(build_config("elliptical_drop", {"method": name}))
        .metrics["semi_major_axis_rel_error"]
        for name in ("sph_viscous", "sph_viscous_mach")
    }
    assert errors["sph_viscous"] < -0.03
    assert abs(errors["sph_viscous_mach"]) < 0.01


@pytest.mark.slow
def test_elastic_wall_collisions_keep_the_surface_gradient_preset_inside_the_seed_tank():
    """sph_surface_ls (lagbench/methods.py): with restitution 0.2 a drop of the returning
    jet, flagged and at p = 0, passes between two wall particles at 0.879 s; elastic
    collisions keep it in and remove no energy (the preset's wall reflection, off here,
    would mirror it back)."""
    from lagbench.simulation import simulate

    inelastic = simulate(build_config("dam_break", {
        "method": "sph_surface_ls", "collision_restitution": 0.2, "wall_reflection": False}))
    assert inelastic.reason == "particle_escaped", inelastic.status
    elastic = simulate(build_config("dam_break", {"method": "sph_surface_ls"}))
    assert elastic.ok, elastic.status
    assert abs(elastic.metrics["collision_energy_removed"]) < 1e-3
    assert 0.10 <= elastic.metrics["front_error_mean_rel"] <= 0.14
