"""The scorecard: bounds applied to a results table, and the shipped
study's shape."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from lagbench.methods import METHODS
from lagbench.study import expand, load_study
from lagbench.study.scorecard import (
    COLUMNS,
    scorecard_table,
    to_markdown,
)

STUDIES = Path(__file__).resolve().parent.parent / "studies"
L, G = 0.146, 9.81


def row(method, group, reason="ok", t=1.0, wall=1.0, **values):
    return {"method": method, "groups": group, "reason": reason, "t_reached": t,
            "wall_time_s": wall, "folder": f"cases/{method}-{group}", **values}


def test_bounds_decide_pass_and_fail(tmp_path):
    rows = [
        # The front is bounded against the converged front, Martin & Moyce shown beside.
        row("good", "dam_break l0", front_error_mean_rel=0.094, height_error_mean_rel=0.05,
            front_error_converged=-0.015),
        row("bad", "dam_break l0", front_error_mean_rel=0.05,  # closer to the experiment
            height_error_mean_rel=0.05, front_error_converged=-0.06),
        row("good", "dam_break_pressure", particles_per_height=40, p1_mad_converged=0.11,
            p1_mad_2_7=0.3),
        row("bad", "dam_break_pressure", particles_per_height=40, p1_mad_converged=0.12,
            p1_mad_2_7=0.3),
        row("a peer", "dam_break_pressure", wall=float("nan"), particles_per_height=40,
            p1_mad_converged=0.05, p1_mad_2_7=0.4),
        row("a peer of no column", "peers", wall=float("nan")),
        row("good", "hydrostatic", max_drift_l0=0.09, bottom_pressure_rel_error=-0.013),
        row("bad", "hydrostatic", max_drift_l0=0.25, bottom_pressure_rel_error=0.0),
        row("good", "elliptical_drop", semi_major_axis_rel_error=-0.0032,
            volume_rel_error_end=-0.118),
        row("bad", "elliptical_drop", reason="pressure_blowup", t=0.006),
    ]
    for method, slope in (("good", 2.0), ("bad", 1.0)):
        for l0 in (1 / 16, 1 / 32):
            rows.append(row(method, "poisson_mms", l0=l0, jitter=0.0, error_l2=l0**2))
            rows.append(row(method, "poisson_mms", l0=l0, jitter=0.2, error_l2=l0**slope))
    for method, courant_failing in (("good", None), ("bad", 1.0)):
        for courant in (0.2, 1.0):
            reason = "energy_growth" if courant == courant_failing else "ok"
            rows.append(row(method, "stability", reason=reason, courant=courant, radius=2.1))
    card = scorecard_table(pd.DataFrame(rows), tmp_path).set_index("method")
    # Not presets: in sorted order; a row of nothing the scorecard scores is left out.
    assert list(card.index) == ["a peer", "bad", "good"]
    good, bad = card.loc["good"], card.loc["bad"]
    assert good["dam break, l0"] == ("PASS: front -1.50 % of converged (9.4 % from M&M), "
                                     "height 5.0 % (1 s)")
    assert bad["dam break, l0"].startswith("fail: front -6.00 % of converged (5.0 % from M&M)")
    # The bound is TrixiParticles' EDAC at H/40 against its own H/400 curve: 0.117.
    assert good["dam break pressure"] == ("PASS: P1 0.110 from converged (peer 0.117), 0.300 "
                                          "from Buchner (1 s)")
    assert bad["dam break pressure"].startswith("fail: P1 0.120")
    peer = card.loc["a peer"]
    assert peer["dam break pressure"].endswith("(no run time)")
    assert peer["bounds met"] == "1 of 1" and peer["run time"] == "-" and peer["hydrostatic"] == ""
    assert good["hydrostatic"].startswith("PASS") and bad["hydrostatic"].startswith("fail")
    assert bad["elliptical drop"] == "fail: pressure_blowup at 0.006 s (1 s)"
    # The area is shown beside the bound, not bounded.
    assert good["elliptical drop"] == "PASS: b -0.32 %, area -11.80 % (1 s)"
    assert good["poisson_mms"] == "PASS: orders 2.00 / 2.00 (4 s)"
    assert bad["poisson_mms"] == "fail: orders 2.00 / 1.00 (4 s)"
    assert good["stability"].startswith("PASS: 2/2 ok at 2.1 l0")
    assert bad["stability"].startswith("fail: 1/2 ok at 2.1 l0")
    assert good["bounds met"] == "6 of 6" and bad["bounds met"] == "0 of 6"
    assert "dam break, l0/2" not in card.columns  # no such sweep in this study
    assert to_markdown(card.reset_index()).startswith("| method | dam break, l0 |")


def test_a_study_without_methods_has_no_scorecard(tmp_path):
    table = pd.DataFrame([{"groups": "hydrostatic", "reason": "ok"}])
    assert scorecard_table(table, tmp_path) is None


def test_the_shipped_scorecard_runs_every_preset_in_every_column():
    cases = expand(load_study(STUDIES / "scorecard.toml"), check_scenes=False)
    for column in COLUMNS:
        for group in column.groups:
            methods = {c.config.method for c in cases if group in c.groups}
            assert methods == set(METHODS), (group, methods)


def test_the_markdown_printer_refuses_a_folder_that_is_no_study_in_one_line(tmp_path, capsys):
    from lagbench.study.scorecard import main

    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a study folder (no study.json)" in err
    with pytest.raises(SystemExit) as exited:
        main([])
    assert exited.value.code == 2
