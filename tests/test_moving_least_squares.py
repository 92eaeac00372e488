"""Moving least squares (``mls1``/``mls2`` with ``moving=true``): the weight moves with the
evaluation point and the operators are the exact derivatives of the MLS shape functions.

Checked three ways: the base's polynomials are reproduced exactly; the analytic gradient
and Laplacian match finite differences of the MLS approximant itself, evaluated by an
independent dense least-squares solve at displaced points; and on a field outside the base
the moving and the frozen-weight (fixed) operators differ.
"""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.errors import ConfigError
from lagbench.neighbors import find_neighbors
from lagbench.strategies.approximation import APPROXIMATIONS
from lagbench.strategies.approximation.mls import monomials
from lagbench.strategies.weights import WEIGHTS

from .helpers import L0, RADIUS, interior_mask, jittered_lattice
from .test_approximation import LATTICE_COUNTS, TOL, reproduction_errors

SMOOTH_WEIGHTS = ["wendland", "quartic", "gaussian"]


def cloud(dim, jitter=0.25, seed=3):
    points = jittered_lattice(LATTICE_COUNTS[dim], L0, jitter=jitter, seed=seed)
    return points, find_neighbors(points, RADIUS * L0)


@pytest.mark.parametrize("weight", SMOOTH_WEIGHTS)
@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("name", ["mls1", "mls2"])
def test_moving_reproduces_the_base(name, dim, weight):
    approximation = APPROXIMATIONS.resolve(f"{name}:moving=true,weight={weight}")
    points, pairs = cloud(dim)
    ops = approximation.operators(pairs, L0)
    rows = interior_mask(points, (RADIUS + 0.25) * L0)
    errors = reproduction_errors(ops, points, L0, approximation.order, rows)
    assert max(errors.values()) < TOL, errors


def mls_value_at(x, star, points, pairs, f, order, weight):
    """The MLS approximant of f over the cloud of ``star``, at the point x (dense solve)."""
    h = pairs.radius
    cloud_of = np.r_[star, pairs.j[pairs.indptr[star] : pairs.indptr[star + 1]]]
    P = monomials((points[cloud_of] - points[star]) / h, order)
    w = weight(np.linalg.norm(points[cloud_of] - x, axis=1), h)
    coefficients = np.linalg.solve((P.T * w) @ P, P.T @ (w * f[cloud_of]))
    return monomials(((x - points[star]) / h)[None], order)[0] @ coefficients


@pytest.mark.parametrize("name", ["mls1", "mls2"])
def test_moving_derivatives_are_those_of_the_approximant(name):
    points, pairs = cloud(2)
    f = np.sin(3 * points[:, 0] / (10 * L0)) * np.cos(2 * points[:, 1] / (10 * L0))
    approximation = APPROXIMATIONS.resolve(f"{name}:moving=true")
    weight = WEIGHTS.resolve(approximation.weight)
    ops = approximation.operators(pairs, L0)
    gradient, laplacian = ops.apply_gradient(f), ops.apply_laplacian(f)
    eps = 1e-4 * L0
    for star in np.flatnonzero(interior_mask(points, RADIUS * L0))[::17]:
        def at(offset, star=star):
            return mls_value_at(points[star] + offset, star, points, pairs, f,
                                approximation.order, weight)

        steps = eps * np.eye(2)
        fd = np.array([(at(s) - at(-s)) / (2 * eps) for s in steps])
        np.testing.assert_allclose(gradient[star], fd, atol=1e-5 * np.abs(fd).max())
        if approximation.order >= 2:
            # The star point's own weight w(|x - x_i|) is only C2 at x_i (its |x|^3 term),
            # so the second difference converges like eps, not eps^2.
            fd_lap = sum((at(s) - 2 * at(0 * s) + at(-s)) / eps**2 for s in steps)
            assert abs(laplacian[star] - fd_lap) < 1e-3 * abs(fd_lap) + 1e-3 / L0**2


def test_moving_and_fixed_differ_outside_the_base():
    points, pairs = cloud(2)
    f = np.exp(points[:, 0] / (5 * L0)) * np.sin(points[:, 1] / (3 * L0))
    rows = interior_mask(points, RADIUS * L0)
    fixed = APPROXIMATIONS.resolve("mls2").operators(pairs, L0)
    moving = APPROXIMATIONS.resolve("mls2:moving=true").operators(pairs, L0)
    np.testing.assert_allclose(moving.apply_value(f), fixed.apply_value(f))  # same fit at x_i
    difference = np.abs(moving.apply_gradient(f) - fixed.apply_gradient(f))[rows].max()
    assert difference > 1e-3 * np.abs(fixed.apply_gradient(f))[rows].max()


def test_moving_needs_a_weight_with_two_derivatives():
    with pytest.raises(ConfigError, match="two derivatives.*accepted: gaussian, quartic, wendland"):
        APPROXIMATIONS.resolve("mls2:moving=true,weight=mps")
