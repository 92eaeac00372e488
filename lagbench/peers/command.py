"""``lagbench score``'s arguments and what it prints (lagbench.peers.score does the work)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..errors import ConfigError
from .score import External, score_into

SCORE_EPILOG = """\
input: a CSV with the columns of lagbench's timeseries.csv that the scene's metrics read,
in SI units, a row per output time, t strictly increasing (studies/README.md lists each
scene's columns and conventions); other columns are ignored.

output (in --out): summary.json (the scene's metrics, marked external, with the name,
version, machine and wall time given; not_computed: why a metric is NaN), timeseries.csv
(the columns read) and particles.csv (with --particles). A folder holding a finished run
is not overwritten without --force.

exit status: 0 scored, 2 bad input (the file and the column or row are named)
"""


def add_score_arguments(score: argparse.ArgumentParser) -> None:
    """The arguments of ``lagbench score``."""
    score.add_argument("scene", metavar="SCENE", help="a scene name (see 'lagbench list')")
    score.add_argument("file", type=Path, metavar="FILE", help="the results, a CSV")
    score.add_argument("--out", type=Path, metavar="DIR", required=True,
                       help="the run folder to write")
    score.add_argument("--name", help="the code's name, shown where a method's would be "
                                      "(default: the file's stem)")
    score.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets",
                       help="a scene or run parameter the results were made with, as for "
                            "'lagbench run' (l0, particles_per_height, ...)")
    score.add_argument("--particles", type=Path, metavar="FILE",
                       help="the fluid particles at the end (x, y, p; u, v), for the "
                            "metrics that read them")
    score.add_argument("--code-version", default="", metavar="TEXT",
                       help="the code and its version, e.g. 'PySPH 1.0b2'")
    score.add_argument("--machine", default="", metavar="TEXT",
                       help="where the code ran")
    score.add_argument("--wall-time", type=float, metavar="SECONDS",
                       help="the code's run time on that machine")
    score.add_argument("--force", action="store_true",
                       help="replace the results of an earlier run in DIR")


def run_score(args: argparse.Namespace, sets: dict[str, str]) -> int:
    """Score ``args.file``, print one line; ``sets``: the parsed ``--set`` values."""
    if args.wall_time is not None and not (math.isfinite(args.wall_time)
                                           and args.wall_time >= 0):
        raise ConfigError(f"--wall-time must be a number of seconds >= 0, got {args.wall_time}")
    external = External(args.name or args.file.stem, args.code_version, args.machine,
                        args.wall_time)
    summary = score_into(args.out, args.scene, args.file, external, sets, args.particles,
                         force=args.force)
    shown = ", ".join(f"{k} = {v:.4g}" for k, v in summary["metrics"].items()
                      if isinstance(v, int | float) and not isinstance(v, bool))
    nan = len(summary["external"]["not_computed"])
    print(f"{external.name} scored as {args.scene} (external): {shown}"
          + (f"; {nan} metric(s) not computed (summary.json says why)" if nan else "")
          + f"; results in {args.out}")
    return 0
