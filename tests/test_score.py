"""``lagbench score``: known answers, the round trip of a lagbench run's own time series,
and bad input refused in one line with exit status 2."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from lagbench.cli import main
from lagbench.data.reference import buchner_p1, martin_moyce
from lagbench.peers.trixiparticles import file_name, layout_tables

from .test_cli import assert_one_line_error

L, G, H, RHO = 0.146, 9.81, 0.6, 1000.0


def martin_moyce_file(path, scale=1.0):
    """Martin & Moyce's front (times ``scale``) and height, with a row at each point of
    Tables 2 and 6, the front and height linear between them."""
    ref = martin_moyce()
    front, height = ref["front"], ref["height"]
    t = np.unique(np.r_[0.0, front["T"] / math.sqrt(2 * G / L), height["tau"] / math.sqrt(G / L)])
    t = np.r_[t, t[-1] + 0.01]  # past the last point: rounding in T cannot leave it uncovered
    pd.DataFrame({
        "t": t,
        "front_x": scale * L * np.interp(t * math.sqrt(2 * G / L), front["T"], front["Z"]),
        "column_height": 2 * L * np.interp(t * math.sqrt(G / L), height["tau"], height["H"]),
    }).to_csv(path, index=False)
    return path


def scored(tmp_path, *args):
    out = tmp_path / "scored"
    assert main(["score", *args, "--out", str(out)]) == 0
    return json.loads((out / "summary.json").read_text())


def test_martin_and_moyces_own_front_scores_zero_and_ten_percent_more_scores_ten(tmp_path):
    exact = scored(tmp_path, "dam_break", str(martin_moyce_file(tmp_path / "mm.csv")))
    assert exact["metrics"]["front_error_mean_rel"] == pytest.approx(0.0, abs=1e-12)
    assert exact["metrics"]["height_error_mean_rel"] == pytest.approx(0.0, abs=1e-12)
    (tmp_path / "scored" / "summary.json").unlink()
    ahead = scored(tmp_path, "dam_break", str(martin_moyce_file(tmp_path / "x.csv", 1.1)))
    assert ahead["metrics"]["front_error_mean_rel"] == pytest.approx(0.10, abs=1e-12)
    # Martin & Moyce's Z = 2.33 at T = 1.98 is 12.6 % behind the converged 2.667.
    assert ahead["metrics"]["front_error_converged"] == pytest.approx(1.1 * 2.33 / 2.667 - 1)


def test_a_result_is_marked_external_and_what_it_cannot_give_is_nan_with_a_reason(tmp_path):
    summary = scored(tmp_path, "dam_break", str(martin_moyce_file(tmp_path / "mm.csv")),
                     "--name", "code X", "--code-version", "X 2.1", "--machine", "laptop",
                     "--wall-time", "12.5")
    external = summary["external"]
    assert (external["name"], external["code_version"], external["machine"]) == (
        "code X", "X 2.1", "laptop")
    assert summary["wall_time_s"] == 12.5 and summary["parameters"]["method"] == "code X"
    # No p_max column: the largest pressure is NaN (null), never 0, and says why.
    assert summary["metrics"]["p_max_overall"] is None
    assert external["not_computed"]["p_max_overall"] == "needs column 'p_max'"


@pytest.mark.parametrize("column, reference", [("p1_mad_converged", "edac_400"),
                                               ("p1_mad_2_7", "buchner")])
def test_a_p1_curve_equal_to_the_reference_scores_zero(tmp_path, column, reference):
    path = tmp_path / "p1.csv"
    if reference == "buchner":
        # Held at its first value from t = 0, as the metric holds the reference before its
        # first point (a run's curve starts at p = 0 at t = 0 otherwise).
        ref = buchner_p1()
        t_nd, p_nd = np.r_[0.0, ref["t_nd"]], np.r_[ref["p_nd"].iloc[0], ref["p_nd"]]
        pd.DataFrame({"t": t_nd / math.sqrt(G / H),
                      "sensor_p1": p_nd * RHO * G * H}).to_csv(path, index=False)
    else:
        layout_tables()[("edac", 400)].to_csv(path, index=False)
    summary = scored(tmp_path, "dam_break_pressure", str(path), "--set",
                     "particles_per_height=400")
    assert summary["metrics"][column] == pytest.approx(0.0, abs=1e-12)


def test_the_shipped_trixiparticles_files_are_its_published_series(tmp_path):
    from pathlib import Path

    shipped = Path(__file__).resolve().parent.parent / "reference_data" / "peers" / "trixiparticles"
    for (scheme, n), frame in layout_tables().items():
        on_disk = pd.read_csv(shipped / file_name(scheme, n))
        pd.testing.assert_frame_equal(on_disk, frame, check_exact=True)
    edac40 = scored(tmp_path, "dam_break_pressure", str(shipped / file_name("edac", 40)),
                    "--set", "particles_per_height=40")
    assert edac40["metrics"]["p1_mad_converged"] == pytest.approx(0.117, abs=5e-4)


@pytest.fixture(scope="module")
def dam_break_run(tmp_path_factory):
    """A coarse dam break (10 x 20 fluid, kernel base) far enough for every metric."""
    out = tmp_path_factory.mktemp("run") / "dam_break"
    assert main(["run", "dam_break", "--set", "l0=0.0146", "--set", "approximation=kernel",
                 "--set", "t_end=0.65", "--out", str(out), "--quiet", "--threads", "1"]) == 0
    return out


def test_a_lagbench_runs_own_time_series_scores_what_the_run_scored(dam_break_run, tmp_path):
    run = json.loads((dam_break_run / "summary.json").read_text())
    summary = scored(tmp_path, "dam_break", str(dam_break_run / "timeseries.csv"),
                     "--set", "l0=0.0146")
    # The scene's metrics are the run's; the run's budgets (lagbench.budgets) read columns
    # and particles of its own, which another code's file does not carry.
    assert summary["metrics"] == {key: run["metrics"][key] for key in summary["metrics"]}
    budgets = ("volume_", "energy_", "collision_energy", "shifting_energy", "clipping_energy",
               "viscous_energy", "outflow_", "wall_reflections")
    assert all(key.startswith(budgets) for key in set(run["metrics"]) - set(summary["metrics"]))
    assert math.isfinite(run["metrics"]["front_error_mean_rel"])
    # The run ended at 0.65 s, before the seed paper's window of 0.75-0.85 s.
    assert list(summary["external"]["not_computed"]) == ["sensor_peak_075_085"]


@pytest.mark.slow
def test_the_round_trip_holds_for_the_wall_pressure_too(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "dam_break_pressure", "--set", "particles_per_height=8", "--set",
                 "approximation=kernel", "--out", str(out), "--quiet", "--threads", "1"]) == 0
    run = json.loads((out / "summary.json").read_text())
    summary = scored(tmp_path, "dam_break_pressure", str(out / "timeseries.csv"),
                     "--set", "particles_per_height=8")
    assert summary["metrics"] == {key: run["metrics"][key] for key in summary["metrics"]}


def bad_files(tmp_path):
    good = pd.read_csv(martin_moyce_file(tmp_path / "good.csv"))
    files = {}

    def write(name, frame):
        frame.to_csv(tmp_path / name, index=False)
        files[name] = tmp_path / name

    write("missing_column.csv", good.drop(columns=["front_x"]))
    repeated = good.copy()
    repeated.loc[5, "t"] = repeated.loc[4, "t"]
    write("not_increasing.csv", repeated)
    nan_time = good.copy()
    nan_time.loc[3, "t"] = np.nan
    write("nan_time.csv", nan_time)
    negative = good.copy()
    negative.loc[0, "t"] = -0.01
    write("negative_time.csv", negative)
    text = good.astype(str)
    text.loc[2, "front_x"] = "abc"
    write("not_a_number.csv", text)
    write("too_short.csv", good[good["t"] < 0.02])
    (tmp_path / "empty.csv").write_text("")
    files["empty.csv"] = tmp_path / "empty.csv"
    (tmp_path / "binary.csv").write_bytes(b"t,front_x\n\xff\xfe\n")
    files["binary.csv"] = tmp_path / "binary.csv"
    return files


EXPECTED = {
    "missing_column.csv": "no column 'front_x'",
    "not_increasing.csv": "row 6 (line 7), column 't'",
    "nan_time.csv": "row 4 (line 5), column 't': the time is empty or NaN",
    "negative_time.csv": "row 1 (line 2), column 't': the time -0.01 s is negative",
    "not_a_number.csv": "row 3 (line 4), column 'front_x': 'abc' is not a number",
    "too_short.csv": "none of dam_break's figures",
    "empty.csv": "is empty",
    "binary.csv": "not a text file",
}


def test_bad_input_exits_2_with_one_line_naming_the_column_or_row(tmp_path, capsys):
    for name, path in bad_files(tmp_path).items():
        out = tmp_path / f"out_{name}"
        assert main(["score", "dam_break", str(path), "--out", str(out)]) == 2, name
        err = capsys.readouterr().err
        assert_one_line_error(err)
        assert EXPECTED[name] in err, (name, err)
        assert not (out / "summary.json").exists()
    good = tmp_path / "good.csv"
    for args, expected in (
            (["score", "tsunami", str(good)], "unknown scene 'tsunami'"),
            (["score", "poisson_mms", str(good)], "no time series to score"),
            (["score", "dam_break", str(tmp_path / "nowhere.csv")], "cannot read"),
            (["score", "dam_break", str(good), "--set", "surface_tension=1"], "unknown key"),
            (["score", "dam_break", str(good), "--wall-time", "-1"], "--wall-time")):
        assert main([*args, "--out", str(tmp_path / "o")]) == 2, args
        err = capsys.readouterr().err
        assert_one_line_error(err)
        assert expected in err, (args, err)


def test_a_finished_result_is_never_overwritten_without_force(tmp_path, capsys):
    good = martin_moyce_file(tmp_path / "good.csv")
    out = tmp_path / "o"
    assert main(["score", "dam_break", str(good), "--out", str(out)]) == 0
    before = (out / "summary.json").read_text()
    capsys.readouterr()
    assert main(["score", "dam_break", str(good), "--out", str(out), "--name", "other"]) == 2
    assert_one_line_error(capsys.readouterr().err)
    assert (out / "summary.json").read_text() == before
    assert main(["score", "dam_break", str(good), "--out", str(out), "--name", "other",
                 "--force"]) == 0
    assert json.loads((out / "summary.json").read_text())["external"]["name"] == "other"


def test_final_particles_give_the_metrics_that_read_them(tmp_path):
    """The drop's exact motion at t_end, as particles and as a time series: the measured
    semi-major axis is then the exact one, from either."""
    from lagbench.config import build_config
    from lagbench.scenes.elliptical_drop import exact_axes

    config = build_config("elliptical_drop")
    start = config.scene_object().build(config).particles.position
    A, a = exact_axes(config.t_end)
    x = np.column_stack([a * start[:, 0], start[:, 1] / a])
    p0 = RHO * A**2 * a**2 / (a**4 + 1)
    p = p0 * (1 - (x[:, 0] / a) ** 2 - (x[:, 1] * a) ** 2)
    pd.DataFrame({"x": x[:, 0], "y": x[:, 1], "p": p}).to_csv(tmp_path / "p.csv", index=False)
    pd.DataFrame({"t": [0.0, config.t_end], "semi_major_axis": [1.0, 1 / a]}).to_csv(
        tmp_path / "drop.csv", index=False)
    series_only = scored(tmp_path, "elliptical_drop", str(tmp_path / "drop.csv"))
    assert series_only["metrics"]["semi_major_axis_rel_error"] == pytest.approx(0, abs=1e-12)
    assert "centre_pressure" in series_only["external"]["not_computed"]
    (tmp_path / "scored" / "summary.json").unlink()
    full = scored(tmp_path, "elliptical_drop", str(tmp_path / "drop.csv"), "--particles",
                  str(tmp_path / "p.csv"))
    assert full["metrics"]["semi_major_axis_rel_error"] == pytest.approx(0, abs=1e-9)
    assert full["metrics"]["centre_pressure_rel_error"] == pytest.approx(0, abs=1e-9)
    assert full["external"]["not_computed"] == {}


def test_the_studies_readme_shows_every_scenes_layout():
    from pathlib import Path

    from lagbench.peers.score import layout_table

    readme = Path(__file__).resolve().parent.parent / "studies" / "README.md"
    assert layout_table() in readme.read_text()
