"""The report's comparison with other codes: each scene's error against the converged or
exact answer against run time, the study's methods beside its peer results
(lagbench.study.peers), one panel per scene.

The error drawn is the first of the scene's headline figures (its ``results_layout``): the
front at T = 1.98 against the converged front for the dam break, P1 against the converged
curve for Buchner's, the bottom pressure for the tank, the semi-major axis for the drop. A
peer with a measured run time is a point; one without (published results) is a dashed
line at its error, which no run time can be read from; the reference itself (an error of
zero) is left out.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..scenes import SCENES
from .figures import _legend_below, _panels
from .peers import PEERS_DIR

ZERO = 1e-12
"""An error below this is the reference scored against itself, not drawn."""


def primary_error(scene: str) -> str | None:
    layout = getattr(SCENES.get_class(scene), "results_layout", None)
    return layout.headline[0] if layout is not None and layout.headline else None


def _is_peer(table: pd.DataFrame) -> pd.Series:
    return table["folder"].astype(str).str.startswith(f"{PEERS_DIR}/")


def _groups(rows: pd.DataFrame) -> set[str]:
    return {g for groups in rows["groups"] for g in str(groups).split(";")}


def peer_figures(table: pd.DataFrame) -> list:
    """``[(caption, Figure)]``: one figure, a panel per scene that has a peer result."""
    ok = table[table["reason"] == "ok"]
    peers = ok[_is_peer(ok)]
    scenes = [s for s in dict.fromkeys(peers["scene"]) if s in SCENES.names()
              and primary_error(s) in ok.columns]
    if not scenes:
        return []
    fig, axes = _panels(len(scenes), "Error against run time, beside other codes", width=5.5)
    for ax, scene in zip(axes, scenes, strict=True):
        metric = primary_error(scene)
        rows = ok[ok["scene"] == scene]
        theirs, ours = rows[_is_peer(rows)], rows[~_is_peer(rows)]
        # The cases that stand beside the peers (their sweeps), or all when none does.
        wanted = _groups(theirs)
        beside = ours[ours["groups"].map(lambda g, w=wanted: bool(set(str(g).split(";")) & w))]
        ours = beside if len(beside) else ours
        error = pd.to_numeric(ours[metric], errors="coerce").abs()
        wall = pd.to_numeric(ours["wall_time_s"], errors="coerce")
        for k, (method, index) in enumerate(ours.groupby("method", sort=False).groups.items()):
            order = wall[index].sort_values().index
            ax.plot(wall[order], error[order], f"{'osD^v'[k // 10 % 5]}-C{k % 10}",
                    label=str(method), ms=4)
        drawn = [error]
        for k, (_, peer) in enumerate(theirs.iterrows()):
            value = abs(float(pd.to_numeric(peer[metric], errors="coerce")))
            seconds = float(pd.to_numeric(peer["wall_time_s"], errors="coerce"))
            if not value > ZERO:  # the reference itself (the converged curve): nothing to draw
                continue
            drawn.append(pd.Series([value]))
            colour = f"C{k % 10}"
            if np.isfinite(seconds):
                ax.plot([seconds], [value], "*", ms=13, color=colour, mec="black",
                        label=str(peer["method"]))
            else:
                ax.axhline(value, color=colour, ls="--", lw=1.0,
                           label=f"{peer['method']} (no run time)")
        # Log axes where the values span a decade or more (as the report's other figures).
        for values, scale in ((wall, ax.set_xscale), (pd.concat(drawn), ax.set_yscale)):
            values = values[np.isfinite(values) & (values > 0)]
            if len(values) and values.max() >= 10 * values.min():
                scale("log")
        ax.set(xlabel="wall time (s)", ylabel=f"|{metric}|", title=scene)
        ax.grid(alpha=0.3, which="both")
    _legend_below(fig, axes[0])
    for ax in axes[1:]:
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(handles, labels, fontsize=6)
    return [("Each scene's error against its converged or exact answer (the first of its "
             "headline figures) against the wall time, the study's methods as lines and "
             "points, other codes' results as stars where their run time was measured and "
             "as dashed lines where it was not. Run times are those of the machine each "
             "ran on, as its record states.", fig)]
