"""The scorecard: every method preset against every scene's bound, in one table.

A study whose cases set ``method`` and whose sweeps carry the names below (as
studies/scorecard.toml does) gets this table at the top of its report: a preset per row;
per scene its figure, whether it is within the bound, and the wall time of the scene's
cases. Every figure is computed here from the case folders, never typed.

``python -m lagbench.study.scorecard DIR`` prints the same table as Markdown.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..methods import METHODS
from ..scenes.dam_break_pressure import peer_mad_converged
from ..verification.orders import observed_order

TITLE = "Scorecard"

Score = tuple[str, bool]
"""A scene's figure as text, and whether it is within the bound."""


@dataclass(frozen=True)
class Column:
    title: str
    groups: tuple[str, ...]
    """The study's sweep names whose cases this column reads."""
    bound: str
    score: Callable[[dict[str, pd.DataFrame], Path], Score]


def _percent(value: float) -> str:
    return f"{100 * value:+.2f} %" if np.isfinite(value) else "n/a"


def _failure(row) -> str:
    if row["reason"] in ("unsupported", "not_run", "error"):
        return {"unsupported": "refused", "not_run": "not run", "error": "error"}[row["reason"]]
    return f"{row['reason']} at {float(row['t_reached']):.3g} s"


FRONT_BOUND = 0.02
"""The front at T = 1.98 against the converged front: the spread of the converged models
(lagbench's kernel, mls2 and Galerkin bases refined to l0/4 within 0.4 % of the limit)."""
HEIGHT_BOUND = 0.10


def _number(row, name: str) -> float:
    value = pd.to_numeric(row.get(name), errors="coerce")
    return float(value) if value is not None and pd.notna(value) else float("nan")


def _dam_break(group: str) -> Callable[[dict[str, pd.DataFrame], Path], Score]:
    def score(cases, study_dir):
        row = cases[group].iloc[0]
        if row["reason"] != "ok":
            return _failure(row), False
        converged = _number(row, "front_error_converged")
        front = _number(row, "front_error_mean_rel")
        height = _number(row, "height_error_mean_rel")
        ok = abs(converged) <= FRONT_BOUND and abs(height) <= HEIGHT_BOUND
        return (f"front {_percent(converged)} of converged ({100 * front:.1f} % from M&M), "
                f"height {100 * height:.1f} %", ok)
    return score


def _pressure(cases, study_dir) -> Score:
    row = cases["dam_break_pressure"].iloc[0]
    if row["reason"] != "ok":
        return _failure(row), False
    mad = _number(row, "p1_mad_converged")
    bound = peer_mad_converged(int(_number(row, "particles_per_height")))
    return (f"P1 {mad:.3f} from converged (peer {bound:.3f}), {_number(row, 'p1_mad_2_7'):.3f}"
            " from Buchner", bool(mad <= bound))


def _hydrostatic(cases, study_dir) -> Score:
    row = cases["hydrostatic"].iloc[0]
    if row["reason"] != "ok":
        return _failure(row), False
    drift, pressure = float(row["max_drift_l0"]), float(row["bottom_pressure_rel_error"])
    return (f"drift {drift:.2f} l0, p_bottom {_percent(pressure)}",
            drift <= 0.2 and abs(pressure) <= 0.02)


def _drop(cases, study_dir) -> Score:
    row = cases["elliptical_drop"].iloc[0]
    if row["reason"] != "ok":
        return _failure(row), False
    error = float(row["semi_major_axis_rel_error"])
    area = _number(row, "volume_rel_error_end")
    beside = f", area {_percent(area)}" if np.isfinite(area) else ""
    return f"b {_percent(error)}{beside}", abs(error) <= 0.005


def _order(cases: pd.DataFrame, metric: str) -> float:
    if len(cases) < 2 or (cases["reason"] != "ok").any():
        return float("nan")
    return observed_order(cases["l0"].astype(float), cases[metric].astype(float))


def _poisson(cases, study_dir) -> Score:
    rows = cases["poisson_mms"]
    jitter = rows["jitter"].astype(float)
    lattice = _order(rows[jitter == 0.0], "error_l2")
    jittered = _order(rows[jitter == 0.2], "error_l2")
    return f"orders {lattice:.2f} / {jittered:.2f}", bool(jittered >= 1.5)


def _taylor_green(cases, study_dir) -> Score:
    order = _order(cases["taylor_green order"], "velocity_error_l2")
    row = cases["taylor_green survival"].iloc[0]
    if row["reason"] == "unsupported":
        return "refused", False
    reached = float(row["t_reached"])
    return f"order {order:.2f}, to {reached:.3g} s", row["reason"] == "ok" and reached >= 0.5


def _stability(cases, study_dir) -> Score:
    rows = cases["stability"]
    courant, radius = rows["courant"].astype(float), rows["radius"].astype(float)
    parts, passed = [], False
    for value in sorted(radius.unique()):
        chosen = rows[(radius == value) & (courant <= 1.0)]
        ok = int((chosen["reason"] == "ok").sum())
        parts.append(f"{ok}/{len(chosen)} ok at {value:g} l0")
        if value == 2.1:
            passed = ok == len(chosen) > 0
    return ", ".join(parts), passed


COLUMNS = (
    Column("dam break, l0", ("dam_break l0",), "ok; the front at T = 1.98 within 2 % of the "
           "converged front (Z = 2.667, the Richardson limit of the refinement study's kernel "
           "series), the residual height within 10 % of Martin & Moyce (Table 6 before a "
           "reflected wave can return); the front's mean error against Martin & Moyce's "
           "Table 2 shown", _dam_break("dam_break l0")),
    Column("dam break, l0/2", ("dam_break l0/2",), "the same at l0/2",
           _dam_break("dam_break l0/2")),
    Column("dam break pressure", ("dam_break_pressure",), "ok; P1's mean absolute difference "
           "from the converged curve (TrixiParticles EDAC at H/400) over t sqrt(g/H) in "
           "[2.4, 6.4] no larger than the same peer's at the same resolution (0.117 rho g H "
           "at H/40); the difference from Buchner's experiment over [2, 7] shown", _pressure),
    Column("hydrostatic", ("hydrostatic",), "ok; drift <= 0.2 l0; bottom pressure within "
           "2 % of the exact rho g H", _hydrostatic),
    Column("elliptical drop", ("elliptical_drop",), "ok; semi-major axis within 0.5 % of the "
           "exact solution (Monaghan 1994); the change of its area (lagbench.budgets, the exact "
           "flow keeps it) shown", _drop),
    Column("poisson_mms", ("poisson_mms",), "order of the L2 error >= 1.5 at jitter 0.2 "
           "(lattice / jitter 0.2 shown)", _poisson),
    Column("taylor_green", ("taylor_green order", "taylor_green survival"), "reaches "
           "t = 0.5 s (velocity order at t = 0.02 s shown)", _taylor_green),
    Column("stability", ("stability",), "ok at every Courant number <= 1 at radius 2.1 l0",
           _stability),
)


def _groups(table: pd.DataFrame) -> pd.Series:
    return table["groups"].fillna("").astype(str).str.split(";")


def scorecard_table(table: pd.DataFrame, study_dir: Path) -> pd.DataFrame | None:
    """The scorecard of a study's results table, or None for a study that is not one (no
    ``method`` column, or none of the columns' sweeps)."""
    if "method" not in table.columns:
        return None
    groups = _groups(table)
    present = [c for c in COLUMNS
               if all(groups.apply(lambda g, n=name: n in g).any() for name in c.groups)]
    if not present:
        return None
    methods = [m for m in METHODS if m in set(table["method"])]
    methods += sorted(set(table["method"].dropna()) - set(methods))
    rows = []
    for method in methods:
        mine = table["method"] == method
        row: dict[str, str] = {"method": method}
        passed, scored, seconds = 0, 0, 0.0
        for column in present:
            cases = {name: table[mine & groups.apply(lambda g, n=name: n in g)]
                     for name in column.groups}
            if any(part.empty for part in cases.values()):
                row[column.title] = ""
                continue
            figure, ok = column.score(cases, study_dir)
            # A peer's run time is what it was given: none for published results.
            wall = float(pd.to_numeric(pd.concat(cases.values())["wall_time_s"],
                                       errors="coerce").sum(min_count=1))
            timed = f"{wall:.0f} s" if np.isfinite(wall) else "no run time"
            row[column.title] = f"{'PASS' if ok else 'fail'}: {figure} ({timed})"
            passed += bool(ok)
            scored += 1
            seconds += wall if np.isfinite(wall) else 0.0
        if not scored:  # a peer of a scene the scorecard has no column for
            continue
        row["bounds met"] = f"{passed} of {scored}"
        row["run time"] = f"{seconds:.0f} s" if seconds else "-"
        rows.append(row)
    return pd.DataFrame(rows)


def scorecard_text() -> str:
    bounds = "; ".join(f"{c.title}: {c.bound}" for c in COLUMNS)
    return ("One row per method preset (lagbench/methods.py). Each cell: PASS or fail against "
            f"its bound, the figure, and the wall time of that scene's cases. Bounds: {bounds}.")


def to_markdown(card: pd.DataFrame) -> str:
    lines = ["| " + " | ".join(card.columns) + " |", "|" + "---|" * len(card.columns)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in card.itertuples(False)]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from .layout import STUDY_JSON, read_study_record
    from .results import write_results

    parser = argparse.ArgumentParser(
        prog="python -m lagbench.study.scorecard",
        description="Print a scorecard study's table as Markdown.")
    parser.add_argument("study_dir", type=Path, metavar="DIR", help="a scorecard study folder")
    study_dir = parser.parse_args(argv).study_dir  # argparse: one line and exit 2 if absent
    if not (study_dir / STUDY_JSON).is_file():
        print(f"{study_dir}: not a study folder (no {STUDY_JSON}); give the folder lagbench "
              "study wrote", file=sys.stderr)
        return 2
    _, cases = read_study_record(study_dir)
    card = scorecard_table(write_results(study_dir, cases), study_dir)
    if card is None:
        print(f"{study_dir}: not a scorecard study", file=sys.stderr)
        return 2
    print(to_markdown(card))
    return 0


if __name__ == "__main__":
    sys.exit(main())
