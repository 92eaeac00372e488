"""Rescoring finished runs from their files: the same metrics as the run wrote, written back
only when every folder can be rescored, and bad folders refused in one line."""

from __future__ import annotations

import json
import shutil

import pytest

from lagbench.cli import main
from lagbench.config import build_config
from lagbench.simulation import run
from lagbench.study.rescore import RescoreError, rescore


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """Two short finished runs: a dam break (time-series metrics) and an elliptical drop
    (metrics of the final particles)."""
    root = tmp_path_factory.mktemp("finished")
    run(build_config("dam_break", {"t_end": 0.03}), root / "dam")
    run(build_config("elliptical_drop", {"t_end": 0.0004, "l0": 0.1}), root / "drop")
    return root


def tampered_copy(source, target):
    shutil.copytree(source, target)
    summary = json.loads((target / "summary.json").read_text())
    original = dict(summary["metrics"])
    summary["metrics"] = {"stale": 1.0}
    (target / "summary.json").write_text(json.dumps(summary))
    return original


@pytest.mark.parametrize("name", ["dam", "drop"])
def test_rescoring_gives_back_the_metrics_the_run_wrote(finished, tmp_path, name):
    original = tampered_copy(finished / name, tmp_path / name)
    series = (tmp_path / name / "timeseries.csv").read_bytes()
    done, skipped = rescore(tmp_path / name)
    assert done == [tmp_path / name] and skipped == []
    summary = json.loads((tmp_path / name / "summary.json").read_text())
    assert summary["metrics"].keys() == original.keys()
    for key, value in original.items():
        if isinstance(value, float):
            assert summary["metrics"][key] == pytest.approx(value, rel=1e-12), key
        else:  # counts, notes, and null for a metric the short run cannot support
            assert summary["metrics"][key] == value, key
    assert "lagbench" in summary["rescored_with"]
    assert (tmp_path / name / "timeseries.csv").read_bytes() == series


def test_a_study_folder_is_rescored_only_when_every_case_can_be(finished, tmp_path):
    tampered_copy(finished / "dam", tmp_path / "cases/a")
    tampered_copy(finished / "drop", tmp_path / "cases/b")
    bad = tmp_path / "cases/b/summary.json"
    summary = json.loads(bad.read_text())
    summary["parameters"]["approximation"] = {"name": "no_such_base"}
    bad.write_text(json.dumps(summary))
    with pytest.raises(RescoreError, match="no longer resolve"):
        rescore(tmp_path)
    untouched = json.loads((tmp_path / "cases/a/summary.json").read_text())
    assert untouched["metrics"] == {"stale": 1.0}


def test_runs_without_time_steps_are_skipped(finished, tmp_path):
    tampered_copy(finished / "dam", tmp_path / "cases/a")
    refused = tmp_path / "cases/r"
    refused.mkdir(parents=True)
    (refused / "summary.json").write_text(json.dumps({"steps": 0, "metrics": {}}))
    done, skipped = rescore(tmp_path)
    assert done == [tmp_path / "cases/a"] and skipped == [refused]


def test_a_run_whose_final_state_is_missing_is_refused(finished, tmp_path):
    tampered_copy(finished / "dam", tmp_path / "dam")
    summary = json.loads((tmp_path / "dam/summary.json").read_text())
    summary["t_end"] = summary["parameters"]["t_end"] = 0.5
    (tmp_path / "dam/summary.json").write_text(json.dumps(summary))
    with pytest.raises(RescoreError, match="final state is not on disk"):
        rescore(tmp_path / "dam")


def test_cli_refuses_a_folder_without_runs_in_one_line(tmp_path, capsys):
    assert main(["rescore", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "no finished run" in err and "Traceback" not in err


def test_cli_rescores_and_says_how_many(finished, tmp_path, capsys):
    tampered_copy(finished / "dam", tmp_path / "dam")
    assert main(["rescore", str(tmp_path / "dam")]) == 0
    assert "metrics of 1 run(s) recomputed" in capsys.readouterr().out


def test_a_parameter_added_since_the_run_is_no_difference_a_changed_one_is(finished, tmp_path):
    tampered_copy(finished / "dam", tmp_path / "older")
    summary = json.loads((tmp_path / "older/summary.json").read_text())
    solver = summary["parameters"]["solver"]
    dropped = next(key for key in solver if key != "name")
    del solver[dropped]  # as written by a version whose solver had no such parameter
    (tmp_path / "older/summary.json").write_text(json.dumps(summary))
    assert rescore(tmp_path / "older")[0] == [tmp_path / "older"]
    # A stated value the rebuilt configuration does not reproduce: the drop's own radius,
    # a scene parameter that no override can reach by name, changed.
    tampered_copy(finished / "drop", tmp_path / "drop")
    summary = json.loads((tmp_path / "drop/summary.json").read_text())
    summary["parameters"]["scene_params"]["radius"] = 2.0
    (tmp_path / "drop/summary.json").write_text(json.dumps(summary))
    with pytest.raises(RescoreError, match="another configuration"):
        rescore(tmp_path / "drop")
