"""Run folders: summary.json, timeseries.csv, ParaView snapshots, figures, atomic writes."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.output import RunFolder, Snapshot, json_safe, records_to_frame
from lagbench.output.atomic import atomic_open
from lagbench.output.folder import OutputExistsError
from lagbench.output.progress import ProgressLine
from lagbench.output.snapshots import read_vtp_array, write_vtp
from lagbench.result import StepRecord
from lagbench.simulation import run, simulate
from lagbench.stepper import STAGES

# A coarse lattice (10 x 20 fluid particles) and the kernel base: stable, under a second.
FAST = {"l0": "0.0146", "approximation": "kernel", "t_end": "0.06"}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SUMMARY_KEYS = {
    "scene", "parameters", "n_fluid", "n_solid", "steps", "t_end", "wall_time_s", "status",
    "reason", "metrics", "metrics_error", "stage_seconds", "resumed_at", "warnings", "versions",
    "machine", "finished_at",
}


def strict_json(path: Path) -> dict:
    def refuse(name):
        raise AssertionError(f"{path.name} holds {name}, which is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == PNG_SIGNATURE


@pytest.fixture(scope="module")
def hydrostatic(tmp_path_factory):
    out = tmp_path_factory.mktemp("hydrostatic")
    return run(build_config("hydrostatic", FAST), out), out


@pytest.fixture(scope="module")
def failed(tmp_path_factory):
    # A blow-up bound far below the hydrostatic pressure fails the very first step.
    out = tmp_path_factory.mktemp("failed")
    config = build_config("hydrostatic", {**FAST, "p_limit": "1e-3"})
    return run(config, out), out


def test_summary_keys_and_types(hydrostatic):
    result, out = hydrostatic
    summary = strict_json(out / "summary.json")
    assert set(summary) == SUMMARY_KEYS
    assert summary["scene"] == "hydrostatic"
    assert summary["status"] == "ok" and summary["reason"] is None
    assert summary["steps"] == result.steps > 0
    assert 0.06 <= summary["t_end"] < 0.06 + 1e-3  # the step that reaches t_end
    assert summary["n_fluid"] == 200 and summary["n_solid"] > 0
    assert summary["wall_time_s"] > 0
    params = summary["parameters"]
    assert params["l0"] == 0.0146 and params["t_end"] == 0.06
    assert params["approximation"]["name"] == "kernel"
    assert params["scene_params"]["probe_rows"] == 3
    assert set(summary["stage_seconds"]) == set(STAGES)
    assert all(v >= 0 for v in summary["stage_seconds"].values())
    assert {"bottom_pressure", "max_drift_l0", "pressure_error_l2"} <= set(summary["metrics"])
    # Measured 0.234 at t = 0.06 s (kernel, l0 = 0.0146): the column settles from p = 0.
    assert 0.0 < summary["metrics"]["pressure_error_l2"] < 0.3
    assert all(v is None or isinstance(v, float) for v in summary["metrics"].values())
    assert {"python", "numpy", "scipy", "pyamg", "lagbench"} <= set(summary["versions"])
    assert isinstance(summary["machine"]["cpu_count"], int)


def test_timeseries_has_one_row_per_step_and_the_observables(hydrostatic):
    result, out = hydrostatic
    import pandas as pd

    frame = pd.read_csv(out / "timeseries.csv")
    expected = ["step", "t", "dt", "p_max", "p_min", "u_max", "iterations", "residual",
                "n_unknowns", "n_surface", "n_fallback", "bottom_pressure", "max_drift_l0"]
    assert set(expected) <= set(frame.columns)
    assert len(frame) == result.steps
    assert (np.diff(frame["t"]) > 0).all()
    assert frame["t"].iloc[-1] == pytest.approx(0.06)


def test_snapshots_open_as_vtk_polydata(hydrostatic):
    result, out = hydrostatic
    collection = ET.parse(out / "particles.pvd").getroot()
    datasets = collection.find("Collection").findall("DataSet")
    # t = 0, the scene's 0.05 and the end of the run, which is not a snapshot time.
    assert [float(d.get("timestep")) for d in datasets] == pytest.approx([0.0, 0.05, 0.06])
    n = result.n_fluid + result.n_solid
    for dataset, snapshot in zip(datasets, result.snapshots, strict=True):
        piece = ET.parse(out / dataset.get("file")).getroot().find("PolyData/Piece")
        assert int(piece.get("NumberOfPoints")) == int(piece.get("NumberOfVerts")) == n
        arrays = {a.get("Name"): read_vtp_array(a) for a in piece.iter("DataArray")}
        assert arrays["Points"].shape == arrays["velocity"].shape == (n, 3)
        np.testing.assert_array_equal(arrays["Points"][:, :2], snapshot.position)
        np.testing.assert_array_equal(arrays["Points"][:, 2], 0.0)
        np.testing.assert_array_equal(arrays["pressure"], snapshot.pressure)
        assert set(np.unique(arrays["kind"])) <= {0, 1, 2}
        np.testing.assert_array_equal(arrays["offsets"], np.arange(1, n + 1))


def test_figures_only_where_their_data_exist(hydrostatic, tmp_path):
    _, out = hydrostatic
    assert is_png(out / "figure2.png")
    assert not (out / "martin_moyce.png").exists()
    dam = run(build_config("dam_break", FAST), tmp_path)
    assert dam.ok
    assert is_png(tmp_path / "figure2.png") and is_png(tmp_path / "martin_moyce.png")
    # 0.06 s is far short of Martin & Moyce's data: the errors are unknown, written as null.
    metrics = strict_json(tmp_path / "summary.json")["metrics"]
    assert metrics["front_error_mean_rel"] is None


def test_a_failed_run_writes_what_it_has(failed):
    result, out = failed
    assert result.status.startswith("failed: pressure_blowup: ")
    summary = strict_json(out / "summary.json")
    assert summary["reason"] == "pressure_blowup" and summary["status"] == result.status
    # The step that failed its checks is in the time series, with the pressure that
    # failed them.
    assert summary["steps"] == 1
    series = pd.read_csv(out / "timeseries.csv")
    assert len(series) == 1 and series["p_max"].iloc[0] > 1e-3 * 2864.52
    # The initial state and the state that failed the checks, for a look in ParaView.
    assert [s.label for s in result.snapshots] == ["initial", "final"]
    assert len(list((out / "snapshots").glob("*.vtp"))) == 2
    assert is_png(out / "figure2.png")


def test_simulate_keeps_everything_in_memory():
    result = simulate(build_config("hydrostatic", {**FAST, "t_end": "0.01"}))
    assert result.ok and result.steps == len(result.timeseries) == 10
    assert result.particles.n == result.n_fluid + result.n_solid
    assert math.isfinite(result.metrics["bottom_pressure"])


def test_existing_result_is_refused_unless_overwritten(hydrostatic, tmp_path):
    config = build_config("hydrostatic", {**FAST, "t_end": "0.01"})
    run(config, tmp_path)
    before = (tmp_path / "summary.json").read_bytes()
    with pytest.raises(OutputExistsError):
        run(config, tmp_path)
    assert (tmp_path / "summary.json").read_bytes() == before
    run(build_config("hydrostatic", {**FAST, "t_end": "0.02"}), tmp_path, overwrite=True)
    assert 0.02 <= strict_json(tmp_path / "summary.json")["t_end"] < 0.02 + 1e-3
    # The earlier run's 0.01 s snapshot is gone, not left beside the new ones.
    assert len(list((tmp_path / "snapshots").glob("*.vtp"))) == 2


def test_a_scene_that_cannot_be_built_touches_nothing(tmp_path):
    (tmp_path / "summary.json").write_text("{}")
    config = build_config("hydrostatic", {"column_width": "0.001"})
    with pytest.raises(ConfigError):
        run(config, tmp_path, overwrite=True)
    assert (tmp_path / "summary.json").read_text() == "{}"


def test_clear_removes_only_lagbench_files(tmp_path):
    folder = RunFolder(tmp_path)
    for name in ("summary.json", "timeseries.csv", "figure2.png", "notes.txt"):
        (tmp_path / name).write_text("x")
    folder.clear()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_atomic_write_keeps_the_old_file_when_the_writer_fails(tmp_path):
    target = tmp_path / "data.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_open(target) as fh:
        fh.write("half of the new")
        raise RuntimeError("writer died")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["data.txt"]


def test_json_safe_turns_nan_and_numpy_into_json():
    value = {"a": float("nan"), "b": np.float64(2.5), "c": np.arange(2), "d": (np.inf, None)}
    assert json_safe(value) == {"a": None, "b": 2.5, "c": [0, 1], "d": [None, None]}
    json.dumps(json_safe(value), allow_nan=False)


def test_nan_particles_still_write_a_snapshot(tmp_path):
    snap = Snapshot(0.1, np.full((3, 2), np.nan), np.zeros((3, 2)), np.full(3, np.nan),
                    np.zeros(3, np.int8))
    write_vtp(tmp_path / "s.vtp", snap)
    piece = ET.parse(tmp_path / "s.vtp").getroot().find("PolyData/Piece")
    pressure = next(a for a in piece.iter("DataArray") if a.get("Name") == "pressure")
    assert np.isnan(read_vtp_array(pressure)).all()


def test_empty_time_series_keeps_the_solver_columns():
    frame = records_to_frame([])
    assert list(frame.columns[:4]) == ["step", "t", "dt", "p_max"] and frame.empty


def test_progress_line_redraws_in_place_and_ends_the_line():
    import io

    stream = io.StringIO()
    meter = ProgressLine(1.0, stream, interval=0.0)
    for k in range(1, 4):
        record = StepRecord(t=0.1 * k, dt=0.1, p_max=1.0, p_min=0.0, u_max=0.0, iterations=1,
                            residual=0.0, n_unknowns=1, n_surface=0, n_fallback=0)
        meter.update(record, k)
    meter.close()
    text = stream.getvalue()
    # Redrawn in place ("\r"), once per update at interval 0, and the line ended once.
    assert text.count("\n") == 1 and text.endswith("\n") and text.count("\r") >= 3
    last = text.rstrip("\n").split("\r")[-1]
    assert "steps 3" in last and "t = 0.3000/1 s" in last and "30 %" in last


@pytest.mark.parametrize("dim", [2, 3])
def test_a_snapshot_reads_back_in_its_own_dimension(tmp_path, dim):
    from lagbench.output.snapshots import read_vtp

    rng = np.random.default_rng(7)
    snap = Snapshot(0.25, rng.random((5, dim)), rng.random((5, dim)), rng.random(5),
                    np.zeros(5, dtype=int))
    write_vtp(tmp_path / "s.vtp", snap)
    back = read_vtp(tmp_path / "s.vtp")
    assert back.position.shape == (5, dim) and back.velocity.shape == (5, dim)
    np.testing.assert_array_equal(back.position, snap.position)
    np.testing.assert_array_equal(back.velocity, snap.velocity)
    assert back.t == 0.25
