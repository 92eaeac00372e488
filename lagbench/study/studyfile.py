"""Study files: TOML that names scenes, base parameters and sweeps (grids and zipped lists).

Format (every key other than those listed is refused, with the list of accepted ones)::

    [study]
    name = "seed_dam_break"          # optional, default: the file's stem
    description = "..."              # optional, shown in the report
    scenes = ["dam_break"]           # scenes of every sweep that names none

    [base]                           # any `lagbench run --set` key, for every case
    t_end = 1.0
    "laplacian.kernel_below" = 0.85  # one parameter of a strategy (dotted key)

    [[sweep]]                        # a group of cases; the study is the union of groups
    name = "beta"                    # a readable name, default sweep-N
    scenes = ["dam_break"]           # optional: overrides [study] scenes
    set = { courant = 0.1 }          # optional: parameters of this group only
    grid = { approximation = ["kernel", "mls2"], beta = [0.90, 0.97] }   # product
    zip = { l0 = [0.0146, 0.0073], dt_max = [2e-3, 1e-3] }               # zipped lists
    repeats = 3                      # optional: seeds 0, 1, 2 into scene parameter `seed`
    seed_key = "seed"                # optional: the scene parameter the seed goes to
    bounds = [{ metric = "error_l2", min_order = 1.8, where = { approximation = "mls2" } }]
                                     # optional: orders its series over l0 must reach

    [[peer]]                         # optional: another code's results, beside the cases
    name = "PySPH SISPH"
    scene = "dam_break"
    file = "../reference_data/peers/pysph/dam_break_sisph.csv"   # relative to this file
    set = { l0 = 0.0073 }            # what it was made with; also wall_time_s,
                                     # code_version, machine, particles, sweeps
    [[peer]]
    manifests = "../reference_data/peers/*/manifest.toml"   # every manifest it matches

A sweep's cases are the product of its grid with the rows of its zip (either may be
absent; a sweep with neither is one case: the base). Values are TOML scalars; a strategy
is a spec string (``"collocation:stabilisation=0.1"``). A nested table is read as dotted
keys, so ``grid = { laplacian = { stabilisation = [0.1, 1.0] } }`` sweeps
``laplacian.stabilisation``. Later sources win: base, then set, then grid, zip and seed.

This module checks the structure only; :mod:`lagbench.study.cases` builds every case's
configuration to check the values.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError

TOP_KEYS = ("study", "base", "sweep", "peer")
STUDY_KEYS = ("name", "description", "scenes")
SWEEP_KEYS = ("name", "scenes", "set", "grid", "zip", "repeats", "seed_key", "bounds")
BOUND_KEYS = ("metric", "min_order", "where")
SCALARS = (str, int, float, bool)


class StudyFileError(ConfigError):
    """A study file that cannot be used; the message names the file, the key and a hint."""


@dataclass(frozen=True)
class OrderBound:
    """The least observed order over l0 of ``metric`` for the sweep's series whose cases
    set every ``where`` key to its value (every series when ``where`` is empty)."""

    metric: str
    min_order: float
    where: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Sweep:
    """One ``[[sweep]]`` group, with its values flattened to dotted keys."""

    name: str
    scenes: tuple[str, ...]
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    zip: dict[str, list] = field(default_factory=dict)
    repeats: int = 1
    seed_key: str | None = None
    """The scene parameter that takes the repeat number, or None without repeats."""
    bounds: tuple[OrderBound, ...] = ()

    @property
    def where(self) -> str:
        return f"[[sweep]] {self.name!r}"


@dataclass(frozen=True)
class StudySpec:
    path: Path
    name: str
    description: str
    base: dict[str, Any]
    sweeps: tuple[Sweep, ...]
    text: str
    """The file as read, kept with the results so a report can show what was run."""
    peers: tuple[dict[str, Any], ...] = ()
    """The ``[[peer]]`` tables as written (lagbench.peers.manifest reads them)."""

    def error(self, where: str, message: str) -> StudyFileError:
        return StudyFileError(f"{self.path}: {where}: {message}")


def load_study(path: Path) -> StudySpec:
    """Read and structurally check a study file (raises StudyFileError)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyFileError(f"{path}: cannot read the study file: {exc.strerror}") from None
    return parse_study(text, path)


def parse_study(text: str, path: Path) -> StudySpec:
    def fail(where: str, message: str) -> StudyFileError:
        return StudyFileError(f"{path}: {where}: {message}")

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail("not valid TOML", str(exc)) from None
    _check_keys(data, TOP_KEYS, "top level", fail,
                "tables [study], [base], [[sweep]] and [[peer]]")
    study = data.get("study", {})
    if not isinstance(study, dict):
        raise fail("study", "must be a table: [study]")
    _check_keys(study, STUDY_KEYS, "[study]", fail)
    name = study.get("name", path.stem)
    description = study.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise fail(f"[study] {key}", f"must be a string, got {value!r}")
    default_scenes = _scenes(study.get("scenes"), "[study] scenes", fail, required=False)
    base_table = data.get("base", {})
    if not isinstance(base_table, dict):
        raise fail("base", "must be a table: [base] with KEY = VALUE lines")
    base = _scalars(flatten(base_table), "[base]", fail)

    raw_sweeps = data.get("sweep", [{}])
    if not isinstance(raw_sweeps, list) or not all(isinstance(s, dict) for s in raw_sweeps):
        raise fail("sweep", "must be an array of tables: write each group as [[sweep]]")
    if not raw_sweeps:
        raise fail("sweep", "no sweep groups; write at least one [[sweep]] or leave it out")
    sweeps = []
    for number, raw in enumerate(raw_sweeps, start=1):
        sweeps.append(_sweep(raw, number, default_scenes, fail))
    names = [s.name for s in sweeps]
    for s in sweeps:
        if names.count(s.name) > 1:
            raise fail(s.where, "two sweeps have this name; give each [[sweep]] its own name")
    peers = data.get("peer", [])
    if not isinstance(peers, list) or not all(isinstance(p, dict) for p in peers):
        raise fail("peer", "must be an array of tables: write each peer result as [[peer]]")
    return StudySpec(path, name, description, base, tuple(sweeps), text, tuple(peers))


def flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """``{"laplacian": {"stabilisation": 1}}`` -> ``{"laplacian.stabilisation": 1}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, dotted + "."))
        else:
            out[dotted] = value
    return out


def _check_keys(table: dict, accepted: tuple[str, ...], where: str, fail, hint: str = "") -> None:
    for key in table:
        if key not in accepted:
            raise fail(
                f"{where} {key}", f"unknown key; accepted: {', '.join(accepted)}"
                + (f" ({hint})" if hint else "")
            )


def _scenes(value, where: str, fail, required: bool) -> tuple[str, ...]:
    if value is None:
        if required:
            raise fail(where, 'no scenes; set scenes = ["dam_break"] here or in [study]')
        return ()
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise fail(where, f'must be a non-empty list of scene names, got {value!r}')
    return tuple(value)


def _scalars(table: dict[str, Any], where: str, fail) -> dict[str, Any]:
    for key, value in table.items():
        if not isinstance(value, SCALARS):
            raise fail(
                f"{where} {key}",
                f"must be a single value (string, number or boolean), got {value!r}; "
                "a list of values belongs in a [[sweep]] grid or zip",
            )
    return table


def _sweep(raw: dict, number: int, default_scenes, fail) -> Sweep:
    name = raw.get("name", f"sweep-{number}")
    if not isinstance(name, str) or not name.strip():
        raise fail(f"[[sweep]] number {number} name", f"must be a non-empty string, got {name!r}")
    where = f"[[sweep]] {name!r}"
    _check_keys(raw, SWEEP_KEYS, where, fail)
    scenes = _scenes(raw.get("scenes"), f"{where} scenes", fail, required=not default_scenes)
    values = {}
    for part in ("set", "grid", "zip"):
        table = raw.get(part, {})
        if not isinstance(table, dict):
            raise fail(f"{where} {part}", "must be a table, e.g. " + part + " = { beta = ... }")
        values[part] = flatten(table)
    _scalars(values["set"], f"{where} set", fail)
    for part in ("grid", "zip"):
        for key, options in values[part].items():
            at = f"{where} {part}.{key}"
            if not isinstance(options, list):
                raise fail(at, f"must be a list of values, got {options!r}")
            if not options:
                raise fail(at, "empty sweep: give at least one value, or remove the key")
            for value in options:
                if not isinstance(value, SCALARS):
                    raise fail(at, f"values must be strings, numbers or booleans, got {value!r}")
    lengths = {len(v) for v in values["zip"].values()}
    if len(lengths) > 1:
        detail = ", ".join(f"{k}: {len(v)}" for k, v in values["zip"].items())
        raise fail(f"{where} zip", f"zipped lists must have one length, got {detail}")
    both = set(values["grid"]) & set(values["zip"])
    if both:
        raise fail(f"{where} {sorted(both)[0]}", "is in both grid and zip; keep it in one")
    repeats = raw.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise fail(f"{where} repeats", f"must be a whole number >= 1, got {repeats!r}")
    seed_key = raw.get("seed_key", "seed" if repeats > 1 else None)
    if seed_key is not None and not isinstance(seed_key, str):
        raise fail(f"{where} seed_key", f"must be a scene parameter name, got {seed_key!r}")
    return Sweep(
        name=name, scenes=scenes or default_scenes, set=values["set"], grid=values["grid"],
        zip=values["zip"], repeats=repeats, seed_key=seed_key,
        bounds=_bounds(raw.get("bounds", []), f"{where} bounds", fail),
    )


def _bounds(raw, where: str, fail) -> tuple[OrderBound, ...]:
    example = '[{ metric = "error_l2", min_order = 1.8, where = { approximation = "mls2" } }]'
    if not isinstance(raw, list) or not all(isinstance(b, dict) for b in raw):
        raise fail(where, f"must be a list of tables, e.g. bounds = {example}")
    bounds = []
    for bound in raw:
        _check_keys(bound, BOUND_KEYS, where, fail)
        metric, order = bound.get("metric"), bound.get("min_order")
        if not isinstance(metric, str) or isinstance(order, bool) or not isinstance(
                order, int | float):
            raise fail(where, f"each bound needs a metric name and a number min_order, e.g. "
                              f"{example}; got {bound!r}")
        condition = bound.get("where", {})
        if not isinstance(condition, dict):
            raise fail(where, f"where must be a table of parameter values, got {condition!r}")
        bounds.append(OrderBound(metric, float(order),
                                 _scalars(flatten(condition), f"{where} where", fail)))
    return tuple(bounds)
