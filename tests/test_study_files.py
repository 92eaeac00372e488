"""Study files: bad ones refused before anything runs, expansion into cases and folders,
and the shipped studies."""

from __future__ import annotations

from pathlib import Path

import pytest

from lagbench.cli import main
from lagbench.study import CONFIRM_ABOVE, StudyFileError, expand, load_study, parse_study
from lagbench.study.cases import count_cases, parameter_value, sweep_points

from .test_cli import assert_one_line_error

STUDIES = Path(__file__).resolve().parent.parent / "studies"

GOOD = """
[study]
scenes = ["hydrostatic"]
[base]
l0 = 0.0146
t_end = 0.02
approximation = "kernel"
"""

# Each bad file, and what its one error line must name besides the file: the key, and the
# hint (what is accepted, or what to do).
BAD = {
    "unknown key in base": (GOOD + "surface_tension = 1.0\n", ["'surface_tension'", "accepted:"]),
    "unknown top-level table": (GOOD + "[sweeps]\nname = 'x'\n",
                                ["top level sweeps", "accepted: study, base, sweep"]),
    "unknown sweep key": (GOOD + "[[sweep]]\ngrids = { beta = [0.9] }\n",
                          ["grids", "accepted: name, scenes"]),
    "wrong type of a value": (GOOD.replace("l0 = 0.0146", 'l0 = "tiny"'),
                              ["'l0'", "must be a number"]),
    "wrong type of repeats": (GOOD + "[[sweep]]\nrepeats = 'three'\n",
                              ["repeats", "whole number"]),
    "a list in base": (GOOD + "beta = [0.9, 0.95]\n", ["[base] beta", "grid or zip"]),
    "a table among the swept values": (GOOD + "[[sweep]]\ngrid = { beta = [0.9, [0.95]] }\n",
                                       ["grid.beta", "strings, numbers or booleans"]),
    "empty sweep": (GOOD + "[[sweep]]\ngrid = { beta = [] }\n", ["grid.beta", "empty sweep"]),
    "zip of unequal lengths": (GOOD + "[[sweep]]\nzip = { beta = [0.9, 0.95], courant = [0.1] }\n",
                               ["zip", "beta: 2, courant: 1"]),
    "unknown scene": (GOOD.replace('"hydrostatic"', '"tsunami"'),
                      ["'scenes'", "'tsunami'", "accepted: dam_break"]),
    "unknown strategy": (GOOD + "[[sweep]]\ngrid = { approximation = ['kernel', 'rbf'] }\n",
                         ["'approximation'", "'rbf'", "accepted:"]),
    "unknown strategy parameter": (GOOD + '[[sweep]]\ngrid = { "approximation.order" = [3] }\n',
                                   ["'approximation.order'", "accepted: weight"]),
    "spacing too coarse for the scene": (GOOD + "[[sweep]]\ngrid = { l0 = [0.2] }\n",
                                         ["l0=0.2", "fewer than 2 spacings"]),
    "not TOML": ("[study\n", ["not valid TOML"]),
    "bounds not a list": (GOOD + "[[sweep]]\nbounds = 1.8\n",
                          ["bounds", "must be a list of tables", "min_order = 1.8"]),
    "a bound without its order": (GOOD + '[[sweep]]\nbounds = [{ metric = "error_l2" }]\n',
                                  ["bounds", "a number min_order"]),
    "unknown key in a bound": (GOOD + '[[sweep]]\nbounds = [{ metric = "e", min_order = 1, '
                               'when = { radius = 2 } }]\n', ["when", "accepted: metric"]),
    "too many cases": (GOOD + "[[sweep]]\ngrid = { beta = [0.90, 0.91, 0.92, 0.93, 0.94, 0.95, "
                       "0.96, 0.97, 0.98, 0.99], courant = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, "
                       "0.8, 0.9, 1.0], radius = [2.0, 2.1, 2.2, 2.3, 2.4, 2.5] }\n",
                       ["600 cases", "--yes"]),
}


@pytest.mark.parametrize("text, expected", BAD.values(), ids=BAD.keys())
def test_a_bad_study_file_fails_before_anything_runs(text, expected, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out)]) == 2
    stdout, err = capsys.readouterr()
    assert stdout == ""
    assert_one_line_error(err)
    assert f"{path}: " in err
    for fragment in expected:
        assert fragment in err, (fragment, err)
    assert not out.exists()  # nothing ran, nothing was written


def test_yes_lets_a_large_study_through(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(BAD["too many cases"][0])
    spec = load_study(path)
    assert count_cases(spec) == 600 > CONFIRM_ABOVE
    with pytest.raises(StudyFileError, match="--yes"):
        expand(spec, check_scenes=False)
    assert len(expand(spec, confirm=True, check_scenes=False)) == 600


def test_grid_zip_and_repeats_expand_in_order():
    spec = parse_study("""
[study]
scenes = ["dam_break"]
[[sweep]]
name = "g"
grid = { approximation = ["kernel", "mls2"], beta = [0.9, 0.95] }
zip = { l0 = [0.0146, 0.0073], dt_max = [2e-3, 1e-3] }
repeats = 2
seed_key = "wall_layers"
""", Path("x.toml"))
    points = sweep_points(spec.sweeps[0])
    assert len(points) == 2 * 2 * 2 * 2
    assert points[0] == {"approximation": "kernel", "beta": 0.9, "l0": 0.0146,
                         "dt_max": 2e-3, "wall_layers": 0}
    # zipped lists move together, never crossed
    assert {(p["l0"], p["dt_max"]) for p in points} == {(0.0146, 2e-3), (0.0073, 1e-3)}


def test_nested_tables_are_dotted_strategy_parameters():
    spec = parse_study("""
[study]
scenes = ["hydrostatic"]
[base]
method = "paper_remedied"
laplacian = { kernel_below = 0.5 }
[[sweep]]
grid = { laplacian = { stabilisation = [0.0, 1.0] } }
""", Path("x.toml"))
    cases = expand(spec, check_scenes=False)
    base = {"method": "paper_remedied", "laplacian.kernel_below": 0.5}
    assert [c.overrides for c in cases] == [
        {**base, "laplacian.stabilisation": 0.0}, {**base, "laplacian.stabilisation": 1.0},
    ]
    assert cases[1].config.strategy("laplacian").stabilisation == 1.0
    # The table names the strategy with the parameters that differ from their defaults.
    resolved = cases[1].config.as_dict()
    assert parameter_value(resolved, "laplacian") == \
        "collocation:stabilisation=1.0,kernel_below=0.5"
    assert parameter_value(resolved, "laplacian.stabilisation") == 1.0
    assert parameter_value(resolved, "approximation") == "mls2"
    assert parameter_value(resolved, "l0") == 0.0073


def test_folders_are_deterministic_readable_and_follow_the_resolved_config():
    text = GOOD + "[[sweep]]\nname = 'b'\ngrid = { beta = [0.9, 0.95] }\n"
    first = expand(parse_study(text, Path("a.toml")), check_scenes=False)
    again = expand(parse_study(text, Path("b.toml")), check_scenes=False)
    assert [c.folder for c in first] == [c.folder for c in again]
    assert first[0].folder.startswith("cases/hydrostatic_beta=0.9-")
    assert len({c.folder for c in first}) == 2
    # The same case written differently (a default made explicit) is the same folder...
    explicit = expand(parse_study(text.replace("t_end = 0.02", "t_end = 0.02\nradius = 2.1"),
                                  Path("c.toml")), check_scenes=False)
    assert [c.folder for c in explicit] == [c.folder for c in first]
    # ...and any resolved change is another one, even outside the readable part.
    other = expand(parse_study(text.replace("t_end = 0.02", "t_end = 0.03"), Path("d.toml")),
                   check_scenes=False)
    assert {c.folder for c in other}.isdisjoint(c.folder for c in first)


def test_a_case_shared_by_two_sweeps_runs_once_and_belongs_to_both():
    spec = parse_study(GOOD + """
[[sweep]]
name = "beta"
grid = { beta = [0.9, 0.95] }
[[sweep]]
name = "l0"
grid = { l0 = [0.0146, 0.0292] }
""", Path("x.toml"))
    cases = expand(spec, check_scenes=False)
    assert len(cases) == 3
    shared = [c for c in cases if c.groups == ["beta", "l0"]]
    assert len(shared) == 1
    assert shared[0].label("beta") == "beta=0.95" and shared[0].label("l0") == "l0=0.0146"


@pytest.mark.parametrize("name, distinct", [
    ("seed_dam_break", 12), ("convergence", 300), ("stability", 77), ("scorecard", 390),
    ("wall_pressure_refinement", 3), ("solver_tolerance", 16), ("courant_map", 24),
    ("operator_consistency", 72)])
def test_shipped_studies_build_every_case(name, distinct):
    """Every case's configuration and scene builds, so `lagbench study` accepts the file."""
    spec = load_study(STUDIES / f"{name}.toml")
    cases = expand(spec)
    assert len(cases) == distinct
    assert all(case.particles > 0 for case in cases)
    assert count_cases(spec) <= CONFIRM_ABOVE  # runs without --yes


def test_the_seed_study_covers_the_issue_and_stays_small():
    spec = load_study(STUDIES / "seed_dam_break.toml")
    values: dict[str, set] = {}
    for sweep in spec.sweeps:
        assert sweep.scenes == ("dam_break",)
        for point in sweep_points(sweep):
            for key, value in {**spec.base, **point}.items():
                values.setdefault(key, set()).add(value)
    assert {"kernel", "mls2"} <= values["approximation"]
    assert {"collocation", "galerkin"} <= values["laplacian"]
    assert {"incompressible", "alpha"} <= values["pressure"]
    assert {0.90, 0.95, 0.97} <= values["beta"]
    assert {0.0073, 0.00365} <= values["l0"]
    assert values["t_end"] == {1.0}
    # One factor at a time (and the tank's method, five at once): 12 distinct runs, of which
    # only two at l0/2 (each costs ~10).
    points = [{**spec.base, **p} for s in spec.sweeps for p in sweep_points(s)]
    distinct = {tuple(sorted(p.items())) for p in points}
    assert len(distinct) == 12
    assert sum(dict(p)["l0"] == 0.00365 for p in distinct) == 2


def test_the_study_format_example_builds():
    readme = (STUDIES / "README.md").read_text()
    example = readme.split("## The study-file format", 1)[1].split("```toml\n", 1)[1]
    spec = parse_study(example.split("```", 1)[0], Path("studies/README.md"))
    cases = expand(spec)
    # kernel at beta = 0.95 is also resolution's l0 = 0.0073, dt_max = 1e-3: one case; the
    # tank's mls2 at its default spacing and radius 2.1 is in both tank sweeps.
    assert len(cases) == 6 + 3 + 2 + 2 + 6 - 2
    assert ["beta", "resolution"] in [c.groups for c in cases]
    assert spec.sweeps[-1].bounds[0].where == {"approximation": "mls2"}
    assert {c.scene for c in cases} == {"dam_break", "hydrostatic"}


@pytest.mark.parametrize("options, expected", [
    (["--workers", "0"], "--workers must be at least 1"),
    (["--scheduler", "tcp://localhost:1"], "--scheduler needs --executor dask"),
    (["--executor", "slurm"], "invalid choice"),
], ids=["no workers", "scheduler without dask", "unknown executor"])
def test_bad_study_options_fail_before_anything_runs(options, expected, tmp_path, capsys):
    path = tmp_path / "good.toml"
    path.write_text(GOOD)
    assert main(["study", str(path), "--out", str(tmp_path / "out"), *options]) == 2
    err = capsys.readouterr().err
    assert_one_line_error(err)
    assert expected in err
    assert not (tmp_path / "out").exists()


def test_a_missing_study_file_is_one_error_line(tmp_path, capsys):
    assert main(["study", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert_one_line_error(err)
    assert "nope.toml: cannot read the study file" in err
