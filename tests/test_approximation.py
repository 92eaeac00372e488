"""Approximation strategies: polynomial reproduction up to each one's declared order.

Every strategy is checked on interior particles of perfect and jittered lattices in 2D and
3D: the value, gradient and (order 2) Laplacian of every monomial of degree <= ``order`` are
exact up to round-off. The kernel (order 0) reproduces constants; its number density and
Laplacian are checked against the lattice calibration.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from scipy.spatial.transform import Rotation

from lagbench.neighbors import find_neighbors
from lagbench.strategies.approximation import APPROXIMATIONS, Calibration
from lagbench.strategies.approximation.mls import exponents, least_squares_operators
from lagbench.strategies.density_weight import number_density
from lagbench.strategies.weights import WEIGHTS

from .clouds import lattice_parameters
from .helpers import L0, RADIUS, interior_mask, jittered_lattice

TOL = 1e-9
LATTICE_COUNTS = {2: (12, 12), 3: (8, 8, 8)}
MLS = [name for name in APPROXIMATIONS.names() if APPROXIMATIONS.get_class(name).order >= 1]


def monomial(x, e):
    return np.prod(x ** np.asarray(e), axis=1)


def monomial_gradient(x, e):
    out = np.zeros_like(x)
    for axis, power in enumerate(e):
        if power:
            lowered = list(e)
            lowered[axis] -= 1
            out[:, axis] = power * monomial(x, lowered)
    return out


def monomial_laplacian(x, e):
    out = np.zeros(len(x))
    for axis, power in enumerate(e):
        if power >= 2:
            lowered = list(e)
            lowered[axis] -= 2
            out += power * (power - 1) * monomial(x, lowered)
    return out


def reproduction_errors(ops, points, l0, order, rows):
    """Largest relative error of value, gradient and Laplacian over the monomials of degree
    <= order in x = (r - centre) / l0, on the particles ``rows``. Errors of derivatives of
    order m are relative to max |f| / l0^m over the cloud, the scale of an exact answer."""
    dim = points.shape[1]
    x = (points - points.mean(axis=0)) / l0
    errors = {"value": 0.0, "gradient": 0.0, "laplacian": 0.0}
    for e in exponents(dim, order):
        f = monomial(x, e)
        scale = max(np.abs(f).max(), 1.0)
        value = ops.apply_value(f)
        errors["value"] = max(errors["value"], np.abs(value - f)[rows].max() / scale)
        grad = ops.apply_gradient(f) * l0
        exact = monomial_gradient(x, e)
        errors["gradient"] = max(errors["gradient"], np.abs(grad - exact)[rows].max() / scale)
        if order >= 2:
            lap = ops.apply_laplacian(f) * l0**2
            exact = monomial_laplacian(x, e)
            errors["laplacian"] = max(errors["laplacian"], np.abs(lap - exact)[rows].max() / scale)
    return errors


@pytest.fixture(params=APPROXIMATIONS.names())
def approximation(request):
    return APPROXIMATIONS.resolve(request.param)


@pytest.mark.parametrize("jitter", [0.0, 0.2], ids=["lattice", "jittered"])
@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_reproduces_monomials_up_to_declared_order(approximation, dim, jitter):
    points = jittered_lattice(LATTICE_COUNTS[dim], L0, jitter, seed=dim)
    pairs = find_neighbors(points, RADIUS * L0)
    ops = approximation.operators(pairs, L0)
    interior = interior_mask(points, (RADIUS + jitter) * L0)
    assert interior.sum() >= 8
    order = max(approximation.order, 0)
    assert np.all(ops.valid[interior])
    assert np.all(ops.order[interior] == order)
    errors = reproduction_errors(ops, points, L0, order, interior)
    assert errors["value"] < TOL
    assert errors["gradient"] < TOL
    assert errors["laplacian"] < TOL


@pytest.mark.parametrize("weight", WEIGHTS.names())
@pytest.mark.parametrize("name", MLS)
def test_least_squares_reproduction_with_every_weight(name, weight):
    approximation = APPROXIMATIONS.resolve((name, {"weight": weight}))
    points = jittered_lattice((12, 12), L0, 0.2, seed=11)
    ops = approximation.operators(find_neighbors(points, RADIUS * L0), L0)
    interior = interior_mask(points, (RADIUS + 0.2) * L0)
    errors = reproduction_errors(ops, points, L0, approximation.order, interior)
    assert max(errors.values()) < TOL


@pytest.mark.parametrize("name", MLS)
def test_least_squares_reproduces_on_one_sided_clouds(name):
    """Reproduction holds for every well-conditioned cloud, not only complete ones: the
    boundary particles of a perfect lattice (one-sided clouds) are exact too."""
    approximation = APPROXIMATIONS.resolve(name)
    points = jittered_lattice((10, 10), L0)
    ops = approximation.operators(find_neighbors(points, RADIUS * L0), L0)
    assert ops.valid.all()
    errors = reproduction_errors(ops, points, L0, approximation.order, np.ones(len(points), bool))
    assert max(errors.values()) < TOL


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_kernel_number_density_is_n0_on_lattice(dim):
    kernel = APPROXIMATIONS.resolve("kernel")
    weight = WEIGHTS.resolve(kernel.weight)
    points = jittered_lattice(LATTICE_COUNTS[dim], L0)
    pairs = find_neighbors(points, RADIUS * L0)
    calib = Calibration.of_lattice(dim, L0, RADIUS * L0, weight)
    interior = interior_mask(points, RADIUS * L0)
    n = number_density(pairs, weight)
    np.testing.assert_allclose(n[interior], calib.n0, rtol=1e-12)
    np.testing.assert_array_equal(pairs.counts[interior], calib.neighbours)
    assert np.all(n <= calib.n0 * (1 + 1e-12))  # an incomplete cloud only loses weight


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_kernel_reproduces_constants(dim):
    kernel = APPROXIMATIONS.resolve("kernel")
    points = jittered_lattice(LATTICE_COUNTS[dim], L0, 0.2, seed=3)
    ops = kernel.operators(find_neighbors(points, RADIUS * L0), L0)
    f = np.full(len(points), 3.7)
    np.testing.assert_allclose(ops.apply_value(f), 3.7, rtol=1e-13)
    np.testing.assert_allclose(ops.apply_gradient(f), 0.0, atol=1e-12)
    np.testing.assert_allclose(ops.apply_laplacian(f), 0.0, atol=1e-12)
    assert ops.valid.all() and np.all(ops.order == 0)


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_kernel_laplacian_of_r_squared_is_2d_on_lattice(dim):
    """lambda = sum w r^2 / sum w is defined so that lap |x|^2 = 2d on a perfect lattice."""
    kernel = APPROXIMATIONS.resolve("kernel")
    points = jittered_lattice(LATTICE_COUNTS[dim], L0) + 0.31  # any origin
    ops = kernel.operators(find_neighbors(points, RADIUS * L0), L0)
    interior = interior_mask(points, RADIUS * L0)
    lap = ops.apply_laplacian((points**2).sum(axis=1))
    np.testing.assert_allclose(lap[interior], 2.0 * dim, rtol=1e-10)
    # and a linear field has a zero kernel Laplacian on the symmetric lattice cloud
    lap_linear = ops.apply_laplacian(points @ np.arange(1.0, dim + 1.0))
    np.testing.assert_allclose(lap_linear[interior], 0.0, atol=1e-10 / L0)


@pytest.mark.parametrize("dim, ratio", [(2, 0.9493), (3, 0.9710)], ids=["2d", "3d"])
def test_sph_laplacian_of_r_squared_on_lattice(dim, ratio):
    """The SPH (Morris) Laplacian is not calibrated: with the Wendland kernel at 2.1 l0 it
    gives lap |x|^2 = ratio x 2d on a perfect lattice (the kernel sum's truncation), and
    its gradient the same ratio (measured; the property suite asks order 0 only)."""
    sph = APPROXIMATIONS.resolve("sph")
    points = jittered_lattice(LATTICE_COUNTS[dim], L0) - 0.7
    ops = sph.operators(find_neighbors(points, RADIUS * L0), L0)
    interior = interior_mask(points, RADIUS * L0)
    lap = ops.apply_laplacian((points**2).sum(axis=1))
    np.testing.assert_allclose(lap[interior], ratio * 2.0 * dim, rtol=1e-4)
    grad = ops.apply_gradient(points[:, 0])
    np.testing.assert_allclose(grad[interior, 0], ratio, rtol=1e-4)


def test_kernel_calibration_constants():
    """Koshizuka & Oka's constants for the MPS weight at 2.1 l0 on a square lattice."""
    weight = WEIGHTS.resolve("mps")
    calib = Calibration.of_lattice(2, L0, RADIUS * L0, weight)
    ring = np.array([1.0] * 4 + [np.sqrt(2.0)] * 4 + [2.0] * 4) * L0
    w = RADIUS * L0 / ring - 1.0
    assert calib.neighbours == 12
    assert calib.n0 == pytest.approx(w.sum(), rel=1e-14)
    assert calib.lam == pytest.approx((w * ring**2).sum() / w.sum(), rel=1e-14)


# --- property tests (reproduction over every registered strategy: test_properties.py) ---

def transformed_cloud(dim, l0, jitter, angles, shift, seed):
    points = jittered_lattice(LATTICE_COUNTS[dim], l0, jitter, seed)
    interior = interior_mask(points, (RADIUS + jitter) * l0)
    rotation = Rotation.from_euler("z" if dim == 2 else "zyx", angles[: 1 if dim == 2 else 3])
    matrix = rotation.as_matrix()[:dim, :dim]
    points = points @ matrix.T + np.asarray(shift[:dim]) * l0
    return points, interior


@pytest.mark.parametrize("name", MLS)
@given(**lattice_parameters)
def test_property_moment_conditions(name, dim, log_l0, jitter, angles, shift, seed):
    """Partition of unity, gradient coefficients summing to the identity against r_ij, value
    coefficients to zero against r_ij, and (order 2) Laplacian moments 0 and 2d: on every
    valid particle, boundary ones included. (The gradient coefficients summing to zero over
    the full stencil is checked against an independent fit in
    test_least_squares_rows_match_an_independent_fit.)"""
    l0 = 10.0**log_l0
    approximation = APPROXIMATIONS.resolve(name)
    points, _ = transformed_cloud(dim, l0, jitter, angles, shift, seed)
    pairs = find_neighbors(points, RADIUS * l0)
    ops = approximation.operators(pairs, l0)
    valid = ops.valid
    assert valid.mean() > 0.5
    unity = ops.value_self + pairs.sum(ops.value)
    np.testing.assert_allclose(unity, 1.0, atol=1e-10)  # Shepard fallback is a partition too
    first_moment = pairs.sum((ops.grad[:, :, None] * pairs.rij[:, None, :]).reshape(-1, dim**2))
    identity = np.broadcast_to(np.eye(dim).ravel(), first_moment.shape)
    np.testing.assert_allclose(first_moment[valid], identity[valid], atol=1e-9)
    value_moment = pairs.sum(ops.value[:, None] * pairs.rij) / l0
    np.testing.assert_allclose(value_moment[valid], 0.0, atol=1e-9)
    if approximation.order >= 2:
        lap_first = pairs.sum(ops.lap[:, None] * pairs.rij) * l0
        lap_second = pairs.sum(ops.lap * pairs.dist**2)
        np.testing.assert_allclose(lap_first[valid], 0.0, atol=1e-9)
        np.testing.assert_allclose(lap_second[valid], 2.0 * dim, atol=1e-9)


def independent_rows(points, i, neighbours, order, weight, h):
    """Operator rows of the weighted least-squares fit at particle i computed from scratch:
    rows D P(0)^T (V^T W V)^-1 V^T W over the cloud [i, neighbours...]."""
    cloud = np.vstack([points[i], points[neighbours]])
    xi = (cloud - points[i]) / h
    dim = points.shape[1]
    exps = exponents(dim, order)
    V = np.stack([monomial(xi, e) for e in exps], axis=1)
    w = weight(np.linalg.norm(cloud - points[i], axis=1), h)
    w[0] = weight.self_weight(h)
    fit = np.linalg.solve(V.T @ (w[:, None] * V), V.T * w)  # (m, cloud)
    value = fit[exps.index((0,) * dim)]
    unit = [tuple(int(a == k) for a in range(dim)) for k in range(dim)]
    grad = np.stack([fit[exps.index(e)] / h for e in unit], axis=1)
    lap = None
    if order >= 2:
        squares = [tuple(2 * int(a == k) for a in range(dim)) for k in range(dim)]
        lap = sum(2.0 * fit[exps.index(e)] for e in squares) / h**2
    return value, grad, lap


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("name", MLS)
def test_least_squares_rows_match_an_independent_fit(name, dim):
    """The pair coefficients equal a direct weighted least-squares solve, and the star
    point's own coefficient of every derivative is minus the sum of its neighbours' ones
    (so the derivative rows sum to zero and the difference form is the same operator)."""
    approximation = APPROXIMATIONS.resolve(name)
    weight = WEIGHTS.resolve(approximation.weight)
    points = jittered_lattice(LATTICE_COUNTS[dim], L0, 0.2, seed=21)
    h = RADIUS * L0
    pairs = find_neighbors(points, h)
    ops = approximation.operators(pairs, L0)
    rng = np.random.default_rng(4)
    for i in rng.choice(np.flatnonzero(ops.valid), size=6, replace=False):
        sl = slice(pairs.indptr[i], pairs.indptr[i + 1])
        value, grad, lap = independent_rows(points, i, pairs.j[sl], approximation.order, weight, h)
        np.testing.assert_allclose(ops.value[sl], value[1:], atol=1e-10)
        np.testing.assert_allclose(ops.value_self[i], value[0], atol=1e-10)
        np.testing.assert_allclose(ops.grad[sl] * L0, grad[1:] * L0, atol=1e-9)
        np.testing.assert_allclose(grad.sum(axis=0) * L0, 0.0, atol=1e-9)
        if lap is not None:
            np.testing.assert_allclose(ops.lap[sl] * L0**2, lap[1:] * L0**2, atol=1e-8)
            np.testing.assert_allclose(lap.sum() * L0**2, 0.0, atol=1e-8)


# --- degenerate clouds ------------------------------------------------------------------

def assert_finite(ops):
    for field in ("value", "value_self", "grad", "lap"):
        assert np.all(np.isfinite(getattr(ops, field))), field


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_collinear_cloud_falls_back_without_nan(approximation, dim):
    points = np.zeros((10, dim))
    points[:, 0] = L0 * np.arange(10)
    ops = approximation.operators(find_neighbors(points, RADIUS * L0), L0)
    assert_finite(ops)
    f = np.full(10, 2.5)
    np.testing.assert_allclose(ops.apply_value(f), 2.5, rtol=1e-12)
    if approximation.order >= 1:
        # No base with a linear term fits a line in d >= 2: Shepard values, no derivatives.
        assert not ops.valid.any()
        assert np.all(ops.order == -1)
        np.testing.assert_array_equal(ops.grad, 0.0)
        np.testing.assert_array_equal(ops.lap, 0.0)


@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_too_few_neighbours_for_quadratic_falls_back_to_linear(dim):
    """A simplex and its centre: d + 2 points, enough for a linear fit, too few for a
    quadratic (6 monomials in 2D, 10 in 3D)."""
    simplex = np.vstack([np.zeros(dim), np.eye(dim), -np.ones(dim) / dim]) * L0
    ops = APPROXIMATIONS.resolve("mls2").operators(find_neighbors(simplex, RADIUS * L0), L0)
    assert_finite(ops)
    assert not ops.valid.any()
    assert np.all(ops.order == 1)
    linear = simplex @ np.arange(1.0, dim + 1.0) + 0.4
    np.testing.assert_allclose(ops.apply_value(linear), linear, rtol=1e-10)
    np.testing.assert_allclose(
        ops.apply_gradient(linear), np.broadcast_to(np.arange(1.0, dim + 1.0), simplex.shape),
        rtol=1e-9,
    )
    np.testing.assert_array_equal(ops.lap, 0.0)


def test_only_the_degenerate_particle_falls_back(approximation):
    """A lattice block plus one stray particle with two neighbours: a cloud of three points
    supports a linear fit but no quadratic one. The block keeps its full order; only the
    stray particle of a quadratic base falls back, to order 1."""
    block = jittered_lattice((8, 8), L0)
    stray = np.array([[7.0 * L0 + 1.5 * L0, 3.5 * L0]])
    points = np.vstack([block, stray])
    pairs = find_neighbors(points, 1.6 * L0)
    assert pairs.counts[-1] == 2
    ops = approximation.operators(pairs, L0)
    assert_finite(ops)
    interior = interior_mask(block, RADIUS * L0)
    assert np.all(ops.valid[:-1][interior])
    assert np.all(ops.order[:-1][interior] == approximation.order)
    expected = min(approximation.order, 1)
    assert ops.order[-1] == expected
    assert ops.valid[-1] == (expected == approximation.order)


def test_isolated_particle_gets_a_value_and_no_derivatives(approximation):
    points = np.array([[0.0, 0.0], [10.0, 10.0]])
    ops = approximation.operators(find_neighbors(points, RADIUS * L0), L0)
    assert_finite(ops)
    assert not ops.valid.any()
    assert np.all(ops.order == -1)
    np.testing.assert_allclose(ops.apply_value(np.array([1.5, -2.0])), [1.5, -2.0])


def test_fallback_chain_is_the_public_function():
    """least_squares_operators (used by the MLS gradient) gives the same as mls2."""
    points = jittered_lattice((9, 9), L0, 0.2, seed=5)
    pairs = find_neighbors(points, RADIUS * L0)
    mls2 = APPROXIMATIONS.resolve("mls2")
    a = mls2.operators(pairs, L0)
    b = least_squares_operators(pairs, 2, WEIGHTS.resolve(mls2.weight), mls2.rcond)
    np.testing.assert_array_equal(a.lap, b.lap)
    np.testing.assert_array_equal(a.order, b.order)
