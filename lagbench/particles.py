"""The particle set: a struct of arrays with one kind tag per particle."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FLUID = 0
WALL = 1
"""Solid particles next to the fluid: in the pressure system, velocity held fixed."""
DUMMY = 2
"""Outer solid layers: they complete the number density of wall and fluid particles."""


@dataclass
class ParticleSet:
    """Positions, velocities and pressures of N particles in d dimensions.

    ``kind`` holds FLUID, WALL or DUMMY. ``layer`` is the wall layer index (0 for the layer
    in contact with the fluid, -1 for fluid particles); the wall models read it.
    ``origin`` is each particle's index in the set the scene built, so that a particle can
    be followed after others were taken out (stepper.remove).
    """

    position: np.ndarray
    velocity: np.ndarray
    kind: np.ndarray
    layer: np.ndarray
    pressure: np.ndarray = field(default=None)  # type: ignore[assignment]
    origin: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.position = np.ascontiguousarray(self.position, dtype=float)
        n, _ = self.position.shape
        self.velocity = np.ascontiguousarray(self.velocity, dtype=float).reshape(n, -1)
        self.kind = np.asarray(self.kind, dtype=np.int8).reshape(n)
        self.layer = np.asarray(self.layer, dtype=np.int16).reshape(n)
        if self.pressure is None:
            self.pressure = np.zeros(n)
        self.pressure = np.asarray(self.pressure, dtype=float).reshape(n)
        self.origin = np.arange(n) if self.origin is None else np.asarray(self.origin).reshape(n)

    @property
    def n(self) -> int:
        return self.position.shape[0]

    @property
    def dim(self) -> int:
        return self.position.shape[1]

    @property
    def fluid(self) -> np.ndarray:
        return self.kind == FLUID

    @property
    def solid(self) -> np.ndarray:
        return self.kind != FLUID

    def count(self, kind: int) -> int:
        return int(np.count_nonzero(self.kind == kind))

    @classmethod
    def concatenate(cls, parts: list[ParticleSet]) -> ParticleSet:
        return cls(
            position=np.concatenate([p.position for p in parts]),
            velocity=np.concatenate([p.velocity for p in parts]),
            kind=np.concatenate([p.kind for p in parts]),
            layer=np.concatenate([p.layer for p in parts]),
            pressure=np.concatenate([p.pressure for p in parts]),
        )

    @classmethod
    def block(cls, position: np.ndarray, kind: int, layer: np.ndarray | int = -1) -> ParticleSet:
        n = len(position)
        return cls(
            position=position,
            velocity=np.zeros_like(position, dtype=float),
            kind=np.full(n, kind),
            layer=np.broadcast_to(layer, (n,)).copy(),
        )


def rows_where(mask: np.ndarray) -> slice | np.ndarray:
    """A selector of the particles where ``mask`` is true: a slice when they are one
    contiguous run (the scenes put the fluid first), else the mask itself.

    ``a[rows_where(mask)]`` holds the values ``a[mask]`` holds; with a slice it is a view,
    and reading or updating the rows of an (n, d) array costs a tenth of NumPy's boolean
    indexing (4 against 50 us for ``r[fluid] += dt * u[fluid]`` on the seed dam break).
    """
    index = np.flatnonzero(mask)
    if len(index) == 0:
        return slice(0, 0)
    if index[-1] - index[0] + 1 == len(index):
        return slice(int(index[0]), int(index[-1]) + 1)
    return mask


def lattice(counts: tuple[int, ...], spacing: float, origin: tuple[float, ...]) -> np.ndarray:
    """Points of a Cartesian lattice: counts[k] points along axis k, ``origin`` first."""
    axes = [o + spacing * np.arange(c) for c, o in zip(counts, origin, strict=True)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def largest_norm(vectors: np.ndarray) -> float:
    """max_i |v_i| over the rows of ``vectors`` (0 for none): the squares summed axis by
    axis, the bits of ``np.sqrt((v**2).sum(axis=1)).max()`` at a seventh of its cost (a
    reduction along a short axis is slow in NumPy)."""
    if len(vectors) == 0:
        return 0.0
    total = vectors[:, 0] ** 2
    for axis in range(1, vectors.shape[1]):
        total += vectors[:, axis] ** 2
    return float(np.sqrt(total.max()))
