"""Peer results in a study: scored before any case runs, shown as rows beside the cases
they match, refused in one line when their files are bad, scored again by rescore."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from lagbench.errors import ConfigError
from lagbench.study import load_study, run_study
from lagbench.study.rescore import rescore

from .test_refinement_study import InProcess
from .test_score import martin_moyce_file

STUDY = """
[study]
name = "with_peers"
scenes = ["dam_break"]
[base]
approximation = "kernel"
t_end = 0.02
l0 = 0.0146
[[sweep]]
name = "coarse"
grid = {{ method = ["at_rest"] }}
[[sweep]]
name = "other end time"
set = {{ t_end = 0.03 }}
[[peer]]
name = "Martin & Moyce"
scene = "dam_break"
file = "mm.csv"
set = {{ l0 = 0.0146, t_end = 0.02 }}
wall_time_s = 2.5
code_version = "the experiment"
[[peer]]
manifests = "{manifests}"
"""


def write_study(tmp_path, manifests="peers/*/manifest.toml"):
    martin_moyce_file(tmp_path / "mm.csv")
    peers = tmp_path / "peers" / "code_x"
    peers.mkdir(parents=True)
    martin_moyce_file(peers / "fine.csv", 1.05)
    (peers / "manifest.toml").write_text(
        '[code]\nname = "X"\nversion = "2.0"\nmachine = "laptop"\n\n'
        '[[result]]\nname = "X fine"\nscene = "dam_break"\nfile = "fine.csv"\n'
        'set = { l0 = 0.00365 }\nwall_time_s = 40\n')
    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(manifests=manifests))
    return path


@pytest.mark.slow  # a study with peers: about 3 s
def test_peers_are_rows_beside_the_cases_of_their_scene_and_resolution(tmp_path):
    out = tmp_path / "out"
    outcome = run_study(load_study(write_study(tmp_path)), out, InProcess(), progress=False,
                        report=False)
    assert outcome.total == 2 and outcome.ok == 2  # the cases; peers are not counted
    table = pd.read_csv(out / "results.csv").set_index("method")
    mm, x = table.loc["Martin & Moyce"], table.loc["X fine"]
    # Same l0 and t_end as the sweep 'coarse': beside it; X's l0/4 matches no sweep.
    assert mm["groups"] == "coarse" and x["groups"] == "peers"
    assert mm["wall_time_s"] == 2.5 and mm["front_error_mean_rel"] == pytest.approx(0, abs=1e-12)
    assert x["front_error_mean_rel"] == pytest.approx(0.05, abs=1e-12)
    summary = json.loads((out / x["folder"] / "summary.json").read_text())
    assert summary["external"]["code_version"] == "X 2.0"
    assert summary["external"]["machine"] == "laptop"
    # The comparison figure: one panel (the dam break), the peers beside the methods.
    from lagbench.study.peer_figures import peer_figures
    from lagbench.study.report import report_data

    (caption, figure), = peer_figures(report_data(out).table)
    labels = figure.axes[0].get_legend_handles_labels()[1]
    assert len(figure.axes) == 1 and {"Martin & Moyce", "at_rest"} <= set(labels)
    # Rescored from the files the folder keeps: the same metrics.
    before = {f: json.loads((out / f / "summary.json").read_text())["metrics"]
              for f in table["folder"] if f.startswith("peers/")}
    done, _ = rescore(out)
    assert len(done) == 4
    for folder, metrics in before.items():
        assert json.loads((out / folder / "summary.json").read_text())["metrics"] == metrics


def test_a_bad_peer_file_stops_the_study_before_any_case_runs(tmp_path):
    path = write_study(tmp_path)
    frame = pd.read_csv(tmp_path / "mm.csv")
    frame.drop(columns=["column_height"]).to_csv(tmp_path / "mm.csv", index=False)
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match="Martin & Moyce.*no column 'column_height'"):
        run_study(load_study(path), out, InProcess(), progress=False, report=False)
    assert not list(out.glob("cases/*/summary.json"))


def test_a_peer_table_with_an_unknown_key_names_it(tmp_path):
    path = write_study(tmp_path)
    path.write_text(path.read_text().replace('wall_time_s = 2.5', 'wall_time = 2.5'))
    with pytest.raises(ConfigError, match="unknown key 'wall_time'; accepted: name, scene"):
        run_study(load_study(path), tmp_path / "out", InProcess(), progress=False)
