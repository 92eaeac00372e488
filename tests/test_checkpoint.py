"""Checkpoints and --resume: a run killed with SIGKILL and resumed equals the run never
interrupted, bit for bit; checkpoints of another run are refused with one line; a study's
killed case goes on from its checkpoint."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lagbench.checkpoint as checkpoint
from lagbench.cli import main
from lagbench.config import build_config
from lagbench.output import RunFolder, Snapshot, json_safe
from lagbench.output.snapshots import read_vtp, write_vtp
from lagbench.output.timeseries import write_timeseries
from lagbench.simulation import build_stepper, run, simulate
from lagbench.stepper import PARTICLE_ARRAYS
from lagbench.study import LocalExecutor, load_study, run_study
from lagbench.study.executors import run_case

ROOT = Path(__file__).resolve().parent.parent
# Coarse dam break (10 x 20 fluid particles), 100 steps: under a second of stepping.
DAM = ["dam_break", "--set", "l0=0.0146", "--set", "t_end=0.1"]
EVERY_FEW_STEPS = ["--set", "checkpoint_every=0.02"]


def lagbench_process(args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # A process group of its own: a kill of the group takes a study's workers with it.
    return subprocess.Popen([sys.executable, "-m", "lagbench", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            process_group=0)


def kill_when(process: subprocess.Popen, pattern: str, where: Path, timeout: float = 120.0):
    """SIGKILL ``process`` (and its group) as soon as a file matching ``pattern`` exists."""
    deadline = time.monotonic() + timeout
    while not list(where.glob(pattern)):
        if process.poll() is not None:
            pytest.fail(f"the run ended before it wrote a checkpoint: {process.stderr.read()}")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"no {pattern} in {where} after {timeout} s")
        time.sleep(0.01)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    process.stdout.close()
    process.stderr.close()


@pytest.mark.slow  # a run in a subprocess, killed and resumed: about 4 s
def test_a_run_killed_and_resumed_equals_the_uninterrupted_run(tmp_path):
    killed = tmp_path / "killed"
    process = lagbench_process(["run", *DAM, *EVERY_FEW_STEPS, "--quiet", "--out",
                                str(killed)], tmp_path)
    kill_when(process, "checkpoint.npz", killed)
    assert not (killed / "summary.json").exists()  # killed mid-run, not after it

    assert main(["run", *DAM, *EVERY_FEW_STEPS, "--quiet", "--resume", "--out",
                 str(killed)]) == 0
    # The run never interrupted, in memory, with no checkpoint (60 s default): so the
    # checkpoints change nothing either.
    whole = simulate(build_config("dam_break", {"l0": 0.0146, "t_end": 0.1}))
    write_timeseries(tmp_path / "whole.csv", whole.timeseries)
    assert (killed / "timeseries.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert len(whole.snapshots) == 3  # t = 0, 0.05, 0.1: the last is the final state
    for k, snapshot in enumerate(whole.snapshots):
        write_vtp(tmp_path / "whole.vtp", snapshot)
        written = killed / f"snapshots/particles_{k:04d}.vtp"
        assert written.read_bytes() == (tmp_path / "whole.vtp").read_bytes()
    final = read_vtp(written)
    assert np.array_equal(final.position, whole.particles.position)
    summary = json.loads((killed / "summary.json").read_text())
    assert 0 < summary["resumed_at"][0] < 0.1 and whole.resumed_at == ()
    assert summary["metrics"] == json_safe(whole.metrics) and summary["steps"] == 100
    # Finished: the folder is as a run never interrupted leaves it, no checkpoint and no
    # file a cut-short write left.
    assert sorted(os.listdir(killed)) == [
        "budgets.png", "figure2.png", "martin_moyce.png", "particles.pvd", "pressure.png",
        "snapshots", "summary.json", "timeseries.csv",
    ]
    assert len(os.listdir(killed / "snapshots")) == 3


def stepped(config, steps: int):
    stepper = build_stepper(config)
    records = [stepper.step(stepper.next_dt()) for _ in range(steps)]
    return stepper, records


@pytest.mark.parametrize("scene, overrides", [
    ("hydrostatic", {}),  # its rate source reads the previous pressure
    ("dam_break", {"pressure": "alpha_on_impact:threshold=0.1"}),  # so does the switch
    ("dam_break", {"solver": "amg"}),  # and the AMG hierarchy kept across steps
])
def test_state_and_restore_carry_removed_particles_and_counters(scene, overrides):
    config = build_config(scene, {"l0": 0.0292, "t_end": 0.1, **overrides})
    stepper, _ = stepped(config, 5)  # the dam break's pressure is nonzero from the fourth
    stepper.remove(np.array([2, 5, 7]))  # as particles over a side wall are
    again = build_stepper(config)
    again.restore(stepper.state())
    for one in (stepper, again):
        for _ in range(3):
            one.step(one.next_dt())
    assert again.n_removed == 3 and again.t == stepper.t
    assert again.fallback_total == stepper.fallback_total
    for name in PARTICLE_ARRAYS:
        assert np.array_equal(getattr(again.ps, name), getattr(stepper.ps, name)), name


def checkpointed(path: Path, overrides: dict) -> Path:
    """A folder holding a checkpoint after two steps of ``overrides``, as a killed run
    leaves it."""
    config = build_config("hydrostatic", overrides)
    stepper = build_stepper(config)
    folder = RunFolder(path)
    folder.write_snapshot(Snapshot.of(0.0, stepper.ps, "initial"))
    records = [stepper.step(stepper.next_dt()) for _ in range(2)]
    checkpoint.Checkpoints(folder, config).write(stepper, records)
    return path / "checkpoint.npz"


TANK = {"l0": 0.0292, "t_end": 0.01}
TANK_ARGS = ["hydrostatic", "--set", "l0=0.0292", "--set", "t_end=0.01", "--quiet"]


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_resume_without_a_checkpoint_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "none"
    assert main(["run", *TANK_ARGS, "--resume", "--out", str(out)]) == 2
    assert "holds no checkpoint" in one_error_line(capsys)
    assert not out.exists()


def test_a_checkpoint_of_another_configuration_is_refused(tmp_path, capsys):
    saved = checkpointed(tmp_path / "run", TANK)
    before = saved.read_bytes()
    args = ["run", *TANK_ARGS, "--set", "beta=0.9", "--resume", "--out", str(tmp_path / "run")]
    assert main(args) == 2
    line = one_error_line(capsys)
    assert "another configuration" in line and "beta" in line
    assert saved.read_bytes() == before
    assert sorted(os.listdir(tmp_path / "run")) == ["checkpoint.npz", "particles.pvd", "snapshots"]
    # checkpoint_every changes no number: resuming with another interval goes on.
    assert main(["run", *TANK_ARGS, "--set", "checkpoint_every=5", "--resume",
                 "--out", str(tmp_path / "run")]) == 0


def test_a_checkpoint_of_other_code_is_refused(tmp_path, capsys, monkeypatch):
    saved = checkpointed(tmp_path / "run", TANK)
    monkeypatch.setattr(checkpoint, "code_fingerprint", lambda: "lagbench 9.9; source 0")
    assert main(["run", *TANK_ARGS, "--resume", "--out", str(tmp_path / "run")]) == 2
    assert "written by other code" in one_error_line(capsys)
    assert saved.exists()


@pytest.mark.parametrize("content", [b"not a checkpoint", b"PK\x03\x04cut short"])
def test_an_unreadable_checkpoint_is_refused_in_one_line(tmp_path, capsys, content):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "checkpoint.npz").write_bytes(content)
    assert main(["run", *TANK_ARGS, "--resume", "--out", str(tmp_path / "run")]) == 2
    assert "cannot read the checkpoint" in one_error_line(capsys)


def test_resume_of_a_finished_run_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", *TANK_ARGS, "--out", str(out)]) == 0
    capsys.readouterr()
    summary = (out / "summary.json").read_bytes()
    assert main(["run", *TANK_ARGS, "--resume", "--out", str(out)]) == 2
    assert "nothing to resume" in one_error_line(capsys)
    assert (out / "summary.json").read_bytes() == summary


def test_a_fresh_run_clears_a_stale_checkpoint(tmp_path):
    saved = checkpointed(tmp_path / "run", TANK)
    run(build_config("hydrostatic", TANK), tmp_path / "run")
    assert not saved.exists()


STUDY = """
[study]
name = "resumed"
scenes = ["dam_break"]
[base]
l0 = 0.0146
t_end = 0.15
checkpoint_every = 0.02
"""


@pytest.mark.slow  # two study processes with a spawned worker each: about 10 s
def test_a_killed_study_case_resumes_from_its_checkpoint(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY)
    out = tmp_path / "out"
    process = lagbench_process(["study", "study.toml", "--out", "out", "--workers", "1",
                                "--quiet"], tmp_path)
    kill_when(process, "cases/*/checkpoint.npz", out)
    (case,) = out.glob("cases/*")
    assert not (case / "summary.json").exists()

    outcome = run_study(load_study(tmp_path / "study.toml"), out, LocalExecutor(1),
                        report=False)
    assert outcome.ok == 1 and outcome.skipped == 0
    summary = json.loads((case / "summary.json").read_text())
    assert 0 < summary["resumed_at"][0] < 0.15
    whole = simulate(build_config("dam_break", {"l0": 0.0146, "t_end": 0.15}))
    write_timeseries(tmp_path / "whole.csv", whole.timeseries)
    assert (case / "timeseries.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


def case_task(path: Path) -> dict:
    return {"scene": "hydrostatic", "overrides": TANK, "folder": "cases/tank",
            "path": str(path)}


def test_a_study_case_with_a_checkpoint_goes_on_from_it(tmp_path):
    checkpointed(tmp_path / "case", TANK)
    assert run_case(case_task(tmp_path / "case"))["status"] == "ok"
    summary = json.loads((tmp_path / "case" / "summary.json").read_text())
    assert len(summary["resumed_at"]) == 1 and summary["resumed_at"][0] > 0
    whole = simulate(build_config("hydrostatic", TANK))
    write_timeseries(tmp_path / "whole.csv", whole.timeseries)
    assert (tmp_path / "case" / "timeseries.csv").read_bytes() == (
        tmp_path / "whole.csv").read_bytes()


def test_a_study_case_whose_checkpoint_is_of_other_code_starts_again(tmp_path, monkeypatch):
    checkpointed(tmp_path / "case", TANK)
    monkeypatch.setattr(checkpoint, "code_fingerprint", lambda: "lagbench 9.9; source 0")
    assert run_case(case_task(tmp_path / "case"))["status"] == "ok"
    summary = json.loads((tmp_path / "case" / "summary.json").read_text())
    assert summary["resumed_at"] == []
