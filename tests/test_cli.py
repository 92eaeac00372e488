"""The command line: runs, refusals, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lagbench.cli import main
from lagbench.config import STRATEGY_FAMILIES
from lagbench.scenes import SCENES

# A coarse lattice (10 x 20 fluid particles) and the kernel base: stable, under a second.
FAST = ["--set", "l0=0.0146", "--set", "approximation=kernel", "--set", "t_end=0.02"]


def lagbench(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "lagbench", *args], cwd=cwd, capture_output=True, text=True,
        # A guard against a hang, not a timing: in a fresh installation the subprocess may
        # compile loops for a thread count the tests have not used (over a minute).
        timeout=900,
    )


def assert_one_line_error(err: str) -> None:
    assert err.startswith("lagbench: error: "), err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err


@pytest.mark.slow  # a run in a subprocess: about 4 s
def test_python_m_lagbench_runs_a_scene(tmp_path):
    done = lagbench("run", "hydrostatic", *FAST, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    # Not a terminal: no progress line, and the result is one line on stdout.
    assert done.stderr == ""
    assert done.stdout.count("\n") == 1 and done.stdout.startswith("ok; ")
    assert "runs/hydrostatic" in done.stdout
    summary = json.loads((tmp_path / "runs" / "hydrostatic" / "summary.json").read_text())
    assert summary["status"] == "ok"


def test_python_m_lagbench_reports_bad_input_on_one_line(tmp_path):
    done = lagbench("run", "no_such_scene", cwd=tmp_path)
    assert done.returncode == 2
    assert_one_line_error(done.stderr)
    assert "dam_break" in done.stderr  # the accepted names
    assert not (tmp_path / "runs").exists()


BAD_INPUTS = {
    "unknown scene": ["run", "tsunami"],
    "unknown key": ["run", "dam_break", "--set", "surface_tension=1"],
    "unknown strategy": ["run", "dam_break", "--set", "approximation=rbf"],
    "unknown strategy parameter": ["run", "dam_break", "--set", "approximation.order=3"],
    "unknown parameter in a spec": ["run", "dam_break", "--set", "solver=amg:smoother=x"],
    "not a number": ["run", "dam_break", "--set", "l0=tiny"],
    "scene parameter not a number": ["run", "dam_break", "--set", "wall_layers=many"],
    "l0 <= 0": ["run", "dam_break", "--set", "l0=0"],
    "negative l0": ["run", "dam_break", "--set", "l0=-0.01"],
    "courant <= 0": ["run", "dam_break", "--set", "courant=0"],
    "radius too small": ["run", "dam_break", "--set", "radius=1.0"],
    "--set without =": ["run", "dam_break", "--set", "l0"],
    "--set with an empty key": ["run", "dam_break", "--set", "=3"],
    "scene too small for l0": ["run", "dam_break", "--set", "column_width=0.001"],
    # Only found once stepping starts; the partly written folder must be taken back.
    "unknown weight inside a strategy": ["run", "dam_break", *FAST, "--set",
                                         "approximation=mls2:weight=nope"],
    "no command": [],
    "unknown command": ["frobnicate"],
    "no scene": ["run"],
    "unknown option": ["run", "dam_break", "--fast"],
}


@pytest.mark.parametrize("argv", BAD_INPUTS.values(), ids=BAD_INPUTS.keys())
def test_bad_input_is_one_error_line_and_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []  # nothing written, not even the output folder


def test_an_existing_result_is_refused_and_left_alone(tmp_path, capsys):
    out = tmp_path / "result"
    assert main(["run", "hydrostatic", *FAST, "--out", str(out)]) == 0
    files = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(["run", "hydrostatic", *FAST, "--out", str(out)]) == 2
    assert_one_line_error(capsys.readouterr().err)
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files} == files
    assert set(p for p in out.rglob("*") if p.is_file()) == set(files)


def test_force_replaces_an_existing_result(tmp_path, capsys):
    out = tmp_path / "result"
    assert main(["run", "hydrostatic", *FAST, "--out", str(out)]) == 0
    assert main(["run", "hydrostatic", *FAST, "--set", "t_end=0.03", "--out", str(out),
                 "--force", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert 0.03 <= summary["t_end"] < 0.03 + 1e-3  # the step that reaches t_end
    assert summary["parameters"]["t_end"] == 0.03  # the last --set of a key wins


def test_a_failed_simulation_writes_results_and_exits_1(tmp_path, capsys):
    out = tmp_path / "result"
    # A blow-up bound far below the hydrostatic pressure fails the first step.
    assert main(["run", "hydrostatic", *FAST, "--set", "p_limit=1e-3", "--out", str(out)]) == 1
    stdout = capsys.readouterr().out
    assert stdout.startswith("failed: pressure_blowup: ") and str(out) in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reason"] == "pressure_blowup"
    assert (out / "timeseries.csv").exists() and (out / "particles.pvd").exists()


def test_list_shows_scenes_keys_and_every_strategy(capsys):
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for scene in SCENES.names():
        assert scene in text
        for parameter in SCENES.parameters(scene):
            assert parameter in text
    assert "courant" in text and "0.2" in text
    for family, registry in STRATEGY_FAMILIES.items():
        assert family in text
        for name in registry.names():
            assert name in text
            for parameter in registry.parameters(name):
                assert f"{parameter}=" in text


def test_help_documents_the_exit_statuses(capsys):
    assert main(["run", "--help"]) == 0
    text = capsys.readouterr().out
    assert "exit status" in text and "1    the simulation failed" in text


VERIFICATION_RUNS = {
    "poisson_mms": ["--set", "l0=0.0625"],
    "elliptical_drop": ["--method", "divergence_quartic", "--set", "l0=0.1",
                        "--set", "t_end=0.002"],
    "taylor_green": ["--method", "divergence", "--set", "l0=0.0625", "--set", "t_end=0.02"],
}

VERIFICATION_BOUNDS = {
    "poisson_mms": {"error_l2": 0.05},
    # 20 steps. Without pressure the drop would move ballistically: its semi-axis 1.2 m
    # against the exact 1.218 m (-1.5 %), its centre pressure zero (-100 %). Measured:
    # -0.11 % and -9.2 %.
    "elliptical_drop": {"semi_major_axis_rel_error": 0.005, "centre_pressure_rel_error": 0.15},
    "taylor_green": {"velocity_error_l2": 0.05},
}


@pytest.mark.parametrize("scene", sorted(VERIFICATION_RUNS))
def test_verification_scenes_run_from_the_command_line(scene, tmp_path):
    out = tmp_path / scene
    assert main(["run", scene, "--quiet", "--out", str(out), *VERIFICATION_RUNS[scene]]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["metrics_error"] is None
    for error, bound in VERIFICATION_BOUNDS[scene].items():
        assert abs(summary["metrics"][error]) < bound, (error, summary["metrics"][error])
    if scene == "poisson_mms":
        # Static: no time loop, and the outputs say so.
        assert summary["steps"] == 0 and summary["t_end"] == 0.0
        assert (out / "timeseries.csv").read_text().startswith("step,t,dt")
        assert (out / "particles.pvd").exists()


def test_orders_command_prints_the_table(capsys):
    argv = ["orders", "--approximation", "mls2", "--laplacian", "collocation",
            "--jitter", "0", "--resolutions", "8,16"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "| mls2 | collocation | 0 |" in text
    order = float(text.strip().splitlines()[-1].split("|")[4])
    assert order > 1.5
