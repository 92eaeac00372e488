"""Peer results as a study lists them: one external result each, or a folder's manifest.

A result is a name, a scene, a results file in the scene's layout (lagbench.peers.score),
the parameters it was made with (``set``, as ``lagbench run --set`` takes them), and what
is known of the code: version, machine, wall time, a particles file. A manifest
(``manifest.toml`` beside the files it lists) describes a folder of them::

    [code]
    name = "PySPH"
    version = "1.0b2"
    machine = "2-core x86_64, OpenMP on both cores"

    [[result]]
    name = "PySPH SISPH"
    scene = "dam_break"
    file = "dam_break_sisph.csv"          # relative to the manifest
    particles = "dam_break_sisph_particles.csv"   # optional
    set = { l0 = 0.0073 }                 # optional
    wall_time_s = 41.5                    # optional: measured on that machine

so that adding a code's results is dropping the files and their manifest into a folder
that a study's ``[[peer]] manifests = "..."`` pattern matches.
"""

from __future__ import annotations

import glob
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError

RESULT_KEYS = ("name", "scene", "file", "particles", "set", "wall_time_s", "code_version",
               "machine", "sweeps")
CODE_KEYS = ("name", "version", "machine")


@dataclass(frozen=True)
class PeerResult:
    name: str
    scene: str
    file: Path
    set: dict[str, Any] = field(default_factory=dict)
    particles: Path | None = None
    code_version: str = ""
    machine: str = ""
    wall_time_s: float | None = None
    sweeps: tuple[str, ...] | None = None
    """The study sweeps it stands beside; None: those of its scene and resolution."""


def peer_result(raw: dict[str, Any], base: Path, where: str, code: dict | None = None
                ) -> PeerResult:
    """A result from its table; ``base`` is the folder its paths are relative to."""
    def fail(message: str) -> ConfigError:
        return ConfigError(f"{where}: {message}")

    unknown = [k for k in raw if k not in RESULT_KEYS]
    if unknown:
        raise fail(f"unknown key {unknown[0]!r}; accepted: {', '.join(RESULT_KEYS)}")
    for key in ("name", "scene", "file"):
        if not isinstance(raw.get(key), str) or not raw[key].strip():
            raise fail(f"needs {key} = \"...\" (name, scene and file are required)")
    values = raw.get("set", {})
    if not isinstance(values, dict):
        raise fail(f"set must be a table of parameter values, got {values!r}")
    wall = raw.get("wall_time_s")
    if wall is not None and (isinstance(wall, bool) or not isinstance(wall, int | float)
                             or wall < 0):
        raise fail(f"wall_time_s must be a number of seconds >= 0, got {wall!r}")
    sweeps = raw.get("sweeps")
    if sweeps is not None and (not isinstance(sweeps, list)
                               or not all(isinstance(s, str) for s in sweeps)):
        raise fail(f"sweeps must be a list of sweep names, got {sweeps!r}")
    code = code or {}
    version = " ".join(str(code[k]) for k in ("name", "version") if code.get(k))
    particles = raw.get("particles")
    return PeerResult(
        name=raw["name"], scene=raw["scene"], file=base / raw["file"], set=dict(values),
        particles=None if particles is None else base / str(particles),
        code_version=str(raw.get("code_version", version)),
        machine=str(raw.get("machine", code.get("machine", ""))),
        wall_time_s=None if wall is None else float(wall),
        sweeps=None if sweeps is None else tuple(sweeps),
    )


def read_manifest(path: Path) -> list[PeerResult]:
    """Every result a manifest lists, its files relative to the manifest's folder."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"cannot read the peer manifest {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    code = data.get("code", {})
    if not isinstance(code, dict) or any(k not in CODE_KEYS for k in code):
        raise ConfigError(f"{path}: [code] takes {', '.join(CODE_KEYS)}")
    results = data.get("result", [])
    if not isinstance(results, list) or not results:
        raise ConfigError(f"{path}: no [[result]] tables; each names a results file")
    return [peer_result(raw, path.parent, f"{path}: [[result]] {k + 1}", code)
            for k, raw in enumerate(results)]


def expand_peers(entries: tuple[dict[str, Any], ...], base: Path) -> list[PeerResult]:
    """A study's ``[[peer]]`` tables: each a result, or ``manifests = "PATTERN"`` (a glob
    relative to the study file's folder: every manifest it matches, none is no error)."""
    out: list[PeerResult] = []
    for k, raw in enumerate(entries, start=1):
        where = f"[[peer]] {raw.get('name', k)!r}"
        if "manifests" in raw:
            if set(raw) != {"manifests"} or not isinstance(raw["manifests"], str):
                raise ConfigError(f"{where}: manifests = \"PATTERN\" stands alone in its "
                                  "[[peer]] table")
            # glob.glob, not Path.glob: the pattern may be absolute.
            pattern = str(base / raw["manifests"])
            for path in sorted(glob.glob(pattern)):
                out.extend(read_manifest(Path(path)))
        else:
            out.append(peer_result(raw, base, where))
    # One name may stand for a code on several scenes (one row of a scorecard), not twice
    # on the same scene and parameters.
    keys = [(p.name, p.scene, sorted(p.set.items())) for p in out]
    for key in keys:
        if keys.count(key) > 1:
            raise ConfigError(f"two peer results of {key[1]} with the same parameters are "
                              f"named {key[0]!r}; give each its own name")
    return out
