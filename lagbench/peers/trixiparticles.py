"""TrixiParticles.jl's published dam-break series (lagbench.data.trixiparticles_dam_break)
in the results layout of ``dam_break_pressure``, one file per scheme and resolution.

The published series are in Buchner's variables; the layout is SI (H = 0.6 m,
rho = 1000 kg/m^3, g = 9.81 m/s^2, the scene's):

    t = t_nd / sqrt(g / H),   sensor_p1 = p1_nd rho g H,   front_x = front_x_nd H,

``front_x`` from the tank's left wall, the largest x of any fluid particle (no attachment
filter and no half spacing, unlike lagbench's dam_break front). Nothing is smoothed or
resampled. ``python -m lagbench.peers.trixiparticles DIR`` writes the files and their
``manifest.toml`` (lagbench.peers.manifest) into DIR.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from ..data.reference import trixiparticles_dam_break
from ..output.atomic import atomic_write_text
from ..scenes.dam_break_pressure import G

H, RHO = 0.6, 1000.0
CODE = {"name": "TrixiParticles.jl", "version": "v0.4.1-51",
        "machine": "published validation files (no run time)"}


def layout_tables() -> dict[tuple[str, int], pd.DataFrame]:
    """(scheme, particles per height) -> the series in the layout's columns."""
    table = trixiparticles_dam_break()
    out = {}
    for (scheme, n), rows in table.groupby(["scheme", "particles_per_height"], sort=True):
        out[(str(scheme), int(n))] = pd.DataFrame({
            "t": rows["t_nd"].to_numpy() / math.sqrt(G / H),
            "sensor_p1": rows["p1_nd"].to_numpy() * RHO * G * H,
            "front_x": rows["front_x_nd"].to_numpy() * H,
        })
    return out


def file_name(scheme: str, n: int) -> str:
    return f"dam_break_pressure_{scheme}_{n}.csv"


def manifest_text(keys) -> str:
    lines = ["# TrixiParticles.jl's published dam-break series in lagbench's layout",
             "# (written by python -m lagbench.peers.trixiparticles; see README.md)", "",
             "[code]"] + [f'{k} = "{v}"' for k, v in CODE.items()]
    for scheme, n in keys:
        lines += ["", "[[result]]", f'name = "TrixiParticles {scheme.upper()} H/{n}"',
                  'scene = "dam_break_pressure"', f'file = "{file_name(scheme, n)}"',
                  f"set = {{ particles_per_height = {n} }}"]
    return "\n".join(lines) + "\n"


def write(folder: Path) -> list[Path]:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tables = layout_tables()
    written = []
    for (scheme, n), frame in tables.items():
        path = folder / file_name(scheme, n)
        atomic_write_text(path, frame.to_csv(index=False))
        written.append(path)
    atomic_write_text(folder / "manifest.toml", manifest_text(tables))
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lagbench.peers.trixiparticles",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, metavar="DIR")
    written = write(parser.parse_args(argv).folder)
    print(f"{len(written)} files and manifest.toml in {written[0].parent}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
