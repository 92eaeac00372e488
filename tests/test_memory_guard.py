"""The memory guard: a configuration whose particles the machine cannot hold is refused
before anything is built, in one line; --force runs it anyway; a study records it as a
failed case (``unsupported``, its detail saying how many particles)."""

from __future__ import annotations

import json

import pytest

import lagbench.runtime.memory as memory
from lagbench.cli import main
from lagbench.config import build_config
from lagbench.errors import TooLarge
from lagbench.scenes import SCENES
from lagbench.simulation import build_stepper
from lagbench.study.executors import run_case


@pytest.mark.parametrize("scene", SCENES.names())
def test_each_scene_counts_its_particles_without_building_them(scene):
    config = build_config(scene)
    particles = build_stepper(config).ps
    estimate = config.scene_object().particle_count(config)
    if scene == "elliptical_drop":  # the disc's nodes counted by its area: 0.6 % short here
        assert estimate == pytest.approx(particles.n, rel=0.01)
    else:
        assert estimate == particles.n


def test_a_spacing_the_machine_cannot_hold_exits_2_in_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("kept")
    assert main(["run", "dam_break", "--set", "l0=1e-9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "42,632,003,504,000,018 particles" in err and "this machine holds" in err
    assert "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_force_runs_what_the_guard_refuses(tmp_path, monkeypatch):
    monkeypatch.setattr(memory, "physical_memory", lambda: 1 << 16)  # a 64 KiB machine
    config = build_config("hydrostatic", {"l0": 0.0292, "t_end": 0.005})
    with pytest.raises(TooLarge, match="this machine holds 64 KiB"):
        build_stepper(config)
    args = ["run", "hydrostatic", "--set", "l0=0.0292", "--set", "t_end=0.005", "--quiet",
            "--out", str(tmp_path / "run")]
    assert main(args) == 2
    assert main([*args, "--force"]) == 0


def test_a_study_records_a_case_too_large_as_failed(tmp_path):
    task = {"scene": "taylor_green", "overrides": {"l0": 1e-6}, "folder": "cases/big",
            "path": str(tmp_path / "big")}
    record = run_case(task)
    assert record["reason"] == "unsupported"
    assert record["status"].startswith("failed: unsupported: taylor_green at l0 = 1e-06 m "
                                       "would make 1,000,000,000,000 particles")
    summary = json.loads((tmp_path / "big" / "summary.json").read_text())
    assert summary["reason"] == "unsupported" and summary["steps"] == 0


def test_moving_least_squares_is_estimated_with_its_own_pair_cost():
    weighted = build_config("dam_break", {"l0": 0.001})
    moving = build_config("dam_break", {"l0": 0.001, "approximation": "mls2:moving=true"})
    count, plain = memory.estimate(weighted, weighted.scene_object())
    same_count, heavier = memory.estimate(moving, moving.scene_object())
    assert count == same_count
    pairs = memory.lattice_neighbours(weighted.radius)
    assert heavier - plain == pytest.approx(
        count * memory.MARGIN * pairs * (memory.MOVING_BYTES_PER_PAIR - memory.BYTES_PER_PAIR))
