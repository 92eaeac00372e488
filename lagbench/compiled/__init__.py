"""Numba-compiled loops over particles and pairs, one module per topic.

The modules of the method (neighbors.py, strategies/approximation/mls.py,
strategies/pressure/equations.py, ...) keep their names and docstrings; the loop bodies
they call live here. Every function is compiled with ``cache=True``: the first process pays
the compilation once, later processes (and a study's spawned workers) load the machine code
from ``__pycache__``.

Loops over particles (``prange``) are compiled twice, serially and in parallel, and those
whose body loops over the axes once more per space dimension (:func:`per_particle`); the
parallel build runs when the process has more than one thread
(:func:`set_threads`) and the loop is long enough to pay for waking them. Each particle
writes only its own outputs, and every sum over a particle's pairs runs in pair order
within one thread, so the results do not depend on the thread count; sums over all
particles (norms and dot products of the Krylov solver) run serially for the same reason.
"""

from __future__ import annotations

import functools
import os
import time
import types

import numba

if "NUMBA_THREADING_LAYER" not in os.environ:
    # OpenMP: its threads wait for the next loop spinning briefly before they sleep, so a
    # parallel loop starts in about 10 us; the workqueue layer's threads sleep at once and
    # take 100-250 us to wake, more than a loop over a few thousand particles runs. Threads
    # are only used when a run has the machine to itself (study workers run one each).
    # Where OpenMP cannot be loaded, the workqueue layer still can.
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
    numba.config.THREADING_LAYER = "default"


def set_threads(count: int | None) -> int:
    """Use ``count`` threads in the parallel loops (None: every core); returns the count."""
    available = numba.config.NUMBA_NUM_THREADS
    count = available if count is None else max(1, min(int(count), available))
    numba.set_num_threads(count)
    return count


def default_threads(busy: float | None = None) -> int:
    """The cores that other processes leave idle, at least one: what ``lagbench run
    --threads`` uses by default. ``busy``: the cores in use (None: measured now, see
    :func:`busy_cores`).

    A parallel loop waits for its last thread, and a thread that shares its core with
    another process waits for the scheduler: with a two-worker study holding both cores,
    the seed dam break took 32-34 s on two threads and 18 s on one."""
    cores = os.cpu_count() or 1
    busy = busy_cores() if busy is None else busy
    return max(1, min(cores, cores - round(busy)))


def busy_cores(interval: float = 0.1, stat: str = "/proc/stat") -> float:
    """The cores that were busy over the next ``interval`` seconds, from the kernel's
    counters of CPU time (Linux); 0 where there are none to read. This process sleeps
    meanwhile, so the time counted is other processes'."""
    try:
        before = _cpu_times(stat)
        time.sleep(interval)
        after = _cpu_times(stat)
    except (OSError, ValueError, IndexError):
        return 0.0
    return busy_fraction(before, after) * (os.cpu_count() or 1)


def _cpu_times(stat: str) -> list[int]:
    """The machine's CPU time so far, in clock ticks: user, nice, system, idle, iowait, irq,
    softirq, steal (the first line of /proc/stat; guest time is within user)."""
    with open(stat) as lines:
        return [int(field) for field in lines.readline().split()[1:9]]


def busy_fraction(before: list[int], after: list[int]) -> float:
    """The share of CPU time between two readings of :func:`_cpu_times` that was neither
    idle nor waiting for I/O."""
    spent = [b - a for a, b in zip(before, after, strict=True)]
    total = sum(spent)
    return 0.0 if total <= 0 else 1.0 - (spent[3] + spent[4]) / total


PARALLEL_FROM = 4096
"""Shortest loop that runs on the thread pool: below it, waking the pool's threads costs
more than they save (the seed dam break's 1,298 particles run on one thread), most of all
when other processes hold the cores."""


DIM = 0
"""The space dimension a build of :func:`per_particle` with ``dimension_of`` is compiled
for: each such build sees its own value (2 or 3) here; 0 is never compiled."""


def per_particle(function=None, *, dimension_of: int | None = None):
    """``function`` compiled serially and in parallel; calls run the parallel build when
    the first argument (the loop's extent: an indptr or a per-particle array) has at least
    PARALLEL_FROM entries and more than one thread is set.

    With ``dimension_of``, the body reads the space dimension from the global ``DIM``, and
    each build is made once per dimension, taken from ``args[dimension_of].shape[1]`` at
    call time. A literal dimension lets the compiler unroll the loops over the axes, which
    are most of the loop body's control flow in two dimensions (the Lind shifting runs 1.5x
    faster with it)."""
    if function is None:
        return functools.partial(per_particle, dimension_of=dimension_of)
    builds = {}

    def build(parallel: bool, dim: int | None):
        key = (parallel, dim)
        if key not in builds:
            namespace = function.__globals__ if dim is None else {**function.__globals__,
                                                                  "DIM": dim}
            copy = types.FunctionType(function.__code__, namespace, function.__name__,
                                      function.__defaults__, function.__closure__)
            # A distinct name gives each build a cache entry of its own: Numba's cache
            # index does not tell builds of one function with other flags or globals apart.
            copy.__qualname__ = (function.__qualname__ + ("" if parallel else "_serial")
                                 + ("" if dim is None else f"_d{dim}"))
            builds[key] = numba.njit(cache=True, parallel=parallel)(copy)
        return builds[key]

    def run(*args):
        parallel = len(args[0]) >= PARALLEL_FROM and numba.get_num_threads() > 1
        dim = None if dimension_of is None else args[dimension_of].shape[1]
        return build(parallel, dim)(*args)

    run.__doc__, run.__name__, run.__qualname__ = (
        function.__doc__, function.__name__, function.__qualname__,
    )
    return run
