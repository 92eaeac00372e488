"""Observed orders of convergence of the pressure operators on ``poisson_mms``.

For a pair (approximation, laplacian) and a cloud (lattice, or jittered by ``jitter`` l0),
``poisson_mms`` is solved at several spacings l0 and the observed order of each error is the
least-squares slope of log(error) against log(l0) (Roache 1998, "Verification and Validation
in Computational Science and Engineering"): an error C l0^q gives slope q. A negative slope
is an error that grows as l0 shrinks.

Run it as ``lagbench orders`` (every registered approximation x laplacian pair that the
configuration accepts) or ``python -m lagbench.verification.orders``. Any laplacian spec works,
``name`` or ``name:key=value``, so a strategy registered later is measured the same way.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..config import build_config
from ..errors import ConfigError
from ..simulation import simulate
from ..strategies.approximation import APPROXIMATIONS
from ..strategies.laplacian import LAPLACIANS

DEFAULT_RESOLUTIONS = (16, 32, 64, 128)
"""1 / l0 of the default study: four resolutions, each twice the last."""
ERRORS = ("error_l2", "error_max", "grad_error_l2", "laplacian_error_l2")
JITTERS = (0.0, 0.2)


def observed_order(l0: Sequence[float], error: Sequence[float]) -> float:
    """The least-squares slope of log(error) against log(l0)."""
    slope, _ = np.polyfit(np.log(np.asarray(l0)), np.log(np.asarray(error)), 1)
    return float(slope)


@dataclass(frozen=True)
class OrderStudy:
    approximation: str
    laplacian: str
    jitter: float
    l0: tuple[float, ...]
    errors: dict[str, tuple[float, ...]]
    """Each metric of poisson_mms (see ERRORS) at every l0."""

    def order(self, metric: str = "error_l2") -> float:
        return observed_order(self.l0, self.errors[metric])


def order_study(
    approximation: str,
    laplacian: str,
    jitter: float = 0.0,
    resolutions: Iterable[int] = DEFAULT_RESOLUTIONS,
    seed: int = 0,
    overrides: dict | None = None,
) -> OrderStudy:
    """poisson_mms at l0 = 1/N for each N; raises ConfigError for a pair the configuration
    refuses (for example collocation with a linear base) and for a failed solve."""
    l0s, rows = [], []
    for n in resolutions:
        config = build_config(
            "poisson_mms",
            {
                **(overrides or {}), "l0": 1.0 / n, "jitter": jitter, "seed": seed,
                "approximation": approximation, "laplacian": laplacian,
            },
        )
        result = simulate(config)
        if not result.ok:
            raise ConfigError(f"poisson_mms {approximation} + {laplacian}, 1/l0 = {n}: "
                              f"{result.status}")
        l0s.append(1.0 / n)
        rows.append(result.metrics)
    errors = {key: tuple(float(r[key]) for r in rows) for key in ERRORS}
    return OrderStudy(approximation, laplacian, jitter, tuple(l0s), errors)


def registered_pairs() -> list[tuple[str, str]]:
    """Every approximation x laplacian name pair that the configuration accepts."""
    pairs = []
    for approximation in APPROXIMATIONS.names():
        for laplacian in LAPLACIANS.names():
            try:
                build_config("poisson_mms", {"approximation": approximation,
                                             "laplacian": laplacian})
            except ConfigError:
                continue
            pairs.append((approximation, laplacian))
    return pairs


def format_table(studies: Sequence[OrderStudy]) -> str:
    """A Markdown table: one row per study, the observed order of every error."""
    head = "| approximation | laplacian | jitter | " + " | ".join(ERRORS) + " |"
    lines = [head, "|" + "---|" * (3 + len(ERRORS))]
    for s in studies:
        orders = " | ".join(f"{s.order(m):.2f}" for m in ERRORS)
        lines.append(f"| {s.approximation} | {s.laplacian} | {s.jitter:g} | {orders} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lagbench orders",
        description="Observed orders (least-squares slope of log error vs log l0) of the "
        "pressure operators on poisson_mms.",
    )
    add_arguments(parser)
    return run_orders(parser.parse_args(argv))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--approximation", action="append", metavar="SPEC",
                        help="an approximation (repeatable; default: every registered one)")
    parser.add_argument("--laplacian", action="append", metavar="SPEC",
                        help="a laplacian spec, name or name:key=value (repeatable; "
                        "default: every registered one)")
    parser.add_argument("--jitter", action="append", type=float, metavar="J",
                        help=f"cloud jitter in l0 (repeatable; default: {JITTERS})")
    parser.add_argument("--resolutions", default=",".join(map(str, DEFAULT_RESOLUTIONS)),
                        metavar="N,N,...", help="the values of 1/l0 (at least two)")
    parser.add_argument("--method", metavar="NAME",
                        help="the method preset of every solve (default: the run default)")
    parser.add_argument("--gradient", metavar="SPEC",
                        help="the gradient strategy of grad_error (default: the run default)")
    parser.add_argument("--errors", action="store_true",
                        help="also print the errors at every resolution")


def run_orders(args: argparse.Namespace) -> int:
    resolutions = [int(n) for n in args.resolutions.split(",")]
    if len(resolutions) < 2:
        raise ConfigError("--resolutions needs at least two values")
    pairs = registered_pairs()
    if args.approximation or args.laplacian:
        approximations = args.approximation or sorted({a for a, _ in pairs})
        laplacians = args.laplacian or sorted({lap for _, lap in pairs})
        pairs = [(a, lap) for a in approximations for lap in laplacians]
    overrides = {key: value for key, value in
                 (("method", args.method), ("gradient", args.gradient)) if value}
    studies = []
    for approximation, laplacian in pairs:
        for jitter in args.jitter or JITTERS:
            try:
                study = order_study(approximation, laplacian, jitter, resolutions,
                                    overrides=overrides)
            except ConfigError as exc:
                print(f"skipped {approximation} + {laplacian}: {exc}", file=sys.stderr)
                break
            studies.append(study)
            if args.errors:
                for metric in ERRORS:
                    values = ", ".join(f"{e:.3g}" for e in study.errors[metric])
                    print(f"{approximation} + {laplacian}, jitter {jitter:g}, {metric}: "
                          f"{values}", file=sys.stderr)
    resolved = build_config("poisson_mms", overrides)
    print(f"Observed orders on poisson_mms, 1/l0 = {', '.join(map(str, resolutions))}, "
          f"method {resolved.method}, gradient {resolved.as_dict()['gradient']['name']}:")
    print(format_table(studies))
    return 0


if __name__ == "__main__":
    sys.exit(main())
