"""A study's peer results: other codes' results scored into the study folder, and shown as
rows beside its cases.

Each result of the study's ``[[peer]]`` tables (lagbench.peers.manifest) becomes a
:class:`~lagbench.study.cases.Case` whose folder is ``peers/<readable>-<hash>``, the hash
of its files and what the study says of them, and whose ``method`` is the peer's name, so
that the results table, the scorecard and the report's figures show it where a method's
row would be. It is scored (lagbench.peers.score) before any case runs, so a bad file
stops the study before it costs anything; a scored folder is not scored again unless
``--force``. A result stands beside the sweeps whose cases are of its scene, resolution,
end time and scene parameters (``sweeps = [...]`` chooses them), else in a group
``peers``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..config import RunConfig, build_config
from ..errors import ConfigError
from ..output.folder import SUMMARY
from ..peers.manifest import PeerResult, expand_peers
from ..peers.score import External, score_into
from .cases import HASH_LENGTH, Case, readable_name
from .studyfile import StudySpec

PEERS_DIR = "peers"
PEER_GROUP = "peers"
PEER_RANK = 10**6
"""Peers are drawn after every case of a group."""


def _digest(result: PeerResult) -> str:
    sha = hashlib.sha256()
    for path in (result.file, result.particles):
        if path is not None:
            try:
                sha.update(Path(path).read_bytes())
            except OSError as exc:
                raise ConfigError(f"peer {result.name!r}: cannot read {path}: "
                                  f"{exc.strerror}") from None
    told = [result.name, result.scene, result.set, result.code_version, result.machine,
            result.wall_time_s]
    sha.update(json.dumps(told, sort_keys=True, default=str).encode())
    return sha.hexdigest()[:HASH_LENGTH]


def _alike(a: RunConfig, b: RunConfig) -> bool:
    """Same scene, resolution, end time and scene parameters."""
    return (a.scene == b.scene and a.l0 == b.l0 and a.t_end == b.t_end
            and a.scene_params == b.scene_params)


def peer_cases(spec: StudySpec, cases: list[Case]) -> list[tuple[Case, PeerResult]]:
    """The study's peer results as cases (nothing read but the files' bytes)."""
    try:
        results = expand_peers(spec.peers, Path(spec.path).parent)
    except ConfigError as exc:
        raise spec.error("[[peer]]", str(exc)) from None
    sweeps = {s.name for s in spec.sweeps}
    out = []
    for result in results:
        where = f"[[peer]] {result.name!r}"
        try:
            config = build_config(result.scene, result.set, check_support=False)
            digest = _digest(result)
        except ConfigError as exc:
            raise spec.error(where, str(exc)) from None
        if result.sweeps is not None:
            unknown = [s for s in result.sweeps if s not in sweeps]
            if unknown:
                raise spec.error(where, f"no sweep named {unknown[0]!r}")
            groups = list(result.sweeps)
        else:
            groups = list(dict.fromkeys(
                g for c in cases if c.config is not None and _alike(c.config, config)
                for g in c.groups))
        groups = groups or [PEER_GROUP]
        point = {"method": result.name}
        folder = f"{PEERS_DIR}/{readable_name(result.scene, {'peer': result.name})}-{digest}"
        case = Case(result.scene, {"method": result.name, **result.set}, dict(point), groups,
                    digest, folder, None, {g: dict(point) for g in groups},
                    {g: PEER_RANK for g in groups})
        out.append((case, result))
    return out


def score_peers(out: Path, peers: list[tuple[Case, PeerResult]], force: bool = False) -> int:
    """Score every peer result not yet scored into ``out``; the number scored now."""
    scored = 0
    for case, result in peers:
        folder = Path(out) / case.folder
        if (folder / SUMMARY).exists() and not force:
            continue
        external = External(result.name, result.code_version, result.machine,
                            result.wall_time_s)
        try:
            score_into(folder, result.scene, result.file, external, result.set,
                       result.particles, force=True)
        except ConfigError as exc:
            raise ConfigError(f"[[peer]] {result.name!r}: {exc}") from None
        scored += 1
    return scored
