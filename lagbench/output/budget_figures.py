"""The run figure of the budgets (PNG): the fluid's volume, its energy, and the energy the
collisions, the shifting, the pressure clipping and a viscosity changed and the particles
taken out over the walls carried away, against time (lagbench.budgets defines each)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .figures import TITLE_Y

CHANGES = (("energy_collisions", "collisions"), ("energy_shifting", "shifting"),
           ("energy_clipping", "pressure clipping"), ("energy_viscosity", "viscosity"))


def budget_figure(series: pd.DataFrame, metrics: Mapping[str, float | str | None],
                  title: str) -> Figure:
    """Three panels against t: V/V0 - 1 (%) at the measured steps; E_k, E_p and E_k + E_p
    less the initial energy, in units of the energy scale (%); the running sums of the
    collisions', shifting's, clipping's and viscosity's changes of the energy, in the same
    units."""
    fig = Figure(figsize=(8, 8.4))
    volume_ax, energy_ax, change_ax = fig.subplots(3, 1, sharex=True)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.07, top=0.91, hspace=0.32)
    t = series["t"].to_numpy(float)
    v0 = metrics.get("volume_initial")
    e0 = metrics.get("energy_initial")
    scale = 100.0 / e0 if isinstance(e0, float) and e0 > 0 else np.nan
    measured = series["volume"].notna().to_numpy()
    if isinstance(v0, float) and v0 > 0:
        volume_ax.plot(t[measured], 100 * (series["volume"][measured] / v0 - 1), ".-", ms=2,
                       lw=0.8, color="tab:blue", label="in the domain")
    limit = metrics.get("volume_limit")
    if isinstance(limit, float):
        for sign in (-1, 1):
            volume_ax.axhline(100 * sign * limit, color="tab:red", lw=0.8, ls="--")
    removed = series["n_removed"].to_numpy(float) if "n_removed" in series else None
    outflow_volume = metrics.get("outflow_volume")
    if (removed is not None and removed.any() and isinstance(outflow_volume, float)
            and isinstance(v0, float) and v0 > 0):
        # outflow_volume is V0 = l0^d per particle taken out, over all of them at the end
        outflow = series["volume"] + v0 * outflow_volume * removed / removed[-1]
        volume_ax.plot(t[measured], 100 * (outflow[measured] / v0 - 1), ".-", ms=2, lw=0.8,
                       color="tab:orange", label="with what left over the walls")
        volume_ax.legend(fontsize=7)
    volume_ax.set(ylabel="V / V0 - 1 (%)")
    volume_ax.set_title("Fluid volume (occupied area, lagbench.budgets)", y=TITLE_Y,
                        fontsize=9)
    kinetic, potential = series["energy_kinetic"], series["energy_potential"]
    energy_ax.plot(t, scale * kinetic, lw=0.8, label="kinetic")
    energy_ax.plot(t, scale * potential, lw=0.8, label="potential (above the base)")
    energy_ax.plot(t, scale * (kinetic + potential), lw=1.2, color="black", label="total")
    energy_ax.set(ylabel="% of E0")
    energy_ax.set_title("Mechanical energy", y=TITLE_Y, fontsize=9)
    energy_ax.legend(fontsize=7)
    for column, label in CHANGES:
        change_ax.plot(t, scale * series[column].cumsum(), lw=1.0, label=label)
    if "energy_outflow" in series and series["energy_outflow"].any():
        change_ax.plot(t, -scale * series["energy_outflow"].cumsum(), lw=1.0,
                       label="carried out over the walls")
    change_ax.plot(t, scale * (kinetic + potential) - 100.0, lw=0.8, color="0.5",
                   label="total change")
    change_ax.set(xlabel="t (s)", ylabel="% of E0")
    change_ax.set_title("Energy changed so far, by cause", y=TITLE_Y, fontsize=9)
    change_ax.legend(fontsize=7)
    for ax in (volume_ax, energy_ax, change_ax):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return fig
