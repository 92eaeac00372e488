"""The compiled loops: results independent of the thread count, and the thread option."""

from __future__ import annotations

import numba
import numpy as np
import pytest
import scipy.sparse as sp

from lagbench.cli import main
from lagbench.compiled import PARALLEL_FROM, set_threads
from lagbench.compiled.krylov import bicgstab_ilu0
from lagbench.compiled.sparse import csr_from_triplets
from lagbench.neighbors import find_neighbors
from lagbench.particles import FLUID, ParticleSet
from lagbench.strategies.approximation import APPROXIMATIONS
from lagbench.strategies.laplacian import moment_ratio
from lagbench.strategies.shifting import SHIFTING
from lagbench.strategies.viscosity import morris_laplacian
from tests.helpers import jittered_lattice

L0 = 0.01


@pytest.fixture
def restore_threads():
    before = numba.get_num_threads()
    yield
    set_threads(before)


# The thread-count tests are slow: their first calls on two threads compile the parallel
# builds of the loops they cover, about 50 s together with an empty compilation cache.
@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_results_do_not_depend_on_the_thread_count(restore_threads):
    """Above PARALLEL_FROM particles the loops run on the thread pool; each particle's
    sums keep their pair order, so 1 and 2 threads give the same bits."""
    points = jittered_lattice((80, 80), L0, 0.2, seed=3)
    assert len(points) >= PARALLEL_FROM
    results = []
    for threads in (1, 2):
        set_threads(threads)
        pairs = find_neighbors(points, 2.1 * L0)
        linear = APPROXIMATIONS.resolve("mls1").operators(pairs, L0)
        ops = APPROXIMATIONS.resolve("mls2").operators(pairs, L0)
        results.append((pairs.j, pairs.rij, ops.lap, ops.grad, pairs.sum(ops.lap), linear.grad))
    for one, two in zip(*results, strict=True):
        np.testing.assert_array_equal(one, two)


@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_ilu_bicgstab_does_not_depend_on_the_thread_count(restore_threads):
    """The threaded products and updates of BiCGStab, the serial dot products and
    triangular solves: the same iterates, to the bit, on 1 and 2 threads, and the
    tolerance reached on a non-symmetric system of more than PARALLEL_FROM unknowns."""
    side = 70
    grid = sp.diags([4.0, -1.2, -0.8], [0, -1, 1], shape=(side, side))
    matrix = (sp.kron(sp.identity(side), grid) + sp.kron(grid, sp.identity(side))
              - 4.0 * sp.identity(side * side) + sp.identity(side * side) * 1e-3).tocsr()
    assert matrix.shape[0] >= PARALLEL_FROM
    rhs = np.random.default_rng(5).standard_normal(matrix.shape[0])
    results = []
    for threads in (1, 2):
        set_threads(threads)
        x, iterations, converged = bicgstab_ilu0(
            matrix.indptr, matrix.indices, matrix.data, rhs, np.zeros_like(rhs), 1e-10, 500
        )
        assert converged and iterations > 5
        assert np.linalg.norm(matrix @ x - rhs) <= 1e-10 * np.linalg.norm(rhs)
        results.append((x, iterations))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] == results[1][1]


@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_csr_build_does_not_depend_on_the_thread_count(restore_threads):
    """Rows sorted and their duplicates summed one row per thread: SciPy's arrays on 1 and
    2 threads, with and without duplicates, on more than PARALLEL_FROM rows."""
    n = 2 * PARALLEL_FROM
    rng = np.random.default_rng(11)
    rows, cols = rng.integers(0, n, 12 * n), rng.integers(0, n, 12 * n)
    vals = rng.standard_normal(12 * n)
    unique = np.unique(rows * n + cols, return_index=True)[1]
    for keep in (unique, np.arange(len(rows))):  # no duplicates, then some
        scipys = sp.csr_matrix((vals[keep], (rows[keep], cols[keep])), shape=(n, n))
        for threads in (1, 2):
            set_threads(threads)
            ours = csr_from_triplets(rows[keep], cols[keep], vals[keep], n)
            for name, array in zip(("indptr", "indices", "data"), ours, strict=True):
                np.testing.assert_array_equal(array, getattr(scipys, name))


@pytest.mark.slow
@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_shifting_moment_ratio_and_viscosity_do_not_depend_on_the_thread_count(restore_threads):
    points = jittered_lattice((80, 80), L0, 0.2, seed=4)
    pairs = find_neighbors(points, 2.1 * L0)
    surface = points[:, 1] > 77 * L0
    fluid = points[:, 0] > 2 * L0
    results = []
    for threads in (1, 2):
        set_threads(threads)
        ps = ParticleSet.block(points.copy(), FLUID)
        ps.velocity = np.c_[np.sin(points[:, 1] / L0), np.cos(points[:, 0] / L0)]
        SHIFTING.resolve("lind").shift(ps, pairs, surface, fluid, L0, None)
        lap = morris_laplacian(ps.velocity, pairs, fluid, L0)
        results.append((ps.position, ps.velocity, moment_ratio(pairs, L0), lap))
    for one, two in zip(*results, strict=True):
        np.testing.assert_array_equal(one, two)


def test_threads_option_refuses_zero(capsys, tmp_path):
    assert main(["run", "dam_break", "--threads", "0", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "--threads" in err and ">= 1" in err
    assert not (tmp_path / "x").exists()


def test_default_threads_are_the_cores_other_processes_leave_idle(monkeypatch):
    import os

    from lagbench.compiled import default_threads

    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    assert [default_threads(busy) for busy in (0.0, 0.4, 1.0, 2.6, 4.0, 7.5)] == [
        4, 4, 3, 1, 1, 1]


def test_busy_cores_from_the_kernels_cpu_time(tmp_path, monkeypatch):
    import os

    from lagbench.compiled import busy_cores, busy_fraction

    # user nice system idle iowait irq softirq steal: 30 of 100 ticks idle, 10 in I/O wait.
    assert busy_fraction([0] * 8, [40, 0, 15, 30, 10, 3, 2, 0]) == pytest.approx(0.6)
    assert busy_fraction([5] * 8, [5] * 8) == 0.0  # no tick between the readings
    stat = tmp_path / "stat"
    stat.write_text("cpu  100 0 50 800 50 0 0 0 0 0\ncpu0 50 0 25 400 25 0 0 0 0 0\n")
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    assert busy_cores(0.0, str(stat)) == 0.0  # the same counters twice
    assert busy_cores(0.0, str(tmp_path / "missing")) == 0.0  # no /proc: none busy
