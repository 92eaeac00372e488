"""The memory guard: a run whose particles the machine cannot hold is refused before a single
array is allocated, with a line that says how many particles it would make and how much
memory that takes.

The estimate is linear in the particles and in their neighbour pairs: a step keeps a handful
of arrays per particle and several per pair (offsets, distances, weights, the least-squares
monomials and operators, the matrix entries), so

    bytes = particles (BYTES_PER_PARTICLE + BYTES_PER_PAIR * neighbours),

with ``neighbours`` the lattice neighbours within the weighting radius. The two constants
are fitted to the peak resident memory of one dam-break step above the interpreter's own,
measured with the seed's method (mls2 collocation) at radius 2.1 and 3.1 l0 by
tests/benchmarks/memory.py, and the estimate is MARGIN times theirs. Moving least squares
(``mls2:moving=true``) keeps the weight's derivatives and their moments per pair, about four
times as much per pair: its own constant, MOVING_BYTES_PER_PAIR, is measured the same way.
"""

from __future__ import annotations

import math
import os

from ..errors import TooLarge

BYTES_PER_PARTICLE = 700
BYTES_PER_PAIR = 270
MOVING_BYTES_PER_PAIR = 1150
MARGIN = 1.5
"""The constants above are measured; the margin covers what one step of another method or a
later step holds beyond the first step of the dam break."""


def physical_memory() -> int | None:
    """Bytes of physical memory of this machine (None where the system does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def lattice_neighbours(radius: float) -> int:
    """Nodes of the unit square lattice closer than ``radius`` to a node, itself excluded."""
    reach = math.ceil(radius)
    return sum(1 for i in range(-reach, reach + 1) for j in range(-reach, reach + 1)
               if 0 < i * i + j * j < radius * radius)


def estimate(config, scene) -> tuple[int, float]:
    """(particles, bytes) of a run of ``config`` with ``scene``, without building it."""
    particles = scene.particle_count(config)
    moving = getattr(config.strategy("approximation"), "moving", False)
    per_pair = MOVING_BYTES_PER_PAIR if moving else BYTES_PER_PAIR
    per_particle = MARGIN * (BYTES_PER_PARTICLE + per_pair * lattice_neighbours(config.radius))
    return particles, particles * per_particle


def check_memory(config, scene, available: int | None = None) -> None:
    """Raise TooLarge when the estimate exceeds ``available`` (default: the physical
    memory; nothing is checked where it is unknown)."""
    available = physical_memory() if available is None else available
    if available is None:
        return
    particles, needed = estimate(config, scene)
    if needed > available:
        raise TooLarge(
            f"{config.scene} at l0 = {config.l0:g} m would make {particles:,} particles, "
            f"about {size(needed)} of memory ({size(needed / particles)} per particle at "
            f"radius {config.radius:g} l0); this machine holds {size(available)}; "
            "use a larger l0, or --force to try anyway"
        )


def size(n_bytes: float) -> str:
    """``23.4 GiB``: bytes in binary units, from B to EiB and beyond in EiB."""
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB")
    power = min(int(math.log(max(n_bytes, 1), 1024)), len(units) - 1)
    value = n_bytes / 1024**power
    return f"{value:.3g} {units[power]}" if value < 1000 else f"{value:,.0f} {units[power]}"
