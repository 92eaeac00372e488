"""Reference data shipped with the package: experiments and a peer's converged simulations
(see reference_data/README.md)."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import numpy as np
import pandas as pd


@lru_cache(maxsize=1)
def martin_moyce() -> dict[str, pd.DataFrame]:
    """Martin & Moyce (1952), n^2 = 2 column: Table 2 (front Z against T) and Table 6
    (residual height H against tau)."""
    with resources.files("lagbench.data").joinpath("martin_moyce_1952.csv").open() as fh:
        table = pd.read_csv(fh, comment="#")
    front = table[table.table == 2][["t_nd", "value"]].rename(columns={"t_nd": "T", "value": "Z"})
    height = table[table.table == 6][["t_nd", "value"]].rename(
        columns={"t_nd": "tau", "value": "H"}
    )
    return {"front": front.reset_index(drop=True), "height": height.reset_index(drop=True)}


@lru_cache(maxsize=1)
def buchner_p1() -> pd.DataFrame:
    """Buchner (2002), the wall pressure at sensor P1 of the 2D dam break as digitised by
    the TrixiParticles.jl validation suite: ``t_nd`` = t sqrt(g/H), ``p_nd`` = p / (rho g H)
    (see reference_data/README.md)."""
    with resources.files("lagbench.data").joinpath("buchner_2002_p1.csv").open() as fh:
        return pd.read_csv(fh, comment="#")


CONVERGED_P1 = ("edac", 400)
"""The scheme and particles per height of the converged P1 curve (trixiparticles_dam_break)."""


@lru_cache(maxsize=1)
def trixiparticles_dam_break() -> pd.DataFrame:
    """TrixiParticles.jl's simulations of the Buchner / Marrone et al. dam break (EDAC and
    WCSPH at 40, 80 and 400 particles per height): ``scheme``, ``particles_per_height``,
    ``t_nd`` = t sqrt(g/H), ``p1_nd`` = p / (rho g H), ``front_x_nd`` = x / H (see
    reference_data/README.md)."""
    name = "trixiparticles_dam_break_2d.csv"
    with resources.files("lagbench.data").joinpath(name).open() as fh:
        return pd.read_csv(fh, comment="#")


def peer_p1(scheme: str, particles_per_height: int) -> pd.DataFrame:
    """One of trixiparticles_dam_break()'s P1 curves, as ``t_nd`` and ``p_nd``."""
    table = trixiparticles_dam_break()
    rows = table[(table.scheme == scheme) & (table.particles_per_height == particles_per_height)]
    if rows.empty:
        raise KeyError(f"no TrixiParticles curve {scheme} at {particles_per_height} per height")
    return rows[["t_nd", "p1_nd"]].rename(columns={"p1_nd": "p_nd"}).reset_index(drop=True)


def converged_p1() -> pd.DataFrame:
    """The converged P1 curve: TrixiParticles' EDAC at 400 particles per height."""
    return peer_p1(*CONVERGED_P1)


CONVERGED_FRONT_T = 1.98
"""Martin & Moyce's T = t sqrt(2g/L) at which the converged front is known."""
CONVERGED_FRONT_Z = 2.667
"""The surge front Z = x/L at T = 1.98 that converged models agree on: the Richardson limit
of lagbench's kernel series at l0, l0/2, l0/4 (reports/dam_break_refinement: 2.624, 2.659,
2.665, order 2.5, GCI 0.06 %), 14.5 % ahead of Martin & Moyce's 2.33 (reference_data/README.md)."""


def mean_relative_error(t_model, y_model, t_ref, y_ref) -> float:
    """Mean |y(t_ref) - y_ref| / y_ref, the model linearly interpolated at the reference
    times; NaN when the model does not cover all of them."""
    t_model = np.asarray(t_model, dtype=float)
    t_ref = np.asarray(t_ref, dtype=float)
    if len(t_model) == 0 or t_ref.max() > t_model.max() or t_ref.min() < t_model.min():
        return float("nan")
    y = np.interp(t_ref, t_model, np.asarray(y_model, dtype=float))
    return float(np.mean(np.abs(y - y_ref) / np.abs(y_ref)))
