"""The ``lagbench`` command line: ``lagbench run SCENE``, ``lagbench study [FILE]``,
``lagbench report DIR``, ``lagbench score SCENE FILE``, ``lagbench list`` and
``lagbench orders``.

Every bad input is reported as one line, ``lagbench: error: <message>``, with exit status 2
and no traceback. A simulation that fails numerically is not an input error: its results
are written and the exit status is 1.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import math
import sys
import textwrap
from importlib import metadata
from pathlib import Path

from .compiled import default_threads, set_threads
from .config import STRATEGY_FAMILIES, RunConfig, build_config
from .errors import ConfigError, FailureReason, LagbenchError, failure_table
from .methods import DEFAULT_METHOD, METHODS
from .output.folder import SUMMARY, RunFolder
from .peers.command import SCORE_EPILOG, add_score_arguments, run_score
from .registry import spec_text
from .scenes import SCENES
from .simulation import RunResult, run
from .study import CONFIRM_ABOVE, default_out, load_study, make_executor, run_study
from .verification.orders import add_arguments as add_order_arguments
from .verification.orders import run_orders

DEFAULT_STUDY = "studies/seed_dam_break.toml"

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

RUN_EPILOG = """\
values:
  --method paper_remedied                     a method preset (see 'lagbench list')
  --set l0=0.0146 --set t_end=0.3            run parameters (see 'lagbench list')
  --set column_width=0.2                      a scene parameter
  --set approximation=mls2:weight=wendland    a strategy, with parameters
  --set approximation.weight=wendland         one parameter of the chosen strategy

output (in --out, default runs/SCENE):
  summary.json, timeseries.csv, particles.pvd + snapshots/*.vtp (ParaView), figure2.png,
  martin_moyce.png (dam break). summary.json is written last; a folder holding one is a
  finished run and is not overwritten without --force. While it runs, checkpoint.npz
  (every checkpoint_every s of wall time): --resume goes on from it, to the same results
  as a run never interrupted; it is removed when the run finishes.

exit status:
  0    the run reached t_end
  1    the simulation failed numerically (pressure blow-up, NaN, ...); results up to the
       failure are written and summary.json says why
  2    bad input: unknown scene, key or strategy, bad value, existing output folder, more
       particles than the memory holds (without --force), no checkpoint to resume or one
       of another configuration or code
  130  interrupted (Ctrl-C); no summary.json is written, and --resume goes on from the
       last checkpoint
"""

MAIN_EPILOG = """exit status: 0 ok, 1 the simulation failed (its results are written), 2 bad input,
130 interrupted. See 'lagbench run --help'.
"""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        # One line, like every other lagbench error, instead of argparse's usage block.
        self.exit(EXIT_USAGE, f"lagbench: error: {message} (see '{self.prog} --help')\n")


def _version() -> str:
    try:
        return metadata.version("lagbench")
    except metadata.PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="lagbench",
        description="Benchmarks of Lagrangian meshless particle methods for free-surface flow.",
        epilog=MAIN_EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"lagbench {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run_parser = _command(commands, "run", "run one scene and write its results",
                          "Run one scene and write its results into a folder.", RUN_EPILOG)
    run_parser.add_argument("scene", metavar="SCENE", help="a scene name (see 'lagbench list')")
    run_parser.add_argument(
        "--method", metavar="NAME",
        help=f"a method preset (default: {DEFAULT_METHOD}; see 'lagbench list')",
    )
    run_parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", dest="sets",
        help="set a run parameter, scene parameter or strategy (repeatable; the last wins)",
    )
    run_parser.add_argument("--out", type=Path, metavar="DIR",
                            help="output folder (default: runs/SCENE)")
    run_parser.add_argument("--force", action="store_true",
                            help="replace the results of an earlier run in DIR, and run a "
                                 "configuration the memory guard refuses")
    run_parser.add_argument("--resume", action="store_true",
                            help="go on from the checkpoint of an interrupted run in DIR")
    run_parser.add_argument("--quiet", action="store_true",
                            help="no progress line (it is shown only on a terminal anyway)")
    run_parser.add_argument("--threads", type=int, metavar="N", default=None,
                            help="threads of the compiled loops (default: the cores no "
                            "other process is using as the run starts, at least 1); "
                            "results do not depend on it")
    run_parser.set_defaults(handler=_run)

    _add_study_parsers(commands)
    score_parser = _command(
        commands, "score", "score another code's results with a scene's metrics",
        "Score another code's time series with lagbench's metrics of SCENE, computed by the "
        "same code as a lagbench run's.", SCORE_EPILOG)
    add_score_arguments(score_parser)
    score_parser.set_defaults(handler=lambda args: run_score(args, parse_sets(args.sets)))

    list_parser = commands.add_parser(
        "list", help="list scenes, run parameters and strategies",
        description="List the scenes, run parameters and strategies with their defaults, "
        "and the named failures; 'lagbench list failures': the failures alone, as a Markdown "
        "table.",
    )
    list_parser.add_argument("topic", nargs="?", choices=("failures",),
                             help="list only this (failures: the named failure reasons)")
    list_parser.set_defaults(handler=_list)

    orders_parser = commands.add_parser(
        "orders", help="observed orders of the pressure operators (poisson_mms)",
        description="Observed orders (least-squares slope of log error vs log l0) of every "
        "approximation x laplacian pair on poisson_mms, on a lattice and a jittered cloud.",
    )
    add_order_arguments(orders_parser)
    orders_parser.set_defaults(handler=run_orders)
    return parser


STUDY_EPILOG = """\
output (in --out, default runs/NAME, NAME from the study file):
  study.toml, study.json, cases/<name>-<hash>/ (one run folder per case), results.csv,
  report.html, report.pdf. A case whose folder holds summary.json is finished and is not
  run again without --force: a killed study, started again, runs only what is unfinished,
  each case from its checkpoint when it wrote one (every checkpoint_every s).

exit status:
  0    every case ran (some may have failed numerically: see results.csv)
  1    some cases raised an error (status 'error: ...' in results.csv)
  2    bad input: the study file (file, key and a hint are named), options, or too many
       cases without --yes; nothing has run
  130  interrupted; finished cases are kept
"""


def _command(commands, name: str, summary: str, description: str, epilog: str):
    """A subcommand whose epilog (output, exit status) keeps its line breaks."""
    return commands.add_parser(name, help=summary, description=description, epilog=epilog,
                               formatter_class=argparse.RawDescriptionHelpFormatter)


def _add_study_parsers(commands) -> None:
    study = _command(
        commands, "study", "run a study file's sweep in parallel, then write its report",
        "Run every case of a study file (default: the seed dam-break study) and write "
        "results.csv, report.html and report.pdf.", STUDY_EPILOG)
    study.add_argument("file", nargs="?", type=Path, metavar="FILE",
                       help=f"a study file (default: {DEFAULT_STUDY})")
    study.add_argument("--out", type=Path, metavar="DIR", help="study folder")
    study.add_argument("--workers", type=int, metavar="N",
                       help="parallel cases (default: the number of cores)")
    study.add_argument("--executor", choices=("local", "dask"), default="local",
                       help="local processes (default) or a Dask cluster")
    study.add_argument("--scheduler", metavar="ADDRESS",
                       help="Dask scheduler (tcp://HOST:PORT); default: a LocalCluster")
    study.add_argument("--force", action="store_true", help="rerun finished cases too")
    study.add_argument("--yes", action="store_true",
                       help=f"run studies of more than {CONFIRM_ABOVE} cases")
    study.add_argument("--quiet", action="store_true", help="no progress line")
    study.set_defaults(handler=_study)

    report = commands.add_parser(
        "report", help="(re)write a study's results.csv and reports without running anything",
        description="Write results.csv, report.html and report.pdf of a study folder.",
    )
    report.add_argument("dir", type=Path, metavar="DIR", help="a study folder")
    report.set_defaults(handler=_report)

    rescore = commands.add_parser(
        "rescore", help="recompute the metrics of finished runs from their files",
        description="Recompute the metrics in summary.json of a run folder, or of every "
                    "case of a study folder, from its time series and final snapshot, with "
                    "this version's scene metrics. Nothing is run; then `lagbench report` "
                    "redraws a study's reports.",
    )
    rescore.add_argument("dir", type=Path, metavar="DIR", help="a run folder or a study folder")
    rescore.set_defaults(handler=_rescore)


def _default_study() -> Path:
    here = Path(DEFAULT_STUDY)
    if here.exists():
        return here
    # A source checkout run from elsewhere: the studies/ beside the package.
    checkout = Path(__file__).resolve().parent.parent / DEFAULT_STUDY
    if checkout.exists():
        return checkout
    raise ConfigError(f"no study file given and {DEFAULT_STUDY} not found here; "
                      "give one: lagbench study FILE")


def _study(args: argparse.Namespace) -> int:
    spec = load_study(args.file if args.file is not None else _default_study())
    executor = make_executor(args.executor, args.workers, args.scheduler)
    out = args.out if args.out is not None else default_out(spec)
    progress = not args.quiet and sys.stderr.isatty()
    outcome = run_study(spec, out, executor, force=args.force, confirm=args.yes,
                        progress=progress)
    print(outcome.line(spec.name))
    return EXIT_OK if outcome.errors == 0 else EXIT_FAILED


def _report(args: argparse.Namespace) -> int:
    from .study.layout import REPORT_HTML, REPORT_PDF
    from .study.report import write_report

    titles = write_report(args.dir)
    print(f"{args.dir / REPORT_HTML} and {args.dir / REPORT_PDF}: {', '.join(titles)}")
    return EXIT_OK


def _rescore(args: argparse.Namespace) -> int:
    from .study.rescore import rescore

    done, skipped = rescore(args.dir)
    tail = f" ({len(skipped)} without time steps left as they were)" if skipped else ""
    print(f"{args.dir}: metrics of {len(done)} run(s) recomputed{tail}")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse's --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        return args.handler(args)
    except LagbenchError as exc:
        return _error(str(exc))
    except OSError as exc:
        return _error(f"cannot write the results: {exc}")
    except KeyboardInterrupt:
        print("lagbench: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _error(message: str) -> int:
    print(f"lagbench: error: {' '.join(message.splitlines())}", file=sys.stderr)
    return EXIT_USAGE


def parse_sets(items: list[str]) -> dict[str, str]:
    """``["l0=0.01", "approximation=mls2:weight=wendland"]`` -> a dict of overrides."""
    overrides = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        overrides[key.strip()] = value.strip()
    return overrides


def _run(args: argparse.Namespace) -> int:
    if args.threads is not None and args.threads < 1:
        raise ConfigError(f"--threads must be a whole number >= 1, got {args.threads}")
    threads = set_threads(default_threads() if args.threads is None else args.threads)
    method = {} if args.method is None else {"method": args.method}
    config = build_config(args.scene, {**method, **parse_sets(args.sets)})
    out = args.out if args.out is not None else Path("runs") / args.scene
    if RunFolder(out).is_result() and not args.force and not args.resume:
        raise ConfigError(
            f"{out} already holds a finished run ({SUMMARY}); "
            "use --force to replace it, or choose another --out"
        )
    progress = not args.quiet and sys.stderr.isatty()
    result = run(config, out, progress=progress, overwrite=args.force, resume=args.resume,
                 memory_guard=not args.force)
    print(run_line(result, out, threads))
    return EXIT_OK if result.ok else EXIT_FAILED


def run_line(result: RunResult, out: Path, threads: int) -> str:
    """The one line printed at the end of a run, which ran on ``threads`` threads."""
    metrics = ", ".join(
        f"{k} = {v:.4g}" for k, v in result.metrics.items()
        if isinstance(v, int | float) and math.isfinite(v)
    )
    parts = [
        result.status,
        f"{result.steps} steps to t = {result.t_reached:.4g} s in {result.wall_time_s:.1f} s"
        f" on {threads} thread{'s' if threads > 1 else ''}",
    ]
    if metrics:
        parts.append(metrics)
    parts.append(f"results in {out}")
    return "; ".join(parts)


def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string under each field), by name."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):  # no source available (frozen or compiled install)
        return {}
    body = tree.body[0].body
    docs = {}
    for node, following in zip(body, body[1:], strict=False):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant)
                and isinstance(following.value.value, str)):
            docs[node.target.id] = " ".join(following.value.value.split())
    return docs


def _params(params: dict) -> str:
    return " ".join(f"{k}={v}" for k, v in params.items()) or "(no parameters)"


def _list(args: argparse.Namespace) -> int:
    if args.topic == "failures":
        print(failure_table())
        return EXIT_OK
    lines = ["Scenes (lagbench run SCENE; set a parameter with --set KEY=VALUE):"]
    for name in SCENES.names():
        lines.append(f"  {name}")
        lines.append(f"      {_params(SCENES.parameters(name))}")
        run_defaults = SCENES.get_class(name).run_defaults
        if run_defaults:
            lines.append(f"      run defaults: {_params(run_defaults)}")

    lines += ["", f"Methods (--method NAME; default {DEFAULT_METHOD}; --set overrides a choice):"]
    for name, method in METHODS.items():
        lines.append(f"  {name}: {method.summary} ({'; '.join(method.references)})")
        lines.append(f"      {_params(method.choices)}")

    lines += ["", "Run parameters (--set KEY=VALUE), with their defaults:"]
    docs = field_docs(RunConfig)
    shown_above = ("scene", "scene_params", "method")
    fields = [f for f in dataclasses.fields(RunConfig) if f.name not in shown_above]
    width = max(len(f.name) for f in fields)
    for f in fields:
        strategy = f.name in STRATEGY_FAMILIES
        note = "strategy, see below" if strategy else docs.get(f.name, "")
        default = spec_text(f.default) if strategy else f.default
        lines.append(f"  {f.name:<{width}}  {default!s:<12} {note}".rstrip())

    lines += ["", "Strategies (--set FAMILY=NAME, FAMILY=NAME:KEY=VALUE,... or FAMILY.KEY=VALUE):"]
    for family, registry in STRATEGY_FAMILIES.items():
        lines.append(f"  {family}  ({registry.protocol.__module__})")
        names = registry.names()
        name_width = max(map(len, names))
        for name in names:
            lines.append(f"      {name:<{name_width}}  {_params(registry.parameters(name))}")
    lines += ["", "Named failures (a run's status: failed: <reason>: <detail>):"]
    width = max(len(reason) for reason in FailureReason)
    lines += [f"  {reason:<{width}}  {reason.meaning}" for reason in FailureReason]
    print("\n".join(lines))
    return EXIT_OK
