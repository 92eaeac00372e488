"""Martin & Moyce (1952) reference data: the shipped copy and its contents."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lagbench.data.reference import buchner_p1, martin_moyce, mean_relative_error

REFERENCE_DIR = Path(__file__).resolve().parents[1] / "reference_data"


@pytest.mark.parametrize(
    "name", ["martin_moyce_1952.csv", "buchner_2002_p1.csv", "trixiparticles_dam_break_2d.csv"])
def test_package_ships_an_identical_copy(name):
    shipped = resources.files("lagbench.data").joinpath(name).read_bytes()
    assert (REFERENCE_DIR / name).read_bytes() == shipped


def test_buchner_p1_is_read_with_its_axes():
    ref = buchner_p1()
    assert list(ref.columns) == ["t_nd", "p_nd"] and len(ref) == 98
    assert ref["t_nd"].is_monotonic_increasing
    readme = (REFERENCE_DIR / "README.md").read_text(encoding="utf-8")
    for needle in ("Buchner", "2002", "Marrone", "TrixiParticles", "8.4 mm", "p / (ρ g H)"):
        assert needle in readme


def test_readme_names_the_source():
    readme = (REFERENCE_DIR / "README.md").read_text(encoding="utf-8")
    for needle in ("Martin", "Moyce", "1952", "244", "312", "Table", "n² = 2"):
        assert needle in readme


@pytest.fixture(scope="module")
def tables():
    return martin_moyce()


def test_table_sizes(tables):
    assert len(tables["front"]) == 15
    assert len(tables["height"]) == 17
    assert list(tables["front"].columns) == ["T", "Z"]
    assert list(tables["height"].columns) == ["tau", "H"]


@pytest.mark.parametrize(
    ("table", "row", "time", "value"),
    [
        ("front", 0, 0.41, 1.11),
        ("front", 1, 0.84, 1.22),
        ("front", -1, 3.33, 4.11),
        ("height", 0, 0.56, 0.94),
        ("height", 8, 2.00, 0.50),
        ("height", -1, 7.40, 0.06),
    ],
)
def test_spot_values(tables, table, row, time, value):
    frame = tables[table]
    assert frame.iloc[row, 0] == pytest.approx(time)
    assert frame.iloc[row, 1] == pytest.approx(value)


def test_tables_are_monotone(tables):
    """The front advances and the column drains."""
    front, height = tables["front"], tables["height"]
    assert np.all(np.diff(front["T"]) > 0) and np.all(np.diff(front["Z"]) > 0)
    assert np.all(np.diff(height["tau"]) > 0) and np.all(np.diff(height["H"]) < 0)
    assert front["Z"].iloc[0] > 1.0  # the front starts at Z = 1 and has moved
    assert height["H"].iloc[0] < 1.0


def test_csv_contains_only_tables_2_and_6():
    table = pd.read_csv(REFERENCE_DIR / "martin_moyce_1952.csv", comment="#")
    assert list(table.columns) == ["table", "t_nd", "value"]
    assert sorted(table["table"].unique()) == [2, 6]


def test_mean_relative_error_against_itself_and_shifted(tables):
    front = tables["front"]
    assert mean_relative_error(front["T"], front["Z"], front["T"], front["Z"]) == 0.0
    assert mean_relative_error(front["T"], 1.1 * front["Z"], front["T"], front["Z"]) == (
        pytest.approx(0.1)
    )
    # a model that does not cover every reference time gets no score
    assert np.isnan(mean_relative_error(front["T"][:-1], front["Z"][:-1], front["T"], front["Z"]))
