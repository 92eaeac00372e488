"""The AMG hierarchy kept across pressure solves: it reaches the tolerance on matrices
other than its own (entries moved, unknowns gone and new), it is rebuilt once a solve
costs more than its average, and its checkpoint state builds the same hierarchy again."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.errors import ConfigError
from lagbench.neighbors import find_neighbors
from lagbench.strategies.approximation import APPROXIMATIONS
from lagbench.strategies.laplacian import PointCollocation
from lagbench.strategies.pressure.equations import assemble
from lagbench.strategies.solver.kept_hierarchy import MULTIPLIER_ID, KeptHierarchy, unknown_ids
from lagbench.strategies.solver.solvers import AMGSolver, AutoSolver, DirectSolver

from .helpers import L0, RADIUS, jittered_lattice

DT, RHO = 1e-3, 1000.0


def system_of(seed: int, jitter: float, ring: int = 0):
    """A collocation pressure system on a jittered 36 x 36 lattice with its outer ring (and
    ``ring`` particles more of the next one) at p = 0, and its unknowns' ids."""
    points = jittered_lattice((36, 36), L0, jitter, seed=seed)
    index = np.rint(points / L0).astype(int)
    surface = ((index == 0) | (index == 35)).any(axis=1)
    inner = np.flatnonzero(((index == 1) | (index == 34)).any(axis=1) & ~surface)
    surface[inner[:ring]] = True
    pairs = find_neighbors(points, RADIUS * L0)
    ops = APPROXIMATIONS.resolve("mls2").operators(pairs, L0)
    source = 1e-3 * np.random.default_rng(seed).uniform(-1.0, 1.0, len(points))
    system = assemble(PointCollocation().stencil(ops, L0), ~surface, None, source, DT, RHO,
                      1e-6, L0)
    return system, unknown_ids(np.arange(len(points)), system.unknowns, len(system.rhs))


def test_kept_hierarchy_solves_later_systems_with_other_unknowns():
    """Unknowns gone (ring 0 -> 12) and new ones (12 -> 4): every solve reaches the
    tolerance, agrees with SuperLU, and the first hierarchy serves more than one solve."""
    solver, kept = AMGSolver(), KeptHierarchy()
    for step, ring in enumerate((0, 12, 4, 4)):
        system, ids = system_of(3 + step, 0.05, ring)
        x, info = solver.solve(system.matrix, system.rhs, None, kept, ids)
        reference, _ = DirectSolver().solve(system.matrix, system.rhs)
        assert info.residual <= 10 * solver.tol
        assert np.linalg.norm(x - reference) <= 1e-6 * np.linalg.norm(reference)
        if step == 1:
            assert kept.solves == 2  # kept, not rebuilt, for the second system
    assert kept.source is not None


def test_a_solve_above_the_average_cost_rebuilds_next():
    """A kept hierarchy whose solve costs more iterations than its average per solve (the
    setup's worth included) is dropped, and the next solve builds a new one."""
    solver, kept = AMGSolver(setup_cost=0.5), KeptHierarchy()
    near, ids = system_of(1, 0.05)
    solver.solve(near.matrix, near.rhs, None, kept, ids)
    first = kept.source
    far, far_ids = system_of(2, 0.3, 12)  # another cloud: more iterations than the first
    solver.solve(far.matrix, far.rhs, None, kept, far_ids)
    assert kept.source is None  # dropped: the next solve builds
    solver.solve(far.matrix, far.rhs, None, kept, far_ids)
    assert kept.source is not None and kept.source is not first and kept.solves == 1


def test_setup_cost_zero_keeps_nothing():
    system, ids = system_of(1, 0.05)
    kept = KeptHierarchy()
    AMGSolver(setup_cost=0).solve(system.matrix, system.rhs, None, kept, ids)
    assert kept.source is None
    with pytest.raises(ConfigError, match="setup_cost"):
        AMGSolver(setup_cost=-1)


def test_restored_state_builds_the_same_hierarchy():
    """Two solves after a state/restore round trip give the same bits as with the
    hierarchy kept in memory (what a resumed run relies on)."""
    systems = [system_of(seed, 0.05, ring) for seed, ring in ((1, 0), (2, 3), (3, 3))]
    solver, kept = AMGSolver(), KeptHierarchy()
    first, ids = systems[0]
    solver.solve(first.matrix, first.rhs, None, kept, ids)
    arrays, scalars = kept.state()
    restored = KeptHierarchy()
    restored.restore({k: v.copy() for k, v in arrays.items()}, dict(scalars))
    for system, ids in systems[1:]:
        x, _ = solver.solve(system.matrix, system.rhs, None, kept, ids)
        y, _ = solver.solve(system.matrix, system.rhs, None, restored, ids)
        assert np.array_equal(x, y)
    assert (restored.cost, restored.solves) == (kept.cost, kept.solves)


def test_unknown_ids_give_the_multiplier_the_last_id():
    origin = np.array([4, 7, 9, 12])
    assert unknown_ids(origin, np.array([1, 3]), 2).tolist() == [7, 12]
    assert unknown_ids(origin, np.array([1, 3]), 3).tolist() == [7, 12, MULTIPLIER_ID]


def test_auto_hands_over_to_amg_and_back():
    """From direct_below unknowns on, a system ILU(0)-BiCGStab does not solve within
    ilu_limit iterations goes to AMG, whose kept hierarchy then takes the next systems;
    once AMG drops it, and enough AMG solves were made since ILU(0) failed, ILU(0) is
    tried first again."""
    system, ids = system_of(1, 0.05)
    reference, _ = DirectSolver().solve(system.matrix, system.rhs)
    kept = KeptHierarchy()
    auto = AutoSolver(direct_below=10, ilu_limit=1)
    x, _ = auto.solve(system.matrix, system.rhs, None, kept, ids)
    assert kept.solves == 1  # AMG built a hierarchy
    auto.solve(system.matrix, system.rhs, None, kept, ids)
    assert kept.solves == 2  # and served the next system straight away
    assert np.linalg.norm(x - reference) <= 1e-6 * np.linalg.norm(reference)
    kept.drop()  # two AMG solves since ILU(0) failed: it is tried again, and fails again
    auto.solve(system.matrix, system.rhs, None, kept, ids)
    assert (kept.ilu_wait, kept.amg_solves) == (4, 1)
    kept.drop()  # now it waits for four AMG solves
    auto.solve(system.matrix, system.rhs, None, kept, ids)
    assert kept.amg_solves == 2
    kept.amg_solves = 4
    kept.drop()
    _, info = AutoSolver(direct_below=10).solve(system.matrix, system.rhs, None, kept, ids)
    assert kept.source is None and info.iterations <= 30  # ILU(0) within its limit
    assert (kept.ilu_wait, kept.amg_solves) == (0, 0)


def test_a_handed_over_solve_counts_the_iterations_of_both_solvers():
    """ILU(0)'s failed iterations are part of the solve's count, beside AMG's."""
    from lagbench.strategies.solver.solvers import is_symmetric

    system, ids = system_of(2, 0.05)
    amg = (AMGSolver("smoothed_aggregation", "cg") if is_symmetric(system.matrix)
           else AMGSolver())
    _, alone = amg.solve(system.matrix, system.rhs, None, KeptHierarchy(), ids)
    _, handed = AutoSolver(direct_below=10, ilu_limit=2).solve(
        system.matrix, system.rhs, None, KeptHierarchy(), ids
    )
    assert alone.iterations > 0
    assert handed.iterations == alone.iterations + 2


def test_auto_hands_what_amg_misses_to_superlu_for_the_rest_of_the_run():
    """An indefinite matrix no AMG cycle converges on: auto solves it by SuperLU, and from
    then on the run's systems go from ILU(0) straight to SuperLU; the state survives a
    checkpoint."""
    import warnings

    import scipy.sparse as sp

    from lagbench.errors import SimulationFailure

    n = 400
    shifted = sp.diags([np.full(n, 0.8), -np.ones(n - 1), -np.ones(n - 1)], [0, -1, 1])
    matrix = (shifted + 0.3 * sp.random(n, n, density=0.01, random_state=3)).tocsr()
    rhs = np.random.default_rng(3).uniform(-1.0, 1.0, n)
    ids = np.arange(n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # BiCGStab's overflow as AMG diverges
        with pytest.raises(SimulationFailure, match="amg"):
            AMGSolver().solve(matrix, rhs, None, KeptHierarchy(), ids)
        kept = KeptHierarchy()
        auto = AutoSolver(direct_below=10, ilu_limit=2)
        x, first = auto.solve(matrix, rhs, None, kept, ids)
        assert kept.amg_failed and kept.source is None
        assert np.linalg.norm(matrix @ x - rhs) <= 1e-8 * np.linalg.norm(rhs)
        _, later = auto.solve(matrix, rhs, None, kept, ids)
    assert later.iterations == 2 + 1 < first.iterations  # ILU(0)'s two, then SuperLU
    restored = KeptHierarchy()
    restored.restore(*kept.state())
    assert restored.amg_failed
