"""The Galerkin (P1 on a Delaunay triangulation) pressure Laplacian: patch test, symmetric
system solved by CG + smoothed aggregation, the alpha shape, refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lagbench.errors import ConfigError, SimulationFailure
from lagbench.neighbors import find_neighbors
from lagbench.strategies.approximation import APPROXIMATIONS
from lagbench.strategies.laplacian import GalerkinP1
from lagbench.strategies.pressure.equations import assemble
from lagbench.strategies.solver.solvers import AMGSolver, AutoSolver, DirectSolver, is_symmetric

from .helpers import L0, RADIUS, interior_mask, jittered_lattice

DT, RHO = 1e-3, 1000.0


def operators(points, name="mls1"):
    return APPROXIMATIONS.resolve(name).operators(find_neighbors(points, RADIUS * L0), L0)


@pytest.mark.parametrize(
    "dim, jitter", [(2, 0.0), (2, 0.25), (3, 0.05), (3, 0.25)],
    ids=["2d-lattice", "2d-jittered", "3d-jitter0.05", "3d-jittered"],
)
def test_linear_patch_test(dim, jitter):
    """Dirichlet data of a linear field on the outer row: the solution of K p = 0 inside is
    that linear field to round-off, on a jittered cloud as well as a lattice."""
    counts = (16, 16) if dim == 2 else (7, 7, 7)
    points = jittered_lattice(counts, L0, jitter, seed=dim) + 0.37
    exact = points @ np.arange(1.0, dim + 1.0) / L0 - 2.0
    K, _ = GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0), L0)
    inside = interior_mask(points, 0.5 * L0)
    assert inside.sum() >= 100
    K = K.tocsr()
    K_ii = K[inside][:, inside]
    rhs = -K[inside][:, ~inside] @ exact[~inside]
    solution = spla.spsolve(K_ii.tocsc(), rhs)
    np.testing.assert_allclose(solution, exact[inside], atol=1e-10 * np.abs(exact).max())


def test_three_dimensional_lattice_is_degenerate():
    """The documented limitation: a perfect cubic lattice is cospherical, qhull stitches its
    cubes with flat tetrahedra, and without them the patch test is only ~1e-3."""
    points = jittered_lattice((7, 7, 7), L0)
    K, _ = GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0), L0)
    linear = points @ np.array([1.0, 2.0, 3.0]) / L0
    inside = interior_mask(points, 1.5 * L0)
    residual = np.abs(K @ linear)[inside].max() / (abs(K).max() * np.abs(linear).max())
    assert 1e-6 < residual < 1e-2


@pytest.fixture(scope="module")
def galerkin_system():
    """A jittered 42 x 42 block, outer ring at p = 0, random source: the pressure system."""
    points = jittered_lattice((42, 42), L0, 0.2, seed=8)
    index = np.rint(points / L0).astype(int)
    surface = ((index == 0) | (index == 41)).any(axis=1)
    stencil = GalerkinP1().stencil(operators(points), L0)
    source = 1e-3 * np.random.default_rng(2).uniform(-1.0, 1.0, len(points))
    return assemble(stencil, ~surface, None, source, DT, RHO, 1e-6, L0)


def test_system_is_symmetric_positive_definite(galerkin_system):
    matrix = galerkin_system.matrix
    assert matrix.shape == (1600, 1600)
    assert is_symmetric(matrix)
    np.linalg.cholesky(matrix.toarray())  # positive definite, or LinAlgError


def test_solved_by_cg_with_smoothed_aggregation(galerkin_system):
    system = galerkin_system
    reference, _ = DirectSolver().solve(system.matrix, system.rhs)
    for solver in (AMGSolver("smoothed_aggregation", "cg"),
                   AutoSolver(direct_below=10, ilu_limit=1)):
        x, info = solver.solve(system.matrix, system.rhs)
        assert 1 <= info.iterations <= 30
        np.testing.assert_allclose(x, reference, rtol=0, atol=1e-6 * np.abs(reference).max())


def test_interior_rows_are_an_m_matrix_in_2d():
    """Delaunay in 2D: off-diagonal stiffness entries of interior edges are <= 0."""
    points = jittered_lattice((20, 20), L0, 0.25, seed=3)
    K, _ = GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0), L0)
    inside = interior_mask(points, 1.5 * L0)
    block = K.tocsr()[inside][:, inside].tocoo()
    off = block.row != block.col
    assert block.data[off].max() <= 1e-12 * block.data.max()


@pytest.mark.parametrize("gap, bridged", [(1.9, True), (3.0, False)])
def test_alpha_shape_bridges_one_missing_row_only(gap, bridged):
    """Two blocks ``gap`` l0 apart. Delaunay alone spans any gap; the alpha shape keeps a
    gap of one missing row (1.9 l0: circumradius 1.07 l0, within the neighbour radius, which
    the kernel Laplacian's cloud couples across too) and cuts a wider one."""
    left = jittered_lattice((6, 6), L0)
    right = left + np.array([5.0 * L0 + gap * L0, 0.0])
    points = np.vstack([left, right])
    pairs = find_neighbors(points, RADIUS * L0)
    side = np.arange(len(points)) >= len(left)
    for max_r, coupled in ((1.3, bridged), (100.0, True)):
        K, _ = GalerkinP1(max_circumradius=max_r).stiffness(pairs, L0)
        assert (abs(K[~side][:, side]).sum() > 0) == coupled


def test_lumped_masses_cover_the_block():
    points = jittered_lattice((10, 12), L0, 0.2, seed=1)
    _, mass = GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0), L0)
    assert np.all(mass > 0)
    hull_area = 9 * 11 * L0**2  # the jitter moves the hull by at most 0.2 l0 each side
    assert mass.sum() == pytest.approx(hull_area, rel=0.1)


def periodic_cloud(per_side, jitter, seed=0):
    """A jittered lattice wrapped into a periodic box of side ``per_side`` l0."""
    box = np.full(2, per_side * L0)
    points = np.mod(jittered_lattice((per_side, per_side), L0, jitter, seed), box)
    return points, box


def test_periodic_mesh_tiles_the_torus():
    """Every simplex of the torus once: the masses sum to the box's area, every particle has
    one, and a triangulation of the torus has twice as many triangles as vertices."""
    points, box = periodic_cloud(16, 0.2)
    pairs = find_neighbors(points, RADIUS * L0, box=box)
    mesh = GalerkinP1().mesh(pairs, L0)
    K, mass = GalerkinP1().stiffness(pairs, L0)
    assert mass.sum() == pytest.approx(box.prod(), rel=1e-12)
    assert (mass > 0).all() and len(mesh.simplices) == 2 * len(points)
    assert abs(K @ np.ones(len(points))).max() < 1e-12
    assert abs(K - K.T).max() < 1e-12


def test_periodic_poisson_converges():
    """-lap p = f on the torus, p = sin(2 pi x / L) sin(2 pi y / L): the zero-mean solution of
    K p = M f converges at second order on clouds jittered by 0.2 l0."""
    errors, spacings = [], []
    for per_side in (16, 32, 64):
        points, box = periodic_cloud(per_side, 0.2, seed=per_side)
        k = 2 * np.pi / box[0]
        exact = np.sin(k * points[:, 0]) * np.sin(k * points[:, 1])
        K, mass = GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0, box=box), L0)
        n = len(points)
        # the zero-mean constraint borders the singular K
        bordered = sp.bmat([[K, sp.csr_matrix(mass[:, None])], [mass[None, :], None]]).tocsc()
        rhs = np.r_[mass * 2 * k**2 * exact, 0.0]
        p = spla.spsolve(bordered, rhs)[:n]
        errors.append(np.sqrt((mass * (p - exact) ** 2).sum() / (mass * exact**2).sum()))
        spacings.append(1.0 / per_side)  # l0 over the wavelength
    order = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert order > 1.8, (errors, order)


def test_refuses_a_pair_list_whose_rij_are_not_its_positions():
    points, box = periodic_cloud(16, 0.0)
    pairs = dataclasses.replace(find_neighbors(points, RADIUS * L0, box=box), box=None)
    with pytest.raises(ConfigError, match="periodic"):
        GalerkinP1().stiffness(pairs, L0)


def test_collinear_cloud_is_a_named_failure():
    points = np.stack([np.arange(6) * L0, np.zeros(6)], axis=1)
    with pytest.raises(SimulationFailure) as failure:
        GalerkinP1().stiffness(find_neighbors(points, RADIUS * L0), L0)
    assert failure.value.reason == "degenerate_cloud"


@pytest.mark.parametrize("value", [0.0, -1.0])
def test_max_circumradius_refused(value):
    with pytest.raises(ConfigError, match="max_circumradius"):
        GalerkinP1(max_circumradius=value)


def poisson_errors(side, jitter):
    """-lap p = f on the unit square, p = e^x sin(pi x) sin(pi y), Dirichlet on the outer
    row; relative max and L2 errors of K p = M f."""
    l0 = 1.0 / (side - 1)
    points = jittered_lattice((side, side), l0, jitter, seed=side)
    index = np.rint(points / l0).astype(int)
    boundary = ((index == 0) | (index == side - 1)).any(axis=1)
    x, y = points.T
    exact = np.exp(x) * np.sin(np.pi * x) * np.sin(np.pi * y)
    lap = np.exp(x) * np.sin(np.pi * y) * (
        (1 - 2 * np.pi**2) * np.sin(np.pi * x) + 2 * np.pi * np.cos(np.pi * x)
    )
    K, mass = GalerkinP1().stiffness(find_neighbors(points, RADIUS * l0), l0)
    K, inside = K.tocsr(), ~boundary
    rhs = -mass[inside] * lap[inside] - K[inside][:, boundary] @ exact[boundary]
    error = spla.spsolve(K[inside][:, inside].tocsc(), rhs) - exact[inside]
    scale = np.abs(exact).max()
    return np.abs(error).max() / scale, np.sqrt((error**2).mean() / (exact**2).mean())


@pytest.mark.parametrize("jitter, least", [(0.0, 1.9), (0.2, 1.8)], ids=["lattice", "jitter0.2"])
def test_observed_order_of_a_poisson_problem(jitter, least):
    """Second order, as P1 with a lumped right-hand side should be: measured slopes over
    l0 = 1/16 ... 1/128 are 2.00 (max) and 2.05 (L2) on a lattice, 2.01 and 2.09 at
    jitter 0.2 (these seeds; 1.88 and 2.06 with seed 0 at every size)."""
    sides = np.array([17, 33, 65, 129])
    errors = np.array([poisson_errors(side, jitter) for side in sides])
    slopes = [np.polyfit(np.log(1.0 / (sides - 1)), np.log(errors[:, k]), 1)[0] for k in (0, 1)]
    assert min(slopes) >= least, slopes
    assert errors[-1, 0] < 2e-4
