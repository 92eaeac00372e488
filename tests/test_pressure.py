"""Pressure system: the sign of the response to compression, and the linear solvers.

K p = b with K = -(dt^2 / rho) lap + alpha I and b = (n* - n0) / n0: a squeezed particle
(n* > n0) gets b > 0 and a local pressure maximum, which pushes its neighbours away.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from lagbench.compiled.sparse import csr_from_triplets
from lagbench.config import build_config
from lagbench.errors import ConfigError, SimulationFailure
from lagbench.neighbors import find_neighbors
from lagbench.strategies.approximation import APPROXIMATIONS, Calibration
from lagbench.strategies.density_weight import compression, number_density, volume
from lagbench.strategies.laplacian import PointCollocation
from lagbench.strategies.pressure.equations import PRESSURE_EQUATIONS, assemble
from lagbench.strategies.solver.solvers import (
    SOLVERS,
    AMGSolver,
    AutoSolver,
    DirectSolver,
    ILUBiCGStab,
)
from lagbench.strategies.weights import WEIGHTS

from .helpers import L0, RADIUS, beta_surface, jittered_lattice

DT, RHO = 1e-3, 1000.0
RE = RADIUS * L0
COLLOCATED = ["kernel", "mls2"]


@pytest.fixture(scope="module")
def mps_weight():
    return WEIGHTS.resolve("mps")


@pytest.fixture(scope="module")
def n0(mps_weight):
    return Calibration.of_lattice(2, L0, RE, mps_weight).n0


def block_with_centre(side):
    points = jittered_lattice((side, side), L0)
    index = np.rint(points / L0).astype(int)
    centre = int(np.flatnonzero((index == [side // 2, side // 2]).all(axis=1))[0])
    return points, centre


def squeeze_towards(points, centre, factor):
    """Move every neighbour of ``centre`` towards it by ``factor`` of its distance."""
    moved = points.copy()
    d = points - points[centre]
    near = np.linalg.norm(d, axis=1) < RE
    moved[near] = points[centre] + factor * d[near]
    return moved


def solve_pressure(points, source_of, approximation, alpha, weight, n0):
    """Free surface by beta = 0.95, collocation stencil, direct solve. Returns p per particle
    and the pair list."""
    pairs = find_neighbors(points, RE)
    n = number_density(pairs, weight)
    surface = beta_surface(pairs, weight, 0.95)
    ops = APPROXIMATIONS.resolve(approximation).operators(pairs, L0)
    stencil = PointCollocation().stencil(ops, L0)
    system = assemble(stencil, ~surface, None, source_of(n), DT, RHO, alpha, L0)
    solution, info = DirectSolver().solve(system.matrix, system.rhs)
    p = np.zeros(len(points))
    p[system.unknowns] = solution
    assert not np.isin(np.flatnonzero(surface), system.unknowns).any()
    return p, pairs


def assert_local_maximum(p, pairs, centre):
    neighbours = pairs.j[pairs.i == centre]
    assert p[centre] > 0
    assert p[centre] > p[neighbours].max()
    assert np.argmax(p) == centre


@pytest.mark.parametrize("alpha", [0.0, 1e-6], ids=["incompressible", "alpha"])
@pytest.mark.parametrize("approximation", COLLOCATED)
def test_positive_source_gives_local_pressure_maximum(approximation, alpha, mps_weight, n0):
    points, centre = block_with_centre(20)

    def source(n):
        b = np.zeros(len(n))
        b[centre] = 1e-3
        return b

    p, pairs = solve_pressure(points, source, approximation, alpha, mps_weight, n0)
    assert_local_maximum(p, pairs, centre)


@pytest.mark.parametrize("alpha", [0.0, 1e-6], ids=["incompressible", "alpha"])
@pytest.mark.parametrize("approximation", COLLOCATED)
def test_squeezed_particle_gets_local_pressure_maximum(approximation, alpha, mps_weight, n0):
    """The whole chain: neighbours moved 10 % closer -> n* > n0 -> b > 0 -> max of p."""
    points, centre = block_with_centre(20)
    squeezed = squeeze_towards(points, centre, 0.9)
    p, pairs = solve_pressure(
        squeezed, lambda n: compression(n, n0), approximation, alpha, mps_weight, n0
    )
    assert_local_maximum(p, pairs, centre)


def test_compressed_particle_has_positive_compression(mps_weight, n0):
    points, centre = block_with_centre(12)
    pairs = find_neighbors(squeeze_towards(points, centre, 0.9), RE)
    n = number_density(pairs, mps_weight)
    assert n[centre] > n0
    assert compression(n, n0)[centre] > 0
    assert volume(n, n0, L0, 2)[centre] < L0**2
    # An undisturbed interior lattice particle has neither.
    lattice_n = number_density(find_neighbors(points, RE), mps_weight)
    assert compression(lattice_n, n0)[centre] == pytest.approx(0.0, abs=1e-14)
    assert volume(lattice_n, n0, L0, 2)[centre] == pytest.approx(L0**2, rel=1e-14)


def test_stretched_particle_has_negative_compression(mps_weight, n0):
    points, centre = block_with_centre(12)
    pairs = find_neighbors(squeeze_towards(points, centre, 1.05), RE)
    assert compression(number_density(pairs, mps_weight), n0)[centre] < 0


def test_assemble_rows_and_scaling(mps_weight, n0):
    """Dirichlet particles leave the system; K = -(dt^2/rho) lap + alpha I on the rest."""
    points, _ = block_with_centre(10)
    pairs = find_neighbors(points, RE)
    ops = APPROXIMATIONS.resolve("kernel").operators(pairs, L0)
    stencil = PointCollocation().stencil(ops, L0)
    rows = np.ones(len(points), bool)
    rows[:7] = False
    source = np.arange(len(points), dtype=float)
    alpha = 2e-6
    system = assemble(stencil, rows, None, source, DT, RHO, alpha, L0)
    np.testing.assert_array_equal(system.unknowns, np.flatnonzero(rows))
    np.testing.assert_array_equal(system.rhs, source[rows])
    full = sp.csr_matrix((stencil.offdiag, (stencil.row, stencil.col)), shape=(len(points),) * 2)
    full = full + sp.diags(stencil.diag)
    expected = (-(DT**2) / RHO * full + alpha * sp.eye(len(points)))[rows][:, rows]
    np.testing.assert_allclose(system.matrix.toarray(), expected.toarray(), rtol=1e-13, atol=0)


# --- linear solvers ---------------------------------------------------------------------

def poisson_system(name):
    """A 40 x 40 pressure problem: a jittered 42 x 42 lattice, its outer ring at p = 0."""
    points = jittered_lattice((42, 42), L0, 0.1, seed=8)
    index = np.rint(points / L0).astype(int)
    surface = ((index == 0) | (index == 41)).any(axis=1)
    pairs = find_neighbors(points, RE)
    ops = APPROXIMATIONS.resolve(name).operators(pairs, L0)
    rng = np.random.default_rng(2)
    source = 1e-3 * rng.uniform(-1.0, 1.0, len(points))
    system = assemble(PointCollocation().stencil(ops, L0), ~surface, None, source, DT, RHO,
                      1e-6, L0)
    assert system.matrix.shape == (1600, 1600)
    return system


@pytest.fixture(scope="module", params=COLLOCATED)
def poisson(request):
    return request.param, poisson_system(request.param)


def amg_solvers(approximation):
    yield ILUBiCGStab()
    yield AutoSolver()  # routed to ilu_bicgstab
    yield AMGSolver(method="ruge_stuben", krylov="bicgstab")
    yield AMGSolver(method="ruge_stuben", krylov="gmres")
    yield AutoSolver(direct_below=10)  # ilu_bicgstab within ilu_limit
    yield AutoSolver(direct_below=10, ilu_limit=1)  # handed over to amg
    if approximation == "kernel":
        yield AMGSolver(method="smoothed_aggregation", krylov="cg")


def test_kernel_system_is_symmetric():
    """The MPS kernel's rows are symmetric in i and j (w_ij = w_ji on a shared radius), so
    its pressure matrix is, and CG applies; an asymmetric weight or a one-sided row would
    break it."""
    matrix = poisson_system("kernel").matrix
    assert abs(matrix - matrix.T).max() <= 1e-14 * abs(matrix).max()
    assert abs(matrix).max() > 0


def test_solvers_agree(poisson):
    name, system = poisson
    reference, info = DirectSolver().solve(system.matrix, system.rhs)
    assert info.residual < 1e-12
    for solver in amg_solvers(name):
        x, info = solver.solve(system.matrix, system.rhs)
        assert info.residual <= 10 * solver.tol
        assert info.iterations >= 1
        error = np.linalg.norm(x - reference) / np.linalg.norm(reference)
        assert error < 1e-6, solver


def test_amg_solves_the_same_system_to_the_same_bits_whatever_the_global_generator():
    """Smoothed aggregation draws a random start vector for its spectral-radius estimate;
    the hierarchy is built from a fixed seed, so two solves agree bit for bit after any
    other use of NumPy's global generator, and the caller's draws are not disturbed."""
    system = poisson_system("kernel")
    solver = AMGSolver(method="smoothed_aggregation", krylov="cg")
    solutions = []
    for seed in (1, 2):
        np.random.seed(seed)  # noqa: NPY002
        solutions.append(solver.solve(system.matrix, system.rhs)[0])
        np.random.seed(seed)  # noqa: NPY002
        expected = np.random.rand()  # noqa: NPY002
        np.random.seed(seed)  # noqa: NPY002
        solver.build(system.matrix)
        assert np.random.rand() == expected  # noqa: NPY002 (as if no hierarchy had been built)
    assert np.array_equal(solutions[0], solutions[1])


def test_first_guess_saves_iterations(poisson):
    """Started from the solution perturbed by 1 %, as the previous step's pressure is a
    guess of the next one, BiCGStab reaches the same tolerance in fewer iterations."""
    _, system = poisson
    reference, _ = DirectSolver().solve(system.matrix, system.rhs)
    _, cold = ILUBiCGStab().solve(system.matrix, system.rhs)
    x, warm = ILUBiCGStab().solve(system.matrix, system.rhs, 1.01 * reference)
    assert warm.residual <= 1e-8
    assert warm.iterations < cold.iterations
    assert np.linalg.norm(x - reference) < 1e-6 * np.linalg.norm(reference)


def test_zero_pivot_is_unconverged_or_falls_back():
    """ILU(0) needs a diagonal entry in every row: without one the compiled solver fails
    as unconverged_solve, and auto hands the system to SuperLU."""
    matrix = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    with pytest.raises(SimulationFailure, match="unconverged_solve"):
        ILUBiCGStab().solve(matrix, np.array([1.0, 2.0]))
    x, _ = AutoSolver().solve(matrix, np.array([1.0, 2.0]))
    np.testing.assert_allclose(x, [2.0, 1.0])


@pytest.mark.parametrize(
    "solver",
    [AMGSolver(maxiter=1, tol=1e-14), AMGSolver(method="smoothed_aggregation", krylov="cg",
                                                 maxiter=1, tol=1e-14), DirectSolver(tol=1e-30),
     ILUBiCGStab(maxiter=1, tol=1e-14)],
    ids=["rs-maxiter1", "sa-maxiter1", "direct-impossible-tol", "ilu-maxiter1"],
)
def test_unconverged_solve_raises(poisson, solver):
    _, system = poisson
    with pytest.raises(SimulationFailure) as failure:
        solver.solve(system.matrix, system.rhs)
    assert failure.value.reason == "unconverged_solve"
    assert "residual" in failure.value.detail


def test_singular_matrix_raises_unconverged_solve():
    matrix = sp.csr_matrix(np.array([[1.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(SimulationFailure) as failure:
        DirectSolver().solve(matrix, np.ones(2))
    assert failure.value.reason == "unconverged_solve"


def test_non_finite_solution_is_never_returned():
    matrix = sp.identity(3, format="csr")
    with pytest.raises(SimulationFailure, match="unconverged_solve"):
        DirectSolver().solve(matrix, np.array([1.0, np.nan, 0.0]))


@pytest.mark.parametrize("name", SOLVERS.names())
def test_empty_system(name):
    x, info = SOLVERS.resolve(name).solve(sp.csr_matrix((0, 0)), np.zeros(0))
    assert len(x) == 0 and info.residual == 0.0


@pytest.mark.parametrize("duplicates", [False, True])
@pytest.mark.parametrize("n, count", [(0, 0), (1, 1), (60, 0), (60, 400)])
def test_csr_holds_the_arrays_of_scipys_coo_route(n, count, duplicates):
    # assemble builds K with csr_from_triplets; the solvers must see the very arrays SciPy
    # would build.
    rng = np.random.default_rng(n + count)
    if duplicates:
        rows, cols = rng.integers(0, max(n, 1), count), rng.integers(0, max(n, 1), count)
    else:
        key = rng.choice(n * n, size=count, replace=False)
        rows, cols = key // max(n, 1), key % max(n, 1)
    vals = rng.standard_normal(count)
    indptr, indices, data = csr_from_triplets(rows.astype(np.int64), cols.astype(np.int64),
                                              vals, n)
    ours = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    scipys = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    for name in ("data", "indices", "indptr"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(scipys, name))
        assert getattr(ours, name).dtype == getattr(scipys, name).dtype


# --- pressure equations -----------------------------------------------------------------

SCALE = RHO * 9.81 * 0.292  # rho g H of the seed column


@pytest.mark.parametrize("name", PRESSURE_EQUATIONS.names())
def test_every_equation_gives_a_nonnegative_compressibility(name):
    equation = PRESSURE_EQUATIONS.resolve(name)
    for previous in (np.zeros(5), np.full(5, 100.0 * SCALE)):
        assert equation.compressibility_for(previous, SCALE) >= 0.0


def test_alpha_on_impact_switches_on_above_the_threshold():
    equation = PRESSURE_EQUATIONS.resolve("alpha_on_impact:alpha=2e-6,threshold=3")
    hydrostatic = np.linspace(0.0, SCALE, 50)
    assert equation.compressibility_for(hydrostatic, SCALE) == 0.0
    assert equation.compressibility_for(np.zeros(0), SCALE) == 0.0  # no particle yet
    impact = hydrostatic.copy()
    impact[7] = 3.01 * SCALE  # one wall particle is enough
    assert equation.compressibility_for(impact, SCALE) == 2e-6
    # the same previous pressure just below the threshold stays incompressible
    impact[7] = 2.99 * SCALE
    assert equation.compressibility_for(impact, SCALE) == 0.0


def test_alpha_on_impact_takes_the_run_alpha():
    config = build_config("dam_break", {"pressure": "alpha_on_impact", "alpha": "3e-6"})
    assert config.strategy("pressure").alpha == 3e-6


@pytest.mark.parametrize("spec", ["alpha_on_impact:threshold=0", "alpha_on_impact:alpha=-1"])
def test_alpha_on_impact_parameters_refused(spec):
    with pytest.raises(ConfigError, match="threshold|alpha"):
        PRESSURE_EQUATIONS.resolve(spec)


def test_auto_hands_a_bordered_system_to_superlu(poisson):
    """The zero-mean border (pressure.with_zero_mean) puts a zero on the diagonal, where no
    AMG is defined: above direct_below, with ILU(0) given too few iterations, auto solves it
    directly instead of building a hierarchy that divides by that zero."""
    from lagbench.strategies.pressure.equations import with_zero_mean

    _, system = poisson
    bordered = with_zero_mean(system)
    assert bordered.matrix.diagonal()[-1] == 0.0
    reference, _ = DirectSolver().solve(bordered.matrix, bordered.rhs)
    x, info = AutoSolver(direct_below=10, ilu_limit=1).solve(bordered.matrix, bordered.rhs)
    assert info.residual <= 1e-8
    np.testing.assert_allclose(x, reference, rtol=1e-8, atol=1e-12 * abs(reference).max())
